//! Controllers: the [`Controller`] trait, the rich [`ControlOutput`], and the laws of SPEC A3.
use nalgebra::{SVector, Vector3};

use crate::model::arm::Arm;
use crate::model::trig::JointTrig;
use crate::model::State;
use crate::reference::RefSample;
use crate::scalar::Real;
use crate::Error;

/// `control` for a law that implements `control_with_trig`: evaluate the joint sines and cosines,
/// then the law (so both entry points give the same bits).
macro_rules! control_via_trig {
    () => {
        #[inline]
        fn control(&mut self, t: T, x: &State<3, T>, r: &RefSample<3, T>) -> ControlOutput<3, T> {
            self.control_with_trig(t, x, r, &JointTrig::new(&x.q))
        }
    };
}

pub mod ctc;
pub mod firmware;
pub mod fsmc;
pub mod rasmc;
pub mod smc;
pub mod surface;

pub use ctc::Ctc;
pub use fsmc::Fsmc;
pub use rasmc::{EstimatorRate, Rasmc, Tuned};
pub use smc::Smc;

#[cfg(any(feature = "std", feature = "serde"))]
pub mod fuzzy_source;
#[cfg(any(feature = "std", feature = "serde"))]
pub use fuzzy_source::{FuzzySource, GeneralFis, LoadedFis, TableSource};

use crate::error::check;
use crate::experiment::Experiment;
use crate::fuzzy::{PaperTable, SlopeRule};

/// Everything a control law computed at one sample, so logging and plotting need no extra hooks
/// (in `f64` unless `T` says otherwise).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlOutput<const N: usize, T: Real = f64> {
    /// Joint torque `u = ueq + reach` `[N·m]`.
    pub u: SVector<T, N>,
    /// Sliding surface `s = ė + Λ e` `[rad/s]`.
    pub s: SVector<T, N>,
    /// Equivalent control `ueq = Bo (q̈d − Λ ė) + no` `[N·m]`.
    pub ueq: SVector<T, N>,
    /// The reaching / robust / adaptive part `u − ueq` `[N·m]`.
    pub reach: SVector<T, N>,
    /// The gain in force per joint (`Kr`, `Kf` or `K`) `[N·m]` or `[1/s]` depending on the law.
    pub k: SVector<T, N>,
    /// The surface slope Λ in force per joint `[1/s]`.
    pub lam: SVector<T, N>,
    /// The perturbation estimate `Dest` used in this sample `[rad/s²]` (zero for non-adaptive laws).
    pub d_est: SVector<T, N>,
}

impl<const N: usize, T: Real> ControlOutput<N, T> {
    /// An output that records only a torque chosen outside any law (every other term is zero).
    pub fn from_torque(u: SVector<T, N>) -> Self {
        let z = SVector::zeros();
        ControlOutput { u, s: z, ueq: z, reach: u, k: z, lam: z, d_est: z }
    }
}

impl<T: Real> ControlOutput<3, T> {
    /// A sliding-mode law's output: `u = ueq + reach` from its surface terms, with the gain, slope
    /// and estimate it used.
    #[inline(always)]
    pub(crate) fn of_law(
        st: &surface::SurfaceTerms<T>,
        reach: Vector3<T>,
        k: Vector3<T>,
        lam: Vector3<T>,
        d_est: Vector3<T>,
    ) -> Self {
        ControlOutput { u: st.ueq + reach, s: st.s, ueq: st.ueq, reach, k, lam, d_est }
    }
}

/// A feedback law for an `N`-DOF arm, sampled once per control period, computing in scalar `T`
/// (`f64` unless given; the crate's laws also implement it for `f32`).
///
/// `control` may update internal state (an estimator, a backward difference); `reset` clears it.
pub trait Controller<const N: usize, T: Real = f64> {
    /// The control at time `t` `[s]` from the measured `state` and the `reference`.
    fn control(&mut self, t: T, state: &State<N, T>, reference: &RefSample<N, T>) -> ControlOutput<N, T>;

    /// [`control`](Self::control) with the sines and cosines of `state.q` already evaluated: the
    /// simulation computes them once per sample and shares them with its first RK4 stage. A law
    /// that uses a model overrides this and must return exactly what `control` returns; the
    /// default ignores `trig`.
    #[inline]
    fn control_with_trig(
        &mut self,
        t: T,
        state: &State<N, T>,
        reference: &RefSample<N, T>,
        trig: &JointTrig<N, T>,
    ) -> ControlOutput<N, T> {
        let _ = trig;
        self.control(t, state, reference)
    }

    /// Clears all internal state (configuration is kept).
    fn reset(&mut self);
}

/// The serde description of a controller: `kind` (one of [`ControllerConfig::IDS`]) plus its gains
/// (SPEC A3, A5). Omitted fields take the tracking experiment's values.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields))]
pub enum ControllerConfig {
    /// Conventional SMC (eq. 11): `u = ueq − Kr sign(s)`.
    Smc {
        /// Λ `[1/s]`.
        #[cfg_attr(feature = "serde", serde(default = "defaults::slope"))]
        slope: [f64; 3],
        /// Kr `[N·m]`.
        #[cfg_attr(feature = "serde", serde(default = "defaults::smc_gain"))]
        gain: [f64; 3],
    },
    /// Fuzzy SMC (eq. 14): `u = ueq − Kf ⊙ FSMC(s/Ns, ṡ/Nṡ)`.
    Fsmc {
        /// Λ `[1/s]` (not printed; SPEC A6: the SMC value).
        #[cfg_attr(feature = "serde", serde(default = "defaults::slope"))]
        slope: [f64; 3],
        /// Kf `[N·m]`.
        #[cfg_attr(feature = "serde", serde(default = "defaults::fsmc_gain"))]
        gain: [f64; 3],
        /// `[Ns [rad/s], Nṡ [rad/s²]]` (SPEC A6: `[0.2, 5e4]`).
        #[cfg_attr(feature = "serde", serde(default = "defaults::input_scale"))]
        input_scale: [f64; 2],
        /// Your own FSMC system (two inputs s/Ns, ṡ/Nṡ, one output) instead of Table 1.
        #[cfg(any(feature = "std", feature = "serde"))]
        #[cfg_attr(feature = "serde", serde(default, skip_serializing_if = "Option::is_none"))]
        fuzzy: Option<FuzzySource>,
    },
    /// Robust adaptive SMC (eq. 37): `u = ueq − Bo (K s + Dest)`, `Ḋest = Γ s`.
    Rasmc {
        /// Λ `[1/s]`.
        #[cfg_attr(feature = "serde", serde(default = "defaults::slope"))]
        slope: [f64; 3],
        /// K `[1/s]`.
        #[cfg_attr(feature = "serde", serde(default = "defaults::rasmc_gain"))]
        gain: [f64; 3],
        /// G per joint.
        #[cfg_attr(feature = "serde", serde(default = "defaults::g"))]
        g: [f64; 3],
        /// Γ = 1/G or G.
        #[cfg_attr(feature = "serde", serde(default))]
        estimator_rate: EstimatorRate,
    },
    /// RAFSMC with the fuzzy gain supervisor (Sec. 6).
    RafsmcK {
        /// Λ `[1/s]`.
        #[cfg_attr(feature = "serde", serde(default = "defaults::slope"))]
        slope: [f64; 3],
        /// `[kmin, kmax]` `[1/s]`.
        #[cfg_attr(feature = "serde", serde(default = "defaults::gain_range"))]
        gain_range: [f64; 2],
        /// G per joint.
        #[cfg_attr(feature = "serde", serde(default = "defaults::g"))]
        g: [f64; 3],
        /// Γ = 1/G or G.
        #[cfg_attr(feature = "serde", serde(default))]
        estimator_rate: EstimatorRate,
        /// Your own K supervisor (inputs `e_i` `[rad]`, `ė_i` `[rad/s]`; output K `[1/s]`) instead of the paper's; `gain_range` is then unused.
        #[cfg(any(feature = "std", feature = "serde"))]
        #[cfg_attr(feature = "serde", serde(default, skip_serializing_if = "Option::is_none"))]
        gain_tuner: Option<FuzzySource>,
    },
    /// RAFSMC with the fuzzy slope supervisor (Sec. 7).
    RafsmcLambda {
        /// `[λmin, λmax]` `[1/s]`.
        #[cfg_attr(feature = "serde", serde(default = "defaults::slope_range"))]
        slope_range: [f64; 2],
        /// K `[1/s]`.
        #[cfg_attr(feature = "serde", serde(default = "defaults::rasmc_gain"))]
        gain: [f64; 3],
        /// G per joint.
        #[cfg_attr(feature = "serde", serde(default = "defaults::g"))]
        g: [f64; 3],
        /// Γ = 1/G or G.
        #[cfg_attr(feature = "serde", serde(default))]
        estimator_rate: EstimatorRate,
        /// Λ supervisor table.
        #[cfg_attr(feature = "serde", serde(default))]
        slope_rule: SlopeRule,
        /// Your own Λ supervisor (inputs `e_i` `[rad]`, `ė_i` `[rad/s]`; output Λ `[1/s]`); `slope_range` and `slope_rule` are then unused.
        #[cfg(any(feature = "std", feature = "serde"))]
        #[cfg_attr(feature = "serde", serde(default, skip_serializing_if = "Option::is_none"))]
        slope_tuner: Option<FuzzySource>,
    },
    /// RAFSMC with both supervisors (Sec. 8).
    RafsmcKLambda {
        /// `[kmin, kmax]` `[1/s]`.
        #[cfg_attr(feature = "serde", serde(default = "defaults::gain_range"))]
        gain_range: [f64; 2],
        /// `[λmin, λmax]` `[1/s]`.
        #[cfg_attr(feature = "serde", serde(default = "defaults::slope_range"))]
        slope_range: [f64; 2],
        /// G per joint.
        #[cfg_attr(feature = "serde", serde(default = "defaults::g"))]
        g: [f64; 3],
        /// Γ = 1/G or G.
        #[cfg_attr(feature = "serde", serde(default))]
        estimator_rate: EstimatorRate,
        /// Λ supervisor table.
        #[cfg_attr(feature = "serde", serde(default))]
        slope_rule: SlopeRule,
        /// Your own K supervisor (see `rafsmc-k`).
        #[cfg(any(feature = "std", feature = "serde"))]
        #[cfg_attr(feature = "serde", serde(default, skip_serializing_if = "Option::is_none"))]
        gain_tuner: Option<FuzzySource>,
        /// Your own Λ supervisor (see `rafsmc-lambda`).
        #[cfg(any(feature = "std", feature = "serde"))]
        #[cfg_attr(feature = "serde", serde(default, skip_serializing_if = "Option::is_none"))]
        slope_tuner: Option<FuzzySource>,
    },
    /// Computed-torque baseline (not in the paper): `u = ueq − Bo K s`, i.e. PD computed torque with
    /// error poles at `−λ` and `−k`.
    Ctc {
        /// Λ `[1/s]`.
        #[cfg_attr(feature = "serde", serde(default = "defaults::ctc"))]
        slope: [f64; 3],
        /// K `[1/s]`.
        #[cfg_attr(feature = "serde", serde(default = "defaults::ctc"))]
        gain: [f64; 3],
    },
}

/// Default gains: the tracking experiment's (SPEC A5, A6). Some serve only serde's field defaults.
#[cfg_attr(not(feature = "serde"), allow(dead_code))]
mod defaults {
    pub(super) fn slope() -> [f64; 3] {
        [2.5; 3]
    }
    pub(super) fn smc_gain() -> [f64; 3] {
        [15000.0; 3]
    }
    pub(super) fn fsmc_gain() -> [f64; 3] {
        [3500.0; 3]
    }
    pub(super) fn input_scale() -> [f64; 2] {
        [0.2, 5e4]
    }
    pub(super) fn rasmc_gain() -> [f64; 3] {
        [5000.0; 3]
    }
    pub(super) fn g() -> [f64; 3] {
        [25000.0; 3]
    }
    pub(super) fn gain_range() -> [f64; 2] {
        [5000.0, 15000.0]
    }
    pub(super) fn slope_range() -> [f64; 2] {
        [0.5, 5.0]
    }
    pub(super) fn ctc() -> [f64; 3] {
        [100.0; 3]
    }
}

impl Default for ControllerConfig {
    fn default() -> Self {
        ControllerConfig::Ctc { slope: defaults::ctc(), gain: defaults::ctc() }
    }
}

impl ControllerConfig {
    /// The controller ids accepted in `kind`, `|`-separated: the paper's six, then the baseline.
    pub const IDS: &'static str = "smc|fsmc|rasmc|rafsmc-k|rafsmc-lambda|rafsmc-k-lambda|ctc";

    /// The paper's six controller ids, in the paper's order.
    pub const PAPER_IDS: [&'static str; 6] =
        ["smc", "fsmc", "rasmc", "rafsmc-k", "rafsmc-lambda", "rafsmc-k-lambda"];

    /// The id of this configuration (`"smc"`, …, `"ctc"`).
    pub fn id(&self) -> &'static str {
        match self {
            ControllerConfig::Smc { .. } => "smc",
            ControllerConfig::Fsmc { .. } => "fsmc",
            ControllerConfig::Rasmc { .. } => "rasmc",
            ControllerConfig::RafsmcK { .. } => "rafsmc-k",
            ControllerConfig::RafsmcLambda { .. } => "rafsmc-lambda",
            ControllerConfig::RafsmcKLambda { .. } => "rafsmc-k-lambda",
            ControllerConfig::Ctc { .. } => "ctc",
        }
    }

    /// The paper's gains for experiment `exp` and controller `id` (SPEC A5; unprinted values per A6),
    /// with the default readings (Γ = 1/G, Λ rule `shrink`).
    pub fn paper(exp: Experiment, id: &str) -> Result<Self, Error> {
        let tracking = exp == Experiment::Tracking;
        let lam = [exp.slope(); 3];
        let g = defaults::g();
        let estimator_rate = EstimatorRate::InverseG;
        let slope_rule = SlopeRule::Shrink;
        let k = if tracking { [5000.0; 3] } else { [25000.0; 3] };
        let gain_range = if tracking { [5000.0, 15000.0] } else { [25000.0, 50000.0] };
        let slope_range = if tracking { [0.5, 5.0] } else { [2.5, 7.5] };
        Ok(match id {
            "smc" => ControllerConfig::Smc { slope: lam, gain: [15000.0; 3] },
            "fsmc" => ControllerConfig::Fsmc {
                slope: lam,
                gain: if tracking { [3500.0; 3] } else { [5000.0; 3] },
                input_scale: defaults::input_scale(),
                #[cfg(any(feature = "std", feature = "serde"))]
                fuzzy: None,
            },
            "rasmc" => ControllerConfig::Rasmc { slope: lam, gain: k, g, estimator_rate },
            "rafsmc-k" => ControllerConfig::RafsmcK {
                slope: lam,
                gain_range,
                g,
                estimator_rate,
                #[cfg(any(feature = "std", feature = "serde"))]
                gain_tuner: None,
            },
            "rafsmc-lambda" => ControllerConfig::RafsmcLambda {
                slope_range,
                gain: k,
                g,
                estimator_rate,
                slope_rule,
                #[cfg(any(feature = "std", feature = "serde"))]
                slope_tuner: None,
            },
            "rafsmc-k-lambda" => ControllerConfig::RafsmcKLambda {
                gain_range,
                slope_range,
                g,
                estimator_rate,
                slope_rule,
                #[cfg(any(feature = "std", feature = "serde"))]
                gain_tuner: None,
                #[cfg(any(feature = "std", feature = "serde"))]
                slope_tuner: None,
            },
            "ctc" => ControllerConfig::default(),
            other => return Err(Error::unknown("controller.kind", other, Self::IDS)),
        })
    }

    /// The estimator rate, for the laws that have one.
    pub fn estimator_rate(&self) -> Option<EstimatorRate> {
        match self {
            ControllerConfig::Rasmc { estimator_rate, .. }
            | ControllerConfig::RafsmcK { estimator_rate, .. }
            | ControllerConfig::RafsmcLambda { estimator_rate, .. }
            | ControllerConfig::RafsmcKLambda { estimator_rate, .. } => Some(*estimator_rate),
            _ => None,
        }
    }

    /// Sets the estimator rate where the law has one (a no-op otherwise).
    pub fn set_estimator_rate(&mut self, rate: EstimatorRate) {
        match self {
            ControllerConfig::Rasmc { estimator_rate, .. }
            | ControllerConfig::RafsmcK { estimator_rate, .. }
            | ControllerConfig::RafsmcLambda { estimator_rate, .. }
            | ControllerConfig::RafsmcKLambda { estimator_rate, .. } => *estimator_rate = rate,
            _ => {}
        }
    }

    /// Sets the Λ supervisor's rule where the law has one (a no-op otherwise).
    pub fn set_slope_rule(&mut self, rule: SlopeRule) {
        match self {
            ControllerConfig::RafsmcLambda { slope_rule, .. }
            | ControllerConfig::RafsmcKLambda { slope_rule, .. } => *slope_rule = rule,
            _ => {}
        }
    }

    /// Checks every gain; errors name `controller.<field>`.
    pub fn validate(&self) -> Result<(), Error> {
        let range = |field: &'static str, r: &[f64; 2]| -> Result<(), Error> {
            check::all_positive(field, r)?;
            if r[1] <= r[0] {
                return Err(Error::invalid_at(field, 1, r[1], "must be > the lower bound"));
            }
            Ok(())
        };
        match self {
            ControllerConfig::Smc { slope, gain } | ControllerConfig::Ctc { slope, gain } => {
                check::all_positive("controller.slope", slope)?;
                check::all_positive("controller.gain", gain)
            }
            ControllerConfig::Fsmc { slope, gain, input_scale, .. } => {
                check::all_positive("controller.slope", slope)?;
                check::all_positive("controller.gain", gain)?;
                check::all_positive("controller.input_scale", input_scale)?;
                self.check_sources()
            }
            ControllerConfig::Rasmc { slope, gain, g, .. } => {
                check::all_positive("controller.slope", slope)?;
                check::all_positive("controller.gain", gain)?;
                check::all_positive("controller.g", g)
            }
            ControllerConfig::RafsmcK { slope, gain_range, g, .. } => {
                check::all_positive("controller.slope", slope)?;
                range("controller.gain_range", gain_range)?;
                check::all_positive("controller.g", g)?;
                self.check_sources()
            }
            ControllerConfig::RafsmcLambda { slope_range, gain, g, .. } => {
                range("controller.slope_range", slope_range)?;
                check::all_positive("controller.gain", gain)?;
                check::all_positive("controller.g", g)?;
                self.check_sources()
            }
            ControllerConfig::RafsmcKLambda { gain_range, slope_range, g, .. } => {
                range("controller.gain_range", gain_range)?;
                range("controller.slope_range", slope_range)?;
                check::all_positive("controller.g", g)?;
                self.check_sources()
            }
        }
    }

    /// The law's own fuzzy systems, with the configuration field each goes to.
    #[cfg(any(feature = "std", feature = "serde"))]
    pub fn fuzzy_sources(&self) -> [(Option<&FuzzySource>, &'static str); 2] {
        match self {
            ControllerConfig::Fsmc { fuzzy, .. } => [(fuzzy.as_ref(), "controller.fuzzy"), (None, "")],
            ControllerConfig::RafsmcK { gain_tuner, .. } => {
                [(gain_tuner.as_ref(), "controller.gain_tuner"), (None, "")]
            }
            ControllerConfig::RafsmcLambda { slope_tuner, .. } => {
                [(None, ""), (slope_tuner.as_ref(), "controller.slope_tuner")]
            }
            ControllerConfig::RafsmcKLambda { gain_tuner, slope_tuner, .. } => [
                (gain_tuner.as_ref(), "controller.gain_tuner"),
                (slope_tuner.as_ref(), "controller.slope_tuner"),
            ],
            _ => [(None, ""), (None, "")],
        }
    }

    /// Every fuzzy source of the law, mutably (the loaders replace a `file` by its text).
    #[cfg(any(feature = "std", feature = "serde"))]
    pub fn fuzzy_sources_mut(&mut self) -> impl Iterator<Item = &mut FuzzySource> {
        let (a, b) = match self {
            ControllerConfig::Fsmc { fuzzy, .. } => (fuzzy.as_mut(), None),
            ControllerConfig::RafsmcK { gain_tuner, .. } => (gain_tuner.as_mut(), None),
            ControllerConfig::RafsmcLambda { slope_tuner, .. } => (None, slope_tuner.as_mut()),
            ControllerConfig::RafsmcKLambda { gain_tuner, slope_tuner, .. } => {
                (gain_tuner.as_mut(), slope_tuner.as_mut())
            }
            _ => (None, None),
        };
        a.into_iter().chain(b)
    }

    #[cfg(any(feature = "std", feature = "serde"))]
    fn check_sources(&self) -> Result<(), Error> {
        for (src, field) in self.fuzzy_sources() {
            if let Some(s) = src {
                match &s.table {
                    Some(_) => {
                        LoadedFis::from_source(
                            s,
                            field,
                            &crate::fuzzy::paper::paper_rules(crate::fuzzy::paper::PaperRules::Fsmc),
                            0.0,
                        )?;
                    }
                    None => {
                        s.load_law(field)?;
                    }
                }
            }
        }
        Ok(())
    }

    #[cfg(not(any(feature = "std", feature = "serde")))]
    fn check_sources(&self) -> Result<(), Error> {
        Ok(())
    }

    /// Builds the law on the `nominal` model for control period `dt` `[s]`, computing in the
    /// nominal model's scalar `T` (every gain is rounded from f64 to `T` once, here).
    #[inline(always)]
    pub fn build<T: Real>(&self, nominal: Arm<T>, dt: f64) -> Result<AnyController<T>, Error> {
        self.validate()?;
        check::positive("sim.dt", dt)?;
        let gamma = |g: &[f64; 3], rate: EstimatorRate| g.map(|gi| rate.gamma(gi));
        let fixed = |v: &[f64; 3]| Tuned::Fixed(Vector3::from(v.map(T::c)));
        #[cfg(not(any(feature = "std", feature = "serde")))]
        let gain_tuner = |r: &[f64; 2]| PaperTable::gain_tuner_in(r[0], r[1]).map(Tuned::Fuzzy);
        #[cfg(not(any(feature = "std", feature = "serde")))]
        let slope_tuner = |r: &[f64; 2], rule| PaperTable::slope_tuner_in(r[0], r[1], rule).map(Tuned::Fuzzy);
        #[cfg(any(feature = "std", feature = "serde"))]
        let (own_gain, own_slope) = {
            use crate::fuzzy::paper::{paper_rules, PaperRules};
            let [(g, gf), (l, lf)] = self.fuzzy_sources();
            let (first, second) = match self {
                ControllerConfig::Fsmc { .. } => (PaperRules::Fsmc, PaperRules::Fsmc),
                ControllerConfig::RafsmcLambda { slope_rule, .. }
                | ControllerConfig::RafsmcKLambda { slope_rule, .. } => {
                    (PaperRules::Gain, PaperRules::Slope(*slope_rule))
                }
                _ => (PaperRules::Gain, PaperRules::Gain),
            };
            let load = |s: Option<&FuzzySource>, f, which: PaperRules| {
                s.map(|s| {
                    // A NaN input gives the smallest centre (the paper's kmin, λmin), or 0 for the FSMC.
                    let default = match (&s.table, which) {
                        (_, PaperRules::Fsmc) | (None, _) => 0.0,
                        (Some(t), _) => t.centres.iter().copied().fold(f64::INFINITY, f64::min),
                    };
                    LoadedFis::from_source(s, f, &paper_rules(which), default)
                })
                .transpose()
            };
            (load(g, gf, first)?, load(l, lf, second)?)
        };
        #[cfg(any(feature = "std", feature = "serde"))]
        let gain_tuner = |r: &[f64; 2]| -> Result<Tuned<T>, Error> {
            match &own_gain {
                Some(LoadedFis::Table(t)) => Ok(Tuned::Fuzzy(t.cast())),
                Some(LoadedFis::General(g)) => Ok(Tuned::General(g.clone())),
                None => PaperTable::gain_tuner_in(r[0], r[1]).map(Tuned::Fuzzy),
            }
        };
        #[cfg(any(feature = "std", feature = "serde"))]
        let slope_tuner = |r: &[f64; 2], rule| -> Result<Tuned<T>, Error> {
            match &own_slope {
                Some(LoadedFis::Table(t)) => Ok(Tuned::Fuzzy(t.cast())),
                Some(LoadedFis::General(g)) => Ok(Tuned::General(g.clone())),
                None => PaperTable::slope_tuner_in(r[0], r[1], rule).map(Tuned::Fuzzy),
            }
        };
        Ok(match self {
            ControllerConfig::Smc { slope, gain } => AnyController::Smc(Smc::new(nominal, *slope, *gain)),
            ControllerConfig::Fsmc { slope, gain, input_scale, .. } => {
                #[allow(unused_mut)]
                let mut law = Fsmc::new(nominal, *slope, *gain, *input_scale, dt);
                #[cfg(any(feature = "std", feature = "serde"))]
                if let Some(own) = own_gain {
                    law.set_system(own);
                }
                AnyController::Fsmc(law)
            }
            ControllerConfig::Rasmc { slope, gain, g, estimator_rate } => AnyController::Rasmc(Rasmc::new(
                nominal,
                fixed(gain),
                fixed(slope),
                gamma(g, *estimator_rate),
                dt,
            )),
            ControllerConfig::RafsmcK { slope, gain_range, g, estimator_rate, .. } => AnyController::Rasmc(
                Rasmc::new(nominal, gain_tuner(gain_range)?, fixed(slope), gamma(g, *estimator_rate), dt),
            ),
            ControllerConfig::RafsmcLambda { slope_range, gain, g, estimator_rate, slope_rule, .. } => {
                AnyController::Rasmc(Rasmc::new(
                    nominal,
                    fixed(gain),
                    slope_tuner(slope_range, *slope_rule)?,
                    gamma(g, *estimator_rate),
                    dt,
                ))
            }
            ControllerConfig::RafsmcKLambda {
                gain_range,
                slope_range,
                g,
                estimator_rate,
                slope_rule,
                ..
            } => AnyController::Rasmc(Rasmc::new(
                nominal,
                gain_tuner(gain_range)?,
                slope_tuner(slope_range, *slope_rule)?,
                gamma(g, *estimator_rate),
                dt,
            )),
            ControllerConfig::Ctc { slope, gain } => AnyController::Ctc(Ctc::new(nominal, *slope, *gain)),
        })
    }
}

/// Any of the crate's controllers, dispatched without allocation.
#[derive(Debug, Clone)]
#[non_exhaustive]
pub enum AnyController<T: Real = f64> {
    /// [`Smc`].
    Smc(Smc<T>),
    /// [`Fsmc`].
    Fsmc(Fsmc<T>),
    /// [`Rasmc`] (also the RAFSMC variants).
    Rasmc(Rasmc<T>),
    /// [`Ctc`].
    Ctc(Ctc<T>),
}

impl<T: Real> Controller<3, T> for AnyController<T> {
    #[inline]
    fn control(&mut self, t: T, state: &State<3, T>, reference: &RefSample<3, T>) -> ControlOutput<3, T> {
        match self {
            AnyController::Smc(c) => c.control(t, state, reference),
            AnyController::Fsmc(c) => c.control(t, state, reference),
            AnyController::Rasmc(c) => c.control(t, state, reference),
            AnyController::Ctc(c) => c.control(t, state, reference),
        }
    }

    #[inline]
    fn control_with_trig(
        &mut self,
        t: T,
        state: &State<3, T>,
        reference: &RefSample<3, T>,
        trig: &JointTrig<3, T>,
    ) -> ControlOutput<3, T> {
        match self {
            AnyController::Smc(c) => c.control_with_trig(t, state, reference, trig),
            AnyController::Fsmc(c) => c.control_with_trig(t, state, reference, trig),
            AnyController::Rasmc(c) => c.control_with_trig(t, state, reference, trig),
            AnyController::Ctc(c) => c.control_with_trig(t, state, reference, trig),
        }
    }

    fn reset(&mut self) {
        match self {
            AnyController::Smc(c) => c.reset(),
            AnyController::Fsmc(c) => c.reset(),
            AnyController::Rasmc(c) => c.reset(),
            AnyController::Ctc(c) => c.reset(),
        }
    }
}
