//! `rafsmc_rs.FuzzySystem`: the paper's three fuzzy systems (or one loaded from a dict).
use numpy::{PyArray1, PyArray2, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods, ToPyArray};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use rafsmc_core::fuzzy::{PaperSystem, SlopeRule};

use crate::convert::to_py;
use crate::error::BindingError;

/// A two-input 7×7 Mamdani system with center-average defuzzification.
#[pyclass(name = "FuzzySystem", module = "rafsmc_rs", frozen)]
pub struct PyFuzzySystem {
    fis: PaperSystem,
}

#[pymethods]
impl PyFuzzySystem {
    /// The FSMC of Table 1 on normalised inputs s/Ns, ṡ/Nṡ ∈ [−1, 1]; output in [−1, 1].
    #[staticmethod]
    fn fsmc() -> Self {
        PyFuzzySystem { fis: PaperSystem::fsmc() }
    }

    /// The gain supervisor: inputs e [rad], ė [rad/s] on ±0.05, output K ∈ [kmin, kmax].
    #[staticmethod]
    fn gain_tuner(kmin: f64, kmax: f64) -> PyResult<Self> {
        Ok(PyFuzzySystem { fis: PaperSystem::gain_tuner(kmin, kmax).map_err(BindingError::from)? })
    }

    /// The slope supervisor: output Λ ∈ [lmin, lmax]; rule "shrink" (default) or "grow".
    #[staticmethod]
    #[pyo3(signature = (lmin, lmax, rule = "shrink"))]
    fn slope_tuner(lmin: f64, lmax: f64, rule: &str) -> PyResult<Self> {
        let rule = SlopeRule::from_name(rule).map_err(BindingError::from)?;
        Ok(PyFuzzySystem { fis: PaperSystem::slope_tuner(lmin, lmax, rule).map_err(BindingError::from)? })
    }

    /// A system from its dict form (see `to_dict()`).
    #[staticmethod]
    fn from_dict(obj: &Bound<'_, PyAny>) -> PyResult<Self> {
        let fis: PaperSystem = crate::convert::depythonize_at(obj, "fuzzy")?;
        Ok(PyFuzzySystem { fis })
    }

    /// The definition as a dict (variables, table, t-norm, defuzzifier, default).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.fis)
    }

    /// The crisp output at (x1, x2). NaN inputs raise ValueError.
    fn evaluate(&self, x1: f64, x2: f64) -> PyResult<f64> {
        Ok(self.fis.try_evaluate(x1, x2).map_err(BindingError::from)?)
    }

    /// Element-wise evaluation of two arrays of the same shape; returns an array of that shape.
    /// NaN inputs give the system's default value.
    fn evaluate_many<'py>(
        &self,
        py: Python<'py>,
        x1: &Bound<'py, PyAny>,
        x2: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let np = py.import("numpy")?;
        let a = np.call_method1("ascontiguousarray", (x1, "float64"))?.cast_into::<PyArrayDyn<f64>>()?;
        let b = np.call_method1("ascontiguousarray", (x2, "float64"))?.cast_into::<PyArrayDyn<f64>>()?;
        if a.shape() != b.shape() {
            return Err(PyValueError::new_err(format!(
                "x1 and x2 must have the same shape, got {:?} and {:?}",
                a.shape(),
                b.shape()
            )));
        }
        let shape = a.shape().to_vec();
        let (va, vb) = (a.to_vec()?, b.to_vec()?);
        let fis = &self.fis;
        let out: Vec<f64> = py.detach(|| va.iter().zip(&vb).map(|(&p, &q)| fis.evaluate(p, q)).collect());
        out.to_pyarray(py).reshape(shape)
    }

    /// The control surface on an n1 × n2 grid over both input ranges: `(x1, x2, y)` with
    /// `y[j, i] = f(x1[i], x2[j])`, shape (n2, n1).
    #[pyo3(signature = (n1 = 41, n2 = 41))]
    #[allow(clippy::type_complexity)]
    fn surface<'py>(
        &self,
        py: Python<'py>,
        n1: usize,
        n2: usize,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>, Bound<'py, PyArray2<f64>>)> {
        let (a, b, y) = self.fis.surface(n1, n2).map_err(BindingError::from)?;
        let y = y.to_pyarray(py).reshape([n2, n1])?;
        Ok((a.to_pyarray(py), b.to_pyarray(py), y))
    }

    /// `(min, max)` of the two inputs and the output.
    fn ranges(&self) -> [(f64, f64); 3] {
        let r = |lo: f64, hi: f64| (lo, hi);
        [
            r(self.fis.input1().min(), self.fis.input1().max()),
            r(self.fis.input2().min(), self.fis.input2().max()),
            r(self.fis.output().min(), self.fis.output().max()),
        ]
    }
}
