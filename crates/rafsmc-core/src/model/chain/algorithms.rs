//! The rigid-body algorithms of a [`Chain`], each written once over any [`Num`] (`f64`, `f32`,
//! [`Lanes`](crate::lane::Lanes)), as functions of the immutable model and a scratch
//! [`ChainData`] (Pinocchio's `Model` / `Data` split):
//!
//! - [`rnea`]: inverse dynamics by the recursive Newton–Euler algorithm (bias and gravity are
//!   its special cases);
//! - [`crba`]: the mass matrix by the composite-rigid-body algorithm;
//! - [`aba`]: forward dynamics by the articulated-body algorithm, and [`forward_dynamics_crba`]:
//!   forward dynamics by CRBA, RNEA and a Cholesky solve;
//! - [`coriolis`]: `C(q, q̇)` from the Christoffel symbols of `M` (so `Ṁ − 2C` is skew-symmetric),
//!   with `∂M/∂q` in closed form;
//! - [`forward_kinematics`] and [`jacobian`].
//!
//! Every body frame is the chain's *aligned* frame: joint `i` moves along or about its local `z`
//! (see [`Chain`]), so a joint's motion subspace is a unit vector and its transform a rotation
//! about `z` or a shift along it.
use core::ops::{Add, Neg, Sub};

use super::spatial::{Force, Inertia, Motion, Num, Xform, M6, V3};
use super::{Chain, JointKind};

/// Scratch for one evaluation of a `Chain<N, S>`'s algorithms: joint transforms, velocities,
/// accelerations, forces, composite and articulated inertias, world poses. Holds no state between
/// calls; any algorithm may be called on any `ChainData` of the right size.
#[derive(Debug, Clone)]
pub struct ChainData<const N: usize, S: Num = f64> {
    /// Pose of body `i` in its parent (body `i − 1`, or the base).
    pub x: [Xform<S>; N],
    /// Pose of body `i` in the base frame (after [`forward_kinematics`]).
    pub world: [Xform<S>; N],
    /// Spatial velocity of body `i`, in its frame.
    pub v: [Motion<S>; N],
    /// Spatial acceleration of body `i`, in its frame.
    pub a: [Motion<S>; N],
    /// Force on body `i` from its parent, in its frame.
    pub f: [Force<S>; N],
    /// Composite inertia of bodies `i..N`, in body `i`'s frame (after [`crba`]).
    pub ic: [Inertia<S>; N],
    /// Articulated inertias (ABA).
    ia: [M6<S>; N],
    /// `IA S` (ABA).
    u: [Force<S>; N],
    /// `Sᵀ IA S + armature` (ABA).
    d: [S; N],
    /// `τ − Sᵀ pA` (ABA).
    uu: [S; N],
}

impl<const N: usize, S: Num> Default for ChainData<N, S> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize, S: Num> ChainData<N, S> {
    /// Zeroed scratch (no allocation: the arrays live where the value does).
    pub fn new() -> Self {
        let z = S::of(0.0);
        ChainData {
            x: [Xform::identity(); N],
            world: [Xform::identity(); N],
            v: [Motion::zero(); N],
            a: [Motion::zero(); N],
            f: [Force::zero(); N],
            ic: [Inertia::zero(); N],
            ia: [M6([[z; 6]; 6]); N],
            u: [Force::zero(); N],
            d: [z; N],
            uu: [z; N],
        }
    }
}

/// The unit motion of joint `i` in its own frame: `ẑ` angular (revolute) or linear (prismatic).
#[inline(always)]
fn unit_motion<S: Num>(kind: JointKind) -> Motion<S> {
    let (z, o) = (S::of(0.0), S::of(1.0));
    let e = V3([z, z, o]);
    match kind {
        JointKind::Revolute => Motion { w: e, v: V3::zero() },
        JointKind::Prismatic => Motion { w: V3::zero(), v: e },
    }
}

/// `Sᵀ f`: the component of a force along joint `i`'s motion.
#[inline(always)]
fn along<S: Num>(kind: JointKind, f: &Force<S>) -> S {
    match kind {
        JointKind::Revolute => f.n.0[2],
        JointKind::Prismatic => f.f.0[2],
    }
}

/// `m + S x`.
#[inline(always)]
fn add_along<S: Num>(kind: JointKind, m: &mut Motion<S>, x: S) {
    match kind {
        JointKind::Revolute => m.w.0[2] = m.w.0[2] + x,
        JointKind::Prismatic => m.v.0[2] = m.v.0[2] + x,
    }
}

/// `m ×ₘ (S x)`: for `S = ẑ`, `(ω × ẑ) x = (ω_y, −ω_x, 0) x` in the part `S` moves.
#[inline(always)]
fn cross_along<S: Num>(kind: JointKind, m: &Motion<S>, x: S) -> Motion<S> {
    let z = S::of(0.0);
    let wz = V3([m.w.0[1] * x, -(m.w.0[0] * x), z]);
    match kind {
        JointKind::Revolute => Motion { w: wz, v: V3([m.v.0[1] * x, -(m.v.0[0] * x), z]) },
        JointKind::Prismatic => Motion { w: V3::zero(), v: wz },
    }
}

/// Fills `data.x` with every body's pose in its parent at `q`.
#[inline(always)]
pub fn joint_transforms<const N: usize, S: Num>(model: &Chain<N, S>, data: &mut ChainData<N, S>, q: &[S; N]) {
    for i in 0..N {
        let j = &model.joints[i];
        let p = &j.placement;
        data.x[i] = match j.kind {
            JointKind::Revolute => {
                let (s, c) = q[i].sin_cos();
                let (p0, p1) = (p.rot.col(0), p.rot.col(1));
                let c0 = p0.scale(c).add(p1.scale(s));
                let c1 = p1.scale(c).sub(p0.scale(s));
                let c2 = p.rot.col(2);
                let mut rot = p.rot;
                for r in 0..3 {
                    rot.0[r] = [c0.0[r], c1.0[r], c2.0[r]];
                }
                Xform { rot, pos: p.pos }
            }
            JointKind::Prismatic => Xform { rot: p.rot, pos: p.pos.add(p.rot.col(2).scale(q[i])) },
        };
    }
}

/// Inverse dynamics `τ = M(q) q̈ + C(q, q̇) q̇ + g(q)` `[N·m | N]` by the recursive Newton–Euler
/// algorithm (armature included: `τ_i += armature_i q̈_i`). Leaves the body velocities,
/// accelerations and forces in `data`.
pub fn rnea<const N: usize, S: Num>(
    model: &Chain<N, S>,
    data: &mut ChainData<N, S>,
    q: &[S; N],
    qd: &[S; N],
    qdd: &[S; N],
) -> [S; N] {
    joint_transforms(model, data, q);
    rnea_at(model, data, qd, qdd)
}

/// [`rnea`] with `data.x` already at `q` (after [`joint_transforms`]): how forward dynamics and
/// the controllers' `M` and bias share one evaluation of the joints' sines and cosines.
pub fn rnea_at<const N: usize, S: Num>(
    model: &Chain<N, S>,
    data: &mut ChainData<N, S>,
    qd: &[S; N],
    qdd: &[S; N],
) -> [S; N] {
    // The base accelerates at −g: gravity acts on every body without a term of its own.
    let base_acc = Motion { w: V3::zero(), v: model.gravity.neg() };
    for i in 0..N {
        let j = &model.joints[i];
        let x = &data.x[i];
        let (vp, ap) = if i == 0 { (Motion::zero(), base_acc) } else { (data.v[i - 1], data.a[i - 1]) };
        let mut v = if i == 0 { Motion::zero() } else { x.motion_to_child(vp) };
        add_along(j.kind, &mut v, qd[i]);
        let mut a = x.motion_to_child(ap).add(cross_along(j.kind, &v, qd[i]));
        add_along(j.kind, &mut a, qdd[i]);
        let iv = j.inertia.mul_motion(v);
        data.f[i] = j.inertia.mul_motion(a).add(v.cross_force(iv));
        data.v[i] = v;
        data.a[i] = a;
    }
    let mut tau = [S::of(0.0); N];
    for i in (0..N).rev() {
        let j = &model.joints[i];
        tau[i] = along(j.kind, &data.f[i]) + j.armature * qdd[i];
        if i > 0 {
            let fp = data.x[i].force_to_parent(data.f[i]);
            data.f[i - 1] = data.f[i - 1].add(fp);
        }
    }
    tau
}

/// The mass matrix `M(q)` `[kg·m² | kg·m | kg]` by the composite-rigid-body algorithm, armature on
/// the diagonal; symmetric by construction (each off-diagonal pair is one number). Leaves the
/// composite inertias in `data.ic`.
pub fn crba<const N: usize, S: Num>(
    model: &Chain<N, S>,
    data: &mut ChainData<N, S>,
    q: &[S; N],
) -> [[S; N]; N] {
    joint_transforms(model, data, q);
    crba_at(model, data)
}

/// [`crba`] with `data.x` already at `q` (after [`joint_transforms`]).
pub fn crba_at<const N: usize, S: Num>(model: &Chain<N, S>, data: &mut ChainData<N, S>) -> [[S; N]; N] {
    for i in 0..N {
        data.ic[i] = model.joints[i].inertia;
    }
    for i in (1..N).rev() {
        let child = data.ic[i].to_parent(&data.x[i]);
        data.ic[i - 1] = data.ic[i - 1].add(&child);
    }
    let mut m = [[S::of(0.0); N]; N];
    for i in 0..N {
        let kind = model.joints[i].kind;
        let mut f = data.ic[i].mul_motion(unit_motion(kind));
        m[i][i] = along(kind, &f) + model.joints[i].armature;
        for j in (1..=i).rev() {
            f = data.x[j].force_to_parent(f);
            let mij = along(model.joints[j - 1].kind, &f);
            m[i][j - 1] = mij;
            m[j - 1][i] = mij;
        }
    }
    m
}

/// Forward dynamics `q̈ = M⁻¹ (τ − C q̇ − g)` `[rad/s² | m/s²]` by the articulated-body algorithm
/// (O(N); armature in each joint's `D`). The caller checks the result is finite: a joint whose
/// articulated inertia is zero divides by zero.
pub fn aba<const N: usize, S: Num>(
    model: &Chain<N, S>,
    data: &mut ChainData<N, S>,
    q: &[S; N],
    qd: &[S; N],
    tau: &[S; N],
) -> [S; N] {
    joint_transforms(model, data, q);
    // Pass 1: velocities, velocity-product accelerations (in `data.a`), bias forces (in `data.f`).
    for i in 0..N {
        let j = &model.joints[i];
        let mut v = if i == 0 { Motion::zero() } else { data.x[i].motion_to_child(data.v[i - 1]) };
        add_along(j.kind, &mut v, qd[i]);
        data.a[i] = cross_along(j.kind, &v, qd[i]);
        data.f[i] = v.cross_force(j.inertia.mul_motion(v));
        data.ia[i] = j.inertia.matrix();
        data.v[i] = v;
    }
    // Pass 2: articulated inertias and bias forces, leaf to root.
    for i in (0..N).rev() {
        let j = &model.joints[i];
        let col = match j.kind {
            JointKind::Revolute => 2,
            JointKind::Prismatic => 5,
        };
        let u = data.ia[i].col_force(col);
        let d = along(j.kind, &u) + j.armature;
        let uu = tau[i] - along(j.kind, &data.f[i]);
        data.u[i] = u;
        data.d[i] = d;
        data.uu[i] = uu;
        if i > 0 {
            let inv_d = S::of(1.0) / d;
            let ua = u.to_array();
            let mut ia = data.ia[i];
            for r in 0..6 {
                let ur = ua[r] * inv_d;
                for c in r..6 {
                    let v = ia.0[r][c] - ur * ua[c];
                    ia.0[r][c] = v;
                    ia.0[c][r] = v;
                }
            }
            let pa = data.f[i].add(ia.mul_motion(data.a[i])).add(u.scale(uu * inv_d));
            let parent = ia.to_parent(&data.x[i]);
            for r in 0..6 {
                for c in 0..6 {
                    data.ia[i - 1].0[r][c] = data.ia[i - 1].0[r][c] + parent.0[r][c];
                }
            }
            data.f[i - 1] = data.f[i - 1].add(data.x[i].force_to_parent(pa));
        }
    }
    // Pass 3: accelerations, root to leaf.
    let base_acc = Motion { w: V3::zero(), v: model.gravity.neg() };
    let mut qdd = [S::of(0.0); N];
    for i in 0..N {
        let j = &model.joints[i];
        let ap = if i == 0 { base_acc } else { data.a[i - 1] };
        let mut a = data.x[i].motion_to_child(ap).add(data.a[i]);
        qdd[i] = (data.uu[i] - a.dot(data.u[i])) / data.d[i];
        add_along(j.kind, &mut a, qdd[i]);
        data.a[i] = a;
    }
    qdd
}

/// Forward dynamics `q̈ = M⁻¹ (τ − C q̇ − g)` `[rad/s² | m/s²]` by whichever of [`aba`] and
/// [`forward_dynamics_crba`] is faster at this `N` (ABA from
/// [`ABA_FROM_JOINTS`](super::ABA_FROM_JOINTS) joints, as `benches/rafsmc.rs` measured). The caller
/// checks the result is finite.
#[inline]
pub fn forward_dynamics<const N: usize, S: Num>(
    model: &Chain<N, S>,
    data: &mut ChainData<N, S>,
    q: &[S; N],
    qd: &[S; N],
    tau: &[S; N],
) -> [S; N] {
    if N >= super::ABA_FROM_JOINTS {
        aba(model, data, q, qd, tau)
    } else {
        forward_dynamics_crba(model, data, q, qd, tau)
    }
}

/// Forward dynamics by `M(q)` (CRBA), the bias `C q̇ + g` (RNEA with `q̈ = 0`) and a Cholesky
/// solve `[rad/s² | m/s²]`. The caller checks the result is finite (a matrix that is not positive
/// definite takes the square root of a negative number and gives NaN).
pub fn forward_dynamics_crba<const N: usize, S: Num>(
    model: &Chain<N, S>,
    data: &mut ChainData<N, S>,
    q: &[S; N],
    qd: &[S; N],
    tau: &[S; N],
) -> [S; N] {
    let zero = [S::of(0.0); N];
    joint_transforms(model, data, q);
    let bias = rnea_at(model, data, qd, &zero);
    let m = crba_at(model, data);
    let mut rhs = [S::of(0.0); N];
    for i in 0..N {
        rhs[i] = tau[i] - bias[i];
    }
    cholesky_solve(m, rhs)
}

/// Solves `M x = r` for a symmetric positive-definite `M` by `M = L Lᵀ` (NaN if it is not).
pub fn cholesky_solve<const N: usize, S: Num>(mut m: [[S; N]; N], mut r: [S; N]) -> [S; N] {
    // In place: the lower triangle becomes L, its diagonal holds 1 / L_ii.
    for j in 0..N {
        let mut d = m[j][j];
        for k in 0..j {
            d = d - m[j][k] * m[j][k];
        }
        let inv = S::of(1.0) / d.sqrt();
        m[j][j] = inv;
        for i in j + 1..N {
            let mut s = m[i][j];
            for k in 0..j {
                s = s - m[i][k] * m[j][k];
            }
            m[i][j] = s * inv;
        }
    }
    for i in 0..N {
        let mut s = r[i];
        for k in 0..i {
            s = s - m[i][k] * r[k];
        }
        r[i] = s * m[i][i];
    }
    for i in (0..N).rev() {
        let mut s = r[i];
        for k in i + 1..N {
            s = s - m[k][i] * r[k];
        }
        r[i] = s * m[i][i];
    }
    r
}

/// Fills `data.world` with every body's pose in the base frame at `q` (after
/// [`joint_transforms`]).
pub fn forward_kinematics<const N: usize, S: Num>(
    model: &Chain<N, S>,
    data: &mut ChainData<N, S>,
    q: &[S; N],
) {
    joint_transforms(model, data, q);
    for i in 0..N {
        data.world[i] = if i == 0 { data.x[0] } else { data.world[i - 1].compose(&data.x[i]) };
    }
}

/// The tool frame's pose in the base frame (after [`forward_kinematics`]).
#[inline]
pub fn tool_pose<const N: usize, S: Num>(model: &Chain<N, S>, data: &ChainData<N, S>) -> Xform<S> {
    data.world[N - 1].compose(&model.tool)
}

/// Joint `i`'s unit motion in the base frame, at the base origin (after [`forward_kinematics`]):
/// `(a, o × a)` for a revolute joint with axis `a` through `o`, `(0, a)` for a prismatic one.
#[inline]
fn world_motion<const N: usize, S: Num>(model: &Chain<N, S>, data: &ChainData<N, S>, i: usize) -> Motion<S> {
    let w = &data.world[i];
    let a = w.rot.col(2);
    match model.joints[i].kind {
        JointKind::Revolute => Motion { w: a, v: w.pos.cross(a) },
        JointKind::Prismatic => Motion { w: V3::zero(), v: a },
    }
}

/// The tool's geometric Jacobian in the base frame, `6 × N`, linear rows first: `ṗ_tool = J[0..3] q̇`,
/// `ω_tool = J[3..6] q̇` (Pinocchio's `LOCAL_WORLD_ALIGNED`).
pub fn jacobian<const N: usize, S: Num>(
    model: &Chain<N, S>,
    data: &mut ChainData<N, S>,
    q: &[S; N],
) -> [[S; N]; 6] {
    forward_kinematics(model, data, q);
    let p = tool_pose(model, data).pos;
    let mut jac = [[S::of(0.0); N]; 6];
    for i in 0..N {
        let w = &data.world[i];
        let a = w.rot.col(2);
        let (lin, ang) = match model.joints[i].kind {
            JointKind::Revolute => (a.cross(p.sub(w.pos)), a),
            JointKind::Prismatic => (a, V3::zero()),
        };
        for r in 0..3 {
            jac[r][i] = lin.0[r];
            jac[r + 3][i] = ang.0[r];
        }
    }
    jac
}

/// The Coriolis matrix `C(q, q̇)` `[kg·m²/s]` from the Christoffel symbols of the first kind,
/// `C_ij = Σ_k ½ (∂_k M_ij + ∂_j M_ik − ∂_i M_jk) q̇_k`, so that `Ṁ − 2C` is skew-symmetric and
/// `C q̇` is the velocity part of the bias.
///
/// `∂M/∂q` in closed form, in the base frame: with `S_i` joint `i`'s world motion and `I^c_b` the
/// world composite inertia of bodies `b..N`, `M_ij = S_iᵀ I^c_{max(i,j)} S_j` and moving joint
/// `k` turns every `S_m` (`m > k`) and body `l ≥ k` about `S_k`, which gives
/// `∂_k M_ij = −[k ≥ i] (S_k × S_i)ᵀ I^c_b S_j − [k ≥ j] S_iᵀ I^c_b (S_k × S_j)`, `b = max(i, j, k)`.
pub fn coriolis<const N: usize, S: Num>(
    model: &Chain<N, S>,
    data: &mut ChainData<N, S>,
    q: &[S; N],
    qd: &[S; N],
) -> [[S; N]; N] {
    forward_kinematics(model, data, q);
    let z = S::of(0.0);
    let mut sw = [Motion::zero(); N];
    for i in 0..N {
        sw[i] = world_motion(model, data, i);
    }
    // World composite inertias, leaf to root.
    let mut icw = [Inertia::zero(); N];
    for i in (0..N).rev() {
        let own = model.joints[i].inertia.to_parent(&data.world[i]);
        icw[i] = if i + 1 < N { own.add(&icw[i + 1]) } else { own };
    }
    // f[b][j] = I^c_b S_j and cr[k][i] = S_k × S_i.
    let mut f = [[Force::zero(); N]; N];
    let mut cr = [[Motion::zero(); N]; N];
    for b in 0..N {
        for j in 0..N {
            f[b][j] = icw[b].mul_motion(sw[j]);
            cr[b][j] = sw[b].cross(sw[j]);
        }
    }
    // dm[k][i][j] = ∂M_ij / ∂q_k.
    let mut dm = [[[z; N]; N]; N];
    for k in 0..N {
        for i in 0..N {
            for j in i..N {
                let b = if k > j { k } else { j };
                let mut t = z;
                if k >= i {
                    t = t - cr[k][i].dot(f[b][j]);
                }
                if k >= j {
                    t = t - cr[k][j].dot(f[b][i]);
                }
                dm[k][i][j] = t;
                dm[k][j][i] = t;
            }
        }
    }
    let half = S::of(0.5);
    let mut c = [[z; N]; N];
    for i in 0..N {
        for j in 0..N {
            let mut s = z;
            for k in 0..N {
                s = s + (dm[k][i][j] + dm[j][i][k] - dm[i][j][k]) * qd[k];
            }
            c[i][j] = half * s;
        }
    }
    c
}

/// Potential energy `−Σ m_l gᵀ c_l` `[J]` (zero with every centre of mass at the base origin's
/// height), after [`forward_kinematics`].
pub fn potential_energy<const N: usize, S: Num>(model: &Chain<N, S>, data: &ChainData<N, S>) -> S {
    let mut s = S::of(0.0);
    for i in 0..N {
        let w = &data.world[i];
        let j = &model.joints[i];
        let moment = w.rot.mul_v(j.inertia.h).add(w.pos.scale(j.inertia.m));
        s = s - model.gravity.dot(moment);
    }
    s
}
