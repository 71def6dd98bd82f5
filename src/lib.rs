//! # rafsmc
//!
//! The std face of rafsmc: scenario files (TOML, JSON), the paper's experiments, and the CLI's
//! building blocks. The mathematics lives in [`rafsmc_core`], re-exported here as [`core`].
//!
//! ```
//! use nalgebra::Vector3;
//! use rafsmc::core::{Arm, Dynamics, Scenario};
//!
//! let arm = Arm::paper();
//! let b = arm.mass_matrix(&Vector3::new(0.1, 0.2, 0.3)); // B(q) [kg·m²]
//! assert!(b[(0, 0)] > 0.0);
//! let mut scenario = Scenario::paper("tracking", "rafsmc-k-lambda")?;
//! scenario.sim.duration = 0.05; // `[s]`
//! let run = scenario.build()?.run();
//! assert_eq!(run.trajectory.len(), 51); // logged every 1 ms, and at t = 0.05 s
//! assert_eq!(*run.trajectory.t.last().unwrap(), 0.05);
//! assert!(run.metrics.iae.iter().all(|&v| v < 1e-3)); // ∫|e| dt [rad·s]
//! # Ok::<(), rafsmc::core::Error>(())
//! ```
pub use rafsmc_core as core;

pub mod arm;
pub mod batch;
pub mod error;
pub mod figures;
pub mod files;
pub mod fuzzy_file;
pub mod interrupt;
pub mod log;
pub mod paper;
pub mod readings;
pub mod reproduce;
pub mod scenario_io;
pub mod urdf;

pub use error::Error;
pub use interrupt::Interrupt;
