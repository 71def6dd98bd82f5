//! `rafsmc_rs.Simulation` (reset/step/run) and `rafsmc_rs.Run` (numpy arrays and metrics).
use nalgebra::Vector3;
use numpy::ndarray::{Array2, Array3};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, ToPyArray};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rafsmc_core::sim::{RunResult, Trajectory};
use rafsmc_core::{Outcome, Scenario, Simulation};

use crate::convert::{scenario, to_py, vec3};
use crate::error::BindingError;

/// A closed-loop run of one scenario, stepped from Python or run to the end in Rust.
///
/// `reset()` and `step()` return a dict: the state fields `t, q, qd, q_ref, qd_ref, qdd_ref, e`
/// describe the *current* time (after the step); `u, s, k, lam, d_est` are what was applied during
/// the step just taken (zeros after `reset()`); `done` tells whether the run has ended.
#[pyclass(name = "Simulation", module = "rafsmc_rs")]
pub struct PySimulation {
    scenario: Scenario,
    sim: Simulation,
}

fn arr<'py>(py: Python<'py>, v: &Vector3<f64>) -> Bound<'py, PyArray1<f64>> {
    v.as_slice().to_pyarray(py)
}

impl PySimulation {
    fn observation<'py>(
        &self,
        py: Python<'py>,
        last: Option<&rafsmc_core::ControlOutput<3>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let x = self.sim.state();
        let r = self.sim.reference_now();
        let z = Vector3::zeros();
        d.set_item("t", self.sim.time())?;
        d.set_item("q", arr(py, &x.q))?;
        d.set_item("qd", arr(py, &x.qd))?;
        d.set_item("q_ref", arr(py, &r.q))?;
        d.set_item("qd_ref", arr(py, &r.qd))?;
        d.set_item("qdd_ref", arr(py, &r.qdd))?;
        d.set_item("e", arr(py, &(x.q - r.q)))?;
        d.set_item("u", arr(py, last.map_or(&z, |c| &c.u)))?;
        d.set_item("s", arr(py, last.map_or(&z, |c| &c.s)))?;
        d.set_item("k", arr(py, last.map_or(&z, |c| &c.k)))?;
        d.set_item("lam", arr(py, last.map_or(&z, |c| &c.lam)))?;
        d.set_item("d_est", arr(py, last.map_or(&z, |c| &c.d_est)))?;
        d.set_item("done", self.sim.is_done())?;
        d.set_item("diverged", matches!(self.sim.outcome(), Outcome::Diverged { .. }))?;
        Ok(d)
    }
}

#[pymethods]
impl PySimulation {
    #[new]
    fn new(scenario_dict: &Bound<'_, PyAny>) -> PyResult<Self> {
        let scenario = scenario(scenario_dict)?;
        if let Some(w) = scenario.stability_warning() {
            let py = scenario_dict.py();
            let category = py.get_type::<pyo3::exceptions::PyRuntimeWarning>();
            PyErr::warn(py, &category, &std::ffi::CString::new(w.to_string()).unwrap_or_default(), 1)?;
        }
        let sim = scenario.build().map_err(BindingError::from)?;
        Ok(PySimulation { scenario, sim })
    }

    /// The scenario as a dict.
    fn scenario<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.scenario)
    }

    /// Back to t = 0; returns the first observation.
    fn reset<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.sim.reset();
        self.observation(py, None)
    }

    /// One control period: with `tau=None` the scenario's controller acts, otherwise the given
    /// torque [N·m] (shape (3,)) is held for the period. Raises RuntimeError once the run is done.
    #[pyo3(signature = (tau = None))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        tau: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let sample = match tau {
            None => self.sim.step(),
            Some(t) => self.sim.step_with_torque(&vec3("tau", t)?),
        }
        .map_err(BindingError::from)?;
        self.observation(py, Some(&sample.control))
    }

    /// Resets and runs to the end with the GIL released; returns a `Run`. With `log`, the run is
    /// also written to that MCAP file (open it in Foxglove; `read_log` reads it back).
    #[pyo3(signature = (log = None))]
    fn run(&mut self, py: Python<'_>, log: Option<std::path::PathBuf>) -> PyResult<PyRun> {
        let res = match log {
            None => {
                let sim = &mut self.sim;
                py.detach(|| sim.run())
            }
            Some(path) => {
                let scenario = &self.scenario;
                let res =
                    py.detach(|| rafsmc::log::run_logged(scenario, &path)).map_err(BindingError::from)?;
                self.sim.reset();
                res
            }
        };
        PyRun::from_result(py, res, &self.scenario)
    }

    /// Current time [s].
    #[getter]
    fn t(&self) -> f64 {
        self.sim.time()
    }

    /// True once the run has completed or diverged.
    #[getter]
    fn done(&self) -> bool {
        self.sim.is_done()
    }

    /// Number of control periods of the whole run.
    #[getter]
    fn n_steps(&self) -> usize {
        self.sim.n_steps()
    }

    /// The indices accumulated so far (dict of per-joint lists).
    fn metrics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.sim.metrics())
    }
}

/// A finished run: numpy arrays of shape (T,) for `t` and (T, 3) for the rest, `metrics` (dict of
/// per-joint lists, keys as in SPEC B4), `outcome` (dict with `status`, and `t`, `joint` when
/// diverged) and the `scenario` dict it came from.
#[pyclass(name = "Run", module = "rafsmc_rs", frozen, get_all)]
pub struct PyRun {
    t: Py<PyArray1<f64>>,
    q: Py<PyArray2<f64>>,
    qd: Py<PyArray2<f64>>,
    q_ref: Py<PyArray2<f64>>,
    qd_ref: Py<PyArray2<f64>>,
    e: Py<PyArray2<f64>>,
    s: Py<PyArray2<f64>>,
    u: Py<PyArray2<f64>>,
    k: Py<PyArray2<f64>>,
    lam: Py<PyArray2<f64>>,
    d_est: Py<PyArray2<f64>>,
    metrics: Py<PyAny>,
    outcome: Py<PyAny>,
    scenario: Py<PyAny>,
}

/// The named (T, 3) columns of a trajectory, in a fixed order.
pub fn columns(tr: &Trajectory) -> [(&'static str, &Vec<[f64; 3]>); 10] {
    [
        ("q", &tr.q),
        ("qd", &tr.qd),
        ("q_ref", &tr.q_ref),
        ("qd_ref", &tr.qd_ref),
        ("e", &tr.e),
        ("s", &tr.s),
        ("u", &tr.u),
        ("k", &tr.k),
        ("lam", &tr.lam),
        ("d_est", &tr.d_est),
    ]
}

fn table<'py>(py: Python<'py>, rows: &[[f64; 3]]) -> Bound<'py, PyArray2<f64>> {
    let flat: Vec<f64> = rows.iter().flatten().copied().collect();
    Array2::from_shape_vec((rows.len(), 3), flat).expect("rows of 3").into_pyarray(py)
}

impl PyRun {
    pub fn from_result(py: Python<'_>, r: RunResult, scenario: &Scenario) -> PyResult<Self> {
        let tr = &r.trajectory;
        let col = |v: &Vec<[f64; 3]>| table(py, v).unbind();
        Ok(PyRun {
            t: tr.t.to_pyarray(py).unbind(),
            q: col(&tr.q),
            qd: col(&tr.qd),
            q_ref: col(&tr.q_ref),
            qd_ref: col(&tr.qd_ref),
            e: col(&tr.e),
            s: col(&tr.s),
            u: col(&tr.u),
            k: col(&tr.k),
            lam: col(&tr.lam),
            d_est: col(&tr.d_est),
            metrics: to_py(py, &r.metrics)?.unbind(),
            outcome: to_py(py, &r.outcome)?.unbind(),
            scenario: to_py(py, scenario)?.unbind(),
        })
    }
}

#[pymethods]
impl PyRun {
    fn __len__(&self, py: Python<'_>) -> usize {
        self.t.bind(py).len().unwrap_or(0)
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        format!("Run(samples={}, outcome={})", self.__len__(py), self.outcome.bind(py))
    }
}

/// Stacks equally shaped runs into (B, T, 3) arrays, padding shorter (diverged) runs with NaN.
pub fn stack<'py>(py: Python<'py>, runs: &[RunResult]) -> PyResult<Bound<'py, PyDict>> {
    let b = runs.len();
    let t_max = runs.iter().map(|r| r.trajectory.len()).max().unwrap_or(0);
    let d = PyDict::new(py);
    let mut t = Array2::from_elem((b, t_max), f64::NAN);
    for (i, r) in runs.iter().enumerate() {
        for (j, &v) in r.trajectory.t.iter().enumerate() {
            t[(i, j)] = v;
        }
    }
    d.set_item("t", t.into_pyarray(py))?;
    for name_idx in 0..10 {
        let mut a = Array3::from_elem((b, t_max, 3), f64::NAN);
        let mut name = "";
        for (i, r) in runs.iter().enumerate() {
            let (n, rows) = columns(&r.trajectory)[name_idx];
            name = n;
            for (j, row) in rows.iter().enumerate() {
                for c in 0..3 {
                    a[(i, j, c)] = row[c];
                }
            }
        }
        if b == 0 {
            name = ["q", "qd", "q_ref", "qd_ref", "e", "s", "u", "k", "lam", "d_est"][name_idx];
        }
        let arr: Bound<'py, PyArray3<f64>> = a.into_pyarray(py);
        d.set_item(name, arr)?;
    }
    let n: Vec<i64> = runs.iter().map(|r| r.trajectory.len() as i64).collect();
    d.set_item("n_samples", n.to_pyarray(py))?;
    let diverged: Vec<bool> = runs.iter().map(|r| matches!(r.outcome, Outcome::Diverged { .. })).collect();
    d.set_item("diverged", diverged.to_pyarray(py))?;
    let metrics = PyDict::new(py);
    let fields: [(&str, fn(&rafsmc_core::Metrics) -> [f64; 3]); 8] = [
        ("iae", |m| m.iae),
        ("itae", |m| m.itae),
        ("iae_sum", |m| m.iae_sum),
        ("itae_sum", |m| m.itae_sum),
        ("ise", |m| m.ise),
        ("max_abs_e", |m| m.max_abs_e),
        ("rms_u", |m| m.rms_u),
        ("chattering", |m| m.chattering),
    ];
    for (name, f) in fields {
        let rows: Vec<[f64; 3]> = runs.iter().map(|r| f(&r.metrics)).collect();
        metrics.set_item(name, table(py, &rows))?;
    }
    d.set_item("metrics", metrics)?;
    Ok(d)
}
