//! [`Arm`]: your own arm — a serial manipulator read from a URDF, its size known at run time (1 to
//! [`MAX_JOINTS`] joints), over the core's const-generic [`Chain<N>`].
//!
//! ```no_run
//! use rafsmc::arm::Arm;
//! let arm = Arm::from_urdf("ur5.urdf")?;
//! let q = vec![0.0; arm.dof()];
//! let m = arm.mass_matrix(&q)?; // M(q) [kg·m²], 6 × 6
//! assert_eq!(m.nrows(), 6);
//! # Ok::<(), rafsmc::Error>(())
//! ```
use std::path::Path;

use nalgebra::{DMatrix, DVector, SVector};
use rafsmc_core::model::chain::{Chain, ChainConfig, JointConfig, Pose, MAX_JOINTS};

use crate::error::Error;
use crate::urdf::{self, JointInfo, LinkInfo, UrdfChain, UrdfOptions};

/// The chain's operations on slices, whatever its `N`.
trait DynChain: Send + Sync + std::fmt::Debug {
    fn mass_matrix(&self, q: &[f64]) -> DMatrix<f64>;
    fn coriolis_matrix(&self, q: &[f64], qd: &[f64]) -> DMatrix<f64>;
    fn inverse_dynamics(&self, q: &[f64], qd: &[f64], qdd: &[f64]) -> DVector<f64>;
    fn forward_dynamics(
        &self,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
    ) -> Result<DVector<f64>, rafsmc_core::Error>;
    fn body_poses(&self, q: &[f64]) -> Vec<Pose>;
    fn tool_pose(&self, q: &[f64]) -> Pose;
    fn jacobian(&self, q: &[f64]) -> DMatrix<f64>;
    fn energy(&self, q: &[f64], qd: &[f64]) -> (f64, f64);
}

fn sv<const N: usize>(x: &[f64]) -> SVector<f64, N> {
    SVector::from_column_slice(x)
}

impl<const N: usize> DynChain for Chain<N> {
    fn mass_matrix(&self, q: &[f64]) -> DMatrix<f64> {
        let m = Chain::mass_matrix(self, &sv(q));
        DMatrix::from_column_slice(N, N, m.as_slice())
    }
    fn coriolis_matrix(&self, q: &[f64], qd: &[f64]) -> DMatrix<f64> {
        let c = Chain::coriolis_matrix(self, &sv(q), &sv(qd));
        DMatrix::from_column_slice(N, N, c.as_slice())
    }
    fn inverse_dynamics(&self, q: &[f64], qd: &[f64], qdd: &[f64]) -> DVector<f64> {
        DVector::from_column_slice(Chain::inverse_dynamics(self, &sv(q), &sv(qd), &sv(qdd)).as_slice())
    }
    fn forward_dynamics(
        &self,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
    ) -> Result<DVector<f64>, rafsmc_core::Error> {
        Ok(DVector::from_column_slice(Chain::forward_dynamics(self, &sv(q), &sv(qd), &sv(tau))?.as_slice()))
    }
    fn body_poses(&self, q: &[f64]) -> Vec<Pose> {
        self.link_poses(&sv(q)).to_vec()
    }
    fn tool_pose(&self, q: &[f64]) -> Pose {
        Chain::tool_pose(self, &sv(q))
    }
    fn jacobian(&self, q: &[f64]) -> DMatrix<f64> {
        let j = Chain::jacobian(self, &sv(q));
        DMatrix::from_column_slice(6, N, j.as_slice())
    }
    fn energy(&self, q: &[f64], qd: &[f64]) -> (f64, f64) {
        (self.kinetic_energy(&sv(q), &sv(qd)), self.potential_energy(&sv(q)))
    }
}

fn build<const N: usize>(c: &UrdfChain) -> Result<Box<dyn DynChain>, rafsmc_core::Error> {
    let joints: [JointConfig; N] = core::array::from_fn(|i| c.config[i]);
    Ok(Box::new(Chain::<N>::new(&ChainConfig { joints, tool: c.tool, gravity: c.gravity })?))
}

/// A serial arm from a URDF: names, limits, friction, and its rigid-body dynamics (`M`, `C`, `g`,
/// RNEA, forward dynamics, kinematics). Immutable; cheap to share between threads.
#[derive(Debug)]
pub struct Arm {
    urdf: UrdfChain,
    chain: Box<dyn DynChain>,
}

/// The pose of one link in the base frame at some `q`.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkPose {
    /// The link's name.
    pub name: String,
    /// Its pose in the root link's frame.
    pub pose: Pose,
}

impl Arm {
    /// Reads a URDF file with the default options (tip where the moving joints end, no armature,
    /// gravity `[0, 0, −9.81]` `[m/s²]`).
    pub fn from_urdf(path: impl AsRef<Path>) -> Result<Arm, Error> {
        Self::from_urdf_with(path, &UrdfOptions::default())
    }

    /// Reads a URDF file with `options`.
    pub fn from_urdf_with(path: impl AsRef<Path>, options: &UrdfOptions) -> Result<Arm, Error> {
        let path = path.as_ref();
        let chain = urdf::read_file(path, options)?;
        Self::from_chain(chain, &path.display().to_string())
    }

    /// Reads URDF text with the default options.
    pub fn from_urdf_str(text: &str) -> Result<Arm, Error> {
        Self::from_urdf_str_with(text, &UrdfOptions::default())
    }

    /// Reads URDF text with `options`; errors name the file `<text>`.
    pub fn from_urdf_str_with(text: &str, options: &UrdfOptions) -> Result<Arm, Error> {
        Self::from_chain(urdf::parse(text, "<text>", options)?, "<text>")
    }

    fn from_chain(urdf: UrdfChain, name: &str) -> Result<Arm, Error> {
        let built = match urdf.config.len() {
            1 => build::<1>(&urdf),
            2 => build::<2>(&urdf),
            3 => build::<3>(&urdf),
            4 => build::<4>(&urdf),
            5 => build::<5>(&urdf),
            6 => build::<6>(&urdf),
            7 => build::<7>(&urdf),
            8 => build::<8>(&urdf),
            n => {
                return Err(Error::Urdf {
                    path: name.into(),
                    line: 0,
                    column: 0,
                    message: format!("{n} moving joints: 1 to {MAX_JOINTS} are supported"),
                })
            }
        };
        let chain = built.map_err(|e| match e {
            rafsmc_core::Error::NotPositiveDefinite => {
                let light: Vec<String> = urdf
                    .body_links
                    .iter()
                    .zip(&urdf.config)
                    .filter(|(_, j)| j.inertial.mass == 0.0 || j.inertial.inertia.iter().flatten().all(|&x| x == 0.0))
                    .map(|(links, _)| links.join(" + "))
                    .collect();
                let list = if light.is_empty() { "none without mass, but some joint moves no inertia".into() } else { light.join(", ") };
                Error::Urdf {
                    path: name.into(),
                    line: 0,
                    column: 0,
                    message: format!(
                        "the mass matrix is singular at q = 0: some joint moves no inertia (links without inertia: {list}; zero-mass links and point masses make this common — give them an <inertial>, or pass armature)"
                    ),
                }
            }
            other => Error::InFile { path: name.into(), source: Box::new(Error::Core(other)) },
        })?;
        Ok(Arm { urdf, chain })
    }

    /// Number of moving joints.
    pub fn dof(&self) -> usize {
        self.urdf.joints.len()
    }

    /// The robot's name (`<robot name>`).
    pub fn robot_name(&self) -> &str {
        &self.urdf.robot
    }

    /// The chain's moving joints, root to tip.
    pub fn joints(&self) -> &[JointInfo] {
        &self.urdf.joints
    }

    /// Every link of the file, in file order, with the body it is part of.
    pub fn links(&self) -> &[LinkInfo] {
        &self.urdf.links
    }

    /// The chain's root and tip links.
    pub fn root_and_tip(&self) -> (&str, &str) {
        (&self.urdf.root, &self.urdf.tip)
    }

    /// The core's configuration per joint (origins, axes, merged inertials, armature).
    pub fn joint_configs(&self) -> &[JointConfig] {
        &self.urdf.config
    }

    /// Gravity in the root link's frame `[m/s²]`.
    pub fn gravity_vector(&self) -> [f64; 3] {
        self.urdf.gravity
    }

    /// The full description the arm was built from.
    pub fn urdf(&self) -> &UrdfChain {
        &self.urdf
    }

    fn check(&self, name: &'static str, v: &[f64]) -> Result<(), Error> {
        if v.len() != self.dof() {
            return Err(Error::Core(rafsmc_core::Error::SizeMismatch {
                field: name,
                expected: self.dof(),
                found: v.len(),
            }));
        }
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            return Err(Error::Core(rafsmc_core::Error::invalid_at(name, i, v[i], "must be finite")));
        }
        Ok(())
    }

    /// Mass matrix `M(q)` `[kg·m² | kg]`, `n × n`, armature on the diagonal.
    pub fn mass_matrix(&self, q: &[f64]) -> Result<DMatrix<f64>, Error> {
        self.check("q", q)?;
        Ok(self.chain.mass_matrix(q))
    }

    /// Coriolis matrix `C(q, q̇)` `[kg·m²/s]` from Christoffel symbols.
    pub fn coriolis_matrix(&self, q: &[f64], qd: &[f64]) -> Result<DMatrix<f64>, Error> {
        self.check("q", q)?;
        self.check("qd", qd)?;
        Ok(self.chain.coriolis_matrix(q, qd))
    }

    /// Gravity torque `g(q)` `[N·m | N]`.
    pub fn gravity(&self, q: &[f64]) -> Result<DVector<f64>, Error> {
        let z = vec![0.0; self.dof()];
        self.inverse_dynamics(q, &z, &z)
    }

    /// Bias `C(q, q̇) q̇ + g(q)` `[N·m | N]`.
    pub fn bias(&self, q: &[f64], qd: &[f64]) -> Result<DVector<f64>, Error> {
        self.inverse_dynamics(q, qd, &vec![0.0; self.dof()])
    }

    /// Inverse dynamics `τ = M q̈ + C q̇ + g` `[N·m | N]` (RNEA).
    pub fn inverse_dynamics(&self, q: &[f64], qd: &[f64], qdd: &[f64]) -> Result<DVector<f64>, Error> {
        self.check("q", q)?;
        self.check("qd", qd)?;
        self.check("qdd", qdd)?;
        Ok(self.chain.inverse_dynamics(q, qd, qdd))
    }

    /// Forward dynamics `q̈ = M⁻¹ (τ − C q̇ − g)` `[rad/s² | m/s²]` (no friction).
    pub fn forward_dynamics(&self, q: &[f64], qd: &[f64], tau: &[f64]) -> Result<DVector<f64>, Error> {
        self.check("q", q)?;
        self.check("qd", qd)?;
        self.check("tau", tau)?;
        Ok(self.chain.forward_dynamics(q, qd, tau)?)
    }

    /// The pose of every link of the file in the root link's frame at `q` (links off the chain
    /// at their joints' zero positions), in file order.
    pub fn forward_kinematics(&self, q: &[f64]) -> Result<Vec<LinkPose>, Error> {
        self.check("q", q)?;
        let bodies = self.chain.body_poses(q);
        Ok(self
            .urdf
            .links
            .iter()
            .map(|l| {
                let pose = match l.body {
                    Some(b) => bodies[b].compose(&l.offset),
                    None => l.offset,
                };
                LinkPose { name: l.name.clone(), pose }
            })
            .collect())
    }

    /// The tool (tip link) frame's pose in the root link's frame at `q`.
    pub fn tool_pose(&self, q: &[f64]) -> Result<Pose, Error> {
        self.check("q", q)?;
        Ok(self.chain.tool_pose(q))
    }

    /// The tool's geometric Jacobian `6 × n` in the root frame, linear rows first.
    pub fn jacobian(&self, q: &[f64]) -> Result<DMatrix<f64>, Error> {
        self.check("q", q)?;
        Ok(self.chain.jacobian(q))
    }

    /// Kinetic and potential energy `[J]` at `(q, q̇)`.
    pub fn energy(&self, q: &[f64], qd: &[f64]) -> Result<(f64, f64), Error> {
        self.check("q", q)?;
        self.check("qd", qd)?;
        Ok(self.chain.energy(q, qd))
    }
}

/// The chain as a table (what `rafsmc arm FILE.urdf` prints): one row per moving joint — name,
/// kind, axis, the mass it moves, limits — then the mass matrix at `q = 0`.
impl std::fmt::Display for Arm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (root, tip) = self.root_and_tip();
        writeln!(f, "robot {}: {} joints from {root} to {tip}", self.robot_name(), self.dof())?;
        writeln!(
            f,
            "{:>2}  {:<24} {:<10} {:<26} {:>9}  {:>21}  {:>9}  {:>9}",
            "#", "joint", "type", "axis", "mass [kg]", "position", "velocity", "effort"
        )?;
        for (i, (j, c)) in self.joints().iter().zip(self.joint_configs()).enumerate() {
            let axis = format!("[{:.4}, {:.4}, {:.4}]", j.axis[0], j.axis[1], j.axis[2]);
            let pos = format!("[{}, {}]", j.limits.lower, j.limits.upper);
            writeln!(
                f,
                "{:>2}  {:<24} {:<10} {:<26} {:>9.4}  {:>21}  {:>9}  {:>9}",
                i + 1,
                j.name,
                j.urdf_type,
                axis,
                c.inertial.mass,
                pos,
                j.limits.velocity,
                j.limits.effort
            )?;
        }
        let m = self.chain.mass_matrix(&vec![0.0; self.dof()]);
        writeln!(f, "mass matrix at q = 0 [kg·m² | kg]:")?;
        for r in 0..m.nrows() {
            let row: Vec<String> = (0..m.ncols()).map(|c| format!("{:>11.6}", m[(r, c)])).collect();
            writeln!(f, "  {}", row.join(" "))?;
        }
        Ok(())
    }
}
