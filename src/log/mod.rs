//! Runs logged to MCAP (SPEC B5), read back, replayed bit for bit, recovered after a crash, and
//! served live to Foxglove (feature `live`).
//!
//! Topics: `/arm/state` (`rafsmc.ArmState`), `/tf` (`foxglove.FrameTransforms`), `/arm/geometry`
//! (`foxglove.SceneUpdate`, once), `/events` (`foxglove.Log`), `/arm/metrics` (`rafsmc.Metrics`,
//! once at the end); metadata `rafsmc.scenario` and `rafsmc.version`. Every message is JSON with a
//! JSON-schema. `log_time` = [`EPOCH_NS`] + simulated time in ns, equal for all messages of a step.
//! The last `/arm/state` sample is the one at `t = duration` (the state the metrics close on).
//!
//! Crash safety: chunks are cut every second of simulated time (configurable) and flushed, so a
//! killed run loses at most its open chunk; [`read_log`] reads a cut-off file up to its last whole
//! chunk ([`LoggedRun::recovery`]), [`recover`] rewrites it as a finished file, and an
//! [`Interrupt`](crate::Interrupt) (SIGINT/SIGTERM in the CLI) ends a run with a complete log.
//!
//! Foxglove's world frame is z-up: the arm's vertical plane (x right, y up) is drawn as world x-z, so
//! `world → link1` rotates by +90° about x before the joint-1 rotation.
mod encode;
#[cfg(feature = "live")]
pub mod live;
mod reader;
mod record;
mod recover;
mod replay;
pub(crate) mod scan;
mod schemas;
mod writer;

pub use encode::Interruption;
pub use reader::{read_log, read_log_bytes, LoggedRun, Recovery};
pub use record::{run_logged, run_recorded, RecordOptions, Recorded};
pub use recover::{recover, RecoverReport};
pub use replay::{replay, Mismatch, ReplayReport};
pub use scan::{MAX_CHUNK_BYTES, MAX_EXPANSION};
pub use writer::{McapLogger, DEFAULT_CHUNK_SECONDS};

/// Fixed epoch offset of `log_time` `[ns]`: 2020-01-01T00:00:00Z, so no message sits at time 0.
pub const EPOCH_NS: u64 = 1_577_836_800_000_000_000;

/// `log_time` of simulated time `t` `[s]`.
pub fn log_time(t: f64) -> u64 {
    EPOCH_NS + (t * 1e9).round() as u64
}

/// Topic names.
pub mod topics {
    /// Full state and controller terms per logged step.
    pub const STATE: &str = "/arm/state";
    /// Link frames (and the reference ghost).
    pub const TF: &str = "/tf";
    /// Link shapes, once.
    pub const GEOMETRY: &str = "/arm/geometry";
    /// Onset, divergence, end of run.
    pub const EVENTS: &str = "/events";
    /// Indices of the whole run, once at the end.
    pub const METRICS: &str = "/arm/metrics";
}
