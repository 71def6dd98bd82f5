//! Conversions between Python objects and the core's types. Inputs are copied, then checked:
//! every error names the argument (`q`, `tau`, `scenario`) and the bad value.
use nalgebra::Vector3;
use numpy::{PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rafsmc_core::Scenario;
use serde::Serialize;

/// Copies a length-3 float vector out of any array-like, rejecting other shapes and non-finite values.
pub fn vec3(field: &str, obj: &Bound<'_, PyAny>) -> PyResult<Vector3<f64>> {
    let v = vecn(field, obj, 3)?;
    Ok(Vector3::new(v[0], v[1], v[2]))
}

/// Copies a length-`n` float vector out of any array-like; errors name `field` and the expected
/// shape, or the element that is not finite.
pub fn vecn(field: &str, obj: &Bound<'_, PyAny>, n: usize) -> PyResult<Vec<f64>> {
    let arr = match obj.cast::<PyArrayDyn<f64>>() {
        Ok(a) => a.clone(),
        Err(_) => {
            let np = obj.py().import("numpy")?;
            let converted = np.call_method1("asarray", (obj, "float64")).map_err(|_| {
                PyTypeError::new_err(format!(
                    "{field} must be an array of {n} floats, got {}",
                    type_name(obj)
                ))
            })?;
            converted
                .cast_into::<PyArrayDyn<f64>>()
                .map_err(|_| PyTypeError::new_err(format!("{field} must be an array of {n} floats")))?
        }
    };
    if arr.shape() != [n] {
        return Err(PyValueError::new_err(format!("{field} must have shape ({n},), got {:?}", arr.shape())));
    }
    let v = arr.to_vec().map_err(|e| PyValueError::new_err(format!("{field}: {e}")))?;
    for (i, x) in v.iter().enumerate() {
        if !x.is_finite() {
            return Err(PyValueError::new_err(format!("{field}[{i}] = {x}: must be finite")));
        }
    }
    Ok(v)
}

fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "?".into())
}

/// A validated [`Scenario`] from a dict (or any mapping pythonize accepts). Unknown keys and bad
/// values are `ValueError`s naming the key or field.
pub fn scenario(obj: &Bound<'_, PyAny>) -> PyResult<Scenario> {
    if !obj.is_instance_of::<PyDict>() {
        return Err(PyTypeError::new_err(format!("scenario must be a dict, got {}", type_name(obj))));
    }
    let mut s: Scenario = match crate::plain::from_plain(obj) {
        Ok(s) => s,
        Err(_) => {
            // Bounded before pythonize, which recurses once per level (see `crate::nesting`).
            crate::nesting::check(obj, "scenario")?;
            general::<Scenario>(obj, "scenario").map_err(|e| {
                // A tagged section (controller, reference, initial) loses the field path inside
                // serde; the JSON reader re-reads it key by key to name the field.
                match pythonize::depythonize::<serde_json::Value>(obj)
                    .map(rafsmc::scenario_io::from_json_value)
                {
                    Ok(Err(rafsmc::Error::Parse { message, .. })) => {
                        PyValueError::new_err(format!("invalid scenario.{message}"))
                    }
                    _ => e,
                }
            })?
        }
    };
    rafsmc::scenario_io::read_fuzzy_files(&mut s, std::path::Path::new("."))
        .map_err(crate::error::BindingError::from)?;
    s.validate().map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok(s)
}

/// Deserialises `obj`, naming the path of the offending key in the error (`scenario.sim.dt: …`).
/// Plain data is read by [`crate::plain`]; anything else, and anything invalid, by pythonize,
/// after [`crate::nesting::check`] (nothing nested deeper than 128 levels reaches it).
pub fn depythonize_at<T: serde::de::DeserializeOwned>(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<T> {
    if let Ok(value) = crate::plain::from_plain(obj) {
        return Ok(value);
    }
    crate::nesting::check(obj, what)?;
    general(obj, what)
}

/// pythonize's reading of an object whose nesting has been checked.
fn general<T: serde::de::DeserializeOwned>(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<T> {
    let mut de = pythonize::Depythonizer::from_object(obj);
    serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let path = e.path().to_string();
        let at = if path == "." { what.to_string() } else { format!("{what}.{path}") };
        PyValueError::new_err(format!("invalid {at}: {}", e.inner()))
    })
}

/// Any serde value as plain Python objects (dicts, lists, floats).
pub fn to_py<'py, T: Serialize>(py: Python<'py>, value: &T) -> PyResult<Bound<'py, PyAny>> {
    pythonize::pythonize(py, value).map_err(|e| PyValueError::new_err(e.to_string()))
}
