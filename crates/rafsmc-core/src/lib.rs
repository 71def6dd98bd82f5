//! # rafsmc-core
//!
//! The `no_std`, allocation-free core of **rafsmc**: the 3-DOF planar arm of Amer, Sallam and Elawady
//! (*Appl. Intell.* 2011), its uncertain "true" plant, reference trajectories, the controllers, and the
//! fixed-step RK4 + zero-order-hold simulation loop with the paper's performance indices.
//!
//! Units are SI throughout: angles `[rad]`, rates `[rad/s]`, torques `[N·m]`, time `[s]`.
//!
//! The controllers, the nominal model and the fuzzy engine are generic over their scalar
//! ([`Real`]: `f64` by default, `f32` for a single-precision FPU); [`control::firmware`] wraps a law
//! for firmware (built once, one call per control period on measured states, faults flagged). The
//! simulation loop and the true plant stay `f64`.
//!
//! Features: `std` (default; math from std and the allocating [`sim::Simulation::run`]), `libm`
//! (bare-metal math), `serde` (default; serde derive on every configuration type).
//!
//! ```
//! use rafsmc_core::prelude::*;
//! use rafsmc_core::{Arm, ArmParams};
//! use nalgebra::Vector3;
//!
//! let arm = Arm::new(ArmParams::paper()).unwrap();
//! let b = arm.mass_matrix(&Vector3::zeros());
//! assert!((b[(0, 0)] - 95.53).abs() < 1e-12); // [kg·m²]
//! ```
#![cfg_attr(not(any(test, feature = "std")), no_std)]
#![cfg_attr(docsrs, feature(doc_cfg))]
#![forbid(unsafe_code)]

#[cfg(any(feature = "serde", feature = "std"))]
extern crate alloc;

pub mod control;
mod error;
pub mod experiment;
pub mod fuzzy;
pub mod lane;
mod math;
pub mod metrics;
pub mod model;
pub mod reference;
pub mod scalar;
pub mod scenario;
pub mod sim;

/// Re-exported: the fixed-capacity vectors used in configuration types.
pub use heapless;

pub use control::firmware::{Fault, FirmwareLaw};
pub use control::{AnyController, ControlOutput, Controller, ControllerConfig};
pub use error::Error;
pub use metrics::{Metrics, MetricsAccumulator};
pub use model::arm::{Arm, ArmParams};
pub use model::plant::{
    DisturbanceConfig, FrictionConfig, Link3Change, OnsetConfig, OnsetMode, Plant, UncertaintyConfig,
};
pub use model::{Dynamics, State};
pub use reference::{RefSample, Reference, ReferenceConfig};
pub use scalar::Real;
pub use scenario::{Experiment, InitialState, Scenario, SimConfig, StabilityWarning};
pub use sim::{Outcome, Sample, Simulation};

/// Number of joints of the paper's arm.
pub const DOF: usize = 3;

/// The traits alone, for `use rafsmc_core::prelude::*`.
pub mod prelude {
    pub use crate::control::Controller;
    pub use crate::model::Dynamics;
    pub use crate::reference::Reference;
}
