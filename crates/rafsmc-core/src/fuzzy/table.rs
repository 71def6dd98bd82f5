//! [`TableSystem`]: a complete rule table on two uniform partitions with center-average
//! defuzzification — the paper's three systems, evaluated on the ≤ 2×2 rules that can fire.
//!
//! It is what a [`FuzzySystem`](crate::fuzzy::FuzzySystem) of that shape evaluates on its fast
//! path (the same code), stored without the rule list a general system carries (2 KiB inline), so
//! a law that holds two of them stays small on a microcontroller.
use crate::fuzzy::engine::TNorm;
use crate::fuzzy::rules::RuleTable;
use crate::fuzzy::variable::Variable;
use crate::scalar::Real;
use crate::Error;

/// The firing rules at one input: the cell `(i, j)` of the grid and the strengths of its rules
/// `(i, j)`, `(i + 1, j)`, `(i, j + 1)`, `(i + 1, j + 1)`.
#[derive(Debug, Clone, Copy)]
struct Cell<T> {
    i: usize,
    j: usize,
    w: [T; 4],
}

/// A two-input table system on uniform partitions: `y = Σ w c / Σ w` over its rules, `c` the
/// centre of each rule's output term.
///
/// ```
/// use rafsmc_core::fuzzy::table::PaperTable;
/// let k = PaperTable::gain_tuner(5000.0, 15000.0)?;
/// assert_eq!(k.evaluate(0.0, 0.0), 5000.0); // kmin at zero error [1/s]
/// assert_eq!(k.evaluate(1.0, 1.0), 15000.0); // kmax far away
/// # Ok::<(), rafsmc_core::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct TableSystem<const N1: usize, const N2: usize, T: Real = f64> {
    input1: Variable<N1, T>,
    input2: Variable<N2, T>,
    tnorm: TNorm,
    default: T,
    /// Each rule's output centre, `centres[input2][input1]`.
    centres: [[T; N1]; N2],
}

/// The paper's shape: 7 × 7 rules.
pub type PaperTable<T = f64> = TableSystem<7, 7, T>;

impl<const N1: usize, const N2: usize, T: Real> TableSystem<N1, N2, T> {
    /// The system with rule `(i, j) → table.rows[j][i]`, each rule concluding the output term of
    /// that index (whose singleton is `output_centres[index]`), in scalar `T` (every value rounded
    /// from f64 once). Both inputs must be uniform partitions ([`Variable::uniform`]); errors name
    /// the field.
    #[inline(always)]
    pub fn new<const NO: usize>(
        input1: Variable<N1>,
        input2: Variable<N2>,
        output_centres: &[f64; NO],
        table: &RuleTable<N1, N2>,
        tnorm: TNorm,
        default: f64,
    ) -> Result<Self, Error> {
        if !(input1.is_uniform() && input2.is_uniform()) {
            return Err(Error::invalid("fuzzy.input", 0.0, "a table system needs uniform input partitions"));
        }
        table.validate(NO)?;
        crate::error::check::finite("fuzzy.default", default)?;
        Ok(TableSystem {
            input1: input1.cast(),
            input2: input2.cast(),
            tnorm,
            default: T::c(default),
            centres: table.rows.map(|row| row.map(|o| T::c(output_centres[o as usize]))),
        })
    }

    /// This system in scalar `U`, every parameter rounded from its f64 value.
    #[inline(always)]
    pub fn cast<U: Real>(&self) -> TableSystem<N1, N2, U> {
        let c = |x: T| U::c(x.to_f64());
        TableSystem {
            input1: self.input1.cast(),
            input2: self.input2.cast(),
            tnorm: self.tnorm,
            default: c(self.default),
            centres: self.centres.map(|row| row.map(c)),
        }
    }

    /// First input.
    pub fn input1(&self) -> &Variable<N1, T> {
        &self.input1
    }
    /// Second input.
    pub fn input2(&self) -> &Variable<N2, T> {
        &self.input2
    }
    /// The AND operator.
    pub fn tnorm(&self) -> TNorm {
        self.tnorm
    }
    /// Output when no rule fires or an input is NaN.
    pub fn default_value(&self) -> T {
        self.default
    }
    /// Each rule's output centre, `[input2][input1]`.
    pub fn centres(&self) -> &[[T; N1]; N2] {
        &self.centres
    }

    /// The crisp output at `(x1, x2)`; the default for a NaN input.
    #[inline]
    pub fn evaluate(&self, x1: T, x2: T) -> T {
        if x1.is_nan() || x2.is_nan() {
            return self.default;
        }
        self.evaluate_finite(x1, x2)
    }

    /// [`evaluate`](Self::evaluate) for inputs already screened for NaN.
    #[inline]
    pub(crate) fn evaluate_finite(&self, x1: T, x2: T) -> T {
        let (num, den) = self.sums(&self.cell(x1, x2));
        if den > T::zero() {
            num / den
        } else {
            self.default
        }
    }

    /// The cell of the ≤ 2×2 rules that can fire at `(x1, x2)` and their strengths.
    #[inline(always)]
    fn cell(&self, x1: T, x2: T) -> Cell<T> {
        let (i, a0, a1) = self.input1.active_pair(x1);
        let (j, b0, b1) = self.input2.active_pair(x2);
        let tn = self.tnorm;
        Cell { i, j, w: [tn.apply(a0, b0), tn.apply(a1, b0), tn.apply(a0, b1), tn.apply(a1, b1)] }
    }

    /// `(Σ w·centre, Σ w)` over the rules of `cell`, summed in the order of the full evaluation
    /// of [`FuzzySystem`](crate::fuzzy::FuzzySystem) (the skipped rules add exact zeros there).
    #[inline(always)]
    fn sums(&self, cell: &Cell<T>) -> (T, T) {
        let Cell { i, j, w: [w00, w10, w01, w11] } = *cell;
        let t = &self.centres;
        let (r0, r1) = (&t[j][i..i + 2], &t[j + 1][i..i + 2]);
        let mut num = T::zero();
        num += w00 * r0[0];
        num += w10 * r0[1];
        num += w01 * r1[0];
        num += w11 * r1[1];
        let mut den = T::zero();
        den += w00;
        den += w10;
        den += w01;
        den += w11;
        (num, den)
    }

    /// True when `self` and `other` fire their rules identically at every input (equal input
    /// variables and t-norm: the paper's K and Λ supervisors, which read the same `(e_i, ė_i)`).
    pub fn shares_firing_with(&self, other: &Self) -> bool {
        self.input1 == other.input1 && self.input2 == other.input2 && self.tnorm == other.tnorm
    }

    /// `(self.evaluate(x1, x2), other.evaluate(x1, x2))`, bit for bit, locating the firing rules
    /// once when `shared` (= [`shares_firing_with`](Self::shares_firing_with), established by the
    /// caller once: the comparison costs more than an evaluation).
    #[inline]
    pub fn evaluate_pair_with(&self, other: &Self, shared: bool, x1: T, x2: T) -> (T, T) {
        if shared && !(x1.is_nan() || x2.is_nan()) {
            let cell = self.cell(x1, x2);
            let (num_a, den) = self.sums(&cell);
            let (num_b, _) = other.sums(&cell);
            // One den for both (same firing): the two divisions pair up.
            return if den > T::zero() { (num_a / den, num_b / den) } else { (self.default, other.default) };
        }
        (self.evaluate(x1, x2), other.evaluate(x1, x2))
    }
}
