//! [`SimConfig`]: the run's time stepping, logging and divergence bounds.
use crate::error::check;
use crate::math;
use crate::model::State;
use crate::Error;

/// Time stepping and logging.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct SimConfig {
    /// Control period `h` `[s]` (SPEC A6: 2·10⁻⁵).
    pub dt: f64,
    /// RK4 steps per control period.
    pub substeps: u32,
    /// Run length `[s]`, rounded to a whole number of control periods.
    pub duration: f64,
    /// Log (record) every `log_every`-th control step; 50 × 2·10⁻⁵ s = 1 ms.
    pub log_every: u32,
    /// Divergence bound on `|q_i|` `[rad]`.
    pub max_abs_q: f64,
    /// Divergence bound on `|q̇_i|` `[rad/s]`.
    pub max_abs_qd: f64,
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig { dt: 2e-5, substeps: 1, duration: 4.0, log_every: 50, max_abs_q: 100.0, max_abs_qd: 1e4 }
    }
}

impl SimConfig {
    /// Checks every field.
    pub fn validate(&self) -> Result<(), Error> {
        check::positive("sim.dt", self.dt)?;
        if self.substeps == 0 {
            return Err(Error::invalid("sim.substeps", 0.0, "must be >= 1"));
        }
        check::positive("sim.duration", self.duration)?;
        if self.log_every == 0 {
            return Err(Error::invalid("sim.log_every", 0.0, "must be >= 1"));
        }
        if self.duration / self.dt > 1e12 {
            return Err(Error::invalid(
                "sim.dt",
                self.dt,
                "too small for the duration (more than 1e12 steps)",
            ));
        }
        check::positive("sim.max_abs_q", self.max_abs_q)?;
        check::positive("sim.max_abs_qd", self.max_abs_qd)
    }

    /// Number of control steps, `round(duration / dt)`.
    pub fn n_steps(&self) -> usize {
        math::round(self.duration / self.dt) as usize
    }

    /// The first joint whose state is non-finite or outside the bounds.
    #[inline]
    pub(crate) fn out_of_bounds(&self, x: &State<3>) -> Option<usize> {
        (0..3).find(|&i| !(x.q[i].abs() <= self.max_abs_q && x.qd[i].abs() <= self.max_abs_qd))
    }
}
