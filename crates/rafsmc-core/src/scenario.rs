//! The serde [`Scenario`]: one value that describes a run completely (SPEC B2), and the paper's runs.
use nalgebra::Vector3;

use crate::control::ControllerConfig;
use crate::error::check;
use crate::model::arm::{Arm, ArmParams};
use crate::model::plant::{Plant, UncertaintyConfig};
use crate::model::State;
use crate::reference::{Reference, ReferenceConfig};
use crate::sim::Simulation;
use crate::Error;

pub use crate::experiment::Experiment;
pub use crate::sim::SimConfig;

/// The control period is at or above the sampled loop's stability bound (see
/// [`Scenario::stability_warning`]); the run is still allowed (it is how the bound is demonstrated).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StabilityWarning {
    /// `sim.dt` `[s]`.
    pub dt: f64,
    /// `2 / (K + λ)` `[s]`.
    pub bound: f64,
    /// The largest K used `[1/s]`.
    pub gain: f64,
    /// The largest λ used `[1/s]`.
    pub slope: f64,
}

impl core::fmt::Display for StabilityWarning {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "sim.dt = {} s is at or above the sampled-loop stability bound 2/(K + λ) = {:.4e} s \
             (K = {}, λ = {}): the run is expected to diverge",
            self.dt, self.bound, self.gain, self.slope
        )
    }
}

/// The state at `t = 0`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields))]
pub enum InitialState {
    /// `q(0) = qd(0)`, `q̇(0) = q̇d(0)` (SPEC A6 default). (Empty struct variants, so unknown keys
    /// beside `kind` are rejected.)
    Reference {},
    /// `q(0) = 0`, `q̇(0) = 0`.
    Zero {},
    /// Given values.
    Given {
        /// `[rad]`.
        q: [f64; 3],
        /// `[rad/s]`.
        #[cfg_attr(feature = "serde", serde(default))]
        qd: [f64; 3],
    },
}

impl Default for InitialState {
    fn default() -> Self {
        InitialState::Reference {}
    }
}

impl InitialState {
    /// The state this resolves to for `reference`.
    pub fn resolve(&self, reference: &impl Reference<3>) -> State<3> {
        match *self {
            InitialState::Reference {} => {
                let r = reference.sample(0.0);
                State { q: r.q, qd: r.qd }
            }
            InitialState::Zero {} => State::at_rest(Vector3::zeros()),
            InitialState::Given { q, qd } => State { q: q.into(), qd: qd.into() },
        }
    }
}

/// A complete, self-contained description of one run (SPEC B2). A run is a pure function of it.
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct Scenario {
    /// Nominal arm (what the controller knows; the true plant too, unless `plant` is given).
    pub arm: ArmParams,
    /// The true plant's parameters, when they differ from the nominal `arm` in more than
    /// `uncertainty` says (e.g. every link's mass off by a few per cent); the link-3 change at the
    /// onset, friction and the disturbance apply to it as usual. Absent: the plant is `arm`.
    #[cfg_attr(feature = "serde", serde(skip_serializing_if = "Option::is_none"))]
    pub plant: Option<ArmParams>,
    /// How the true plant differs.
    pub uncertainty: UncertaintyConfig,
    /// Desired trajectory.
    pub reference: ReferenceConfig,
    /// Control law and gains.
    pub controller: ControllerConfig,
    /// Stepping and logging.
    pub sim: SimConfig,
    /// State at `t = 0`.
    pub initial: InitialState,
}

impl Scenario {
    /// The paper's run `experiment` (`"tracking"` | `"pick-and-place"`) × `controller` id, with
    /// the SPEC A6 defaults.
    pub fn paper(experiment: &str, controller: &str) -> Result<Self, Error> {
        let exp = Experiment::from_name(experiment)?;
        Ok(Self::paper_for(exp, ControllerConfig::paper(exp, controller)?))
    }

    /// The paper's experiment `exp` run by `controller`.
    pub fn paper_for(exp: Experiment, controller: ControllerConfig) -> Self {
        Scenario {
            arm: ArmParams::paper(),
            plant: None,
            uncertainty: UncertaintyConfig::paper(exp.onset()),
            reference: exp.reference(),
            controller,
            sim: SimConfig { duration: exp.duration(), ..SimConfig::default() },
            initial: InitialState::Reference {},
        }
    }

    /// A short name of the reference: `tracking`, `pick-and-place`, `constant`, `sinusoids`.
    pub fn reference_name(&self) -> &'static str {
        match self.reference {
            ReferenceConfig::Tracking {} => "tracking",
            ReferenceConfig::PickAndPlace { .. } => "pick-and-place",
            ReferenceConfig::Constant { .. } => "constant",
            ReferenceConfig::Sinusoids(_) => "sinusoids",
        }
    }

    /// Checks every field; errors name the field path and the value.
    pub fn validate(&self) -> Result<(), Error> {
        self.arm.validate()?;
        if let Some(p) = &self.plant {
            p.validate_as(crate::model::arm::ParamsRole::Plant)?;
        }
        self.uncertainty.validate()?;
        self.reference.validate()?;
        self.controller.validate()?;
        self.sim.validate()?;
        if let InitialState::Given { q, qd } = &self.initial {
            check::all_finite("initial.q", q)?;
            check::all_finite("initial.qd", qd)?;
        }
        Ok(())
    }

    /// Settings that are valid but likely wrong: today, a control period at or above the sampled
    /// RASMC loop's stability bound `h < 2 / (K + λ)` (SPEC A6), with `K`, `λ` the largest gain and
    /// slope the law can use. `None` when nothing is suspicious.
    pub fn stability_warning(&self) -> Option<StabilityWarning> {
        let max3 = |v: &[f64; 3]| v.iter().cloned().fold(f64::MIN, f64::max);
        let (k, lam) = match &self.controller {
            ControllerConfig::Rasmc { gain, slope, .. } => (max3(gain), max3(slope)),
            ControllerConfig::RafsmcK { gain_range, slope, .. } => (gain_range[1], max3(slope)),
            ControllerConfig::RafsmcLambda { gain, slope_range, .. } => (max3(gain), slope_range[1]),
            ControllerConfig::RafsmcKLambda { gain_range, slope_range, .. } => {
                (gain_range[1], slope_range[1])
            }
            _ => return None,
        };
        let bound = 2.0 / (k + lam);
        (self.sim.dt >= bound).then_some(StabilityWarning { dt: self.sim.dt, bound, gain: k, slope: lam })
    }

    /// Builds the simulation this scenario describes.
    pub fn build(&self) -> Result<Simulation, Error> {
        self.validate()?;
        let nominal = Arm::new(self.arm)?;
        let plant = Plant::new(self.plant.unwrap_or(self.arm), self.uncertainty)?;
        let controller = self.controller.build(nominal, self.sim.dt)?;
        let initial = self.initial.resolve(&self.reference);
        Simulation::new(plant, controller, self.reference.clone(), self.sim, initial)
    }
}
