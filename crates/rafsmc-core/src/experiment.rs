//! [`Experiment`]: the paper's two experiments and what each fixes (duration, onset, slope,
//! reference).
use crate::reference::ReferenceConfig;
use crate::Error;

/// The paper's two experiments (Sec. 9).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum Experiment {
    /// Sec. 9.1: 4 s of `1 − cos(πt)`, onset at 2 s.
    Tracking,
    /// Sec. 9.2: 12 s of pick-and-place, onset at 4 s.
    PickAndPlace,
}

impl Experiment {
    /// Both, in the paper's order.
    pub const ALL: [Experiment; 2] = [Experiment::Tracking, Experiment::PickAndPlace];
    /// Accepted names.
    pub const NAMES: &'static str = "tracking|pick-and-place";

    /// `"tracking"` or `"pick-and-place"`.
    pub fn from_name(name: &str) -> Result<Self, Error> {
        match name {
            "tracking" => Ok(Experiment::Tracking),
            "pick-and-place" => Ok(Experiment::PickAndPlace),
            other => Err(Error::unknown("experiment", other, Self::NAMES)),
        }
    }

    /// The id used in files and on the command line.
    pub fn name(&self) -> &'static str {
        match self {
            Experiment::Tracking => "tracking",
            Experiment::PickAndPlace => "pick-and-place",
        }
    }

    /// Run length `[s]`.
    pub fn duration(&self) -> f64 {
        match self {
            Experiment::Tracking => 4.0,
            Experiment::PickAndPlace => 12.0,
        }
    }

    /// Onset `t_c` `[s]`.
    pub fn onset(&self) -> f64 {
        match self {
            Experiment::Tracking => 2.0,
            Experiment::PickAndPlace => 4.0,
        }
    }

    /// The sliding-surface slope of the experiment's fixed-Λ laws `[1/s]`.
    pub fn slope(&self) -> f64 {
        match self {
            Experiment::Tracking => 2.5,
            Experiment::PickAndPlace => 5.0,
        }
    }

    /// The reference trajectory.
    pub fn reference(&self) -> ReferenceConfig {
        match self {
            Experiment::Tracking => ReferenceConfig::Tracking {},
            Experiment::PickAndPlace => ReferenceConfig::PickAndPlace { offset: 0.0 },
        }
    }
}
