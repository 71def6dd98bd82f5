//! Joint sines and cosines, evaluated once per configuration and shared: the simulation hands the
//! ones of `x_k` to the controller and to the first RK4 stage, and moves them to the other stages
//! by a small-angle rotation instead of calling `sin_cos` again.
use crate::math;
use crate::model::Vector;
use crate::scalar::Real;

/// Above this `|δ|` `[rad]` [`JointTrig::advanced`] calls `sin_cos` instead of rotating. Below it
/// the series of [`sin_cos_small`] are exact to rounding: the first dropped terms, `δ⁷/7!` and
/// `δ⁸/8!`, are below 4e-19. An RK4 stage moves a joint by `q̇ h/2`, far below this at the paper's
/// `h = 2e-5 s`.
pub const SMALL_ANGLE: f64 = 1.0 / 128.0;

/// `sin q_i` and `cos q_i` of every joint angle `q_i` `[rad]`.
///
/// ```
/// use rafsmc_core::model::trig::JointTrig;
/// use nalgebra::Vector3;
/// let q = Vector3::new(0.3_f64, -1.2, 2.0);
/// let dq = Vector3::new(1e-4, -2e-4, 3e-4);
/// let moved = JointTrig::new(&q).advanced(&(q + dq), &dq);
/// let exact = JointTrig::new(&(q + dq));
/// for i in 0..3 {
///     assert!((moved.sin[i] - exact.sin[i]).abs() < 1e-15);
///     assert!((moved.cos[i] - exact.cos[i]).abs() < 1e-15);
/// }
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointTrig<const N: usize, T: Real = f64> {
    /// `sin q_i`.
    pub sin: [T; N],
    /// `cos q_i`.
    pub cos: [T; N],
}

impl<const N: usize, T: Real> JointTrig<N, T> {
    /// One `sin_cos` per joint.
    #[inline]
    pub fn new(q: &Vector<N, T>) -> Self {
        let mut t = JointTrig { sin: [T::zero(); N], cos: [T::zero(); N] };
        for i in 0..N {
            (t.sin[i], t.cos[i]) = math::sin_cos(q[i]);
        }
        t
    }

    /// The sines and cosines at `q_new = q + dq` from those at `q` (`self`):
    /// `sin(q + δ) = sin q + (sin q (cos δ − 1) + cos q sin δ)`,
    /// `cos(q + δ) = cos q + (cos q (cos δ − 1) − sin q sin δ)`, with `sin δ` and `cos δ − 1` from
    /// their Taylor series. A joint with `|δ| > SMALL_ANGLE` (or a non-finite `δ`) is evaluated at
    /// `q_new` directly. The result is within about one unit in the last place of `sin_cos(q_new)`.
    #[inline(always)]
    pub fn advanced(&self, q_new: &Vector<N, T>, dq: &Vector<N, T>) -> Self {
        let mut t = JointTrig { sin: [T::zero(); N], cos: [T::zero(); N] };
        let small = T::c(SMALL_ANGLE);
        for i in 0..N {
            let d = dq[i];
            (t.sin[i], t.cos[i]) = if d.abs() <= small {
                let (sd, cm1) = sin_cos_small(d);
                let (s, c) = (self.sin[i], self.cos[i]);
                (s + (s * cm1 + c * sd), c + (c * cm1 - s * sd))
            } else {
                direct(q_new[i])
            };
        }
        t
    }
}

/// The rare large (or non-finite) move, kept out of the hot loop.
#[cold]
#[inline(never)]
fn direct<T: Real>(q: T) -> (T, T) {
    math::sin_cos(q)
}

/// `(sin δ, cos δ − 1)` for `|δ| ≤ SMALL_ANGLE` by the Taylor series to `δ⁵` and `δ⁶` (Horner form).
#[inline]
pub fn sin_cos_small<T: Real>(d: T) -> (T, T) {
    let d2 = d * d;
    let s = d + d * d2 * (T::c(-1.0 / 6.0) + d2 * T::c(1.0 / 120.0));
    let cm1 = d2 * (T::c(-0.5) + d2 * (T::c(1.0 / 24.0) + d2 * T::c(-1.0 / 720.0)));
    (s, cm1)
}
