//! Linguistic variables: a range and `N` terms.
use crate::error::check;
use crate::fuzzy::membership::Membership;
use crate::scalar::Real;
use crate::Error;

/// A linguistic variable over `[min, max]` with `N` terms.
///
/// A *uniform* variable ([`Variable::uniform`]) has `N` evenly spaced centres, triangles with 50 %
/// overlap and saturating shoulders at both ends: an input beyond the range takes the outer term with
/// degree 1. The engine evaluates such variables on a fast path that touches only the two active terms.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Variable<const N: usize, T: Real = f64> {
    min: T,
    max: T,
    terms: [Membership<T>; N],
    centres: [T; N],
    uniform: bool,
}

impl<const N: usize> Variable<N> {
    /// The uniform 50 %-overlap partition of `[min, max]` into `N ≥ 2` terms (SPEC A4).
    #[inline(always)]
    pub fn uniform(min: f64, max: f64) -> Result<Self, Error> {
        Self::check_range(min, max)?;
        if N < 2 {
            return Err(Error::SizeMismatch { field: "fuzzy.variable.terms", expected: 2, found: N });
        }
        // Interpolated from both ends, so a symmetric range gives exactly mirrored centres.
        let n = (N - 1) as f64;
        let centres: [f64; N] = core::array::from_fn(|i| (min * (n - i as f64) + max * i as f64) / n);
        // The cells are located by counting centres (`active_pair`): they must ascend strictly.
        if centres.windows(2).any(|w| w[0] >= w[1]) {
            return Err(Error::invalid(
                "fuzzy.variable.range",
                max - min,
                "too narrow for distinct centres at its magnitude",
            ));
        }
        let terms = core::array::from_fn(|i| {
            if i == 0 {
                Membership::LeftShoulder { c: centres[0], d: centres[1] }
            } else if i == N - 1 {
                Membership::RightShoulder { a: centres[N - 2], b: centres[N - 1] }
            } else {
                Membership::Triangle { a: centres[i - 1], b: centres[i], c: centres[i + 1] }
            }
        });
        Ok(Variable { min, max, terms, centres, uniform: true })
    }

    /// A variable with the given terms (validated). Evaluated by the full engine.
    pub fn new(min: f64, max: f64, terms: [Membership; N]) -> Result<Self, Error> {
        Self::check_range(min, max)?;
        if N == 0 {
            return Err(Error::SizeMismatch { field: "fuzzy.variable.terms", expected: 1, found: 0 });
        }
        for t in &terms {
            t.validate("fuzzy.variable.terms")?;
        }
        let centres = core::array::from_fn(|i| terms[i].centre());
        Ok(Variable { min, max, terms, centres, uniform: false })
    }

    fn check_range(min: f64, max: f64) -> Result<(), Error> {
        check::finite("fuzzy.variable.min", min)?;
        check::finite("fuzzy.variable.max", max)?;
        if max <= min {
            return Err(Error::invalid(
                "fuzzy.variable.max",
                max,
                "range is empty or inverted: must be > min",
            ));
        }
        Ok(())
    }
}

impl<const N: usize, T: Real> Variable<N, T> {
    /// This variable rounded to scalar `U` (ranges, terms, centres and the cell-locating factor, each
    /// rounded from its f64 value).
    #[inline(always)]
    pub fn cast<U: Real>(&self) -> Variable<N, U> {
        let c = |x: T| U::c(x.to_f64());
        Variable {
            min: c(self.min),
            max: c(self.max),
            terms: self.terms.map(|t| t.cast()),
            centres: self.centres.map(c),
            uniform: self.uniform,
        }
    }

    /// Lower end of the range.
    pub fn min(&self) -> T {
        self.min
    }

    /// Upper end of the range.
    pub fn max(&self) -> T {
        self.max
    }

    /// The terms.
    pub fn terms(&self) -> &[Membership<T>; N] {
        &self.terms
    }

    /// The terms' centres (singleton positions).
    pub fn centres(&self) -> &[T; N] {
        &self.centres
    }

    /// True for a [`Variable::uniform`] partition.
    pub fn is_uniform(&self) -> bool {
        self.uniform
    }

    /// Degrees of every term at `x`.
    #[inline]
    pub fn fuzzify(&self, x: T) -> [T; N] {
        core::array::from_fn(|i| self.terms[i].degree(x))
    }

    /// Uniform partitions only: the index `i` and degrees `(μ_i, μ_{i+1})` of the two terms that can
    /// be non-zero at `x`, computed with the very formulas of [`Membership::degree`] so the fast path
    /// reproduces the full evaluation bit for bit.
    #[inline(always)]
    pub(crate) fn active_pair(&self, x: T) -> (usize, T, T) {
        let c = &self.centres;
        if x <= c[0] {
            return (0, T::one(), T::zero());
        }
        if x >= c[N - 1] {
            return (N - 2, T::zero(), T::one());
        }
        // c[0] < x < c[N−1]: the cell `i` with c[i] ≤ x < c[i+1] is the count of inner centres ≤ x
        // (the centres ascend; a NaN counts none). No loop: the lane loop's `TableLanes` counts the
        // same way, in vector compares.
        let i = c[1..N - 1].iter().fold(0, |n, &ck| n + usize::from(ck <= x));
        let (lo, hi) = (c[i], c[i + 1]);
        // At x == lo the formulas give exactly (1, 0), as the triangle's peak does.
        (i, (hi - x) / (hi - lo), (x - lo) / (hi - lo))
    }
}
