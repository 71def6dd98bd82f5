//! Any Mamdani, Takagi–Sugeno or hybrid fuzzy system, evaluated as fuzzylite (C++ 6/7) or
//! MATLAB's `evalfis` would: several inputs and outputs, every term of fuzzylite except `Arc`,
//! `SemiEllipse` and `Function`, all its t-norms, s-norms and hedges, rules with `and`/`or`,
//! parentheses and weights, several rule blocks, and the integral and weighted defuzzifiers.
//!
//! `no_std` and allocation-free: the system stores everything inline with fixed capacities
//! ([`MAX_INPUTS`], [`MAX_OUTPUTS`], [`MAX_TERMS`], [`MAX_RULES`], …; about 90 KiB, so box it on
//! the host) and an evaluation needs only the stack (≈ 28 KiB). The readers and writers of
//! `.fll` and `.fis` ([`fll`], [`fis`]) need the `alloc` feature.
//!
//! # Profiles ([`Profile`])
//! | | `fuzzylite` (default) | `matlab` |
//! |---|---|---|
//! | comparisons in terms, norms, hedges | tolerance `ε = 1e-6` (fuzzylite's `macheps`: `a ≈ b` when `|a − b| < ε`) | exact |
//! | a rule fires when its degree is | `> 0` | `> 0` (a rule of degree 0 adds nothing in MATLAB either) |
//! | integral defuzzifiers sample | `resolution` midpoints `min + (i + ½)·dx`, `dx = (max − min)/resolution` (default 1000) | `resolution` points `min + k·(max − min)/(n − 1)`, both ends included (default 101) |
//! | centroid | `Σ μ x / Σ μ`, both sums in numpy's pairwise order (pyfuzzylite's; C++ fuzzylite adds left to right, which differs by rounding only); from running sums when sampled and one clipped term at a time (see below) | the same on MATLAB's points, left to right |
//! | bisector | mean of the midpoints where the running area is closest to half the total | the first point where the running area reaches half |
//! | mean / smallest / largest of maximum | over the midpoints of largest membership (> 0) | over the points of largest membership; smallest / largest **absolute value** (MATLAB's `defuzz`) |
//! | nothing fired, or a NaN input | `default` (or the previous finite value with `lock-previous`); a zero area gives NaN | the middle of the output range |
//!
//! fuzzylite 6 fired a rule only when its degree exceeded `ε`, and scanned for the bisector and
//! the maxima differently; the numbers here are fuzzylite 7's, the version that wrote the
//! reference outputs shipped with pyfuzzylite 8 (the tests check against both). Weighted
//! defuzzifiers sum over every activation, as fuzzylite C++ does (pyfuzzylite 8 first aggregates
//! the activations of one term; the two agree when each term is concluded once).
//!
//! # Speed, at the same bits
//! [`validate`](FuzzyEngine::validate) prepares the evaluation: an interval per term outside
//! which its membership is exactly 0 (those terms are not evaluated there), each rule's
//! antecedent compiled when it has a common shape (`a`, `a and b`, `a or b`), and an index of the
//! rules that cannot fire while a term has degree 0 (conjunctions of plain propositions, under
//! every t-norm but `BoundedDifference`), so a grid of rules evaluates only the few whose terms
//! hold the input; a rule with one plain conclusion, and the activations of weighted outputs,
//! skip the activation list. Output terms are sampled once
//! ([`fill_samples`](FuzzyEngine::fill_samples)), and a `Maximum`-aggregated centroid folds each
//! term only where it can be nonzero, 8 samples at a time. None of this changes a bit of any
//! output (`tests/fuzzy_general.rs` checks each against plain evaluation), with one exception:
//!
//! # Centroids from running sums (fuzzylite profile, sampled, up to [`SUMS_MAX_VALUES`])
//! The sample table also keeps running sums of each output term's samples. When every activated
//! term rises to one peak and falls (Triangle, Trapezoid, Gaussian, Bell, …), no two of them are
//! nonzero at one sample, and the implication is `Minimum` or `AlgebraicProduct`, the clipped
//! aggregate is a plateau at the degree between two runs of samples below it, one term at a
//! time: the centroid is then a handful of sums found by binary search, `O(log resolution)` per
//! term instead of `O(resolution)`. Its sums add in another order than numpy's, so it differs
//! from pyfuzzylite (and from the pass over the samples) by rounding: a few 1e-15 of the result
//! at 4097 samples (`tests/fuzzy_general.rs`). Otherwise the pass over the samples runs, with
//! pyfuzzylite's bits.
//!
//! In both profiles `lock-range` clamps inputs and outputs to their ranges. Not supported (a
//! clear error on reading): the terms `Arc`, `SemiEllipse`, `Function`, Tsukamoto
//! defuzzification, and activations other than `General`.
//!
//! ```
//! use rafsmc_core::fuzzy::general::fll;
//! let text = "Engine: e\nInputVariable: x\n  range: 0 1\n  term: low Ramp 1 0\n  term: high Ramp 0 1\n\
//! OutputVariable: y\n  range: 0 10\n  defuzzifier: WeightedAverage\n  default: nan\n\
//!   term: a Constant 2\n  term: b Constant 8\nRuleBlock:\n  activation: General\n\
//!   rule: if x is low then y is a\n  rule: if x is high then y is b\n";
//! let fis = fll::read(text)?;
//! let mut y = [0.0];
//! fis.evaluate(&[0.25], &mut y)?;
//! assert!((y[0] - (0.75 * 2.0 + 0.25 * 8.0)).abs() < 1e-15);
//! # Ok::<(), rafsmc_core::Error>(())
//! ```
mod convert;
pub mod norm;
pub mod term;

#[cfg(any(feature = "std", feature = "serde"))]
pub mod fis;
#[cfg(any(feature = "std", feature = "serde"))]
pub mod fll;
#[cfg(any(feature = "std", feature = "serde"))]
mod text;

pub use norm::{Hedge, Hedges, SNorm, TNorm, MAX_HEDGES};
use term::mask;
pub use term::{Cmp, Pool, Shape, Term};

use crate::Error;

/// Largest number of input variables.
pub const MAX_INPUTS: usize = 8;
/// Largest number of output variables.
pub const MAX_OUTPUTS: usize = 4;
/// Largest number of terms per variable.
pub const MAX_TERMS: usize = 32;
/// Largest number of rules, over all rule blocks.
pub const MAX_RULES: usize = 512;
/// Largest number of rule blocks.
pub const MAX_BLOCKS: usize = 8;
/// Largest number of antecedent nodes (propositions and operators), over all rules.
pub const MAX_NODES: usize = 4096;
/// Largest number of antecedent nodes in one rule (at most 32 propositions).
pub const MAX_RULE_NODES: usize = 63;
/// Largest number of consequent propositions, over all rules.
pub const MAX_CONSEQUENTS: usize = 1024;
/// Largest number of `Discrete` points, over all terms.
pub const MAX_POINTS: usize = 512;
/// Largest number of `Linear` coefficients, over all terms.
pub const MAX_COEFFICIENTS: usize = 512;
/// Largest resolution of an integral defuzzifier.
pub const MAX_RESOLUTION: u32 = 1_000_000;
/// Most values the sample table of a system may hold (128 MiB of `f64`), over all its outputs:
/// `resolution × (terms + 1)` each plus their running sums. A file's numbers decide the table's
/// size, so it is bounded here, in validation, before anything is allocated (a resolution of a
/// million on four outputs of 32 terms would otherwise ask for 1 GiB).
pub const MAX_SAMPLES: usize = 1 << 24;
/// fuzzylite's default resolution of the integral defuzzifiers (C++ 7, pyfuzzylite 8).
pub const FUZZYLITE_RESOLUTION: u32 = 1000;
/// MATLAB's default number of output sample points.
pub const MATLAB_RESOLUTION: u32 = 101;
/// Most values an output's running sums may take in the sample table (8 MiB of `f64`): a
/// fuzzylite-profile `Centroid` of `r` samples and `T` terms keeps them when `(r + 1)·(1 + 4T)`
/// is no more, so that its centroid costs `O(log r)` per activated term
/// ([`fill_samples`](FuzzyEngine::fill_samples)); otherwise `O(r)`. (`r = 1000`, fuzzylite's
/// default, keeps them up to 32 terms.)
pub const SUMS_MAX_VALUES: usize = 1 << 20;

/// A name (identifier), at most 32 bytes.
pub type Ident = heapless::String<32>;
/// A description, at most 128 bytes.
pub type Text = heapless::String<128>;

/// Whose numbers the system reproduces (see the module docs for every difference).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum Profile {
    /// fuzzylite C++ 6/7.
    #[default]
    Fuzzylite,
    /// MATLAB's Fuzzy Logic Toolbox `evalfis`.
    Matlab,
}

impl Profile {
    /// The profile's comparisons.
    pub fn cmp(self) -> Cmp {
        match self {
            Profile::Fuzzylite => Cmp { eps: 1e-6 },
            Profile::Matlab => Cmp { eps: 0.0 },
        }
    }

    /// The profile of that name (`"fuzzylite"`, `"matlab"`).
    pub fn from_name(name: &str) -> Result<Profile, Error> {
        match name {
            "fuzzylite" => Ok(Profile::Fuzzylite),
            "matlab" => Ok(Profile::Matlab),
            _ => Err(Error::unknown("fuzzy.profile", name, "fuzzylite|matlab")),
        }
    }

    /// The profile's name.
    pub fn name(self) -> &'static str {
        match self {
            Profile::Fuzzylite => "fuzzylite",
            Profile::Matlab => "matlab",
        }
    }
}

/// How an output's fuzzy set becomes a number.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Defuzzifier {
    /// Centre of area by the rectangle rule on `resolution` samples.
    Centroid {
        /// Samples of the output range.
        resolution: u32,
    },
    /// The point that halves the area.
    Bisector {
        /// Samples of the output range.
        resolution: u32,
    },
    /// Mean of the points of maximum membership.
    MeanOfMaximum {
        /// Samples of the output range.
        resolution: u32,
    },
    /// Smallest point of maximum membership.
    SmallestOfMaximum {
        /// Samples of the output range.
        resolution: u32,
    },
    /// Largest point of maximum membership.
    LargestOfMaximum {
        /// Samples of the output range.
        resolution: u32,
    },
    /// `Σ w z / Σ w` over the activated terms (`z` the Takagi–Sugeno consequent).
    WeightedAverage {
        /// Written as `WeightedAverage TakagiSugeno` (else `Automatic`).
        explicit: bool,
    },
    /// `Σ w z` over the activated terms.
    WeightedSum {
        /// Written as `WeightedSum TakagiSugeno` (else `Automatic`).
        explicit: bool,
    },
}

/// The defuzzifier names, `|`-separated (the `.fll` keywords).
pub const DEFUZZIFIER_NAMES: &str =
    "Centroid|Bisector|MeanOfMaximum|SmallestOfMaximum|LargestOfMaximum|WeightedAverage|WeightedSum";

impl Defuzzifier {
    /// The fuzzylite class name.
    pub fn name(self) -> &'static str {
        match self {
            Defuzzifier::Centroid { .. } => "Centroid",
            Defuzzifier::Bisector { .. } => "Bisector",
            Defuzzifier::MeanOfMaximum { .. } => "MeanOfMaximum",
            Defuzzifier::SmallestOfMaximum { .. } => "SmallestOfMaximum",
            Defuzzifier::LargestOfMaximum { .. } => "LargestOfMaximum",
            Defuzzifier::WeightedAverage { .. } => "WeightedAverage",
            Defuzzifier::WeightedSum { .. } => "WeightedSum",
        }
    }

    /// The resolution of an integral defuzzifier (`None` for the weighted ones).
    pub fn resolution(self) -> Option<u32> {
        match self {
            Defuzzifier::Centroid { resolution }
            | Defuzzifier::Bisector { resolution }
            | Defuzzifier::MeanOfMaximum { resolution }
            | Defuzzifier::SmallestOfMaximum { resolution }
            | Defuzzifier::LargestOfMaximum { resolution } => Some(resolution),
            _ => None,
        }
    }

    /// The same defuzzifier with another resolution (weighted ones are unchanged).
    pub fn with_resolution(self, r: u32) -> Defuzzifier {
        match self {
            Defuzzifier::Centroid { .. } => Defuzzifier::Centroid { resolution: r },
            Defuzzifier::Bisector { .. } => Defuzzifier::Bisector { resolution: r },
            Defuzzifier::MeanOfMaximum { .. } => Defuzzifier::MeanOfMaximum { resolution: r },
            Defuzzifier::SmallestOfMaximum { .. } => Defuzzifier::SmallestOfMaximum { resolution: r },
            Defuzzifier::LargestOfMaximum { .. } => Defuzzifier::LargestOfMaximum { resolution: r },
            d => d,
        }
    }

    /// The integral defuzzifier of that name with `resolution`, or a weighted one.
    pub fn from_name(name: &str, resolution: u32, explicit: bool) -> Option<Defuzzifier> {
        Some(match name {
            "Centroid" => Defuzzifier::Centroid { resolution },
            "Bisector" => Defuzzifier::Bisector { resolution },
            "MeanOfMaximum" => Defuzzifier::MeanOfMaximum { resolution },
            "SmallestOfMaximum" => Defuzzifier::SmallestOfMaximum { resolution },
            "LargestOfMaximum" => Defuzzifier::LargestOfMaximum { resolution },
            "WeightedAverage" => Defuzzifier::WeightedAverage { explicit },
            "WeightedSum" => Defuzzifier::WeightedSum { explicit },
            _ => return None,
        })
    }
}

/// An input variable: a range, terms, and whether inputs are clamped to the range.
#[derive(Debug, Clone, PartialEq)]
pub struct InputVariable {
    /// Name.
    pub name: Ident,
    /// Free text.
    pub description: Text,
    /// A disabled variable's propositions have degree 0.
    pub enabled: bool,
    /// Lower end of the range.
    pub min: f64,
    /// Upper end of the range.
    pub max: f64,
    /// Clamp the input to `[min, max]` before fuzzifying.
    pub lock_range: bool,
    /// Terms.
    pub terms: heapless::Vec<Term, MAX_TERMS>,
}

/// An output variable: a range, terms, how activated terms are aggregated and defuzzified, and
/// what it outputs when nothing fires. (Equality treats a NaN `default` as equal to NaN.)
#[derive(Debug, Clone)]
pub struct OutputVariable {
    /// Name.
    pub name: Ident,
    /// Free text.
    pub description: Text,
    /// A disabled output is not computed (it keeps its last value).
    pub enabled: bool,
    /// Lower end of the range.
    pub min: f64,
    /// Upper end of the range.
    pub max: f64,
    /// Clamp the output to `[min, max]`.
    pub lock_range: bool,
    /// S-norm that aggregates the activated terms (`None`: the weighted defuzzifiers sum).
    pub aggregation: Option<SNorm>,
    /// Defuzzifier (required).
    pub defuzzifier: Option<Defuzzifier>,
    /// Output when no rule fires or an input is NaN.
    pub default: f64,
    /// Keep the previous finite output when no rule fires.
    pub lock_previous: bool,
    /// Terms.
    pub terms: heapless::Vec<Term, MAX_TERMS>,
}

impl PartialEq for OutputVariable {
    fn eq(&self, o: &Self) -> bool {
        self.name == o.name
            && self.description == o.description
            && self.enabled == o.enabled
            && self.min == o.min
            && self.max == o.max
            && self.lock_range == o.lock_range
            && self.aggregation == o.aggregation
            && self.defuzzifier == o.defuzzifier
            && (self.default == o.default || (self.default.is_nan() && o.default.is_nan()))
            && self.lock_previous == o.lock_previous
            && self.terms == o.terms
    }
}

/// What a proposition reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Operand {
    /// Input variable `i`.
    Input(u8),
    /// Output variable `o`: the aggregated degree of its term so far (chained rules).
    Output(u8),
}

/// One node of an antecedent in postfix order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Node {
    /// `variable is [hedges] term` (`term` is ignored after `any`).
    Is {
        /// The variable.
        variable: Operand,
        /// Term index.
        term: u8,
        /// Hedges in reading order.
        hedges: Hedges,
    },
    /// The conjunction of the two nodes below.
    And,
    /// The disjunction of the two nodes below.
    Or,
}

/// One proposition of a consequent: `output is [hedges] term`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Conclusion {
    /// Output variable index.
    pub output: u8,
    /// Term index.
    pub term: u8,
    /// Hedges in reading order (applied to the rule's degree).
    pub hedges: Hedges,
}

/// A rule: antecedent nodes and conclusions (ranges into the system's pools) and a weight.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rule {
    nodes: (u16, u8),
    conclusions: (u16, u8),
    /// Weight (`with w`), 1 unless given.
    pub weight: f64,
}

/// A rule block: operators and a run of rules.
#[derive(Debug, Clone, PartialEq)]
pub struct RuleBlock {
    /// Name (may be empty).
    pub name: Ident,
    /// Free text.
    pub description: Text,
    /// A disabled block is skipped.
    pub enabled: bool,
    /// `and` (required when a rule uses it).
    pub conjunction: Option<TNorm>,
    /// `or` (required when a rule uses it).
    pub disjunction: Option<SNorm>,
    /// Implication of the activated terms (required for integral defuzzifiers).
    pub implication: Option<TNorm>,
    rules: (u16, u16),
}

impl RuleBlock {
    /// A block with these operators and no rules yet.
    pub fn new(
        name: Ident,
        conjunction: Option<TNorm>,
        disjunction: Option<SNorm>,
        implication: Option<TNorm>,
    ) -> Self {
        RuleBlock {
            name,
            description: Text::new(),
            enabled: true,
            conjunction,
            disjunction,
            implication,
            rules: (0, 0),
        }
    }
}

/// A general fuzzy system. Build it with [`new`](Self::new) and the `add_*` methods (or read
/// it with [`fll::read`] / [`fis::read`]), then [`validate`](Self::validate) it; evaluation
/// of a system that has not passed validation is an error.
#[derive(Debug, Clone, PartialEq)]
pub struct FuzzyEngine {
    /// Name.
    pub name: Ident,
    /// Free text.
    pub description: Text,
    profile: Profile,
    inputs: heapless::Vec<InputVariable, MAX_INPUTS>,
    outputs: heapless::Vec<OutputVariable, MAX_OUTPUTS>,
    blocks: heapless::Vec<RuleBlock, MAX_BLOCKS>,
    rules: heapless::Vec<Rule, MAX_RULES>,
    nodes: heapless::Vec<Node, MAX_NODES>,
    conclusions: heapless::Vec<Conclusion, MAX_CONSEQUENTS>,
    points: heapless::Vec<(f64, f64), MAX_POINTS>,
    coefficients: heapless::Vec<f64, MAX_COEFFICIENTS>,
    index: Prepared,
    valid: bool,
}

/// Words of a bit set over the rules.
const RULE_WORDS: usize = MAX_RULES / 64;

/// What [`validate`](FuzzyEngine::validate) derives for evaluation (so `==` ignores it): which
/// rules can fire given the input terms whose degree is not 0, and where each term can be
/// nonzero.
///
/// A rule whose antecedent is a conjunction of plain input propositions (no hedges, no `or`, no
/// output variable) has degree 0 when any proposition has degree 0, under every t-norm but
/// `BoundedDifference` (`T(0, b) = 0` for `b ≥ 0`; a NaN from `EinsteinProduct` at `b = 2` does
/// not fire either), and a rule of degree 0 does not fire. Such a rule is *gated* by its first
/// proposition and skipped while that term's degree is exactly 0; every other rule is always
/// evaluated. Rules are still evaluated in rule order, so activations, and so the results, keep
/// their bits.
#[derive(Debug, Clone)]
struct Prepared {
    /// The rules evaluated whatever the degrees.
    always: [u64; RULE_WORDS],
    /// `gated[start[j]..start[j + 1]]`: the rules gated by input term `j = v·MAX_TERMS + t`.
    start: [u16; MAX_INPUTS * MAX_TERMS + 1],
    gated: [u16; MAX_RULES],
    /// With at most 64 rules: per input term, the pure conjunctions that hold it (they cannot
    /// fire while its degree is 0), and every rule.
    kill: [u64; MAX_INPUTS * MAX_TERMS],
    all: u64,
    /// Per rule: its antecedent, compiled where it has a common shape.
    fast: [Fast; MAX_RULES],
    /// Per input term: outside `[lo, hi]` its membership is `height · 0` ([`Shape::zero_outside`]).
    lo: [[f64; MAX_TERMS]; MAX_INPUTS],
    hi: [[f64; MAX_TERMS]; MAX_INPUTS],
    /// Per input term: its membership where it is zero (`height · 0`, the sign of the zero
    /// included).
    zero: [[f64; MAX_TERMS]; MAX_INPUTS],
    /// Per output term: the samples `lo..hi` of an integral defuzzifier (fuzzylite's midpoints)
    /// where it can be nonzero.
    samples: [[(u32, u32); MAX_TERMS]; MAX_OUTPUTS],
    /// Per output term of a summed `Centroid` ([`Sums`]): the shape of its samples.
    shapes: [[Unimodal; MAX_TERMS]; MAX_OUTPUTS],
    /// Per rule: its one conclusion `(output, term)` when it has one, of an enabled output,
    /// without hedges (the activation is then the rule's degree).
    single: [Option<(u8, u8)>; MAX_RULES],
    /// Where each output's part of the sample table starts, and its end (`samples_len`).
    offsets: [usize; MAX_OUTPUTS + 1],
    /// Every output weighted (`WeightedAverage`, `WeightedSum`) and no rule reading an output's
    /// activations: activations then go straight into each output's sums ([`Weighted`]), in rule
    /// order as the list would give them, instead of into a list.
    direct: bool,
    /// Per rule, with `direct`: a rule `a` or `a and b` ([`Fast`]) with one plain conclusion to a
    /// `Constant` term, in one record (the same operations as the general path, fewer lookups).
    compact: [Option<Compact>; MAX_RULES],
    /// Every rule with one plain conclusion ([`single`](Self::single)), no rule reading an
    /// output, every enabled output a fuzzylite `Centroid` with running sums ([`Sums`]) under
    /// `Maximum` aggregation, and every block with rules implying by the one t-norm `implication`
    /// (`Minimum` or `AlgebraicProduct`): the activations of a term then collapse to their largest
    /// degree as they come (the order of first activation kept), with no list of activations.
    collapse: bool,
    implication: TNorm,
    /// Per output: no two of its terms are nonzero at one sample (so the pairwise check of
    /// [`centroid_by_sums`] is not needed).
    disjoint: [bool; MAX_OUTPUTS],
    /// Per output: `disjoint` and every term `ok` ([`Unimodal`]): the block path then adds
    /// its centroid's sums term by term over the rows ([`term_sums`]).
    summed: [bool; MAX_OUTPUTS],
    /// Rows may go [`BLOCK`] at a time through [`FuzzyEngine::evaluate_block`]: every rule a
    /// [`Fast`] shape other than `General` with one plain conclusion (with `direct`, to a
    /// `Constant` term: its value in `value`), every input and output enabled, no
    /// `lock-previous`, and `collapse` or `direct`.
    block: bool,
    value: [f64; MAX_RULES],
}

/// A rule of [`Prepared::compact`]: its term degrees `a` (and `c` when `and`; `gate`: not fired
/// when `c` is 0, as [`Fast::AndZero`]), its weight, and the output and value it concludes.
#[derive(Debug, Clone, Copy)]
struct Compact {
    a: u16,
    c: u16,
    and: bool,
    gate: bool,
    output: u8,
    weight: f64,
    z: f64,
}

/// Where an output term's samples `μ_k` are nonzero (`lo..hi`), their first largest (`peak`),
/// and whether they are finite, ≥ 0, rising to the peak and falling after it (`ok`; `false` for
/// a term whose samples are not summed). `rise` and `fall` are samples per unit of `μ` on the
/// rising side (from `lo` to the sample before `peak`) and the falling side (from the sample
/// after the last largest to `hi − 1`):
/// where a side is straight they place the sample where `μ` crosses a level to within one, so
/// that [`crossing`] starts next to it (0 when a side has no extent).
#[derive(Debug, Clone, Copy, Default)]
struct Unimodal {
    ok: bool,
    peak: u32,
    lo: u32,
    hi: u32,
    rise: f64,
    fall: f64,
}

impl Unimodal {
    /// The shape of `mu(0), …, mu(r − 1)`.
    fn of(r: usize, mu: impl Fn(usize) -> f64) -> Unimodal {
        let (mut lo, mut hi, mut peak, mut finite) = (r, 0, r, true);
        for k in 0..r {
            let v = mu(k);
            finite &= v.is_finite() && v >= 0.0;
            if v != 0.0 {
                lo = lo.min(k);
                hi = k + 1;
                if peak == r || v > mu(peak) {
                    peak = k;
                }
            }
        }
        if lo >= hi {
            return Unimodal { ok: finite, ..Unimodal::default() };
        }
        let rising = (lo..peak).all(|k| mu(k) <= mu(k + 1));
        let falling = (peak..hi - 1).all(|k| mu(k) >= mu(k + 1));
        let last = (peak..hi).rev().find(|&k| mu(k) == mu(peak)).unwrap_or(peak);
        let per = |samples: usize, drop: f64| {
            let s = samples as f64 / drop;
            if s.is_finite() && s > 0.0 {
                s
            } else {
                0.0
            }
        };
        Unimodal {
            ok: finite && rising && falling,
            peak: peak as u32,
            lo: lo as u32,
            hi: hi as u32,
            // (Measured between samples of one side: the largest may lie on the other side of
            // the shape's apex, off the side's line, which would put the guesses of
            // `term_sums` off by one at random.)
            rise: if peak > lo + 1 {
                per(peak - 1 - lo, mu(peak - 1) - mu(lo))
            } else {
                per(peak - lo, mu(peak) - mu(lo))
            },
            fall: if hi > last + 2 {
                per(hi - 2 - last, mu(last + 1) - mu(hi - 1))
            } else {
                per(hi - 1 - last, mu(peak) - mu(hi - 1))
            },
        }
    }
}

/// A rule's antecedent in a common shape, over input terms `v·MAX_TERMS + t` of enabled inputs
/// without hedges: the same operations as the stack machine, without it.
#[derive(Debug, Clone, Copy)]
enum Fast {
    /// `a`.
    One(u16),
    /// `a and b` (the block's conjunction).
    And(u16, u16),
    /// `a and b` under a conjunction with `T(a, 0) = 0` (every t-norm but `BoundedDifference`):
    /// `b = 0` does not fire (`a = 0` is the gate's).
    AndZero(u16, u16),
    /// `a or b` (the block's disjunction).
    Or(u16, u16),
    /// Anything else: the stack machine.
    General,
}

impl Default for Prepared {
    fn default() -> Self {
        Prepared {
            always: [0; RULE_WORDS],
            start: [0; MAX_INPUTS * MAX_TERMS + 1],
            gated: [0; MAX_RULES],
            fast: [Fast::General; MAX_RULES],
            kill: [0; MAX_INPUTS * MAX_TERMS],
            all: 0,
            lo: [[f64::NEG_INFINITY; MAX_TERMS]; MAX_INPUTS],
            hi: [[f64::INFINITY; MAX_TERMS]; MAX_INPUTS],
            zero: [[0.0; MAX_TERMS]; MAX_INPUTS],
            samples: [[(0, 0); MAX_TERMS]; MAX_OUTPUTS],
            shapes: [[Unimodal::default(); MAX_TERMS]; MAX_OUTPUTS],
            single: [None; MAX_RULES],
            offsets: [0; MAX_OUTPUTS + 1],
            collapse: false,
            implication: TNorm::Minimum,
            disjoint: [false; MAX_OUTPUTS],
            summed: [false; MAX_OUTPUTS],
            block: false,
            value: [0.0; MAX_RULES],
            direct: false,
            compact: [None; MAX_RULES],
        }
    }
}

impl PartialEq for Prepared {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl Prepared {
    fn build(e: &FuzzyEngine) -> Prepared {
        let mut ix = Prepared::default();
        let mut gate = [u16::MAX; MAX_RULES];
        let mut count = [0u16; MAX_INPUTS * MAX_TERMS];
        for (bi, b) in e.blocks.iter().enumerate() {
            let safe = b.conjunction != Some(TNorm::BoundedDifference);
            for (j, r) in e.rules_of(bi).iter().enumerate() {
                let g = b.rules.0 as usize + j;
                let nodes = e.antecedent(r);
                let plain = nodes.iter().all(|n| match *n {
                    Node::Is { variable: Operand::Input(_), hedges, .. } => hedges.is_empty(),
                    Node::And => safe,
                    _ => false,
                });
                let at = |n: &Node| match *n {
                    Node::Is { variable: Operand::Input(v), term, hedges }
                        if hedges.is_empty() && e.inputs[v as usize].enabled =>
                    {
                        Some(v as u16 * MAX_TERMS as u16 + term as u16)
                    }
                    _ => None,
                };
                ix.fast[g] = match nodes {
                    [a] => at(a).map_or(Fast::General, Fast::One),
                    [a, c, Node::And] => match (at(a), at(c), b.conjunction) {
                        (Some(a), Some(c), Some(_)) if safe => Fast::AndZero(a, c),
                        (Some(a), Some(c), Some(_)) => Fast::And(a, c),
                        _ => Fast::General,
                    },
                    [a, c, Node::Or] => match (at(a), at(c), b.disjunction) {
                        (Some(a), Some(c), Some(_)) => Fast::Or(a, c),
                        _ => Fast::General,
                    },
                    _ => Fast::General,
                };
                ix.single[g] = match e.consequent(r) {
                    [c] if c.hedges.is_empty() && e.outputs[c.output as usize].enabled => {
                        Some((c.output, c.term))
                    }
                    _ => None,
                };
                if e.rules.len() <= 64 {
                    ix.all |= 1 << g;
                    if plain {
                        for n in nodes {
                            if let Node::Is { variable: Operand::Input(v), term, .. } = *n {
                                ix.kill[v as usize * MAX_TERMS + term as usize] |= 1 << g;
                            }
                        }
                    }
                }
                match nodes.first() {
                    Some(&Node::Is { variable: Operand::Input(v), term, .. }) if plain => {
                        let at = v as usize * MAX_TERMS + term as usize;
                        gate[g] = at as u16;
                        count[at] += 1;
                    }
                    _ => ix.always[g / 64] |= 1 << (g % 64),
                }
            }
        }
        for j in 0..MAX_INPUTS * MAX_TERMS {
            ix.start[j + 1] = ix.start[j] + count[j];
        }
        let mut fill = ix.start;
        for (g, &at) in gate.iter().enumerate().take(e.rules.len()) {
            if at != u16::MAX {
                ix.gated[fill[at as usize] as usize] = g as u16;
                fill[at as usize] += 1;
            }
        }
        for (i, v) in e.inputs.iter().enumerate() {
            for (t, term) in v.terms.iter().enumerate() {
                (ix.lo[i][t], ix.hi[i][t]) = term.shape.zero_outside();
                ix.zero[i][t] = term.height * 0.0;
            }
        }
        for (o, v) in e.outputs.iter().enumerate() {
            ix.offsets[o + 1] = ix.offsets[o] + e.output_samples_len(v);
        }
        let reads_outputs = e.rules.iter().any(|r| {
            e.antecedent(r).iter().any(|n| matches!(n, Node::Is { variable: Operand::Output(_), .. }))
        });
        ix.direct = !reads_outputs
            && e.outputs.iter().all(|v| v.defuzzifier.is_some_and(|d| d.resolution().is_none()));
        for (g, r) in e.rules.iter().enumerate().filter(|_| ix.direct) {
            let Some((output, term)) = ix.single[g] else { continue };
            let Shape::Constant { value: z } = e.outputs[output as usize].terms[term as usize].shape else {
                continue;
            };
            let (a, c, and, gate) = match ix.fast[g] {
                Fast::One(a) => (a, a, false, false),
                Fast::And(a, c) => (a, c, true, false),
                Fast::AndZero(a, c) => (a, c, true, true),
                _ => continue,
            };
            ix.compact[g] = Some(Compact { a, c, and, gate, output, weight: r.weight, z });
        }
        for (o, v) in e.outputs.iter().enumerate() {
            let Some(r) = v.defuzzifier.and_then(|d| d.resolution()) else { continue };
            let dx = (v.max - v.min) / r as f64;
            for (t, term) in v.terms.iter().enumerate() {
                let (lo, hi) = term.shape.zero_outside();
                // Samples k with x_k = min + (k + ½)·dx in [lo, hi], widened either side
                // (the samples inside are read from the table, so a wider range changes nothing).
                let k = |x: f64| ((x - v.min) / dx - 0.5).clamp(-1.0, r as f64 + 1.0);
                // (`as` truncates toward zero, so three either side cover the rounding.)
                let a = if dx > 0.0 { (k(lo) as i64 - 3).max(0) as u32 } else { 0 };
                let b = if dx > 0.0 { (k(hi) as i64 + 3).clamp(0, r as i64) as u32 } else { r };
                ix.samples[o][t] = (a, b.max(a));
                if e.sums_len(v) > 0 {
                    let cmp = e.profile.cmp();
                    let mu = |k: usize| term.membership(e.sample_x(v, r, k as u32), cmp, e.pool(), &[]);
                    ix.shapes[o][t] = Unimodal::of(r as usize, mu);
                }
            }
            let shapes = &ix.shapes[o][..v.terms.len()];
            ix.disjoint[o] = shapes.iter().enumerate().all(|(t, u)| {
                shapes[..t].iter().all(|w| u.lo >= u.hi || w.lo >= w.hi || !(w.lo < u.hi && u.lo < w.hi))
            });
            ix.summed[o] = ix.disjoint[o] && e.sums_len(v) > 0 && shapes.iter().all(|u| u.ok);
        }
        let mut implications = e.blocks.iter().filter(|b| b.enabled && b.rules.1 > 0).map(|b| b.implication);
        let first = implications.next().flatten();
        ix.implication = first.unwrap_or(TNorm::Minimum);
        ix.collapse = !reads_outputs
            && matches!(first, Some(TNorm::Minimum | TNorm::AlgebraicProduct))
            && implications.all(|i| i == first)
            && (0..e.rules.len()).all(|g| ix.single[g].is_some())
            && e.outputs.iter().all(|v| {
                !v.enabled
                    || (matches!(v.defuzzifier, Some(Defuzzifier::Centroid { .. }))
                        && e.profile == Profile::Fuzzylite
                        && v.aggregation.unwrap_or(SNorm::Maximum) == SNorm::Maximum
                        && e.sums_len(v) > 0)
            });
        ix.block = (ix.collapse || ix.direct)
            && !e.is_stateful()
            && e.inputs.iter().all(|v| v.enabled)
            && e.outputs.iter().all(|v| v.enabled)
            && (0..e.rules.len()).all(|g| !matches!(ix.fast[g], Fast::General) && ix.single[g].is_some());
        for g in 0..e.rules.len() {
            if let (true, Some((o, t))) = (ix.direct, ix.single[g]) {
                match e.outputs[o as usize].terms[t as usize].shape {
                    Shape::Constant { value } => ix.value[g] = value,
                    _ => ix.block = false,
                }
            }
        }
        ix
    }
}

/// Rows evaluated together by the block path of [`FuzzyEngine::evaluate_rows`].
const BLOCK: usize = 8;

/// No activation yet (in [`Scratch::first`]).
const NONE: u64 = u64::MAX;

/// The working space of the block path: per input term its degrees over the block's rows; per
/// output term (with `collapse`) its largest activation and the rule that first activated it.
struct Scratch {
    degrees: [[f64; BLOCK]; MAX_INPUTS * MAX_TERMS],
    clipped: [[f64; BLOCK]; MAX_OUTPUTS * MAX_TERMS],
    first: [[u64; BLOCK]; MAX_OUTPUTS * MAX_TERMS],
    /// Per term of the output at hand: its additions to the centroid's area and moment, and
    /// whether a row missed ([`term_sums`]).
    sums: [([f64; BLOCK], [f64; BLOCK], [bool; BLOCK]); MAX_TERMS],
}

/// What changes between evaluations: each output's last value (fuzzylite's `value` and
/// `previousValue`, for `lock-previous`). [`reset`](Self::reset) clears it. It also lends each
/// evaluation its working space for the term degrees and activations (3 KiB, overwritten before
/// it is read), so
/// that an evaluation need not clear a fresh one; `==` compares the values only.
#[derive(Debug, Clone, Copy)]
pub struct Memory {
    value: [f64; MAX_OUTPUTS],
    previous: [f64; MAX_OUTPUTS],
    degrees: [f64; MAX_INPUTS * MAX_TERMS],
    /// Per output term, with [`Prepared::collapse`]: its largest activation so far (read only
    /// for the terms activated in this evaluation).
    clipped: [[f64; MAX_TERMS]; MAX_OUTPUTS],
}

impl Default for Memory {
    fn default() -> Self {
        Memory {
            value: [f64::NAN; MAX_OUTPUTS],
            previous: [f64::NAN; MAX_OUTPUTS],
            degrees: [0.0; MAX_INPUTS * MAX_TERMS],
            clipped: [[0.0; MAX_TERMS]; MAX_OUTPUTS],
        }
    }
}

impl PartialEq for Memory {
    fn eq(&self, o: &Self) -> bool {
        self.value == o.value && self.previous == o.previous
    }
}

impl Memory {
    /// Forgets every previous output.
    pub fn reset(&mut self) {
        *self = Memory::default();
    }

    /// Per output, its last value and the last finite value before it (fuzzylite's `value` and
    /// `previousValue`; NaN: none yet).
    pub fn values(&self) -> ([f64; MAX_OUTPUTS], [f64; MAX_OUTPUTS]) {
        (self.value, self.previous)
    }
}

/// A weighted defuzzifier's running sums: `Σ w·z`, `Σ w`, and how many activations.
#[derive(Debug, Clone, Copy, Default)]
struct Weighted {
    sum: f64,
    weights: f64,
    count: u32,
}

impl Weighted {
    /// One activation of degree `w` of a term of value `z`.
    #[inline(always)]
    fn add(&mut self, w: f64, z: f64) {
        self.sum += w * z;
        self.weights += w;
        self.count += 1;
    }
}

#[derive(Debug, Clone, Copy)]
struct Activation {
    output: u8,
    term: u8,
    block: u8,
    degree: f64,
}

fn too_many(field: &'static str, max: usize) -> Error {
    Error::SizeMismatch { field, expected: max, found: max + 1 }
}

impl FuzzyEngine {
    /// An empty system named `name`, evaluated as `profile` computes.
    pub fn new(name: Ident, profile: Profile) -> Self {
        FuzzyEngine {
            name,
            description: Text::new(),
            profile,
            inputs: heapless::Vec::new(),
            outputs: heapless::Vec::new(),
            blocks: heapless::Vec::new(),
            rules: heapless::Vec::new(),
            nodes: heapless::Vec::new(),
            conclusions: heapless::Vec::new(),
            points: heapless::Vec::new(),
            coefficients: heapless::Vec::new(),
            index: Prepared::default(),
            valid: false,
        }
    }

    /// The profile.
    pub fn profile(&self) -> Profile {
        self.profile
    }
    /// Evaluate as another profile computes (the system is otherwise unchanged).
    pub fn set_profile(&mut self, p: Profile) {
        self.profile = p;
        if self.valid {
            // What validation derived depends on the profile (sampling, the sample table's layout).
            self.index = Prepared::build(self);
        }
    }
    /// The input variables.
    pub fn inputs(&self) -> &[InputVariable] {
        &self.inputs
    }
    /// The output variables.
    pub fn outputs(&self) -> &[OutputVariable] {
        &self.outputs
    }
    /// The rule blocks.
    pub fn blocks(&self) -> &[RuleBlock] {
        &self.blocks
    }
    /// The `Discrete` points pool.
    pub fn points(&self) -> &[(f64, f64)] {
        &self.points
    }
    /// The rules of block `b`.
    pub fn rules_of(&self, b: usize) -> &[Rule] {
        let (s, n) = self.blocks[b].rules;
        &self.rules[s as usize..s as usize + n as usize]
    }
    /// A rule's antecedent, in postfix order.
    pub fn antecedent(&self, r: &Rule) -> &[Node] {
        &self.nodes[r.nodes.0 as usize..r.nodes.0 as usize + r.nodes.1 as usize]
    }
    /// A rule's conclusions.
    pub fn consequent(&self, r: &Rule) -> &[Conclusion] {
        &self.conclusions[r.conclusions.0 as usize..r.conclusions.0 as usize + r.conclusions.1 as usize]
    }
    /// The pools terms refer into.
    pub fn pool(&self) -> Pool<'_> {
        Pool { points: &self.points, coefficients: &self.coefficients }
    }
    /// The coefficients of a `Linear` shape.
    pub fn linear_coefficients(&self, s: &Shape) -> &[f64] {
        match *s {
            Shape::Linear { start, len } => &self.coefficients[start as usize..start as usize + len as usize],
            _ => &[],
        }
    }
    /// Adds `Linear` coefficients to the pool; returns the shape that refers to them.
    pub fn add_linear(&mut self, c: &[f64]) -> Result<Shape, Error> {
        self.valid = false;
        let start = self.coefficients.len();
        if c.is_empty() || c.len() > MAX_INPUTS + 1 || start + c.len() > MAX_COEFFICIENTS {
            return Err(Error::SizeMismatch {
                field: "fuzzy.linear.coefficients",
                expected: MAX_INPUTS + 1,
                found: c.len(),
            });
        }
        for &x in c {
            let _ = self.coefficients.push(x);
        }
        Ok(Shape::Linear { start: start as u16, len: c.len() as u8 })
    }
    /// The points of a `Discrete` shape.
    pub fn discrete_points(&self, s: &Shape) -> &[(f64, f64)] {
        match *s {
            Shape::Discrete { start, len } => &self.points[start as usize..start as usize + len as usize],
            _ => &[],
        }
    }

    /// Adds an input variable.
    pub fn add_input(&mut self, v: InputVariable) -> Result<(), Error> {
        self.valid = false;
        self.inputs.push(v).map_err(|_| too_many("fuzzy.inputs", MAX_INPUTS))
    }
    /// Adds an output variable.
    pub fn add_output(&mut self, v: OutputVariable) -> Result<(), Error> {
        self.valid = false;
        self.outputs.push(v).map_err(|_| too_many("fuzzy.outputs", MAX_OUTPUTS))
    }
    /// Adds a rule block (rules go to the last block).
    pub fn add_block(&mut self, mut b: RuleBlock) -> Result<(), Error> {
        self.valid = false;
        b.rules = (self.rules.len() as u16, 0);
        self.blocks.push(b).map_err(|_| too_many("fuzzy.rule_blocks", MAX_BLOCKS))
    }
    /// Adds `Discrete` points to the pool; returns the shape that refers to them.
    pub fn add_points(&mut self, p: &[(f64, f64)]) -> Result<Shape, Error> {
        self.valid = false;
        let start = self.points.len();
        if start + p.len() > MAX_POINTS {
            return Err(Error::SizeMismatch {
                field: "fuzzy.discrete.points",
                expected: MAX_POINTS,
                found: start + p.len(),
            });
        }
        for &q in p {
            let _ = self.points.push(q);
        }
        Ok(Shape::Discrete { start: start as u16, len: p.len() as u16 })
    }

    /// Adds a rule to the last block: its antecedent in postfix order, its conclusions, its weight.
    pub fn add_rule(
        &mut self,
        antecedent: &[Node],
        conclusions: &[Conclusion],
        weight: f64,
    ) -> Result<(), Error> {
        self.valid = false;
        if self.blocks.is_empty() {
            return Err(Error::SizeMismatch { field: "fuzzy.rule_blocks", expected: 1, found: 0 });
        }
        if self.rules.len() == MAX_RULES {
            return Err(too_many("fuzzy.rules", MAX_RULES));
        }
        if antecedent.is_empty() || antecedent.len() > MAX_RULE_NODES {
            return Err(Error::SizeMismatch {
                field: "fuzzy.rule.antecedent",
                expected: MAX_RULE_NODES,
                found: antecedent.len(),
            });
        }
        if conclusions.is_empty() || conclusions.len() > u8::MAX as usize {
            return Err(Error::SizeMismatch {
                field: "fuzzy.rule.consequent",
                expected: 1,
                found: conclusions.len(),
            });
        }
        if self.nodes.len() + antecedent.len() > MAX_NODES {
            return Err(Error::SizeMismatch {
                field: "fuzzy.rules.nodes",
                expected: MAX_NODES,
                found: self.nodes.len() + antecedent.len(),
            });
        }
        if self.conclusions.len() + conclusions.len() > MAX_CONSEQUENTS {
            return Err(Error::SizeMismatch {
                field: "fuzzy.rules.conclusions",
                expected: MAX_CONSEQUENTS,
                found: self.conclusions.len() + conclusions.len(),
            });
        }
        let rule = Rule {
            nodes: (self.nodes.len() as u16, antecedent.len() as u8),
            conclusions: (self.conclusions.len() as u16, conclusions.len() as u8),
            weight,
        };
        for &n in antecedent {
            let _ = self.nodes.push(n);
        }
        for &c in conclusions {
            let _ = self.conclusions.push(c);
        }
        let _ = self.rules.push(rule);
        if let Some(b) = self.blocks.last_mut() {
            b.rules.1 += 1;
        }
        Ok(())
    }

    #[cfg(any(feature = "std", feature = "serde"))]
    pub(crate) fn replace_input(&mut self, i: usize, v: InputVariable) {
        self.valid = false;
        self.inputs[i] = v;
    }
    #[cfg(any(feature = "std", feature = "serde"))]
    pub(crate) fn replace_output(&mut self, i: usize, v: OutputVariable) {
        self.valid = false;
        self.outputs[i] = v;
    }
    #[cfg(any(feature = "std", feature = "serde"))]
    pub(crate) fn replace_block(&mut self, i: usize, b: RuleBlock) {
        self.valid = false;
        self.blocks[i] = b;
    }
    /// Lays the `Discrete` points and `Linear` coefficients out in variable order (inputs, then
    /// outputs, terms in order), so that two systems with the same definition compare equal
    /// whatever order their file declared the variables in.
    pub fn canonicalize(&mut self) {
        let mut points: heapless::Vec<(f64, f64), MAX_POINTS> = heapless::Vec::new();
        let mut coefficients: heapless::Vec<f64, MAX_COEFFICIENTS> = heapless::Vec::new();
        let (old_p, old_c) = (self.points.clone(), self.coefficients.clone());
        let mut fix = |t: &mut Term| match t.shape {
            Shape::Discrete { start, len } => {
                let at = points.len() as u16;
                for &q in &old_p[start as usize..start as usize + len as usize] {
                    let _ = points.push(q);
                }
                t.shape = Shape::Discrete { start: at, len };
            }
            Shape::Linear { start, len } => {
                let at = coefficients.len() as u16;
                for &c in &old_c[start as usize..start as usize + len as usize] {
                    let _ = coefficients.push(c);
                }
                t.shape = Shape::Linear { start: at, len };
            }
            _ => {}
        };
        for v in self.inputs.iter_mut() {
            v.terms.iter_mut().for_each(&mut fix);
        }
        for v in self.outputs.iter_mut() {
            v.terms.iter_mut().for_each(&mut fix);
        }
        self.points = points;
        self.coefficients = coefficients;
    }

    /// Removes every rule block and rule (variables stay).
    pub fn clear_blocks(&mut self) {
        self.valid = false;
        self.blocks.clear();
        self.rules.clear();
        self.nodes.clear();
        self.conclusions.clear();
    }

    /// Number of input variables.
    pub fn n_inputs(&self) -> usize {
        self.inputs.len()
    }
    /// Number of output variables.
    pub fn n_outputs(&self) -> usize {
        self.outputs.len()
    }
    /// Whether an evaluation depends on the ones before it (an output with `lock-previous`); if
    /// not, rows may be evaluated in any order, each with a fresh [`Memory`], to the same bits.
    pub fn is_stateful(&self) -> bool {
        self.outputs.iter().any(|o| o.lock_previous)
    }
    /// Whether [`evaluate_rows`](Self::evaluate_rows) takes this system's rows eight at a time
    /// (input term by input term, rule by rule over the eight rows, then each row's outputs):
    /// true of a validated system without `lock-previous` whose inputs and outputs are all
    /// enabled, whose rules are each `a`, `a and b` or `a or b` over plain input propositions
    /// with one plain conclusion, and whose outputs are all weighted (`WeightedAverage` /
    /// `WeightedSum` of `Constant` terms) or all fuzzylite `Centroid`s with running sums under
    /// `Maximum` aggregation and one implication (`Minimum` or `AlgebraicProduct`). Either way
    /// each row has the bits of [`evaluate_with`](Self::evaluate_with).
    pub fn batches(&self) -> bool {
        self.valid && self.index.block
    }

    /// Number of rules over all blocks.
    pub fn n_rules(&self) -> usize {
        self.rules.len()
    }

    /// Checks the whole system: ranges, term parameters, rule references, operators present where
    /// used, defuzzifiers and their resolutions. Errors name the field and value.
    pub fn validate(&mut self) -> Result<(), Error> {
        self.valid = false;
        if self.inputs.is_empty() {
            return Err(Error::SizeMismatch { field: "fuzzy.inputs", expected: 1, found: 0 });
        }
        if self.outputs.is_empty() {
            return Err(Error::SizeMismatch { field: "fuzzy.outputs", expected: 1, found: 0 });
        }
        for v in &self.inputs {
            check_range("fuzzy.input.range", v.min, v.max)?;
            for t in &v.terms {
                self.check_term(t, false)?;
            }
        }
        for v in &self.outputs {
            for t in &v.terms {
                if let Shape::Linear { len, .. } = t.shape {
                    let n = self.inputs.len();
                    if len as usize != n && len as usize != n + 1 {
                        return Err(Error::SizeMismatch {
                            field: "fuzzy.term.linear",
                            expected: n,
                            found: len as usize,
                        });
                    }
                }
            }
            check_range("fuzzy.output.range", v.min, v.max)?;
            if v.default.is_infinite() {
                return Err(Error::invalid("fuzzy.output.default", v.default, "must be finite or NaN"));
            }
            let d = v.defuzzifier.ok_or(Error::invalid(
                "fuzzy.output.defuzzifier",
                f64::NAN,
                "an output needs a defuzzifier",
            ))?;
            for t in &v.terms {
                self.check_term(t, true)?;
            }
            match d.resolution() {
                Some(r) => {
                    if !(1..=MAX_RESOLUTION).contains(&r) || (self.profile == Profile::Matlab && r < 2) {
                        return Err(Error::invalid(
                            "fuzzy.output.defuzzifier.resolution",
                            r as f64,
                            "must be in 1..=1000000 (matlab: >= 2)",
                        ));
                    }
                    if v.aggregation.is_none() {
                        return Err(Error::invalid(
                            "fuzzy.output.aggregation",
                            f64::NAN,
                            "an integral defuzzifier needs an aggregation s-norm",
                        ));
                    }
                    if v.terms.iter().any(|t| t.shape.is_takagi_sugeno()) {
                        return Err(Error::invalid(
                            "fuzzy.output.terms",
                            f64::NAN,
                            "Constant/Linear terms need a weighted defuzzifier",
                        ));
                    }
                }
                None => {
                    if let Defuzzifier::WeightedAverage { explicit: false }
                    | Defuzzifier::WeightedSum { explicit: false } = d
                    {
                        if !v.terms.iter().all(|t| t.shape.is_takagi_sugeno()) {
                            return Err(Error::invalid(
                                "fuzzy.output.defuzzifier",
                                f64::NAN,
                                "Tsukamoto (a weighted defuzzifier on non-Constant/Linear terms) is not supported; write `TakagiSugeno` to use the terms' membership of the degree",
                            ));
                        }
                    }
                }
            }
        }
        // The sample table is allocated from these numbers: bounded before anyone allocates it.
        let samples = self.samples_len();
        if samples > MAX_SAMPLES {
            return Err(Error::invalid(
                "fuzzy.output.defuzzifier.resolution",
                samples as f64,
                "resolution × (terms + 1) over all outputs: the sample table may hold at most 16777216 values (128 MiB)",
            ));
        }
        for (bi, b) in self.blocks.iter().enumerate() {
            for r in self.rules_of(bi) {
                if !(r.weight.is_finite() && (0.0..=1.0).contains(&r.weight)) {
                    return Err(Error::invalid("fuzzy.rule.weight", r.weight, "must be in [0, 1]"));
                }
                let mut depth = 0usize;
                for n in self.antecedent(r) {
                    match *n {
                        Node::Is { variable, term, hedges } => {
                            let terms = match variable {
                                Operand::Input(i) => self.inputs.get(i as usize).map(|v| v.terms.len()),
                                Operand::Output(o) => self.outputs.get(o as usize).map(|v| v.terms.len()),
                            }
                            .ok_or(Error::invalid(
                                "fuzzy.rule.variable",
                                f64::NAN,
                                "no such variable",
                            ))?;
                            if !hedges.ends_with_any() && term as usize >= terms {
                                return Err(Error::invalid("fuzzy.rule.term", term as f64, "no such term"));
                            }
                            depth += 1;
                        }
                        Node::And | Node::Or => {
                            if depth < 2 {
                                return Err(Error::invalid(
                                    "fuzzy.rule.antecedent",
                                    depth as f64,
                                    "an operator needs two operands",
                                ));
                            }
                            if *n == Node::And && b.conjunction.is_none() {
                                return Err(Error::invalid(
                                    "fuzzy.rule_block.conjunction",
                                    f64::NAN,
                                    "a rule uses `and` but the block has no conjunction",
                                ));
                            }
                            if *n == Node::Or && b.disjunction.is_none() {
                                return Err(Error::invalid(
                                    "fuzzy.rule_block.disjunction",
                                    f64::NAN,
                                    "a rule uses `or` but the block has no disjunction",
                                ));
                            }
                            depth -= 1;
                        }
                    }
                }
                if depth != 1 {
                    return Err(Error::invalid(
                        "fuzzy.rule.antecedent",
                        depth as f64,
                        "must reduce to one expression",
                    ));
                }
                for c in self.consequent(r) {
                    let v = self.outputs.get(c.output as usize).ok_or(Error::invalid(
                        "fuzzy.rule.consequent",
                        c.output as f64,
                        "no such output variable",
                    ))?;
                    if c.term as usize >= v.terms.len() {
                        return Err(Error::invalid(
                            "fuzzy.rule.consequent.term",
                            c.term as f64,
                            "no such term",
                        ));
                    }
                    if v.defuzzifier.and_then(|d| d.resolution()).is_some() && b.implication.is_none() {
                        return Err(Error::invalid("fuzzy.rule_block.implication", f64::NAN, "a rule concludes an output with an integral defuzzifier but the block has no implication"));
                    }
                }
            }
        }
        self.index = Prepared::build(self);
        self.valid = true;
        Ok(())
    }

    pub(crate) fn check_term(&self, t: &Term, output: bool) -> Result<(), Error> {
        if !t.height.is_finite() {
            return Err(Error::invalid("fuzzy.term.height", t.height, "must be finite"));
        }
        let mut p = [0.0; 4];
        let n = t.shape.params(&mut p);
        for &x in &p[..n] {
            if x.is_nan() {
                return Err(Error::invalid("fuzzy.term.parameters", x, "must not be NaN"));
            }
        }
        let finite = |x: f64| -> Result<(), Error> {
            if x.is_finite() {
                Ok(())
            } else {
                Err(Error::invalid("fuzzy.term.parameters", x, "must be finite"))
            }
        };
        let positive = |x: f64| -> Result<(), Error> {
            if x.is_finite() && x != 0.0 {
                Ok(())
            } else {
                Err(Error::invalid("fuzzy.term.parameters", x, "must be finite and non-zero"))
            }
        };
        match t.shape {
            Shape::Triangle { a, b, c } => {
                finite(b)?;
                if !(a <= b && b <= c) || a == c {
                    return Err(Error::invalid(
                        "fuzzy.term.triangle",
                        b,
                        "vertices must satisfy a <= b <= c, a < c",
                    ));
                }
            }
            Shape::Trapezoid { a, b, c, d } if !(a <= b && b <= c && c <= d) || a == d => {
                return Err(Error::invalid(
                    "fuzzy.term.trapezoid",
                    b,
                    "vertices must satisfy a <= b <= c <= d, a < d",
                ));
            }
            Shape::Gaussian { mean, sd } => {
                finite(mean)?;
                positive(sd)?;
            }
            Shape::GaussianProduct { mean_a, sd_a, mean_b, sd_b } => {
                finite(mean_a)?;
                finite(mean_b)?;
                positive(sd_a)?;
                positive(sd_b)?;
            }
            Shape::Bell { center, width, slope } => {
                finite(center)?;
                positive(width)?;
                finite(slope)?;
            }
            Shape::Cosine { center, width } | Shape::Spike { center, width } => {
                finite(center)?;
                positive(width)?;
            }
            Shape::Discrete { start, len } => {
                let pts = self
                    .points
                    .get(start as usize..start as usize + len as usize)
                    .ok_or(Error::invalid("fuzzy.term.discrete", len as f64, "points out of the pool"))?;
                if pts.is_empty() {
                    return Err(Error::SizeMismatch { field: "fuzzy.term.discrete", expected: 1, found: 0 });
                }
                for (i, q) in pts.iter().enumerate() {
                    if !(q.0.is_finite() && q.1.is_finite()) {
                        return Err(Error::invalid_at(
                            "fuzzy.term.discrete",
                            i,
                            if q.0.is_finite() { q.1 } else { q.0 },
                            "points must be finite",
                        ));
                    }
                    if i > 0 && q.0 < pts[i - 1].0 {
                        return Err(Error::invalid_at(
                            "fuzzy.term.discrete",
                            i,
                            q.0,
                            "x must be non-decreasing",
                        ));
                    }
                }
            }
            Shape::Linear { start, len } => {
                let c = self
                    .coefficients
                    .get(start as usize..start as usize + len as usize)
                    .ok_or(Error::invalid("fuzzy.term.linear", len as f64, "coefficients out of the pool"))?;
                for &x in c {
                    finite(x)?;
                }
            }
            Shape::Constant { value } => finite(value)?,
            // The rest take any non-NaN numbers (checked above).
            _ => {}
        }
        if t.shape.is_takagi_sugeno() && !output {
            return Err(Error::invalid(
                "fuzzy.input.terms",
                f64::NAN,
                "Constant/Linear terms belong to outputs",
            ));
        }
        Ok(())
    }

    /// The outputs at `inputs` with a fresh [`Memory`] (so `lock-previous` has no effect).
    pub fn evaluate(&self, inputs: &[f64], outputs: &mut [f64]) -> Result<(), Error> {
        self.evaluate_with(&mut Memory::default(), None, inputs, outputs)
    }

    /// Length of the sample table of [`fill_samples`](Self::fill_samples).
    pub fn samples_len(&self) -> usize {
        self.outputs.iter().map(|o| self.output_samples_len(o)).sum()
    }

    fn output_samples_len(&self, o: &OutputVariable) -> usize {
        let r = o.defuzzifier.and_then(|d| d.resolution()).map_or(0, |r| r as usize);
        r * (o.terms.len() + 1) + self.sums_len(o)
    }

    /// Length of an output's running sums ([`Sums`]) in the sample table: 0 but for a `Centroid`
    /// of the fuzzylite profile within [`SUMS_MAX_VALUES`].
    fn sums_len(&self, o: &OutputVariable) -> usize {
        match (self.profile, o.defuzzifier) {
            (Profile::Fuzzylite, Some(Defuzzifier::Centroid { resolution })) => {
                let n = Sums::len(resolution as usize, o.terms.len());
                if n <= SUMS_MAX_VALUES {
                    n
                } else {
                    0
                }
            }
            _ => 0,
        }
    }

    /// Fills `table` (length [`samples_len`](Self::samples_len)) with, per output of an integral
    /// defuzzifier, its sample points and every term's membership at them (one row each);
    /// [`evaluate_with`](Self::evaluate_with) then reads them instead of computing them (same
    /// bits, fewer operations).
    pub fn fill_samples(&self, table: &mut [f64]) -> Result<(), Error> {
        if table.len() != self.samples_len() {
            return Err(Error::SizeMismatch {
                field: "fuzzy.samples",
                expected: self.samples_len(),
                found: table.len(),
            });
        }
        let cmp = self.profile.cmp();
        let mut at = 0;
        for (oi, o) in self.outputs.iter().enumerate() {
            if let Some(r) = o.defuzzifier.and_then(|d| d.resolution()) {
                for k in 0..r {
                    table[at] = self.sample_x(o, r, k);
                    at += 1;
                }
                for t in &o.terms {
                    for k in 0..r {
                        table[at] = t.membership(self.sample_x(o, r, k), cmp, self.pool(), &[]);
                        at += 1;
                    }
                }
                let n = self.sums_len(o);
                if n > 0 {
                    let rows_len = r as usize * (o.terms.len() + 1);
                    let (rows, sums) = table[at - rows_len..at + n].split_at_mut(rows_len);
                    Sums::fill(rows, sums, r as usize, &self.index.shapes[oi][..o.terms.len()]);
                    at += n;
                }
            }
        }
        Ok(())
    }

    #[inline(always)]
    fn sample_x(&self, o: &OutputVariable, r: u32, k: u32) -> f64 {
        match self.profile {
            Profile::Fuzzylite => {
                let dx = (o.max - o.min) / r as f64;
                o.min + (k as f64 + 0.5) * dx
            }
            Profile::Matlab => {
                if k + 1 == r {
                    o.max
                } else {
                    o.min + k as f64 * (o.max - o.min) / (r - 1) as f64
                }
            }
        }
    }

    /// The outputs at `inputs`, updating `memory` (for `lock-previous`), reading term samples from
    /// `samples` when given (see [`fill_samples`](Self::fill_samples)).
    pub fn evaluate_with(
        &self,
        memory: &mut Memory,
        samples: Option<&[f64]>,
        inputs: &[f64],
        outputs: &mut [f64],
    ) -> Result<(), Error> {
        self.evaluate_inline(memory, samples, inputs, outputs)
    }

    /// The number of rows in `x_len` inputs with `y_len` outputs (`n_inputs()` and `n_outputs()`
    /// per row); a ragged or mismatched batch is a `SizeMismatch` error on `fuzzy.rows`.
    pub fn rows(&self, x_len: usize, y_len: usize) -> Result<usize, Error> {
        let (ni, no) = (self.inputs.len(), self.outputs.len());
        let rows = x_len / ni.max(1);
        if ni == 0 || x_len != rows * ni || y_len != rows * no {
            return Err(Error::SizeMismatch { field: "fuzzy.rows", expected: rows * no, found: y_len });
        }
        Ok(rows)
    }

    /// [`evaluate_with`](Self::evaluate_with) over rows: `x` holds `n_inputs()` values per row,
    /// `y` receives `n_outputs()` per row (the rows of `x` and `y` must agree), one after another
    /// with the one `memory`. (Inlined into its callers, so that a caller compiled for a wider
    /// vector unit, e.g. inside `rafsmc::batch::on_best_isa`, compiles it for that unit too.)
    ///
    /// A system that [`batches`](Self::batches) goes through its rows eight at a time: each
    /// input term's degrees over the eight rows (the piecewise-linear shapes without a branch),
    /// each rule over them (skipped where it cannot fire in any of the eight), then each
    /// output's value row by row (a `Centroid`'s sums term by term over the rows). Each row has
    /// the bits of [`evaluate_with`](Self::evaluate_with) and `memory` ends as it would; eight
    /// rows holding a NaN input, and the rows left over, go one at a time. That path takes about
    /// 40 KiB of stack for its working space.
    #[inline(always)]
    pub fn evaluate_rows(
        &self,
        memory: &mut Memory,
        samples: Option<&[f64]>,
        x: &[f64],
        y: &mut [f64],
    ) -> Result<(), Error> {
        let rows = self.rows(x.len(), y.len())?;
        let (ni, no) = (self.inputs.len(), self.outputs.len());
        // (A sample table of the wrong length goes one row at a time, which refuses it.)
        let table = samples.filter(|s| s.len() == self.index.offsets[no]);
        let fits = samples.is_none() || table.is_some();
        if self.valid && self.index.block && fits && (self.index.direct || table.is_some()) && rows >= BLOCK {
            // Eight rows at a time (the same bits as one at a time; a block with a NaN input,
            // and the rows left over, one at a time).
            let mut scratch = Scratch {
                degrees: [[0.0; BLOCK]; MAX_INPUTS * MAX_TERMS],
                clipped: [[0.0; BLOCK]; MAX_OUTPUTS * MAX_TERMS],
                first: [[NONE; BLOCK]; MAX_OUTPUTS * MAX_TERMS],
                sums: [([0.0; BLOCK], [0.0; BLOCK], [false; BLOCK]); MAX_TERMS],
            };
            let (xb, yb) = (x.chunks_exact(ni * BLOCK), y.chunks_exact_mut(no * BLOCK));
            let (xr, yr) = (xb.remainder(), x.len() - xb.remainder().len());
            for (xi, yi) in xb.zip(yb) {
                if xi.iter().any(|v| v.is_nan()) {
                    for (xj, yj) in xi.chunks_exact(ni).zip(yi.chunks_exact_mut(no)) {
                        self.evaluate_inline(memory, samples, xj, yj)?;
                    }
                } else {
                    self.evaluate_block(&mut scratch, memory, table, xi, yi);
                }
            }
            let ys = &mut y[yr / ni * no..];
            for (xj, yj) in xr.chunks_exact(ni).zip(ys.chunks_exact_mut(no)) {
                self.evaluate_inline(memory, samples, xj, yj)?;
            }
            return Ok(());
        }
        for (xi, yi) in x.chunks_exact(ni).zip(y.chunks_exact_mut(no)) {
            self.evaluate_inline(memory, samples, xi, yi)?;
        }
        Ok(())
    }

    /// [`BLOCK`] rows without NaN of a system with [`Prepared::block`] (its sample table
    /// `table` checked), term by term and rule by rule over the rows, then output by output row
    /// by row: the operations of [`evaluate_inline`](Self::evaluate_inline) on each row, in the
    /// same order, so the same bits. (Rules are not gated here: a rule that the gate would skip
    /// does not fire.)
    #[inline(always)]
    fn evaluate_block(
        &self,
        scratch: &mut Scratch,
        memory: &mut Memory,
        table: Option<&[f64]>,
        x: &[f64],
        y: &mut [f64],
    ) {
        let cmp = self.profile.cmp();
        let (ni, no) = (self.inputs.len(), self.outputs.len());
        let ix = &self.index;
        let mut xs = [[0.0f64; BLOCK]; MAX_INPUTS];
        for (i, v) in self.inputs.iter().enumerate() {
            for (row, c) in xs[i].iter_mut().enumerate() {
                let xi = x[row * ni + i];
                *c = if v.lock_range { bound(xi, v.min, v.max) } else { xi };
            }
        }
        let deg = &mut scratch.degrees;
        for (i, v) in self.inputs.iter().enumerate() {
            let xr = &xs[i];
            for (t, term) in v.terms.iter().enumerate() {
                let out = &mut deg[i * MAX_TERMS + t];
                let h = term.height;
                match term.shape {
                    Shape::Triangle { a, b, c } => term::triangle_rows(xr, out, (a, b, c), h, cmp),
                    Shape::Trapezoid { a, b, c, d } => term::trapezoid_rows(xr, out, (a, b, c, d), h, cmp),
                    Shape::Ramp { start, end } => term::ramp_rows(xr, out, (start, end), h, cmp),
                    Shape::Gaussian { mean, sd } => term::gaussian_rows(xr, out, (mean, sd), h),
                    _ => {
                        let (lo, hi, zero) = (ix.lo[i][t], ix.hi[i][t], ix.zero[i][t]);
                        for row in 0..BLOCK {
                            let xi = xr[row];
                            out[row] = if (xi >= lo) & (xi <= hi) {
                                let mut at = [0.0; MAX_INPUTS];
                                for (j, a) in at.iter_mut().enumerate().take(ni) {
                                    *a = xs[j][row];
                                }
                                term.membership(xi, cmp, self.pool(), &at[..ni])
                            } else {
                                zero
                            };
                        }
                    }
                }
            }
        }
        // With `direct`, per output and row: the sums of a `Weighted`.
        let (mut sums_w, mut weights) = ([[0.0f64; BLOCK]; MAX_OUTPUTS], [[0.0f64; BLOCK]; MAX_OUTPUTS]);
        let mut counts = [[0u64; BLOCK]; MAX_OUTPUTS];
        if ix.collapse {
            for (o, v) in self.outputs.iter().enumerate() {
                for t in 0..v.terms.len() {
                    scratch.first[o * MAX_TERMS + t] = [NONE; BLOCK];
                }
            }
        }
        // Up to 64 rules: the rules that can fire in some row (those killed in every row, by a
        // term of degree 0 in a pure conjunction, do not fire: see [`Prepared`]).
        let live = if self.rules.len() <= 64 {
            let mut killed = [0u64; BLOCK];
            for (i, v) in self.inputs.iter().enumerate() {
                for j in i * MAX_TERMS..i * MAX_TERMS + v.terms.len() {
                    let (d, k) = (&deg[j], ix.kill[j]);
                    for row in 0..BLOCK {
                        killed[row] |= k & mask(d[row] == 0.0);
                    }
                }
            }
            killed.iter().fold(0, |l, &k| l | (ix.all & !k))
        } else {
            u64::MAX
        };
        for b in self.blocks.iter().filter(|b| b.enabled) {
            for g in b.rules.0 as usize..b.rules.0 as usize + b.rules.1 as usize {
                if g < 64 && live & (1 << g) == 0 {
                    continue;
                }
                let mut v = [0.0f64; BLOCK];
                // Per row: all ones unless gated ([`Fast::AndZero`] with `c = 0`). (The loops
                // below select by bit masks, so the compiler turns them into vector code.)
                let mut open = [!0u64; BLOCK];
                let pair = |a: u16, c: u16| (&deg[a as usize], &deg[c as usize]);
                match ix.fast[g] {
                    Fast::One(a) => v = deg[a as usize],
                    Fast::And(a, c) | Fast::AndZero(a, c) => {
                        if let Fast::AndZero(_, c) = ix.fast[g] {
                            for row in 0..BLOCK {
                                open[row] = mask(deg[c as usize][row] != 0.0);
                            }
                        }
                        match b.conjunction {
                            Some(TNorm::Minimum) => rowwise(pair(a, c), &mut v, norm::fmin),
                            Some(TNorm::AlgebraicProduct) => rowwise(pair(a, c), &mut v, |p, q| p * q),
                            Some(t) => rowwise(pair(a, c), &mut v, |p, q| t.compute(p, q, cmp)),
                            None => v = [f64::NAN; BLOCK],
                        }
                    }
                    Fast::Or(a, c) => match b.disjunction {
                        Some(SNorm::Maximum) => rowwise(pair(a, c), &mut v, norm::fmax),
                        Some(s) => rowwise(pair(a, c), &mut v, |p, q| s.compute(p, q, cmp)),
                        None => v = [f64::NAN; BLOCK],
                    },
                    // (Not with `block`.)
                    Fast::General => continue,
                }
                let Some((o, t)) = ix.single[g] else { continue };
                let w = self.rules[g].weight;
                // (`d > 0` is the per-row path's "neither NaN nor ≤ 0". Adding 0 for a rule that
                // does not fire leaves a sum's bits: it starts at +0, so it is never −0.)
                if ix.direct {
                    let (z, o) = (ix.value[g], o as usize);
                    let (sum, weights, count) = (&mut sums_w[o], &mut weights[o], &mut counts[o]);
                    for row in 0..BLOCK {
                        let d = w * v[row];
                        let fired = open[row] & mask(d > 0.0);
                        sum[row] += f64::from_bits((d * z).to_bits() & fired);
                        weights[row] += f64::from_bits(d.to_bits() & fired);
                        count[row] += fired & 1;
                    }
                } else {
                    let at = o as usize * MAX_TERMS + t as usize;
                    let (clip, first) = (&mut scratch.clipped[at], &mut scratch.first[at]);
                    for row in 0..BLOCK {
                        let d = w * v[row];
                        let fired = open[row] & mask(d > 0.0);
                        let new = fired & mask(first[row] == NONE);
                        let (c, m) = (clip[row], norm::fmax(clip[row], d));
                        let bits =
                            (d.to_bits() & new) | (m.to_bits() & fired & !new) | (c.to_bits() & !fired);
                        clip[row] = f64::from_bits(bits);
                        first[row] = (g as u64 & new) | (first[row] & !new);
                    }
                }
            }
        }
        // Output by output, row by row (each output's memory in row order, as one row at a
        // time leaves it).
        for (oi, o) in self.outputs.iter().enumerate() {
            let r = o.defuzzifier.and_then(|d| d.resolution()).unwrap_or(1) as usize;
            let tab = table.map(|s| &s[ix.offsets[oi]..ix.offsets[oi + 1]]);
            // With `summed`: each term's additions to the centroid's sums at each row's degree.
            let sums = &mut scratch.sums;
            // (The length holds already, `tab` being this output's part of a table checked
            // whole; stated here, it lets the compiler drop `term_sums`'s bounds checks: measured
            // 77.5 → 74.5 ns per tipper row.)
            let summed = match tab {
                Some(tab)
                    if ix.collapse
                        && ix.summed[oi]
                        && tab.len() == r * (o.terms.len() + 1) + Sums::len(r, o.terms.len()) =>
                {
                    let product = ix.implication != TNorm::Minimum;
                    for (t, (area, moment, miss)) in sums.iter_mut().enumerate().take(o.terms.len()) {
                        let d = &scratch.clipped[oi * MAX_TERMS + t];
                        term_sums(
                            tab,
                            r,
                            o.terms.len(),
                            t,
                            &ix.shapes[oi][t],
                            product,
                            d,
                            area,
                            moment,
                            miss,
                        );
                    }
                    true
                }
                _ => false,
            };
            for row in 0..BLOCK {
                if memory.value[oi].is_finite() {
                    memory.previous[oi] = memory.value[oi];
                }
                let result = match (ix.direct, o.defuzzifier, tab) {
                    (true, Some(d), _) if counts[oi][row] > 0 => {
                        let w = Weighted { sum: sums_w[oi][row], weights: weights[oi][row], count: 1 };
                        self.weighted(o, d, w)
                    }
                    (true, _, _) => self.empty_value(o, memory.previous[oi]),
                    (false, Some(_), Some(tab)) => {
                        // The activated terms in the order of their first activation.
                        let mut terms = [(0u64, 0u8); MAX_TERMS];
                        let mut n = 0;
                        for t in 0..o.terms.len() {
                            let f = scratch.first[oi * MAX_TERMS + t][row];
                            if f != NONE {
                                let mut k = n;
                                while k > 0 && terms[k - 1].0 > f {
                                    terms[k] = terms[k - 1];
                                    k -= 1;
                                }
                                terms[k] = (f, t as u8);
                                n += 1;
                            }
                        }
                        // The sums in that order (centroid_by_sums's additions), unless a
                        // term missed at this row.
                        let (mut area, mut xc, mut missed) = (0.0, 0.0, !summed);
                        for &(_, t) in &terms[..n] {
                            let (a, m, miss) = &sums[t as usize];
                            area += a[row];
                            xc += m[row];
                            missed |= miss[row];
                        }
                        let (imp, clipped) = (ix.implication, &scratch.clipped[oi * MAX_TERMS..]);
                        let item = |i: usize| (terms[i].1, imp, clipped[terms[i].1 as usize][row]);
                        if n == 0 {
                            self.empty_value(o, memory.previous[oi])
                        } else if !missed {
                            xc / area
                        } else {
                            self.centroid_collapsed(oi, tab, r, n, item)
                        }
                    }
                    _ => f64::NAN,
                };
                let v = if o.lock_range { bound(result, o.min, o.max) } else { result };
                memory.value[oi] = v;
                y[row * no + oi] = v;
            }
        }
    }

    /// The `Centroid` of output `oi`'s collapsed activations `item(0..n)` (each term once,
    /// under the system's one implication) from its sample table `tab`: from the running sums
    /// when they give it ([`centroid_by_sums`]), else by the pass over the samples.
    #[inline(always)]
    fn centroid_collapsed(
        &self,
        oi: usize,
        tab: &[f64],
        r: usize,
        n: usize,
        item: impl Fn(usize) -> (u8, TNorm, f64),
    ) -> f64 {
        let (ix, terms) = (&self.index, self.outputs[oi].terms.len());
        match centroid_by_sums(tab, r, terms, n, &item, &ix.shapes[oi], ix.disjoint[oi]) {
            Some(v) => v,
            None => {
                let all: heapless::Vec<(u8, TNorm, f64), MAX_TERMS> = (0..n).map(item).collect();
                centroid_max_collapsed(tab, r, &all, &ix.samples[oi])
            }
        }
    }

    #[inline(always)]
    fn evaluate_inline(
        &self,
        memory: &mut Memory,
        samples: Option<&[f64]>,
        inputs: &[f64],
        outputs: &mut [f64],
    ) -> Result<(), Error> {
        if !self.valid {
            return Err(Error::invalid("fuzzy", f64::NAN, "the system has not passed validate()"));
        }
        if inputs.len() != self.inputs.len() {
            return Err(Error::SizeMismatch {
                field: "fuzzy.inputs",
                expected: self.inputs.len(),
                found: inputs.len(),
            });
        }
        if outputs.len() != self.outputs.len() {
            return Err(Error::SizeMismatch {
                field: "fuzzy.outputs",
                expected: self.outputs.len(),
                found: outputs.len(),
            });
        }
        if let Some(s) = samples {
            // (`samples_len()`, as of `validate()`.)
            let expected = self.index.offsets[self.outputs.len()];
            if s.len() != expected {
                return Err(Error::SizeMismatch { field: "fuzzy.samples", expected, found: s.len() });
            }
        }
        let cmp = self.profile.cmp();
        let n_in = self.inputs.len();
        let mut x = [0.0f64; MAX_INPUTS];
        let mut any_nan = false;
        for (i, v) in self.inputs.iter().enumerate() {
            let xi = inputs[i];
            x[i] = if v.lock_range { bound(xi, v.min, v.max) } else { xi };
            any_nan |= xi.is_nan();
        }
        let x = &x[..n_in];
        let mut acts: heapless::Vec<Activation, MAX_CONSEQUENTS> = heapless::Vec::new();
        let mut direct = [Weighted::default(); MAX_OUTPUTS];
        // With `collapse` (and the sample table): per output, its activated terms in the order of
        // their first activation (`order[o][..count[o]]`, `seen[o]` their bits), each at its
        // largest degree (`memory.clipped`).
        let collapse = self.index.collapse && samples.is_some();
        let (mut order, mut count, mut seen) =
            ([[0u8; MAX_TERMS]; MAX_OUTPUTS], [0u8; MAX_OUTPUTS], [0u32; MAX_OUTPUTS]);
        let clipped = &mut memory.clipped;
        if !any_nan {
            let deg = &mut memory.degrees;
            let ix = &self.index;
            // Up to 64 rules: the pure conjunctions that hold a term of degree 0 (`killed`).
            let mut killed = 0u64;
            for (i, v) in self.inputs.iter().enumerate() {
                let row = i * MAX_TERMS..i * MAX_TERMS + v.terms.len();
                if !v.enabled {
                    deg[row.clone()].fill(0.0);
                    killed |= ix.kill[row].iter().fold(0, |k, &m| k | m);
                    continue;
                }
                // (The input's rows cut once, so that the loop runs without bounds checks.)
                let nt = v.terms.len();
                let (row, kill) = (&mut deg[i * MAX_TERMS..][..nt], &ix.kill[i * MAX_TERMS..][..nt]);
                let (lo, hi, zero) = (&ix.lo[i][..nt], &ix.hi[i][..nt], &ix.zero[i][..nt]);
                let xi = x[i];
                for (t, term) in v.terms.iter().enumerate().take(nt) {
                    let d = if (xi >= lo[t]) & (xi <= hi[t]) {
                        term.membership(xi, cmp, self.pool(), x)
                    } else {
                        // What `membership` gives there, sign of the zero included.
                        zero[t]
                    };
                    row[t] = d;
                    killed |= if d == 0.0 { kill[t] } else { 0 };
                }
            }
            // The rules that can fire.
            let mut live = [0u64; RULE_WORDS];
            if self.rules.len() <= 64 {
                live[0] = ix.all & !killed;
            } else {
                // The ungated ones and those gated by a term of degree != 0.
                live = ix.always;
                for (i, v) in self.inputs.iter().enumerate() {
                    for j in i * MAX_TERMS..i * MAX_TERMS + v.terms.len() {
                        if deg[j] != 0.0 {
                            for &g in &ix.gated[ix.start[j] as usize..ix.start[j + 1] as usize] {
                                live[g as usize / 64] |= 1 << (g % 64);
                            }
                        }
                    }
                }
            }
            for (bi, b) in self.blocks.iter().enumerate() {
                if !b.enabled || b.rules.1 == 0 {
                    continue;
                }
                let (lo, hi) = (b.rules.0 as usize, b.rules.0 as usize + b.rules.1 as usize);
                for w in lo / 64..hi.div_ceil(64) {
                    // This block's bits of word `w`.
                    let first = (lo.max(w * 64) - w * 64) as u32;
                    let end = (hi.min(w * 64 + 64) - w * 64) as u32;
                    let span =
                        if end - first == 64 { u64::MAX } else { ((1u64 << (end - first)) - 1) << first };
                    let mut bits = live[w] & span;
                    while bits != 0 {
                        let g = w * 64 + bits.trailing_zeros() as usize;
                        bits &= bits - 1;
                        if let Some(k) = ix.compact[g] {
                            let x0 = deg[k.a as usize];
                            let v = if k.and {
                                let x1 = deg[k.c as usize];
                                if k.gate && x1 == 0.0 {
                                    continue;
                                }
                                b.conjunction.map_or(f64::NAN, |t| t.compute(x0, x1, cmp))
                            } else {
                                x0
                            };
                            let d = k.weight * v;
                            if d.is_nan() || d <= 0.0 {
                                continue;
                            }
                            direct[k.output as usize].add(d, k.z);
                            continue;
                        }
                        let r = &self.rules[g];
                        let a = match ix.fast[g] {
                            Fast::One(a) => deg[a as usize],
                            Fast::AndZero(_, c) if deg[c as usize] == 0.0 => continue,
                            Fast::And(a, c) | Fast::AndZero(a, c) => b
                                .conjunction
                                .map_or(f64::NAN, |t| t.compute(deg[a as usize], deg[c as usize], cmp)),
                            Fast::Or(a, c) => b
                                .disjunction
                                .map_or(f64::NAN, |t| t.compute(deg[a as usize], deg[c as usize], cmp)),
                            Fast::General => self.antecedent_degree(b, r, deg, &acts, cmp),
                        };
                        let d = r.weight * a;
                        if d.is_nan() || d <= 0.0 {
                            continue;
                        }
                        if let Some((output, term)) = ix.single[g] {
                            if ix.direct {
                                let o = output as usize;
                                self.weigh(&mut direct[o], &self.outputs[o], term, d, cmp, x);
                            } else if collapse {
                                let (o, t) = (output as usize, term as usize);
                                if seen[o] & (1 << t) == 0 {
                                    seen[o] |= 1 << t;
                                    order[o][count[o] as usize] = term;
                                    count[o] += 1;
                                    clipped[o][t] = d;
                                } else {
                                    clipped[o][t] = norm::fmax(clipped[o][t], d);
                                }
                            } else {
                                let _ = acts.push(Activation { output, term, block: bi as u8, degree: d });
                            }
                            continue;
                        }
                        let mut degree = d;
                        for c in self.consequent(r) {
                            if !self.outputs[c.output as usize].enabled {
                                continue;
                            }
                            degree = c.hedges.apply(degree, cmp);
                            if ix.direct {
                                let o = c.output as usize;
                                self.weigh(&mut direct[o], &self.outputs[o], c.term, degree, cmp, x);
                                continue;
                            }
                            let _ = acts.push(Activation {
                                output: c.output,
                                term: c.term,
                                block: bi as u8,
                                degree,
                            });
                        }
                    }
                }
            }
        }
        for (oi, o) in self.outputs.iter().enumerate() {
            let table = samples.map(|s| &s[self.index.offsets[oi]..self.index.offsets[oi + 1]]);
            if !o.enabled {
                outputs[oi] = memory.value[oi];
                continue;
            }
            if memory.value[oi].is_finite() {
                memory.previous[oi] = memory.value[oi];
            }
            let result = match (self.index.direct, o.defuzzifier, table) {
                (true, Some(d), _) if direct[oi].count > 0 => self.weighted(o, d, direct[oi]),
                (true, _, _) => self.empty_value(o, memory.previous[oi]),
                (_, Some(d), Some(tab)) if collapse => {
                    let (terms, picked) = (&order[oi][..count[oi] as usize], &clipped[oi]);
                    let r = d.resolution().unwrap_or(1) as usize;
                    let imp = self.index.implication;
                    let item = |i: usize| (terms[i], imp, picked[terms[i] as usize]);
                    if terms.is_empty() {
                        self.empty_value(o, memory.previous[oi])
                    } else {
                        self.centroid_collapsed(oi, tab, r, terms.len(), item)
                    }
                }
                _ if !acts.iter().any(|a| a.output as usize == oi) => {
                    self.empty_value(o, memory.previous[oi])
                }
                _ => self.defuzzify(o, &acts, oi as u8, table, x, cmp),
            };
            let v = if o.lock_range { bound(result, o.min, o.max) } else { result };
            memory.value[oi] = v;
            outputs[oi] = v;
        }
        Ok(())
    }

    /// Adds an activation of `term` at `degree` to a weighted defuzzifier's sums.
    #[inline(always)]
    fn weigh(&self, w: &mut Weighted, o: &OutputVariable, term: u8, degree: f64, cmp: Cmp, x: &[f64]) {
        let t = &o.terms[term as usize];
        let z = match t.shape {
            Shape::Constant { value } => value,
            _ => t.membership(degree, cmp, self.pool(), x),
        };
        w.add(degree, z);
    }

    /// A weighted defuzzifier's value from its sums.
    #[inline(always)]
    fn weighted(&self, o: &OutputVariable, d: Defuzzifier, w: Weighted) -> f64 {
        let matlab_empty = self.profile == Profile::Matlab && w.weights == 0.0;
        match d {
            _ if matlab_empty => 0.5 * (o.min + o.max),
            Defuzzifier::WeightedSum { .. } => w.sum,
            _ => w.sum / w.weights,
        }
    }

    fn empty_value(&self, o: &OutputVariable, previous: f64) -> f64 {
        match self.profile {
            Profile::Matlab => 0.5 * (o.min + o.max),
            Profile::Fuzzylite => {
                if o.lock_previous && !previous.is_nan() {
                    previous
                } else {
                    o.default
                }
            }
        }
    }

    #[inline]
    fn antecedent_degree(
        &self,
        b: &RuleBlock,
        r: &Rule,
        deg: &[f64; MAX_INPUTS * MAX_TERMS],
        acts: &[Activation],
        cmp: Cmp,
    ) -> f64 {
        let nodes = self.antecedent(r);
        let mut stack = [0.0f64; MAX_RULE_NODES / 2 + 1];
        let mut top = 0usize;
        for n in nodes {
            match *n {
                Node::Is { variable, term, hedges } => {
                    let v = if hedges.ends_with_any() {
                        hedges.apply(f64::NAN, cmp)
                    } else {
                        // A disabled variable's proposition has degree 0, before any hedge (fuzzylite).
                        match variable {
                            Operand::Input(i) if !self.inputs[i as usize].enabled => 0.0,
                            Operand::Output(o) if !self.outputs[o as usize].enabled => 0.0,
                            Operand::Input(i) => {
                                hedges.apply(deg[i as usize * MAX_TERMS + term as usize], cmp)
                            }
                            Operand::Output(o) => {
                                hedges.apply(self.activation_degree(o, term, acts, cmp), cmp)
                            }
                        }
                    };
                    stack[top] = v;
                    top += 1;
                }
                Node::And | Node::Or => {
                    let (l, rr) = (stack[top - 2], stack[top - 1]);
                    top -= 1;
                    stack[top - 1] = if *n == Node::And {
                        b.conjunction.map_or(f64::NAN, |t| t.compute(l, rr, cmp))
                    } else {
                        b.disjunction.map_or(f64::NAN, |s| s.compute(l, rr, cmp))
                    };
                }
            }
        }
        stack[0]
    }

    /// fuzzylite's `Aggregated::activationDegree(term)`: the aggregation (or the sum, without one)
    /// of the term's activations so far.
    fn activation_degree(&self, o: u8, t: u8, acts: &[Activation], cmp: Cmp) -> f64 {
        let agg = self.outputs[o as usize].aggregation;
        let mut d = 0.0;
        for a in acts.iter().filter(|a| a.output == o && a.term == t) {
            d = match agg {
                Some(s) => s.compute(d, a.degree, cmp),
                None => d + a.degree,
            };
        }
        d
    }

    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn defuzzify(
        &self,
        o: &OutputVariable,
        acts: &[Activation],
        oi: u8,
        table: Option<&[f64]>,
        x: &[f64],
        cmp: Cmp,
    ) -> f64 {
        let Some(d) = o.defuzzifier else { return f64::NAN };
        let mine = || acts.iter().filter(move |a| a.output == oi);
        if d.resolution().is_none() {
            let mut w = Weighted::default();
            for a in mine() {
                self.weigh(&mut w, o, a.term, a.degree, cmp, x);
            }
            return self.weighted(o, d, w);
        }
        let r = d.resolution().unwrap_or(1);
        let agg = o.aggregation.unwrap_or(SNorm::Maximum);
        // With `Maximum` aggregation and a monotone implication (min, product: correctly rounded,
        // so monotone in the degree) the activations of one term collapse to their largest
        // degree with the same bits: max_j I(μ, d_j) = I(μ, max_j d_j).
        let mut collapsed: heapless::Vec<(u8, TNorm, f64), { MAX_TERMS * MAX_BLOCKS }> = heapless::Vec::new();
        let collapsible = agg == SNorm::Maximum
            && mine().all(|a| {
                matches!(
                    self.blocks[a.block as usize].implication,
                    Some(TNorm::Minimum | TNorm::AlgebraicProduct)
                )
            });
        if collapsible {
            for a in mine() {
                let imp = self.blocks[a.block as usize].implication.unwrap_or(TNorm::Minimum);
                match collapsed.iter_mut().find(|c| c.0 == a.term && c.1 == imp) {
                    Some(c) => c.2 = norm::fmax(c.2, a.degree),
                    None => {
                        let _ = collapsed.push((a.term, imp, a.degree));
                    }
                }
            }
        }
        if let (true, Some(tab), Defuzzifier::Centroid { .. }, Profile::Fuzzylite) =
            (collapsible, table, d, self.profile)
        {
            // (A term may come twice here, under two implications: the pairwise check stays.)
            let (shapes, item) = (&self.index.shapes[oi as usize], |i: usize| collapsed[i]);
            if let Some(v) =
                centroid_by_sums(tab, r as usize, o.terms.len(), collapsed.len(), item, shapes, false)
            {
                return v;
            }
            return centroid_max_collapsed(tab, r as usize, &collapsed, &self.index.samples[oi as usize]);
        }
        let mu = |k: u32, xk: f64| -> f64 {
            let term_mu = |t: u8| -> f64 {
                match table {
                    Some(tab) => tab[(t as usize + 1) * r as usize + k as usize],
                    None => o.terms[t as usize].membership(xk, cmp, self.pool(), x),
                }
            };
            let mut m = 0.0;
            if collapsible {
                for &(t, imp, dg) in &collapsed {
                    m = agg.compute(m, imp.compute(term_mu(t), dg, cmp), cmp);
                }
            } else {
                for a in mine() {
                    let imp = self.blocks[a.block as usize].implication.unwrap_or(TNorm::Minimum);
                    m = agg.compute(m, imp.compute(term_mu(a.term), a.degree, cmp), cmp);
                }
            }
            m
        };
        match self.profile {
            Profile::Fuzzylite => self.defuzzify_fuzzylite(d, o, r, mu),
            Profile::Matlab => self.defuzzify_matlab(d, o, r, mu),
        }
    }

    fn defuzzify_fuzzylite(
        &self,
        d: Defuzzifier,
        o: &OutputVariable,
        r: u32,
        mu: impl Fn(u32, f64) -> f64,
    ) -> f64 {
        let (min, max) = (o.min, o.max);
        let dx = (max - min) / r as f64;
        match d {
            Defuzzifier::Centroid { .. } => centroid_pairwise(r as usize, min, max, &mut |k0, buf| {
                for (j, y) in buf.iter_mut().enumerate() {
                    let k = (k0 + j) as u32;
                    *y = mu(k, min + (k as f64 + 0.5) * dx);
                }
            }),
            Defuzzifier::Bisector { .. } => {
                // fuzzylite 7: the running area (rectangle rule) closest to half the total; the mean
                // of the midpoints where that happens.
                let mut total = 0.0;
                for k in 0..r {
                    total += mu(k, min + (k as f64 + 0.5) * dx);
                }
                let (mut run, mut best, mut sum, mut n) = (0.0, f64::INFINITY, 0.0, 0u32);
                for k in 0..r {
                    let xk = min + (k as f64 + 0.5) * dx;
                    run += mu(k, xk);
                    let d = (run / total - 0.5).abs();
                    if d < best {
                        (best, sum, n) = (d, xk, 1);
                    } else if d == best {
                        sum += xk;
                        n += 1;
                    }
                }
                if n == 0 {
                    f64::NAN
                } else {
                    sum / n as f64
                }
            }
            _ => {
                // fuzzylite 7: over the midpoints of largest membership (which must be > 0): their
                // mean, smallest or largest.
                let mut ymax = f64::NEG_INFINITY;
                for k in 0..r {
                    let y = mu(k, min + (k as f64 + 0.5) * dx);
                    if y > ymax {
                        ymax = y;
                    }
                }
                if ymax.is_nan() || ymax <= 0.0 {
                    return f64::NAN;
                }
                let (mut sum, mut n, mut lo, mut hi) = (0.0, 0u32, f64::NAN, f64::NAN);
                for k in 0..r {
                    let xk = min + (k as f64 + 0.5) * dx;
                    if mu(k, xk) == ymax {
                        sum += xk;
                        n += 1;
                        if lo.is_nan() {
                            lo = xk;
                        }
                        hi = xk;
                    }
                }
                match d {
                    Defuzzifier::MeanOfMaximum { .. } => sum / n as f64,
                    Defuzzifier::SmallestOfMaximum { .. } => lo,
                    _ => hi,
                }
            }
        }
    }

    fn defuzzify_matlab(
        &self,
        d: Defuzzifier,
        o: &OutputVariable,
        r: u32,
        mu: impl Fn(u32, f64) -> f64,
    ) -> f64 {
        let mid = 0.5 * (o.min + o.max);
        let xs = |k: u32| self.sample_x(o, r, k);
        let (mut area, mut xc, mut ymax) = (0.0, 0.0, 0.0f64);
        for k in 0..r {
            let y = mu(k, xs(k));
            area += y;
            xc += y * xs(k);
            ymax = ymax.max(y);
        }
        if area == 0.0 {
            return mid;
        }
        match d {
            Defuzzifier::Centroid { .. } => xc / area,
            Defuzzifier::Bisector { .. } => {
                let mut run = 0.0;
                for k in 0..r {
                    run += mu(k, xs(k));
                    if run >= area / 2.0 {
                        return xs(k);
                    }
                }
                o.max
            }
            _ => {
                let (mut n, mut sum, mut best_small, mut best_large) = (0u32, 0.0, f64::NAN, f64::NAN);
                for k in 0..r {
                    let xk = xs(k);
                    if mu(k, xk) == ymax {
                        n += 1;
                        sum += xk;
                        if best_small.is_nan() || xk.abs() < best_small.abs() {
                            best_small = xk;
                        }
                        if best_large.is_nan() || xk.abs() > best_large.abs() {
                            best_large = xk;
                        }
                    }
                }
                match d {
                    Defuzzifier::MeanOfMaximum { .. } => sum / n as f64,
                    Defuzzifier::SmallestOfMaximum { .. } => best_small,
                    _ => best_large,
                }
            }
        }
    }
}

/// Running sums over an output's samples, kept after its rows in the sample table (layout:
/// `X`, then per term `P`, `PX`, `S`, `SX`, each of `r + 1` values): `X[i] = Σ_{k<i} x_k`; over
/// the term's nonzero samples `lo..hi` ([`Unimodal`]), `P[i]` and `PX[i]` sum `μ_k` and
/// `μ_k·x_k` from `lo` up to `i` (left to right), `S[i]` and `SX[i]` from `i` up to `hi` (right
/// to left).
///
/// With them the centroid of terms clipped at degree `d` needs no pass over the samples: the
/// samples below `d` on either side of the peak are one running sum each, the plateau at `d`
/// between them is `d` times a sum of `x` ([`centroid_by_sums`]). The sums are added in another
/// order than numpy's (so pyfuzzylite's result and this one differ by rounding: a few 1e-15 of
/// the result at 4097 samples), and each side's running sum is over that side's samples only,
/// so a small clip loses no accuracy to a large sum.
struct Sums;

impl Sums {
    fn len(r: usize, terms: usize) -> usize {
        (r + 1) * (1 + 4 * terms)
    }

    /// Fills `sums` from `rows` (the output's `x` row then one row per term, `r` samples each),
    /// over each term's nonzero samples as validation recorded them in `shapes`.
    fn fill(rows: &[f64], sums: &mut [f64], r: usize, shapes: &[Unimodal]) {
        let n = r + 1;
        let xs = &rows[..r];
        let mut acc = 0.0;
        sums[0] = 0.0;
        for k in 0..r {
            acc += xs[k];
            sums[k + 1] = acc;
        }
        for (t, u) in shapes.iter().enumerate() {
            let mu = &rows[(t + 1) * r..(t + 2) * r];
            let on = u.lo as usize..u.hi as usize;
            let base = n * (1 + 4 * t);
            let (p, rest) = sums[base..base + 4 * n].split_at_mut(n);
            let (px, rest) = rest.split_at_mut(n);
            let (sm, sx) = rest.split_at_mut(n);
            let (mut a, mut ax) = (0.0, 0.0);
            for k in 0..n {
                p[k] = a;
                px[k] = ax;
                if on.contains(&k) {
                    a += mu[k];
                    ax += mu[k] * xs[k];
                }
            }
            let (mut b, mut bx) = (0.0, 0.0);
            for k in (0..n).rev() {
                if on.contains(&k) {
                    b += mu[k];
                    bx += mu[k] * xs[k];
                }
                sm[k] = b;
                sx[k] = bx;
            }
        }
    }
}

/// Term `t`'s additions to a fuzzylite `Centroid`'s area and moment ([`Sums`]) at each row's
/// degree `d`, as [`centroid_by_sums`] makes them (the same operations), and whether a row
/// missed: `d` not finite and > 0, or a crossing not next to where a straight side puts it
/// (that row then goes through [`centroid_by_sums`]). `product`: the implication is
/// `AlgebraicProduct`, else `Minimum`. A term of no nonzero sample adds 0 (the sums start at
/// +0 and are never −0, so adding +0 leaves their bits).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn term_sums(
    tab: &[f64],
    r: usize,
    terms: usize,
    t: usize,
    u: &Unimodal,
    product: bool,
    d: &[f64; BLOCK],
    area: &mut [f64; BLOCK],
    moment: &mut [f64; BLOCK],
    miss: &mut [bool; BLOCK],
) {
    let (n, at) = (r + 1, r * (terms + 1));
    let (peak, lo, hi) = (u.peak as usize, u.lo as usize, u.hi as usize);
    for row in 0..BLOCK {
        miss[row] = !((d[row] > 0.0) & d[row].is_finite());
    }
    if lo >= hi {
        (*area, *moment) = ([0.0; BLOCK], [0.0; BLOCK]);
        return;
    }
    let p = at + n * (1 + 4 * t);
    let x = &tab[at..at + n];
    let (sp, spx, ss, ssx) =
        (&tab[p..p + n], &tab[p + n..p + 2 * n], &tab[p + 2 * n..p + 3 * n], &tab[p + 3 * n..p + 4 * n]);
    let mu = &tab[(t + 1) * r..(t + 2) * r];
    let (mu_lo, mu_peak, mu_last) = (mu[lo], mu[peak], mu[hi - 1]);
    for row in 0..BLOCK {
        let d = d[row];
        if product {
            (area[row], moment[row]) = (d * sp[hi], d * spx[hi]);
        } else if mu_peak < d {
            (area[row], moment[row]) = (sp[hi], spx[hi]);
        } else {
            // The first sample at or above `d` from `lo` (`mu[peak] ≥ d`, so `g < peak` when
            // `mu[g] < d`) and the first below it from `peak` (or `hi`).
            let g = (lo + ((d - mu_lo) * u.rise) as u32 as usize).min(peak);
            // (Selected without a branch: which side of `g` the crossing lies on is random where
            // the degrees are, e.g. a Gaussian's tail below `mu[lo]` puts it at `lo`.)
            let below = mu[g] < d;
            let (next, prev) = (mu[(g + 1).min(peak)], mu[g.saturating_sub(1).max(lo)]);
            let a = g + below as usize;
            let ok_a = (below & (next >= d)) | (!below & ((g == lo) | (prev < d)));
            let h = (hi - 1).saturating_sub(((d - mu_last) * u.fall) as u32 as usize).clamp(peak, hi - 1);
            let above = mu[h] >= d;
            let (next, prev) = (mu[(h + 1).min(hi - 1)], mu[h.saturating_sub(1).max(peak)]);
            let b = h + above as usize;
            let ok_b = (above & ((h + 1 == hi) | (next < d))) | (!above & (prev >= d));
            area[row] = sp[a] + d * (b - a) as f64 + ss[b];
            moment[row] = spx[a] + d * (x[b] - x[a]) + ssx[b];
            miss[row] |= !(ok_a & ok_b);
        }
    }
}

/// `v[row] = f(a[row], c[row])` over a block's rows.
#[inline(always)]
fn rowwise((a, c): (&[f64; BLOCK], &[f64; BLOCK]), v: &mut [f64; BLOCK], f: impl Fn(f64, f64) -> f64) {
    for row in 0..BLOCK {
        v[row] = f(a[row], c[row]);
    }
}

/// The fuzzylite `Centroid` of `Maximum`-aggregated, collapsed activations `item(0..len)`
/// (term, implication, degree) from the running sums ([`Sums`]), when it can be had from them:
/// every activated term `ok` ([`Unimodal`]), degrees finite and > 0, and no two terms nonzero at
/// one sample (so that the aggregate is one clipped term at a time; `disjoint`: true of every
/// two terms of the output, not checked again). `None` otherwise, for
/// [`centroid_max_collapsed`].
#[inline(always)]
fn centroid_by_sums(
    tab: &[f64],
    r: usize,
    terms: usize,
    len: usize,
    item: impl Fn(usize) -> (u8, TNorm, f64),
    shapes: &[Unimodal; MAX_TERMS],
    disjoint: bool,
) -> Option<f64> {
    let n = r + 1;
    let at = r * (terms + 1);
    if tab.len() != at + Sums::len(r, terms) {
        return None;
    }
    let (mut area, mut xc) = (0.0, 0.0);
    for i in 0..len {
        let (t, imp, d) = item(i);
        let (t, u) = (t as usize, shapes[t as usize]);
        if !(u.ok & (d > 0.0) & d.is_finite()) {
            return None;
        }
        if !disjoint
            && (0..i).any(|j| {
                let w = shapes[item(j).0 as usize];
                w.lo < u.hi && u.lo < w.hi
            })
        {
            return None;
        }
        let (peak, lo, hi) = (u.peak as usize, u.lo as usize, u.hi as usize);
        if lo >= hi {
            continue;
        }
        // Term t's sums `P`, `PX`, `S`, `SX` start at `p`, `p + n`, …; `X` at `at`.
        let p = at + n * (1 + 4 * t);
        let mu = &tab[(t + 1) * r..(t + 2) * r];
        if imp != TNorm::Minimum {
            // `μ·d` at every sample.
            area += d * tab[p + hi];
            xc += d * tab[p + n + hi];
        } else if mu[peak] < d {
            // Nowhere clipped.
            area += tab[p + hi];
            xc += tab[p + n + hi];
        } else {
            // Clipped on `a..b`: the first sample at or above `d` before the peak, the first
            // below it after (each found next to where a straight side would cross `d`).
            // (Through `u32`: a resolution is at most `MAX_RESOLUTION`, and the cast is cheaper.)
            let rise = lo + ((d - mu[lo]) * u.rise) as u32 as usize;
            let a = crossing(mu, lo, peak + 1, rise, |v| v < d);
            let fall = (hi - 1).saturating_sub(((d - mu[hi - 1]) * u.fall) as u32 as usize);
            let b = crossing(mu, peak, hi, fall, |v| v >= d);
            area += tab[p + a] + d * (b - a) as f64 + tab[p + 2 * n + b];
            xc += tab[p + n + a] + d * (tab[at + b] - tab[at + a]) + tab[p + 3 * n + b];
        }
    }
    Some(xc / area)
}

/// `lo` + the number of leading samples of `mu[lo..end]` that `holds` (it holds on a prefix):
/// what `partition_point` gives, looked for first next to `guess` (clamped into `lo..=end`;
/// on a straight side the answer is `guess` or the sample after it), then by halving on the
/// side where it lies.
#[inline(always)]
fn crossing(mu: &[f64], lo: usize, end: usize, guess: usize, holds: impl Fn(f64) -> bool) -> usize {
    let g = guess.max(lo).min(end);
    if g < end && holds(mu[g]) {
        if g + 1 == end || !holds(mu[g + 1]) {
            g + 1
        } else {
            g + 2 + mu[g + 2..end].partition_point(|&v| holds(v))
        }
    } else if g == lo || holds(mu[g - 1]) {
        g
    } else {
        lo + mu[lo..g - 1].partition_point(|&v| holds(v))
    }
}

/// One collapsed activation of [`centroid_max_collapsed`]: its term's row in the sample table,
/// the samples `lo..hi` where the term can be nonzero, its implication (`Minimum` or
/// `AlgebraicProduct`) and its degree (never NaN).
#[derive(Clone, Copy)]
struct Clip {
    row: usize,
    lo: usize,
    hi: usize,
    product: bool,
    degree: f64,
}

impl Clip {
    /// `m ← max(m, I(μ, d))` at one sample, `fmin`/`fmax` spelled out with fuzzylite's NaN rule:
    /// `fmin(μ, d)` is `μ < d ? μ : d` (a NaN μ gives d), and the running max is never NaN.
    #[inline(always)]
    fn fold(&self, m: f64, mu: f64) -> f64 {
        let d = self.degree;
        if self.product {
            let i = mu * d;
            if (m > i) | i.is_nan() {
                m
            } else {
                i
            }
        } else {
            let i = if mu < d { mu } else { d };
            if m > i {
                m
            } else {
                i
            }
        }
    }
}

/// `m ← fold(m, μ)` ([`Clip::fold`]) lane by lane over 8 samples, the implication chosen once.
#[inline(always)]
fn fold8(c: &Clip, m: &mut [f64; 8], mu: &[f64; 8]) {
    for j in 0..8 {
        m[j] = c.fold(m[j], mu[j]);
    }
}

/// `s[at..at + 8]` (zeros where it would run past the end, which the callers never reach).
#[inline(always)]
fn eight(s: &[f64], at: usize) -> [f64; 8] {
    s.get(at..at + 8).and_then(|v| <[f64; 8]>::try_from(v).ok()).unwrap_or([0.0; 8])
}

/// The aggregate of `clips` at samples `k..k + 8`, each clip that meets them folded in.
#[inline(always)]
fn aggregate8(tab: &[f64], clips: &[Clip], k: usize) -> [f64; 8] {
    let mut m = [0.0f64; 8];
    for c in clips {
        if k + 8 > c.lo && k < c.hi {
            fold8(c, &mut m, &eight(tab, c.row + k));
        }
    }
    m
}

/// The aggregate of `clips` at sample `k`.
#[inline(always)]
fn aggregate1(tab: &[f64], clips: &[Clip], k: usize) -> f64 {
    let mut m = 0.0f64;
    for c in clips {
        if (c.lo..c.hi).contains(&k) {
            m = c.fold(m, tab[c.row + k]);
        }
    }
    m
}

/// The fuzzylite `Centroid` of `Maximum`-aggregated, collapsed activations over sampled terms,
/// in numpy's pairwise order ([`pairwise_walk`], [`block_sums`]). The aggregate is folded and
/// summed 8 samples at a time in registers, each activation over the runs of 8 samples that
/// meet its term's nonzero samples: elsewhere in such a run its samples are `±0`, and
/// `max(m, I(±0, d))` changes at most the sign of a zero `m`, which adds the same to the sums
/// (pyfuzzylite, too, folds every activation over every sample). The fold has the bits of the
/// one-sample-at-a-time fold.
#[inline(always)]
fn centroid_max_collapsed(
    tab: &[f64],
    r: usize,
    collapsed: &[(u8, TNorm, f64)],
    nonzero: &[(u32, u32)],
) -> f64 {
    let xs = &tab[..r];
    let mut clips: heapless::Vec<Clip, { MAX_TERMS * MAX_BLOCKS }> = heapless::Vec::new();
    for &(t, imp, degree) in collapsed {
        let (lo, hi) = nonzero[t as usize];
        if lo < hi {
            let (row, product) = ((t as usize + 1) * r, imp != TNorm::Minimum);
            let _ = clips.push(Clip { row, lo: lo as usize, hi: hi as usize, product, degree });
        }
    }
    let clips = &clips[..];
    let (xc, area) = pairwise_walk(
        r,
        #[inline(always)]
        |k0, n| {
            let x = &xs[k0..k0 + n];
            let (mut sxy, mut sy, mut rest) = (0.0, 0.0, 0);
            if n >= 8 {
                // numpy's 8 running sums, started by the first 8 samples (k0 is a multiple of 8).
                let whole = n - n % 8;
                let y = aggregate8(tab, clips, k0);
                let x8 = eight(x, 0);
                let (mut rxy, mut ry) = ([0.0f64; 8], y);
                for j in 0..8 {
                    rxy[j] = y[j] * x8[j];
                }
                for c in (8..whole).step_by(8) {
                    let y = aggregate8(tab, clips, k0 + c);
                    let x8 = eight(x, c);
                    for j in 0..8 {
                        rxy[j] += y[j] * x8[j];
                        ry[j] += y[j];
                    }
                }
                ((sxy, sy), rest) = (joined(rxy, ry), whole);
            }
            for (j, &xk) in x.iter().enumerate().skip(rest) {
                let v = aggregate1(tab, clips, k0 + j);
                sxy += v * xk;
                sy += v;
            }
            (sxy, sy)
        },
    );
    xc / area
}

/// numpy's joins of the running sums of `y·x` and `y`.
/// The sums pass through [`black_box`](core::hint::black_box) first: without it the compiler
/// lays the 8 lanes out for the join's tree and shuffles them through every step of the loop
/// (measured: twice the instructions), instead of keeping them in two (AVX2) or four (SSE2)
/// vector registers.
#[inline(always)]
fn joined(rxy: [f64; 8], ry: [f64; 8]) -> (f64, f64) {
    let (rxy, ry) = core::hint::black_box((rxy, ry));
    (join8(rxy), join8(ry))
}

/// numpy's join of its 8 running sums.
#[inline(always)]
fn join8(r: [f64; 8]) -> f64 {
    ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]))
}

/// Longest run of samples summed in one block (numpy's `PW_BLOCKSIZE`).
const PAIRWISE_BLOCK: usize = 128;

/// fuzzylite's `Centroid`, `Σ y·x / Σ y` over the midpoints `x_k = min + (k + ½)·dx` of `r`
/// samples, with both sums in numpy's pairwise order — the order of pyfuzzylite's
/// `(x * y).sum(axis=1) / y.sum(axis=1)`, so the two agree to the last bit on the same samples
/// (C++ fuzzylite adds left to right; the orders differ by rounding only, and the pairwise one is
/// the more accurate). `fill(k0, buf)` writes the memberships of samples `k0..k0 + buf.len()`
/// into `buf`.
fn centroid_pairwise(r: usize, min: f64, max: f64, fill: &mut impl FnMut(usize, &mut [f64])) -> f64 {
    let dx = (max - min) / r as f64;
    let mut y = [0.0f64; PAIRWISE_BLOCK];
    let mut x = [0.0f64; PAIRWISE_BLOCK];
    let (xc, area) = pairwise_walk(
        r,
        #[inline(always)]
        |k0, n| {
            let (y, x) = (&mut y[..n], &mut x[..n]);
            fill(k0, y);
            for (j, v) in x.iter_mut().enumerate() {
                *v = min + ((k0 + j) as f64 + 0.5) * dx;
            }
            block_sums(x, y)
        },
    );
    xc / area
}

/// numpy's `pairwise_sum` over samples `0..r`, of the pairs of sums `leaf(k0, n)` gives for
/// blocks of at most [`PAIRWISE_BLOCK`] samples: a range longer than a block splits at half its
/// length rounded down to a multiple of 8, and the halves add. numpy's recursion is walked with
/// explicit stacks, so the whole sum inlines into its caller.
#[inline(always)]
fn pairwise_walk(r: usize, mut leaf: impl FnMut(usize, usize) -> (f64, f64)) -> (f64, f64) {
    // At most 2 pending ranges and one result per level: 13 levels for r = 10⁶.
    const DEPTH: usize = 32;
    const JOIN: u32 = u32::MAX;
    let (mut todo, mut nt) = ([(0u32, 0u32); DEPTH], 1usize);
    let (mut done, mut nd) = ([(0.0f64, 0.0f64); DEPTH / 2], 0usize);
    todo[0] = (0, r as u32);
    while nt > 0 {
        nt -= 1;
        let (k0, n) = todo[nt];
        if n == JOIN {
            nd -= 1;
            let (c, d) = done[nd];
            let (a, b) = done[nd - 1];
            done[nd - 1] = (a + c, b + d);
        } else if n as usize > PAIRWISE_BLOCK {
            let half = n / 2 - (n / 2) % 8;
            // Popped in reverse: the left half, the right half, then their join.
            todo[nt] = (0, JOIN);
            todo[nt + 1] = (k0 + half, n - half);
            todo[nt + 2] = (k0, half);
            nt += 3;
        } else {
            done[nd] = leaf(k0 as usize, n as usize);
            nd += 1;
        }
    }
    done[0]
}

/// numpy's `pairwise_sum` of at most a block, for `y·x` and `y` at once: below 8 values left to
/// right from 0; otherwise 8 running sums over the multiples of 8 (started by the first 8, as
/// numpy loads them), joined as `((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))`, then the
/// rest left to right.
#[inline(always)]
fn block_sums(x: &[f64], y: &[f64]) -> (f64, f64) {
    let n = y.len().min(x.len());
    if n < 8 {
        let (mut sxy, mut sy) = (0.0, 0.0);
        for (&v, &xk) in y.iter().zip(x) {
            sxy += v * xk;
            sy += v;
        }
        return (sxy, sy);
    }
    let whole = n - n % 8;
    let (mut rxy, mut ry) = ([0.0f64; 8], [0.0f64; 8]);
    for j in 0..8 {
        (rxy[j], ry[j]) = (y[j] * x[j], y[j]);
    }
    for (yc, xc) in y[8..whole].chunks_exact(8).zip(x[8..whole].chunks_exact(8)) {
        for j in 0..8 {
            rxy[j] += yc[j] * xc[j];
            ry[j] += yc[j];
        }
    }
    let (mut sxy, mut sy) = joined(rxy, ry);
    for (&v, &xk) in y[whole..n].iter().zip(&x[whole..n]) {
        sxy += v * xk;
        sy += v;
    }
    (sxy, sy)
}

/// fuzzylite's `Op::bound`: NaN stays NaN.
#[inline(always)]
fn bound(x: f64, min: f64, max: f64) -> f64 {
    if x > max {
        max
    } else if x < min {
        min
    } else {
        x
    }
}

fn check_range(field: &'static str, min: f64, max: f64) -> Result<(), Error> {
    if !min.is_finite() {
        return Err(Error::invalid(field, min, "range ends must be finite"));
    }
    if !max.is_finite() {
        return Err(Error::invalid(field, max, "range ends must be finite"));
    }
    if max < min {
        return Err(Error::invalid(field, max, "range is inverted: max must be >= min"));
    }
    Ok(())
}
