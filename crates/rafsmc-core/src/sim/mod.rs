//! The closed loop of SPEC A6: fixed-step RK4 for the true plant, the controller sampled once per
//! control period `h` and held (zero-order hold), `substeps` RK4 steps per period.
//!
//! At step `k` (`t_k = k h`): the controller sees the exact state at `t_k`; the onset is decided
//! once (`t_k ≥ t_c − h/2`) and holds for every stage; τd is evaluated at the RK4 stage times and
//! friction at the stage states. [`Simulation::step`] allocates nothing.
mod config;
pub use config::SimConfig;

use nalgebra::Vector3;

pub mod lanes;

use crate::control::{AnyController, ControlOutput, Controller};
use crate::metrics::{Metrics, MetricsAccumulator};
use crate::model::plant::{Plant, WaveTable};
use crate::model::trig::JointTrig;
use crate::model::State;
use crate::reference::{RefSample, Reference, ReferenceConfig};
use crate::Error;

/// How a run stands.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(tag = "status", rename_all = "kebab-case"))]
pub enum Outcome {
    /// Steps remain.
    Running,
    /// All steps done.
    Completed,
    /// The state or torque became non-finite or left the configured bounds.
    Diverged {
        /// First sample time at which it was detected `[s]`.
        t: f64,
        /// The first offending joint (0-based).
        joint: usize,
    },
}

/// The record of one control step at `t_k`: the state the controller saw and what it computed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Step index `k`.
    pub k: usize,
    /// `t_k` `[s]`.
    pub t: f64,
    /// Measured state at `t_k`.
    pub state: State<3>,
    /// Reference at `t_k`.
    pub reference: RefSample<3>,
    /// `e = q − qd` `[rad]`.
    pub e: Vector3<f64>,
    /// Everything the controller computed (or only `u` for an external torque).
    pub control: ControlOutput<3>,
}

/// A closed-loop simulation of the true plant under a controller tracking a reference.
#[derive(Debug, Clone)]
pub struct Simulation<C = AnyController, R = ReferenceConfig> {
    plant: Plant,
    controller: C,
    reference: R,
    cfg: SimConfig,
    n_steps: usize,
    k: usize,
    initial: State<3>,
    state: State<3>,
    metrics: MetricsAccumulator,
    outcome: Outcome,
    waves: WaveTable,
    /// sin/cos of `state.q` and the reference at `time()`: computed once when the state is
    /// reached, read by the next step and by observers (`trig_now`, `reference_now`).
    trig: JointTrig<3>,
    r_now: RefSample<3>,
}

impl<C: Controller<3>, R: Reference<3>> Simulation<C, R> {
    /// Assembles a simulation; `cfg` is validated.
    pub fn new(
        plant: Plant,
        controller: C,
        reference: R,
        cfg: SimConfig,
        initial: State<3>,
    ) -> Result<Self, Error> {
        cfg.validate()?;
        crate::error::check::all_finite("initial.q", initial.q.as_slice())?;
        crate::error::check::all_finite("initial.qd", initial.qd.as_slice())?;
        let r_now = reference.sample(0.0);
        let mut sim = Simulation {
            plant,
            controller,
            reference,
            n_steps: cfg.n_steps(),
            cfg,
            k: 0,
            initial,
            state: initial,
            metrics: MetricsAccumulator::new(cfg.dt),
            outcome: Outcome::Running,
            waves: plant.wave_table(cfg.dt / cfg.substeps as f64),
            trig: JointTrig::new(&initial.q),
            r_now,
        };
        sim.reset();
        Ok(sim)
    }

    /// Back to `t = 0` and the initial state; clears the controller's state and the metrics.
    pub fn reset(&mut self) {
        self.k = 0;
        self.state = self.initial;
        self.trig = JointTrig::new(&self.state.q);
        self.r_now = self.reference.sample(self.time());
        self.controller.reset();
        let on = self.metrics.is_enabled();
        self.metrics = MetricsAccumulator::new(self.cfg.dt);
        self.metrics.set_enabled(on);
        self.outcome = if self.n_steps == 0 { Outcome::Completed } else { Outcome::Running };
    }

    /// Current time `t_k = k h` `[s]`; at the end (`k = N`) the [end time](Self::end_time).
    #[inline]
    pub fn time(&self) -> f64 {
        if self.k == self.n_steps {
            self.end_time()
        } else {
            self.k as f64 * self.cfg.dt
        }
    }

    /// The time of the final state `[s]`: `duration` itself when `N h` equals it up to rounding
    /// (`N = round(duration / h)`; e.g. 600 000 × 2e-5 = 12.000000000000002 → 12), else `N h`
    /// (a duration that is no multiple of `h` ends at the next multiple).
    pub fn end_time(&self) -> f64 {
        let t = self.n_steps as f64 * self.cfg.dt;
        if (t - self.cfg.duration).abs() <= 1e-9 * self.cfg.dt {
            self.cfg.duration
        } else {
            t
        }
    }

    /// Current step index `k`.
    pub fn step_index(&self) -> usize {
        self.k
    }

    /// Number of control steps of the whole run.
    pub fn n_steps(&self) -> usize {
        self.n_steps
    }

    /// Current state.
    pub fn state(&self) -> &State<3> {
        &self.state
    }

    /// The reference at the current time.
    #[inline]
    pub fn reference_now(&self) -> RefSample<3> {
        self.r_now
    }

    /// sin/cos of the current joint angles (what the next control step will use).
    #[inline]
    pub fn trig_now(&self) -> &JointTrig<3> {
        &self.trig
    }

    /// The simulation settings.
    pub fn config(&self) -> &SimConfig {
        &self.cfg
    }

    /// The true plant.
    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    /// The controller.
    pub fn controller(&self) -> &C {
        &self.controller
    }

    /// The reference.
    pub fn reference(&self) -> &R {
        &self.reference
    }

    /// How the run stands.
    pub fn outcome(&self) -> Outcome {
        self.outcome
    }

    /// True once the run has completed or diverged.
    pub fn is_done(&self) -> bool {
        !matches!(self.outcome, Outcome::Running)
    }

    /// The indices accumulated so far.
    pub fn metrics(&self) -> Metrics {
        self.metrics.metrics()
    }

    /// Whether the steps accumulate the [metrics](Self::metrics) (on when built; `reset` keeps
    /// the choice). A caller that never reads them turns them off: each step then skips them,
    /// about a tenth of its cost, and the state, torques and samples keep their bits. Off from
    /// the start, `metrics()` stays at zero; turned on mid-run, it covers the steps from then on.
    ///
    /// ```
    /// use rafsmc_core::scenario::Scenario;
    /// let mut sim = Scenario::paper("tracking", "rafsmc-k-lambda").unwrap().build().unwrap();
    /// sim.set_metrics(false);
    /// sim.step().unwrap();
    /// assert_eq!(sim.metrics().iae, [0.0; 3]);
    /// assert!(!sim.metrics_enabled());
    /// ```
    pub fn set_metrics(&mut self, on: bool) {
        self.metrics.set_enabled(on);
    }

    /// Whether the steps accumulate the metrics ([`set_metrics`](Self::set_metrics)).
    pub fn metrics_enabled(&self) -> bool {
        self.metrics.is_enabled()
    }

    /// One control period with the scenario's controller.
    #[inline]
    pub fn step(&mut self) -> Result<Sample, Error> {
        self.step_inner(None, None)
    }

    /// One control period with an external torque `tau` `[N·m]` instead of the controller (the
    /// controller is not called, so its internal state does not advance).
    pub fn step_with_torque(&mut self, tau: &Vector3<f64>) -> Result<Sample, Error> {
        crate::error::check::all_finite("tau", tau.as_slice())?;
        self.step_inner(Some(*tau), None)
    }

    /// One control period with the scenario's controller plus a residual torque `extra` `[N·m]`
    /// (residual learning on top of a robust law). The controller runs as in [`step`](Self::step)
    /// and its state advances; the sample's `u` is the sum applied. A zero `extra` gives exactly
    /// the bits of `step()`.
    pub fn step_with_residual(&mut self, extra: &Vector3<f64>) -> Result<Sample, Error> {
        crate::error::check::all_finite("residual", extra.as_slice())?;
        self.step_inner(None, Some(extra))
    }

    #[inline]
    fn step_inner(
        &mut self,
        tau: Option<Vector3<f64>>,
        residual: Option<&Vector3<f64>>,
    ) -> Result<Sample, Error> {
        if self.is_done() {
            return Err(Error::Finished { t: self.time() });
        }
        let k = self.k;
        let h = self.cfg.dt;
        let t = self.time();
        let r = self.r_now;
        // sin/cos of q_k: shared by the controller and the first RK4 stage.
        let trig = self.trig;
        let mut control = match tau {
            None => self.controller.control_with_trig(t, &self.state, &r, &trig),
            Some(u) => ControlOutput::from_torque(u),
        };
        if let Some(d) = residual {
            // Skipped for zero, so that -0.0 + 0.0 cannot flip a sign bit.
            if *d != Vector3::zeros() {
                control.u += d;
            }
        }
        let e = self.state.q - r.q;
        let x0 = self.state;
        self.metrics.push_error(k, t, &e);

        if let Some(j) = control.u.iter().position(|u| !u.is_finite()) {
            self.outcome = Outcome::Diverged { t, joint: j };
            return Ok(Sample { k, t, state: x0, reference: r, e, control });
        }
        self.metrics.push_torque(&control.u);

        let active = self.plant.onset_active(t, h);
        let m = self.cfg.substeps as usize;
        let hs = h / m as f64;
        let mut x = self.state;
        for j in 0..m {
            let t0 = t + j as f64 * hs;
            let tau_d = self.plant.stage_disturbances(&mut self.waves, t0, active);
            let tr = if j == 0 { trig } else { JointTrig::new(&x.q) };
            x = rk4(&self.plant, hs, &x, &tr, &control.u, &tau_d, active);
        }
        self.k += 1;
        self.state = x;
        let t1 = self.time();
        self.trig = JointTrig::new(&x.q);
        self.r_now = self.reference.sample(t1);
        if let Some(j) = self.cfg.out_of_bounds(&x) {
            self.outcome = Outcome::Diverged { t: t1, joint: j };
        } else if self.k == self.n_steps {
            let e1 = x.q - self.r_now.q;
            self.metrics.push_error(self.k, t1, &e1);
            self.outcome = Outcome::Completed;
        }
        // Built last, straight into the return slot (ControlOutput is 168 bytes).
        Ok(Sample { k, t, state: x0, reference: r, e, control })
    }

    /// The sample at the final time `t_N = N h` of a completed run: the state and reference at
    /// `t_N` and the controller evaluated there, as at any other sample (so a recorded run ends at
    /// `t = duration`, the point the metrics already close on). `None` unless the run has just
    /// completed. The controller's state advances as on any control call: call it once.
    pub fn final_sample(&mut self) -> Option<Sample> {
        if self.outcome != Outcome::Completed || self.k != self.n_steps {
            return None;
        }
        let t = self.time();
        let (r, x, trig) = (self.r_now, self.state, self.trig);
        let control = self.controller.control_with_trig(t, &x, &r, &trig);
        Some(Sample { k: self.k, t, state: x, reference: r, e: x.q - r.q, control })
    }

    /// Runs to the end, calling `observe` on every `log_every`-th sample (k = 0, L, 2L, …) and,
    /// when the run completes, on the [final sample](Self::final_sample) at `t = duration`.
    pub fn run_observed(&mut self, mut observe: impl FnMut(&Sample)) -> Outcome {
        let every = self.cfg.log_every as usize;
        while let Ok(s) = self.step() {
            if s.k.is_multiple_of(every) {
                observe(&s);
            }
        }
        if let Some(s) = self.final_sample() {
            observe(&s);
        }
        self.outcome
    }
}

/// One classical RK4 step of the true plant with the torque `u` held; `tau_d` is τd at the stage
/// times `t0`, `t0 + h/2`, `t0 + h`, and `trig` the sines and cosines of `x.q`. The stage states
/// `x + δ` get theirs by rotating `trig` by `δ` ([`JointTrig::advanced`]), not from `sin_cos`.
#[inline]
fn rk4(
    plant: &Plant,
    h: f64,
    x: &State<3>,
    trig: &JointTrig<3>,
    u: &Vector3<f64>,
    tau_d: &[Vector3<f64>; 3],
    active: bool,
) -> State<3> {
    // `acceleration_net_trig` is inlined at all four stages, so their position-only work (trig, B,
    // its cofactors) overlaps the previous stage.
    let accel = |s: &State<3>, tr: &JointTrig<3>, tau_net: &Vector3<f64>| {
        plant.acceleration_net_trig(s, tr, tau_net, active)
    };
    let [d1, d23, d4] = tau_d;
    let (u1, u23, u4) = (u - d1, u - d23, u - d4);
    let half = 0.5 * h;
    let k1v = accel(x, trig, &u1);
    let k1q = x.qd;
    let dq2 = k1q * half;
    let x2 = State { q: x.q + dq2, qd: x.qd + k1v * half };
    let k2v = accel(&x2, &trig.advanced(&x2.q, &dq2), &u23);
    let k2q = x2.qd;
    let dq3 = k2q * half;
    let x3 = State { q: x.q + dq3, qd: x.qd + k2v * half };
    let k3v = accel(&x3, &trig.advanced(&x3.q, &dq3), &u23);
    let k3q = x3.qd;
    let dq4 = k3q * h;
    let x4 = State { q: x.q + dq4, qd: x.qd + k3v * h };
    let k4v = accel(&x4, &trig.advanced(&x4.q, &dq4), &u4);
    let k4q = x4.qd;
    let h6 = h / 6.0;
    State { q: x.q + (k1q + (k2q + k3q) * 2.0 + k4q) * h6, qd: x.qd + (k1v + (k2v + k3v) * 2.0 + k4v) * h6 }
}

#[cfg(feature = "std")]
mod recorded {
    use super::*;

    /// A whole run at the logging rate: one row per logged sample, arrays of 3 per joint.
    #[derive(Debug, Clone, PartialEq, Default)]
    pub struct Trajectory {
        /// `[s]`.
        pub t: Vec<f64>,
        /// `[rad]`.
        pub q: Vec<[f64; 3]>,
        /// `[rad/s]`.
        pub qd: Vec<[f64; 3]>,
        /// `[rad]`.
        pub q_ref: Vec<[f64; 3]>,
        /// `[rad/s]`.
        pub qd_ref: Vec<[f64; 3]>,
        /// `[rad]`.
        pub e: Vec<[f64; 3]>,
        /// `[rad/s]`.
        pub s: Vec<[f64; 3]>,
        /// `[N·m]`.
        pub u: Vec<[f64; 3]>,
        /// Gain in force.
        pub k: Vec<[f64; 3]>,
        /// Slope in force `[1/s]`.
        pub lam: Vec<[f64; 3]>,
        /// Perturbation estimate `[rad/s²]`.
        pub d_est: Vec<[f64; 3]>,
    }

    impl Trajectory {
        /// Reserves room for `n` samples (at most 2²⁰ up front; longer runs grow as they go).
        pub fn with_capacity(n: usize) -> Self {
            let n = n.min(1 << 20);
            let v = || Vec::with_capacity(n);
            Trajectory {
                t: Vec::with_capacity(n),
                q: v(),
                qd: v(),
                q_ref: v(),
                qd_ref: v(),
                e: v(),
                s: v(),
                u: v(),
                k: v(),
                lam: v(),
                d_est: v(),
            }
        }

        /// Appends one sample.
        pub fn push(&mut self, s: &Sample) {
            self.t.push(s.t);
            self.q.push(s.state.q.into());
            self.qd.push(s.state.qd.into());
            self.q_ref.push(s.reference.q.into());
            self.qd_ref.push(s.reference.qd.into());
            self.e.push(s.e.into());
            self.s.push(s.control.s.into());
            self.u.push(s.control.u.into());
            self.k.push(s.control.k.into());
            self.lam.push(s.control.lam.into());
            self.d_est.push(s.control.d_est.into());
        }

        /// Number of samples.
        pub fn len(&self) -> usize {
            self.t.len()
        }

        /// True when no sample was logged.
        pub fn is_empty(&self) -> bool {
            self.t.is_empty()
        }
    }

    /// A finished run: its logged trajectory, indices and outcome.
    #[derive(Debug, Clone, PartialEq)]
    pub struct RunResult {
        /// Logged samples.
        pub trajectory: Trajectory,
        /// Indices over the whole run.
        pub metrics: Metrics,
        /// Completed or diverged.
        pub outcome: Outcome,
    }

    impl<C: Controller<3>, R: Reference<3>> Simulation<C, R> {
        /// Resets, runs to the end and returns the logged trajectory and the metrics.
        pub fn run(&mut self) -> RunResult {
            self.reset();
            let n = self.n_steps.div_ceil(self.cfg.log_every as usize) + 1;
            let mut trajectory = Trajectory::with_capacity(n);
            let outcome = self.run_observed(|s| trajectory.push(s));
            RunResult { trajectory, metrics: self.metrics(), outcome }
        }

        /// [`run`](Self::run) that asks `stop()` every [`STOP_POLL_STEPS`] control periods and
        /// gives up, returning `None`, when it says so (how the Python binding answers Ctrl-C
        /// during a long run). A run that is not stopped is `run()`'s, bit for bit: the same
        /// steps, the poll between them.
        pub fn run_with_stop(&mut self, mut stop: impl FnMut() -> bool) -> Option<RunResult> {
            self.reset();
            let every = self.cfg.log_every as usize;
            let n = self.n_steps.div_ceil(every) + 1;
            let mut trajectory = Trajectory::with_capacity(n);
            let mut since = 0usize;
            while let Ok(s) = self.step() {
                if s.k.is_multiple_of(every) {
                    trajectory.push(&s);
                }
                since += 1;
                if since == STOP_POLL_STEPS {
                    since = 0;
                    if stop() {
                        return None;
                    }
                }
            }
            if let Some(s) = self.final_sample() {
                trajectory.push(&s);
            }
            Some(RunResult { trajectory, metrics: self.metrics(), outcome: self.outcome })
        }
    }

    /// Control periods between two polls of [`Simulation::run_with_stop`]'s `stop` (≈ 0.5 ms of
    /// work at ≈ 0.2 µs a step).
    pub const STOP_POLL_STEPS: usize = 2048;
}

#[cfg(feature = "std")]
pub use recorded::{RunResult, Trajectory, STOP_POLL_STEPS};
