//! The one bridge from rafsmc's errors to Python exceptions.
//!
//! Bad values (a field out of range, an unknown id or key, a wrong size) are `ValueError`;
//! stepping a finished simulation is `RuntimeError`; file problems are `OSError`.
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyValueError};
use pyo3::PyErr;

/// Any rafsmc error on its way to Python.
pub struct BindingError(rafsmc::Error);

impl From<rafsmc::Error> for BindingError {
    fn from(e: rafsmc::Error) -> Self {
        BindingError(e)
    }
}

impl From<rafsmc_core::Error> for BindingError {
    fn from(e: rafsmc_core::Error) -> Self {
        BindingError(rafsmc::Error::Core(e))
    }
}

impl From<BindingError> for PyErr {
    fn from(BindingError(e): BindingError) -> PyErr {
        let msg = e.to_string();
        match e {
            rafsmc::Error::Core(rafsmc_core::Error::Finished { .. }) => PyRuntimeError::new_err(msg),
            rafsmc::Error::Io { .. } => PyOSError::new_err(msg),
            _ => PyValueError::new_err(msg),
        }
    }
}
