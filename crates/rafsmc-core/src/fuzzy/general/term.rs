//! The terms of a general fuzzy system: membership functions `μ(x)` (scaled by an optional
//! height) and the Takagi–Sugeno consequents `Constant` and `Linear`.
//!
//! Each formula is fuzzylite's (C++ 6/7). In the `fuzzylite` profile comparisons carry its
//! tolerance `ε = 1e-6` (`a ≈ b` when `|a − b| < ε`); the `matlab` profile compares exactly
//! ([`Cmp`]). A NaN input gives NaN.
use num_traits::Float;

/// Comparisons with a tolerance: fuzzylite's `Op::isEq/isLt/isLE/isGt/isGE` with `macheps = eps`
/// (`eps = 0` compares exactly).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cmp {
    /// The tolerance `ε` (fuzzylite: `1e-6`; MATLAB: `0`).
    pub eps: f64,
}

impl Cmp {
    /// `a ≈ b`: equal, within `ε`, or both NaN.
    #[inline(always)]
    pub fn eq(self, a: f64, b: f64) -> bool {
        a == b || (a - b).abs() < self.eps || (a.is_nan() && b.is_nan())
    }
    /// `a < b` and not `a ≈ b`.
    #[inline(always)]
    pub fn lt(self, a: f64, b: f64) -> bool {
        a < b && !self.eq(a, b)
    }
    /// `a < b` or `a ≈ b`.
    #[inline(always)]
    pub fn le(self, a: f64, b: f64) -> bool {
        a < b || self.eq(a, b)
    }
    /// `a > b` and not `a ≈ b`.
    #[inline(always)]
    pub fn gt(self, a: f64, b: f64) -> bool {
        a > b && !self.eq(a, b)
    }
    /// `a > b` or `a ≈ b`.
    #[inline(always)]
    pub fn ge(self, a: f64, b: f64) -> bool {
        a > b || self.eq(a, b)
    }
}

/// A term's shape and parameters, in fuzzylite's parameter order (the `.fll` order).
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum Shape {
    /// Feet `a`, `c`, peak `b`.
    Triangle {
        /// Left foot.
        a: f64,
        /// Peak.
        b: f64,
        /// Right foot.
        c: f64,
    },
    /// 0 at `a`, 1 on `[b, c]`, 0 at `d`.
    Trapezoid {
        /// Left foot.
        a: f64,
        /// Left shoulder.
        b: f64,
        /// Right shoulder.
        c: f64,
        /// Right foot.
        d: f64,
    },
    /// 1 on `[start, end]`, else 0.
    Rectangle {
        /// Start.
        start: f64,
        /// End.
        end: f64,
    },
    /// `exp(−(x − mean)² / (2 sd²))`.
    Gaussian {
        /// Mean.
        mean: f64,
        /// Standard deviation.
        sd: f64,
    },
    /// Gaussian left of `mean_a`, 1 between, Gaussian right of `mean_b`.
    GaussianProduct {
        /// Left mean.
        mean_a: f64,
        /// Left standard deviation.
        sd_a: f64,
        /// Right mean.
        mean_b: f64,
        /// Right standard deviation.
        sd_b: f64,
    },
    /// `1 / (1 + |(x − center) / width|^(2 slope))`.
    Bell {
        /// Centre.
        center: f64,
        /// Width.
        width: f64,
        /// Slope.
        slope: f64,
    },
    /// `1 / (1 + exp(−slope (x − inflection)))`.
    Sigmoid {
        /// Inflection point.
        inflection: f64,
        /// Slope.
        slope: f64,
    },
    /// `|sigmoid(left, rising) − sigmoid(right, falling)|`.
    SigmoidDifference {
        /// Left inflection.
        left: f64,
        /// Rising slope.
        rising: f64,
        /// Falling slope.
        falling: f64,
        /// Right inflection.
        right: f64,
    },
    /// `sigmoid(left, rising) · sigmoid(right, falling)`.
    SigmoidProduct {
        /// Left inflection.
        left: f64,
        /// Rising slope.
        rising: f64,
        /// Falling slope.
        falling: f64,
        /// Right inflection.
        right: f64,
    },
    /// S-shape up from `bottom_left` to `top_left`, Z-shape down from `top_right` to `bottom_right`.
    PiShape {
        /// Foot of the rise.
        bottom_left: f64,
        /// Top of the rise.
        top_left: f64,
        /// Top of the fall.
        top_right: f64,
        /// Foot of the fall.
        bottom_right: f64,
    },
    /// Smooth rise from 0 at `start` to 1 at `end`.
    SShape {
        /// Start.
        start: f64,
        /// End.
        end: f64,
    },
    /// Smooth fall from 1 at `start` to 0 at `end`.
    ZShape {
        /// Start.
        start: f64,
        /// End.
        end: f64,
    },
    /// Linear from 0 at `start` to 1 at `end` (either direction).
    Ramp {
        /// Start (degree 0).
        start: f64,
        /// End (degree 1).
        end: f64,
    },
    /// `½ (1 + cos(2π (x − center) / width))` on `center ± width/2`.
    Cosine {
        /// Centre.
        center: f64,
        /// Width.
        width: f64,
    },
    /// `exp(−|10 (x − center) / width|)`.
    Spike {
        /// Centre.
        center: f64,
        /// Width.
        width: f64,
    },
    /// Concave rise (`inflection ≤ end`) or fall towards 1 at `end`.
    Concave {
        /// Inflection (degree ½).
        inflection: f64,
        /// End (degree 1).
        end: f64,
    },
    /// 1 on the side of `start` that `direction` points to (`direction > start`: `x ≥ start`).
    Binary {
        /// Threshold.
        start: f64,
        /// Direction (`±inf` or any value on the chosen side).
        direction: f64,
    },
    /// Piecewise-linear through points `(x, y)` sorted by `x`, constant beyond both ends; the
    /// points are `points[start..start + len]` of the system's point pool.
    Discrete {
        /// First point in the pool.
        start: u16,
        /// Number of points (≥ 1).
        len: u16,
    },
    /// Takagi–Sugeno constant consequent.
    Constant {
        /// The value.
        value: f64,
    },
    /// Takagi–Sugeno linear consequent `Σ cᵢ xᵢ (+ c₀)`: one coefficient per input variable, then
    /// an optional constant (`len` = inputs or inputs + 1), stored as
    /// `coefficients[start..start + len]` of the system's coefficient pool.
    Linear {
        /// First coefficient in the pool.
        start: u16,
        /// Number of coefficients.
        len: u8,
    },
}

/// The fuzzylite names of the shapes, in [`Shape`] order (also the `.fll` keywords).
pub const SHAPE_NAMES: &str = "Triangle|Trapezoid|Rectangle|Gaussian|GaussianProduct|Bell|Sigmoid|\
SigmoidDifference|SigmoidProduct|PiShape|SShape|ZShape|Ramp|Cosine|Spike|Concave|Binary|Discrete|\
Constant|Linear";

impl Shape {
    /// The fuzzylite class name (`"Triangle"`, …).
    pub fn name(&self) -> &'static str {
        match self {
            Shape::Triangle { .. } => "Triangle",
            Shape::Trapezoid { .. } => "Trapezoid",
            Shape::Rectangle { .. } => "Rectangle",
            Shape::Gaussian { .. } => "Gaussian",
            Shape::GaussianProduct { .. } => "GaussianProduct",
            Shape::Bell { .. } => "Bell",
            Shape::Sigmoid { .. } => "Sigmoid",
            Shape::SigmoidDifference { .. } => "SigmoidDifference",
            Shape::SigmoidProduct { .. } => "SigmoidProduct",
            Shape::PiShape { .. } => "PiShape",
            Shape::SShape { .. } => "SShape",
            Shape::ZShape { .. } => "ZShape",
            Shape::Ramp { .. } => "Ramp",
            Shape::Cosine { .. } => "Cosine",
            Shape::Spike { .. } => "Spike",
            Shape::Concave { .. } => "Concave",
            Shape::Binary { .. } => "Binary",
            Shape::Discrete { .. } => "Discrete",
            Shape::Constant { .. } => "Constant",
            Shape::Linear { .. } => "Linear",
        }
    }

    /// Number of parameters the shape takes (`None`: variable, `Discrete` and `Linear`).
    pub fn arity_of(name: &str) -> Option<Option<usize>> {
        Some(match name {
            "Triangle" | "Bell" => Some(3),
            "Trapezoid" | "GaussianProduct" | "SigmoidDifference" | "SigmoidProduct" | "PiShape" => Some(4),
            "Rectangle" | "Gaussian" | "Sigmoid" | "SShape" | "ZShape" | "Ramp" | "Cosine" | "Spike"
            | "Concave" | "Binary" => Some(2),
            "Constant" => Some(1),
            "Discrete" | "Linear" => None,
            _ => return None,
        })
    }

    /// The shape named `name` from exactly its arity of parameters (not `Discrete`/`Linear`).
    pub fn from_params(name: &str, p: &[f64]) -> Option<Shape> {
        Some(match (name, p) {
            ("Triangle", &[a, b, c]) => Shape::Triangle { a, b, c },
            ("Trapezoid", &[a, b, c, d]) => Shape::Trapezoid { a, b, c, d },
            ("Rectangle", &[start, end]) => Shape::Rectangle { start, end },
            ("Gaussian", &[mean, sd]) => Shape::Gaussian { mean, sd },
            ("GaussianProduct", &[mean_a, sd_a, mean_b, sd_b]) => {
                Shape::GaussianProduct { mean_a, sd_a, mean_b, sd_b }
            }
            ("Bell", &[center, width, slope]) => Shape::Bell { center, width, slope },
            ("Sigmoid", &[inflection, slope]) => Shape::Sigmoid { inflection, slope },
            ("SigmoidDifference", &[left, rising, falling, right]) => {
                Shape::SigmoidDifference { left, rising, falling, right }
            }
            ("SigmoidProduct", &[left, rising, falling, right]) => {
                Shape::SigmoidProduct { left, rising, falling, right }
            }
            ("PiShape", &[bottom_left, top_left, top_right, bottom_right]) => {
                Shape::PiShape { bottom_left, top_left, top_right, bottom_right }
            }
            ("SShape", &[start, end]) => Shape::SShape { start, end },
            ("ZShape", &[start, end]) => Shape::ZShape { start, end },
            ("Ramp", &[start, end]) => Shape::Ramp { start, end },
            ("Cosine", &[center, width]) => Shape::Cosine { center, width },
            ("Spike", &[center, width]) => Shape::Spike { center, width },
            ("Concave", &[inflection, end]) => Shape::Concave { inflection, end },
            ("Binary", &[start, direction]) => Shape::Binary { start, direction },
            ("Constant", &[value]) => Shape::Constant { value },
            _ => return None,
        })
    }

    /// The parameters in `.fll` order (`Discrete` and `Linear` give none here; see the system).
    pub fn params(&self, out: &mut [f64; 4]) -> usize {
        let p: &[f64] = match *self {
            Shape::Triangle { a, b, c } => &[a, b, c],
            Shape::Trapezoid { a, b, c, d } => &[a, b, c, d],
            Shape::Rectangle { start, end }
            | Shape::SShape { start, end }
            | Shape::ZShape { start, end }
            | Shape::Ramp { start, end } => &[start, end],
            Shape::Gaussian { mean, sd } => &[mean, sd],
            Shape::GaussianProduct { mean_a, sd_a, mean_b, sd_b } => &[mean_a, sd_a, mean_b, sd_b],
            Shape::Bell { center, width, slope } => &[center, width, slope],
            Shape::Sigmoid { inflection, slope } => &[inflection, slope],
            Shape::SigmoidDifference { left, rising, falling, right }
            | Shape::SigmoidProduct { left, rising, falling, right } => &[left, rising, falling, right],
            Shape::PiShape { bottom_left, top_left, top_right, bottom_right } => {
                &[bottom_left, top_left, top_right, bottom_right]
            }
            Shape::Cosine { center, width } | Shape::Spike { center, width } => &[center, width],
            Shape::Concave { inflection, end } => &[inflection, end],
            Shape::Binary { start, direction } => &[start, direction],
            Shape::Constant { value } => &[value],
            Shape::Discrete { .. } | Shape::Linear { .. } => &[],
        };
        out[..p.len()].copy_from_slice(p);
        p.len()
    }

    /// True for the Takagi–Sugeno consequents (`Constant`, `Linear`).
    pub fn is_takagi_sugeno(&self) -> bool {
        matches!(self, Shape::Constant { .. } | Shape::Linear { .. })
    }

    /// An interval `[lo, hi]` outside which `μ(x)` is exactly `0.0` in either profile (with a
    /// margin past fuzzylite's `1e-6` tolerance); `(−∞, ∞)` for shapes that are nowhere known to
    /// vanish. The engine skips the terms that cannot hold `x`.
    pub fn zero_outside(&self) -> (f64, f64) {
        // Past a bound by more than the tolerance, and by more than the rounding of `x − bound`.
        let below = |v: f64| v - (2e-6 + v.abs() * 1e-12);
        let above = |v: f64| v + (2e-6 + v.abs() * 1e-12);
        let all = (f64::NEG_INFINITY, f64::INFINITY);
        match *self {
            Shape::Triangle { a, c, .. } => (below(a), above(c)),
            Shape::Trapezoid { a, d, .. } => (below(a), above(d)),
            Shape::Rectangle { start, end } => (below(start), above(end)),
            Shape::Ramp { start, end } if start < end => (below(start), f64::INFINITY),
            Shape::Ramp { start, end } if start > end => (f64::NEG_INFINITY, above(start)),
            Shape::Cosine { center, width } if width.is_finite() => {
                let (l, r) = (center - 0.5 * width, center + 0.5 * width);
                (below(l.min(r)), above(l.max(r)))
            }
            _ => all,
        }
    }

    /// `μ(x)` without the height; `pool` holds the system's `Discrete` points and `Linear`
    /// coefficients, `inputs` the input values (for `Linear`).
    #[inline(always)]
    pub fn membership(&self, x: f64, cmp: Cmp, pool: Pool<'_>, inputs: &[f64]) -> f64 {
        // The piecewise-linear shapes and the Gaussian inline where they are evaluated; the rest
        // are a call.
        match *self {
            Shape::Triangle { .. }
            | Shape::Trapezoid { .. }
            | Shape::Rectangle { .. }
            | Shape::Ramp { .. }
                if !x.is_nan() =>
            {
                self.piecewise_linear(x, cmp)
            }
            // The commonest smooth shape, inline too (its `exp` is a call either way).
            Shape::Gaussian { mean, sd } if !x.is_nan() => gaussian(x, mean, sd),
            _ => self.membership_other(x, cmp, pool, inputs),
        }
    }

    /// `Triangle`, `Trapezoid`, `Rectangle`, `Ramp` at a non-NaN `x` (0 for other shapes).
    #[inline(always)]
    fn piecewise_linear(&self, x: f64, cmp: Cmp) -> f64 {
        match *self {
            Shape::Triangle { a, b, c } => {
                if cmp.lt(x, a) || cmp.gt(x, c) {
                    0.0
                } else if cmp.eq(x, b) {
                    1.0
                } else if cmp.lt(x, b) {
                    if a == f64::NEG_INFINITY {
                        1.0
                    } else {
                        (x - a) / (b - a)
                    }
                } else if c == f64::INFINITY {
                    1.0
                } else {
                    (c - x) / (c - b)
                }
            }
            Shape::Trapezoid { a, b, c, d } => {
                if cmp.lt(x, a) || cmp.gt(x, d) {
                    0.0
                } else if cmp.lt(x, b) {
                    if a == f64::NEG_INFINITY {
                        1.0
                    } else {
                        ((x - a) / (b - a)).min(1.0)
                    }
                } else if cmp.le(x, c) {
                    1.0
                } else if cmp.lt(x, d) {
                    if d == f64::INFINITY {
                        1.0
                    } else {
                        (d - x) / (d - c)
                    }
                } else if d == f64::INFINITY {
                    1.0
                } else {
                    0.0
                }
            }
            Shape::Rectangle { start, end } if cmp.ge(x, start) && cmp.le(x, end) => 1.0,
            Shape::Rectangle { .. } => 0.0,
            Shape::Ramp { start, end } => {
                if cmp.eq(start, end) {
                    0.0
                } else if cmp.lt(start, end) {
                    if cmp.le(x, start) {
                        0.0
                    } else if cmp.ge(x, end) {
                        1.0
                    } else {
                        (x - start) / (end - start)
                    }
                } else if cmp.ge(x, start) {
                    0.0
                } else if cmp.le(x, end) {
                    1.0
                } else {
                    (start - x) / (start - end)
                }
            }
            _ => 0.0,
        }
    }

    #[inline(never)]
    fn membership_other(&self, x: f64, cmp: Cmp, pool: Pool<'_>, inputs: &[f64]) -> f64 {
        let points = pool.points;
        if x.is_nan() && !self.is_takagi_sugeno() {
            return f64::NAN;
        }
        match *self {
            Shape::Triangle { .. }
            | Shape::Trapezoid { .. }
            | Shape::Rectangle { .. }
            | Shape::Ramp { .. } => self.piecewise_linear(x, cmp),
            Shape::Gaussian { mean, sd } => gaussian(x, mean, sd),
            Shape::GaussianProduct { mean_a, sd_a, mean_b, sd_b } => {
                let a = if cmp.lt(x, mean_a) { gaussian(x, mean_a, sd_a) } else { 1.0 };
                let b = if cmp.gt(x, mean_b) { gaussian(x, mean_b, sd_b) } else { 1.0 };
                a * b
            }
            Shape::Bell { center, width, slope } => {
                1.0 / (1.0 + Float::powf(((x - center) / width).abs(), 2.0 * slope))
            }
            Shape::Sigmoid { inflection, slope } => sigmoid(x, inflection, slope),
            Shape::SigmoidDifference { left, rising, falling, right } => {
                (sigmoid(x, left, rising) - sigmoid(x, right, falling)).abs()
            }
            Shape::SigmoidProduct { left, rising, falling, right } => {
                let a = 1.0 + Float::exp(-rising * (x - left));
                let b = 1.0 + Float::exp(-falling * (x - right));
                1.0 / (a * b)
            }
            Shape::PiShape { bottom_left, top_left, top_right, bottom_right } => {
                s_shape(x, bottom_left, top_left, cmp) * z_shape(x, top_right, bottom_right, cmp)
            }
            Shape::SShape { start, end } => s_shape(x, start, end, cmp),
            Shape::ZShape { start, end } => z_shape(x, start, end, cmp),
            Shape::Cosine { center, width } => {
                if cmp.lt(x, center - 0.5 * width) || cmp.gt(x, center + 0.5 * width) {
                    0.0
                } else {
                    let pi = 4.0 * Float::atan(1.0);
                    0.5 * (1.0 + Float::cos(2.0 / width * pi * (x - center)))
                }
            }
            Shape::Spike { center, width } => Float::exp(-(10.0 / width * (x - center)).abs()),
            Shape::Concave { inflection, end } => {
                if cmp.le(inflection, end) {
                    if cmp.lt(x, end) {
                        return (end - inflection) / (2.0 * end - inflection - x);
                    }
                } else if cmp.gt(x, end) {
                    return (inflection - end) / (inflection - 2.0 * end + x);
                }
                1.0
            }
            Shape::Binary { start, direction } => {
                if (direction > start && cmp.ge(x, start)) || (direction < start && cmp.le(x, start)) {
                    1.0
                } else {
                    0.0
                }
            }
            Shape::Discrete { start, len } => {
                let p = &points[start as usize..start as usize + len as usize];
                if p.len() == 1 || cmp.le(x, p[0].0) {
                    return p[0].1;
                }
                let last = p[p.len() - 1];
                if cmp.ge(x, last.0) {
                    return last.1;
                }
                // First point with p.x > x (std::upper_bound), then scale between it and the one before.
                let upper = p.partition_point(|q| q.0 <= x).clamp(1, p.len() - 1);
                let (lo, hi) = (p[upper - 1], p[upper]);
                (hi.1 - lo.1) / (hi.0 - lo.0) * (x - lo.0) + lo.1
            }
            Shape::Constant { value } => value,
            Shape::Linear { start, len } => {
                let coefficients = &pool.coefficients[start as usize..start as usize + len as usize];
                let n = inputs.len();
                let len = len as usize;
                let mut y = 0.0;
                for i in 0..n.min(len) {
                    y += coefficients[i] * inputs[i];
                }
                if len > n {
                    y += coefficients[len - 1];
                }
                y
            }
        }
    }
}

/// The system's pools that terms refer into.
#[derive(Debug, Clone, Copy)]
pub struct Pool<'a> {
    /// `Discrete` points.
    pub points: &'a [(f64, f64)],
    /// `Linear` coefficients.
    pub coefficients: &'a [f64],
}

#[inline(always)]
fn gaussian(x: f64, mean: f64, sd: f64) -> f64 {
    Float::exp((-(x - mean) * (x - mean)) / (2.0 * sd * sd))
}

#[inline(always)]
fn sigmoid(x: f64, inflection: f64, slope: f64) -> f64 {
    1.0 / (1.0 + Float::exp(-slope * (x - inflection)))
}

#[inline(always)]
fn s_shape(x: f64, start: f64, end: f64, cmp: Cmp) -> f64 {
    if cmp.le(x, start) {
        0.0
    } else if cmp.le(x, 0.5 * (start + end)) {
        let t = (x - start) / (end - start);
        2.0 * t * t
    } else if cmp.lt(x, end) {
        let t = (x - end) / (end - start);
        1.0 - 2.0 * t * t
    } else {
        1.0
    }
}

#[inline(always)]
fn z_shape(x: f64, start: f64, end: f64, cmp: Cmp) -> f64 {
    if cmp.le(x, start) {
        1.0
    } else if cmp.le(x, 0.5 * (start + end)) {
        let t = (x - start) / (end - start);
        1.0 - 2.0 * t * t
    } else if cmp.lt(x, end) {
        let t = (x - end) / (end - start);
        2.0 * t * t
    } else {
        0.0
    }
}

/// A named term: a shape and its height (fuzzylite multiplies every membership by it; the
/// Takagi–Sugeno consequents ignore it).
#[derive(Debug, Clone, PartialEq)]
pub struct Term {
    /// Name (an identifier, ≤ 32 bytes).
    pub name: super::Ident,
    /// Shape and parameters.
    pub shape: Shape,
    /// Height (1 unless given).
    pub height: f64,
}

impl Term {
    /// `height · μ(x)` (for `Constant`/`Linear`: the consequent value).
    #[inline]
    pub fn membership(&self, x: f64, cmp: Cmp, pool: Pool<'_>, inputs: &[f64]) -> f64 {
        let m = self.shape.membership(x, cmp, pool, inputs);
        if self.shape.is_takagi_sugeno() {
            m
        } else {
            self.height * m
        }
    }
}

/// All ones if `c`, else 0 (a sign extension, not a select: the compiler cannot turn it back
/// into a branch).
#[inline(always)]
pub(crate) fn mask(c: bool) -> u64 {
    (c as u64).wrapping_neg()
}

/// fuzzylite's comparisons as bit masks ([`mask`]), for the branch-free shapes below.
#[derive(Clone, Copy)]
struct Flat(f64);

impl Flat {
    #[inline(always)]
    fn eq(self, a: f64, b: f64) -> u64 {
        mask(a == b) | mask((a - b).abs() < self.0) | (mask(a.is_nan()) & mask(b.is_nan()))
    }
    #[inline(always)]
    fn lt(self, a: f64, b: f64) -> u64 {
        mask(a < b) & !self.eq(a, b)
    }
    #[inline(always)]
    fn le(self, a: f64, b: f64) -> u64 {
        mask(a < b) | self.eq(a, b)
    }
    #[inline(always)]
    fn gt(self, a: f64, b: f64) -> u64 {
        mask(a > b) & !self.eq(a, b)
    }
    #[inline(always)]
    fn ge(self, a: f64, b: f64) -> u64 {
        mask(a > b) | self.eq(a, b)
    }
}

/// `m ? a : b` by bits.
#[inline(always)]
fn pick(m: u64, a: f64, b: f64) -> f64 {
    f64::from_bits((a.to_bits() & m) | (b.to_bits() & !m))
}

// The piecewise-linear shapes without a branch, over a block of inputs (the block path of
// `FuzzyEngine::evaluate_rows`): every piece is computed, then one is selected by bit masks, so
// that the loop vectorises and a random input mispredicts nothing. Each gives `h · μ(x)` as
// `Term::membership` gives it at an `x` that is not NaN (the same operations on the selected
// piece; a test compares them).

/// `Triangle` over `x`.
#[inline(always)]
pub(crate) fn triangle_rows<const B: usize>(
    x: &[f64; B],
    out: &mut [f64; B],
    (a, b, c): (f64, f64, f64),
    h: f64,
    cmp: Cmp,
) {
    let f = Flat(cmp.eps);
    let (a_inf, c_inf) = (mask(a == f64::NEG_INFINITY), mask(c == f64::INFINITY));
    for r in 0..B {
        let x = x[r];
        let up = pick(a_inf, 1.0, (x - a) / (b - a));
        let down = pick(c_inf, 1.0, (c - x) / (c - b));
        let v = pick(f.lt(x, b), up, down);
        let v = pick(f.eq(x, b), 1.0, v);
        out[r] = h * pick(f.lt(x, a) | f.gt(x, c), 0.0, v);
    }
}

/// `Trapezoid` over `x`.
#[inline(always)]
pub(crate) fn trapezoid_rows<const B: usize>(
    x: &[f64; B],
    out: &mut [f64; B],
    (a, b, c, d): (f64, f64, f64, f64),
    h: f64,
    cmp: Cmp,
) {
    let f = Flat(cmp.eps);
    let (a_inf, d_inf) = (mask(a == f64::NEG_INFINITY), mask(d == f64::INFINITY));
    for r in 0..B {
        let x = x[r];
        let up = pick(a_inf, 1.0, ((x - a) / (b - a)).min(1.0));
        let v = pick(f.lt(x, d), pick(d_inf, 1.0, (d - x) / (d - c)), pick(d_inf, 1.0, 0.0));
        let v = pick(f.le(x, c), 1.0, v);
        let v = pick(f.lt(x, b), up, v);
        out[r] = h * pick(f.lt(x, a) | f.gt(x, d), 0.0, v);
    }
}

/// `Ramp` over `x`.
#[inline(always)]
pub(crate) fn ramp_rows<const B: usize>(
    x: &[f64; B],
    out: &mut [f64; B],
    (start, end): (f64, f64),
    h: f64,
    cmp: Cmp,
) {
    let f = Flat(cmp.eps);
    let (flat, rising) = (f.eq(start, end), f.lt(start, end));
    for r in 0..B {
        let x = x[r];
        let up = pick(f.le(x, start), 0.0, pick(f.ge(x, end), 1.0, (x - start) / (end - start)));
        let down = pick(f.ge(x, start), 0.0, pick(f.le(x, end), 1.0, (start - x) / (start - end)));
        out[r] = h * pick(flat, 0.0, pick(rising, up, down));
    }
}

/// `Gaussian` over `x`.
#[inline(always)]
pub(crate) fn gaussian_rows<const B: usize>(
    x: &[f64; B],
    out: &mut [f64; B],
    (mean, sd): (f64, f64),
    h: f64,
) {
    for r in 0..B {
        out[r] = h * gaussian(x[r], mean, sd);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The branch-free shapes of the block path give `Term::membership`'s bits everywhere: on a
    /// dense grid, at every breakpoint and within the tolerance of it, for both profiles, with
    /// infinite feet and degenerate pieces.
    #[test]
    fn the_branch_free_shapes_give_the_bits_of_the_membership() {
        let shapes = [
            Shape::Triangle { a: -1.0, b: 0.5, c: 2.0 },
            Shape::Triangle { a: 0.0, b: 0.0, c: 1.0 },
            Shape::Triangle { a: 0.0, b: 1.0, c: 1.0 },
            Shape::Triangle { a: f64::NEG_INFINITY, b: 0.0, c: 1.0 },
            Shape::Triangle { a: -1.0, b: 0.0, c: f64::INFINITY },
            Shape::Trapezoid { a: 0.0, b: 0.0, c: 1.0, d: 3.0 },
            Shape::Trapezoid { a: 7.0, b: 9.0, c: 10.0, d: 10.0 },
            Shape::Trapezoid { a: f64::NEG_INFINITY, b: 0.0, c: 1.0, d: f64::INFINITY },
            Shape::Trapezoid { a: -2.0, b: -1.0, c: 1.0, d: f64::INFINITY },
            Shape::Trapezoid { a: 1.0, b: 1.0, c: 1.0, d: 1.0 },
            Shape::Ramp { start: 0.5, end: 0.0 },
            Shape::Ramp { start: -1.0, end: 2.0 },
            Shape::Ramp { start: 1.0, end: 1.0 },
        ];
        let pool = Pool { points: &[], coefficients: &[] };
        let mut xs: Vec<f64> = (0..=2000).map(|i| -4.0 + i as f64 * 0.008).collect();
        for p in [-2.0, -1.0, 0.0, 0.5, 1.0, 2.0, 3.0, 7.0, 9.0, 10.0] {
            for dx in [0.0, 1e-7, -1e-7, 5e-7, -5e-7, 1e-6, -1e-6, 2e-6, -2e-6] {
                xs.push(p + dx);
            }
        }
        xs.extend([f64::INFINITY, f64::NEG_INFINITY, 1e300, -1e300]);
        let mut n = 0;
        for eps in [1e-6, 0.0] {
            let cmp = Cmp { eps };
            for shape in shapes {
                let term = Term { name: Default::default(), shape, height: 0.75 };
                for x8 in xs.chunks(8).filter(|c| c.len() == 8) {
                    let x: [f64; 8] = x8.try_into().unwrap();
                    let mut out = [0.0; 8];
                    match shape {
                        Shape::Triangle { a, b, c } => triangle_rows(&x, &mut out, (a, b, c), 0.75, cmp),
                        Shape::Trapezoid { a, b, c, d } => {
                            trapezoid_rows(&x, &mut out, (a, b, c, d), 0.75, cmp)
                        }
                        Shape::Ramp { start, end } => ramp_rows(&x, &mut out, (start, end), 0.75, cmp),
                        _ => unreachable!(),
                    }
                    for (xi, o) in x.iter().zip(out) {
                        let want = term.membership(*xi, cmp, pool, &[]);
                        assert_eq!(
                            o.to_bits(),
                            want.to_bits(),
                            "{shape:?} at {xi} (eps {eps}): {o} vs {want}"
                        );
                        n += 1;
                    }
                }
            }
        }
        assert_eq!(n, 2 * 13 * 2088);
    }
}
