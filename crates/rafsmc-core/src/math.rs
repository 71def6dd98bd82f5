//! Scalar math routed through `num_traits::Float`, so the same code uses std's or libm's functions.
//! `sin_cos`, the hot path's one transcendental, is libm's in every build: sine and cosine share
//! one argument reduction, and results do not depend on the platform's libc.
use num_traits::Float;

use crate::scalar::Real;

#[inline(always)]
pub(crate) fn sin_cos<T: Real>(x: T) -> (T, T) {
    x.sincos()
}

#[inline(always)]
pub(crate) fn sin(x: f64) -> f64 {
    Float::sin(x)
}

#[inline(always)]
pub(crate) fn cos(x: f64) -> f64 {
    Float::cos(x)
}

#[inline(always)]
pub(crate) fn tanh(x: f64) -> f64 {
    Float::tanh(x)
}

#[inline(always)]
pub(crate) fn sqrt(x: f64) -> f64 {
    Float::sqrt(x)
}

#[inline(always)]
pub(crate) fn exp<T: Real>(x: T) -> T {
    Float::exp(x)
}

#[inline(always)]
pub(crate) fn floor(x: f64) -> f64 {
    Float::floor(x)
}

#[inline(always)]
pub(crate) fn round(x: f64) -> f64 {
    Float::round(x)
}

/// sign with sign(0) = 0 (SPEC A6), NaN stays NaN.
#[inline(always)]
pub(crate) fn sign<T: Real>(x: T) -> T {
    let zero = T::zero();
    if x > zero {
        T::one()
    } else if x < zero {
        -T::one()
    } else {
        x * zero
    }
}
