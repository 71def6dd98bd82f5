//! `rafsmc_rs._rafsmc_rs.EnvCore`: the stepping engine behind `rafsmc_rs.gym` (one lane for
//! `ArmEnv`, N lanes for `ArmVectorEnv`). Every lane is an independent closed-loop simulation. A
//! batch steps over contiguous chunks of lanes, one per thread (persistent workers,
//! `env_workers`), with the GIL released; inside a chunk the lanes advance 4 at a time on the
//! lane-batched loop (`rafsmc::batch::step_group`; the whole chunk, observations and rows
//! included, runs inside `rafsmc::batch::on_best_isa`, AVX2 where the CPU has it), which gives each
//! lane the bits of the scalar `Simulation` call (`step_with_torque` / `step_with_residual`) that
//! `ArmEnv` makes. Each step writes fresh numpy arrays. A lane's result depends on its own seed
//! and actions only, so batches are bit-identical at any thread count and wherever a lane runs:
//! every 64 steps the chunks are balanced by moving a group of lanes from a slower chunk to its
//! neighbour (the threads' cores need not be equally fast, and the caller also assembles the
//! result).
//!
//! Observation (22 values): `sin q`, `cos q`, `q̇`, `e = q − q_ref`, `ė`, `q_ref`, `q̇_ref` (3 each),
//! and the time left in the episode `[s]`. Reward: `−(w_e‖e‖² + w_ė‖ė‖² + w_a‖a‖²)` after the
//! step, `a` the normalised action. A lane terminates when the state leaves `|q| ≤ q_limit`,
//! `|q̇| ≤ qd_limit` or turns non-finite, and is truncated at the end of the scenario's duration
//! or, when `max_episode_steps` is given, at that many env steps (Gymnasium's `TimeLimit`).
use nalgebra::Vector3;
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyList;
use rafsmc_core::sim::lanes::{Drive, LaneGroup};
use rafsmc_core::{InitialState, Outcome, ReferenceConfig, Scenario, Simulation};
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use std::borrow::{Borrow, BorrowMut};
use std::sync::Arc;
use std::time::Duration;

use crate::env_workers::{Chunk, Output, StepFn, Workers};

use crate::convert::scenario;
use crate::error::BindingError;

/// Values per observation.
pub const OBS_DIM: usize = 22;

/// How an action becomes a torque.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Mode {
    /// `τ = a ⊙ τ_max`.
    Torque,
    /// `τ = u_controller + a ⊙ τ_max`.
    Residual,
}

/// Random targets and initial states (`rafsmc/ArmReach-v0`): each drawn uniformly per joint.
#[derive(Debug, Clone, Copy)]
struct Reach {
    target: [[f64; 2]; 3],
    initial: [[f64; 2]; 3],
}

/// Settings shared by all lanes.
#[derive(Debug, Clone)]
struct Config {
    mode: Mode,
    period: usize,
    tau_max: [f64; 3],
    weights: [f64; 3],
    q_limit: f64,
    qd_limit: f64,
    reach: Option<Reach>,
    /// Gymnasium's `max_episode_steps`: an episode is truncated at this many env steps, as its
    /// `TimeLimit` wrapper does (whether or not it also terminated then).
    max_steps: Option<u64>,
    f32_obs: bool,
    /// Upper bounds of the observation space (the lower ones are their negatives, 0 for time).
    high: [f64; OBS_DIM],
    /// Lower bounds: `-high`, and 0 for the time left.
    low: [f64; OBS_DIM],
}

/// One environment: its episode's scenario, simulation and random stream.
struct Lane {
    /// The scenario the lane was built with; a reset without a scenario goes back to it.
    base: Scenario,
    /// The scenario of the current episodes (the base, or a reset's override).
    scenario: Scenario,
    sim: Simulation,
    rng: SmallRng,
    /// Set after a terminated or truncated step: the next step resets instead (next-step autoreset).
    pending_reset: bool,
    /// Env steps since the episode began (for `max_steps`).
    steps: u64,
}

impl Borrow<Simulation> for Box<Lane> {
    fn borrow(&self) -> &Simulation {
        &self.sim
    }
}

impl BorrowMut<Simulation> for Box<Lane> {
    fn borrow_mut(&mut self) -> &mut Simulation {
        &mut self.sim
    }
}

/// Lanes per group of the lane-batched loop (`rafsmc::batch::step_group`).
const GROUP: usize = 4;

/// One thread's lanes, and the lane-batched loop's groups over them (lanes `4g..4g + 4` in group
/// `g`), loaded with the lanes' current simulations.
#[derive(Default)]
struct LaneChunk {
    /// Boxed, so that moving lanes between chunks (balancing) moves pointers only.
    lanes: Vec<Box<Lane>>,
    groups: Vec<LaneGroup<GROUP>>,
    /// Set when a lane moved outside the groups (`step_one`) or between chunks (balancing):
    /// reload before the next batch step, on the chunk's own thread.
    stale: bool,
}

impl LaneChunk {
    fn new(lanes: Vec<Box<Lane>>) -> Self {
        let mut c = LaneChunk { lanes, groups: Vec::new(), stale: false };
        c.reload();
        c
    }

    /// Loads every group with its lanes' simulations (after a reset, a scalar step or a move).
    fn reload(&mut self) {
        self.groups.resize_with(self.lanes.len().div_ceil(GROUP), LaneGroup::new);
        for (g, quad) in self.groups.iter_mut().zip(self.lanes.chunks(GROUP)) {
            g.load(quad);
        }
        self.stale = false;
    }
}

impl Chunk for LaneChunk {
    fn len(&self) -> usize {
        self.lanes.len()
    }
}

/// A step's outputs, lane after lane, as the columns numpy receives (the first worker's rows
/// written in place, the other chunks' appended; see `env_workers`).
#[derive(Default)]
struct StepRows {
    /// The observations, as float32 (`f32_obs`) …
    obs32: Vec<f32>,
    /// … or as float64.
    obs64: Vec<f64>,
    reward: Vec<f64>,
    terminated: Vec<bool>,
    truncated: Vec<bool>,
    /// Each lane's time `[s]`.
    t: Vec<f64>,
}

impl StepRows {
    /// Room for `n` lanes' rows (observations in the one precision used).
    fn with_capacity(n: usize, f32_obs: bool) -> Self {
        let obs = n * OBS_DIM;
        StepRows {
            obs32: Vec::with_capacity(if f32_obs { obs } else { 0 }),
            obs64: Vec::with_capacity(if f32_obs { 0 } else { obs }),
            reward: Vec::with_capacity(n),
            terminated: Vec::with_capacity(n),
            truncated: Vec::with_capacity(n),
            t: Vec::with_capacity(n),
        }
    }

    #[inline(always)]
    fn push(&mut self, f32_obs: bool, o: &StepOut, t: f64) {
        if f32_obs {
            // Converted whole, then appended: one vector conversion, no per-element push.
            let mut v = [0.0f32; OBS_DIM];
            for i in 0..OBS_DIM {
                v[i] = o.obs[i] as f32;
            }
            self.obs32.extend_from_slice(&v);
        } else {
            self.obs64.extend_from_slice(&o.obs);
        }
        self.reward.push(o.reward);
        self.terminated.push(o.terminated);
        self.truncated.push(o.truncated);
        self.t.push(t);
    }
}

impl Output for StepRows {
    fn clear(&mut self) {
        self.obs32.clear();
        self.obs64.clear();
        self.reward.clear();
        self.terminated.clear();
        self.truncated.clear();
        self.t.clear();
    }

    fn append(&mut self, o: &Self) {
        self.obs32.extend_from_slice(&o.obs32);
        self.obs64.extend_from_slice(&o.obs64);
        self.reward.extend_from_slice(&o.reward);
        self.terminated.extend_from_slice(&o.terminated);
        self.truncated.extend_from_slice(&o.truncated);
        self.t.extend_from_slice(&o.t);
    }
}

/// What one lane's step produced.
#[derive(Debug, Clone, Copy, Default)]
struct StepOut {
    obs: [f64; OBS_DIM],
    reward: f64,
    terminated: bool,
    truncated: bool,
}

impl Config {
    /// The episode's scenario: the base, with Reach's random target and start drawn from `rng`.
    fn episode(&self, base: &Scenario, rng: &mut SmallRng) -> Scenario {
        let mut s = base.clone();
        if let Some(r) = &self.reach {
            let draw = |rng: &mut SmallRng, b: &[[f64; 2]; 3]| -> [f64; 3] {
                core::array::from_fn(|i| b[i][0] + (b[i][1] - b[i][0]) * rng.random::<f64>())
            };
            let target = draw(rng, &r.target);
            let q = draw(rng, &r.initial);
            s.reference = ReferenceConfig::Constant { q: target };
            s.initial = InitialState::Given { q, qd: [0.0; 3] };
        }
        s
    }

    /// The episode's simulation ([`episode`](Self::episode), built). No observation or reward
    /// reads its metrics, so it does not accumulate them (a tenth of a step).
    fn simulation(&self, base: &Scenario, rng: &mut SmallRng) -> Result<Simulation, rafsmc_core::Error> {
        let mut sim = self.episode(base, rng).build()?;
        sim.set_metrics(false);
        Ok(sim)
    }

    #[inline(always)]
    fn observe(&self, sim: &Simulation) -> [f64; OBS_DIM] {
        let x = sim.state();
        // Both computed once when the state was reached (the next control step reads them too).
        let r = sim.reference_now();
        let trig = sim.trig_now();
        let mut o = [0.0; OBS_DIM];
        for i in 0..3 {
            o[i] = trig.sin[i];
            o[3 + i] = trig.cos[i];
            o[6 + i] = x.qd[i];
            o[9 + i] = x.q[i] - r.q[i];
            o[12 + i] = x.qd[i] - r.qd[i];
            o[15 + i] = r.q[i];
            o[18 + i] = r.qd[i];
        }
        o[21] = (sim.end_time() - sim.time()).max(0.0);
        o
    }

    /// Observation bounds: finite, and wide enough for any state a lane can be in before it
    /// terminates (`ref_q`, `ref_qd`: the largest reference values of the lanes' scenarios).
    fn bounds(&self, ref_q: f64, ref_qd: f64, t_max: f64) -> [f64; OBS_DIM] {
        let mut b = [0.0; OBS_DIM];
        for i in 0..3 {
            b[i] = 1.0;
            b[3 + i] = 1.0;
            b[6 + i] = self.qd_limit;
            b[9 + i] = self.q_limit + ref_q;
            b[12 + i] = self.qd_limit + ref_qd;
            b[15 + i] = ref_q;
            b[18 + i] = ref_qd;
        }
        b[21] = t_max;
        b
    }

    #[inline(always)]
    fn out_of_bounds(&self, sim: &Simulation) -> bool {
        let x = sim.state();
        // Over the limit or NaN; all six tested, no branch per joint.
        let over = |v: f64, limit: f64| v.is_nan() | (v.abs() > limit);
        let mut out = false;
        for i in 0..3 {
            out |= over(x.q[i], self.q_limit) | over(x.qd[i], self.qd_limit);
        }
        out || matches!(sim.outcome(), Outcome::Diverged { .. })
    }

    /// Next-step autoreset: a new episode for a lane that ended at the previous step.
    fn reset_lane(&self, lane: &mut Lane) -> Result<(), String> {
        lane.sim = self.simulation(&lane.scenario, &mut lane.rng).map_err(|e| e.to_string())?;
        lane.pending_reset = false;
        lane.steps = 0;
        Ok(())
    }

    /// What an autoreset step returns: the new episode's observation, reward 0, both flags false.
    fn reset_out(&self, lane: &Lane) -> StepOut {
        StepOut { obs: self.clip(self.observe(&lane.sim)), ..StepOut::default() }
    }

    /// The action clipped to [-1, 1], and its torque `a ⊙ τ_max` `[N·m]`.
    #[inline(always)]
    fn torque(&self, action: &[f64; 3]) -> ([f64; 3], Vector3<f64>) {
        let a: [f64; 3] = core::array::from_fn(|i| action[i].clamp(-1.0, 1.0));
        (a, Vector3::new(a[0] * self.tau_max[0], a[1] * self.tau_max[1], a[2] * self.tau_max[2]))
    }

    fn step(&self, lane: &mut Lane, action: &[f64; 3]) -> Result<StepOut, String> {
        if lane.pending_reset {
            self.reset_lane(lane)?;
            return Ok(self.reset_out(lane));
        }
        let (a, tau) = self.torque(action);
        for _ in 0..self.period {
            if lane.sim.is_done() {
                break;
            }
            let r = match self.mode {
                Mode::Torque => lane.sim.step_with_torque(&tau),
                Mode::Residual => lane.sim.step_with_residual(&tau),
            };
            r.map_err(|e| e.to_string())?;
            if self.out_of_bounds(&lane.sim) {
                break;
            }
        }
        Ok(self.finish(lane, &a, None))
    }

    /// A lane's observation, reward and flags after its step with the clipped action `a`
    /// (`terminated`: `out_of_bounds` of the lane's state, when the caller has it already).
    #[inline(always)]
    fn finish(&self, lane: &mut Lane, a: &[f64; 3], terminated: Option<bool>) -> StepOut {
        let obs = self.observe(&lane.sim);
        let sq = |o: &[f64]| o.iter().map(|v| v * v).sum::<f64>();
        let reward = -(self.weights[0] * sq(&obs[9..12])
            + self.weights[1] * sq(&obs[12..15])
            + self.weights[2] * sq(a));
        let terminated = terminated.unwrap_or_else(|| self.out_of_bounds(&lane.sim));
        lane.steps += 1;
        let truncated =
            (!terminated && lane.sim.is_done()) || self.max_steps.is_some_and(|m| lane.steps >= m);
        if terminated || truncated {
            lane.pending_reset = true;
        }
        let obs = self.clip(obs);
        let reward = if reward.is_finite() { reward } else { -1e12 };
        StepOut { obs, reward, terminated, truncated }
    }

    /// [`step`](Self::step) for the lanes of one group at once, on the lane-batched loop: the
    /// same bits lane by lane (`rafsmc::batch::step_group` is bit-identical to the scalar calls).
    /// Inlined into the caller's [`rafsmc::batch::on_best_isa`] frame, and so is what it calls.
    #[inline(always)]
    fn step_group(
        &self,
        group: &mut LaneGroup<GROUP>,
        quad: &mut [Box<Lane>],
        acts: &[[f64; 3]],
        out: &mut StepRows,
    ) -> Result<(), String> {
        let mut drive = [Drive::Idle; GROUP];
        let mut a = [[0.0; 3]; GROUP];
        let mut fresh = [false; GROUP];
        for (l, (lane, act)) in quad.iter_mut().zip(acts).enumerate() {
            if lane.pending_reset {
                self.reset_lane(lane)?;
                fresh[l] = true;
                continue;
            }
            let tau;
            (a[l], tau) = self.torque(act);
            drive[l] = match self.mode {
                Mode::Torque => Drive::Torque(tau),
                Mode::Residual => Drive::Residual(tau),
            };
        }
        if fresh.contains(&true) {
            group.load(quad);
        }
        // `out_of_bounds` after each lane's last move (a lane moves at least once per env-step:
        // one that ended at the previous step resets instead).
        let mut oob = [false; GROUP];
        for _ in 0..self.period {
            for (d, lane) in drive.iter_mut().zip(quad.iter()) {
                if lane.sim.is_done() {
                    *d = Drive::Idle;
                }
            }
            if drive.iter().all(|d| *d == Drive::Idle) {
                break;
            }
            rafsmc::batch::step_group(group, quad, &drive, |_, _| {}).map_err(|e| e.to_string())?;
            for ((d, lane), o) in drive.iter_mut().zip(quad.iter()).zip(&mut oob) {
                if *d != Drive::Idle {
                    *o = self.out_of_bounds(&lane.sim);
                    if *o {
                        *d = Drive::Idle;
                    }
                }
            }
        }
        for (l, lane) in quad.iter_mut().enumerate() {
            let o = if fresh[l] { self.reset_out(lane) } else { self.finish(lane, &a[l], Some(oob[l])) };
            out.push(self.f32_obs, &o, lane.sim.time());
        }
        Ok(())
    }

    /// Into the observation space (a terminated lane's state may be huge or NaN; NaN becomes 0).
    #[inline(always)]
    fn clip(&self, o: [f64; OBS_DIM]) -> [f64; OBS_DIM] {
        let mut out = [0.0; OBS_DIM];
        for i in 0..OBS_DIM {
            // `f64::clamp` without its check of the bounds (built finite, lo ≤ hi), as two
            // selects the compiler vectorises; NaN passes both and becomes 0.
            let (v, lo, hi) = (o[i], self.low[i], self.high[i]);
            let c = if v < lo { lo } else { v };
            let c = if c > hi { hi } else { c };
            out[i] = if v.is_nan() { 0.0 } else { c };
        }
        out
    }
}

/// One action of 3: float32 or float64 arrays are read directly (the common case, no conversion
/// call), anything else through `numpy.asarray`. Errors name `action`, its shape or bad entry.
fn action_of(obj: &Bound<'_, PyAny>) -> PyResult<[f64; 3]> {
    use numpy::PyReadonlyArray1;
    let v: [f64; 3] = if let Ok(a) = obj.extract::<PyReadonlyArray1<'_, f32>>() {
        let s = a.as_slice().map_err(|e| PyValueError::new_err(format!("action: {e}")))?;
        if s.len() != 3 {
            return Err(PyValueError::new_err(format!("action must have shape (3,), got ({},)", s.len())));
        }
        [f64::from(s[0]), f64::from(s[1]), f64::from(s[2])]
    } else {
        let x = crate::convert::vec3("action", obj)?;
        [x[0], x[1], x[2]]
    };
    if let Some(j) = v.iter().position(|x| !x.is_finite()) {
        return Err(PyValueError::new_err(format!("action[{j}] = {}: must be finite", v[j])));
    }
    Ok(v)
}

/// The rows of an (n, 3) action array as f64, checked for shape and finiteness.
fn action_rows<T: numpy::Element + Copy + Into<f64>>(
    a: &PyReadonlyArray2<'_, T>,
    n: usize,
) -> PyResult<Vec<[f64; 3]>> {
    if a.shape() != [n, 3] {
        return Err(PyValueError::new_err(format!("actions must have shape ({n}, 3), got {:?}", a.shape())));
    }
    let bad = |i: usize, j: usize, x: f64| {
        PyValueError::new_err(format!("actions[{i}][{j}] = {x}: must be finite"))
    };
    if let Ok(flat) = a.as_slice() {
        // C-contiguous (the usual case): converted and checked in one pass without branches,
        // the first bad entry looked up only if there is one.
        let out: Vec<[f64; 3]> =
            flat.chunks_exact(3).map(|r| [r[0].into(), r[1].into(), r[2].into()]).collect();
        if out.iter().all(|r| r.iter().fold(true, |ok, x| ok & x.is_finite())) {
            return Ok(out);
        }
        let k = out.iter().flatten().position(|x| !x.is_finite()).unwrap_or(0);
        return Err(bad(k / 3, k % 3, out[k / 3][k % 3]));
    }
    let v = a.as_array();
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let row: [f64; 3] = [v[[i, 0]].into(), v[[i, 1]].into(), v[[i, 2]].into()];
        if let Some(j) = row.iter().position(|x| !x.is_finite()) {
            return Err(bad(i, j, row[j]));
        }
        out.push(row);
    }
    Ok(out)
}

/// The native batch of arm environments (used by `rafsmc_rs.gym`).
#[pyclass(name = "EnvCore", module = "rafsmc_rs._rafsmc_rs")]
pub struct PyEnvCore {
    cfg: Arc<Config>,
    /// The lanes in contiguous chunks, one per thread (the last runs on the caller).
    chunks: Vec<LaneChunk>,
    workers: Workers<LaneChunk, [f64; 3], StepRows>,
    low: Vec<f64>,
    high: Vec<f64>,
    /// Each chunk's step time since the last balancing.
    busy: Vec<Duration>,
    /// Steps since the last balancing.
    since: u32,
}

/// Steps between two looks at the chunks' balance.
const BALANCE_EVERY: u32 = 64;

fn pair_list(name: &str, v: Vec<Vec<f64>>) -> PyResult<[[f64; 2]; 3]> {
    if v.len() != 3 || v.iter().any(|p| p.len() != 2 || !p[0].is_finite() || !p[1].is_finite() || p[0] > p[1])
    {
        return Err(PyValueError::new_err(format!(
            "{name} must be three finite [low, high] pairs with low ≤ high, got {v:?}"
        )));
    }
    Ok(core::array::from_fn(|i| [v[i][0], v[i][1]]))
}

/// The largest |q_ref| and |q̇_ref| of a scenario's reference over its run (sampled every 1 ms).
fn reference_extent(s: &Scenario, reach: Option<&Reach>) -> (f64, f64) {
    use rafsmc_core::Reference;
    if let Some(r) = reach {
        let m = r.target.iter().chain(&r.initial).flatten().fold(0.0_f64, |m, v| m.max(v.abs()));
        return (m, 0.0);
    }
    let n = (s.sim.duration / 1e-3).ceil() as usize;
    let (mut q, mut qd) = (0.0_f64, 0.0_f64);
    for k in 0..=n {
        let smp = s.reference.sample((k as f64 * 1e-3).min(s.sim.duration));
        q = smp.q.iter().fold(q, |m, v| m.max(v.abs()));
        qd = smp.qd.iter().fold(qd, |m, v| m.max(v.abs()));
    }
    (q, qd)
}

impl PyEnvCore {
    /// Moves `m` lanes from chunk `from` to its neighbour `to` (`to = from ± 1`), keeping the
    /// lanes in order: the last lanes of `from` to the front of `to`, or the first to the end.
    fn move_lanes(&mut self, from: usize, to: usize, m: usize) {
        if to == from + 1 {
            let n = self.chunks[from].lanes.len();
            let moved: Vec<Box<Lane>> = self.chunks[from].lanes.drain(n - m..).collect();
            self.chunks[to].lanes.splice(0..0, moved);
        } else {
            let moved: Vec<Box<Lane>> = self.chunks[from].lanes.drain(..m).collect();
            self.chunks[to].lanes.extend(moved);
        }
        // Reloaded by their own threads at the next step.
        self.chunks[from].stale = true;
        self.chunks[to].stale = true;
    }

    /// Evens out the chunks' step times: one group of lanes moves from a chunk to a neighbour
    /// when that shortens the slower of the two (the calling thread also converts the results,
    /// and the machine's cores need not be equally fast). Lanes are independent, so the results
    /// do not depend on where a lane runs.
    fn balance(&mut self) {
        for i in 0..self.chunks.len().saturating_sub(1) {
            let busy = [self.busy[i].as_secs_f64(), self.busy[i + 1].as_secs_f64()];
            let (ni, nj) = (self.chunks[i].lanes.len(), self.chunks[i + 1].lanes.len());
            if ni == 0 || nj == 0 {
                continue;
            }
            // Time per lane on each side; moving a group changes the two by g·c.
            let (ci, cj) = (busy[0] / ni as f64, busy[1] / nj as f64);
            let g = GROUP as f64;
            if busy[0] - busy[1] > g * (ci + cj) && ni > GROUP {
                self.move_lanes(i, i + 1, GROUP);
            } else if busy[1] - busy[0] > g * (ci + cj) && nj > GROUP {
                self.move_lanes(i + 1, i, GROUP);
            }
        }
        self.busy.fill(Duration::ZERO);
        self.since = 0;
    }

    fn lanes(&self) -> impl Iterator<Item = &Lane> {
        self.chunks.iter().flat_map(|c| c.lanes.iter().map(|l| &**l))
    }

    fn n_lanes(&self) -> usize {
        self.chunks.iter().map(|c| c.lanes.len()).sum()
    }

    fn obs_array<'py>(
        &self,
        py: Python<'py>,
        rows: impl Iterator<Item = [f64; OBS_DIM]>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let n = self.n_lanes();
        if self.cfg.f32_obs {
            let a = PyArray2::<f32>::zeros(py, [n, OBS_DIM], false);
            {
                let mut rw = a.readwrite();
                let s = rw.as_slice_mut().map_err(|e| PyValueError::new_err(e.to_string()))?;
                for (dst, o) in s.chunks_mut(OBS_DIM).zip(rows) {
                    for (d, v) in dst.iter_mut().zip(o) {
                        *d = v as f32;
                    }
                }
            }
            Ok(a.into_any())
        } else {
            let a = PyArray2::<f64>::zeros(py, [n, OBS_DIM], false);
            {
                let mut rw = a.readwrite();
                let s = rw.as_slice_mut().map_err(|e| PyValueError::new_err(e.to_string()))?;
                for (dst, o) in s.chunks_mut(OBS_DIM).zip(rows) {
                    dst.copy_from_slice(&o);
                }
            }
            Ok(a.into_any())
        }
    }

    fn actions(&self, actions: &Bound<'_, PyAny>) -> PyResult<Vec<[f64; 3]>> {
        let n = self.n_lanes();
        // float32 (what the action space samples) and float64 are read as they are.
        if let Ok(a) = actions.extract::<PyReadonlyArray2<'_, f32>>() {
            return action_rows(&a, n);
        }
        if let Ok(a) = actions.extract::<PyReadonlyArray2<'_, f64>>() {
            return action_rows(&a, n);
        }
        let np = actions.py().import("numpy")?;
        let arr = np.call_method1("asarray", (actions,))?;
        let kind = arr.getattr("dtype")?.getattr("kind")?.extract::<String>()?;
        if !"fiub".contains(kind.as_str()) {
            return Err(PyTypeError::new_err(format!(
                "actions must be a numeric array of shape ({n}, 3), got dtype kind {kind:?}"
            )));
        }
        let shape: Vec<usize> = arr.getattr("shape")?.extract()?;
        if shape != [n, 3] {
            return Err(PyValueError::new_err(format!("actions must have shape ({n}, 3), got {shape:?}")));
        }
        let a = np.call_method1("asarray", (arr, "float64"))?.extract::<PyReadonlyArray2<'_, f64>>()?;
        action_rows(&a, n)
    }
}

#[pymethods]
impl PyEnvCore {
    /// `scenarios`: one dict per lane. `mode`: "torque" | "residual". `action_period`: control
    /// periods per env step. `tau_max` `[N·m]`, `weights` `(w_e, w_ė, w_a)`, `q_limit` `[rad]`,
    /// `qd_limit` `[rad/s]`, `reach`: `{"target": [[lo, hi]]*3, "initial": [[lo, hi]]*3}` or None,
    /// `threads` (0 = one per CPU), `dtype`: "float32" | "float64", `max_episode_steps`: truncate
    /// each episode at this many env steps (Gymnasium's `TimeLimit` semantics; None: at the
    /// scenario's duration only).
    #[new]
    #[pyo3(signature = (scenarios, mode, action_period, tau_max, weights, q_limit, qd_limit, reach = None, threads = 0, dtype = "float32", max_episode_steps = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        scenarios: &Bound<'_, PyList>,
        mode: &str,
        action_period: usize,
        tau_max: [f64; 3],
        weights: [f64; 3],
        q_limit: f64,
        qd_limit: f64,
        reach: Option<&Bound<'_, PyAny>>,
        threads: usize,
        dtype: &str,
        max_episode_steps: Option<u64>,
    ) -> PyResult<Self> {
        let mode = match mode {
            "torque" => Mode::Torque,
            "residual" => Mode::Residual,
            other => {
                return Err(PyValueError::new_err(format!(
                    "action_mode must be \"torque\" or \"residual\", got {other:?}"
                )))
            }
        };
        let f32_obs = match dtype {
            "float32" => true,
            "float64" => false,
            other => {
                return Err(PyValueError::new_err(format!(
                    "dtype must be \"float32\" or \"float64\", got {other:?}"
                )))
            }
        };
        if action_period == 0 {
            return Err(PyValueError::new_err("action_period must be at least one control period, got 0"));
        }
        if scenarios.is_empty() {
            return Err(PyValueError::new_err("num_envs must be at least 1, got 0"));
        }
        if max_episode_steps == Some(0) {
            return Err(PyValueError::new_err("max_episode_steps must be at least 1 or None, got 0"));
        }
        for (name, v) in [("tau_max", tau_max), ("weights", weights)] {
            if let Some(i) = v.iter().position(|x| !(x.is_finite() && *x >= 0.0)) {
                return Err(PyValueError::new_err(format!("{name}[{i}] = {}: must be finite and ≥ 0", v[i])));
            }
        }
        for (name, v) in [("q_limit", q_limit), ("qd_limit", qd_limit)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(PyValueError::new_err(format!("{name} = {v}: must be finite and > 0")));
            }
        }
        let reach = match reach {
            None => None,
            Some(d) => Some(Reach {
                target: pair_list("reach.target", d.get_item("target")?.extract()?)?,
                initial: pair_list("reach.initial", d.get_item("initial")?.extract()?)?,
            }),
        };
        let mut cfg = Config {
            mode,
            period: action_period,
            tau_max,
            weights,
            q_limit,
            qd_limit,
            reach,
            max_steps: max_episode_steps,
            f32_obs,
            high: [0.0; OBS_DIM],
            low: [0.0; OBS_DIM],
        };
        let mut lanes = Vec::with_capacity(scenarios.len());
        let (mut ref_q, mut ref_qd, mut t_max) = (0.0_f64, 0.0_f64, 0.0_f64);
        for (i, item) in scenarios.iter().enumerate() {
            let s = scenario(&item)
                .map_err(|e| PyValueError::new_err(format!("scenarios[{i}]: {}", e.value(item.py()))))?;
            // Lanes usually share one scenario: its reference is sampled once.
            if lanes.last().is_none_or(|l: &Lane| l.base.reference != s.reference || l.base.sim != s.sim) {
                let (q, qd) = reference_extent(&s, reach.as_ref());
                ref_q = ref_q.max(q);
                ref_qd = ref_qd.max(qd);
            }
            t_max = t_max.max(s.sim.duration * 1.001 + s.sim.dt);
            let mut rng = SmallRng::seed_from_u64(i as u64);
            let sim = cfg.simulation(&s, &mut rng).map_err(BindingError::from)?;
            lanes.push(Lane { base: s.clone(), scenario: s, sim, rng, pending_reset: false, steps: 0 });
        }
        cfg.high = cfg.bounds(ref_q * 1.01 + 1e-9, ref_qd * 1.01 + 1e-9, t_max);
        cfg.low = cfg.high.map(|v| -v);
        cfg.low[21] = 0.0;
        let high = cfg.high.to_vec();
        let mut low: Vec<f64> = high.iter().map(|v| -v).collect();
        low[21] = 0.0;
        let cfg = Arc::new(cfg);
        // Contiguous chunks of near-equal size, one per thread.
        let threads =
            if threads == 0 { std::thread::available_parallelism().map_or(1, |n| n.get()) } else { threads };
        let k = threads.clamp(1, lanes.len());
        let mut chunks: Vec<LaneChunk> = Vec::with_capacity(k);
        let mut rest = lanes.into_iter();
        let n = rest.len();
        for c in 0..k {
            let size = n / k + usize::from(c < n % k);
            chunks.push(LaneChunk::new(rest.by_ref().take(size).map(Box::new).collect()));
        }
        let step_cfg = Arc::clone(&cfg);
        let step: Arc<StepFn<LaneChunk, [f64; 3], StepRows>> =
            Arc::new(move |chunk: &mut LaneChunk, acts: &[[f64; 3]], out: &mut StepRows| {
                if chunk.stale {
                    chunk.reload();
                }
                let LaneChunk { lanes, groups, .. } = chunk;
                // The lanes' bookkeeping (observations, clipping, rewards, rows) compiled for
                // AVX2 too, where the CPU has it: the same bits, fewer instructions.
                rafsmc::batch::on_best_isa(
                    #[inline(always)]
                    || {
                        for ((group, quad), a) in
                            groups.iter_mut().zip(lanes.chunks_mut(GROUP)).zip(acts.chunks(GROUP))
                        {
                            step_cfg.step_group(group, quad, a, out)?;
                        }
                        Ok(())
                    },
                )
            });
        let workers = Workers::new(k - 1, step).map_err(pyo3::exceptions::PyRuntimeError::new_err)?;
        let busy = vec![Duration::ZERO; chunks.len()];
        Ok(PyEnvCore { cfg, chunks, workers, low, high, busy, since: 0 })
    }

    /// Number of lanes.
    #[getter]
    fn num_envs(&self) -> usize {
        self.n_lanes()
    }

    /// `(low, high)` of the observation space (float64 arrays of 22).
    fn bounds<'py>(&self, py: Python<'py>) -> (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>) {
        (PyArray1::from_slice(py, &self.low), PyArray1::from_slice(py, &self.high))
    }

    /// Resets the lanes where `mask` is true (all when None): lane `i` is seeded with `seeds[i]`
    /// when given (else its random stream goes on), and runs `scenarios[i]` when given (a dict;
    /// it holds for the autoresets that follow, until the next reset), else its base scenario.
    /// Returns the observations of all lanes (N, 22).
    #[pyo3(signature = (seeds = None, mask = None, scenarios = None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seeds: Option<Vec<Option<u64>>>,
        mask: Option<Vec<bool>>,
        scenarios: Option<&Bound<'py, PyList>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let n = self.n_lanes();
        for (name, len) in
            [("seeds", seeds.as_ref().map(Vec::len)), ("reset_mask", mask.as_ref().map(Vec::len))]
        {
            if let Some(l) = len {
                if l != n {
                    return Err(PyValueError::new_err(format!("{name} must have {n} entries, got {l}")));
                }
            }
        }
        let mut new_scenarios: Vec<Option<Scenario>> = vec![None; n];
        if let Some(list) = scenarios {
            if list.len() != n {
                return Err(PyValueError::new_err(format!(
                    "scenarios must have {n} entries, got {}",
                    list.len()
                )));
            }
            for (i, item) in list.iter().enumerate() {
                if !item.is_none() {
                    new_scenarios[i] =
                        Some(scenario(&item).map_err(|e| {
                            PyValueError::new_err(format!("scenarios[{i}]: {}", e.value(py)))
                        })?);
                }
            }
        }
        let cfg = Arc::clone(&self.cfg);
        for (i, lane) in self.chunks.iter_mut().flat_map(|c| &mut c.lanes).enumerate() {
            if mask.as_ref().is_some_and(|m| !m[i]) {
                continue;
            }
            lane.scenario = new_scenarios[i].take().unwrap_or_else(|| lane.base.clone());
            if let Some(Some(seed)) = seeds.as_ref().map(|s| s[i]) {
                lane.rng = SmallRng::seed_from_u64(seed);
            }
            lane.sim = cfg.simulation(&lane.scenario, &mut lane.rng).map_err(BindingError::from)?;
            lane.pending_reset = false;
            lane.steps = 0;
        }
        for c in &mut self.chunks {
            c.reload();
        }
        let rows: Vec<_> = self.lanes().map(|l| cfg.clip(cfg.observe(&l.sim))).collect();
        self.obs_array(py, rows.into_iter())
    }

    /// Steps every lane with its row of `actions` (N, 3), each in [-1, 1] (clipped). Returns fresh
    /// arrays `(obs (N, 22), reward (N,), terminated (N,), truncated (N,), t (N,))`. A lane that ended at
    /// the previous step is reset instead (reward 0, both flags false).
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
    ) -> PyResult<(
        Bound<'py, PyAny>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<f64>>,
    )> {
        let acts = self.actions(actions)?;
        let (n, f32_obs) = (self.n_lanes(), self.cfg.f32_obs);
        let (chunks, workers) = (&mut self.chunks, &mut self.workers);
        let (fresh, busy) = (StepRows::with_capacity(n, f32_obs), &mut self.busy);
        let rows = py.detach(|| workers.run(chunks, &acts, fresh, busy)).map_err(PyValueError::new_err)?;
        // numpy takes the columns over as they are (no copy).
        let obs = if f32_obs {
            PyArray1::from_vec(py, rows.obs32).reshape([n, OBS_DIM])?.into_any()
        } else {
            PyArray1::from_vec(py, rows.obs64).reshape([n, OBS_DIM])?.into_any()
        };
        let out = (
            obs,
            PyArray1::from_slice(py, &rows.reward),
            PyArray1::from_slice(py, &rows.terminated),
            PyArray1::from_slice(py, &rows.truncated),
            PyArray1::from_slice(py, &rows.t),
        );
        self.since += 1;
        if self.since == BALANCE_EVERY {
            self.balance();
        }
        Ok(out)
    }

    /// Chunk sizes in lane order (the lanes each thread steps; the caller steps the last).
    fn _chunk_sizes(&self) -> Vec<usize> {
        self.chunks.iter().map(|c| c.lanes.len()).collect()
    }

    /// Moves `lanes` lanes across the boundary after chunk `boundary` (positive: from that
    /// chunk to the next), as the balancing does; for tests (results do not depend on it).
    fn _shift(&mut self, boundary: usize, lanes: isize) -> PyResult<()> {
        if boundary + 1 >= self.chunks.len() {
            return Err(PyValueError::new_err(format!(
                "boundary must be below {}, got {boundary}",
                self.chunks.len().saturating_sub(1)
            )));
        }
        let (from, to) = if lanes >= 0 { (boundary, boundary + 1) } else { (boundary + 1, boundary) };
        let m = lanes.unsigned_abs();
        if m >= self.chunks[from].lanes.len() {
            return Err(PyValueError::new_err(format!(
                "chunk {from} has {} lanes: cannot give {m} and keep one",
                self.chunks[from].lanes.len()
            )));
        }
        self.move_lanes(from, to, m);
        Ok(())
    }

    /// Lane 0 only, for the single environment: `(obs (22,), reward, terminated, truncated, t)`
    /// with Python scalars. No autoreset: stepping after the end is an error.
    fn step_one<'py>(
        &mut self,
        py: Python<'py>,
        action: &Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyAny>, f64, bool, bool, f64, f64)> {
        let a = action_of(action)?;
        self.chunks[0].stale = true;
        let lane = &mut self.chunks[0].lanes[0];
        if lane.pending_reset {
            return Err(pyo3::exceptions::PyRuntimeError::new_err("the episode has ended: call reset()"));
        }
        let out = self.cfg.step(lane, &a).map_err(PyValueError::new_err)?;
        let t = self.chunks[0].lanes[0].sim.time();
        let obs = if self.cfg.f32_obs {
            let v: Vec<f32> = out.obs.iter().map(|&x| x as f32).collect();
            PyArray1::from_vec(py, v).into_any()
        } else {
            PyArray1::from_slice(py, &out.obs).into_any()
        };
        let err = (out.obs[9] * out.obs[9] + out.obs[10] * out.obs[10] + out.obs[11] * out.obs[11]).sqrt();
        Ok((obs, out.reward, out.terminated, out.truncated, t, err))
    }

    /// Simulated time of each lane `[s]`.
    fn times(&self) -> Vec<f64> {
        self.lanes().map(|l| l.sim.time()).collect()
    }
}
