//! Performance indices of SPEC A5, accumulated online without allocation.
//!
//! Integrals (IAE, ITAE, ISE) use the trapezoid rule on the control-period grid `t_k = k h`,
//! including the final state at `t_n = T`. The paper-style sums (`iae_sum`, `itae_sum`) are
//! `Σ |e(t_j)|` and `Σ t_j |e(t_j)|` over a 1 ms grid `t_j = j·1 ms`, `t_0` and `T` included
//! (the grid step is rounded to a whole number of control periods). The torque `u_k` is held over
//! each period, so `rms_u = sqrt(Σ u_k² h / T)`; the chattering index is the total variation of `u`
//! per second, `Σ |u_k − u_{k−1}| / T`.
use nalgebra::Vector3;

use crate::math;

/// Period of the paper-style sum grid `[s]`.
pub const PAPER_GRID: f64 = 1e-3;

/// The indices of one run, per joint.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Metrics {
    /// `∫ |e| dt` `[rad·s]`.
    pub iae: [f64; 3],
    /// `∫ t |e| dt` `[rad·s²]`.
    pub itae: [f64; 3],
    /// `Σ |e(t_j)|` on the 1 ms grid `[rad]`.
    pub iae_sum: [f64; 3],
    /// `Σ t_j |e(t_j)|` on the 1 ms grid `[rad·s]`.
    pub itae_sum: [f64; 3],
    /// `∫ e² dt` `[rad²·s]`.
    pub ise: [f64; 3],
    /// `max |e|` `[rad]`.
    pub max_abs_e: [f64; 3],
    /// RMS torque `[N·m]`.
    pub rms_u: [f64; 3],
    /// Total variation of `u` per second `[N·m/s]`.
    pub chattering: [f64; 3],
}

/// Online accumulator of [`Metrics`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MetricsAccumulator {
    pub(crate) dt: f64,
    /// Whether pushes accumulate (see [`set_enabled`](Self::set_enabled)).
    pub(crate) on: bool,
    pub(crate) grid_every: usize,
    pub(crate) prev: Option<(f64, Vector3<f64>)>,
    pub(crate) prev_u: Option<Vector3<f64>>,
    pub(crate) n_u: usize,
    pub(crate) iae: Vector3<f64>,
    pub(crate) itae: Vector3<f64>,
    pub(crate) ise: Vector3<f64>,
    pub(crate) iae_sum: Vector3<f64>,
    pub(crate) itae_sum: Vector3<f64>,
    pub(crate) max_abs_e: Vector3<f64>,
    pub(crate) u2: Vector3<f64>,
    pub(crate) tv: Vector3<f64>,
}

impl MetricsAccumulator {
    /// A fresh accumulator for control period `dt` `[s]`.
    pub fn new(dt: f64) -> Self {
        let grid_every = (math::round(PAPER_GRID / dt) as usize).max(1);
        let z = Vector3::zeros();
        MetricsAccumulator {
            dt,
            on: true,
            grid_every,
            prev: None,
            prev_u: None,
            n_u: 0,
            iae: z,
            itae: z,
            ise: z,
            iae_sum: z,
            itae_sum: z,
            max_abs_e: z,
            u2: z,
            tv: z,
        }
    }

    /// Whether pushes accumulate (on when built). Off, they return at once and the indices keep
    /// their values; turned on again, the integrals restart from the next sample (the gap is not
    /// integrated) and the chattering from the next torque.
    pub fn set_enabled(&mut self, on: bool) {
        if on && !self.on {
            self.prev = None;
            self.prev_u = None;
        }
        self.on = on;
    }

    /// Whether pushes accumulate.
    pub fn is_enabled(&self) -> bool {
        self.on
    }

    /// Records the tracking error `e` `[rad]` at grid index `k` (time `t = k·dt` `[s]`).
    #[inline]
    pub fn push_error(&mut self, k: usize, t: f64, e: &Vector3<f64>) {
        if !self.on {
            return;
        }
        let a = e.abs();
        if let Some((t0, a0)) = self.prev {
            let h2 = 0.5 * (t - t0);
            self.iae += (a0 + a) * h2;
            self.itae += (a0 * t0 + a * t) * h2;
            self.ise += (a0.component_mul(&a0) + a.component_mul(&a)) * h2;
        }
        if k.is_multiple_of(self.grid_every) {
            self.iae_sum += a;
            self.itae_sum += a * t;
        }
        self.max_abs_e = self.max_abs_e.sup(&a);
        self.prev = Some((t, a));
    }

    /// Records the torque `u` `[N·m]` held over one control period.
    #[inline]
    pub fn push_torque(&mut self, u: &Vector3<f64>) {
        if !self.on {
            return;
        }
        self.u2 += u.component_mul(u);
        if let Some(p) = self.prev_u {
            self.tv += (u - p).abs();
        }
        self.prev_u = Some(*u);
        self.n_u += 1;
    }

    /// The indices so far.
    pub fn metrics(&self) -> Metrics {
        let duration = self.n_u as f64 * self.dt;
        let (rms_u, chattering) = if self.n_u == 0 {
            ([0.0; 3], [0.0; 3])
        } else {
            let rms = (self.u2 * self.dt / duration).map(math::sqrt);
            (rms.into(), (self.tv / duration).into())
        };
        Metrics {
            iae: self.iae.into(),
            itae: self.itae.into(),
            iae_sum: self.iae_sum.into(),
            itae_sum: self.itae_sum.into(),
            ise: self.ise.into(),
            max_abs_e: self.max_abs_e.into(),
            rms_u,
            chattering,
        }
    }
}
