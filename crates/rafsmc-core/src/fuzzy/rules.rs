//! Two-input rule bases: a full table, or a list of weighted rules.
use crate::Error;

/// Maximum number of rules in a [`RuleBase::List`].
pub const MAX_RULES: usize = 128;

/// A complete rule table: `rows[j][i]` is the output term for input-1 term `i` AND input-2 term `j`
/// (rows follow the second input, as in the paper's Table 1 where rows are ṡ and columns s).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RuleTable<const N1: usize, const N2: usize> {
    /// Output term indices, `rows[input2][input1]`.
    pub rows: [[u8; N1]; N2],
}

impl<const N1: usize, const N2: usize> RuleTable<N1, N2> {
    /// Builds a table from `f(i1, i2) → output term`.
    pub fn from_fn(mut f: impl FnMut(usize, usize) -> u8) -> Self {
        RuleTable { rows: core::array::from_fn(|j| core::array::from_fn(|i| f(i, j))) }
    }

    /// Checks every entry indexes one of `n_out` output terms.
    pub fn validate(&self, n_out: usize) -> Result<(), Error> {
        for row in &self.rows {
            for &o in row {
                if o as usize >= n_out {
                    return Err(Error::invalid("fuzzy.rules", o as f64, "output term index out of range"));
                }
            }
        }
        Ok(())
    }
}

/// One rule `IF x1 is A AND x2 is B THEN y is C` with a weight in `[0, 1]`. `None` in an
/// antecedent means "any" (the input does not take part).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct Rule {
    /// Input-1 term index.
    pub if1: Option<u8>,
    /// Input-2 term index.
    pub if2: Option<u8>,
    /// Output term index.
    pub then: u8,
    /// Weight in `[0, 1]`.
    #[cfg_attr(feature = "serde", serde(default = "one"))]
    pub weight: f64,
}

#[cfg(feature = "serde")]
fn one() -> f64 {
    1.0
}

/// The rules of a two-input system.
// Stored inline (no allocator): a list is 2 KiB, a 7×7 table 49 bytes.
#[derive(Debug, Clone, PartialEq)]
pub enum RuleBase<const N1: usize, const N2: usize> {
    /// All `N1 × N2` combinations, weight 1 (eligible for the fast path).
    Table(RuleTable<N1, N2>),
    /// A list of weighted rules.
    List(heapless::Vec<Rule, MAX_RULES>),
}

impl<const N1: usize, const N2: usize> RuleBase<N1, N2> {
    /// Checks indices and weights against the variables' sizes.
    pub fn validate(&self, n_out: usize) -> Result<(), Error> {
        match self {
            RuleBase::Table(t) => t.validate(n_out),
            RuleBase::List(list) => {
                if list.is_empty() {
                    return Err(Error::SizeMismatch { field: "fuzzy.rules", expected: 1, found: 0 });
                }
                for r in list {
                    if r.if1.is_some_and(|i| i as usize >= N1) {
                        return Err(Error::invalid(
                            "fuzzy.rules.if1",
                            r.if1.unwrap_or(0) as f64,
                            "term index out of range",
                        ));
                    }
                    if r.if2.is_some_and(|i| i as usize >= N2) {
                        return Err(Error::invalid(
                            "fuzzy.rules.if2",
                            r.if2.unwrap_or(0) as f64,
                            "term index out of range",
                        ));
                    }
                    if r.then as usize >= n_out {
                        return Err(Error::invalid(
                            "fuzzy.rules.then",
                            r.then as f64,
                            "term index out of range",
                        ));
                    }
                    if !(0.0..=1.0).contains(&r.weight) {
                        return Err(Error::invalid("fuzzy.rules.weight", r.weight, "must be in [0, 1]"));
                    }
                }
                Ok(())
            }
        }
    }
}
