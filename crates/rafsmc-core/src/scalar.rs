//! The scalar the controllers compute in: [`Real`], implemented for `f64` (the host and the
//! simulation) and `f32` (a Cortex-M4F's single-precision FPU).
//!
//! Everything a law needs — the nominal model, the fuzzy engine, the six laws and `ctc` — is generic
//! over `T: Real` with `T = f64` by default, so `Arm`, `Smc`, `State<3>`, … keep meaning the f64
//! types. Configuration stays in f64 and is rounded to `T` once, when a law is built; the f64
//! instantiation performs exactly the operations of a hand-written f64 version (same bits).
//!
//! The one transcendental of the control path, [`Real::sincos`], is the same code on every build, so
//! a host and a bare-metal target compute the same bits: libm's `sincos` for `f64`, and
//! [`sincos_f32`] for `f32` (f32 arithmetic only; libm's `sincosf` evaluates in f64, which a
//! Cortex-M4F emulates in software at about ten times the cost of the whole control law). Other functions (`exp` for
//! Gaussian terms, `sqrt`, …) come from [`num_traits::Float`]: std's on the host, libm's without std.
use core::fmt::Debug;
use core::ops::{AddAssign, DivAssign, MulAssign, SubAssign};

/// A floating-point scalar for the controllers: IEEE `f64` or `f32`.
///
/// ```
/// use rafsmc_core::scalar::Real;
/// assert_eq!(<f32 as Real>::c(0.1), 0.1_f32);
/// let (s, c) = 0.5_f64.sincos();
/// assert!((s * s + c * c - 1.0).abs() < 1e-15);
/// ```
pub trait Real:
    nalgebra::Scalar
    + num_traits::Float
    + AddAssign
    + SubAssign
    + MulAssign
    + DivAssign
    + Copy
    + Default
    + Debug
    + Send
    + Sync
    + 'static
{
    /// Bytes in the IEEE representation (4 or 8).
    const BYTES: usize;
    /// The type's name, `"f32"` or `"f64"`.
    const NAME: &'static str;

    /// An `f64` constant or configuration value rounded to this type (exact for `f64`).
    fn c(x: f64) -> Self;
    /// The value as `f64` (exact).
    fn to_f64(self) -> f64;
    /// `(sin x, cos x)` from libm, with one shared argument reduction.
    fn sincos(self) -> (Self, Self);
    /// The IEEE bits, widened to `u64`.
    fn to_bits_u64(self) -> u64;
}

impl Real for f64 {
    const BYTES: usize = 8;
    const NAME: &'static str = "f64";
    #[inline(always)]
    fn c(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self
    }
    #[inline(always)]
    fn sincos(self) -> (Self, Self) {
        libm::sincos(self)
    }
    #[inline(always)]
    fn to_bits_u64(self) -> u64 {
        self.to_bits()
    }
}

impl Real for f32 {
    const BYTES: usize = 4;
    const NAME: &'static str = "f32";
    #[inline(always)]
    fn c(x: f64) -> Self {
        x as f32
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self as f64
    }
    #[inline(always)]
    fn sincos(self) -> (Self, Self) {
        sincos_f32(self)
    }
    #[inline(always)]
    fn to_bits_u64(self) -> u64 {
        self.to_bits() as u64
    }
}

/// Below this `|x|` `[rad]` [`sincos_f32`] reduces by its three-part π/2; above (and for NaN, ±inf)
/// it calls libm's `sincosf`.
pub const SINCOS_F32_RANGE: f32 = 8192.0;

// π/2 = P1 + P2 + P3: P1 and P2 have at most 11 significant bits, so `k P1` and `k P2` are exact for
// the |k| ≤ 2¹³ that |x| ≤ 8192 gives (Cody–Waite reduction).
const PIO2_1: f32 = 1.5703125;
const PIO2_2: f32 = 4.837_513e-4;
const PIO2_3: f32 = 7.549_79e-8;
// Minimax polynomials of sin and cos on [−π/4, π/4] (the classic single-precision coefficients).
const S1: f32 = -1.666_665_5e-1;
const S2: f32 = 8.332_161e-3;
const S3: f32 = -1.951_529_6e-4;
const C1: f32 = 4.166_664_6e-2;
const C2: f32 = -1.388_731_6e-3;
const C3: f32 = 2.443_315_7e-5;

/// `(sin x, cos x)` in single precision using f32 arithmetic only (about 40 instructions on a
/// Cortex-M4F): `x = k π/2 + r` with `k` the nearest integer to `2x/π`, then polynomials in `r`
/// and the quadrant `k mod 4`. Within 8e-8 absolute of the exact values for `|x| ≤ 8192`
/// (7.7e-8 worst on 10⁷ points tested against f64 `sincos`); beyond [`SINCOS_F32_RANGE`] it defers to
/// `libm::sincosf`.
///
/// ```
/// let (s, c) = rafsmc_core::scalar::sincos_f32(1.0);
/// assert!((s as f64 - 1f64.sin()).abs() < 8e-8 && (c as f64 - 1f64.cos()).abs() < 8e-8);
/// ```
#[inline]
pub fn sincos_f32(x: f32) -> (f32, f32) {
    if x.is_nan() || num_traits::Float::abs(x) > SINCOS_F32_RANGE {
        return libm::sincosf(x);
    }
    // Adding and subtracting 1.5 · 2²³ rounds to the nearest integer (|2x/π| < 2²²).
    const ROUND: f32 = 12_582_912.0;
    let k = (x * core::f32::consts::FRAC_2_PI + ROUND) - ROUND;
    let r = ((x - k * PIO2_1) - k * PIO2_2) - k * PIO2_3;
    let z = r * r;
    let s = ((S3 * z + S2) * z + S1) * z * r + r;
    let c = ((C3 * z + C2) * z + C1) * z * z - 0.5 * z + 1.0;
    match (k as i32) & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}
