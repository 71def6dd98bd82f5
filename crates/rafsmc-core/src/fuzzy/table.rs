//! [`TableSystem`]: a complete rule table on two uniform partitions with center-average
//! defuzzification — the paper's three systems, evaluated on the ≤ 2×2 rules that can fire.
//!
//! It is what a [`FuzzySystem`](crate::fuzzy::FuzzySystem) of that shape evaluates on its fast
//! path (the same code), stored without the rule list a general system carries (2 KiB inline), so
//! a law that holds two of them stays small on a microcontroller.
use crate::fuzzy::engine::TNorm;
use crate::fuzzy::rules::RuleTable;
use crate::fuzzy::variable::Variable;
use crate::lane::{Lanes, Mask};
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

/// The firing rules in each lane: its cell `(i_l, j_l)`, the strengths as in [`Cell`], and
/// whether both inputs are numbers (a NaN input gives the default).
#[derive(Debug, Clone, Copy)]
struct CellLanes<const L: usize> {
    i: [usize; L],
    j: [usize; L],
    w: [Lanes<L>; 4],
    numbers: Mask<L>,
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
    #[inline(always)]
    pub fn evaluate(&self, x1: T, x2: T) -> T {
        if x1.is_nan() || x2.is_nan() {
            return self.default;
        }
        self.evaluate_finite(x1, x2)
    }

    /// [`evaluate`](Self::evaluate) for inputs already screened for NaN.
    #[inline(always)]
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
    #[inline(always)]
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

/// `L` table systems of one shape side by side, one per lane (the lane loop's supervisors and
/// fuzzy parts), stored across the lanes: each centre of each lane's partitions and each rule's
/// output centre as [`Lanes`]. [`evaluate`](Self::evaluate) locates every lane's cell, divides,
/// combines and sums for all lanes at once — the scalar operations in the scalar order — so lane
/// `l` gets the bits of `tabs[l].evaluate(x1_l, x2_l)`.
#[derive(Debug, Clone)]
pub(crate) struct TableLanes<const N1: usize, const N2: usize, const L: usize> {
    c1: [Lanes<L>; N1],
    c2: [Lanes<L>; N2],
    /// `centres[input2][input1]`, across the lanes.
    centres: [[Lanes<L>; N1]; N2],
    product: Mask<L>,
    default: Lanes<L>,
}

/// Where `x` falls on a partition whose centres `c` ascend, in each lane: the cell `i` and the
/// degrees' numerators and denominator, whose quotients are [`Variable::active_pair`]'s degrees.
#[inline(always)]
fn split_lanes<const N: usize, const L: usize>(
    c: &[Lanes<L>; N],
    x: Lanes<L>,
) -> ([usize; L], [Lanes<L>; 3]) {
    let below = x.le(c[0]);
    let above = c[N - 1].le(x);
    // The cell: the count of inner centres ≤ x; `lo` the last of them (else c[0]), `hi` the
    // first above x (else c[N−1]).
    let (mut i, mut lo, mut hi) = ([0usize; L], c[0], c[N - 1]);
    for k in 1..N - 1 {
        let m = c[k].le(x);
        for (il, ml) in i.iter_mut().zip(m.0) {
            *il += (ml & 1) as usize;
        }
        lo = Lanes::select(m, c[k], lo);
    }
    for k in (1..N - 1).rev() {
        hi = Lanes::select(x.lt(c[k]), c[k], hi);
    }
    let (one, zero) = (Lanes::splat(1.0), Lanes::splat(0.0));
    let n0 = Lanes::select(below, one, Lanes::select(above, zero, hi - x));
    let n1 = Lanes::select(below, zero, Lanes::select(above, one, x - lo));
    let d = Lanes::select(below.or(above), one, hi - lo);
    (i.map(|v| v.min(N - 2)), [n0, n1, d])
}

impl<const N1: usize, const N2: usize, const L: usize> TableLanes<N1, N2, L> {
    /// Lane `l` holds `tabs[l]`.
    pub(crate) fn new(tabs: &[&TableSystem<N1, N2, f64>; L]) -> Self {
        let across =
            |f: &dyn Fn(&TableSystem<N1, N2, f64>) -> f64| Lanes(core::array::from_fn(|l| f(tabs[l])));
        TableLanes {
            c1: core::array::from_fn(|k| across(&|t| t.input1.centres()[k])),
            c2: core::array::from_fn(|k| across(&|t| t.input2.centres()[k])),
            centres: core::array::from_fn(|b| core::array::from_fn(|a| across(&|t| t.centres[b][a]))),
            product: Mask::from_bools(&tabs.map(|t| t.tnorm == TNorm::Product)),
            default: across(&|t| t.default),
        }
    }

    /// `tabs[l].evaluate(x1_l, x2_l)` in lane `l`.
    #[inline(always)]
    pub(crate) fn evaluate(&self, x1: Lanes<L>, x2: Lanes<L>) -> Lanes<L> {
        let cell = self.cell(x1, x2);
        let (num, den) = self.sums(&cell);
        self.quotient(&cell, num, den)
    }

    /// `(self, other)` evaluated in each lane, where each lane's pair of systems
    /// [`shares_firing_with`](TableSystem::shares_firing_with) (the caller's check): the cells
    /// are found once.
    #[inline(always)]
    pub(crate) fn evaluate_pair(&self, other: &Self, x1: Lanes<L>, x2: Lanes<L>) -> (Lanes<L>, Lanes<L>) {
        let cell = self.cell(x1, x2);
        let (num_a, den) = self.sums(&cell);
        let (num_b, _) = other.sums(&cell);
        (self.quotient(&cell, num_a, den), other.quotient(&cell, num_b, den))
    }

    /// [`TableSystem::cell`] in every lane; a lane with a NaN input gets strengths nothing reads.
    #[inline(always)]
    fn cell(&self, x1: Lanes<L>, x2: Lanes<L>) -> CellLanes<L> {
        let (i, [a0, a1, ad]) = split_lanes(&self.c1, x1);
        let (j, [b0, b1, bd]) = split_lanes(&self.c2, x2);
        let (a0, a1, b0, b1) = (a0 / ad, a1 / ad, b0 / bd, b1 / bd);
        // `TNorm::apply` in each lane: the product, or `a < b ? a : b`.
        let and = |a: Lanes<L>, b: Lanes<L>| Lanes::select(self.product, a * b, Lanes::select(a.lt(b), a, b));
        let numbers = x1.le(x1).and(x2.le(x2));
        CellLanes { i, j, w: [and(a0, b0), and(a1, b0), and(a0, b1), and(a1, b1)], numbers }
    }

    /// [`TableSystem::sums`] in every lane, in its order.
    #[inline(always)]
    fn sums(&self, cell: &CellLanes<L>) -> (Lanes<L>, Lanes<L>) {
        let [w00, w10, w01, w11] = cell.w;
        let centre = |di: usize, dj: usize| {
            Lanes(core::array::from_fn(|l| self.centres[cell.j[l] + dj][cell.i[l] + di].0[l]))
        };
        let mut num = Lanes::splat(0.0);
        num += w00 * centre(0, 0);
        num += w10 * centre(1, 0);
        num += w01 * centre(0, 1);
        num += w11 * centre(1, 1);
        let mut den = Lanes::splat(0.0);
        den += w00;
        den += w10;
        den += w01;
        den += w11;
        (num, den)
    }

    /// `num / den` where `den > 0` and the inputs are numbers, else each lane's default.
    #[inline(always)]
    fn quotient(&self, cell: &CellLanes<L>, num: Lanes<L>, den: Lanes<L>) -> Lanes<L> {
        let fires = den.gt(Lanes::splat(0.0)).and(cell.numbers);
        Lanes::select(fires, num / den, self.default)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::rngs::SmallRng;
    use rand::{Rng, SeedableRng};

    /// Four systems side by side: the paper's K tuner, FSMC's table, and two of other ranges,
    /// defaults and t-norms.
    fn four() -> [PaperTable; 4] {
        let mut a = PaperTable::gain_tuner(5000.0, 15000.0).unwrap();
        let b = PaperTable::fsmc_in();
        let mut c = a.clone();
        c.tnorm = TNorm::Product;
        c.input1 = Variable::uniform(-0.3, 0.05).unwrap().cast();
        c.default = -7.5;
        let mut d = b.clone();
        d.tnorm = TNorm::Product;
        d.input2 = Variable::uniform(-1e-4, 3e-4).unwrap().cast();
        a.default = 123.0;
        [a, b, c, d]
    }

    /// An input for lane `l`: a centre of its partition or its neighbours in the last bit, beyond
    /// the range, ±∞, NaN, ±0, or anywhere in about the range.
    fn input(rng: &mut SmallRng, centres: &[f64; 7]) -> f64 {
        let c = centres[rng.random_range(0..7)];
        match rng.random_range(0..8) {
            0 => c,
            1 => f64::from_bits(c.to_bits() + 1),
            2 => f64::from_bits(c.to_bits().saturating_sub(1)),
            3 => [f64::INFINITY, f64::NEG_INFINITY, f64::NAN, 0.0, -0.0][rng.random_range(0..5)],
            4 => c * 3.0,
            _ => rng.random_range(1.2 * centres[0]..1.2 * centres[6]),
        }
    }

    #[test]
    fn table_lanes_give_each_lane_its_scalar_bits() {
        let tabs = four();
        let mut rng = SmallRng::seed_from_u64(7);
        let mut seen = [0usize; 3];
        for round in 0..20_000 {
            // Each lane a system of the four (a lane group may repeat one).
            let pick: [usize; 4] =
                core::array::from_fn(|l| if round % 2 == 0 { l } else { rng.random_range(0..4) });
            let refs: [&PaperTable; 4] = pick.map(|p| &tabs[p]);
            let lanes = TableLanes::new(&refs);
            let x1: [f64; 4] = core::array::from_fn(|l| input(&mut rng, refs[l].input1.centres()));
            let x2: [f64; 4] = core::array::from_fn(|l| input(&mut rng, refs[l].input2.centres()));
            let got = lanes.evaluate(Lanes(x1), Lanes(x2));
            // The pair: a second system on the same partitions and t-norm, other outputs.
            let other: [PaperTable; 4] = core::array::from_fn(|l| {
                let mut o = refs[l].clone();
                o.centres = o.centres.map(|row| row.map(|v| -0.5 * v + 1.0));
                o.default = 9.0;
                o
            });
            let other_refs: [&PaperTable; 4] = core::array::from_fn(|l| &other[l]);
            let (pa, pb) = lanes.evaluate_pair(&TableLanes::new(&other_refs), Lanes(x1), Lanes(x2));
            for l in 0..4 {
                let want = refs[l].evaluate(x1[l], x2[l]);
                assert_eq!(
                    got.0[l].to_bits(),
                    want.to_bits(),
                    "lane {l}: {:?} at ({}, {})",
                    pick[l],
                    x1[l],
                    x2[l]
                );
                assert_eq!(pa.0[l].to_bits(), want.to_bits());
                assert_eq!(pb.0[l].to_bits(), other[l].evaluate(x1[l], x2[l]).to_bits());
                let c = refs[l].input1.centres();
                seen[0] += usize::from(want == refs[l].default);
                seen[1] += usize::from(x1[l] <= c[0] || x1[l] >= c[6]);
                seen[2] += usize::from(c.contains(&x1[l]));
            }
        }
        // Defaults, clamped inputs and inputs on a centre all came up.
        assert!(seen.iter().all(|&n| n > 1000), "{seen:?}");
    }

    #[test]
    fn a_partition_too_narrow_for_distinct_centres_is_refused() {
        let err = Variable::<7>::uniform(1e16, 1e16 + 4.0).unwrap_err();
        assert!(format!("{err}").contains("fuzzy.variable"), "{err}");
        assert!(Variable::<7>::uniform(-1e-300, 1e-300).is_ok());
    }
}
