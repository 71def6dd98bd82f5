//! The resident lane loop: a full group of `L` scenarios in lockstep runs to its end (or to a
//! given step) with everything per step in the lanes — state, sines, the laws, their 7 × 7
//! tables, the metrics — and its [`Simulation`]s touched only to sample, to call a general fuzzy
//! system, and when a lane ends or pauses.
//!
//! [`run_lanes`](super::run_lanes) takes this path for a group whose lanes share the control
//! period, the number of steps, one substep and the disturbance waves, and whose metrics are all
//! on or all off; any other group takes the general step ([`Group::step`]). The lanes may run
//! different laws (each law's term is computed for all lanes and each lane takes its own) and
//! tables of their own ([`TableLanes`] holds them across the lanes). Same bits: each expression
//! is the scalar one over [`Lanes`], in the scalar order; general systems and their memories are
//! the scalar calls, lane by lane.
use nalgebra::Vector3;

use super::{cmul, get3, matvec, rk4, set3, waves_shared, Group, JointTrigLanes, LaneState, V};
use crate::control::{AnyController, ControlOutput};
use crate::fuzzy::table::TableLanes;
use crate::fuzzy::PaperTable;
use crate::lane::{Lanes, Mask};
use crate::metrics::MetricsAccumulator;
use crate::model::trig::JointTrig;
use crate::model::State;
use crate::reference::{RefSample, Reference};
use crate::sim::{Outcome, Sample, Simulation};

/// A lane's law in a resident group.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Law {
    Ctc,
    Smc,
    Fsmc,
    Rasmc,
}

impl Law {
    const ALL: [Law; 4] = [Law::Ctc, Law::Smc, Law::Fsmc, Law::Rasmc];

    fn of(c: &AnyController) -> Law {
        match c {
            AnyController::Ctc(_) => Law::Ctc,
            AnyController::Smc(_) => Law::Smc,
            AnyController::Fsmc(_) => Law::Fsmc,
            AnyController::Rasmc(_) => Law::Rasmc,
        }
    }
}

/// Whether `run_lanes` may run the group (every slot filled with `sims[slot]`) resident.
pub(super) fn eligible<const L: usize>(g: &Group<L>, sims: &[impl core::borrow::Borrow<Simulation>]) -> bool {
    let Some(first) = g.slot[0] else { return false };
    let a: &Simulation = sims[first].borrow();
    let m = &a.metrics;
    (1..L).all(|l| g.same_waves[l] == Some(0))
        && g.slot.iter().all(|s| {
            s.is_some_and(|i| {
                let b: &Simulation = sims[i].borrow();
                let n = &b.metrics;
                b.k == a.k
                    && b.n_steps == a.n_steps
                    && b.cfg.substeps == 1
                    && b.cfg.dt.to_bits() == a.cfg.dt.to_bits()
                    && b.end_time().to_bits() == a.end_time().to_bits()
                    && b.cfg.max_abs_q.to_bits() == a.cfg.max_abs_q.to_bits()
                    && b.cfg.max_abs_qd.to_bits() == a.cfg.max_abs_qd.to_bits()
                    && n.on == m.on
                    && (!m.on
                        || (n.prev.map(|p| p.0.to_bits()) == m.prev.map(|p| p.0.to_bits())
                            && n.prev_u.is_some() == m.prev_u.is_some()
                            && n.n_u == m.n_u
                            && n.grid_every == m.grid_every))
            })
        })
}

/// [`MetricsAccumulator`] across the lanes (what varies per lane; the rest is shared in lockstep).
struct MetricsLanes<const L: usize> {
    on: bool,
    grid_every: usize,
    /// The next multiple of `grid_every` (the steps come one by one: a count, not a division).
    next_grid: usize,
    prev_t: Option<f64>,
    prev_a: V<L>,
    prev_u: Option<V<L>>,
    n_u: usize,
    iae: V<L>,
    itae: V<L>,
    ise: V<L>,
    iae_sum: V<L>,
    itae_sum: V<L>,
    max_abs_e: V<L>,
    u2: V<L>,
    tv: V<L>,
}

fn abs3<const L: usize>(v: &V<L>) -> V<L> {
    Vector3::new(v[0].abs(), v[1].abs(), v[2].abs())
}

fn scale<const L: usize>(v: V<L>, s: f64) -> V<L> {
    v * Lanes::splat(s)
}

impl<const L: usize> MetricsLanes<L> {
    fn load(sims: &[&Simulation; L], k: usize) -> Self {
        let z = Lanes::splat(0.0);
        let zv = Vector3::new(z, z, z);
        let m0 = &sims[0].metrics;
        let mut out = MetricsLanes {
            on: m0.on,
            grid_every: m0.grid_every,
            next_grid: k.div_ceil(m0.grid_every) * m0.grid_every,
            prev_t: m0.prev.map(|p| p.0),
            prev_a: zv,
            prev_u: m0.prev_u.map(|_| zv),
            n_u: m0.n_u,
            iae: zv,
            itae: zv,
            ise: zv,
            iae_sum: zv,
            itae_sum: zv,
            max_abs_e: zv,
            u2: zv,
            tv: zv,
        };
        for (l, sim) in sims.iter().enumerate() {
            let m = &sim.metrics;
            if let Some((_, a)) = m.prev {
                set3(&mut out.prev_a, l, &a);
            }
            if let (Some(p), Some(u)) = (out.prev_u.as_mut(), m.prev_u) {
                set3(p, l, &u);
            }
            for (dst, src) in [
                (&mut out.iae, &m.iae),
                (&mut out.itae, &m.itae),
                (&mut out.ise, &m.ise),
                (&mut out.iae_sum, &m.iae_sum),
                (&mut out.itae_sum, &m.itae_sum),
                (&mut out.max_abs_e, &m.max_abs_e),
                (&mut out.u2, &m.u2),
                (&mut out.tv, &m.tv),
            ] {
                set3(dst, l, src);
            }
        }
        out
    }

    /// Lane `l`'s accumulator back into `m`.
    fn store(&self, l: usize, m: &mut MetricsAccumulator) {
        if !self.on {
            return;
        }
        m.prev = self.prev_t.map(|t| (t, get3(&self.prev_a, l)));
        m.prev_u = self.prev_u.map(|u| get3(&u, l));
        m.n_u = self.n_u;
        m.iae = get3(&self.iae, l);
        m.itae = get3(&self.itae, l);
        m.ise = get3(&self.ise, l);
        m.iae_sum = get3(&self.iae_sum, l);
        m.itae_sum = get3(&self.itae_sum, l);
        m.max_abs_e = get3(&self.max_abs_e, l);
        m.u2 = get3(&self.u2, l);
        m.tv = get3(&self.tv, l);
    }

    /// `MetricsAccumulator::push_error`.
    #[inline(always)]
    fn push_error(&mut self, k: usize, t: f64, e: &V<L>) {
        if !self.on {
            return;
        }
        let a = abs3(e);
        if let Some(t0) = self.prev_t {
            let a0 = self.prev_a;
            let h2 = 0.5 * (t - t0);
            self.iae += scale(a0 + a, h2);
            self.itae += scale(scale(a0, t0) + scale(a, t), h2);
            self.ise += scale(cmul(&a0, &a0) + cmul(&a, &a), h2);
        }
        // `k.is_multiple_of(grid_every)`, for the k that follows the last one pushed.
        if k == self.next_grid {
            self.next_grid += self.grid_every;
            self.iae_sum += a;
            self.itae_sum += scale(a, t);
        }
        // `Matrix::sup`: `f64::max` per component.
        let m = |i: usize| Lanes(core::array::from_fn(|l| self.max_abs_e[i].0[l].max(a[i].0[l])));
        self.max_abs_e = Vector3::new(m(0), m(1), m(2));
        self.prev_t = Some(t);
        self.prev_a = a;
    }

    /// `MetricsAccumulator::push_torque`.
    #[inline(always)]
    fn push_torque(&mut self, u: &V<L>) {
        if !self.on {
            return;
        }
        self.u2 += cmul(u, u);
        if let Some(p) = self.prev_u {
            self.tv += abs3(&(u - p));
        }
        self.prev_u = Some(*u);
        self.n_u += 1;
    }
}

/// RASMC's tables, as [`Rasmc::tables`](crate::control::Rasmc) gives them.
type RasmcTables<'a> = (Option<&'a PaperTable>, Option<&'a PaperTable>, bool);

/// The tables of a RASMC lane whose supervisors are fixed or tables (`None` otherwise).
fn rasmc_tables(sim: &Simulation) -> Option<RasmcTables<'_>> {
    match &sim.controller {
        AnyController::Rasmc(ra) => ra.tables(),
        _ => None,
    }
}

/// The table of an FSMC lane without a general system (`None` otherwise).
fn fsmc_table(sim: &Simulation) -> Option<&PaperTable> {
    match &sim.controller {
        AnyController::Fsmc(f) => f.table_parts().map(|p| p.0),
        _ => None,
    }
}

/// Each lane's table where it has one, a stand-in (the first one found, its value never used)
/// where not, across the lanes, and the mask of the lanes that have one; `None` when no lane has one.
fn lane_tables<const L: usize>(found: [Option<&PaperTable>; L]) -> Option<(TableLanes<7, 7, L>, Mask<L>)> {
    let first = found.iter().flatten().next().copied()?;
    let tabs = core::array::from_fn(|l| found[l].unwrap_or(first));
    Some((TableLanes::new(&tabs), Mask::from_bools(&found.map(|f| f.is_some()))))
}

/// Lanes whose `|v_i| ≤ lim_i` for every joint `i` (false for NaN).
#[inline(always)]
fn within<const L: usize>(v: &V<L>, lim: Lanes<L>) -> Mask<L> {
    v[0].abs().le(lim).and(v[1].abs().le(lim)).and(v[2].abs().le(lim))
}

/// Runs the group (see [`eligible`]) until every lane has ended or reached step `stop`, as
/// `Group::step` would step by step; each lane's simulation is left as the scalar loop leaves it
/// there (ended, or paused at `stop` with all it carries to the next step).
#[inline(always)]
pub(super) fn run<const L: usize, S: core::borrow::BorrowMut<Simulation>>(
    g: &mut Group<L>,
    sims: &mut [S],
    stop: usize,
    observe: &mut impl FnMut(usize, &Sample),
) {
    // One reference for all (a Monte-Carlo batch): sampled once a step, a separate instance.
    if (1..L).all(|l| g.same_ref[l] == Some(0)) {
        run_with::<L, true, S>(g, sims, stop, observe)
    } else {
        run_with::<L, false, S>(g, sims, stop, observe)
    }
}

#[inline(always)]
fn run_with<const L: usize, const ONE_REF: bool, S: core::borrow::BorrowMut<Simulation>>(
    g: &mut Group<L>,
    sims: &mut [S],
    stop: usize,
    observe: &mut impl FnMut(usize, &Sample),
) {
    let slot: [usize; L] = core::array::from_fn(|l| g.slot[l].unwrap_or(0));
    let c = Lanes::<L>::splat;
    let z = c(0.0);
    let zv = Vector3::new(z, z, z);
    let splat3 = |v: &Vector3<f64>| Vector3::new(c(v[0]), c(v[1]), c(v[2]));

    // Load: state, sines, the law's constants, the metrics.
    let (mut x, mut trig) = (LaneState { q: zv, qd: zv }, JointTrigLanes { sin: [z; 3], cos: [z; 3] });
    let (mut k_fixed, mut lam_fixed, mut h_gamma, mut d_est) = (zv, zv, zv, zv);
    let mut tuned = [false; L];
    // RASMC lanes whose tuned supervisors are general systems: the scalar call, lane by lane.
    let mut general = [false; L];
    // Every tuned lane's supervisors are two tables that fire alike (one cell per joint).
    let mut pair_all = true;
    // FSMC: 1/Ns, 1/Nṡ, the control period and the last surface, for the lanes; `fsmc_tables`
    // when no lane has a general system (else each lane's `fuzzy_part`).
    let (mut inv_ns, mut inv_nsd, mut fdt, mut s_prev) = (z, z, c(1.0), zv);
    let mut has_prev = [false; L];
    let mut fsmc_tables = true;
    let mut onset = z;
    // Each lane's log period and its next logged step (a count, not a division per step).
    let (mut every, mut next_log) = ([1usize; L], [0usize; L]);
    let (laws, k0, n, dt, t_end, lim_q, lim_qd, mut metrics) = {
        let all: [&Simulation; L] = core::array::from_fn(|l| sims[slot[l]].borrow());
        for (l, sim) in all.iter().enumerate() {
            set3(&mut x.q, l, &sim.state.q);
            set3(&mut x.qd, l, &sim.state.qd);
            trig.set(l, &sim.trig);
            onset.0[l] = sim.plant.onset_threshold(sim.cfg.dt);
            every[l] = sim.cfg.log_every as usize;
            next_log[l] = sim.k.div_ceil(every[l]) * every[l];
            match &sim.controller {
                AnyController::Ctc(ct) => {
                    set3(&mut k_fixed, l, ct.gain());
                    set3(&mut lam_fixed, l, ct.slope());
                }
                AnyController::Smc(sm) => {
                    set3(&mut k_fixed, l, sm.hitting_gain());
                    set3(&mut lam_fixed, l, sm.slope());
                }
                AnyController::Fsmc(f) => {
                    set3(&mut k_fixed, l, f.gain());
                    set3(&mut lam_fixed, l, f.slope());
                    match f.table_parts() {
                        Some((_, a, b, h, p)) => {
                            (inv_ns.0[l], inv_nsd.0[l], fdt.0[l]) = (a, b, h);
                            if let Some(p) = p {
                                set3(&mut s_prev, l, &p);
                                has_prev[l] = true;
                            }
                        }
                        None => fsmc_tables = false,
                    }
                }
                AnyController::Rasmc(ra) => {
                    let (k, lam) = ra.fixed_gains();
                    tuned[l] = k.is_none() || lam.is_none();
                    match ra.tables() {
                        None => general[l] = tuned[l],
                        Some((kt, lt, shared)) => {
                            pair_all &= !tuned[l] || (kt.is_some() && lt.is_some() && shared)
                        }
                    }
                    set3(&mut k_fixed, l, k.unwrap_or(&Vector3::zeros()));
                    set3(&mut lam_fixed, l, lam.unwrap_or(&Vector3::zeros()));
                    set3(&mut h_gamma, l, ra.h_gamma());
                    set3(&mut d_est, l, ra.d_est());
                }
            }
        }
        let a = all[0];
        (
            all.map(|sim| Law::of(&sim.controller)),
            a.k,
            a.n_steps,
            a.cfg.dt,
            a.end_time(),
            c(a.cfg.max_abs_q),
            c(a.cfg.max_abs_qd),
            MetricsLanes::load(&all, a.k),
        )
    };
    let any_general = general.iter().any(|&t| t);
    let any_table = (0..L).any(|l| tuned[l] && !general[l]);
    // The tables across the lanes: RASMC's gains and slopes, FSMC's fuzzy parts.
    let (gains, slopes, fsmc_tabs) = {
        let all: [&Simulation; L] = core::array::from_fn(|l| sims[slot[l]].borrow());
        let found: [Option<RasmcTables<'_>>; L] =
            core::array::from_fn(|l| if tuned[l] && !general[l] { rasmc_tables(all[l]) } else { None });
        (
            lane_tables(found.map(|f| f.and_then(|t| t.0))),
            lane_tables(found.map(|f| f.and_then(|t| t.1))),
            // Only when every FSMC lane has its table (else each lane's `fuzzy_part`).
            if fsmc_tables { lane_tables(all.map(fsmc_table)).map(|t| t.0) } else { None },
        )
    };
    // The lanes of each law (`None` where no lane has it); one law for all: no blends.
    let of_law = Law::ALL.map(|w| laws.contains(&w).then(|| Mask::from_bools(&laws.map(|x| x == w))));
    let one_law = of_law.iter().flatten().count() == 1;
    // The FSMC lanes hold `ṡ`'s last surface only on the table path.
    let fsmc_lanes = fsmc_tabs.is_some();
    // Each lane's reference sample; with one reference for all, lane 0's only.
    let mut r: [RefSample<3>; L] = core::array::from_fn(|l| sims[slot[l]].borrow().r_now);
    let lanes3 = |r: &[RefSample<3>; L], f: fn(&RefSample<3>) -> &Vector3<f64>| {
        if ONE_REF {
            splat3(f(&r[0]))
        } else {
            let mut v = zv;
            for (l, rl) in r.iter().enumerate() {
                set3(&mut v, l, f(rl));
            }
            v
        }
    };
    let at = |l: usize| if ONE_REF { 0 } else { l };

    // A lane that has ended: its simulation has taken its values (`store`).
    let mut ended = [false; L];
    let mut k = k0;
    let last = n.min(stop);
    while k < last && !ended.iter().all(|&e| e) {
        let t = k as f64 * dt;
        let (rq, rqd, rqdd) = (lanes3(&r, |r| &r.q), lanes3(&r, |r| &r.qd), lanes3(&r, |r| &r.qdd));
        let e = x.q - rq;
        let ed = x.qd - rqd;
        let (mut kv, mut lam) = (k_fixed, lam_fixed);
        if any_general {
            for l in 0..L {
                if general[l] && !ended[l] {
                    if let AnyController::Rasmc(ra) = &mut sims[slot[l]].borrow_mut().controller {
                        // `gains` reads `x.q − r.q` and `x.qd − r.qd`: these very `e`, `ė`.
                        let (kl, ll) = ra.gains_at(&get3(&e, l), &get3(&ed, l));
                        set3(&mut kv, l, &kl);
                        set3(&mut lam, l, &ll);
                    }
                }
            }
        }
        if any_table {
            // `gains_at` on the tables, for all lanes at once (ended lanes compute unused values).
            for i in 0..3 {
                match (&gains, &slopes) {
                    (Some((kt, km)), Some((lt, lm))) if pair_all => {
                        let (a, b) = kt.evaluate_pair(lt, e[i], ed[i]);
                        kv[i] = Lanes::select(*km, a, kv[i]);
                        lam[i] = Lanes::select(*lm, b, lam[i]);
                    }
                    _ => {
                        if let Some((kt, km)) = &gains {
                            kv[i] = Lanes::select(*km, kt.evaluate(e[i], ed[i]), kv[i]);
                        }
                        if let Some((lt, lm)) = &slopes {
                            lam[i] = Lanes::select(*lm, lt.evaluate(e[i], ed[i]), lam[i]);
                        }
                    }
                }
            }
        }
        // SurfaceTerms::with_trig and each law's `finish`.
        let s = ed + cmul(&lam, &e);
        let (b, nn) = g.nominal.dynamics_terms_trig(&trig, &x.qd);
        let ueq = matvec(&b, &(rqdd - cmul(&lam, &ed))) + nn;
        let d_before = d_est;
        let mut reach = zv;
        for (law, lanes) in Law::ALL.into_iter().zip(of_law) {
            let Some(lanes) = lanes else { continue };
            let r = match law {
                Law::Ctc => -matvec(&b, &cmul(&kv, &s)),
                Law::Smc => {
                    let sg = Vector3::new(s[0].sign(), s[1].sign(), s[2].sign());
                    -cmul(&kv, &sg)
                }
                Law::Rasmc => {
                    let reach = -matvec(&b, &(cmul(&kv, &s) + d_est));
                    d_est += cmul(&h_gamma, &s);
                    reach
                }
                Law::Fsmc => {
                    let mut uf = zv;
                    match &fsmc_tabs {
                        // `Fsmc::fuzzy_part` for all lanes at once: `ṡ` by the backward difference
                        // (zero at the first step), the scaled inputs, the table.
                        Some(tabs) => {
                            let first = Mask::from_bools(&has_prev.map(|h| !h));
                            for i in 0..3 {
                                let sd = Lanes::select(first, z, (s[i] - s_prev[i]) / fdt);
                                uf[i] = tabs.evaluate(s[i] * inv_ns, sd * inv_nsd);
                            }
                            s_prev = s;
                            has_prev = [true; L];
                        }
                        // General systems among the lanes: each lane's `fuzzy_part` (table or
                        // system, `ṡ`).
                        None => {
                            for l in 0..L {
                                if ended[l] {
                                    continue;
                                }
                                if let AnyController::Fsmc(f) = &mut sims[slot[l]].borrow_mut().controller {
                                    set3(&mut uf, l, &f.fuzzy_part(&get3(&s, l)));
                                }
                            }
                        }
                    }
                    -cmul(&kv, &uf)
                }
            };
            // A group of several laws: each lane takes its own law's term (each computed for all).
            reach = if one_law { r } else { r.zip_map(&reach, |a, b| Lanes::select(lanes, a, b)) };
        }
        let u = ueq + reach;
        metrics.push_error(k, t, &e);
        // A lane whose torque is not finite ends here, after its error is recorded.
        let finite = within(&u, c(f64::MAX));
        let mut stopped = [false; L];
        {
            // The control of lane `l` as the scalar law returns it.
            let control = |l: usize| ControlOutput {
                u: get3(&u, l),
                s: get3(&s, l),
                ueq: get3(&ueq, l),
                reach: get3(&reach, l),
                k: get3(&kv, l),
                lam: get3(&lam, l),
                d_est: if laws[l] == Law::Rasmc { get3(&d_before, l) } else { Vector3::zeros() },
            };
            for l in 0..L {
                let (bad, logged) = (finite.0[l] == 0, k == next_log[l]);
                if logged {
                    next_log[l] += every[l];
                }
                if ended[l] || !(bad || logged) {
                    continue;
                }
                let smp = Sample {
                    k,
                    t,
                    state: State { q: get3(&x.q, l), qd: get3(&x.qd, l) },
                    reference: r[at(l)],
                    e: get3(&e, l),
                    control: control(l),
                };
                if bad {
                    let joint = smp.control.u.iter().position(|v| !v.is_finite()).unwrap_or(0);
                    let sim: &mut Simulation = sims[slot[l]].borrow_mut();
                    sim.outcome = Outcome::Diverged { t, joint };
                    store(
                        sim,
                        l,
                        &metrics,
                        &d_est,
                        fsmc_lanes.then_some(&s_prev),
                        k,
                        &smp.state,
                        &trig,
                        &r[at(l)],
                    );
                    stopped[l] = true;
                }
                if logged {
                    observe(slot[l], &smp);
                }
            }
        }
        end_lanes(&stopped, &mut ended, &mut x, &mut trig);
        metrics.push_torque(&u);

        // The plant.
        let active: [bool; L] = core::array::from_fn(|l| t >= onset.0[l]);
        for l in 0..L {
            if g.plant.arm_after[l] != Some(active[l]) {
                g.plant.arm.set(l, sims[slot[l]].borrow().plant.arm(active[l]));
                g.plant.arm_after[l] = Some(active[l]);
            }
        }
        // One disturbance family: the first lane's table serves all (the tables are alike, and
        // the first one is advanced every step, even after its lane has ended).
        let lead = &mut sims[slot[0]].borrow_mut().waves;
        let _ = lead.refresh_anchor(t);
        let w = waves_shared(lead, t);
        let tau_d = g.waves.stages_shared(&w, Mask::from_bools(&active));
        x = rk4(&g.plant, g.hs, &x, &trig, &u, &tau_d);

        // The new state; bounds, then the end (the scalar order).
        k += 1;
        let t1 = if k == n { t_end } else { k as f64 * dt };
        trig = JointTrigLanes::new(&x.q);
        if ONE_REF {
            r[0] = sims[slot[0]].borrow().reference.sample(t1);
        } else {
            for l in 0..L {
                // An equal reference at the same time: the same bits (`Group::relink`).
                r[l] = match g.same_ref[l] {
                    Some(m) => r[m],
                    None => sims[slot[l]].borrow().reference.sample(t1),
                };
            }
        }
        let inside = within(&x.q, lim_q).and(within(&x.qd, lim_qd));
        let mut stopped = [false; L];
        for l in 0..L {
            if ended[l] || inside.0[l] != 0 {
                continue;
            }
            let sim: &mut Simulation = sims[slot[l]].borrow_mut();
            let xl = State { q: get3(&x.q, l), qd: get3(&x.qd, l) };
            let joint = sim.cfg.out_of_bounds(&xl).unwrap_or(0);
            sim.outcome = Outcome::Diverged { t: t1, joint };
            store(sim, l, &metrics, &d_est, fsmc_lanes.then_some(&s_prev), k, &xl, &trig, &r[at(l)]);
            stopped[l] = true;
        }
        end_lanes(&stopped, &mut ended, &mut x, &mut trig);
        if k == n {
            metrics.push_error(k, t1, &(x.q - lanes3(&r, |r| &r.q)));
            for l in 0..L {
                if ended[l] {
                    continue;
                }
                let sim: &mut Simulation = sims[slot[l]].borrow_mut();
                sim.outcome = Outcome::Completed;
                let xl = State { q: get3(&x.q, l), qd: get3(&x.qd, l) };
                store(sim, l, &metrics, &d_est, fsmc_lanes.then_some(&s_prev), k, &xl, &trig, &r[at(l)]);
                ended[l] = true;
            }
        }
    }
    // Paused at `stop`: the running lanes' values go back into their simulations, as at an end
    // (the outcome stays `Running`). After at least one step only: FSMC's last surface is then
    // set in every lane.
    if k > k0 && k < n {
        for l in 0..L {
            if ended[l] {
                continue;
            }
            let sim: &mut Simulation = sims[slot[l]].borrow_mut();
            let xl = State { q: get3(&x.q, l), qd: get3(&x.qd, l) };
            store(sim, l, &metrics, &d_est, fsmc_lanes.then_some(&s_prev), k, &xl, &trig, &r[at(l)]);
        }
    }
}

/// Marks the `stopped` lanes ended and puts benign values (zero state) in them, which nothing reads.
fn end_lanes<const L: usize>(
    stopped: &[bool; L],
    ended: &mut [bool; L],
    x: &mut LaneState<L>,
    trig: &mut JointTrigLanes<L>,
) {
    if !stopped.iter().any(|&s| s) {
        return;
    }
    let zero_trig = JointTrig::new(&Vector3::zeros());
    for l in 0..L {
        if stopped[l] {
            ended[l] = true;
            set3(&mut x.q, l, &Vector3::zeros());
            set3(&mut x.qd, l, &Vector3::zeros());
            trig.set(l, &zero_trig);
        }
    }
}

/// An ended (or paused) lane's values into its simulation: what the scalar step leaves.
#[allow(clippy::too_many_arguments)]
fn store<const L: usize>(
    sim: &mut Simulation,
    l: usize,
    metrics: &MetricsLanes<L>,
    d_est: &V<L>,
    s_prev: Option<&V<L>>,
    k: usize,
    x: &State<3>,
    trig: &JointTrigLanes<L>,
    r: &RefSample<3>,
) {
    sim.k = k;
    sim.state = *x;
    sim.trig = trig.get(l);
    sim.r_now = *r;
    metrics.store(l, &mut sim.metrics);
    match &mut sim.controller {
        AnyController::Rasmc(ra) => ra.set_d_est(get3(d_est, l)),
        AnyController::Fsmc(f) => {
            if let Some(p) = s_prev {
                f.set_prev_s(get3(p, l));
            }
        }
        _ => {}
    }
}
