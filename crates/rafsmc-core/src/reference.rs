//! Reference trajectories `qd(t)` with analytic `q̇d`, `q̈d` (SPEC A5, A6), behind one trait.
use nalgebra::SVector;

use crate::error::check;
use crate::math;
use crate::scalar::Real;
use crate::Error;

/// Desired joint position `[rad]`, velocity `[rad/s]` and acceleration `[rad/s²]` at one time, in
/// `f64` unless `T` says otherwise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RefSample<const N: usize, T: Real = f64> {
    /// `qd(t)` `[rad]`.
    pub q: SVector<T, N>,
    /// `q̇d(t)` `[rad/s]`.
    pub qd: SVector<T, N>,
    /// `q̈d(t)` `[rad/s²]`.
    pub qdd: SVector<T, N>,
}

impl<const N: usize, T: Real> RefSample<N, T> {
    /// The same scalar trajectory `(q, q̇, q̈)` on every joint.
    pub fn uniform(q: T, qd: T, qdd: T) -> Self {
        RefSample { q: SVector::repeat(q), qd: SVector::repeat(qd), qdd: SVector::repeat(qdd) }
    }
}

/// A desired trajectory for an `N`-DOF arm.
pub trait Reference<const N: usize> {
    /// `qd, q̇d, q̈d` at time `t` `[s]`.
    fn sample(&self, t: f64) -> RefSample<N>;
}

/// Paper Sec. 9.1: `qd(t) = 1 − cos(π t)` on every joint.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Tracking;

impl Reference<3> for Tracking {
    #[inline]
    fn sample(&self, t: f64) -> RefSample<3> {
        let w = core::f64::consts::PI;
        let (s, c) = math::sin_cos(w * t);
        RefSample::uniform(1.0 - c, w * s, w * w * c)
    }
}

/// Paper Sec. 9.2: `qd(t) = π/2 + offset + 1 + tanh(10 cos(π t / 4))` on every joint.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PickAndPlace {
    /// Added constant `[rad]` (0 by default; −π/2 drops the leading π/2).
    pub offset: f64,
}

impl Reference<3> for PickAndPlace {
    #[inline]
    fn sample(&self, t: f64) -> RefSample<3> {
        let w = core::f64::consts::FRAC_PI_4;
        let (s, c) = math::sin_cos(w * t);
        // u = 10 cos(wt); qd = tanh(u); tanh' = 1 − tanh².
        let u = 10.0 * c;
        let du = -10.0 * w * s;
        let ddu = -10.0 * w * w * c;
        let th = math::tanh(u);
        let sech2 = 1.0 - th * th;
        let q = core::f64::consts::FRAC_PI_2 + self.offset + 1.0 + th;
        RefSample::uniform(q, sech2 * du, sech2 * ddu - 2.0 * th * sech2 * du * du)
    }
}

/// A constant set-point `q [rad]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Constant(pub [f64; 3]);

impl Reference<3> for Constant {
    #[inline]
    fn sample(&self, _t: f64) -> RefSample<3> {
        RefSample { q: self.0.into(), qd: SVector::zeros(), qdd: SVector::zeros() }
    }
}

/// One term `amplitude_i sin(omega_i t + phase_i)` of a [`Sinusoids`] reference, per joint.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct SineTerm {
    /// `[rad]`.
    pub amplitude: [f64; 3],
    /// `[rad/s]`.
    pub omega: [f64; 3],
    /// `[rad]`.
    #[cfg_attr(feature = "serde", serde(default))]
    pub phase: [f64; 3],
}

/// Maximum number of terms of a [`Sinusoids`] reference.
pub const MAX_SINE_TERMS: usize = 16;

/// `qd_i(t) = offset_i + Σ_terms amplitude_i sin(omega_i t + phase_i)`.
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct Sinusoids {
    /// `[rad]`.
    #[cfg_attr(feature = "serde", serde(default))]
    pub offset: [f64; 3],
    /// At most [`MAX_SINE_TERMS`] terms.
    pub terms: heapless::Vec<SineTerm, MAX_SINE_TERMS>,
}

impl Reference<3> for Sinusoids {
    fn sample(&self, t: f64) -> RefSample<3> {
        let mut r = RefSample { q: self.offset.into(), qd: SVector::zeros(), qdd: SVector::zeros() };
        for term in &self.terms {
            for i in 0..3 {
                let (a, w) = (term.amplitude[i], term.omega[i]);
                let (s, c) = math::sin_cos(w * t + term.phase[i]);
                r.q[i] += a * s;
                r.qd[i] += a * w * c;
                r.qdd[i] -= a * w * w * s;
            }
        }
        r
    }
}

/// The serde description of a reference; itself a [`Reference`].
// The sinusoid table is stored inline (no allocator in the core); a scenario is built once per run.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields))]
pub enum ReferenceConfig {
    /// [`Tracking`]. (An empty struct variant, so unknown keys beside `kind` are rejected.)
    Tracking {},
    /// [`PickAndPlace`].
    PickAndPlace {
        /// See [`PickAndPlace::offset`] `[rad]`.
        #[cfg_attr(feature = "serde", serde(default))]
        offset: f64,
    },
    /// [`Constant`].
    Constant {
        /// Set-point `[rad]`.
        q: [f64; 3],
    },
    /// [`Sinusoids`].
    Sinusoids(Sinusoids),
}

impl Default for ReferenceConfig {
    fn default() -> Self {
        ReferenceConfig::Tracking {}
    }
}

impl ReferenceConfig {
    /// Checks every numeric field is finite.
    pub fn validate(&self) -> Result<(), Error> {
        match self {
            ReferenceConfig::Tracking {} => Ok(()),
            ReferenceConfig::PickAndPlace { offset } => check::finite("reference.offset", *offset),
            ReferenceConfig::Constant { q } => check::all_finite("reference.q", q),
            ReferenceConfig::Sinusoids(Sinusoids { offset, terms }) => {
                check::all_finite("reference.offset", offset)?;
                for t in terms {
                    check::all_finite("reference.terms.amplitude", &t.amplitude)?;
                    check::all_finite("reference.terms.omega", &t.omega)?;
                    check::all_finite("reference.terms.phase", &t.phase)?;
                }
                Ok(())
            }
        }
    }
}

impl Reference<3> for ReferenceConfig {
    #[inline]
    fn sample(&self, t: f64) -> RefSample<3> {
        match self {
            ReferenceConfig::Tracking {} => Tracking.sample(t),
            ReferenceConfig::PickAndPlace { offset } => PickAndPlace { offset: *offset }.sample(t),
            ReferenceConfig::Constant { q } => Constant(*q).sample(t),
            ReferenceConfig::Sinusoids(s) => s.sample(t),
        }
    }
}
