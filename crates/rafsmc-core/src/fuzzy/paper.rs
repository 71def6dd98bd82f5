//! The paper's three fuzzy systems (SPEC A4, A6): the FSMC of Table 1 and the two supervisors.
use crate::fuzzy::engine::{Defuzzifier, FuzzySystem, TNorm};
use crate::fuzzy::rules::{RuleBase, RuleTable};
use crate::fuzzy::table::PaperTable;
use crate::fuzzy::variable::Variable;
use crate::scalar::Real;
use crate::Error;

/// The paper's shape: 7 × 7 inputs, 7 output terms (in `f64` unless `T` says otherwise).
pub type PaperSystem<T = f64> = FuzzySystem<7, 7, 7, T>;

/// Half-width of the supervisors' input ranges, `e, ė ∈ [−0.05, 0.05]` `[rad]`, `[rad/s]`.
pub const TUNER_INPUT_RANGE: f64 = 0.05;

/// Table 1 (rows ṡ, columns s; 0 = NB … 6 = PB).
pub const FSMC_TABLE: [[u8; 7]; 7] = [
    [0, 0, 0, 0, 1, 2, 3], // ṡ NB
    [0, 0, 0, 1, 2, 3, 4], // ṡ NM
    [0, 0, 1, 2, 3, 4, 5], // ṡ NS
    [0, 1, 2, 3, 4, 5, 6], // ṡ Z
    [1, 2, 3, 4, 5, 6, 6], // ṡ PS
    [2, 3, 4, 5, 6, 6, 6], // ṡ PM
    [3, 4, 5, 6, 6, 6, 6], // ṡ PB
];

/// How the Λ supervisor moves the slope (SPEC A6).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum SlopeRule {
    /// `λmax` near zero error, smaller far away: index `6 − (|i_e − 3| + |i_ė − 3|)` (default).
    #[default]
    Shrink,
    /// The K supervisor's table: `λmin` at zero error, `λmax` at the corners.
    Grow,
}

impl SlopeRule {
    /// Accepted names.
    pub const NAMES: &'static str = "shrink|grow";

    /// `"shrink"` or `"grow"`.
    pub fn from_name(name: &str) -> Result<Self, Error> {
        match name {
            "shrink" => Ok(SlopeRule::Shrink),
            "grow" => Ok(SlopeRule::Grow),
            other => Err(Error::unknown("slope_rule", other, Self::NAMES)),
        }
    }
}

/// `|i_e − 3| + |i_ė − 3|`: the distance of a cell from the table's centre.
fn distance(i: usize, j: usize) -> u8 {
    (i.abs_diff(3) + j.abs_diff(3)) as u8
}

/// Table 1 on the unit partition (inputs and output on [−1, 1]).
#[inline(always)]
fn fsmc_parts() -> (Variable<7>, RuleTable<7, 7>) {
    let unit = Variable::uniform(-1.0, 1.0).expect("[-1, 1] is a valid range");
    (unit, RuleTable { rows: FSMC_TABLE })
}

/// A supervisor's input partition (±0.05), output partition `[lo, hi]` and table; errors name `field`.
#[inline(always)]
fn tuner_parts(
    lo: f64,
    hi: f64,
    field: &'static str,
    f: impl FnMut(usize, usize) -> u8,
) -> Result<(Variable<7>, Variable<7>, RuleTable<7, 7>), Error> {
    if !(lo.is_finite() && lo > 0.0) {
        return Err(Error::invalid_at(field, 0, lo, "must be finite and > 0"));
    }
    if !(hi.is_finite() && hi > lo) {
        return Err(Error::invalid_at(field, 1, hi, "must be finite and > the lower bound"));
    }
    let input = Variable::uniform(-TUNER_INPUT_RANGE, TUNER_INPUT_RANGE)?;
    let output = Variable::uniform(lo, hi)?;
    Ok((input, output, RuleTable::from_fn(f)))
}

/// Which of the paper's rule tables.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PaperRules {
    /// Table 1 (the FSMC).
    Fsmc,
    /// The K supervisor's table.
    Gain,
    /// The Λ supervisor's table for a slope rule.
    Slope(SlopeRule),
}

/// The paper's rule table `which`.
pub fn paper_rules(which: PaperRules) -> RuleTable<7, 7> {
    match which {
        PaperRules::Fsmc => RuleTable { rows: FSMC_TABLE },
        PaperRules::Gain => RuleTable::from_fn(distance),
        PaperRules::Slope(r) => RuleTable::from_fn(slope_table(r)),
    }
}

/// The Λ supervisor's table for `rule`.
fn slope_table(rule: SlopeRule) -> fn(usize, usize) -> u8 {
    match rule {
        SlopeRule::Shrink => |i, j| 6 - distance(i, j),
        SlopeRule::Grow => distance,
    }
}

impl PaperSystem {
    /// The FSMC of Sec. 4 / Table 1 on normalised inputs `s/Ns`, `ṡ/Nṡ` ∈ [−1, 1], output `uf ∈ [−1, 1]`.
    #[inline(always)]
    pub fn fsmc() -> Self {
        let (unit, table) = fsmc_parts();
        FuzzySystem::new(
            unit,
            unit,
            unit,
            RuleBase::Table(table),
            TNorm::Min,
            Defuzzifier::CenterAverage,
            0.0,
        )
        .expect("Table 1 is a valid table")
    }

    /// The gain supervisor of Sec. 6: inputs `e`, `ė` on ±0.05, output `K ∈ [kmin, kmax]`
    /// (`kmin` at zero error, `kmax` at the corners). Errors name `gain_range`.
    #[inline(always)]
    pub fn gain_tuner(kmin: f64, kmax: f64) -> Result<Self, Error> {
        Self::tuner(tuner_parts(kmin, kmax, "gain_range", distance)?, kmin)
    }

    /// The slope supervisor of Sec. 7: inputs `e`, `ė` on ±0.05, output `Λ ∈ [lmin, lmax]`.
    #[inline(always)]
    pub fn slope_tuner(lmin: f64, lmax: f64, rule: SlopeRule) -> Result<Self, Error> {
        Self::tuner(tuner_parts(lmin, lmax, "slope_range", slope_table(rule))?, lmin)
    }

    #[inline(always)]
    fn tuner(
        (input, output, table): (Variable<7>, Variable<7>, RuleTable<7, 7>),
        default: f64,
    ) -> Result<Self, Error> {
        FuzzySystem::new(
            input,
            input,
            output,
            RuleBase::Table(table),
            TNorm::Min,
            Defuzzifier::CenterAverage,
            default,
        )
    }
}

/// The same three systems as [`TableSystem`](crate::fuzzy::TableSystem)s: what the laws hold
/// (the same numbers as the [`PaperSystem`]s' fast path, without a rule list).
impl PaperTable {
    /// [`PaperSystem::fsmc`] as a table.
    pub fn fsmc() -> Self {
        Self::fsmc_in()
    }

    /// [`PaperSystem::gain_tuner`] as a table. Errors name `gain_range`.
    pub fn gain_tuner(kmin: f64, kmax: f64) -> Result<Self, Error> {
        Self::gain_tuner_in(kmin, kmax)
    }

    /// [`PaperSystem::slope_tuner`] as a table. Errors name `slope_range`.
    pub fn slope_tuner(lmin: f64, lmax: f64, rule: SlopeRule) -> Result<Self, Error> {
        Self::slope_tuner_in(lmin, lmax, rule)
    }
}

/// The three tables in scalar `T`, built straight from their f64 definition (no f64 copy on the
/// way: a firmware builds its law with little stack).
impl<T: Real> PaperTable<T> {
    /// [`PaperTable::fsmc`] in scalar `T`.
    #[inline(always)]
    pub fn fsmc_in() -> Self {
        let (unit, table) = fsmc_parts();
        Self::new(unit, unit, unit.centres(), &table, TNorm::Min, 0.0).expect("Table 1 is a valid table")
    }

    /// [`PaperTable::gain_tuner`] in scalar `T`.
    #[inline(always)]
    pub fn gain_tuner_in(kmin: f64, kmax: f64) -> Result<Self, Error> {
        let (input, output, table) = tuner_parts(kmin, kmax, "gain_range", distance)?;
        Self::new(input, input, output.centres(), &table, TNorm::Min, kmin)
    }

    /// [`PaperTable::slope_tuner`] in scalar `T`.
    #[inline(always)]
    pub fn slope_tuner_in(lmin: f64, lmax: f64, rule: SlopeRule) -> Result<Self, Error> {
        let (input, output, table) = tuner_parts(lmin, lmax, "slope_range", slope_table(rule))?;
        Self::new(input, input, output.centres(), &table, TNorm::Min, lmin)
    }
}
