//! T-norms (AND, implication), S-norms (OR, aggregation) and hedges, with fuzzylite's formulas and
//! its tolerance in the comparisons ([`Cmp`]).
use num_traits::Float;

use crate::fuzzy::general::term::Cmp;

/// fuzzylite's `Op::min`: a NaN argument is ignored; otherwise `a < b ? a : b`. Written as
/// selects, which compile without branches (`minsd` and blends): the comparison is data-dependent.
#[inline(always)]
pub(crate) fn fmin(a: f64, b: f64) -> f64 {
    let m = if a < b { a } else { b };
    let m = if b.is_nan() { a } else { m };
    if a.is_nan() {
        b
    } else {
        m
    }
}

/// fuzzylite's `Op::max`: a NaN argument is ignored; otherwise `a > b ? a : b`.
#[inline(always)]
pub(crate) fn fmax(a: f64, b: f64) -> f64 {
    let m = if a > b { a } else { b };
    let m = if b.is_nan() { a } else { m };
    if a.is_nan() {
        b
    } else {
        m
    }
}

/// A triangular norm: the conjunction (`and`) and the implication of a rule block.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum TNorm {
    /// `min(a, b)`.
    Minimum,
    /// `a b`.
    AlgebraicProduct,
    /// `max(0, a + b − 1)`.
    BoundedDifference,
    /// `min(a, b)` if `max(a, b) = 1`, else 0.
    DrasticProduct,
    /// `a b / (2 − (a + b − a b))`.
    EinsteinProduct,
    /// `a b / (a + b − a b)` (0 when `a + b = 0`).
    HamacherProduct,
    /// `min(a, b)` if `a + b > 1`, else 0.
    NilpotentMinimum,
}

/// A triangular conorm: the disjunction (`or`) of a rule block and an output's aggregation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum SNorm {
    /// `max(a, b)`.
    Maximum,
    /// `a + b − a b`.
    AlgebraicSum,
    /// `min(1, a + b)`.
    BoundedSum,
    /// `max(a, b)` if `min(a, b) = 0`, else 1.
    DrasticSum,
    /// `(a + b) / (1 + a b)`.
    EinsteinSum,
    /// `(a + b − 2ab) / (1 − ab)` (1 when `ab = 1`).
    HamacherSum,
    /// `max(a, b)` if `a + b < 1`, else 1.
    NilpotentMaximum,
    /// `(a + b) / max(1, a + b)`.
    NormalizedSum,
    /// `a + b`.
    UnboundedSum,
}

/// The t-norm names, `|`-separated (the `.fll` keywords).
pub const TNORM_NAMES: &str =
    "Minimum|AlgebraicProduct|BoundedDifference|DrasticProduct|EinsteinProduct|HamacherProduct|NilpotentMinimum";
/// The s-norm names, `|`-separated (the `.fll` keywords).
pub const SNORM_NAMES: &str = "Maximum|AlgebraicSum|BoundedSum|DrasticSum|EinsteinSum|HamacherSum|\
NilpotentMaximum|NormalizedSum|UnboundedSum";

impl TNorm {
    /// All t-norms.
    pub const ALL: [TNorm; 7] = [
        TNorm::Minimum,
        TNorm::AlgebraicProduct,
        TNorm::BoundedDifference,
        TNorm::DrasticProduct,
        TNorm::EinsteinProduct,
        TNorm::HamacherProduct,
        TNorm::NilpotentMinimum,
    ];

    /// The fuzzylite class name.
    pub fn name(self) -> &'static str {
        match self {
            TNorm::Minimum => "Minimum",
            TNorm::AlgebraicProduct => "AlgebraicProduct",
            TNorm::BoundedDifference => "BoundedDifference",
            TNorm::DrasticProduct => "DrasticProduct",
            TNorm::EinsteinProduct => "EinsteinProduct",
            TNorm::HamacherProduct => "HamacherProduct",
            TNorm::NilpotentMinimum => "NilpotentMinimum",
        }
    }

    /// The t-norm of that fuzzylite name.
    pub fn from_name(name: &str) -> Option<TNorm> {
        TNorm::ALL.into_iter().find(|t| t.name() == name)
    }

    /// `T(a, b)`.
    #[inline(always)]
    pub fn compute(self, a: f64, b: f64, cmp: Cmp) -> f64 {
        match self {
            TNorm::Minimum => fmin(a, b),
            TNorm::AlgebraicProduct => a * b,
            TNorm::BoundedDifference => fmax(0.0, a + b - 1.0),
            TNorm::DrasticProduct => {
                if cmp.eq(fmax(a, b), 1.0) {
                    fmin(a, b)
                } else {
                    0.0
                }
            }
            TNorm::EinsteinProduct => (a * b) / (2.0 - (a + b - a * b)),
            TNorm::HamacherProduct => {
                if cmp.eq(a + b, 0.0) {
                    0.0
                } else {
                    (a * b) / (a + b - a * b)
                }
            }
            TNorm::NilpotentMinimum => {
                if cmp.gt(a + b, 1.0) {
                    fmin(a, b)
                } else {
                    0.0
                }
            }
        }
    }
}

impl SNorm {
    /// All s-norms.
    pub const ALL: [SNorm; 9] = [
        SNorm::Maximum,
        SNorm::AlgebraicSum,
        SNorm::BoundedSum,
        SNorm::DrasticSum,
        SNorm::EinsteinSum,
        SNorm::HamacherSum,
        SNorm::NilpotentMaximum,
        SNorm::NormalizedSum,
        SNorm::UnboundedSum,
    ];

    /// The fuzzylite class name.
    pub fn name(self) -> &'static str {
        match self {
            SNorm::Maximum => "Maximum",
            SNorm::AlgebraicSum => "AlgebraicSum",
            SNorm::BoundedSum => "BoundedSum",
            SNorm::DrasticSum => "DrasticSum",
            SNorm::EinsteinSum => "EinsteinSum",
            SNorm::HamacherSum => "HamacherSum",
            SNorm::NilpotentMaximum => "NilpotentMaximum",
            SNorm::NormalizedSum => "NormalizedSum",
            SNorm::UnboundedSum => "UnboundedSum",
        }
    }

    /// The s-norm of that fuzzylite name.
    pub fn from_name(name: &str) -> Option<SNorm> {
        SNorm::ALL.into_iter().find(|s| s.name() == name)
    }

    /// `S(a, b)`.
    #[inline(always)]
    pub fn compute(self, a: f64, b: f64, cmp: Cmp) -> f64 {
        match self {
            SNorm::Maximum => fmax(a, b),
            SNorm::AlgebraicSum => a + b - (a * b),
            SNorm::BoundedSum => fmin(1.0, a + b),
            SNorm::DrasticSum => {
                if cmp.eq(fmin(a, b), 0.0) {
                    fmax(a, b)
                } else {
                    1.0
                }
            }
            SNorm::EinsteinSum => (a + b) / (1.0 + a * b),
            SNorm::HamacherSum => {
                if cmp.eq(a * b, 1.0) {
                    1.0
                } else {
                    (a + b - 2.0 * a * b) / (1.0 - a * b)
                }
            }
            SNorm::NilpotentMaximum => {
                if cmp.lt(a + b, 1.0) {
                    fmax(a, b)
                } else {
                    1.0
                }
            }
            SNorm::NormalizedSum => (a + b) / fmax(1.0, a + b),
            SNorm::UnboundedSum => a + b,
        }
    }
}

/// A linguistic hedge on a proposition (`x is very A`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Hedge {
    /// `1 − μ`.
    Not,
    /// `μ²`.
    Very,
    /// `√μ`.
    Somewhat,
    /// `2μ²` up to ½, then `1 − 2(1 − μ)²`.
    Extremely,
    /// `√(μ/2)` up to ½, then `1 − √((1 − μ)/2)`.
    Seldom,
    /// Always 1 (the proposition names no term).
    Any,
}

/// The hedge names, `|`-separated (the rule keywords).
pub const HEDGE_NAMES: &str = "not|very|somewhat|extremely|seldom|any";

impl Hedge {
    /// All hedges.
    pub const ALL: [Hedge; 6] =
        [Hedge::Not, Hedge::Very, Hedge::Somewhat, Hedge::Extremely, Hedge::Seldom, Hedge::Any];

    /// The rule keyword.
    pub fn name(self) -> &'static str {
        match self {
            Hedge::Not => "not",
            Hedge::Very => "very",
            Hedge::Somewhat => "somewhat",
            Hedge::Extremely => "extremely",
            Hedge::Seldom => "seldom",
            Hedge::Any => "any",
        }
    }

    /// The hedge of that keyword.
    pub fn from_name(name: &str) -> Option<Hedge> {
        Hedge::ALL.into_iter().find(|h| h.name() == name)
    }

    /// The hedged degree.
    #[inline]
    pub fn apply(self, x: f64, cmp: Cmp) -> f64 {
        match self {
            Hedge::Not => 1.0 - x,
            Hedge::Very => x * x,
            Hedge::Somewhat => Float::sqrt(x),
            Hedge::Extremely => {
                if cmp.le(x, 0.5) {
                    2.0 * x * x
                } else {
                    let y = 1.0 - x;
                    1.0 - 2.0 * y * y
                }
            }
            Hedge::Seldom => {
                if cmp.le(x, 0.5) {
                    Float::sqrt(0.5 * x)
                } else {
                    1.0 - Float::sqrt(0.5 * (1.0 - x))
                }
            }
            Hedge::Any => 1.0,
        }
    }
}

/// Up to [`MAX_HEDGES`] hedges of one proposition, in reading order (`not very A` is
/// `[Not, Very]`; applied right to left).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Hedges {
    list: [u8; MAX_HEDGES],
    len: u8,
}

/// Largest number of hedges on one proposition.
pub const MAX_HEDGES: usize = 4;

impl Hedges {
    /// No hedges.
    pub const NONE: Hedges = Hedges { list: [0; MAX_HEDGES], len: 0 };

    /// Appends a hedge; an error when [`MAX_HEDGES`] are already there.
    pub fn push(&mut self, h: Hedge) -> Result<(), crate::Error> {
        if self.len as usize == MAX_HEDGES {
            return Err(crate::Error::SizeMismatch {
                field: "fuzzy.rule.hedges",
                expected: MAX_HEDGES,
                found: MAX_HEDGES + 1,
            });
        }
        self.list[self.len as usize] = h as u8;
        self.len += 1;
        Ok(())
    }

    /// Number of hedges.
    pub fn len(&self) -> usize {
        self.len as usize
    }

    /// True when there are none.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The `i`-th hedge in reading order.
    pub fn get(&self, i: usize) -> Hedge {
        Hedge::ALL[self.list[i] as usize]
    }

    /// True when the last hedge is `any` (fuzzylite then ignores the term).
    pub fn ends_with_any(&self) -> bool {
        self.len > 0 && self.get(self.len as usize - 1) == Hedge::Any
    }

    /// Applies the hedges right to left.
    #[inline]
    pub fn apply(&self, mut x: f64, cmp: Cmp) -> f64 {
        for i in (0..self.len as usize).rev() {
            x = self.get(i).apply(x, cmp);
        }
        x
    }

    /// Iterates in reading order.
    pub fn iter(&self) -> impl Iterator<Item = Hedge> + '_ {
        (0..self.len as usize).map(|i| self.get(i))
    }
}
