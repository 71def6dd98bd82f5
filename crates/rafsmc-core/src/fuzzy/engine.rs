//! The two-input Mamdani engine: fuzzify, AND by a t-norm, defuzzify.
//!
//! * **Center-average** ([`Defuzzifier::CenterAverage`]): `y = Σ_r w_r c_r / Σ_r w_r` over all rules,
//!   `c_r` the centre of rule r's output term (IEC 61131-7 COGS, fuzzylite `WeightedAverage` with
//!   singleton terms, MATLAB `wtaver`). This is what the paper's controllers use.
//! * **Centroid** ([`Defuzzifier::Centroid`]): the output terms are implied by their rules' firing
//!   strengths (the same t-norm as AND: `min` clips, `product` scales), aggregated by `max`, and the
//!   centroid is taken by the midpoint rule on `resolution` points of the output range (fuzzylite's
//!   `Centroid`).
//!
//! When no rule fires, or an input is NaN, the output is the configured `default`.
use crate::error::check;
use crate::fuzzy::rules::RuleBase;
use crate::fuzzy::table::TableSystem;
use crate::fuzzy::variable::Variable;
use crate::scalar::Real;
use crate::Error;

/// Largest accepted centroid resolution (bounds the cost of one evaluation).
pub const MAX_RESOLUTION: u32 = 1_000_000;

/// The AND operator (and the implication for [`Defuzzifier::Centroid`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum TNorm {
    /// `min(a, b)` (the paper's choice).
    #[default]
    Min,
    /// `a · b`.
    Product,
}

impl TNorm {
    #[inline(always)]
    pub(crate) fn apply<T: Real>(self, a: T, b: T) -> T {
        match self {
            TNorm::Min => {
                if a < b {
                    a
                } else {
                    b
                }
            }
            TNorm::Product => a * b,
        }
    }
}

/// How the fuzzy output becomes a number.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields))]
pub enum Defuzzifier {
    /// `Σ w c / Σ w` over rules (the paper's).
    #[default]
    CenterAverage,
    /// Centroid of the aggregated output by the midpoint rule.
    Centroid {
        /// Number of midpoints on the output range (fuzzylite's default is 100).
        resolution: u32,
    },
}

/// A two-input, one-output fuzzy system with `N1`, `N2` input terms and `NO` output terms,
/// evaluated in `f64` unless `T` says otherwise: systems are built and validated in f64, and
/// [`cast`](Self::cast) gives the same system in another scalar (e.g. `f32` for firmware).
#[derive(Debug, Clone, PartialEq)]
pub struct FuzzySystem<const N1: usize, const N2: usize, const NO: usize, T: Real = f64> {
    input1: Variable<N1, T>,
    input2: Variable<N2, T>,
    output: Variable<NO, T>,
    rules: RuleBase<N1, N2>,
    tnorm: TNorm,
    defuzzifier: Defuzzifier,
    default: T,
    /// The fast path: the same system as a table of output centres (`None` when the system does
    /// not allow it).
    fast: Option<TableSystem<N1, N2, T>>,
}

impl<const N1: usize, const N2: usize, const NO: usize> FuzzySystem<N1, N2, NO> {
    /// Assembles and validates a system.
    #[inline(always)]
    pub fn new(
        input1: Variable<N1>,
        input2: Variable<N2>,
        output: Variable<NO>,
        rules: RuleBase<N1, N2>,
        tnorm: TNorm,
        defuzzifier: Defuzzifier,
        default: f64,
    ) -> Result<Self, Error> {
        rules.validate(NO)?;
        check::finite("fuzzy.default", default)?;
        if let Defuzzifier::Centroid { resolution } = defuzzifier {
            if !(1..=MAX_RESOLUTION).contains(&resolution) {
                return Err(Error::invalid(
                    "fuzzy.defuzzifier.resolution",
                    resolution as f64,
                    "must be in 1..=1000000",
                ));
            }
        }
        let fast = match &rules {
            RuleBase::Table(t)
                if input1.is_uniform()
                    && input2.is_uniform()
                    && defuzzifier == Defuzzifier::CenterAverage =>
            {
                Some(TableSystem::new(input1, input2, output.centres(), t, tnorm, default)?)
            }
            _ => None,
        };
        Ok(FuzzySystem { input1, input2, output, rules, tnorm, defuzzifier, default, fast })
    }
}

impl<const N1: usize, const N2: usize, const NO: usize, T: Real> FuzzySystem<N1, N2, NO, T> {
    /// This system in scalar `U`: every parameter rounded from its f64 value (the rules, the
    /// t-norm and the defuzzifier are unchanged).
    #[inline(always)]
    pub fn cast<U: Real>(&self) -> FuzzySystem<N1, N2, NO, U> {
        let c = |x: T| U::c(x.to_f64());
        FuzzySystem {
            input1: self.input1.cast(),
            input2: self.input2.cast(),
            output: self.output.cast(),
            rules: self.rules.clone(),
            tnorm: self.tnorm,
            defuzzifier: self.defuzzifier,
            default: c(self.default),
            fast: self.fast.as_ref().map(|t| t.cast()),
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
    /// Output.
    pub fn output(&self) -> &Variable<NO, T> {
        &self.output
    }
    /// Rules.
    pub fn rules(&self) -> &RuleBase<N1, N2> {
        &self.rules
    }
    /// The AND operator.
    pub fn tnorm(&self) -> TNorm {
        self.tnorm
    }
    /// The defuzzifier.
    pub fn defuzzifier(&self) -> Defuzzifier {
        self.defuzzifier
    }
    /// Output when no rule fires or an input is NaN.
    pub fn default_value(&self) -> T {
        self.default
    }
    /// True when [`evaluate`](Self::evaluate) takes the ≤ 2×2-rule fast path.
    pub fn has_fast_path(&self) -> bool {
        self.fast.is_some()
    }

    /// The system as a [`TableSystem`] (what the fast path evaluates), if it has the fast path.
    pub fn table_system(&self) -> Option<&TableSystem<N1, N2, T>> {
        self.fast.as_ref()
    }

    /// The crisp output at `(x1, x2)`; the configured default for a NaN input. Uses the fast path
    /// when the system allows it (bit-identical to [`evaluate_full`](Self::evaluate_full)).
    #[inline]
    pub fn evaluate(&self, x1: T, x2: T) -> T {
        if x1.is_nan() || x2.is_nan() {
            return self.default;
        }
        if let Some(t) = &self.fast {
            return t.evaluate_finite(x1, x2);
        }
        self.evaluate_full(x1, x2)
    }

    /// Like [`evaluate`](Self::evaluate) but a NaN input is an error naming it (`x1` or `x2`).
    pub fn try_evaluate(&self, x1: T, x2: T) -> Result<T, Error> {
        if x1.is_nan() {
            return Err(Error::invalid("x1", x1.to_f64(), "fuzzy input must not be NaN"));
        }
        if x2.is_nan() {
            return Err(Error::invalid("x2", x2.to_f64(), "fuzzy input must not be NaN"));
        }
        Ok(self.evaluate(x1, x2))
    }

    /// Firing strength of every output term (max over the rules that conclude it), and whether any
    /// rule fired; `each` also sees `(w, output term)` of every rule for center-average.
    #[inline]
    fn fire(&self, x1: T, x2: T, mut each: impl FnMut(T, usize)) {
        let m1 = self.input1.fuzzify(x1);
        let m2 = self.input2.fuzzify(x2);
        match &self.rules {
            RuleBase::Table(t) => {
                for (j, row) in t.rows.iter().enumerate() {
                    for (i, &o) in row.iter().enumerate() {
                        each(self.tnorm.apply(m1[i], m2[j]), o as usize);
                    }
                }
            }
            RuleBase::List(list) => {
                for r in list.iter() {
                    let a = r.if1.map_or(T::one(), |i| m1[i as usize]);
                    let b = r.if2.map_or(T::one(), |j| m2[j as usize]);
                    each(T::c(r.weight) * self.tnorm.apply(a, b), r.then as usize);
                }
            }
        }
    }

    /// Evaluates every rule (no fast path).
    pub fn evaluate_full(&self, x1: T, x2: T) -> T {
        if x1.is_nan() || x2.is_nan() {
            return self.default;
        }
        let c = self.output.centres();
        let zero = T::zero();
        match self.defuzzifier {
            Defuzzifier::CenterAverage => {
                let (mut num, mut den) = (zero, zero);
                self.fire(x1, x2, |w, o| {
                    num += w * c[o];
                    den += w;
                });
                if den > zero {
                    num / den
                } else {
                    self.default
                }
            }
            Defuzzifier::Centroid { resolution } => {
                let mut act = [zero; NO];
                self.fire(x1, x2, |w, o| act[o] = act[o].max(w));
                let (lo, hi) = (self.output.min(), self.output.max());
                let dx = (hi - lo) / T::c(resolution as f64);
                let (mut num, mut den) = (zero, zero);
                for k in 0..resolution {
                    let y = lo + T::c(k as f64 + 0.5) * dx;
                    let mut mu = zero;
                    for (o, term) in self.output.terms().iter().enumerate() {
                        if act[o] > zero {
                            mu = mu.max(self.tnorm.apply(act[o], term.degree(y)));
                        }
                    }
                    num += y * mu;
                    den += mu;
                }
                if den > zero {
                    num / den
                } else {
                    self.default
                }
            }
        }
    }

    /// True when `self` and `other` fire their rules identically at every input: both on the fast
    /// path with equal input variables and t-norm (the paper's K and Λ supervisors, which read the
    /// same `(e_i, ė_i)`).
    pub fn shares_firing_with<const M: usize>(&self, other: &FuzzySystem<N1, N2, M, T>) -> bool {
        match (&self.fast, &other.fast) {
            (Some(a), Some(b)) => a.shares_firing_with(b),
            _ => false,
        }
    }

    /// `(self.evaluate(x1, x2), other.evaluate(x1, x2))`, bit for bit, locating the firing rules
    /// once when [`shares_firing_with`](Self::shares_firing_with) holds.
    pub fn evaluate_pair<const M: usize>(&self, other: &FuzzySystem<N1, N2, M, T>, x1: T, x2: T) -> (T, T) {
        self.evaluate_pair_with(other, self.shares_firing_with(other), x1, x2)
    }

    /// [`evaluate_pair`](Self::evaluate_pair) with `shared = self.shares_firing_with(other)`
    /// established by the caller once (the comparison costs more than an evaluation).
    #[inline]
    pub(crate) fn evaluate_pair_with<const M: usize>(
        &self,
        other: &FuzzySystem<N1, N2, M, T>,
        shared: bool,
        x1: T,
        x2: T,
    ) -> (T, T) {
        if shared {
            if let (Some(a), Some(b)) = (&self.fast, &other.fast) {
                return a.evaluate_pair_with(b, true, x1, x2);
            }
        }
        (self.evaluate(x1, x2), other.evaluate(x1, x2))
    }
}

impl<const N1: usize, const N2: usize, const NO: usize> FuzzySystem<N1, N2, NO> {
    /// The `k`-th of `n` evenly spaced points of `[min, max]` (both ends included).
    fn grid(min: f64, max: f64, k: usize, n: usize) -> f64 {
        if k + 1 == n {
            max
        } else {
            min + (max - min) * k as f64 / (n - 1) as f64
        }
    }

    /// Samples the control surface on an `n1 × n2` grid spanning both input ranges into `out`
    /// (row-major: `out[j * n1 + i] = y(x1_i, x2_j)`); `x1`, `x2` receive the grid coordinates.
    pub fn surface_into(&self, x1: &mut [f64], x2: &mut [f64], out: &mut [f64]) -> Result<(), Error> {
        let (n1, n2) = (x1.len(), x2.len());
        if n1 < 2 || n2 < 2 {
            return Err(Error::SizeMismatch { field: "surface.n", expected: 2, found: n1.min(n2) });
        }
        if out.len() != n1 * n2 {
            return Err(Error::SizeMismatch { field: "surface.out", expected: n1 * n2, found: out.len() });
        }
        for (i, x) in x1.iter_mut().enumerate() {
            *x = Self::grid(self.input1.min(), self.input1.max(), i, n1);
        }
        for (j, x) in x2.iter_mut().enumerate() {
            *x = Self::grid(self.input2.min(), self.input2.max(), j, n2);
        }
        for j in 0..n2 {
            for i in 0..n1 {
                out[j * n1 + i] = self.evaluate(x1[i], x2[j]);
            }
        }
        Ok(())
    }

    /// [`surface_into`](Self::surface_into) into new vectors `(x1, x2, y)`.
    #[cfg(feature = "std")]
    pub fn surface(&self, n1: usize, n2: usize) -> Result<(Vec<f64>, Vec<f64>, Vec<f64>), Error> {
        let (mut a, mut b, mut y) = (vec![0.0; n1], vec![0.0; n2], vec![0.0; n1 * n2]);
        self.surface_into(&mut a, &mut b, &mut y)?;
        Ok((a, b, y))
    }
}

/// Serde form of a [`FuzzySystem`]: variables (uniform when `terms` is absent), and either a full
/// `table` (`table[input2][input1]`) or a list of `rules`.
#[cfg(feature = "serde")]
mod spec {
    use super::*;
    use crate::fuzzy::membership::Membership;
    use crate::fuzzy::rules::{Rule, MAX_RULES};

    /// Largest number of terms per variable in the serde form.
    pub const MAX_TERMS: usize = 16;

    /// Serde form of a [`Variable`].
    #[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct VariableSpec {
        /// Lower end of the range.
        pub min: f64,
        /// Upper end of the range.
        pub max: f64,
        /// The terms; absent for the uniform 50 %-overlap partition.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub terms: Option<heapless::Vec<Membership, MAX_TERMS>>,
    }

    /// Serde form of a [`FuzzySystem`].
    #[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct FuzzySystemSpec {
        /// First input.
        pub input1: VariableSpec,
        /// Second input.
        pub input2: VariableSpec,
        /// Output (its terms' centres are the singleton consequents).
        pub output: VariableSpec,
        /// Full rule table, `table[input2][input1]` = output term index.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub table: Option<heapless::Vec<heapless::Vec<u8, MAX_TERMS>, MAX_TERMS>>,
        /// Weighted rule list (instead of `table`).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub rules: Option<heapless::Vec<Rule, MAX_RULES>>,
        /// AND operator.
        #[serde(default)]
        pub tnorm: TNorm,
        /// Defuzzifier.
        #[serde(default)]
        pub defuzzifier: Defuzzifier,
        /// Output when no rule fires.
        #[serde(default)]
        pub default: f64,
    }

    fn variable<const N: usize>(s: &VariableSpec, field: &'static str) -> Result<Variable<N>, Error> {
        match &s.terms {
            None => Variable::uniform(s.min, s.max),
            Some(t) => {
                if t.len() != N {
                    return Err(Error::SizeMismatch { field, expected: N, found: t.len() });
                }
                Variable::new(s.min, s.max, core::array::from_fn(|i| t[i]))
            }
        }
    }

    fn var_spec<const N: usize>(v: &Variable<N>) -> VariableSpec {
        VariableSpec {
            min: v.min(),
            max: v.max(),
            terms: if v.is_uniform() { None } else { Some(v.terms().iter().copied().collect()) },
        }
    }

    impl<const N1: usize, const N2: usize, const NO: usize> TryFrom<FuzzySystemSpec> for FuzzySystem<N1, N2, NO> {
        type Error = Error;
        fn try_from(s: FuzzySystemSpec) -> Result<Self, Error> {
            let input1 = variable::<N1>(&s.input1, "fuzzy.input1.terms")?;
            let input2 = variable::<N2>(&s.input2, "fuzzy.input2.terms")?;
            let output = variable::<NO>(&s.output, "fuzzy.output.terms")?;
            let rules = match (s.table, s.rules) {
                (Some(table), None) => {
                    if table.len() != N2 {
                        return Err(Error::SizeMismatch {
                            field: "fuzzy.table",
                            expected: N2,
                            found: table.len(),
                        });
                    }
                    for row in &table {
                        if row.len() != N1 {
                            return Err(Error::SizeMismatch {
                                field: "fuzzy.table[row]",
                                expected: N1,
                                found: row.len(),
                            });
                        }
                    }
                    RuleBase::Table(crate::fuzzy::rules::RuleTable::from_fn(|i, j| table[j][i]))
                }
                (None, Some(list)) => RuleBase::List(list),
                (None, None) => {
                    return Err(Error::SizeMismatch { field: "fuzzy.table", expected: N1 * N2, found: 0 })
                }
                (Some(_), Some(_)) => {
                    return Err(Error::invalid(
                        "fuzzy.rules",
                        0.0,
                        "give either `table` or `rules`, not both",
                    ))
                }
            };
            FuzzySystem::new(input1, input2, output, rules, s.tnorm, s.defuzzifier, s.default)
        }
    }

    impl<const N1: usize, const N2: usize, const NO: usize> From<FuzzySystem<N1, N2, NO>> for FuzzySystemSpec {
        fn from(f: FuzzySystem<N1, N2, NO>) -> Self {
            let (table, rules) = match &f.rules {
                RuleBase::Table(t) => {
                    (Some(t.rows.iter().map(|r| r.iter().copied().collect()).collect()), None)
                }
                RuleBase::List(l) => (None, Some(l.clone())),
            };
            FuzzySystemSpec {
                input1: var_spec(&f.input1),
                input2: var_spec(&f.input2),
                output: var_spec(&f.output),
                table,
                rules,
                tnorm: f.tnorm,
                defuzzifier: f.defuzzifier,
                default: f.default,
            }
        }
    }

    impl<const N1: usize, const N2: usize, const NO: usize> serde::Serialize for FuzzySystem<N1, N2, NO> {
        fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
            FuzzySystemSpec::from(self.clone()).serialize(s)
        }
    }

    impl<'de, const N1: usize, const N2: usize, const NO: usize> serde::Deserialize<'de>
        for FuzzySystem<N1, N2, NO>
    {
        fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
            let spec = FuzzySystemSpec::deserialize(d)?;
            FuzzySystem::try_from(spec).map_err(serde::de::Error::custom)
        }
    }
}

#[cfg(feature = "serde")]
pub use spec::{FuzzySystemSpec, VariableSpec, MAX_TERMS};
