//! `rafsmc_rs.Arm`: the rigid arm model (B, C, g, forward dynamics) with numpy in and out.
use numpy::{PyArray1, PyArray2, ToPyArray};
use pyo3::prelude::*;
use rafsmc_core::model::arm::ArmParams;
use rafsmc_core::{Arm, Dynamics};

use crate::convert::{to_py, vec3};
use crate::error::BindingError;

/// The 3-DOF planar arm of the paper. `Arm(params=None)`: the nominal paper arm, or a dict with
/// the keys of `paper_arm()`.
#[pyclass(name = "Arm", module = "rafsmc_rs", frozen)]
pub struct PyArm {
    arm: Arm,
}

fn mat<'py>(py: Python<'py>, m: &nalgebra::Matrix3<f64>) -> Bound<'py, PyArray2<f64>> {
    let rows: Vec<Vec<f64>> = (0..3).map(|i| (0..3).map(|j| m[(i, j)]).collect()).collect();
    PyArray2::from_vec2(py, &rows).expect("3x3 rows are rectangular")
}

fn vec<'py>(py: Python<'py>, v: &nalgebra::Vector3<f64>) -> Bound<'py, PyArray1<f64>> {
    v.as_slice().to_pyarray(py)
}

#[pymethods]
impl PyArm {
    #[new]
    #[pyo3(signature = (params = None))]
    fn new(params: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let p = match params {
            None => ArmParams::paper(),
            Some(obj) => crate::convert::depythonize_at::<ArmParams>(obj, "params")?,
        };
        Ok(PyArm { arm: Arm::new(p).map_err(BindingError::from)? })
    }

    /// The parameters as a dict.
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, self.arm.params())
    }

    /// Inertia matrix B(q) [kg·m²], shape (3, 3).
    fn mass_matrix<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        Ok(mat(py, &self.arm.mass_matrix(&vec3("q", q)?)))
    }

    /// Coriolis matrix C(q, q̇) [kg·m²/s], shape (3, 3).
    fn coriolis_matrix<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        Ok(mat(py, &self.arm.coriolis_matrix(&vec3("q", q)?, &vec3("qd", qd)?)))
    }

    /// Gravity torque g(q) [N·m], shape (3,).
    fn gravity<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(vec(py, &self.arm.gravity(&vec3("q", q)?)))
    }

    /// Bias torque C(q, q̇) q̇ + g(q) [N·m], shape (3,).
    fn bias<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(vec(py, &self.arm.bias(&vec3("q", q)?, &vec3("qd", qd)?)))
    }

    /// Inverse dynamics B q̈ + C q̇ + g [N·m], shape (3,).
    fn inverse_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        qdd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(vec(py, &self.arm.inverse_dynamics(&vec3("q", q)?, &vec3("qd", qd)?, &vec3("qdd", qdd)?)))
    }

    /// Forward dynamics q̈ = B⁻¹(τ − C q̇ − g) [rad/s²] of the rigid arm (no friction, no disturbance).
    fn forward_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let acc = self
            .arm
            .forward_dynamics(&vec3("q", q)?, &vec3("qd", qd)?, &vec3("tau", tau)?)
            .map_err(BindingError::from)?;
        Ok(vec(py, &acc))
    }

    fn __repr__(&self) -> String {
        let p = self.arm.params();
        format!(
            "Arm(link_mass={:?}, link_length={:?}, com_distance={:?})",
            p.link_mass, p.link_length, p.com_distance
        )
    }
}
