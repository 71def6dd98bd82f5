//! `rafsmc_rs.Simulation` (reset/step/run) and `rafsmc_rs.Run` (numpy arrays and metrics).
use nalgebra::Vector3;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, ToPyArray};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use rafsmc_core::sim::lanes::work_estimate;
use rafsmc_core::sim::RunResult;
use rafsmc_core::{Outcome, Scenario, Simulation};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Mutex, OnceLock, PoisonError};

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
        d.set_item(pyo3::intern!(py, "t"), self.sim.time())?;
        d.set_item(pyo3::intern!(py, "q"), arr(py, &x.q))?;
        d.set_item(pyo3::intern!(py, "qd"), arr(py, &x.qd))?;
        d.set_item(pyo3::intern!(py, "q_ref"), arr(py, &r.q))?;
        d.set_item(pyo3::intern!(py, "qd_ref"), arr(py, &r.qd))?;
        d.set_item(pyo3::intern!(py, "qdd_ref"), arr(py, &r.qdd))?;
        d.set_item(pyo3::intern!(py, "e"), arr(py, &(x.q - r.q)))?;
        d.set_item(pyo3::intern!(py, "u"), arr(py, last.map_or(&z, |c| &c.u)))?;
        d.set_item(pyo3::intern!(py, "s"), arr(py, last.map_or(&z, |c| &c.s)))?;
        d.set_item(pyo3::intern!(py, "k"), arr(py, last.map_or(&z, |c| &c.k)))?;
        d.set_item(pyo3::intern!(py, "lam"), arr(py, last.map_or(&z, |c| &c.lam)))?;
        d.set_item(pyo3::intern!(py, "d_est"), arr(py, last.map_or(&z, |c| &c.d_est)))?;
        d.set_item(pyo3::intern!(py, "done"), self.sim.is_done())?;
        d.set_item(pyo3::intern!(py, "diverged"), matches!(self.sim.outcome(), Outcome::Diverged { .. }))?;
        Ok(d)
    }
}

/// How often a long call released from the GIL takes it back to run Python's signal handlers
/// (Ctrl-C raises `KeyboardInterrupt` within about this long).
const SIGNAL_POLL: std::time::Duration = std::time::Duration::from_millis(20);

/// `Simulation.run`'s text signature says `chunk_seconds=1.0`: the build fails if the default moves.
const _: () = assert!(rafsmc::log::DEFAULT_CHUNK_SECONDS == 1.0);

#[pymethods]
impl PySimulation {
    /// `Simulation(scenario)`: a run of `scenario` (a dict, SPEC B2), built and reset.
    #[new]
    fn new(scenario: &Bound<'_, PyAny>) -> PyResult<Self> {
        let py = scenario.py();
        let scenario = crate::convert::scenario(scenario)?;
        if let Some(w) = scenario.stability_warning() {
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

    /// `step()` without the dict: one control period (`tau` as in `step`), the observation as
    /// one (11, 3) float64 array with rows `q, qd, q_ref, qd_ref, qdd_ref, e, u, s, k, lam, d_est`
    /// (the keys of `step()`'s dict, in that order; `t` and `done` are the `t` and `done`
    /// properties). With `out`, a C-contiguous writable (11, 3) float64 array, it is filled in
    /// place and returned (no allocation).
    #[pyo3(signature = (tau = None, out = None))]
    fn step_array<'py>(
        &mut self,
        py: Python<'py>,
        tau: Option<&Bound<'py, PyAny>>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        use numpy::{PyArrayMethods, PyUntypedArrayMethods};
        let target = match out {
            Some(o) => {
                let a = o.cast::<PyArray2<f64>>().map_err(|_| {
                    pyo3::exceptions::PyTypeError::new_err(
                        "out must be a float64 numpy array of shape (11, 3)",
                    )
                })?;
                if a.shape() != [11, 3] || !a.is_c_contiguous() {
                    return Err(pyo3::exceptions::PyValueError::new_err(format!(
                        "out must be a C-contiguous float64 array of shape (11, 3), got shape {:?}",
                        a.shape()
                    )));
                }
                Some(a.clone())
            }
            None => None,
        };
        let sample = match tau {
            None => self.sim.step(),
            Some(t) => self.sim.step_with_torque(&vec3("tau", t)?),
        }
        .map_err(BindingError::from)?;
        let x = self.sim.state();
        let r = self.sim.reference_now();
        let c = &sample.control;
        let e = x.q - r.q;
        let rows: [&Vector3<f64>; 11] =
            [&x.q, &x.qd, &r.q, &r.qd, &r.qdd, &e, &c.u, &c.s, &c.k, &c.lam, &c.d_est];
        let arr = match target {
            Some(a) => a,
            None => PyArray2::<f64>::zeros(py, [11, 3], false),
        };
        {
            let mut rw = arr
                .try_readwrite()
                .map_err(|e| pyo3::exceptions::PyValueError::new_err(format!("out: {e}")))?;
            let dst =
                rw.as_slice_mut().map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?;
            for (chunk, v) in dst.chunks_exact_mut(3).zip(rows) {
                chunk.copy_from_slice(v.as_slice());
            }
        }
        Ok(arr)
    }

    /// Resets and runs to the end with the GIL released; returns a `Run` (its last sample is at
    /// `t = duration`). With `log`, the run is also written to that MCAP file (open it in
    /// Foxglove; `read_log` reads it back), in chunks of `chunk_seconds` of simulated time. With
    /// `live="HOST:PORT"`, it is served to Foxglove over WebSocket while it runs, paced to `rate`
    /// simulated seconds per wall second (default 1.0 = real time with `live`).
    // The default written out for `inspect.signature` (an expression shows as `...`);
    // the `const` assertion above `impl PySimulation` fails the build if the constant moves.
    #[pyo3(signature = (log = None, *, live = None, rate = None, chunk_seconds = rafsmc::log::DEFAULT_CHUNK_SECONDS),
           text_signature = "(self, log=None, *, live=None, rate=None, chunk_seconds=1.0)")]
    fn run(
        &mut self,
        py: Python<'_>,
        log: Option<std::path::PathBuf>,
        live: Option<String>,
        rate: Option<f64>,
        chunk_seconds: f64,
    ) -> PyResult<PyRun> {
        let res = if log.is_none() && live.is_none() && rate.is_none() {
            let sim = &mut self.sim;
            // Ctrl-C: every few milliseconds of stepping, the GIL is taken back for Python's
            // signal handlers; a KeyboardInterrupt they raise ends the run and is raised here.
            let mut interrupted = None;
            let mut last = std::time::Instant::now();
            let res = py.detach(|| {
                sim.run_with_stop(|| {
                    if last.elapsed() < SIGNAL_POLL {
                        return false;
                    }
                    last = std::time::Instant::now();
                    interrupted = Python::attach(|py| py.check_signals().err());
                    interrupted.is_some()
                })
            });
            match (res, interrupted) {
                (_, Some(err)) => return Err(err),
                (Some(res), None) => res,
                (None, None) => return Err(pyo3::exceptions::PyRuntimeError::new_err("run stopped")),
            }
        } else {
            let opts = rafsmc::log::RecordOptions { log, chunk_seconds, rate, live, ..Default::default() };
            let scenario = &self.scenario;
            let res = py.detach(|| rafsmc::log::run_recorded(scenario, &opts)).map_err(BindingError::from)?;
            self.sim.reset();
            res.result
        };
        PyRun::from_result(py, res, &self.scenario)
    }

    /// Current time `[s]`.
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

/// Per-scenario output slices of the batch arrays: `t` (T) and ten (T × 3) fields.
struct Slot<'a> {
    t: &'a mut [f64],
    fields: [&'a mut [f64]; 10],
}

/// A chunk of a `rollouts` batch: its simulations, their output rows and rows written so far,
/// run span by span ([`Part::run_until`]).
struct Part<'s, 'a> {
    sims: Vec<&'s mut Simulation>,
    slots: Vec<&'s mut Slot<'a>>,
    written: Vec<usize>,
    /// The longest run's steps.
    steps: usize,
    /// Whether a span has run (the first writes the final samples of runs over at entry).
    started: bool,
}

impl Part<'_, '_> {
    /// Advances the chunk to step `stop` (`rafsmc::batch::run_batch_until`), writing each logged
    /// sample into its row; the first call writes the final samples of runs already over, the
    /// last (`stop` = `usize::MAX`) NaN-pads each row past its run's end (each thread its own rows,
    /// so the padding is not a serial pass).
    fn run_until(&mut self, stop: usize) {
        let first = !self.started;
        self.started = true;
        let Part { sims, slots, written, .. } = self;
        let mut write = |i: usize, smp: &rafsmc_core::Sample| {
            let (slot, row) = (&mut *slots[i], written[i]);
            written[i] += 1;
            slot.t[row] = smp.t;
            let c = &smp.control;
            let values = [
                &smp.state.q,
                &smp.state.qd,
                &smp.reference.q,
                &smp.reference.qd,
                &smp.e,
                &c.s,
                &c.u,
                &c.k,
                &c.lam,
                &c.d_est,
            ];
            for (dst, v) in slot.fields.iter_mut().zip(values) {
                dst[3 * row..3 * row + 3].copy_from_slice(v.as_slice());
            }
        };
        if first {
            for (i, sim) in sims.iter_mut().enumerate() {
                if sim.is_done() {
                    if let Some(smp) = sim.final_sample() {
                        write(i, &smp);
                    }
                }
            }
        }
        rafsmc::batch::run_batch_until(sims, stop, write);
        if stop == usize::MAX {
            // Every run is over: NaN past each one's last sample (a diverged or shorter run).
            for (slot, &n) in slots.iter_mut().zip(written.iter()) {
                slot.t[n..].fill(f64::NAN);
                for f in slot.fields.iter_mut() {
                    f[3 * n..].fill(f64::NAN);
                }
            }
        }
    }
}

/// The field order of [`Slot::fields`] and of the returned dict.
const FIELDS: [&str; 10] = ["q", "qd", "q_ref", "qd_ref", "e", "s", "u", "k", "lam", "d_est"];

/// `f(0)`, …, `f(n - 1)` in order, computed by the caller and the `helpers`' threads, each taking
/// the next index when it finishes one (a scope in place: the caller does not wait while there is
/// work, and a pool of `threads - 1` makes `threads`).
fn on_threads<T: Send>(
    helpers: Option<&rayon::ThreadPool>,
    n: usize,
    f: impl Fn(usize) -> T + Sync,
) -> Vec<T> {
    let Some(pool) = helpers else { return (0..n).map(f).collect() };
    let next = AtomicUsize::new(0);
    let done: Vec<Mutex<Option<T>>> = (0..n).map(|_| Mutex::new(None)).collect();
    let work = || loop {
        let i = next.fetch_add(1, Ordering::Relaxed);
        if i >= n {
            break;
        }
        let value = f(i);
        *done[i].lock().unwrap_or_else(PoisonError::into_inner) = Some(value);
    };
    pool.in_place_scope(|scope| {
        for _ in 0..pool.current_num_threads().min(n.saturating_sub(1)) {
            scope.spawn(|_| work());
        }
        work();
    });
    done.into_iter().filter_map(|m| m.into_inner().unwrap_or_else(PoisonError::into_inner)).collect()
}

/// The rayon pool with `threads` workers (0: one per CPU), built on first use and kept: spawning
/// threads on every `rollouts` call cost ~0.15 ms, a tenth of a short batch.
///
/// The cache belongs to the process that built it. A child made by `fork` (`multiprocessing`'s
/// default start method on Linux before Python 3.14) inherits the pools but none of their
/// threads, and a job given to one would wait forever: the child builds its own pools and leaks
/// the inherited ones (dropping one would signal, and could block on, threads that do not exist).
pub(crate) fn thread_pool(threads: usize) -> Result<std::sync::Arc<rayon::ThreadPool>, String> {
    use std::sync::Arc;
    type Pools = Vec<(usize, Arc<rayon::ThreadPool>)>;
    static POOLS: Mutex<(u32, Pools)> = Mutex::new((0, Vec::new()));
    // A lock held across `fork` by another thread would stay held in the child: the cache is
    // locked only here, for a lookup or a build, never while a pool works.
    let mut cache = POOLS.lock().map_err(|_| "the thread-pool cache is poisoned".to_string())?;
    let pid = std::process::id();
    if cache.0 != pid {
        std::mem::forget(std::mem::take(&mut cache.1));
        cache.0 = pid;
    }
    if let Some((_, p)) = cache.1.iter().find(|(n, _)| *n == threads) {
        return Ok(Arc::clone(p));
    }
    let pool =
        Arc::new(rayon::ThreadPoolBuilder::new().num_threads(threads).build().map_err(|e| e.to_string())?);
    cache.1.push((threads, Arc::clone(&pool)));
    Ok(pool)
}

/// Scenario `i` of a `rollouts` batch, read from Python; an error is named `scenarios[i]: …`.
pub(crate) fn read_scenario(py: Python<'_>, i: usize, item: &Bound<'_, PyAny>) -> PyResult<Scenario> {
    scenario(item)
        .map_err(|e| pyo3::exceptions::PyValueError::new_err(format!("scenarios[{i}]: {}", e.value(py))))
}

/// The output arrays of a `rollouts` call: `t` (B, T) and the ten fields of [`FIELDS`] (B, T, 3).
struct Outputs {
    t: Py<PyArray2<f64>>,
    fields: Vec<Py<PyArray3<f64>>>,
    /// T: the longest run's samples.
    t_max: usize,
}

impl Outputs {
    /// `numpy.empty`, not `zeros`: the runs write every element (their samples, then NaN past
    /// each run's end, [`Part::run_until`]) before Python sees the arrays, and zeroing them was a
    /// serial pass on the caller (≈ 0.4 ms for 64 runs of 0.25 s, a hundredth of the call on two
    /// threads).
    fn new(py: Python<'_>, b: usize, t_max: usize) -> PyResult<Self> {
        let empty = py.import("numpy")?.getattr("empty")?;
        let t = empty.call1(((b, t_max),))?.cast_into::<PyArray2<f64>>()?.unbind();
        let fields = (0..FIELDS.len())
            .map(|_| Ok(empty.call1(((b, t_max, 3),))?.cast_into::<PyArray3<f64>>()?.unbind()))
            .collect::<PyResult<_>>()?;
        Ok(Outputs { t, fields, t_max })
    }
}

thread_local! {
    /// Set while this thread reads a batch with helpers waiting on it ([`read_and_build`]): a
    /// `rollouts` called meanwhile (by Python code the reading runs, e.g. a finaliser) runs on
    /// this thread alone, since its helpers' jobs would queue behind the waiting ones.
    static READING: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Clears [`READING`] however the reading ends.
struct Reading;

impl Drop for Reading {
    fn drop(&mut self) {
        READING.set(false);
    }
}

/// One build per scenario of a batch, in its order.
type Builds = Vec<OnceLock<Result<Simulation, rafsmc_core::Error>>>;

/// Reads every scenario of `list` on the caller, which holds the GIL, while the helpers build each
/// one as soon as it is read; then allocates the outputs and builds what is left beside them.
/// Reading (≈ 17 µs a scenario) needs the GIL and stays on one thread; building (≈ 12 µs) hides
/// under it, where it used to follow it: ≈ 0.6 ms of a 64-run call on two threads. The first
/// unreadable scenario's error is returned, the helpers stopped. The caller waits for the helpers
/// with the GIL released: a helper waits for the reading, and the reading may wait for the GIL.
fn read_and_build(
    py: Python<'_>,
    helpers: Option<&rayon::ThreadPool>,
    list: &Bound<'_, PyList>,
) -> PyResult<(Builds, Outputs)> {
    let b = list.len();
    let scenarios: Vec<OnceLock<Scenario>> = (0..b).map(|_| OnceLock::new()).collect();
    let builds: Builds = (0..b).map(|_| OnceLock::new()).collect();
    let (next, failed) = (AtomicUsize::new(0), AtomicBool::new(false));
    // Takes the next scenario, waits until it is read, builds it; until none is left or the
    // reading failed.
    let build = || loop {
        let i = next.fetch_add(1, Ordering::Relaxed);
        if i >= b {
            return;
        }
        let mut waits = 0u32;
        let s = loop {
            if let Some(s) = scenarios[i].get() {
                break s;
            }
            if failed.load(Ordering::Acquire) {
                return;
            }
            // Yield while the reading keeps pace; sleep if it stalls (the GIL held elsewhere).
            waits += 1;
            if waits < 256 {
                std::thread::yield_now();
            } else {
                std::thread::sleep(std::time::Duration::from_micros(50));
            }
        };
        let _ = builds[i].set(s.build());
    };
    let read = |py: Python<'_>, list: &Bound<'_, PyList>| -> PyResult<Outputs> {
        let mut t_max = 0;
        for (i, item) in list.iter().enumerate() {
            let s = read_scenario(py, i, &item)?;
            // Every `log_every`-th sample, plus the final one at t = duration.
            t_max = t_max.max(s.sim.n_steps().div_ceil(s.sim.log_every as usize) + 1);
            let _ = scenarios[i].set(s);
        }
        Outputs::new(py, b, t_max)
    };
    let Some(pool) = helpers else {
        let out = read(py, list)?;
        py.detach(build);
        return Ok((builds, out));
    };
    let list = list.clone().unbind();
    let out = py.detach(|| {
        pool.in_place_scope(|scope| {
            for _ in 0..pool.current_num_threads() {
                scope.spawn(|_| build());
            }
            let out = Python::attach(|py| {
                READING.set(true);
                let _reading = Reading;
                read(py, list.bind(py))
            });
            match out {
                Ok(_) => build(),
                Err(_) => failed.store(true, Ordering::Release),
            }
            out
        })
    })?;
    Ok((builds, out))
}

/// Runs the scenarios of `list` on `threads` (0 = one per CPU) with the GIL released, each
/// writing its logged samples straight into its rows of numpy arrays (B, T, 3); rows past a
/// diverged run's end are NaN. Peak memory is the output arrays plus the simulations (≈ 24 KB
/// each). The runs go through the lane-batched loop (`rafsmc::batch`), several scenarios per core
/// at once; bit-identical to one-at-a-time runs whatever the thread count or batch. The caller
/// computes too, beside `threads - 1` helpers ([`on_threads`]): one thread is the caller alone.
/// The first bad scenario's error, as one by one would give: reading before building.
pub fn rollouts_into_arrays<'py>(
    py: Python<'py>,
    list: &Bound<'py, PyList>,
    threads: usize,
) -> PyResult<Bound<'py, PyDict>> {
    use numpy::PyArrayMethods;
    let b = list.len();
    let n_threads = match threads {
        _ if READING.get() => 1,
        0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
        n => n,
    };
    let helpers = match n_threads {
        1 => None,
        n => Some(thread_pool(n - 1).map_err(pyo3::exceptions::PyValueError::new_err)?),
    };
    let helpers = helpers.as_deref();
    let (mut builds, out) = read_and_build(py, helpers, list)?;
    let first_error = builds.iter().enumerate().find_map(|(i, r)| match r.get() {
        Some(Err(e)) => Some((i, e.clone())),
        _ => None,
    });
    if let Some((i, e)) = first_error {
        // Named as the reading names its errors (`read_scenario`).
        let err = PyErr::from(BindingError::from(e));
        return Err(pyo3::exceptions::PyValueError::new_err(format!("scenarios[{i}]: {}", err.value(py))));
    }
    let sims: Vec<&mut Simulation> = builds.iter_mut().filter_map(|r| r.get_mut()?.as_mut().ok()).collect();
    if sims.len() != b {
        return Err(pyo3::exceptions::PyRuntimeError::new_err("rollouts: a scenario was read but not built"));
    }
    let t_max = out.t_max;
    let t_arr = out.t.bind(py);
    let arrays: Vec<&Bound<'py, PyArray3<f64>>> = out.fields.iter().map(|a| a.bind(py)).collect();
    let outcomes = {
        let mut t_rw = t_arr.readwrite();
        let mut rws: Vec<_> = arrays.iter().map(|a| a.readwrite()).collect();
        // Each worker NaN-pads its own rows after its runs (`Part::run_until`), not a serial pass.
        let t_all =
            t_rw.as_slice_mut().map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?;
        let mut field_chunks: Vec<std::slice::ChunksMut<'_, f64>> = Vec::with_capacity(10);
        for rw in rws.iter_mut() {
            let all =
                rw.as_slice_mut().map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?;
            field_chunks.push(all.chunks_mut((t_max * 3).max(1)));
        }
        let mut slots: Vec<Slot<'_>> = Vec::with_capacity(b);
        for t in t_all.chunks_mut(t_max.max(1)).take(b) {
            let fields: [&mut [f64]; 10] =
                core::array::from_fn(|f| field_chunks[f].next().unwrap_or(&mut []));
            slots.push(Slot { t, fields });
        }
        // Chunks of one to four lane groups, at least eight chunks per thread where the batch
        // allows: inside a chunk a lane that finishes takes the chunk's next scenario. Alike
        // scenarios side by side (`lane_groups`), so that a lane group shares its law and
        // reference, and the groups dealt out to the chunks in turn, so that each chunk holds a
        // like share of the costlier laws. The outcomes go back to the caller's order below.
        let lanes = rafsmc::batch::Isa::detect().lanes();
        // One thread takes the batch as one chunk: chunks only balance workers (cut in four,
        // 64 mixed scenarios ran ≈ 2 % slower).
        let chunk = match n_threads {
            1 => b.max(1),
            n => (b / (8 * n)).clamp(lanes, 4 * lanes) / lanes * lanes,
        };
        let by_law = rafsmc::batch::lane_groups(&sims, lanes);
        let groups: Vec<&[usize]> = by_law.chunks(lanes).collect();
        let n_chunks = b.div_ceil(chunk).max(1);
        let mut chunks: Vec<Vec<usize>> = (0..n_chunks)
            .map(|c| groups.iter().skip(c).step_by(n_chunks).flat_map(|g| g.iter().copied()).collect())
            .collect();
        // Longest first on several threads, so that the last chunks taken are short (in
        // lane-groups order the fuzzy laws came last: 64 tracking runs of 1 s lost ≈ 5 % to the
        // wait for the last one).
        if n_threads > 1 {
            chunks.sort_by_key(|c| std::cmp::Reverse(c.iter().map(|&i| work_estimate(sims[i])).sum::<u64>()));
        }
        // On several threads each chunk also runs in spans of its steps, about 64 spans a thread
        // in all, taken span by span across the chunks (`run_batch_until`: a paused run keeps its
        // bits). The threads then finish within a span of each other, however far the estimate
        // above is off or a core is slowed: whole chunks (one lane group each for 64 runs) left
        // one thread alone for a chunk's last few milliseconds. A span costs ≈ 4 µs to take up,
        // so none is shorter than `MIN_SPAN` steps (≈ 1 ms of a lane group).
        const MIN_SPAN: usize = 1000;
        let longest = sims.iter().map(|s| s.n_steps()).max().unwrap_or(0);
        let spans = match n_threads {
            1 => 1,
            n => (64 * n).div_ceil(n_chunks).min(longest / MIN_SPAN).clamp(1, 16),
        };
        let mut pairs: Vec<_> = sims.into_iter().zip(slots.iter_mut()).map(Some).collect();
        let parts: Vec<Mutex<Part<'_, '_>>> = chunks
            .iter()
            .map(|c| {
                let (sims, slots): (Vec<_>, Vec<_>) = c.iter().filter_map(|&i| pairs[i].take()).unzip();
                let steps = sims.iter().map(|s| s.n_steps()).max().unwrap_or(0);
                let written = vec![0; sims.len()];
                Mutex::new(Part { sims, slots, written, steps, started: false })
            })
            .collect();
        // Job `j` is span `j / n_chunks` of chunk `j % n_chunks`: every chunk's first span, then
        // every chunk's second, … A span taken while its chunk's previous one still runs waits
        // for the chunk's lock; one taken out of turn finds its steps done (spans run "up to").
        py.detach(|| {
            on_threads(helpers, n_chunks * spans, |j| {
                let (c, span) = (j % n_chunks, j / n_chunks);
                let mut part = parts[c].lock().unwrap_or_else(PoisonError::into_inner);
                let stop = match span + 1 {
                    n if n == spans => usize::MAX,
                    n => (part.steps * n).div_ceil(spans),
                };
                part.run_until(stop);
            })
        });
        let mut outcomes: Vec<_> = parts
            .into_iter()
            .flat_map(|p| {
                let p = p.into_inner().unwrap_or_else(PoisonError::into_inner);
                p.sims
                    .iter()
                    .zip(p.written)
                    .map(|(sim, n)| (sim.outcome(), sim.metrics(), n))
                    .collect::<Vec<_>>()
            })
            .zip(chunks.concat())
            .collect();
        outcomes.sort_unstable_by_key(|(_, i)| *i);
        outcomes.into_iter().map(|(o, _)| o).collect::<Vec<_>>()
    };
    let d = PyDict::new(py);
    d.set_item("t", t_arr)?;
    for (name, a) in FIELDS.iter().zip(&arrays) {
        d.set_item(*name, a)?;
    }
    let n: Vec<i64> = outcomes.iter().map(|(_, _, written)| *written as i64).collect();
    d.set_item("n_samples", n.to_pyarray(py))?;
    let diverged: Vec<bool> = outcomes.iter().map(|(o, ..)| matches!(o, Outcome::Diverged { .. })).collect();
    d.set_item("diverged", diverged.to_pyarray(py))?;
    let metrics = PyDict::new(py);
    let pick: [(&str, fn(&rafsmc_core::Metrics) -> [f64; 3]); 8] = [
        ("iae", |m| m.iae),
        ("itae", |m| m.itae),
        ("iae_sum", |m| m.iae_sum),
        ("itae_sum", |m| m.itae_sum),
        ("ise", |m| m.ise),
        ("max_abs_e", |m| m.max_abs_e),
        ("rms_u", |m| m.rms_u),
        ("chattering", |m| m.chattering),
    ];
    for (name, f) in pick {
        let rows: Vec<[f64; 3]> = outcomes.iter().map(|(_, m, ..)| f(m)).collect();
        metrics.set_item(name, table(py, &rows))?;
    }
    d.set_item("metrics", metrics)?;
    Ok(d)
}
