//! The serde [`Scenario`]: one value that describes a run completely (SPEC B2), and the paper's runs.
use nalgebra::Vector3;

use crate::control::ControllerConfig;
use crate::error::check;
use crate::math;
use crate::model::arm::{Arm, ArmParams};
use crate::model::plant::{Plant, UncertaintyConfig};
use crate::model::State;
use crate::reference::{Reference, ReferenceConfig};
use crate::sim::Simulation;
use crate::Error;

/// Time stepping and logging.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct SimConfig {
    /// Control period `h` `[s]` (SPEC A6: 2·10⁻⁵).
    pub dt: f64,
    /// RK4 steps per control period.
    pub substeps: u32,
    /// Run length `[s]`, rounded to a whole number of control periods.
    pub duration: f64,
    /// Log (record) every `log_every`-th control step; 50 × 2·10⁻⁵ s = 1 ms.
    pub log_every: u32,
    /// Divergence bound on `|q_i|` `[rad]`.
    pub max_abs_q: f64,
    /// Divergence bound on `|q̇_i|` `[rad/s]`.
    pub max_abs_qd: f64,
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig { dt: 2e-5, substeps: 1, duration: 4.0, log_every: 50, max_abs_q: 100.0, max_abs_qd: 1e4 }
    }
}

impl SimConfig {
    /// Checks every field.
    pub fn validate(&self) -> Result<(), Error> {
        check::positive("sim.dt", self.dt)?;
        if self.substeps == 0 {
            return Err(Error::invalid("sim.substeps", 0.0, "must be >= 1"));
        }
        check::positive("sim.duration", self.duration)?;
        if self.log_every == 0 {
            return Err(Error::invalid("sim.log_every", 0.0, "must be >= 1"));
        }
        if self.duration / self.dt > 1e12 {
            return Err(Error::invalid(
                "sim.dt",
                self.dt,
                "too small for the duration (more than 1e12 steps)",
            ));
        }
        check::positive("sim.max_abs_q", self.max_abs_q)?;
        check::positive("sim.max_abs_qd", self.max_abs_qd)
    }

    /// Number of control steps, `round(duration / dt)`.
    pub fn n_steps(&self) -> usize {
        math::round(self.duration / self.dt) as usize
    }

    /// The first joint whose state is non-finite or outside the bounds.
    #[inline]
    pub(crate) fn out_of_bounds(&self, x: &State<3>) -> Option<usize> {
        (0..3).find(|&i| !(x.q[i].abs() <= self.max_abs_q && x.qd[i].abs() <= self.max_abs_qd))
    }
}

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

/// The paper's two experiments (Sec. 9).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum Experiment {
    /// Sec. 9.1: 4 s of `1 − cos(πt)`, onset at 2 s.
    Tracking,
    /// Sec. 9.2: 12 s of pick-and-place, onset at 4 s.
    PickAndPlace,
}

impl Experiment {
    /// Both, in the paper's order.
    pub const ALL: [Experiment; 2] = [Experiment::Tracking, Experiment::PickAndPlace];
    /// Accepted names.
    pub const NAMES: &'static str = "tracking|pick-and-place";

    /// `"tracking"` or `"pick-and-place"`.
    pub fn from_name(name: &str) -> Result<Self, Error> {
        match name {
            "tracking" => Ok(Experiment::Tracking),
            "pick-and-place" => Ok(Experiment::PickAndPlace),
            other => Err(Error::unknown("experiment", other, Self::NAMES)),
        }
    }

    /// The id used in files and on the command line.
    pub fn name(&self) -> &'static str {
        match self {
            Experiment::Tracking => "tracking",
            Experiment::PickAndPlace => "pick-and-place",
        }
    }

    /// Run length `[s]`.
    pub fn duration(&self) -> f64 {
        match self {
            Experiment::Tracking => 4.0,
            Experiment::PickAndPlace => 12.0,
        }
    }

    /// Onset `t_c` `[s]`.
    pub fn onset(&self) -> f64 {
        match self {
            Experiment::Tracking => 2.0,
            Experiment::PickAndPlace => 4.0,
        }
    }

    /// The sliding-surface slope of the experiment's fixed-Λ laws `[1/s]`.
    pub fn slope(&self) -> f64 {
        match self {
            Experiment::Tracking => 2.5,
            Experiment::PickAndPlace => 5.0,
        }
    }

    /// The reference trajectory.
    pub fn reference(&self) -> ReferenceConfig {
        match self {
            Experiment::Tracking => ReferenceConfig::Tracking {},
            Experiment::PickAndPlace => ReferenceConfig::PickAndPlace { offset: 0.0 },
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
