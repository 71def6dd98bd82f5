//! Fuzzy inference (SPEC A4): membership functions, linguistic variables, two-input rule bases and a
//! Mamdani engine with center-average and centroid defuzzification, plus the paper's three systems
//! (the laws' fast path); and [`general`], any Mamdani / Takagi–Sugeno system with fuzzylite's or
//! MATLAB's numbers, read from and written to `.fll` and `.fis`.
//!
//! Everything is `no_std` and allocation-free; the sizes of variables and tables are const generics
//! (the general engine: fixed capacities). The `.fll` / `.fis` readers need `alloc`.
//!
//! ```
//! use rafsmc_core::fuzzy::FuzzySystem;
//! let f = FuzzySystem::fsmc();
//! assert_eq!(f.evaluate(0.0, 0.0), 0.0);
//! assert!((f.evaluate(1.0, 1.0) - 1.0).abs() < 1e-15); // PB, PB → PB
//! ```
pub mod engine;
pub mod general;
pub mod membership;
pub mod paper;
pub mod rules;
pub mod table;
pub mod variable;

pub use engine::{Defuzzifier, FuzzySystem, TNorm};
pub use membership::Membership;
pub use paper::{PaperSystem, SlopeRule};
pub use rules::{Rule, RuleBase, RuleTable};
pub use table::{PaperTable, TableSystem};
pub use variable::Variable;
