//! The spatial algebra of the chain algorithms (Featherstone, *Rigid Body Dynamics Algorithms*,
//! 2008, ch. 2): 3-vectors, 3×3 matrices, motion and force vectors, rigid transforms and spatial
//! inertias, over any [`Num`] — `f64`, `f32` and the lane-batched [`Lanes`] alike, so one copy of
//! each algorithm serves every scalar.
//!
//! Conventions (those of Pinocchio and Featherstone):
//! - a motion vector is `(ω, v)`: angular velocity and the velocity of the point at the frame's
//!   origin; a force vector is `(n, f)`: moment about the origin and force;
//! - a [`Xform`] is the pose of a child frame in its parent: `rot` has the child's axes as columns
//!   (parent coordinates), `pos` is the child's origin in the parent;
//! - an [`Inertia`] is stored as mass `m`, first moment `h = m c` and the rotational inertia `ī`
//!   about the frame's origin (not the centre of mass), so that `I (ω, v) = (ī ω + h × v, m v − h × ω)`.
//!
//! Nothing here branches on values, so a lane-batched evaluation computes, lane by lane, the bits
//! of the scalar one.
use core::ops::{Add, Div, Mul, Neg, Sub};

use crate::lane::Lanes;

/// The arithmetic the rigid-body algorithms need: `+ − × ÷`, negation, constants, `sin_cos` and
/// `sqrt`. Implemented for `f64`, `f32` and [`Lanes`].
pub trait Num:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self> + Neg<Output = Self>
{
    /// An `f64` constant in this type (rounded once for `f32`, splat for lanes).
    fn of(x: f64) -> Self;
    /// `(sin x, cos x)` `[x: rad]`, with the bits of the core's [`Real::sincos`](crate::Real::sincos).
    fn sin_cos(self) -> (Self, Self);
    /// `√x`.
    fn sqrt(self) -> Self;
}

impl Num for f64 {
    #[inline(always)]
    fn of(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        crate::Real::sincos(self)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        num_traits::Float::sqrt(self)
    }
}

impl Num for f32 {
    #[inline(always)]
    fn of(x: f64) -> Self {
        x as f32
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        crate::Real::sincos(self)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        num_traits::Float::sqrt(self)
    }
}

impl<const L: usize> Num for Lanes<L> {
    #[inline(always)]
    fn of(x: f64) -> Self {
        Lanes::splat(x)
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        Lanes::sin_cos(self)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        self.map(num_traits::Float::sqrt)
    }
}

/// A 3-vector.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct V3<S>(pub [S; 3]);

impl<S: Num> V3<S> {
    /// `(0, 0, 0)`.
    #[inline(always)]
    pub fn zero() -> Self {
        V3([S::of(0.0); 3])
    }
    /// From `f64` components.
    #[inline(always)]
    pub fn of(v: [f64; 3]) -> Self {
        V3([S::of(v[0]), S::of(v[1]), S::of(v[2])])
    }
    /// `k a`.
    #[inline(always)]
    pub fn scale(self, k: S) -> Self {
        V3([self.0[0] * k, self.0[1] * k, self.0[2] * k])
    }
    /// `a · b`.
    #[inline(always)]
    pub fn dot(self, b: Self) -> S {
        self.0[0] * b.0[0] + self.0[1] * b.0[1] + self.0[2] * b.0[2]
    }
    /// `a × b`.
    #[inline(always)]
    pub fn cross(self, b: Self) -> Self {
        let (a, b) = (self.0, b.0);
        V3([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])
    }
}

/// A 3×3 matrix, row-major.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct M3<S>(pub [[S; 3]; 3]);

impl<S: Num> M3<S> {
    /// The identity.
    #[inline(always)]
    pub fn identity() -> Self {
        let (o, z) = (S::of(1.0), S::of(0.0));
        M3([[o, z, z], [z, o, z], [z, z, o]])
    }
    /// From `f64` rows.
    #[inline(always)]
    pub fn of(m: [[f64; 3]; 3]) -> Self {
        M3([V3::of(m[0]).0, V3::of(m[1]).0, V3::of(m[2]).0])
    }
    /// Column `j`.
    #[inline(always)]
    pub fn col(&self, j: usize) -> V3<S> {
        V3([self.0[0][j], self.0[1][j], self.0[2][j]])
    }
    /// `A v`.
    #[inline(always)]
    pub fn mul_v(&self, v: V3<S>) -> V3<S> {
        let m = &self.0;
        V3([V3(m[0]).dot(v), V3(m[1]).dot(v), V3(m[2]).dot(v)])
    }
    /// `Aᵀ v`.
    #[inline(always)]
    pub fn tr_mul_v(&self, v: V3<S>) -> V3<S> {
        V3([self.col(0).dot(v), self.col(1).dot(v), self.col(2).dot(v)])
    }
    /// `A B`.
    #[inline(always)]
    pub fn mul(&self, b: &Self) -> Self {
        let c = [b.col(0), b.col(1), b.col(2)];
        let row = |i: usize| [V3(self.0[i]).dot(c[0]), V3(self.0[i]).dot(c[1]), V3(self.0[i]).dot(c[2])];
        M3([row(0), row(1), row(2)])
    }
    /// `Aᵀ`.
    #[inline(always)]
    pub fn transpose(&self) -> Self {
        M3([self.col(0).0, self.col(1).0, self.col(2).0])
    }
    /// `A + B`.
    #[inline(always)]
    pub fn add(&self, b: &Self) -> Self {
        M3([
            V3(self.0[0]).add(V3(b.0[0])).0,
            V3(self.0[1]).add(V3(b.0[1])).0,
            V3(self.0[2]).add(V3(b.0[2])).0,
        ])
    }
}

/// A spatial motion vector: angular velocity `w` and the velocity `v` of the frame's origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Motion<S> {
    /// Angular part `[rad/s]`.
    pub w: V3<S>,
    /// Linear part `[m/s]`.
    pub v: V3<S>,
}

/// A spatial force vector: moment `n` about the frame's origin and force `f`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Force<S> {
    /// Moment `[N·m]`.
    pub n: V3<S>,
    /// Force `[N]`.
    pub f: V3<S>,
}

impl<S: Num> Motion<S> {
    /// Zero motion.
    #[inline(always)]
    pub fn zero() -> Self {
        Motion { w: V3::zero(), v: V3::zero() }
    }
    /// `k a`.
    #[inline(always)]
    pub fn scale(self, k: S) -> Self {
        Motion { w: self.w.scale(k), v: self.v.scale(k) }
    }
    /// The motion cross product `self ×ₘ m = (ω × ω₂, ω × v₂ + v × ω₂)`.
    #[inline(always)]
    pub fn cross(self, m: Self) -> Self {
        Motion { w: self.w.cross(m.w), v: self.w.cross(m.v).add(self.v.cross(m.w)) }
    }
    /// The force cross product `self ×* f = (ω × n + v × f, ω × f)`.
    #[inline(always)]
    pub fn cross_force(self, f: Force<S>) -> Force<S> {
        Force { n: self.w.cross(f.n).add(self.v.cross(f.f)), f: self.w.cross(f.f) }
    }
    /// The power pairing `m · f = ω · n + v · f`.
    #[inline(always)]
    pub fn dot(self, f: Force<S>) -> S {
        self.w.dot(f.n) + self.v.dot(f.f)
    }
    /// As six numbers `(ω, v)`.
    #[inline(always)]
    pub fn to_array(self) -> [S; 6] {
        [self.w.0[0], self.w.0[1], self.w.0[2], self.v.0[0], self.v.0[1], self.v.0[2]]
    }
}

impl<S: Num> Force<S> {
    /// Zero force.
    #[inline(always)]
    pub fn zero() -> Self {
        Force { n: V3::zero(), f: V3::zero() }
    }
    /// `k a`.
    #[inline(always)]
    pub fn scale(self, k: S) -> Self {
        Force { n: self.n.scale(k), f: self.f.scale(k) }
    }
    /// As six numbers `(n, f)`.
    #[inline(always)]
    pub fn to_array(self) -> [S; 6] {
        [self.n.0[0], self.n.0[1], self.n.0[2], self.f.0[0], self.f.0[1], self.f.0[2]]
    }
    /// From six numbers `(n, f)`.
    #[inline(always)]
    pub fn from_array(a: [S; 6]) -> Self {
        Force { n: V3([a[0], a[1], a[2]]), f: V3([a[3], a[4], a[5]]) }
    }
}

// The vector sums as operators (`a + b`, `a − b`, `−a`), lane by lane.
impl<S: Num> Add for V3<S> {
    type Output = Self;
    #[inline(always)]
    fn add(self, b: Self) -> Self {
        V3([self.0[0] + b.0[0], self.0[1] + b.0[1], self.0[2] + b.0[2]])
    }
}

impl<S: Num> Sub for V3<S> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, b: Self) -> Self {
        V3([self.0[0] - b.0[0], self.0[1] - b.0[1], self.0[2] - b.0[2]])
    }
}

impl<S: Num> Neg for V3<S> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        V3([-self.0[0], -self.0[1], -self.0[2]])
    }
}

impl<S: Num> Add for Motion<S> {
    type Output = Self;
    #[inline(always)]
    fn add(self, b: Self) -> Self {
        Motion { w: self.w + b.w, v: self.v + b.v }
    }
}

impl<S: Num> Add for Force<S> {
    type Output = Self;
    #[inline(always)]
    fn add(self, b: Self) -> Self {
        Force { n: self.n + b.n, f: self.f + b.f }
    }
}

impl<S: Num> Sub for Force<S> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, b: Self) -> Self {
        Force { n: self.n - b.n, f: self.f - b.f }
    }
}

/// The pose of a child frame in its parent: `rot` (child axes as columns), `pos` (child origin) `[m]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Xform<S> {
    /// Rotation, child to parent coordinates.
    pub rot: M3<S>,
    /// Child origin in parent coordinates `[m]`.
    pub pos: V3<S>,
}

impl<S: Num> Xform<S> {
    /// The identity pose.
    #[inline(always)]
    pub fn identity() -> Self {
        Xform { rot: M3::identity(), pos: V3::zero() }
    }
    /// `self ∘ b`: the pose of `b`'s child in `self`'s parent.
    #[inline(always)]
    pub fn compose(&self, b: &Self) -> Self {
        Xform { rot: self.rot.mul(&b.rot), pos: self.rot.mul_v(b.pos).add(self.pos) }
    }
    /// A point of the child frame in parent coordinates.
    #[inline(always)]
    pub fn point(&self, p: V3<S>) -> V3<S> {
        self.rot.mul_v(p).add(self.pos)
    }
    /// A parent-frame motion in child coordinates: `ω' = Rᵀ ω`, `v' = Rᵀ (v − p × ω)`.
    #[inline(always)]
    pub fn motion_to_child(&self, m: Motion<S>) -> Motion<S> {
        Motion { w: self.rot.tr_mul_v(m.w), v: self.rot.tr_mul_v(m.v.sub(self.pos.cross(m.w))) }
    }
    /// A child-frame force in parent coordinates: `f = R f'`, `n = R n' + p × f`.
    #[inline(always)]
    pub fn force_to_parent(&self, x: Force<S>) -> Force<S> {
        let f = self.rot.mul_v(x.f);
        Force { n: self.rot.mul_v(x.n).add(self.pos.cross(f)), f }
    }
}

/// A 6×6 matrix (articulated-body inertias), rows and columns ordered `(angular, linear)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct M6<S>(pub [[S; 6]; 6]);

impl<S: Num> M6<S> {
    /// `A m` for a motion `m`, read as a force (an inertia acting on a motion).
    #[inline(always)]
    pub fn mul_motion(&self, m: Motion<S>) -> Force<S> {
        let x = m.to_array();
        let mut out = [S::of(0.0); 6];
        for i in 0..6 {
            let r = &self.0[i];
            out[i] = r[0] * x[0] + r[1] * x[1] + r[2] * x[2] + r[3] * x[3] + r[4] * x[4] + r[5] * x[5];
        }
        Force::from_array(out)
    }
    /// Column `j`, read as a force.
    #[inline(always)]
    pub fn col_force(&self, j: usize) -> Force<S> {
        let mut out = [S::of(0.0); 6];
        for i in 0..6 {
            out[i] = self.0[i][j];
        }
        Force::from_array(out)
    }
}

impl<S: Num> M6<S> {
    /// The symmetric articulated inertia `self` of a child frame, expressed in the parent of `x`:
    /// `Xᵀ I X` for the motion transform `X`, by 3×3 blocks. With `I = [[A, B], [Bᵀ, C]]`,
    /// `A' = R A Rᵀ` (and so `B'`, `C'`), `Q = [p]× C'`, `T = [p]× B'ᵀ`, `W = [p]× Qᵀ`:
    /// `[[A' + T + Tᵀ + W, B' + Q], [(B' + Q)ᵀ, C']]` — about a third of the flops of two 6×6
    /// products.
    #[inline(always)]
    pub fn to_parent(&self, x: &Xform<S>) -> M6<S> {
        let blk = |r0: usize, c0: usize| {
            M3([
                [self.0[r0][c0], self.0[r0][c0 + 1], self.0[r0][c0 + 2]],
                [self.0[r0 + 1][c0], self.0[r0 + 1][c0 + 1], self.0[r0 + 1][c0 + 2]],
                [self.0[r0 + 2][c0], self.0[r0 + 2][c0 + 1], self.0[r0 + 2][c0 + 2]],
            ])
        };
        let r = &x.rot;
        let rt = r.transpose();
        let a = r.mul(&blk(0, 0)).mul(&rt);
        let b = r.mul(&blk(0, 3)).mul(&rt);
        let c = r.mul(&blk(3, 3)).mul(&rt);
        let p = x.pos;
        // [p]× M, column by column: p × M_col.
        let px_cols = |cols: [V3<S>; 3]| {
            let k = [p.cross(cols[0]), p.cross(cols[1]), p.cross(cols[2])];
            M3([
                [k[0].0[0], k[1].0[0], k[2].0[0]],
                [k[0].0[1], k[1].0[1], k[2].0[1]],
                [k[0].0[2], k[1].0[2], k[2].0[2]],
            ])
        };
        let q = px_cols([c.col(0), c.col(1), c.col(2)]);
        let t = px_cols([V3(b.0[0]), V3(b.0[1]), V3(b.0[2])]);
        let w = px_cols([V3(q.0[0]), V3(q.0[1]), V3(q.0[2])]);
        let z = S::of(0.0);
        let mut out = [[z; 6]; 6];
        for i in 0..3 {
            for j in 0..3 {
                out[i][j] = a.0[i][j] + t.0[i][j] + t.0[j][i] + w.0[i][j];
                let tr = b.0[i][j] + q.0[i][j];
                out[i][j + 3] = tr;
                out[j + 3][i] = tr;
                out[i + 3][j + 3] = c.0[i][j];
            }
        }
        M6(out)
    }
}

/// A spatial inertia about a frame's origin: mass `m` `[kg]`, first moment `h = m c` `[kg·m]`
/// and rotational inertia `ī` about the origin `[kg·m²]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inertia<S> {
    /// Mass `[kg]`.
    pub m: S,
    /// First moment `m c` `[kg·m]`.
    pub h: V3<S>,
    /// Rotational inertia about the frame's origin `[kg·m²]`.
    pub i: M3<S>,
}

impl<S: Num> Inertia<S> {
    /// No mass.
    #[inline(always)]
    pub fn zero() -> Self {
        Inertia { m: S::of(0.0), h: V3::zero(), i: M3([[S::of(0.0); 3]; 3]) }
    }
    /// `I (ω, v) = (ī ω + h × v, m v − h × ω)`.
    #[inline(always)]
    pub fn mul_motion(&self, x: Motion<S>) -> Force<S> {
        Force { n: self.i.mul_v(x.w).add(self.h.cross(x.v)), f: x.v.scale(self.m).sub(self.h.cross(x.w)) }
    }
    /// `a + b` (both about the same origin, in the same axes).
    #[inline(always)]
    pub fn add(&self, b: &Self) -> Self {
        Inertia { m: self.m + b.m, h: self.h.add(b.h), i: self.i.add(&b.i) }
    }
    /// This inertia, given in the child frame of `x`, about the parent's origin in parent axes:
    /// `h' = R h + m p`, `ī' = R ī Rᵀ − (a pᵀ + p aᵀ) + 2 (a·p) 1 − m (p pᵀ − |p|² 1)` with `a = R h`
    /// (the parallel-axis theorem for a frame moved by `p`).
    #[inline(always)]
    pub fn to_parent(&self, x: &Xform<S>) -> Self {
        let a = x.rot.mul_v(self.h);
        let p = x.pos;
        let rir = x.rot.mul(&self.i).mul(&x.rot.transpose());
        let ap = a.dot(p);
        let pp = p.dot(p);
        let diag = (ap + ap) + self.m * pp;
        let mut i = rir.0;
        for r in 0..3 {
            for c in 0..3 {
                i[r][c] = i[r][c] - (a.0[r] * p.0[c] + p.0[r] * a.0[c]) - self.m * (p.0[r] * p.0[c]);
            }
            i[r][r] = i[r][r] + diag;
        }
        Inertia { m: self.m, h: a.add(p.scale(self.m)), i: M3(i) }
    }
    /// The 6×6 matrix of this inertia, `[[ī, [h]×], [−[h]×, m 1]]`.
    #[inline(always)]
    pub fn matrix(&self) -> M6<S> {
        let z = S::of(0.0);
        let mut x = [[z; 6]; 6];
        let h = self.h.0;
        let hx = [[z, -h[2], h[1]], [h[2], z, -h[0]], [-h[1], h[0], z]];
        for r in 0..3 {
            for c in 0..3 {
                x[r][c] = self.i.0[r][c];
                x[r][c + 3] = hx[r][c];
                x[r + 3][c] = -hx[r][c];
            }
            x[r + 3][r + 3] = self.m;
        }
        M6(x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The 6×6 matrix of [`Xform::motion_to_child`] (rows and columns ordered `(ω, v)`):
    /// `[[Rᵀ, 0], [−Rᵀ [p]×, Rᵀ]]` — the textbook form the block formulas are checked against.
    fn motion_to_child_matrix(x: &Xform<f64>) -> M6<f64> {
        let mut m = [[0.0; 6]; 6];
        let rt = x.rot.transpose();
        // −Rᵀ [p]×: row i of Rᵀ is column i of R; (−Rᵀ [p]× w)_i = −r_i · (p × w) = (p × r_i) · w.
        for i in 0..3 {
            let pr = x.pos.cross(x.rot.col(i));
            for j in 0..3 {
                m[i][j] = rt.0[i][j];
                m[i + 3][j + 3] = rt.0[i][j];
                m[i + 3][j] = pr.0[j];
            }
        }
        M6(m)
    }

    /// `Xᵀ A X` by two 6×6 products.
    fn congruence(a: &M6<f64>, x: &M6<f64>) -> M6<f64> {
        let mut out = [[0.0; 6]; 6];
        for i in 0..6 {
            for j in 0..6 {
                out[i][j] =
                    (0..6).map(|k| (0..6).map(|l| x.0[k][i] * a.0[k][l] * x.0[l][j]).sum::<f64>()).sum();
            }
        }
        M6(out)
    }

    /// The block formula of [`M6::to_parent`] is `Xᵀ I X` with the 6×6 motion transform, and
    /// [`Inertia::to_parent`] is the same congruence on a rigid body's inertia.
    #[test]
    fn block_transform_is_the_six_by_six_congruence() {
        let rot = {
            let (s, c) = (0.3f64.sin(), 0.3f64.cos());
            let (s2, c2) = (1.1f64.sin(), 1.1f64.cos());
            M3([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]).mul(&M3([
                [1.0, 0.0, 0.0],
                [0.0, c2, -s2],
                [0.0, s2, c2],
            ]))
        };
        let x = Xform { rot, pos: V3([0.2, -0.5, 0.7]) };
        let body = Inertia {
            m: 2.5,
            h: V3([0.1, 0.3, -0.2]),
            i: M3([[0.4, 0.01, -0.02], [0.01, 0.5, 0.03], [-0.02, 0.03, 0.6]]),
        };
        let mut ia = body.matrix();
        // An articulated inertia is a rigid one minus a rank-one update.
        let u = [0.1, 0.2, 0.3, -0.1, 0.4, 0.05];
        for r in 0..6 {
            for c in 0..6 {
                ia.0[r][c] -= u[r] * u[c];
            }
        }
        let xm = motion_to_child_matrix(&x);
        for (fast, slow) in [
            (ia.to_parent(&x), congruence(&ia, &xm)),
            (body.to_parent(&x).matrix(), congruence(&body.matrix(), &xm)),
        ] {
            for r in 0..6 {
                for c in 0..6 {
                    assert!(
                        (fast.0[r][c] - slow.0[r][c]).abs() < 1e-14,
                        "[{r}][{c}]: {} vs {}",
                        fast.0[r][c],
                        slow.0[r][c]
                    );
                }
            }
        }
    }
}
