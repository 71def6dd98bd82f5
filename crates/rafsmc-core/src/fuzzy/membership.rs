//! Membership functions `μ(x) ∈ [0, 1]`.
use crate::error::check;
use crate::math;
use crate::scalar::Real;
use crate::Error;

/// A membership function, with parameters in `f64` unless `T` says otherwise (see
/// [`Membership::cast`]).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(tag = "shape", rename_all = "kebab-case", deny_unknown_fields))]
pub enum Membership<T: Real = f64> {
    /// Triangle with feet `a`, `c` and peak `b` (`a ≤ b ≤ c`, `a < c`); `a = b` or `b = c` give a
    /// vertical edge.
    Triangle {
        /// Left foot.
        a: T,
        /// Peak.
        b: T,
        /// Right foot.
        c: T,
    },
    /// Trapezoid: 0 at `a`, rising to 1 at `b`, 1 until `c`, 0 at `d` (`a ≤ b ≤ c ≤ d`).
    Trapezoid {
        /// Left foot.
        a: T,
        /// Left shoulder.
        b: T,
        /// Right shoulder.
        c: T,
        /// Right foot.
        d: T,
    },
    /// Left shoulder: 1 for `x ≤ c`, falling linearly to 0 at `d` (`c < d`). Saturates below the range.
    LeftShoulder {
        /// End of the plateau.
        c: T,
        /// Foot.
        d: T,
    },
    /// Right shoulder: 0 for `x ≤ a`, rising linearly to 1 at `b` (`a < b`), 1 beyond.
    RightShoulder {
        /// Foot.
        a: T,
        /// Start of the plateau.
        b: T,
    },
    /// Gaussian `exp(−(x − mean)² / (2 sigma²))` (`sigma > 0`).
    Gaussian {
        /// Centre.
        mean: T,
        /// Width.
        sigma: T,
    },
}

impl<T: Real> Membership<T> {
    /// Degree of membership of `x`. NaN in, NaN out (the engine screens its inputs).
    #[inline]
    pub fn degree(&self, x: T) -> T {
        let (zero, one) = (T::zero(), T::one());
        match *self {
            Membership::Triangle { a, b, c } => {
                if x == b {
                    one
                } else if x <= a || x >= c {
                    zero
                } else if x < b {
                    (x - a) / (b - a)
                } else {
                    (c - x) / (c - b)
                }
            }
            Membership::Trapezoid { a, b, c, d } => {
                if x >= b && x <= c {
                    one
                } else if x <= a || x >= d {
                    zero
                } else if x < b {
                    (x - a) / (b - a)
                } else {
                    (d - x) / (d - c)
                }
            }
            Membership::LeftShoulder { c, d } => {
                if x <= c {
                    one
                } else if x >= d {
                    zero
                } else {
                    (d - x) / (d - c)
                }
            }
            Membership::RightShoulder { a, b } => {
                if x >= b {
                    one
                } else if x <= a {
                    zero
                } else {
                    (x - a) / (b - a)
                }
            }
            Membership::Gaussian { mean, sigma } => {
                let z = (x - mean) / sigma;
                math::exp(T::c(-0.5) * z * z)
            }
        }
    }

    /// These parameters rounded to scalar `U`.
    pub fn cast<U: Real>(&self) -> Membership<U> {
        let c = |x: T| U::c(x.to_f64());
        match *self {
            Membership::Triangle { a, b, c: cc } => Membership::Triangle { a: c(a), b: c(b), c: c(cc) },
            Membership::Trapezoid { a, b, c: cc, d } => {
                Membership::Trapezoid { a: c(a), b: c(b), c: c(cc), d: c(d) }
            }
            Membership::LeftShoulder { c: cc, d } => Membership::LeftShoulder { c: c(cc), d: c(d) },
            Membership::RightShoulder { a, b } => Membership::RightShoulder { a: c(a), b: c(b) },
            Membership::Gaussian { mean, sigma } => Membership::Gaussian { mean: c(mean), sigma: c(sigma) },
        }
    }

    /// The point used as the singleton consequent: the peak (or the middle of a plateau, or the
    /// plateau's inner end for shoulders).
    pub fn centre(&self) -> T {
        match *self {
            Membership::Triangle { b, .. } => b,
            Membership::Trapezoid { b, c, .. } => T::c(0.5) * (b + c),
            Membership::LeftShoulder { c, .. } => c,
            Membership::RightShoulder { b, .. } => b,
            Membership::Gaussian { mean, .. } => mean,
        }
    }
}

impl Membership<f64> {
    /// Checks the parameters are finite and ordered; `field` names the term in errors.
    pub fn validate(&self, field: &'static str) -> Result<(), Error> {
        let ordered = |p: &[f64]| -> Result<(), Error> {
            check::all_finite(field, p)?;
            for i in 1..p.len() {
                if p[i] < p[i - 1] {
                    return Err(Error::invalid_at(field, i, p[i], "parameters must be non-decreasing"));
                }
            }
            if p[p.len() - 1] <= p[0] {
                return Err(Error::invalid_at(field, 0, p[0], "support must have positive width"));
            }
            Ok(())
        };
        match *self {
            Membership::Triangle { a, b, c } => ordered(&[a, b, c]),
            Membership::Trapezoid { a, b, c, d } => ordered(&[a, b, c, d]),
            Membership::LeftShoulder { c, d } => ordered(&[c, d]),
            Membership::RightShoulder { a, b } => ordered(&[a, b]),
            Membership::Gaussian { mean, sigma } => {
                check::finite(field, mean)?;
                check::positive(field, sigma)
            }
        }
    }
}
