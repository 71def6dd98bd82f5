//! [`Lanes`]: `L` independent `f64` values that are computed together, one per scenario of a lane
//! group ([`sim::lanes`](crate::sim::lanes)).
//!
//! Every operation is the scalar IEEE operation applied lane by lane — no fused multiply-add, no
//! reassociation — so lane `l` holds exactly the bits the scalar code computes for its scenario.
//! The element loops have a fixed trip count and no branches, so the compiler turns them into
//! SIMD instructions (two `f64` per SSE2 register, four per AVX2 register); nothing here is
//! `unsafe` or target-specific.
use core::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

mod sincos;

/// `L` lanes of `f64`.
///
/// ```
/// use rafsmc_core::lane::Lanes;
/// let a = Lanes([1.0, 2.0, 3.0, 4.0]);
/// let b = Lanes::splat(0.5);
/// assert_eq!((a * b + a).0, [1.5, 3.0, 4.5, 6.0]);
/// ```
#[derive(Clone, Copy, PartialEq, Debug)]
pub struct Lanes<const L: usize>(pub [f64; L]);

impl<const L: usize> Default for Lanes<L> {
    fn default() -> Self {
        Lanes([0.0; L])
    }
}

impl<const L: usize> Lanes<L> {
    /// Every lane `x`.
    #[inline(always)]
    pub const fn splat(x: f64) -> Self {
        Lanes([x; L])
    }

    /// `f(a_l)` lane by lane.
    #[inline(always)]
    pub fn map(self, f: impl Fn(f64) -> f64) -> Self {
        let mut out = self;
        for v in out.0.iter_mut() {
            *v = f(*v);
        }
        out
    }

    /// `|a_l|`.
    #[inline(always)]
    pub fn abs(self) -> Self {
        self.map(f64::abs)
    }

    /// `mask_l ? a_l : b_l`, by bits (no branch: a blend instruction).
    #[inline(always)]
    pub fn select(mask: Mask<L>, a: Self, b: Self) -> Self {
        let mut out = b;
        for l in 0..L {
            let m = mask.0[l];
            out.0[l] = f64::from_bits((a.0[l].to_bits() & m) | (b.0[l].to_bits() & !m));
        }
        out
    }

    /// `a_l > b_l` (false for NaN).
    #[inline(always)]
    pub fn gt(self, b: Self) -> Mask<L> {
        let mut m = Mask([0; L]);
        for l in 0..L {
            m.0[l] = if self.0[l] > b.0[l] { !0 } else { 0 };
        }
        m
    }

    /// `a_l < b_l` (false for NaN).
    #[inline(always)]
    pub fn lt(self, b: Self) -> Mask<L> {
        b.gt(self)
    }

    /// `a_l <= b_l` (false for NaN).
    #[inline(always)]
    pub fn le(self, b: Self) -> Mask<L> {
        let mut m = Mask([0; L]);
        for l in 0..L {
            m.0[l] = if self.0[l] <= b.0[l] { !0 } else { 0 };
        }
        m
    }

    /// `(sin a_l, cos a_l)` `[a: rad]`, each lane with the bits of `libm::sincos(a_l)` (the
    /// scalar path's `sin_cos`), computed for all lanes together.
    ///
    /// ```
    /// use rafsmc_core::lane::Lanes;
    /// let x = [0.3, -1.2, 2.0, 1e9];
    /// let (s, c) = Lanes(x).sin_cos();
    /// for l in 0..4 {
    ///     let (ls, lc) = libm::sincos(x[l]);
    ///     assert_eq!((s.0[l].to_bits(), c.0[l].to_bits()), (ls.to_bits(), lc.to_bits()));
    /// }
    /// ```
    #[inline(always)]
    pub fn sin_cos(self) -> (Self, Self) {
        sincos::sin_cos(self)
    }

    /// The sign with `sign(±0) = ±0` and NaN kept — `1`, `−1`, or `x · 0`, as the scalar `sign`.
    #[inline(always)]
    pub fn sign(self) -> Self {
        let zero = Lanes::splat(0.0);
        let r = self * zero;
        let r = Lanes::select(self.gt(zero), Lanes::splat(1.0), r);
        Lanes::select(self.lt(zero), Lanes::splat(-1.0), r)
    }
}

/// A per-lane condition as all-ones / all-zeros bit patterns, the form vector compares produce.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub struct Mask<const L: usize>(pub [u64; L]);

impl<const L: usize> Mask<L> {
    /// From per-lane booleans.
    #[inline(always)]
    pub fn from_bools(b: &[bool; L]) -> Self {
        let mut m = Mask([0; L]);
        for l in 0..L {
            m.0[l] = if b[l] { !0 } else { 0 };
        }
        m
    }

    /// Every lane.
    #[inline(always)]
    pub fn all(&self) -> bool {
        self.0.iter().fold(!0u64, |a, m| a & m) != 0
    }

    /// Both.
    #[inline(always)]
    pub fn and(self, o: Self) -> Self {
        let mut m = self;
        for l in 0..L {
            m.0[l] &= o.0[l];
        }
        m
    }

    /// Either.
    #[inline(always)]
    pub fn or(self, o: Self) -> Self {
        let mut m = self;
        for l in 0..L {
            m.0[l] |= o.0[l];
        }
        m
    }
}

macro_rules! binary {
    ($tr:ident, $f:ident, $tra:ident, $fa:ident, $op:tt) => {
        impl<const L: usize> $tr for Lanes<L> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, rhs: Self) -> Self {
                let mut out = self;
                for l in 0..L {
                    out.0[l] = self.0[l] $op rhs.0[l];
                }
                out
            }
        }
        impl<const L: usize> $tra for Lanes<L> {
            #[inline(always)]
            fn $fa(&mut self, rhs: Self) {
                *self = *self $op rhs;
            }
        }
    };
}

binary!(Add, add, AddAssign, add_assign, +);
binary!(Sub, sub, SubAssign, sub_assign, -);
binary!(Mul, mul, MulAssign, mul_assign, *);
binary!(Div, div, DivAssign, div_assign, /);

impl<const L: usize> Neg for Lanes<L> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        self.map(|x| -x)
    }
}

impl<const L: usize> num_traits::Zero for Lanes<L> {
    #[inline(always)]
    fn zero() -> Self {
        Lanes([0.0; L])
    }
    fn is_zero(&self) -> bool {
        self.0.iter().all(|x| *x == 0.0)
    }
}

impl<const L: usize> num_traits::One for Lanes<L> {
    #[inline(always)]
    fn one() -> Self {
        Lanes([1.0; L])
    }
}
