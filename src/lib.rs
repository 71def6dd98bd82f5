//! # rafsmc
//!
//! The std face of rafsmc: scenario files (TOML, JSON), the paper's experiments, and the CLI's
//! building blocks. The mathematics lives in [`rafsmc_core`], re-exported here as [`core`].
pub use rafsmc_core as core;

pub mod error;
pub mod figures;
pub mod log;
pub mod paper;
pub mod readings;
pub mod reproduce;
pub mod scenario_io;

pub use error::Error;
