//! The Python module `rafsmc_rs._rafsmc_rs`: the whole core behind numpy, the GIL released for
//! simulation and batches. Errors cross the boundary only through [`error::BindingError`].
#![forbid(unsafe_code)]

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyList;
use rafsmc_core::model::arm::ArmParams;
use rafsmc_core::{ControllerConfig, Scenario};

mod arm;
mod convert;
mod env;
mod env_workers;
mod error;
mod fuzzy;
mod nesting;
mod plain;
mod simulation;

use error::BindingError;

/// The paper's scenario `experiment` × `controller` as a plain dict (SPEC B2).
#[pyfunction]
fn paper_scenario<'py>(py: Python<'py>, experiment: &str, controller: &str) -> PyResult<Bound<'py, PyAny>> {
    let s = Scenario::paper(experiment, controller).map_err(BindingError::from)?;
    convert::to_py(py, &s)
}

/// The paper's arm parameters as a dict; `link3_changed=True` gives link 3 after the onset.
#[pyfunction]
#[pyo3(signature = (link3_changed = false))]
fn paper_arm(py: Python<'_>, link3_changed: bool) -> PyResult<Bound<'_, PyAny>> {
    let p = if link3_changed { ArmParams::paper_link3_changed() } else { ArmParams::paper() };
    convert::to_py(py, &p)
}

/// Runs every scenario in parallel in Rust with the GIL released. Returns a dict of stacked numpy
/// arrays: `t` (B, T), `q, qd, q_ref, qd_ref, e, s, u, k, lam, d_est` (B, T, 3), `n_samples` (B,),
/// `diverged` (B,), `metrics` (dict of (B, 3)). Runs shorter than T (diverged) are NaN-padded.
/// Results are bit-identical whatever `threads` is: the number of threads, the calling one
/// included (None: one per CPU; 1: the caller alone).
#[pyfunction]
#[pyo3(signature = (scenarios, threads = None))]
fn rollouts<'py>(
    py: Python<'py>,
    scenarios: &Bound<'py, PyAny>,
    threads: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
    let list = scenarios
        .cast::<PyList>()
        .map_err(|_| pyo3::exceptions::PyTypeError::new_err("scenarios must be a list of dicts"))?;
    let n_threads = match threads {
        None => Ok(0),
        Some(t) if t.is_none() => Ok(0),
        Some(t) => match t.extract::<i64>() {
            Ok(t) if t >= 1 => Ok(t as usize),
            Ok(t) => Err(PyValueError::new_err(format!("threads = {t}: must be >= 1 or None"))),
            Err(_) => Err(pyo3::exceptions::PyTypeError::new_err(format!(
                "threads must be an int or None, got {t}"
            ))),
        },
    };
    match n_threads {
        Ok(n) => simulation::rollouts_into_arrays(py, list, n),
        // A bad scenario is reported before a bad `threads`, as the scenarios are read first.
        Err(e) => {
            for (i, item) in list.iter().enumerate() {
                simulation::read_scenario(py, i, &item)?;
            }
            Err(e)
        }
    }
}

/// The scenario in a TOML or JSON file (`.json` by extension, TOML otherwise) as a dict, with every
/// default filled in and every field checked: a bad value raises `ValueError` naming the field, an
/// unreadable file `OSError` naming the path.
#[pyfunction]
fn load_scenario<'py>(py: Python<'py>, path: std::path::PathBuf) -> PyResult<Bound<'py, PyAny>> {
    let s = rafsmc::scenario_io::read(&path).map_err(BindingError::from)?;
    convert::to_py(py, &s)
}

/// Writes a valid MCAP file `output` from a truncated or damaged log `input` (everything up to
/// its last whole chunk); returns a dict: `messages`, `samples`, `t_last` [s], `problem` (None when
/// the input was complete).
#[pyfunction]
fn recover_log<'py>(
    py: Python<'py>,
    input: std::path::PathBuf,
    output: std::path::PathBuf,
) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
    let r = py.detach(|| rafsmc::log::recover(&input, &output)).map_err(BindingError::from)?;
    let d = pyo3::types::PyDict::new(py);
    d.set_item("messages", r.messages)?;
    d.set_item("samples", r.samples)?;
    d.set_item("t_last", r.t_last)?;
    d.set_item("problem", r.problem)?;
    Ok(d)
}

/// Reads an MCAP log written by this library back into a `Run` (its `scenario` from the metadata).
/// A log cut short by a crash is read up to its last whole chunk, with a `RuntimeWarning` that
/// gives the recovered time span.
#[pyfunction]
fn read_log(py: Python<'_>, path: std::path::PathBuf) -> PyResult<simulation::PyRun> {
    let logged = py.detach(|| rafsmc::log::read_log(&path)).map_err(BindingError::from)?;
    if let Some(rec) = &logged.recovery {
        let category = py.get_type::<pyo3::exceptions::PyRuntimeWarning>();
        let text = format!("{}: {rec}", path.display());
        PyErr::warn(py, &category, &std::ffi::CString::new(text).unwrap_or_default(), 1)?;
    }
    let result = rafsmc_core::sim::RunResult {
        trajectory: logged.trajectory,
        metrics: logged.metrics.unwrap_or_default(),
        outcome: logged.outcome.unwrap_or(rafsmc_core::Outcome::Running),
    };
    simulation::PyRun::from_result(py, result, &logged.scenario)
}

#[pymodule]
fn _rafsmc_rs(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("CONTROLLERS", pyo3::types::PyTuple::new(m.py(), ControllerConfig::PAPER_IDS)?)?;
    m.add_function(wrap_pyfunction!(paper_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(paper_arm, m)?)?;
    m.add_function(wrap_pyfunction!(load_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(rollouts, m)?)?;
    m.add_function(wrap_pyfunction!(read_log, m)?)?;
    m.add_function(wrap_pyfunction!(recover_log, m)?)?;
    m.add_function(wrap_pyfunction!(nesting::check_nesting, m)?)?;
    m.add_class::<arm::PyArm>()?;
    m.add_class::<fuzzy::PyFuzzySystem>()?;
    m.add_class::<simulation::PySimulation>()?;
    m.add_class::<simulation::PyRun>()?;
    m.add_class::<env::PyEnvCore>()?;
    Ok(())
}
