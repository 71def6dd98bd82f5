//! Scalar math routed through `num_traits::Float`, so the same code uses std's or libm's functions.
//! `sin_cos`, the hot path's one transcendental, is libm's in every build: sine and cosine share
//! one argument reduction, and results do not depend on the platform's libc.
use num_traits::Float;

#[inline(always)]
pub(crate) fn sin_cos(x: f64) -> (f64, f64) {
    libm::sincos(x)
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
pub(crate) fn exp(x: f64) -> f64 {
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
pub(crate) fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        x * 0.0
    }
}
