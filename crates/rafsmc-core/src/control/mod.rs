//! Controllers: the [`Controller`] trait, the rich [`ControlOutput`], and the laws of SPEC A3.
use nalgebra::SVector;

use crate::model::arm::Arm;
use crate::model::State;
use crate::reference::RefSample;
use crate::Error;

pub mod ctc;
pub mod surface;

pub use ctc::Ctc;

/// Everything a control law computed at one sample, so logging and plotting need no extra hooks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlOutput<const N: usize> {
    /// Joint torque `u = ueq + reach` `[N·m]`.
    pub u: SVector<f64, N>,
    /// Sliding surface `s = ė + Λ e` `[rad/s]`.
    pub s: SVector<f64, N>,
    /// Equivalent control `ueq = Bo (q̈d − Λ ė) + no` `[N·m]`.
    pub ueq: SVector<f64, N>,
    /// The reaching / robust / adaptive part `u − ueq` `[N·m]`.
    pub reach: SVector<f64, N>,
    /// The gain in force per joint (`Kr`, `Kf` or `K`) `[N·m]` or `[1/s]` depending on the law.
    pub k: SVector<f64, N>,
    /// The surface slope Λ in force per joint `[1/s]`.
    pub lam: SVector<f64, N>,
    /// The perturbation estimate `Dest` used in this sample `[rad/s²]` (zero for non-adaptive laws).
    pub d_est: SVector<f64, N>,
}

impl<const N: usize> ControlOutput<N> {
    /// An output that records only a torque chosen outside any law (every other term is zero).
    pub fn from_torque(u: SVector<f64, N>) -> Self {
        let z = SVector::zeros();
        ControlOutput {
            u,
            s: z,
            ueq: z,
            reach: u,
            k: z,
            lam: z,
            d_est: z,
        }
    }
}

/// A feedback law for an `N`-DOF arm, sampled once per control period.
///
/// `control` may update internal state (an estimator, a backward difference); `reset` clears it.
pub trait Controller<const N: usize> {
    /// The control at time `t` `[s]` from the measured `state` and the `reference`.
    fn control(&mut self, t: f64, state: &State<N>, reference: &RefSample<N>) -> ControlOutput<N>;
    /// Clears all internal state (configuration is kept).
    fn reset(&mut self);
}

/// The serde description of a controller: `kind` plus its gains (SPEC A3, A5).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)
)]
pub enum ControllerConfig {
    /// Computed-torque baseline (not in the paper): `u = ueq − Bo K s`, i.e. PD computed torque with
    /// error poles at `−λ` and `−k`.
    Ctc {
        /// Λ `[1/s]`.
        slope: [f64; 3],
        /// K `[1/s]`.
        gain: [f64; 3],
    },
}

impl Default for ControllerConfig {
    fn default() -> Self {
        ControllerConfig::Ctc {
            slope: [100.0; 3],
            gain: [100.0; 3],
        }
    }
}

impl ControllerConfig {
    /// The controller ids accepted in `kind`.
    pub const IDS: &'static str = "ctc";

    /// The id of this configuration (`"ctc"`, `"smc"`, …).
    pub fn id(&self) -> &'static str {
        match self {
            ControllerConfig::Ctc { .. } => "ctc",
        }
    }

    /// The paper's gains for `exp` and controller `id` (SPEC A5, A6).
    pub fn paper(exp: crate::scenario::Experiment, id: &str) -> Result<Self, Error> {
        let _ = exp;
        match id {
            "ctc" => Ok(ControllerConfig::default()),
            other => Err(Error::unknown("controller.kind", other, Self::IDS)),
        }
    }

    /// Checks every gain.
    pub fn validate(&self) -> Result<(), Error> {
        use crate::error::check;
        match self {
            ControllerConfig::Ctc { slope, gain } => {
                check::all_positive("controller.slope", slope)?;
                check::all_positive("controller.gain", gain)
            }
        }
    }

    /// Builds the law on the `nominal` model for control period `dt` `[s]`.
    pub fn build(&self, nominal: Arm, _dt: f64) -> Result<AnyController, Error> {
        self.validate()?;
        Ok(match *self {
            ControllerConfig::Ctc { slope, gain } => {
                AnyController::Ctc(Ctc::new(nominal, slope, gain))
            }
        })
    }
}

/// Any of the crate's controllers, dispatched without allocation.
#[derive(Debug, Clone)]
#[non_exhaustive]
pub enum AnyController {
    /// [`Ctc`].
    Ctc(Ctc),
}

impl Controller<3> for AnyController {
    #[inline]
    fn control(&mut self, t: f64, state: &State<3>, reference: &RefSample<3>) -> ControlOutput<3> {
        match self {
            AnyController::Ctc(c) => c.control(t, state, reference),
        }
    }

    fn reset(&mut self) {
        match self {
            AnyController::Ctc(c) => c.reset(),
        }
    }
}
