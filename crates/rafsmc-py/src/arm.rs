//! `rafsmc_rs.Arm`: a rigid arm model — the paper's 3R arm, or any serial arm read from a URDF —
//! with numpy in and out (`(n,)` vectors, `(n, n)` matrices).
use std::path::PathBuf;

use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rafsmc::urdf::UrdfOptions;
use rafsmc_core::model::arm::ArmParams;
use rafsmc_core::model::chain::{Chain, Pose};
use rafsmc_core::{Arm, Dynamics};

use crate::convert::{to_py, vec3, vecn};
use crate::error::BindingError;

enum Model {
    /// The paper's arm, closed form; `chain` is its geometry for the kinematics.
    Paper { arm: Arm, chain: Box<Chain<3>> },
    /// An arm from a URDF.
    Urdf(rafsmc::arm::Arm),
}

/// A rigid arm model. `Arm(params=None)`: the paper's 3-DOF planar arm (a dict with the keys of
/// `paper_arm()` changes its parameters); `Arm.from_urdf(path, *, tip=None, armature=None,
/// gravity=None)` / `Arm.from_urdf_str(text, …)`: any serial arm of 1 to 8 joints from a URDF.
#[pyclass(name = "Arm", module = "rafsmc_rs", frozen)]
pub struct PyArm {
    model: Model,
}

fn vec_out<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, v)
}

fn mat_out<'py>(
    py: Python<'py>,
    rows: usize,
    cols: usize,
    at: impl Fn(usize, usize) -> f64,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let data: Vec<f64> = (0..rows * cols).map(|k| at(k / cols, k % cols)).collect();
    PyArray1::from_vec(py, data).reshape([rows, cols])
}

fn pose_out<'py>(py: Python<'py>, p: &Pose) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let m = p.matrix();
    mat_out(py, 4, 4, |i, j| m[i][j])
}

fn v3(v: &nalgebra::Vector3<f64>) -> [f64; 3] {
    [v[0], v[1], v[2]]
}

const PAPER_JOINTS: [&str; 3] = ["joint1", "joint2", "joint3"];
const PAPER_LINKS: [&str; 5] = ["base", "link1", "link2", "link3", "tool"];

impl PyArm {
    fn paper_model(p: ArmParams) -> PyResult<Model> {
        let arm = Arm::new(p).map_err(BindingError::from)?;
        // The kinematics do not depend on the gear ratios.
        let geometry = ArmParams { gear_ratio: [1.0; 3], ..p };
        let chain = Chain::<3>::new(&geometry.chain_config().map_err(BindingError::from)?)
            .map_err(BindingError::from)?;
        Ok(Model::Paper { arm, chain: Box::new(chain) })
    }

    fn urdf(
        reader: impl FnOnce(&UrdfOptions) -> Result<rafsmc::arm::Arm, rafsmc::Error>,
        tip: Option<String>,
        armature: Option<Vec<f64>>,
        gravity: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let gravity = gravity.map(|g| vec3("gravity", g).map(|v| v3(&v))).transpose()?;
        let options = UrdfOptions { tip, armature, gravity };
        Ok(PyArm { model: Model::Urdf(reader(&options).map_err(BindingError::from)?) })
    }

    fn input(&self, name: &str, v: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
        vecn(name, v, self.dof())
    }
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
        Ok(PyArm { model: Self::paper_model(p)? })
    }

    /// An arm from a URDF file. `tip`: the link where the chain ends (default: where the moving
    /// joints end, if they form one chain); `armature`: reflected rotor inertia per joint;
    /// `gravity`: in the root link's frame, default `[0, 0, -9.81]` [m/s²].
    #[staticmethod]
    #[pyo3(signature = (path, *, tip = None, armature = None, gravity = None))]
    fn from_urdf(
        path: PathBuf,
        tip: Option<String>,
        armature: Option<Vec<f64>>,
        gravity: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        Self::urdf(|o| rafsmc::arm::Arm::from_urdf_with(&path, o), tip, armature, gravity)
    }

    /// An arm from URDF text (errors name the file `<text>`); options as `from_urdf`.
    #[staticmethod]
    #[pyo3(signature = (text, *, tip = None, armature = None, gravity = None))]
    fn from_urdf_str(
        text: &str,
        tip: Option<String>,
        armature: Option<Vec<f64>>,
        gravity: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        Self::urdf(|o| rafsmc::arm::Arm::from_urdf_str_with(text, o), tip, armature, gravity)
    }

    /// Number of joints.
    #[getter]
    fn dof(&self) -> usize {
        match &self.model {
            Model::Paper { .. } => 3,
            Model::Urdf(a) => a.dof(),
        }
    }

    /// The chain's root link ("base" for the paper's arm).
    #[getter]
    fn root(&self) -> String {
        match &self.model {
            Model::Paper { .. } => PAPER_LINKS[0].into(),
            Model::Urdf(a) => a.root_and_tip().0.into(),
        }
    }

    /// The chain's tip link, whose frame is the tool frame of `jacobian` ("tool" for the paper's arm).
    #[getter]
    fn tip(&self) -> String {
        match &self.model {
            Model::Paper { .. } => PAPER_LINKS[4].into(),
            Model::Urdf(a) => a.root_and_tip().1.into(),
        }
    }

    /// The moving joints' names, root to tip.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        match &self.model {
            Model::Paper { .. } => PAPER_JOINTS.iter().map(|s| s.to_string()).collect(),
            Model::Urdf(a) => a.joints().iter().map(|j| j.name.clone()).collect(),
        }
    }

    /// Every link's name (the keys of `forward_kinematics`).
    #[getter]
    fn link_names(&self) -> Vec<String> {
        match &self.model {
            Model::Paper { .. } => PAPER_LINKS.iter().map(|s| s.to_string()).collect(),
            Model::Urdf(a) => a.links().iter().map(|l| l.name.clone()).collect(),
        }
    }

    /// The parameters as a dict (the paper's arm), or None (a URDF arm).
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        match &self.model {
            Model::Paper { arm, .. } => Ok(Some(to_py(py, arm.params())?)),
            Model::Urdf(_) => Ok(None),
        }
    }

    /// Joint limits from the URDF: `position` (n, 2) [rad | m], `velocity` (n,), `effort` (n,);
    /// `inf` where the file gives none (and everywhere for the paper's arm).
    fn limits<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let n = self.dof();
        let l: Vec<rafsmc::urdf::JointLimits> = match &self.model {
            Model::Paper { .. } => {
                let inf = f64::INFINITY;
                vec![rafsmc::urdf::JointLimits { lower: -inf, upper: inf, velocity: inf, effort: inf }; 3]
            }
            Model::Urdf(a) => a.joints().iter().map(|j| j.limits).collect(),
        };
        let d = PyDict::new(py);
        d.set_item("position", mat_out(py, n, 2, |i, j| if j == 0 { l[i].lower } else { l[i].upper })?)?;
        d.set_item("velocity", vec_out(py, &l.iter().map(|x| x.velocity).collect::<Vec<_>>()))?;
        d.set_item("effort", vec_out(py, &l.iter().map(|x| x.effort).collect::<Vec<_>>()))?;
        Ok(d)
    }

    /// Joint friction from the URDF's `<dynamics>`: `damping` (n,) [N·m·s/rad], `coulomb` (n,)
    /// [N·m] (zeros for the paper's arm, whose friction is the plant's).
    fn friction<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let (damping, coulomb): (Vec<f64>, Vec<f64>) = match &self.model {
            Model::Paper { .. } => (vec![0.0; 3], vec![0.0; 3]),
            Model::Urdf(a) => a.joints().iter().map(|j| (j.damping, j.friction)).unzip(),
        };
        let d = PyDict::new(py);
        d.set_item("damping", vec_out(py, &damping))?;
        d.set_item("coulomb", vec_out(py, &coulomb))?;
        Ok(d)
    }

    /// Inertia matrix M(q) [kg·m²], shape (n, n).
    fn mass_matrix<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = self.input("q", q)?;
        match &self.model {
            Model::Paper { arm, .. } => {
                let m = arm.mass_matrix(&nalgebra::Vector3::from_column_slice(&q));
                mat_out(py, 3, 3, |i, j| m[(i, j)])
            }
            Model::Urdf(a) => {
                let m = a.mass_matrix(&q).map_err(BindingError::from)?;
                mat_out(py, m.nrows(), m.ncols(), |i, j| m[(i, j)])
            }
        }
    }

    /// Coriolis matrix C(q, q̇) [kg·m²/s] from Christoffel symbols, shape (n, n).
    fn coriolis_matrix<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (q, qd) = (self.input("q", q)?, self.input("qd", qd)?);
        match &self.model {
            Model::Paper { arm, .. } => {
                let c = arm.coriolis_matrix(
                    &nalgebra::Vector3::from_column_slice(&q),
                    &nalgebra::Vector3::from_column_slice(&qd),
                );
                mat_out(py, 3, 3, |i, j| c[(i, j)])
            }
            Model::Urdf(a) => {
                let c = a.coriolis_matrix(&q, &qd).map_err(BindingError::from)?;
                mat_out(py, c.nrows(), c.ncols(), |i, j| c[(i, j)])
            }
        }
    }

    /// Gravity torque g(q) [N·m], shape (n,).
    fn gravity<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let q = self.input("q", q)?;
        Ok(vec_out(
            py,
            &match &self.model {
                Model::Paper { arm, .. } => {
                    arm.gravity(&nalgebra::Vector3::from_column_slice(&q)).as_slice().to_vec()
                }
                Model::Urdf(a) => a.gravity(&q).map_err(BindingError::from)?.as_slice().to_vec(),
            },
        ))
    }

    /// Bias torque C(q, q̇) q̇ + g(q) [N·m], shape (n,).
    fn bias<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (q, qd) = (self.input("q", q)?, self.input("qd", qd)?);
        Ok(vec_out(
            py,
            &match &self.model {
                Model::Paper { arm, .. } => arm
                    .bias(
                        &nalgebra::Vector3::from_column_slice(&q),
                        &nalgebra::Vector3::from_column_slice(&qd),
                    )
                    .as_slice()
                    .to_vec(),
                Model::Urdf(a) => a.bias(&q, &qd).map_err(BindingError::from)?.as_slice().to_vec(),
            },
        ))
    }

    /// Inverse dynamics M q̈ + C q̇ + g [N·m], shape (n,).
    fn inverse_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        qdd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (q, qd, qdd) = (self.input("q", q)?, self.input("qd", qd)?, self.input("qdd", qdd)?);
        Ok(vec_out(
            py,
            &match &self.model {
                Model::Paper { arm, .. } => {
                    let v = |x: &[f64]| nalgebra::Vector3::from_column_slice(x);
                    arm.inverse_dynamics(&v(&q), &v(&qd), &v(&qdd)).as_slice().to_vec()
                }
                Model::Urdf(a) => {
                    a.inverse_dynamics(&q, &qd, &qdd).map_err(BindingError::from)?.as_slice().to_vec()
                }
            },
        ))
    }

    /// Forward dynamics q̈ = M⁻¹(τ − C q̇ − g) [rad/s²] of the rigid arm (no friction, no
    /// disturbance), shape (n,).
    fn forward_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (q, qd, tau) = (self.input("q", q)?, self.input("qd", qd)?, self.input("tau", tau)?);
        Ok(vec_out(
            py,
            &match &self.model {
                Model::Paper { arm, .. } => {
                    let v = |x: &[f64]| nalgebra::Vector3::from_column_slice(x);
                    arm.forward_dynamics(&v(&q), &v(&qd), &v(&tau))
                        .map_err(BindingError::from)?
                        .as_slice()
                        .to_vec()
                }
                Model::Urdf(a) => {
                    a.forward_dynamics(&q, &qd, &tau).map_err(BindingError::from)?.as_slice().to_vec()
                }
            },
        ))
    }

    /// Every link's pose in the base frame at `q`: a dict link name → 4×4 homogeneous matrix.
    fn forward_kinematics<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let q = self.input("q", q)?;
        let poses: Vec<(String, Pose)> = match &self.model {
            Model::Paper { chain, .. } => {
                let qv = nalgebra::Vector3::from_column_slice(&q);
                let links = chain.link_poses(&qv);
                let mut all = vec![(PAPER_LINKS[0].to_string(), Pose::IDENTITY)];
                all.extend(links.iter().enumerate().map(|(i, p)| (PAPER_LINKS[i + 1].to_string(), *p)));
                all.push((PAPER_LINKS[4].to_string(), chain.tool_pose(&qv)));
                all
            }
            Model::Urdf(a) => a
                .forward_kinematics(&q)
                .map_err(BindingError::from)?
                .into_iter()
                .map(|l| (l.name, l.pose))
                .collect(),
        };
        let d = PyDict::new(py);
        for (name, pose) in poses {
            d.set_item(name, pose_out(py, &pose)?)?;
        }
        Ok(d)
    }

    /// The tool's geometric Jacobian at `q`, shape (6, n), in the base frame, linear rows first
    /// (the tip link's frame for a URDF arm, the end of link 3 for the paper's).
    fn jacobian<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = self.input("q", q)?;
        match &self.model {
            Model::Paper { chain, .. } => {
                let j = chain.jacobian(&nalgebra::Vector3::from_column_slice(&q));
                mat_out(py, 6, 3, |r, c| j[(r, c)])
            }
            Model::Urdf(a) => {
                let j = a.jacobian(&q).map_err(BindingError::from)?;
                mat_out(py, 6, j.ncols(), |r, c| j[(r, c)])
            }
        }
    }

    fn __repr__(&self) -> String {
        match &self.model {
            Model::Paper { arm, .. } => {
                let p = arm.params();
                format!(
                    "Arm(link_mass={:?}, link_length={:?}, com_distance={:?})",
                    p.link_mass, p.link_length, p.com_distance
                )
            }
            Model::Urdf(a) => {
                let (root, tip) = a.root_and_tip();
                format!(
                    "Arm.from_urdf(robot={:?}, dof={}, root={root:?}, tip={tip:?})",
                    a.robot_name(),
                    a.dof()
                )
            }
        }
    }
}
