//! A law's own fuzzy system: [`FuzzySource`] (a file, or the `.fll` / `.fis` text inline) in the
//! configuration, and [`GeneralFis`], the loaded system a law evaluates (with `alloc`).
//!
//! A system of the paper's shape (see
//! [`FuzzyEngine::table_system`](crate::fuzzy::general::FuzzyEngine::table_system)) runs on
//! the fast 7 × 7 table path, with exact comparisons (it then differs from the `fuzzylite`
//! profile only within `1e-6` of a vertex); any other system runs on the general engine, one
//! [`Memory`] per joint (`lock-previous` remembers each joint's last output).
use alloc::string::String;
use alloc::sync::Arc;
use alloc::vec::Vec;

use crate::fuzzy::engine::TNorm;
use crate::fuzzy::general::{fis, fll, FuzzyEngine, Memory, Profile};
use crate::fuzzy::rules::RuleTable;
use crate::fuzzy::variable::Variable;
use crate::fuzzy::PaperTable;
use crate::Error;

/// Where a law's fuzzy system comes from: exactly one of `file` (read by the std loaders, which
/// then replace it by its text, so a stored scenario is self-contained), `fll` or `fis` text, or a
/// `table` of the paper's shape given by numbers (which studies can tune field by field, e.g.
/// `controller.gain_tuner.table.centres[3]`).
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct FuzzySource {
    /// A `.fll` or `.fis` file (relative to the scenario file).
    #[cfg_attr(feature = "serde", serde(default, skip_serializing_if = "Option::is_none"))]
    pub file: Option<String>,
    /// The system in the FuzzyLite Language.
    #[cfg_attr(feature = "serde", serde(default, skip_serializing_if = "Option::is_none"))]
    pub fll: Option<String>,
    /// The system in MATLAB's `.fis` format.
    #[cfg_attr(feature = "serde", serde(default, skip_serializing_if = "Option::is_none"))]
    pub fis: Option<String>,
    /// The paper's shape by numbers.
    #[cfg_attr(feature = "serde", serde(default, skip_serializing_if = "Option::is_none"))]
    pub table: Option<TableSource>,
    /// Numeric profile.
    #[cfg_attr(feature = "serde", serde(default))]
    pub profile: Profile,
    /// Replaces every integral defuzzifier's resolution.
    #[cfg_attr(feature = "serde", serde(default, skip_serializing_if = "Option::is_none"))]
    pub resolution: Option<u32>,
}

/// A system of the paper's shape by numbers: two inputs, each the uniform 7-term partition of its
/// range (shoulders outside), 49 `and` (min) rules, center-average over seven output centres. It
/// runs on the fast table path.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct TableSource {
    /// Each input's `[min, max]` (the supervisors: `e` `[rad]`, `ė` `[rad/s]`; the FSMC: the
    /// normalised `s/Ns`, `ṡ/Nṡ`).
    pub inputs: [[f64; 2]; 2],
    /// The seven output centres (the rules' singletons), by term index NB … PB (any values).
    pub centres: [f64; 7],
    /// `rules[j][i]`: the output term of input-1 term `i` and input-2 term `j`; absent: the law's
    /// paper table (Table 1, the K table, or the Λ table of `slope_rule`).
    #[cfg_attr(feature = "serde", serde(default, skip_serializing_if = "Option::is_none"))]
    pub rules: Option<[[u8; 7]; 7]>,
}

impl TableSource {
    /// The table system, with `paper` as the rules when none are given; `default` is the output
    /// for a NaN input. Errors name `field`.
    pub fn build(
        &self,
        field: &'static str,
        paper: &RuleTable<7, 7>,
        default: f64,
    ) -> Result<PaperTable, Error> {
        let v = |r: &[f64; 2]| Variable::<7>::uniform(r[0], r[1]).map_err(|e| rename(e, field));
        let (a, b) = (v(&self.inputs[0])?, v(&self.inputs[1])?);
        for (i, &c) in self.centres.iter().enumerate() {
            if !c.is_finite() {
                return Err(Error::invalid_at(field, i, c, "table centres must be finite"));
            }
        }
        let rules = self.rules.map(|rows| RuleTable { rows }).unwrap_or(*paper);
        PaperTable::new(a, b, &self.centres, &rules, TNorm::Min, default).map_err(|e| rename(e, field))
    }
}

fn rename(e: Error, field: &'static str) -> Error {
    match e {
        Error::InvalidParameter { index, value, reason, .. } => {
            Error::InvalidParameter { field, index, value, reason }
        }
        Error::SizeMismatch { expected, found, .. } => Error::SizeMismatch { field, expected, found },
        e => e,
    }
}

impl FuzzySource {
    /// Reads the system; `field` names the configuration field in errors (e.g.
    /// `controller.gain_tuner`). A `file` that the loader has not replaced by its text is an error.
    pub fn load(&self, field: &'static str) -> Result<FuzzyEngine, Error> {
        let located = |e: Error| match e {
            Error::Syntax { line, column, message } => {
                Error::syntax(line, column, &alloc::format!("{field}: {message}"))
            }
            e => e,
        };
        if self.table.is_some() {
            return Err(Error::invalid(
                field,
                f64::NAN,
                "a `table` is not a general system: load it with LoadedFis::from_source",
            ));
        }
        match (&self.file, &self.fll, &self.fis) {
            (None, Some(t), None) => fll::read_with(t, self.profile, self.resolution).map_err(located),
            (None, None, Some(t)) => fis::read_with(t, self.profile, self.resolution).map(|r| r.system).map_err(located),
            (Some(f), None, None) => Err(Error::unknown(
                field,
                f,
                "the text of the file: a scenario read by rafsmc (CLI, rafsmc::scenario_io, rafsmc_rs) has its fuzzy files read in",
            )),
            _ => Err(Error::invalid(field, f64::NAN, "give exactly one of `file`, `fll`, `fis`")),
        }
    }

    /// Loads the system and checks it maps two inputs to one output, as the laws need.
    pub fn load_law(&self, field: &'static str) -> Result<FuzzyEngine, Error> {
        let f = self.load(field)?;
        if f.n_inputs() != 2 {
            return Err(Error::SizeMismatch { field, expected: 2, found: f.n_inputs() });
        }
        if f.n_outputs() != 1 {
            return Err(Error::SizeMismatch { field, expected: 1, found: f.n_outputs() });
        }
        Ok(f)
    }
}

/// A loaded general system as a law uses it: shared definition and samples, a memory per joint.
#[derive(Debug, Clone)]
pub struct GeneralFis {
    engine: Arc<FuzzyEngine>,
    samples: Arc<Vec<f64>>,
    memory: [Memory; 3],
}

impl PartialEq for GeneralFis {
    fn eq(&self, o: &Self) -> bool {
        (Arc::ptr_eq(&self.engine, &o.engine) || self.engine == o.engine) && self.memory == o.memory
    }
}

impl GeneralFis {
    /// The law's form of a two-input, one-output system.
    pub fn new(engine: FuzzyEngine) -> Self {
        let mut samples = alloc::vec![0.0; engine.samples_len()];
        let _ = engine.fill_samples(&mut samples);
        GeneralFis { engine: Arc::new(engine), samples: Arc::new(samples), memory: [Memory::default(); 3] }
    }

    /// The system.
    pub fn engine(&self) -> &FuzzyEngine {
        &self.engine
    }

    /// `F(x1, x2)` for joint `joint` (its memory).
    #[inline]
    pub fn evaluate(&mut self, joint: usize, x1: f64, x2: f64) -> f64 {
        let mut y = [f64::NAN];
        let m = &mut self.memory[joint];
        // Sizes were checked when the system was loaded; an error leaves NaN, which the
        // simulation reports as a divergence.
        let _ = self.engine.evaluate_with(m, Some(&self.samples), &[x1, x2], &mut y);
        y[0]
    }

    /// Forgets every joint's previous output.
    pub fn reset(&mut self) {
        for m in &mut self.memory {
            m.reset();
        }
    }
}

/// A law's fuzzy map after loading: the paper's fast table, or a general system.
#[derive(Debug, Clone, PartialEq)]
pub enum LoadedFis {
    /// The paper's shape, on the fast path.
    Table(PaperTable),
    /// Anything else.
    General(GeneralFis),
}

impl LoadedFis {
    /// Loads `source` for a law (two inputs, one output; errors name `field`); a `table` takes
    /// `paper` as its rules unless it gives its own, and `default` for a NaN input.
    pub fn from_source(
        source: &FuzzySource,
        field: &'static str,
        paper: &RuleTable<7, 7>,
        default: f64,
    ) -> Result<Self, Error> {
        if let Some(t) = &source.table {
            if source.file.is_some() || source.fll.is_some() || source.fis.is_some() {
                return Err(Error::invalid(
                    field,
                    f64::NAN,
                    "give exactly one of `file`, `fll`, `fis`, `table`",
                ));
            }
            return t.build(field, paper, default).map(LoadedFis::Table);
        }
        let f = source.load_law(field)?;
        Ok(match f.table_system() {
            Some(t) => LoadedFis::Table(t),
            None => LoadedFis::General(GeneralFis::new(f)),
        })
    }
}
