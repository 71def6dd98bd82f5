//! The lane-batched closed loop: `L` independent [`Simulation`]s advance together, their
//! arithmetic-heavy parts — the nominal model and sliding surface of every law, and the true
//! plant's four RK4 stages (model, friction, the 3 × 3 solve, the stage sines and cosines) — as
//! structure-of-arrays [`Lanes`] arithmetic the compiler vectorises.
//!
//! **Same bits.** Each lane performs exactly the IEEE operations, in exactly the order, of
//! [`Simulation::step`] for its scenario: the lane functions below are the scalar ones written
//! over [`Lanes`] expression for expression (nalgebra's generic matrix products run the same
//! loops for either scalar), and everything else — the laws' own terms (fuzzy supervisors, sign,
//! the estimator), τd, the reference, the joint `sin_cos`, the metrics, divergence — is the scalar
//! code itself, called per lane. A result therefore does not depend on which lanes, which batch or
//! which thread a scenario ran in.
//!
//! A full group of scenarios in lockstep (one `dt`, duration and disturbance family, one
//! substep) runs *resident* instead (`resident`): its state, sines, the laws' terms, tables and
//! estimator and the metrics stay in the lanes for the whole run, and each [`Simulation`] is
//! touched only to sample, to call a general fuzzy system, and when its lane ends. Same bits
//! again, by the same rule.
//!
//! Two faces: [`run_lanes`] runs a whole batch to its end (a lane whose run ends takes the next
//! scenario), and [`LaneGroup`] steps up to `L` simulations one control period at a time, each
//! with its [`Drive`] — the law, an external torque, the law plus a residual, or idle — for
//! callers that choose the torque every period (a vector environment).
//!
//! Scenarios in a group may differ in anything: controller kind, gains, plant, reference, initial
//! state, `dt`, `substeps`, duration. A lane whose run ends (completed or diverged) takes the next
//! scenario at once; a diverging lane stops on its own and its NaNs never reach another lane.
mod resident;

use core::borrow::{Borrow, BorrowMut};

use nalgebra::{Matrix3, Vector3};

use super::{Outcome, Sample, Simulation};
use crate::control::surface::SurfaceTerms;
use crate::control::{AnyController, ControlOutput};
use crate::lane::{Lanes, Mask};
use crate::math;
use crate::model::arm::Arm;
use crate::model::plant::WaveTable;
use crate::model::trig::{JointTrig, SMALL_ANGLE};
use crate::model::State;
use crate::reference::{RefSample, Reference};

type V<const L: usize> = Vector3<Lanes<L>>;
type M<const L: usize> = Matrix3<Lanes<L>>;

/// An [`Arm`]'s coefficients, one model per lane.
#[derive(Debug, Clone, Copy)]
struct ArmLanes<const L: usize> {
    p11: Lanes<L>,
    p22: Lanes<L>,
    p33: Lanes<L>,
    p12: Lanes<L>,
    p13: Lanes<L>,
    p23: Lanes<L>,
    gq1: Lanes<L>,
    gq2: Lanes<L>,
    gq3: Lanes<L>,
    b11c: Lanes<L>,
    b12c: Lanes<L>,
    b13c: Lanes<L>,
    b22c: Lanes<L>,
    b23c: Lanes<L>,
    b33c: Lanes<L>,
}

/// The model's sines and cosines (`Trig` of `model::arm`), per lane.
#[derive(Debug, Clone, Copy)]
struct TrigLanes<const L: usize> {
    c1: Lanes<L>,
    s2: Lanes<L>,
    c2: Lanes<L>,
    s3: Lanes<L>,
    c3: Lanes<L>,
    s23: Lanes<L>,
    c23: Lanes<L>,
    c12: Lanes<L>,
    c123: Lanes<L>,
}

/// [`JointTrig`] per lane.
#[derive(Debug, Clone, Copy)]
struct JointTrigLanes<const L: usize> {
    sin: [Lanes<L>; 3],
    cos: [Lanes<L>; 3],
}

impl<const L: usize> JointTrigLanes<L> {
    /// [`JointTrig::new`] of every lane at once (libm's bits in each, [`Lanes::sin_cos`]).
    #[inline(always)]
    fn new(q: &V<L>) -> Self {
        let [(s0, c0), (s1, c1), (s2, c2)] = [q[0].sin_cos(), q[1].sin_cos(), q[2].sin_cos()];
        JointTrigLanes { sin: [s0, s1, s2], cos: [c0, c1, c2] }
    }

    /// Lane `l`'s.
    #[inline(always)]
    fn get(&self, l: usize) -> JointTrig<3> {
        JointTrig { sin: self.sin.map(|s| s.0[l]), cos: self.cos.map(|c| c.0[l]) }
    }

    fn set(&mut self, l: usize, t: &JointTrig<3>) {
        for i in 0..3 {
            self.sin[i].0[l] = t.sin[i];
            self.cos[i].0[l] = t.cos[i];
        }
    }

    /// [`JointTrig::advanced`] per lane; a lane whose move is not small is evaluated directly.
    #[inline(always)]
    fn advanced(&self, q_new: &V<L>, dq: &V<L>) -> Self {
        let mut t = *self;
        for i in 0..3 {
            let d = dq[i];
            let (sd, cm1) = sin_cos_small(d);
            let (s, c) = (self.sin[i], self.cos[i]);
            t.sin[i] = s + (s * cm1 + c * sd);
            t.cos[i] = c + (c * cm1 - s * sd);
            // `!(|d| <= small)`, as the scalar test, so NaN takes the direct path too.
            if !all_small(&d) {
                direct(&d, &q_new[i], &mut t.sin[i], &mut t.cos[i]);
            }
        }
        t
    }
}

/// True when every lane's `|d| ≤ SMALL_ANGLE` (false for NaN), i.e. no lane needs `sin_cos`.
#[inline(always)]
fn all_small<const L: usize>(d: &Lanes<L>) -> bool {
    d.abs().le(Lanes::splat(SMALL_ANGLE)).all()
}

/// The rare lanes whose move is not small: `sin_cos(arg)` directly (kept out of the hot loop, so
/// the vector registers need not be saved around a call there).
#[cold]
#[inline(never)]
fn direct<const L: usize>(d: &Lanes<L>, arg: &Lanes<L>, s: &mut Lanes<L>, c: &mut Lanes<L>) {
    for l in 0..L {
        // Not `|d| <= small`, as the scalar test: NaN takes this path too.
        let small = d.0[l].abs() <= SMALL_ANGLE;
        if !small {
            (s.0[l], c.0[l]) = math::sin_cos(arg.0[l]);
        }
    }
}

/// [`sin_cos_small`](crate::model::trig::sin_cos_small) per lane.
#[inline(always)]
fn sin_cos_small<const L: usize>(d: Lanes<L>) -> (Lanes<L>, Lanes<L>) {
    let c = Lanes::<L>::splat;
    let d2 = d * d;
    let s = d + d * d2 * (c(-1.0 / 6.0) + d2 * c(1.0 / 120.0));
    let cm1 = d2 * (c(-0.5) + d2 * (c(1.0 / 24.0) + d2 * c(-1.0 / 720.0)));
    (s, cm1)
}

impl<const L: usize> TrigLanes<L> {
    #[inline(always)]
    fn new(j: &JointTrigLanes<L>) -> Self {
        let [s1, s2, s3] = j.sin;
        let [c1, c2, c3] = j.cos;
        let s23 = s2 * c3 + c2 * s3;
        let c23 = c2 * c3 - s2 * s3;
        let s12 = s1 * c2 + c1 * s2;
        let c12 = c1 * c2 - s1 * s2;
        let c123 = c12 * c3 - s12 * s3;
        TrigLanes { c1, s2, c2, s3, c3, s23, c23, c12, c123 }
    }
}

impl<const L: usize> ArmLanes<L> {
    fn zero() -> Self {
        let z = Lanes::splat(0.0);
        ArmLanes {
            p11: z,
            p22: z,
            p33: z,
            p12: z,
            p13: z,
            p23: z,
            gq1: z,
            gq2: z,
            gq3: z,
            b11c: z,
            b12c: z,
            b13c: z,
            b22c: z,
            b23c: z,
            b33c: z,
        }
    }

    fn set(&mut self, l: usize, arm: &Arm) {
        let c = arm.coefficients();
        let fields = [
            &mut self.p11,
            &mut self.p22,
            &mut self.p33,
            &mut self.p12,
            &mut self.p13,
            &mut self.p23,
            &mut self.gq1,
            &mut self.gq2,
            &mut self.gq3,
            &mut self.b11c,
            &mut self.b12c,
            &mut self.b13c,
            &mut self.b22c,
            &mut self.b23c,
            &mut self.b33c,
        ];
        for (f, v) in fields.into_iter().zip(c) {
            f.0[l] = v;
        }
    }

    /// `Arm::mass_matrix_trig`.
    #[inline(always)]
    fn mass_matrix_trig(&self, t: &TrigLanes<L>) -> M<L> {
        let two = Lanes::splat(2.0);
        let b11 = self.b11c + two * (self.p12 * t.c2 + self.p13 * t.c23 + self.p23 * t.c3);
        let b12 = self.b12c + self.p12 * t.c2 + self.p13 * t.c23 + two * self.p23 * t.c3;
        let b13 = self.b13c + self.p13 * t.c23 + self.p23 * t.c3;
        let b22 = self.b22c + two * self.p23 * t.c3;
        let b23 = self.b23c + self.p23 * t.c3;
        Matrix3::new(b11, b12, b13, b12, b22, b23, b13, b23, self.b33c)
    }

    /// `Arm::gravity_trig`.
    #[inline(always)]
    fn gravity_trig(&self, t: &TrigLanes<L>) -> V<L> {
        let g3 = self.gq3 * t.c123;
        let g2 = self.gq2 * t.c12 + g3;
        Vector3::new(self.gq1 * t.c1 + g2, g2, g3)
    }

    /// [`Arm::dynamics_terms_trig`].
    #[inline(always)]
    fn dynamics_terms_trig(&self, trig: &JointTrigLanes<L>, qd: &V<L>) -> (M<L>, V<L>) {
        let t = TrigLanes::new(trig);
        let b = self.mass_matrix_trig(&t);
        let w1 = qd[0];
        let w2 = w1 + qd[1];
        let w3 = w2 + qd[2];
        let (w1s, w2s, w3s) = (w1 * w1, w2 * w2, w3 * w3);
        let a12 = self.p12 * t.s2;
        let a13 = self.p13 * t.s23;
        let a23 = self.p23 * t.s3;
        let h1 = -(a12 * w2s + a13 * w3s);
        let h2 = a12 * w1s - a23 * w3s;
        let h3 = a13 * w1s + a23 * w2s;
        let g = self.gravity_trig(&t);
        let h23 = h2 + h3;
        (b, Vector3::new(h1 + h23 + g[0], h23 + g[1], h3 + g[2]))
    }
}

/// [`solve_spd3`](crate::model::arm::solve_spd3) per lane, NaN where `B` is not SPD.
#[inline(always)]
fn solve_spd3<const L: usize>(b: &M<L>, r: &V<L>) -> V<L> {
    let (b11, b12, b13) = (b[(0, 0)], b[(0, 1)], b[(0, 2)]);
    let (b22, b23, b33) = (b[(1, 1)], b[(1, 2)], b[(2, 2)]);
    let a11 = b22 * b33 - b23 * b23;
    let a12 = b13 * b23 - b12 * b33;
    let a13 = b12 * b23 - b13 * b22;
    let a22 = b11 * b33 - b13 * b13;
    let a23 = b12 * b13 - b11 * b23;
    let a33 = b11 * b22 - b12 * b12;
    let det = b11 * a11 + b12 * a12 + b13 * a13;
    let inv = Lanes::splat(1.0) / det;
    let (r1, r2, r3) = (r[0], r[1], r[2]);
    let x = Vector3::new(
        (a11 * r1 + a12 * r2 + a13 * r3) * inv,
        (a12 * r1 + a22 * r2 + a23 * r3) * inv,
        (a13 * r1 + a23 * r2 + a33 * r3) * inv,
    );
    let zero = Lanes::splat(0.0);
    let ok = b11.gt(zero).and(a33.gt(zero)).and(det.gt(zero));
    let nan = Lanes::splat(f64::NAN);
    Vector3::new(Lanes::select(ok, x[0], nan), Lanes::select(ok, x[1], nan), Lanes::select(ok, x[2], nan))
}

/// The true plant's per-lane constants that the RK4 stages read.
#[derive(Debug, Clone, Copy)]
struct PlantLanes<const L: usize> {
    /// The rigid arm in force (before or after the link-3 change, per lane).
    arm: ArmLanes<L>,
    /// Which of the two each lane holds (`None`: not loaded yet).
    arm_after: [Option<bool>; L],
    friction_on: Mask<L>,
    viscous: [Lanes<L>; 3],
    coulomb: [Lanes<L>; 3],
}

impl<const L: usize> PlantLanes<L> {
    /// `Plant::friction`.
    #[inline(always)]
    fn friction(&self, qd: &V<L>) -> V<L> {
        let zero = Lanes::splat(0.0);
        let f = |i: usize| {
            let f = self.viscous[i] * qd[i] + self.coulomb[i] * qd[i].sign();
            Lanes::select(self.friction_on, f, zero)
        };
        Vector3::new(f(0), f(1), f(2))
    }

    /// `Plant::acceleration_net_trig`.
    #[inline(always)]
    fn acceleration(&self, x: &LaneState<L>, trig: &JointTrigLanes<L>, tau_net: &V<L>) -> V<L> {
        let (b, n) = self.arm.dynamics_terms_trig(trig, &x.qd);
        let rhs = tau_net - n - self.friction(&x.qd);
        solve_spd3(&b, &rhs)
    }
}

/// The disturbance τd of each lane's plant (`Plant::stage_disturbances` with its `WaveTable`), one
/// phase per joint and wave: a frequency shared by several waves gets the same bits for each, so
/// this equals the table's deduplicated evaluation.
#[derive(Debug, Clone, Copy)]
struct WaveLanes<const L: usize> {
    omega: [[Lanes<L>; 4]; 3],
    anchor_arg: [[Lanes<L>; 4]; 3],
    anchor_sin: [[Lanes<L>; 4]; 3],
    anchor_cos: [[Lanes<L>; 4]; 3],
    /// `(α, β)` per joint, wave and stage.
    coef: [[[(Lanes<L>, Lanes<L>); 3]; 4]; 3],
    offset: [Lanes<L>; 3],
    enabled: [bool; L],
    step_mode: [bool; L],
}

impl<const L: usize> WaveLanes<L> {
    fn zero() -> Self {
        let z = Lanes::splat(0.0);
        WaveLanes {
            omega: [[z; 4]; 3],
            anchor_arg: [[z; 4]; 3],
            anchor_sin: [[z; 4]; 3],
            anchor_cos: [[z; 4]; 3],
            coef: [[[(z, z); 3]; 4]; 3],
            offset: [z; 3],
            enabled: [false; L],
            step_mode: [false; L],
        }
    }

    fn load(&mut self, l: usize, plant: &crate::model::plant::Plant, waves: &WaveTable) {
        let d = &plant.config().disturbance;
        self.enabled[l] = d.enabled;
        self.step_mode[l] = plant.config().onset.mode == crate::model::plant::OnsetMode::Step;
        for j in 0..3 {
            self.offset[j].0[l] = d.offset[j];
            for (k, (_, ab)) in waves.slots()[j].iter().enumerate() {
                for (b, &(a, bb)) in ab.iter().enumerate() {
                    self.coef[j][k][b].0 .0[l] = a;
                    self.coef[j][k][b].1 .0[l] = bb;
                }
            }
        }
        self.refresh(l, waves);
    }

    /// Copies lane `l`'s anchor from its table.
    fn refresh(&mut self, l: usize, waves: &WaveTable) {
        for j in 0..3 {
            for (k, &(i, _)) in waves.slots()[j].iter().enumerate() {
                let (omega, arg, (s, c)) = waves.anchor(i);
                self.omega[j][k].0[l] = omega;
                self.anchor_arg[j][k].0[l] = arg;
                self.anchor_sin[j][k].0[l] = s;
                self.anchor_cos[j][k].0[l] = c;
            }
        }
    }

    /// τd at `t0`, `t0 + h/2`, `t0 + h` per lane (`WaveTable::phases`, `waves`, then
    /// `Plant::stage_disturbances`'s cases).
    #[inline(always)]
    fn stages(&self, t0: Lanes<L>, active: Mask<L>) -> [V<L>; 3] {
        let z = Lanes::splat(0.0);
        let mut out = [Vector3::new(z, z, z); 3];
        for j in 0..3 {
            for k in 0..4 {
                let arg = self.omega[j][k] * t0;
                let d = arg - self.anchor_arg[j][k];
                let (sd, cm1) = sin_cos_small(d);
                let (sa, ca) = (self.anchor_sin[j][k], self.anchor_cos[j][k]);
                let mut s = sa + (sa * cm1 + ca * sd);
                let mut c = ca + (ca * cm1 - sa * sd);
                if !all_small(&d) {
                    direct(&d, &arg, &mut s, &mut c);
                }
                for (o, (a, b)) in out.iter_mut().zip(self.coef[j][k]) {
                    o[j] += a * s + b * c;
                }
            }
        }
        self.cases(out, active)
    }

    /// [`stages`](Self::stages) where every lane has the same waves at the same `t0`: their sums
    /// `w` ([`waves_shared`], evaluated once for the group) in every lane.
    #[inline(always)]
    fn stages_shared(&self, w: &[Vector3<f64>; 3], active: Mask<L>) -> [V<L>; 3] {
        let c = Lanes::<L>::splat;
        self.cases(w.map(|w| Vector3::new(c(w[0]), c(w[1]), c(w[2]))), active)
    }

    /// `Plant::stage_disturbances`'s cases on the wave sums `w`: nothing before an event onset,
    /// waves only before a step onset, the offset once active.
    #[inline(always)]
    fn cases(&self, w: [V<L>; 3], active: Mask<L>) -> [V<L>; 3] {
        let z = Lanes::splat(0.0);
        let on = Mask::from_bools(&self.enabled).and(active.or(Mask::from_bools(&self.step_mode)));
        let offset = [0, 1, 2].map(|j| Lanes::select(active, self.offset[j], z));
        w.map(|w| {
            let v = |j: usize| Lanes::select(on, offset[j] + w[j], z);
            Vector3::new(v(0), v(1), v(2))
        })
    }
}

/// `WaveTable::waves` (the group's shared wave sums at `t0`, `t0 + h/2`, `t0 + h`) with its three
/// stages in the lanes of one vector: per joint and wave, `o_b += α_b s + β_b c` for all `b` at
/// once, the scalar operations in the scalar order.
#[inline(always)]
fn waves_shared(table: &mut WaveTable, t0: f64) -> [Vector3<f64>; 3] {
    let p = table.phases(t0);
    let (slots, ab) = (table.slots(), table.stage_coefficients());
    let mut out = [Vector3::zeros(); 3];
    for j in 0..3 {
        let mut o = Lanes::<4>::splat(0.0);
        for k in 0..4 {
            let (s, c) = p[slots[j][k].0];
            o += Lanes(ab[j][k][0]) * Lanes::splat(s) + Lanes(ab[j][k][1]) * Lanes::splat(c);
        }
        for (b, w) in out.iter_mut().enumerate() {
            w[j] = o.0[b];
        }
    }
    out
}

/// [`State`] per lane.
#[derive(Debug, Clone, Copy)]
struct LaneState<const L: usize> {
    q: V<L>,
    qd: V<L>,
}

/// `sim::rk4` per lane (`h` per lane).
#[inline(always)]
fn rk4<const L: usize>(
    plant: &PlantLanes<L>,
    h: Lanes<L>,
    x: &LaneState<L>,
    trig: &JointTrigLanes<L>,
    u: &V<L>,
    tau_d: &[V<L>; 3],
) -> LaneState<L> {
    let accel = |s: &LaneState<L>, tr: &JointTrigLanes<L>, tau_net: &V<L>| plant.acceleration(s, tr, tau_net);
    let [d1, d23, d4] = tau_d;
    let (u1, u23, u4) = (u - d1, u - d23, u - d4);
    let half = Lanes::splat(0.5) * h;
    let k1v = accel(x, trig, &u1);
    let k1q = x.qd;
    let dq2 = k1q * half;
    let x2 = LaneState { q: x.q + dq2, qd: x.qd + k1v * half };
    let k2v = accel(&x2, &trig.advanced(&x2.q, &dq2), &u23);
    let k2q = x2.qd;
    let dq3 = k2q * half;
    let x3 = LaneState { q: x.q + dq3, qd: x.qd + k2v * half };
    let k3v = accel(&x3, &trig.advanced(&x3.q, &dq3), &u23);
    let k3q = x3.qd;
    let dq4 = k3q * h;
    let x4 = LaneState { q: x.q + dq4, qd: x.qd + k3v * h };
    let k4v = accel(&x4, &trig.advanced(&x4.q, &dq4), &u4);
    let k4q = x4.qd;
    let h6 = h / Lanes::splat(6.0);
    let two = Lanes::splat(2.0);
    LaneState {
        q: x.q + (k1q + (k2q + k3q) * two + k4q) * h6,
        qd: x.qd + (k1v + (k2v + k3v) * two + k4v) * h6,
    }
}

/// `b * v` as nalgebra's matrix–vector product computes it, `(b_i0 v_0 + b_i1 v_1) + b_i2 v_2` (its
/// `gemv` scales column 0, then adds columns 1 and 2; the products by one it forms are exact),
/// written out so that it is inlined into the lane loop.
#[inline(always)]
fn matvec<const L: usize>(b: &M<L>, v: &V<L>) -> V<L> {
    let row = |i: usize| b[(i, 0)] * v[0] + b[(i, 1)] * v[1] + b[(i, 2)] * v[2];
    Vector3::new(row(0), row(1), row(2))
}

/// `a.component_mul(b)` (`a_i b_i`), written out so that it is inlined into the lane loop.
#[inline(always)]
fn cmul<const L: usize>(a: &V<L>, b: &V<L>) -> V<L> {
    Vector3::new(a[0] * b[0], a[1] * b[1], a[2] * b[2])
}

fn set3<const L: usize>(v: &mut V<L>, l: usize, x: &Vector3<f64>) {
    for i in 0..3 {
        v[i].0[l] = x[i];
    }
}

fn get3<const L: usize>(v: &V<L>, l: usize) -> Vector3<f64> {
    Vector3::new(v[0].0[l], v[1].0[l], v[2].0[l])
}

/// What a law computed before its surface: `(K, Λ)` for RASMC (its supervisors), `Λ` otherwise.
#[derive(Debug, Clone, Copy)]
struct Prelude {
    k: Vector3<f64>,
    lam: Vector3<f64>,
}

#[inline(always)]
fn prelude(c: &mut AnyController, x: &State<3>, r: &RefSample<3>) -> Prelude {
    match c {
        AnyController::Rasmc(c) => {
            let (k, lam) = c.gains(x, r);
            Prelude { k, lam }
        }
        AnyController::Smc(c) => Prelude { k: Vector3::zeros(), lam: *c.slope() },
        AnyController::Fsmc(c) => Prelude { k: Vector3::zeros(), lam: *c.slope() },
        AnyController::Ctc(c) => Prelude { k: Vector3::zeros(), lam: *c.slope() },
    }
}

#[inline(always)]
fn nominal(c: &AnyController) -> &Arm {
    match c {
        AnyController::Rasmc(c) => c.nominal(),
        AnyController::Smc(c) => c.nominal(),
        AnyController::Fsmc(c) => c.nominal(),
        AnyController::Ctc(c) => c.nominal(),
    }
}

#[inline(always)]
fn finish(c: &mut AnyController, st: &SurfaceTerms, p: &Prelude) -> ControlOutput<3> {
    match c {
        AnyController::Rasmc(c) => c.finish(st, &p.k, &p.lam),
        AnyController::Smc(c) => c.finish(st),
        AnyController::Fsmc(c) => c.finish(st),
        AnyController::Ctc(c) => c.finish(st),
    }
}

/// Runs every simulation in `sims` (owned, or `&mut` references in any order) to its end, `L`
/// at a time, as [`Simulation::run_observed`] would one by one: `observe(i, sample)` receives
/// simulation `i`'s every `log_every`-th sample and its final sample, in order for each `i` (the
/// samples of different simulations interleave). Afterwards each simulation holds its final
/// state, metrics and outcome, bit for bit what [`Simulation::run_observed`] leaves. Simulations
/// already done are skipped (a completed one still reports its final sample, as `run_observed`
/// does).
///
/// ```
/// use rafsmc_core::{Scenario, sim::lanes::run_lanes};
/// let mut a = Vec::new();
/// for id in ["smc", "rafsmc-k-lambda", "ctc"] {
///     let mut s = Scenario::paper("tracking", id)?;
///     s.sim.duration = 0.01;
///     a.push(s.build()?);
/// }
/// let mut b = a.clone();
/// run_lanes::<4>(&mut a, |_, _| {});
/// for (x, y) in a.iter().zip(b.iter_mut()) {
///     y.run_observed(|_| {});
///     assert_eq!(x.metrics(), y.metrics());
///     assert_eq!(x.state(), y.state());
/// }
/// # Ok::<(), rafsmc_core::Error>(())
/// ```
#[inline(always)]
pub fn run_lanes<const L: usize>(
    sims: &mut [impl BorrowMut<Simulation>],
    observe: impl FnMut(usize, &Sample),
) {
    run_span::<L>(sims, usize::MAX, true, observe)
}

/// [`run_lanes`] up to a step: advances every simulation that is not done to step index `stop`
/// or to its end, whichever comes first, and leaves it there, to be taken on by a later call
/// (on any thread, in any lane). A run cut into spans — `stop` = `s₁ < s₂ < … ` and a last
/// call with `usize::MAX` — observes the samples and ends with the bits of [`run_lanes`]: a
/// paused lane's state, estimator, filter memory and metrics go back into its [`Simulation`],
/// which holds all a run carries from one step to the next. A simulation that ends in a call
/// reports its final sample there; one already done at entry is skipped without it (a caller
/// that hands over finished runs observes [`Simulation::final_sample`] itself).
///
/// ```
/// use rafsmc_core::{Scenario, sim::lanes::{run_lanes, run_lanes_until}};
/// let mut a = Vec::new();
/// for id in ["smc", "fsmc", "rafsmc-k-lambda", "ctc", "rafsmc-k"] {
///     let mut s = Scenario::paper("tracking", id)?;
///     s.sim.duration = 0.01; // 500 steps
///     a.push(s.build()?);
/// }
/// let mut b = a.clone();
/// let (mut na, mut nb) = ([0; 5], [0; 5]);
/// run_lanes::<4>(&mut a, |i, _| na[i] += 1);
/// for stop in [120, 250, 499, usize::MAX] {
///     run_lanes_until::<4>(&mut b, stop, |i, _| nb[i] += 1);
///     assert!(b.iter().all(|s| s.step_index() == stop.min(500)));
/// }
/// assert_eq!(na, nb);
/// for (x, y) in a.iter().zip(&b) {
///     assert_eq!(x.metrics(), y.metrics());
///     assert_eq!(x.state(), y.state());
/// }
/// # Ok::<(), rafsmc_core::Error>(())
/// ```
#[inline(always)]
pub fn run_lanes_until<const L: usize>(
    sims: &mut [impl BorrowMut<Simulation>],
    stop: usize,
    observe: impl FnMut(usize, &Sample),
) {
    run_span::<L>(sims, stop, false, observe)
}

/// [`run_lanes`] (`done_final`: simulations done at entry report their final sample) and
/// [`run_lanes_until`] (they are skipped).
#[inline(always)]
fn run_span<const L: usize>(
    sims: &mut [impl BorrowMut<Simulation>],
    stop: usize,
    done_final: bool,
    mut observe: impl FnMut(usize, &Sample),
) {
    let mut group = Group::<L>::new();
    let mut next = 0;
    for l in 0..L {
        group.fill(l, sims, &mut next, stop, done_final, &mut observe);
    }
    // Whether the group may run resident, found again whenever a lane takes a new scenario.
    let (mut check, mut resident) = (true, false);
    while group.slot.iter().any(Option::is_some) {
        if check {
            resident = resident::eligible(&group, sims);
            check = false;
        }
        if resident {
            resident::run(&mut group, sims, stop, &mut observe);
        } else {
            group.step::<false, _>(sims, |_| Drive::Controller, false, &mut observe);
        }
        for l in 0..L {
            if let Some(i) = group.slot[l] {
                let sim: &mut Simulation = sims[i].borrow_mut();
                let done = sim.is_done();
                if done || sim.k >= stop {
                    if done {
                        finalize(i, sim, &mut observe);
                    }
                    group.slot[l] = None;
                    group.fill(l, sims, &mut next, stop, done_final, &mut observe);
                    check = true;
                }
            }
        }
    }
}

/// A number that is equal for two simulations whose laws run the same code: the law, and for
/// RASMC the kinds of its gain and slope (fixed, table, general). Lane groups of one such law
/// take the same branches; callers that may reorder a batch group by it ([`run_lanes`] gives the
/// same bits in any order).
///
/// ```
/// use rafsmc_core::{Scenario, sim::lanes::law_form};
/// let form = |id: &str| Ok::<_, rafsmc_core::Error>(law_form(&Scenario::paper("tracking", id)?.build()?));
/// assert_eq!(form("rafsmc-k")?, form("rafsmc-k")?);
/// assert_ne!(form("rafsmc-k")?, form("rafsmc-lambda")?);
/// assert_ne!(form("smc")?, form("ctc")?);
/// # Ok::<(), rafsmc_core::Error>(())
/// ```
pub fn law_form(sim: &Simulation) -> u8 {
    match &sim.controller {
        AnyController::Smc(_) => 0,
        AnyController::Fsmc(_) => 1,
        AnyController::Ctc(_) => 2,
        AnyController::Rasmc(c) => 3 + c.form(),
    }
}

/// A run's work on the lane loop, in rough units of ≈ 11 ns per scenario-step, times its steps:
/// the plant's RK4 ≈ 4 a substep, a law 2, a 7 × 7 table 3 more, each general fuzzy system
/// (called lane by lane) ≈ 12 (per-law timings of the lane loop). For ordering work across
/// threads, longest first; nothing computed depends on it.
///
/// ```
/// use rafsmc_core::{Scenario, sim::lanes::work_estimate};
/// let work = |id: &str| Ok::<_, rafsmc_core::Error>(work_estimate(&Scenario::paper("tracking", id)?.build()?));
/// assert_eq!(work("smc")?, 200_000 * (4 + 2)); // 4 s at dt = 20 µs, one substep
/// assert_eq!(work("rafsmc-k")?, 200_000 * (4 + 2 + 3));
/// # Ok::<(), rafsmc_core::Error>(())
/// ```
pub fn work_estimate(sim: &Simulation) -> u64 {
    let law = match &sim.controller {
        AnyController::Smc(_) | AnyController::Ctc(_) => 2,
        AnyController::Fsmc(_) => 5,
        AnyController::Rasmc(c) => {
            let (gain, slope) = (c.form() / 3, c.form() % 3);
            let tables = u64::from(gain == 1 || slope == 1);
            let general = u64::from(gain == 2) + u64::from(slope == 2);
            2 + 3 * tables + 12 * general
        }
    };
    sim.n_steps() as u64 * (4 * sim.config().substeps as u64 + law)
}

/// The law alone, RASMC's forms together: [`law_form`] without the kinds of RASMC's gain and
/// slope. `rafsmc::batch::lane_groups` puts scenarios of one kind together: a resident
/// group of one kind computes one law's term, not each present law's.
///
/// ```
/// use rafsmc_core::{Scenario, sim::lanes::law_kind};
/// let kind = |id: &str| Ok::<_, rafsmc_core::Error>(law_kind(&Scenario::paper("tracking", id)?.build()?));
/// assert_eq!(kind("rafsmc-k")?, kind("rafsmc-lambda")?);
/// assert_ne!(kind("smc")?, kind("ctc")?);
/// # Ok::<(), rafsmc_core::Error>(())
/// ```
pub fn law_kind(sim: &Simulation) -> u8 {
    law_form(sim).min(3)
}

/// What moves one lane through a control period of [`LaneGroup::step`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Drive {
    /// The lane does not move this period.
    Idle,
    /// The scenario's controller, as [`Simulation::step`].
    Controller,
    /// An external torque `[N·m]` in place of the controller, as
    /// [`Simulation::step_with_torque`] (the controller is not called).
    Torque(Vector3<f64>),
    /// The controller plus a residual torque `[N·m]`, as [`Simulation::step_with_residual`].
    Residual(Vector3<f64>),
}

impl Drive {
    /// The check [`Simulation::step_with_torque`] / [`Simulation::step_with_residual`] make:
    /// every torque component finite (the error names `tau` or `residual` and the index).
    pub fn check(&self) -> Result<(), crate::Error> {
        match self {
            Drive::Torque(u) => crate::error::check::all_finite("tau", u.as_slice()),
            Drive::Residual(u) => crate::error::check::all_finite("residual", u.as_slice()),
            Drive::Idle | Drive::Controller => Ok(()),
        }
    }
}

/// Up to `L` simulations stepped one control period at a time, together: the step-by-step face
/// of the lane loop, for callers that decide each period's torque themselves (a vector
/// environment). Lane `l` runs `sims[l]` of the slice given to [`load`](Self::load); every
/// lane's result has the bits of the scalar [`Simulation`] call its [`Drive`] names.
///
/// ```
/// use nalgebra::Vector3;
/// use rafsmc_core::sim::lanes::{Drive, LaneGroup};
/// use rafsmc_core::Scenario;
///
/// let mut s = Scenario::paper("tracking", "rafsmc-k-lambda")?;
/// s.sim.duration = 0.001;
/// let mut lanes = vec![s.build()?, s.build()?];
/// let mut scalar = lanes.clone();
/// let mut group = LaneGroup::<4>::new();
/// group.load(&lanes);
/// let tau = Vector3::new(10.0, -5.0, 1.0);
/// for _ in 0..20 {
///     group.step(&mut lanes, &[Drive::Controller, Drive::Torque(tau), Drive::Idle, Drive::Idle], |_, _| {})?;
///     scalar[0].step()?;
///     scalar[1].step_with_torque(&tau)?;
/// }
/// assert_eq!(lanes[0].state(), scalar[0].state());
/// assert_eq!(lanes[1].state(), scalar[1].state());
/// # Ok::<(), rafsmc_core::Error>(())
/// ```
pub struct LaneGroup<const L: usize> {
    group: Group<L>,
}

impl<const L: usize> Default for LaneGroup<L> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const L: usize> core::fmt::Debug for LaneGroup<L> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("LaneGroup").field("slot", &self.group.slot).finish_non_exhaustive()
    }
}

impl<const L: usize> LaneGroup<L> {
    /// A group with every lane empty.
    pub fn new() -> Self {
        LaneGroup { group: Group::new() }
    }

    /// Lane `l` runs `sims[l]` (for `l < min(L, sims.len())`; the other lanes are empty). Call
    /// it again whenever a simulation of the slice is replaced (a reset): the group holds
    /// constants of each lane's scenario.
    pub fn load<S: Borrow<Simulation>>(&mut self, sims: &[S]) {
        for l in 0..L {
            self.group.slot[l] = None;
            if let Some(sim) = sims.get(l) {
                self.group.slot[l] = Some(l);
                self.group.load_lane(l, sim.borrow());
            }
        }
        self.group.relink(sims);
    }

    /// One control period of every loaded lane whose drive is not [`Drive::Idle`] and whose run
    /// has not ended (those do not move); `sims` is the slice given to [`load`](Self::load).
    /// `observe(l, sample)` receives each moving lane's sample, as the scalar step returns it.
    ///
    /// # Errors
    /// A non-finite torque or residual (`tau`, `residual`), before any lane moves;
    /// [`Error::SizeMismatch`](crate::Error::SizeMismatch) when `sims` is shorter than the
    /// loaded lanes.
    #[inline(always)]
    pub fn step<S: BorrowMut<Simulation>>(
        &mut self,
        sims: &mut [S],
        drive: &[Drive; L],
        mut observe: impl FnMut(usize, &Sample),
    ) -> Result<(), crate::Error> {
        let loaded = self.group.slot.iter().filter(|s| s.is_some()).count();
        if sims.len() < loaded {
            return Err(crate::Error::SizeMismatch { field: "lanes", expected: loaded, found: sims.len() });
        }
        let mut live = [Drive::Idle; L];
        for l in 0..L {
            drive[l].check()?;
            if self.group.slot[l].is_some_and(|i| !sims[i].borrow().is_done()) {
                live[l] = drive[l];
            }
        }
        if live.iter().all(|d| matches!(d, Drive::Torque(_) | Drive::Idle)) {
            self.group.step::<true, _>(sims, |l| live[l], true, &mut observe);
        } else {
            self.group.step::<false, _>(sims, |l| live[l], true, &mut observe);
        }
        Ok(())
    }
}

/// What `run_observed` does after the last step: the final sample of a completed run.
fn finalize(i: usize, sim: &mut Simulation, observe: &mut impl FnMut(usize, &Sample)) {
    if let Some(s) = sim.final_sample() {
        observe(i, &s);
    }
}

/// `L` lanes and the per-lane constants loaded with their scenarios.
struct Group<const L: usize> {
    slot: [Option<usize>; L],
    nominal: ArmLanes<L>,
    plant: PlantLanes<L>,
    waves: WaveLanes<L>,
    /// RK4 step `h / substeps` `[s]`.
    hs: Lanes<L>,
    substeps: [usize; L],
    /// Lanes that leave the step before the plant (diverged torque): they keep their state.
    moving: [bool; L],
    /// The first lower lane whose scenario has an equal reference: at equal times it samples the
    /// same bits, so lane `l` copies them (a Monte-Carlo batch shares one reference).
    same_ref: [Option<usize>; L],
    /// The first lower lane whose plant has the same disturbance waves: when every moving lane
    /// shares one lane's waves and time, τd's waves are summed once for the group.
    same_waves: [Option<usize>; L],
}

impl<const L: usize> Group<L> {
    fn new() -> Self {
        let z = Lanes::splat(0.0);
        Group {
            slot: [None; L],
            nominal: ArmLanes::zero(),
            plant: PlantLanes {
                arm: ArmLanes::zero(),
                arm_after: [None; L],
                friction_on: Mask([0; L]),
                viscous: [z; 3],
                coulomb: [z; 3],
            },
            waves: WaveLanes::zero(),
            hs: Lanes::splat(1.0),
            substeps: [1; L],
            moving: [false; L],
            same_ref: [None; L],
            same_waves: [None; L],
        }
    }

    /// Puts the next simulation that still has steps before `stop` into lane `l` (or leaves it
    /// empty); one done on the way reports its final sample when `done_final`.
    fn fill<S: BorrowMut<Simulation>>(
        &mut self,
        l: usize,
        sims: &mut [S],
        next: &mut usize,
        stop: usize,
        done_final: bool,
        observe: &mut impl FnMut(usize, &Sample),
    ) {
        self.slot[l] = None;
        while *next < sims.len() {
            let i = *next;
            *next += 1;
            let sim: &mut Simulation = sims[i].borrow_mut();
            if sim.is_done() {
                if done_final {
                    finalize(i, sim, observe);
                }
                continue;
            }
            if sim.k >= stop {
                continue;
            }
            self.slot[l] = Some(i);
            self.load_lane(l, sim);
            break;
        }
        self.relink(sims);
    }

    /// Loads the per-lane constants of `sim` into lane `l`.
    fn load_lane(&mut self, l: usize, sim: &Simulation) {
        self.nominal.set(l, nominal(&sim.controller));
        let f = &sim.plant.config().friction;
        self.plant.friction_on.0[l] = if f.enabled { !0 } else { 0 };
        for j in 0..3 {
            self.plant.viscous[j].0[l] = f.viscous[j];
            self.plant.coulomb[j].0[l] = f.coulomb[j];
        }
        self.plant.arm_after[l] = None;
        self.waves.load(l, &sim.plant, &sim.waves);
        let m = sim.cfg.substeps as usize;
        self.substeps[l] = m;
        self.hs.0[l] = sim.cfg.dt / m as f64;
    }

    /// Recomputes [`same_ref`](Self::same_ref) and [`same_waves`](Self::same_waves) after a lane
    /// changed scenario.
    fn relink<S: Borrow<Simulation>>(&mut self, sims: &[S]) {
        for l in 0..L {
            let first = |same: &dyn Fn(&Simulation, &Simulation) -> bool| {
                let i = self.slot[l]?;
                (0..l).find(|&m| self.slot[m].is_some_and(|j| same(sims[j].borrow(), sims[i].borrow())))
            };
            self.same_ref[l] = first(&|a, b| a.reference == b.reference);
            self.same_waves[l] = first(&|a, b| a.waves.same_waves(&b.waves));
        }
    }

    /// One control period of every occupied lane whose `drive` is not [`Drive::Idle`]
    /// (`Simulation::step_inner`, lane by lane where it is scalar and across lanes where it is
    /// arithmetic). `observe` sees every sample when `every_sample`, else every `log_every`-th.
    /// Torque and residual drives must be finite (checked by the callers); `TORQUE_ONLY`: every
    /// moving lane's drive is a torque (the surface and nominal model are then skipped).
    #[inline(always)]
    fn step<const TORQUE_ONLY: bool, S: BorrowMut<Simulation>>(
        &mut self,
        sims: &mut [S],
        drive: impl Fn(usize) -> Drive,
        every_sample: bool,
        observe: &mut impl FnMut(usize, &Sample),
    ) {
        let z = Lanes::<L>::splat(0.0);
        let zv = Vector3::new(z, z, z);
        // Per lane: the law's prelude and the surface's inputs.
        let mut pre = [Prelude { k: Vector3::zeros(), lam: Vector3::zeros() }; L];
        let (mut q, mut qd, mut rq, mut rqd, mut rqdd, mut lam) = (zv, zv, zv, zv, zv, zv);
        let mut trig = JointTrigLanes { sin: [z; 3], cos: [z; 3] };
        for l in 0..L {
            let Some(i) = self.slot[l] else { continue };
            let d = drive(l);
            if matches!(d, Drive::Idle) {
                continue;
            }
            let sim: &mut Simulation = sims[i].borrow_mut();
            let (x, r) = (&sim.state, &sim.r_now);
            // An external torque replaces the law, which is not called (its state does not move).
            if !matches!(d, Drive::Torque(_)) {
                pre[l] = prelude(&mut sim.controller, x, r);
            }
            set3(&mut q, l, &x.q);
            set3(&mut qd, l, &x.qd);
            set3(&mut rq, l, &r.q);
            set3(&mut rqd, l, &r.qd);
            set3(&mut rqdd, l, &r.qdd);
            set3(&mut lam, l, &pre[l].lam);
            trig.set(l, &sim.trig);
        }
        // SurfaceTerms::with_trig across lanes (not needed when every moving lane has an
        // external torque: a separate instantiation, so the usual one is not slowed by a choice).
        let e = q - rq;
        let ed = if TORQUE_ONLY { zv } else { qd - rqd };
        let s = if TORQUE_ONLY { zv } else { ed + cmul(&lam, &e) };
        let (b, n) = if TORQUE_ONLY {
            (M::<L>::from_element(z), zv)
        } else {
            self.nominal.dynamics_terms_trig(&trig, &qd)
        };
        let ueq = if TORQUE_ONLY { zv } else { matvec(&b, &(rqdd - cmul(&lam, &ed))) + n };

        // Per lane: the law, the metrics, the sample, τd of the first substep.
        let mut u = zv;
        let mut active = [false; L];
        for l in 0..L {
            self.moving[l] = false;
            let Some(i) = self.slot[l] else { continue };
            let d = drive(l);
            if matches!(d, Drive::Idle) {
                continue;
            }
            let sim: &mut Simulation = sims[i].borrow_mut();
            let el = get3(&e, l);
            let mut control = match d {
                Drive::Torque(u) => ControlOutput::from_torque(u),
                _ => {
                    let st = SurfaceTerms {
                        e: el,
                        ed: get3(&ed, l),
                        s: get3(&s, l),
                        b: b.map(|v| v.0[l]),
                        ueq: get3(&ueq, l),
                    };
                    finish(&mut sim.controller, &st, &pre[l])
                }
            };
            if let Drive::Residual(extra) = d {
                // As `step_with_residual`: skipped for zero, so -0.0 + 0.0 cannot flip a sign.
                if extra != Vector3::zeros() {
                    control.u += extra;
                }
            }
            let (k, h, t, r) = (sim.k, sim.cfg.dt, sim.time(), sim.r_now);
            // `el` is the scalar loop's `state.q − r.q`, the same operation on the same values.
            let (x0, e) = (sim.state, el);
            sim.metrics.push_error(k, t, &e);
            let every = sim.cfg.log_every as usize;
            if let Some(j) = control.u.iter().position(|u| !u.is_finite()) {
                sim.outcome = Outcome::Diverged { t, joint: j };
                if every_sample || k.is_multiple_of(every) {
                    observe(i, &Sample { k, t, state: x0, reference: r, e, control });
                }
                continue;
            }
            sim.metrics.push_torque(&control.u);
            active[l] = sim.plant.onset_active(t, h);
            if self.plant.arm_after[l] != Some(active[l]) {
                self.plant.arm.set(l, sim.plant.arm(active[l]));
                self.plant.arm_after[l] = Some(active[l]);
            }
            set3(&mut u, l, &control.u);
            self.moving[l] = true;
            if every_sample || k.is_multiple_of(every) {
                observe(i, &Sample { k, t, state: x0, reference: r, e, control });
            }
        }

        // The plant: `substeps` RK4 steps per lane.
        let m_max = (0..L).filter(|&l| self.moving[l]).map(|l| self.substeps[l]).max().unwrap_or(0);
        let mut x = LaneState { q, qd };
        for j in 0..m_max {
            let mut t0 = z;
            let mut tr = trig;
            let mut run = Mask([0; L]);
            for l in 0..L {
                if !self.moving[l] || j >= self.substeps[l] {
                    continue;
                }
                run.0[l] = !0;
                let Some(i) = self.slot[l] else { continue };
                let sim: &mut Simulation = sims[i].borrow_mut();
                t0.0[l] = sim.time() + j as f64 * self.hs.0[l];
                if sim.waves.refresh_anchor(t0.0[l]) {
                    self.waves.refresh(l, &sim.waves);
                }
                if j > 0 {
                    tr.set(l, &JointTrig::new(&get3(&x.q, l)));
                }
            }
            // One lane's waves for all when every running lane shares them and its time (a batch
            // of one plant family in lockstep), else each lane's.
            // (`same_waves` points at the first lane of each class, so a class is named by it.)
            let class = |l: usize| self.same_waves[l].unwrap_or(l);
            let lead = (0..L).find(|&l| run.0[l] != 0).filter(|&f| {
                (0..L).all(|l| {
                    run.0[l] == 0 || (class(l) == class(f) && t0.0[l].to_bits() == t0.0[f].to_bits())
                })
            });
            let active_mask = Mask::from_bools(&active);
            let tau_d = match lead.and_then(|f| Some((f, self.slot[f]?))) {
                Some((f, i)) => {
                    let w = waves_shared(&mut sims[i].borrow_mut().waves, t0.0[f]);
                    self.waves.stages_shared(&w, active_mask)
                }
                None => self.waves.stages(t0, active_mask),
            };
            let next = rk4(&self.plant, self.hs, &x, &tr, &u, &tau_d);
            let pick = |new: &V<L>, old: &V<L>| {
                Vector3::new(
                    Lanes::select(run, new[0], old[0]),
                    Lanes::select(run, new[1], old[1]),
                    Lanes::select(run, new[2], old[2]),
                )
            };
            x = LaneState { q: pick(&next.q, &x.q), qd: pick(&next.qd, &x.qd) };
        }

        // Per lane: the new state, its sines and cosines, the reference, bounds and the end.
        let mut sampled: [Option<(u64, RefSample<3>)>; L] = [None; L];
        let trig1 = JointTrigLanes::new(&x.q);
        for l in 0..L {
            if !self.moving[l] {
                continue;
            }
            let Some(i) = self.slot[l] else { continue };
            let sim: &mut Simulation = sims[i].borrow_mut();
            let xl = State { q: get3(&x.q, l), qd: get3(&x.qd, l) };
            sim.k += 1;
            sim.state = xl;
            let t1 = sim.time();
            sim.trig = trig1.get(l);
            let shared = self.same_ref[l].and_then(|m| sampled[m]).filter(|(t, _)| *t == t1.to_bits());
            sim.r_now = match shared {
                Some((_, r)) => r,
                None => sim.reference.sample(t1),
            };
            sampled[l] = Some((t1.to_bits(), sim.r_now));
            if let Some(j) = sim.cfg.out_of_bounds(&xl) {
                sim.outcome = Outcome::Diverged { t: t1, joint: j };
            } else if sim.k == sim.n_steps {
                let e1 = xl.q - sim.r_now.q;
                sim.metrics.push_error(sim.k, t1, &e1);
                sim.outcome = Outcome::Completed;
            }
        }
    }
}
