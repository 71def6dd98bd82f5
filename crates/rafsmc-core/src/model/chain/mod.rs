//! A serial kinematic chain of `N` revolute or prismatic joints: the rigid-body model of any
//! fixed-base arm (a UR5, a Panda, the paper's 3R arm), built once from a [`ChainConfig`] (the
//! std crate's URDF importer writes one) and evaluated by the algorithms of [`algorithms`] on a
//! scratch [`ChainData`].
//!
//! The model follows URDF: joint `i` sits at a fixed `origin` pose in its parent link's frame and
//! moves its child link about (revolute) or along (prismatic) a unit `axis` of that frame; each
//! child link carries an inertial (mass, centre of mass, inertia about the centre of mass). The
//! chain's base is the root link, fixed; gravity is a vector in its frame (default
//! `[0, 0, −9.81]` `[m/s²]`).
//!
//! Internally each body frame is *aligned*: rotated once, at build time, so that its joint's
//! axis is `z` (for an axis along `±x`, `±y`, `±z` by an exact permutation, so no rounding is
//! added). A joint transform is then a rotation about `z` or a shift along it, and a joint's
//! motion subspace a unit vector, as Pinocchio's `JointModelRZ` / `PZ` — the reason the chain's
//! algorithms run at the cost of Pinocchio's axis-specialised joints for any axis.
//! [`Chain::link_offset`] maps an aligned body frame back to its URDF link frame.
//!
//! ```
//! use rafsmc_core::model::chain::{Chain, ChainConfig, JointConfig, JointKind, LinkInertial, Pose};
//! use rafsmc_core::Dynamics;
//! use nalgebra::Vector1;
//! // A 1 kg point mass on a 0.5 m massless rod, swinging about y in a vertical plane.
//! let joint = JointConfig {
//!     kind: JointKind::Revolute,
//!     axis: [0.0, 1.0, 0.0],
//!     origin: Pose::IDENTITY,
//!     inertial: LinkInertial { mass: 1.0, com: [0.5, 0.0, 0.0], inertia: [[0.0; 3]; 3] },
//!     armature: 0.0,
//! };
//! let chain = Chain::<1>::new(&ChainConfig { joints: [joint], tool: Pose::IDENTITY, gravity: [0.0, 0.0, -9.81] })?;
//! let m = chain.mass_matrix(&Vector1::new(0.0));
//! assert!((m[(0, 0)] - 0.25).abs() < 1e-15); // m r² [kg·m²]
//! let g = chain.gravity(&Vector1::new(0.0));
//! // A positive turn about y lowers the mass (x → −z): g = ∂V/∂q = −m g₀ r [N·m].
//! assert!((g[0] + 9.81 * 0.5).abs() < 1e-12);
//! # Ok::<(), rafsmc_core::Error>(())
//! ```
use core::ops::Neg;

use nalgebra::{SMatrix, SVector};

use crate::model::{Dynamics, Matrix, Vector};
use crate::scalar::Real;
use crate::Error;

pub mod algorithms;
pub mod spatial;

pub use algorithms::ChainData;
use spatial::{Inertia, Num, Xform, M3, V3};

/// The most joints a chain holds through the std crate's runtime-sized arm (`Chain<N>` itself
/// takes any `N ≥ 1`).
pub const MAX_JOINTS: usize = 8;

/// How a joint moves its child link.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum JointKind {
    /// Rotation about the axis `[rad]` (URDF `revolute` and `continuous`).
    Revolute,
    /// Translation along the axis `[m]`.
    Prismatic,
}

/// A rigid pose: rotation (rows of the matrix whose columns are the child's axes in the parent)
/// and translation `[m]`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Pose {
    /// Rotation matrix, row-major (child to parent coordinates).
    pub rot: [[f64; 3]; 3],
    /// Translation `[m]`.
    pub pos: [f64; 3],
}

impl Pose {
    /// No rotation, no translation.
    pub const IDENTITY: Pose =
        Pose { rot: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], pos: [0.0; 3] };

    /// URDF's `<origin xyz rpy>`: `R = Rz(yaw) Ry(pitch) Rx(roll)` (fixed-axis roll, pitch, yaw).
    pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Pose {
        let (sr, cr) = rpy[0].sincos();
        let (sp, cp) = rpy[1].sincos();
        let (sy, cy) = rpy[2].sincos();
        Pose {
            rot: [
                [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                [-sp, cp * sr, cp * cr],
            ],
            pos: xyz,
        }
    }

    /// `self ∘ b`: `b` given in `self`'s child frame, as a pose in `self`'s parent.
    pub fn compose(&self, b: &Pose) -> Pose {
        let x = self.xform::<f64>().compose(&b.xform());
        Pose { rot: x.rot.0, pos: x.pos.0 }
    }

    /// The inverse pose.
    pub fn inverse(&self) -> Pose {
        let rt = M3(self.rot).transpose();
        Pose { rot: rt.0, pos: rt.mul_v(V3(self.pos)).neg().0 }
    }

    /// A point of the child frame in the parent `[m]`.
    pub fn point(&self, p: [f64; 3]) -> [f64; 3] {
        self.xform::<f64>().point(V3(p)).0
    }

    /// As a 4×4 homogeneous matrix, row-major.
    pub fn matrix(&self) -> [[f64; 4]; 4] {
        let r = &self.rot;
        let p = &self.pos;
        [
            [r[0][0], r[0][1], r[0][2], p[0]],
            [r[1][0], r[1][1], r[1][2], p[1]],
            [r[2][0], r[2][1], r[2][2], p[2]],
            [0.0, 0.0, 0.0, 1.0],
        ]
    }

    fn xform<S: Num>(&self) -> Xform<S> {
        Xform { rot: M3::of(self.rot), pos: V3::of(self.pos) }
    }
}

/// A link's inertial: mass `[kg]`, centre of mass `[m]` and inertia about the centre of mass
/// `[kg·m²]`, both in the link's frame.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct LinkInertial {
    /// Mass `[kg]`, `≥ 0`.
    pub mass: f64,
    /// Centre of mass in the link frame `[m]`.
    pub com: [f64; 3],
    /// Inertia about the centre of mass, link-frame axes `[kg·m²]`: symmetric, positive
    /// semidefinite, principal moments obeying the triangle inequality.
    pub inertia: [[f64; 3]; 3],
}

impl LinkInertial {
    /// No mass, no inertia.
    pub const NONE: LinkInertial = LinkInertial { mass: 0.0, com: [0.0; 3], inertia: [[0.0; 3]; 3] };

    /// `self` and `other` as one rigid body, `other` given in a frame at `pose` in `self`'s: masses
    /// added, centres of mass averaged, inertias moved to the common centre by the parallel-axis
    /// theorem (how URDF fixed joints are merged).
    pub fn merged(&self, other: &LinkInertial, pose: &Pose) -> LinkInertial {
        let m = self.mass + other.mass;
        let c2 = pose.point(other.com);
        let r = M3(pose.rot);
        let i2 = r.mul(&M3(other.inertia)).mul(&r.transpose());
        let com = if m > 0.0 {
            let mut c = [0.0; 3];
            for k in 0..3 {
                c[k] = (self.mass * self.com[k] + other.mass * c2[k]) / m;
            }
            c
        } else {
            self.com
        };
        let shift = |mass: f64, c: [f64; 3]| {
            let d = [c[0] - com[0], c[1] - com[1], c[2] - com[2]];
            let dd = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            let mut out = [[0.0; 3]; 3];
            for r in 0..3 {
                for c in 0..3 {
                    out[r][c] = mass * ((if r == c { dd } else { 0.0 }) - d[r] * d[c]);
                }
            }
            M3(out)
        };
        let inertia = M3(self.inertia).add(&shift(self.mass, self.com)).add(&i2).add(&shift(other.mass, c2));
        LinkInertial { mass: m, com, inertia: inertia.0 }
    }

    /// Checks the inertial is physical; `Err(reason)` says which condition fails.
    pub fn check(&self) -> Result<(), &'static str> {
        let finite = self.mass.is_finite()
            && self.com.iter().all(|x| x.is_finite())
            && self.inertia.iter().flatten().all(|x| x.is_finite());
        if !finite {
            return Err("must be finite");
        }
        if self.mass < 0.0 {
            return Err("mass must be >= 0");
        }
        let i = &self.inertia;
        let scale = i[0][0].abs() + i[1][1].abs() + i[2][2].abs();
        let tol = 1e-9 * scale + 1e-300;
        for (r, c) in [(0, 1), (0, 2), (1, 2)] {
            if (i[r][c] - i[c][r]).abs() > tol {
                return Err("inertia must be symmetric");
            }
        }
        if !psd3(i, tol) {
            return Err("inertia must be positive semidefinite");
        }
        // The principal moments obey the triangle inequality exactly when tr(I)/2 · 1 − I is
        // positive semidefinite (λ1 + λ2 ≥ λ3 ⇔ tr/2 − λ3 ≥ 0): rotation-invariant, and for a
        // diagonal tensor the textbook Ixx + Iyy ≥ Izz, …
        let half = 0.5 * (i[0][0] + i[1][1] + i[2][2]);
        let mut t = [[0.0; 3]; 3];
        for r in 0..3 {
            for c in 0..3 {
                t[r][c] = if r == c { half } else { 0.0 } - i[r][c];
            }
        }
        if !psd3(&t, tol) {
            return Err("inertia breaks the triangle inequality (Ixx + Iyy >= Izz, ...)");
        }
        Ok(())
    }
}

/// Every principal minor of the symmetric `a` is `≥ −tol` (scaled by its order).
fn psd3(a: &[[f64; 3]; 3], tol: f64) -> bool {
    let d = [a[0][0], a[1][1], a[2][2]];
    if d.iter().any(|&x| x < -tol) {
        return false;
    }
    let t2 = tol * (d[0].abs() + d[1].abs() + d[2].abs()) + tol * tol;
    let m01 = a[0][0] * a[1][1] - a[0][1] * a[1][0];
    let m02 = a[0][0] * a[2][2] - a[0][2] * a[2][0];
    let m12 = a[1][1] * a[2][2] - a[1][2] * a[2][1];
    if m01 < -t2 || m02 < -t2 || m12 < -t2 {
        return false;
    }
    let det = a[0][0] * m12 - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
        + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
    det >= -t2 * (d[0].abs() + d[1].abs() + d[2].abs() + tol)
}

/// One joint and the link it moves, as URDF gives them.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct JointConfig {
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// The joint axis in the joint frame (any non-zero finite vector; normalised here).
    pub axis: [f64; 3],
    /// The joint frame's pose in the parent link's frame (URDF `<joint><origin>`).
    pub origin: Pose,
    /// The child link's inertial, in the child link's frame.
    pub inertial: LinkInertial,
    /// Reflected rotor inertia `[kg·m² | kg]`, added to the mass matrix's diagonal
    /// (Pinocchio's `model.armature`), `≥ 0`.
    pub armature: f64,
}

/// Everything a [`Chain`] is built from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainConfig<const N: usize> {
    /// The joints, root to tip.
    pub joints: [JointConfig; N],
    /// The tool frame's pose in the last link's frame.
    pub tool: Pose,
    /// Gravity in the base frame `[m/s²]`.
    pub gravity: [f64; 3],
}

/// One joint of a built chain, in its aligned frame (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Joint<S> {
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// The aligned joint frame (before the joint's motion) in the parent's aligned frame.
    pub placement: Xform<S>,
    /// The body's spatial inertia in its aligned frame.
    pub inertia: Inertia<S>,
    /// Armature `[kg·m² | kg]`.
    pub armature: S,
}

/// An `N`-joint serial chain, immutable once built; the algorithms take it and a [`ChainData`].
#[derive(Debug, Clone, PartialEq)]
pub struct Chain<const N: usize, S: Num = f64> {
    /// The joints, root to tip.
    pub joints: [Joint<S>; N],
    /// The tool frame in the last aligned body frame.
    pub tool: Xform<S>,
    /// Gravity in the base frame `[m/s²]`.
    pub gravity: V3<S>,
    /// Per joint, the URDF link frame's pose in the aligned body frame.
    link_offsets: [Pose; N],
    config: ChainConfig<N>,
}

/// A rotation taking `z` to the unit axis `a`: an exact permutation (with signs) for `±x`, `±y`,
/// `±z`, else columns `(u, a × u, a)` with `u ⟂ a`.
fn align_z(a: [f64; 3]) -> [[f64; 3]; 3] {
    let cols: [[f64; 3]; 3] = match a {
        [0.0, 0.0, 1.0] => [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        [0.0, 0.0, -1.0] => [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]],
        [1.0, 0.0, 0.0] => [[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]],
        [-1.0, 0.0, 0.0] => [[0.0, 1.0, 0.0], [0.0, 0.0, -1.0], [-1.0, 0.0, 0.0]],
        [0.0, 1.0, 0.0] => [[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        [0.0, -1.0, 0.0] => [[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]],
        _ => {
            // The basis vector least aligned with a.
            let k = (0..3).fold(0, |k, i| if a[i].abs() < a[k].abs() { i } else { k });
            let mut e = [0.0; 3];
            e[k] = 1.0;
            let u = V3(a).cross(V3(e));
            let u = u.scale(1.0 / u.dot(u).sqrt());
            let v = V3(a).cross(u);
            [u.0, v.0, a]
        }
    };
    // Columns to rows.
    M3(cols).transpose().0
}

fn is_rotation(r: &[[f64; 3]; 3]) -> bool {
    let m = M3(*r);
    let p = m.transpose().mul(&m);
    (0..3).all(|i| (0..3).all(|j| (p.0[i][j] - if i == j { 1.0 } else { 0.0 }).abs() < 1e-9))
}

const JOINT_FIELDS: [&str; 5] = [
    "chain.joints.axis",
    "chain.joints.origin",
    "chain.joints.inertial",
    "chain.joints.armature",
    "chain.gravity",
];

impl<const N: usize> ChainConfig<N> {
    /// Checks every joint: a finite non-zero axis, a finite origin with a rotation matrix, a
    /// physical inertial ([`LinkInertial::check`]), a finite armature `≥ 0`; a finite tool pose
    /// and gravity. Errors name the field and the joint's index.
    pub fn validate(&self) -> Result<(), Error> {
        if N == 0 {
            return Err(Error::SizeMismatch { field: "chain.joints", expected: 1, found: 0 });
        }
        for (i, j) in self.joints.iter().enumerate() {
            let n2 = j.axis.iter().map(|x| x * x).sum::<f64>();
            if !j.axis.iter().all(|x| x.is_finite()) {
                return Err(Error::invalid_at(JOINT_FIELDS[0], i, n2, "must be finite"));
            }
            if !n2.is_finite() || n2 <= 0.0 {
                return Err(Error::invalid_at(JOINT_FIELDS[0], i, n2.sqrt(), "must have a non-zero length"));
            }
            check_pose(JOINT_FIELDS[1], Some(i), &j.origin)?;
            if let Err(reason) = j.inertial.check() {
                return Err(Error::invalid_at(JOINT_FIELDS[2], i, j.inertial.mass, reason));
            }
            if !(j.armature.is_finite() && j.armature >= 0.0) {
                return Err(Error::invalid_at(JOINT_FIELDS[3], i, j.armature, "must be finite and >= 0"));
            }
        }
        check_pose("chain.tool", None, &self.tool)?;
        for (k, g) in self.gravity.iter().enumerate() {
            if !g.is_finite() {
                return Err(Error::invalid_at(JOINT_FIELDS[4], k, *g, "must be finite"));
            }
        }
        Ok(())
    }
}

fn check_pose(field: &'static str, index: Option<usize>, p: &Pose) -> Result<(), Error> {
    let bad = p.rot.iter().flatten().chain(p.pos.iter()).find(|x| !x.is_finite());
    if let Some(&x) = bad {
        return Err(Error::InvalidParameter { field, index, value: x, reason: "must be finite" });
    }
    if !is_rotation(&p.rot) {
        return Err(Error::InvalidParameter {
            field,
            index,
            value: p.rot[0][0],
            reason: "rotation must be orthonormal",
        });
    }
    Ok(())
}

impl<const N: usize, S: Num> Chain<N, S> {
    /// Builds the chain in scalar `S` (`f64`, `f32`, lanes); the aligned frames and inertias are
    /// computed in `f64` and rounded once. Fails if [`ChainConfig::validate`] does, or with
    /// [`Error::NotPositiveDefinite`] when the mass matrix is singular at `q = 0` (a joint that
    /// moves no mass: links without inertia).
    pub fn new(config: &ChainConfig<N>) -> Result<Self, Error> {
        config.validate()?;
        let mut aligned = [[[0.0; 3]; 3]; N];
        for (i, j) in config.joints.iter().enumerate() {
            let n = j.axis.iter().map(|x| x * x).sum::<f64>().sqrt();
            let a = if n == 1.0 { j.axis } else { [j.axis[0] / n, j.axis[1] / n, j.axis[2] / n] };
            aligned[i] = align_z(a);
        }
        let mut link_offsets = [Pose::IDENTITY; N];
        for i in 0..N {
            link_offsets[i] = Pose { rot: aligned[i], pos: [0.0; 3] }.inverse();
        }
        let parent = |i: usize| if i == 0 { None } else { Some(&aligned[i - 1]) };
        let joints = core::array::from_fn(|i| build_joint::<S>(&config.joints[i], &aligned[i], parent(i)));
        let tool: Xform<f64> = link_offsets[N - 1].compose(&config.tool).xform();
        // Singular at q = 0? Checked in f64 whatever S is.
        let f64_chain = Chain::<N, f64> {
            joints: core::array::from_fn(|i| build_joint::<f64>(&config.joints[i], &aligned[i], parent(i))),
            tool,
            gravity: V3::of(config.gravity),
            link_offsets,
            config: *config,
        };
        let mut data = ChainData::<N, f64>::new();
        if !spd(&algorithms::crba(&f64_chain, &mut data, &[0.0; N])) {
            return Err(Error::NotPositiveDefinite);
        }
        Ok(Chain {
            joints,
            tool: tool_s(&tool),
            gravity: V3::of(config.gravity),
            link_offsets,
            config: *config,
        })
    }

    /// The configuration this chain was built from.
    pub fn config(&self) -> &ChainConfig<N> {
        &self.config
    }

    /// The pose of joint `i`'s URDF link frame in its aligned body frame: link pose =
    /// `data.world[i] ∘ link_offset(i)`.
    pub fn link_offset(&self, i: usize) -> &Pose {
        &self.link_offsets[i]
    }
}

/// A joint in its aligned frame: placement `(R_a,parent)ᵀ ∘ origin ∘ R_a`; the inertial about the
/// aligned origin, `h = m c`, `ī = I_c + m (|c|² 1 − c cᵀ)` — computed in f64, rounded once to `S`.
fn build_joint<S: Num>(j: &JointConfig, aligned: &[[f64; 3]; 3], parent: Option<&[[f64; 3]; 3]>) -> Joint<S> {
    let ra = Pose { rot: *aligned, pos: [0.0; 3] };
    let parent_offset = parent.map_or(Pose::IDENTITY, |p| Pose { rot: *p, pos: [0.0; 3] }.inverse());
    let placement = parent_offset.compose(&j.origin).compose(&ra);
    let rt = M3(*aligned).transpose();
    let c = rt.mul_v(V3(j.inertial.com));
    let ic = rt.mul(&M3(j.inertial.inertia)).mul(&M3(*aligned));
    let m = j.inertial.mass;
    let mut ibar = ic.0;
    let cc = c.dot(c);
    for r in 0..3 {
        for k in 0..3 {
            ibar[r][k] += m * ((if r == k { cc } else { 0.0 }) - c.0[r] * c.0[k]);
        }
    }
    Joint {
        kind: j.kind,
        placement: placement.xform(),
        inertia: Inertia { m: S::of(m), h: V3::of(c.scale(m).0), i: M3::of(ibar) },
        armature: S::of(j.armature),
    }
}

fn tool_s<S: Num>(x: &Xform<f64>) -> Xform<S> {
    Xform { rot: M3::of(x.rot.0), pos: V3::of(x.pos.0) }
}

/// Cholesky succeeds with every pivot positive and finite.
fn spd<const N: usize>(m: &[[f64; N]; N]) -> bool {
    let mut l = *m;
    for j in 0..N {
        let mut d = l[j][j];
        for k in 0..j {
            d -= l[j][k] * l[j][k];
        }
        // Relative to the diagonal: a pivot at rounding level is a singular matrix.
        if !d.is_finite() || d <= 1e-12 * m[j][j].abs() {
            return false;
        }
        let r = d.sqrt();
        l[j][j] = r;
        for i in j + 1..N {
            let mut s = l[i][j];
            for k in 0..j {
                s -= l[i][k] * l[j][k];
            }
            l[i][j] = s / r;
        }
    }
    true
}

/// At and above this many joints [`Chain::forward_dynamics`] runs the articulated-body algorithm;
/// below, CRBA + Cholesky (whichever `benches/rafsmc.rs`'s `chain` group measured faster).
pub const ABA_FROM_JOINTS: usize = 9;

fn arr<const N: usize, T: Real>(v: &SVector<T, N>) -> [T; N] {
    core::array::from_fn(|i| v[i])
}

impl<const N: usize, T: Real + Num> Chain<N, T> {
    /// Mass matrix `M(q)` `[kg·m²]` (CRBA), armature included; symmetric positive definite.
    pub fn mass_matrix(&self, q: &SVector<T, N>) -> SMatrix<T, N, N> {
        let m = algorithms::crba(self, &mut ChainData::new(), &arr(q));
        SMatrix::from_fn(|i, j| m[i][j])
    }

    /// Bias `C(q, q̇) q̇ + g(q)` `[N·m]` (RNEA with `q̈ = 0`).
    pub fn bias(&self, q: &SVector<T, N>, qd: &SVector<T, N>) -> SVector<T, N> {
        SVector::from(algorithms::rnea(self, &mut ChainData::new(), &arr(q), &arr(qd), &[T::zero(); N]))
    }

    /// Gravity torque `g(q)` `[N·m]` (RNEA with `q̇ = q̈ = 0`).
    pub fn gravity(&self, q: &SVector<T, N>) -> SVector<T, N> {
        let z = [T::zero(); N];
        SVector::from(algorithms::rnea(self, &mut ChainData::new(), &arr(q), &z, &z))
    }

    /// Inverse dynamics `τ = M q̈ + C q̇ + g` `[N·m]` (RNEA).
    pub fn inverse_dynamics(
        &self,
        q: &SVector<T, N>,
        qd: &SVector<T, N>,
        qdd: &SVector<T, N>,
    ) -> SVector<T, N> {
        SVector::from(algorithms::rnea(self, &mut ChainData::new(), &arr(q), &arr(qd), &arr(qdd)))
    }

    /// Coriolis matrix `C(q, q̇)` `[kg·m²/s]` from Christoffel symbols (`Ṁ − 2C` skew-symmetric).
    pub fn coriolis_matrix(&self, q: &SVector<T, N>, qd: &SVector<T, N>) -> SMatrix<T, N, N> {
        let c = algorithms::coriolis(self, &mut ChainData::new(), &arr(q), &arr(qd));
        SMatrix::from_fn(|i, j| c[i][j])
    }

    /// `M(q)` and the bias `C q̇ + g` together, the two terms every model-based law needs.
    pub fn dynamics_terms(&self, q: &SVector<T, N>, qd: &SVector<T, N>) -> (SMatrix<T, N, N>, SVector<T, N>) {
        let mut data = ChainData::new();
        let (q, qd) = (arr(q), arr(qd));
        algorithms::joint_transforms(self, &mut data, &q);
        let n = algorithms::rnea_at(self, &mut data, &qd, &[T::zero(); N]);
        let m = algorithms::crba_at(self, &mut data);
        (SMatrix::from_fn(|i, j| m[i][j]), SVector::from(n))
    }

    /// Forward dynamics `q̈ = M⁻¹ (τ − C q̇ − g)` `[rad/s²]`: ABA from [`ABA_FROM_JOINTS`] joints,
    /// CRBA + Cholesky below. Errors name the argument holding a non-finite value (`q`, `qd`,
    /// `tau`), or report [`Error::NotPositiveDefinite`].
    pub fn forward_dynamics(
        &self,
        q: &SVector<T, N>,
        qd: &SVector<T, N>,
        tau: &SVector<T, N>,
    ) -> Result<SVector<T, N>, Error> {
        for (name, v) in [("q", q), ("qd", qd), ("tau", tau)] {
            if let Some(i) = v.iter().position(|x| !x.is_finite()) {
                return Err(Error::invalid_at(name, i, v[i].to_f64(), "must be finite"));
            }
        }
        let mut data = ChainData::new();
        let (q, qd, tau) = (arr(q), arr(qd), arr(tau));
        let qdd = algorithms::forward_dynamics(self, &mut data, &q, &qd, &tau);
        if qdd.iter().all(|x| x.is_finite()) {
            Ok(SVector::from(qdd))
        } else {
            Err(Error::NotPositiveDefinite)
        }
    }

    /// The tool's geometric Jacobian in the base frame `6 × N`, linear rows first.
    pub fn jacobian(&self, q: &SVector<T, N>) -> SMatrix<T, 6, N> {
        let j = algorithms::jacobian(self, &mut ChainData::new(), &arr(q));
        SMatrix::from_fn(|r, c| j[r][c])
    }

    /// Kinetic energy `½ q̇ᵀ M q̇` `[J]`.
    pub fn kinetic_energy(&self, q: &SVector<T, N>, qd: &SVector<T, N>) -> T {
        T::c(0.5) * qd.dot(&(self.mass_matrix(q) * qd))
    }

    /// Potential energy `−Σ m gᵀ c` `[J]` (zero with every centre of mass at the base's height).
    pub fn potential_energy(&self, q: &SVector<T, N>) -> T {
        let mut data = ChainData::new();
        algorithms::forward_kinematics(self, &mut data, &arr(q));
        algorithms::potential_energy(self, &data)
    }
}

impl<const N: usize> Chain<N, f64> {
    /// The pose of every joint's child link (URDF link frame) in the base frame at `q`.
    pub fn link_poses(&self, q: &SVector<f64, N>) -> [Pose; N] {
        let mut data = ChainData::new();
        algorithms::forward_kinematics(self, &mut data, &arr(q));
        core::array::from_fn(|i| {
            let w = &data.world[i];
            Pose { rot: w.rot.0, pos: w.pos.0 }.compose(&self.link_offsets[i])
        })
    }

    /// The tool frame's pose in the base frame at `q`.
    pub fn tool_pose(&self, q: &SVector<f64, N>) -> Pose {
        let mut data = ChainData::new();
        algorithms::forward_kinematics(self, &mut data, &arr(q));
        let t = algorithms::tool_pose(self, &data);
        Pose { rot: t.rot.0, pos: t.pos.0 }
    }
}

impl<const N: usize> Dynamics<N> for Chain<N, f64> {
    #[inline]
    fn mass_matrix(&self, q: &Vector<N>) -> Matrix<N> {
        Chain::mass_matrix(self, q)
    }
    #[inline]
    fn coriolis_matrix(&self, q: &Vector<N>, qd: &Vector<N>) -> Matrix<N> {
        Chain::coriolis_matrix(self, q, qd)
    }
    #[inline]
    fn gravity(&self, q: &Vector<N>) -> Vector<N> {
        Chain::gravity(self, q)
    }
    #[inline]
    fn bias(&self, q: &Vector<N>, qd: &Vector<N>) -> Vector<N> {
        Chain::bias(self, q, qd)
    }
    #[inline]
    fn inverse_dynamics(&self, q: &Vector<N>, qd: &Vector<N>, qdd: &Vector<N>) -> Vector<N> {
        Chain::inverse_dynamics(self, q, qd, qdd)
    }
    #[inline]
    fn forward_dynamics(&self, q: &Vector<N>, qd: &Vector<N>, tau: &Vector<N>) -> Result<Vector<N>, Error> {
        Chain::forward_dynamics(self, q, qd, tau)
    }
}
