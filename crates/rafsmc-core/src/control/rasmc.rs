//! Robust adaptive SMC with perturbation estimation (paper eq. 35–37) and its fuzzy self-tuned
//! variants (Sec. 6–8):
//!
//! `u = ueq − Bo (K s + Dest)`, `Dest_{k+1} = Dest_k + h Γ s_k` (`Dest_0 = 0`, `u_k` uses `Dest_k`).
//!
//! `K` and `Λ` are either fixed or given per joint by a supervisor `F(e_i, ė_i)`; when `Λ` is tuned,
//! `s` and `ueq` use the current `Λ(t)`. `Γ = 1/G` as printed (default) or `G` ([`EstimatorRate`]).
use nalgebra::Vector3;

use crate::control::surface::SurfaceTerms;
use crate::control::{ControlOutput, Controller};
use crate::fuzzy::PaperTable;
use crate::model::arm::Arm;
use crate::model::trig::JointTrig;
use crate::model::State;
use crate::reference::RefSample;
use crate::scalar::Real;

/// The estimator rate `Γ` in `Ḋest = Γ s` (SPEC A3, A6).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum EstimatorRate {
    /// `Γ = 1/G`, eq. 35 as printed (`Dest = G⁻¹ ∫ s dt`). The default.
    #[default]
    InverseG,
    /// `Γ = G`.
    G,
}

impl EstimatorRate {
    /// Accepted names.
    pub const NAMES: &'static str = "inverse-g|g";

    /// `"inverse-g"` or `"g"`.
    pub fn from_name(name: &str) -> Result<Self, crate::Error> {
        match name {
            "inverse-g" => Ok(EstimatorRate::InverseG),
            "g" => Ok(EstimatorRate::G),
            other => Err(crate::Error::unknown("estimator_rate", other, Self::NAMES)),
        }
    }

    /// `Γ` for the parameter `G`.
    pub fn gamma(self, g: f64) -> f64 {
        match self {
            EstimatorRate::InverseG => 1.0 / g,
            EstimatorRate::G => g,
        }
    }
}

/// A gain or slope: fixed per joint, or tuned per joint by a fuzzy supervisor of `(e_i, ė_i)`.
#[derive(Debug, Clone, PartialEq)]
pub enum Tuned<T: Real = f64> {
    /// Constant values.
    Fixed(Vector3<T>),
    /// `value_i = F(e_i, ė_i)`, a 7 × 7 table system (e.g. [`PaperTable::gain_tuner`]).
    Fuzzy(PaperTable<T>),
    /// `value_i = F(e_i, ė_i)` by a general system (evaluated in f64; a memory per joint).
    #[cfg(any(feature = "std", feature = "serde"))]
    General(crate::control::GeneralFis),
}

impl<T: Real> Tuned<T> {
    #[inline(always)]
    fn at(&mut self, e: &Vector3<T>, ed: &Vector3<T>) -> Vector3<T> {
        match self {
            Tuned::Fixed(v) => *v,
            Tuned::Fuzzy(f) => {
                Vector3::new(f.evaluate(e[0], ed[0]), f.evaluate(e[1], ed[1]), f.evaluate(e[2], ed[2]))
            }
            #[cfg(any(feature = "std", feature = "serde"))]
            Tuned::General(g) => Vector3::from_fn(|i, _| T::c(g.evaluate(i, e[i].to_f64(), ed[i].to_f64()))),
        }
    }

    fn reset(&mut self) {
        #[cfg(any(feature = "std", feature = "serde"))]
        if let Tuned::General(g) = self {
            g.reset();
        }
    }
}

/// RASMC and the RAFSMC family.
#[derive(Debug, Clone, PartialEq)]
pub struct Rasmc<T: Real = f64> {
    nominal: Arm<T>,
    gain: Tuned<T>,
    slope: Tuned<T>,
    /// Both supervisors fire identically (same inputs), so each joint's firing is located once.
    shared_firing: bool,
    /// `h Γ` per joint.
    h_gamma: Vector3<T>,
    d_est: Vector3<T>,
}

impl<T: Real> Rasmc<T> {
    /// `gain` = K `[1/s]`, `slope` = Λ `[1/s]`, `gamma` = Γ per joint, control period `dt` `[s]`
    /// (`h Γ` is formed in f64 and rounded to `T` once).
    #[inline(always)]
    pub fn new(nominal: Arm<T>, gain: Tuned<T>, slope: Tuned<T>, gamma: [f64; 3], dt: f64) -> Self {
        let shared_firing = match (&gain, &slope) {
            (Tuned::Fuzzy(g), Tuned::Fuzzy(l)) => g.shares_firing_with(l),
            _ => false,
        };
        Rasmc {
            nominal,
            gain,
            slope,
            shared_firing,
            h_gamma: (Vector3::from(gamma) * dt).map(T::c),
            d_est: Vector3::zeros(),
        }
    }

    /// The nominal model.
    pub(crate) fn nominal(&self) -> &Arm<T> {
        &self.nominal
    }

    /// The fixed `(K, Λ)` where they are fixed (`None` for a tuned one).
    pub(crate) fn fixed_gains(&self) -> (Option<&Vector3<T>>, Option<&Vector3<T>>) {
        fn fixed<T: Real>(t: &Tuned<T>) -> Option<&Vector3<T>> {
            match t {
                Tuned::Fixed(v) => Some(v),
                _ => None,
            }
        }
        (fixed(&self.gain), fixed(&self.slope))
    }

    /// `h Γ` per joint.
    pub(crate) fn h_gamma(&self) -> &Vector3<T> {
        &self.h_gamma
    }

    /// The gain's and the slope's 7 × 7 tables (`None` for a fixed one), and whether both locate
    /// their rules alike; `None` when either is a general system (whose memories need the scalar
    /// call). The lane loop evaluates the tables for all its lanes at once.
    pub(crate) fn tables(&self) -> Option<(Option<&PaperTable<T>>, Option<&PaperTable<T>>, bool)> {
        fn table<T: Real>(t: &Tuned<T>) -> Option<Option<&PaperTable<T>>> {
            match t {
                Tuned::Fixed(_) => Some(None),
                Tuned::Fuzzy(f) => Some(Some(f)),
                #[cfg(any(feature = "std", feature = "serde"))]
                Tuned::General(_) => None,
            }
        }
        Some((table(&self.gain)?, table(&self.slope)?, self.shared_firing))
    }

    /// Sets `Dest` (the lane loop keeps it in its lanes while it runs).
    pub(crate) fn set_d_est(&mut self, d: Vector3<T>) {
        self.d_est = d;
    }

    /// `(K, Λ)` in force at `(x, r)`: fixed, or from the supervisors at `(e_i, ė_i)`.
    #[inline(always)]
    pub(crate) fn gains(&mut self, x: &State<3, T>, r: &RefSample<3, T>) -> (Vector3<T>, Vector3<T>) {
        self.gains_at(&(x.q - r.q), &(x.qd - r.qd))
    }

    /// [`gains`](Self::gains) at the errors `e = q − q_r` `[rad]`, `ė = q̇ − q̇_r` `[rad/s]`.
    #[inline(always)]
    pub(crate) fn gains_at(&mut self, e: &Vector3<T>, ed: &Vector3<T>) -> (Vector3<T>, Vector3<T>) {
        match (&mut self.gain, &mut self.slope) {
            (Tuned::Fuzzy(g), Tuned::Fuzzy(l)) => {
                let mut k = Vector3::zeros();
                let mut lam = Vector3::zeros();
                for i in 0..3 {
                    (k[i], lam[i]) = g.evaluate_pair_with(l, self.shared_firing, e[i], ed[i]);
                }
                (k, lam)
            }
            (gain, slope) => (gain.at(e, ed), slope.at(e, ed)),
        }
    }

    /// The law from its surface terms (shared by the scalar and the lane loop); advances `Dest`.
    #[inline(always)]
    pub(crate) fn finish(
        &mut self,
        st: &SurfaceTerms<T>,
        k: &Vector3<T>,
        lam: &Vector3<T>,
    ) -> ControlOutput<3, T> {
        let d_est = self.d_est;
        let reach = -(st.b * (k.component_mul(&st.s) + d_est));
        self.d_est += self.h_gamma.component_mul(&st.s);
        ControlOutput::of_law(st, reach, *k, *lam, d_est)
    }

    /// Which kinds of gain and slope the law has (`0` fixed, `1` table, `2` general), as one
    /// number: laws alike in it run the same code (the lane loop groups by it).
    pub(crate) fn form(&self) -> u8 {
        let kind = |t: &Tuned<T>| match t {
            Tuned::Fixed(_) => 0,
            Tuned::Fuzzy(_) => 1,
            #[cfg(any(feature = "std", feature = "serde"))]
            Tuned::General(_) => 2,
        };
        3 * kind(&self.gain) + kind(&self.slope)
    }

    /// The current estimate `Dest` `[rad/s²]`.
    pub fn d_est(&self) -> &Vector3<T> {
        &self.d_est
    }
}

impl<T: Real> Controller<3, T> for Rasmc<T> {
    control_via_trig!();

    #[inline]
    fn control_with_trig(
        &mut self,
        _t: T,
        x: &State<3, T>,
        r: &RefSample<3, T>,
        trig: &JointTrig<3, T>,
    ) -> ControlOutput<3, T> {
        let (k, lam) = self.gains(x, r);
        let st = SurfaceTerms::with_trig(&self.nominal, x, r, &lam, trig);
        self.finish(&st, &k, &lam)
    }

    fn reset(&mut self) {
        self.d_est = Vector3::zeros();
        self.gain.reset();
        self.slope.reset();
    }
}
