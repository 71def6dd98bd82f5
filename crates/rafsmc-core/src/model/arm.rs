//! The paper's planar 3R arm in a vertical plane (SPEC A1): parameters and closed-form dynamics.
//!
//! Derivation (Lagrangian, done here and verified in `tests/model_arm.rs` by an independent
//! automatic-differentiation Lagrangian). Every moving mass point is `p = Σ_k r_k (cos φ_k, sin φ_k)`
//! with cumulative angles `φ_k = q_1 + … + q_k` and lever lengths `r_k`:
//!
//! | mass | levers `(r1, r2, r3)` |
//! |---|---|
//! | link 1 COM, `ml1` | `(l1, 0, 0)` |
//! | rotor 2, `mm2` (at joint 2) | `(a1, 0, 0)` |
//! | link 2 COM, `ml2` | `(a1, l2, 0)` |
//! | rotor 3, `mm3` (at joint 3) | `(a1, a2, 0)` |
//! | link 3 COM, `ml3` | `(a1, a2, l3)` |
//!
//! With `P_kn = Σ m r_k r_n` and `Q_k = Σ m r_k`, the translational inertia is
//! `Σ_{k≥i, n≥j} P_kn cos(φ_k − φ_n)`, the potential `V = g0 Σ_k Q_k sin φ_k`. Link rotation adds
//! `Il_k` to every `b_ij` with `i, j ≤ k`; rotor `k` (speed `φ̇_{k−1} + kr_k q̇_k`) adds `kr_k² Im_k` to
//! `b_kk`, `kr_k Im_k` to `b_jk` (`j < k`) and `Im_k` to `b_ij` (`i, j < k`).
use nalgebra::{Matrix3, Vector3};

use crate::error::check;
use crate::math;
use crate::model::chain::{ChainConfig, JointConfig, JointKind, LinkInertial, Pose};
use crate::model::trig::JointTrig;
use crate::model::Dynamics;
use crate::scalar::Real;
use crate::Error;

/// Physical parameters of the 3R arm (SPEC A1). Field names are those of Python's `paper_arm()`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct ArmParams {
    /// Link lengths `a_i` `[m]`.
    pub link_length: [f64; 3],
    /// Joint-to-COM distances `l_i` `[m]`.
    pub com_distance: [f64; 3],
    /// Link masses `ml_i` `[kg]`.
    pub link_mass: [f64; 3],
    /// Link inertias about their COM, axis z, `Il_i` `[kg·m²]`.
    pub link_inertia: [f64; 3],
    /// Rotor masses `mm_i` `[kg]` (point masses at joint i; rotor 1 sits on the base).
    pub rotor_mass: [f64; 3],
    /// Rotor inertias `Im_i` `[kg·m²]`.
    pub rotor_inertia: [f64; 3],
    /// Gear ratios `kr_i` `[-]`.
    pub gear_ratio: [f64; 3],
    /// Gravity acceleration `g0` `[m/s²]`, acting along −y.
    pub gravity: f64,
}

impl Default for ArmParams {
    fn default() -> Self {
        Self::paper()
    }
}

impl ArmParams {
    /// The paper's arm (Sec. 9), with SPEC A6's readings `a = (1, 1, 1) m`, `kr = (1, 1, 1)`.
    pub const fn paper() -> Self {
        ArmParams {
            link_length: [1.0; 3],
            com_distance: [0.5; 3],
            link_mass: [10.0; 3],
            link_inertia: [1.0; 3],
            rotor_mass: [1.0; 3],
            rotor_inertia: [0.01; 3],
            gear_ratio: [1.0; 3],
            gravity: 9.81,
        }
    }

    /// The paper's arm after the abrupt change of link 3 (Fig. 19): `ml3 = 30 kg`,
    /// `Il3 = 3 kg·m²`, `l3 = 0.75 m`.
    pub const fn paper_link3_changed() -> Self {
        Self::paper().with_link3(&Link3Values::PAPER)
    }

    /// These parameters with link 3 replaced by `v`.
    pub const fn with_link3(mut self, v: &Link3Values) -> Self {
        self.link_mass[2] = v.mass;
        self.link_inertia[2] = v.inertia;
        self.com_distance[2] = v.com_distance;
        self
    }

    /// Checks every field: lengths, masses and inertias finite and > 0 (rotor masses and inertias
    /// may be 0), gear ratios finite and non-zero, gravity finite and >= 0. Errors name `arm.<field>`.
    pub fn validate(&self) -> Result<(), Error> {
        self.validate_as(ParamsRole::Arm)
    }

    /// [`validate`](Self::validate) with errors naming `plant.<field>` or `arm.<field>`.
    pub fn validate_as(&self, role: ParamsRole) -> Result<(), Error> {
        let f = role.fields();
        check::all_positive(f[0], &self.link_length)?;
        check::all_positive(f[1], &self.com_distance)?;
        check::all_positive(f[2], &self.link_mass)?;
        check::all_positive(f[3], &self.link_inertia)?;
        check::all_non_negative(f[4], &self.rotor_mass)?;
        check::all_non_negative(f[5], &self.rotor_inertia)?;
        check::all_finite(f[6], &self.gear_ratio)?;
        for (i, &k) in self.gear_ratio.iter().enumerate() {
            if k == 0.0 {
                return Err(Error::invalid_at(f[6], i, k, "must be non-zero"));
            }
        }
        check::non_negative(f[7], self.gravity)
    }
}

impl ArmParams {
    /// The same arm as a general serial chain ([`crate::model::chain`]): three revolute joints
    /// about `z`, link `k` carrying its own mass at `(l_k, 0, 0)` and its rotor (a point mass with
    /// inertia `Im_k` about every axis) at its joint, gravity `−g0` along `y`. Exact for gear
    /// ratios of 1, where each rotor turns with its link (SPEC A6); other ratios are
    /// [`Error::Unsupported`]. The link inertias `Il_k` act about every axis through the centre of
    /// mass (the planar dynamics read only `z`).
    pub fn chain_config(&self) -> Result<ChainConfig<3>, Error> {
        self.validate()?;
        if self.gear_ratio.iter().any(|&k| k != 1.0) {
            return Err(Error::Unsupported { format: "chain", what: "gear ratios other than 1" });
        }
        let diag = |x: f64| [[x, 0.0, 0.0], [0.0, x, 0.0], [0.0, 0.0, x]];
        let joints = core::array::from_fn(|k| {
            let link = LinkInertial {
                mass: self.link_mass[k],
                com: [self.com_distance[k], 0.0, 0.0],
                inertia: diag(self.link_inertia[k]),
            };
            let rotor = LinkInertial {
                mass: self.rotor_mass[k],
                com: [0.0; 3],
                inertia: diag(self.rotor_inertia[k]),
            };
            let origin = if k == 0 {
                Pose::IDENTITY
            } else {
                Pose { pos: [self.link_length[k - 1], 0.0, 0.0], ..Pose::IDENTITY }
            };
            JointConfig {
                kind: JointKind::Revolute,
                axis: [0.0, 0.0, 1.0],
                origin,
                inertial: rotor.merged(&link, &Pose::IDENTITY),
                armature: 0.0,
            }
        });
        let tool = Pose { pos: [self.link_length[2], 0.0, 0.0], ..Pose::IDENTITY };
        Ok(ChainConfig { joints, tool, gravity: [0.0, -self.gravity, 0.0] })
    }
}

/// Which scenario section a set of [`ArmParams`] fills, for error messages.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ParamsRole {
    /// `arm`: the nominal model.
    Arm,
    /// `plant`: the true plant.
    Plant,
}

impl ParamsRole {
    fn fields(self) -> [&'static str; 8] {
        match self {
            ParamsRole::Arm => [
                "arm.link_length",
                "arm.com_distance",
                "arm.link_mass",
                "arm.link_inertia",
                "arm.rotor_mass",
                "arm.rotor_inertia",
                "arm.gear_ratio",
                "arm.gravity",
            ],
            ParamsRole::Plant => [
                "plant.link_length",
                "plant.com_distance",
                "plant.link_mass",
                "plant.link_inertia",
                "plant.rotor_mass",
                "plant.rotor_inertia",
                "plant.gear_ratio",
                "plant.gravity",
            ],
        }
    }
}

/// Mass, inertia and COM distance of link 3 (the quantities that change at the onset, Fig. 19).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct Link3Values {
    /// `ml3` `[kg]`.
    pub mass: f64,
    /// `Il3` `[kg·m²]`.
    pub inertia: f64,
    /// `l3` `[m]`.
    pub com_distance: f64,
}

impl Link3Values {
    /// The paper's changed link 3: 30 kg, 3 kg·m², 0.75 m.
    pub const PAPER: Link3Values = Link3Values { mass: 30.0, inertia: 3.0, com_distance: 0.75 };
}

/// The 3R arm with its lumped coefficients precomputed from [`ArmParams`].
///
/// ```
/// use rafsmc_core::{Arm, ArmParams, Dynamics};
/// use nalgebra::Vector3;
/// let arm = Arm::new(ArmParams::paper())?;
/// let g = arm.gravity(&Vector3::zeros());
/// assert!((g[0] - 9.81 * 48.0).abs() < 1e-9); // [N·m]
/// # Ok::<(), rafsmc_core::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Arm<T: Real = f64> {
    params: ArmParams,
    // P_kn = Σ m r_k r_n over the moving mass points (see the module docs).
    p11: T,
    p22: T,
    p33: T,
    p12: T,
    p13: T,
    p23: T,
    // g0 Q_k.
    gq1: T,
    gq2: T,
    gq3: T,
    // Constant parts of B: link and rotor rotational inertia plus P_kk.
    b11c: T,
    b12c: T,
    b13c: T,
    b22c: T,
    b23c: T,
    b33c: T,
}

impl Arm<f64> {
    /// Builds the model; fails with the offending field if [`ArmParams::validate`] does.
    pub fn new(params: ArmParams) -> Result<Self, Error> {
        Self::with_params(params)
    }

    /// The paper's nominal arm.
    pub fn paper() -> Self {
        Self::from_valid(ArmParams::paper())
    }

    /// Kinetic energy `½ q̇ᵀ B q̇` `[J]`.
    pub fn kinetic_energy(&self, q: &Vector3<f64>, qd: &Vector3<f64>) -> f64 {
        0.5 * qd.dot(&(self.mass_matrix(q) * qd))
    }

    /// Potential energy `[J]`, zero with every link hanging straight down (so it is never negative).
    pub fn potential_energy(&self, q: &Vector3<f64>) -> f64 {
        let s1 = math::sin(q[0]);
        let s12 = math::sin(q[0] + q[1]);
        let s123 = math::sin(q[0] + q[1] + q[2]);
        self.gq1 * (s1 + 1.0) + self.gq2 * (s12 + 1.0) + self.gq3 * (s123 + 1.0)
    }
}

impl<T: Real> Arm<T> {
    /// Builds the model in scalar `T` (`Arm::<f32>::with_params(p)`); fails with the offending field
    /// if [`ArmParams::validate`] does. The coefficients are computed in f64 and rounded once.
    pub fn with_params(params: ArmParams) -> Result<Self, Error> {
        params.validate()?;
        Ok(Self::from_valid(params))
    }

    fn from_valid(params: ArmParams) -> Self {
        let [a1, a2, _a3] = params.link_length;
        let [l1, l2, l3] = params.com_distance;
        let [ml1, ml2, ml3] = params.link_mass;
        let [il1, il2, il3] = params.link_inertia;
        let [_mm1, mm2, mm3] = params.rotor_mass;
        let [im1, im2, im3] = params.rotor_inertia;
        let [kr1, kr2, kr3] = params.gear_ratio;
        let g0 = params.gravity;
        // Σ m r_k r_n over: link1 (l1,0,0), rotor2 (a1,0,0), link2 (a1,l2,0), rotor3 (a1,a2,0),
        // link3 (a1,a2,l3).
        let m_beyond1 = mm2 + ml2 + mm3 + ml3;
        let m_beyond2 = mm3 + ml3;
        let p11 = ml1 * l1 * l1 + m_beyond1 * a1 * a1;
        let p22 = ml2 * l2 * l2 + m_beyond2 * a2 * a2;
        let p33 = ml3 * l3 * l3;
        let p12 = ml2 * a1 * l2 + m_beyond2 * a1 * a2;
        let p13 = ml3 * a1 * l3;
        let p23 = ml3 * a2 * l3;
        let q1 = ml1 * l1 + m_beyond1 * a1;
        let q2 = ml2 * l2 + m_beyond2 * a2;
        let q3 = ml3 * l3;
        Arm {
            params,
            p11: T::c(p11),
            p22: T::c(p22),
            p33: T::c(p33),
            p12: T::c(p12),
            p13: T::c(p13),
            p23: T::c(p23),
            gq1: T::c(g0 * q1),
            gq2: T::c(g0 * q2),
            gq3: T::c(g0 * q3),
            b11c: T::c(p11 + p22 + p33 + il1 + il2 + il3 + kr1 * kr1 * im1 + im2 + im3),
            b12c: T::c(p22 + p33 + il2 + il3 + kr2 * im2 + im3),
            b13c: T::c(p33 + il3 + kr3 * im3),
            b22c: T::c(p22 + p33 + il2 + il3 + kr2 * kr2 * im2 + im3),
            b23c: T::c(p33 + il3 + kr3 * im3),
            b33c: T::c(p33 + il3 + kr3 * kr3 * im3),
        }
    }

    /// The parameters this model was built from.
    pub fn params(&self) -> &ArmParams {
        &self.params
    }

    /// The model's coefficients for the lane loop, in the order `p11 p22 p33 p12 p13 p23 gq1 gq2
    /// gq3 b11c b12c b13c b22c b23c b33c`.
    pub(crate) fn coefficients(&self) -> [T; 15] {
        [
            self.p11, self.p22, self.p33, self.p12, self.p13, self.p23, self.gq1, self.gq2, self.gq3,
            self.b11c, self.b12c, self.b13c, self.b22c, self.b23c, self.b33c,
        ]
    }

    /// `∂B/∂q2` and `∂B/∂q3` (B does not depend on q1).
    #[inline]
    fn mass_matrix_partials(&self, t: &Trig<T>) -> [Matrix3<T>; 2] {
        let (two, zero) = (T::c(2.0), T::zero());
        let a = self.p12 * t.s2 + self.p13 * t.s23;
        let d2 = Matrix3::new(-two * a, -a, -self.p13 * t.s23, -a, zero, zero, -self.p13 * t.s23, zero, zero);
        let b11 = -two * (self.p13 * t.s23 + self.p23 * t.s3);
        let b12 = -(self.p13 * t.s23 + two * self.p23 * t.s3);
        let b13 = -(self.p13 * t.s23 + self.p23 * t.s3);
        let b22 = -two * self.p23 * t.s3;
        let b23 = -self.p23 * t.s3;
        let d3 = Matrix3::new(b11, b12, b13, b12, b22, b23, b13, b23, zero);
        [d2, d3]
    }

    #[inline]
    fn mass_matrix_trig(&self, t: &Trig<T>) -> Matrix3<T> {
        let two = T::c(2.0);
        let b11 = self.b11c + two * (self.p12 * t.c2 + self.p13 * t.c23 + self.p23 * t.c3);
        let b12 = self.b12c + self.p12 * t.c2 + self.p13 * t.c23 + two * self.p23 * t.c3;
        let b13 = self.b13c + self.p13 * t.c23 + self.p23 * t.c3;
        let b22 = self.b22c + two * self.p23 * t.c3;
        let b23 = self.b23c + self.p23 * t.c3;
        Matrix3::new(b11, b12, b13, b12, b22, b23, b13, b23, self.b33c)
    }

    #[inline]
    fn gravity_trig(&self, t: &Trig<T>) -> Vector3<T> {
        let g3 = self.gq3 * t.c123;
        let g2 = self.gq2 * t.c12 + g3;
        Vector3::new(self.gq1 * t.c1 + g2, g2, g3)
    }

    /// `B(q)` and `n(q, q̇) = C q̇ + g` from one evaluation of the joint angles' sines and cosines —
    /// the hot path of the simulation and the controllers.
    #[inline]
    pub fn dynamics_terms(&self, q: &Vector3<T>, qd: &Vector3<T>) -> (Matrix3<T>, Vector3<T>) {
        self.dynamics_terms_trig(&JointTrig::new(q), qd)
    }

    /// [`dynamics_terms`](Self::dynamics_terms) from the sines and cosines of `q` already at hand.
    ///
    /// `C q̇` in closed form: in the absolute link angles `φ_k` (rates `ω_k = q̇_1 + … + q̇_k`) the
    /// kinetic energy is `½ Σ P_kn cos(φ_k − φ_n) ω_k ω_n` plus constant-inertia terms, whose Lagrange
    /// equations give the velocity torque `h_k = Σ_n P_kn sin(φ_k − φ_n) ω_n²`; joint `i` feels
    /// `Σ_{k≥i} h_k`. This equals the Christoffel form `Σ_jk Γ_ijk q̇_j q̇_k` of
    /// [`Dynamics::coriolis_matrix`] (tested), in a third of the flops.
    #[inline]
    pub fn dynamics_terms_trig(&self, trig: &JointTrig<3, T>, qd: &Vector3<T>) -> (Matrix3<T>, Vector3<T>) {
        let t = Trig::new(trig);
        let b = self.mass_matrix_trig(&t);
        let w1 = qd[0];
        let w2 = w1 + qd[1];
        let w3 = w2 + qd[2];
        let (w1s, w2s, w3s) = (w1 * w1, w2 * w2, w3 * w3);
        // P_kn sin(φ_k − φ_n) for k < n: φ1 − φ2 = −q2, φ1 − φ3 = −(q2 + q3), φ2 − φ3 = −q3.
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

/// The sines and cosines the model uses: of `q2`, `q3` and of the partial sums `q2 + q3`, `q1 + q2`,
/// `q1 + q2 + q3`, from the joints' by the angle-sum identities
/// (`cos(a + b) = cos a cos b − sin a sin b`, `sin(a + b) = sin a cos b + cos a sin b`).
#[derive(Debug, Clone, Copy)]
struct Trig<T> {
    c1: T,
    s2: T,
    c2: T,
    s3: T,
    c3: T,
    s23: T,
    c23: T,
    c12: T,
    c123: T,
}

impl<T: Real> Trig<T> {
    #[inline]
    fn new(j: &JointTrig<3, T>) -> Self {
        let [s1, s2, s3] = j.sin;
        let [c1, c2, c3] = j.cos;
        let s23 = s2 * c3 + c2 * s3;
        let c23 = c2 * c3 - s2 * s3;
        let s12 = s1 * c2 + c1 * s2;
        let c12 = c1 * c2 - s1 * s2;
        let c123 = c12 * c3 - s12 * s3;
        Trig { c1, s2, c2, s3, c3, s23, c23, c12, c123 }
    }

    #[inline]
    fn of(q: &Vector3<T>) -> Self {
        Self::new(&JointTrig::new(q))
    }
}

/// Solves `B x = r` for a symmetric positive-definite 3×3 `B` by its adjugate:
/// `x = adj(B) r / det B`, with one division. The cofactors depend on `B` alone, so in the
/// simulation they are computed while the right-hand side (which needs `q̇`) is still being formed,
/// and only multiplies and adds stand between `q̇` and `q̈`. `None` unless
/// all leading principal minors `b11`, `b11 b22 − b12²`, `det B` are positive (Sylvester's criterion:
/// `B` is not SPD, or not finite).
#[inline]
pub fn solve_spd3(b: &Matrix3<f64>, r: &Vector3<f64>) -> Option<Vector3<f64>> {
    let (b11, b12, b13) = (b[(0, 0)], b[(0, 1)], b[(0, 2)]);
    let (b22, b23, b33) = (b[(1, 1)], b[(1, 2)], b[(2, 2)]);
    // Cofactors of the symmetric B (adj B is symmetric too).
    let a11 = b22 * b33 - b23 * b23;
    let a12 = b13 * b23 - b12 * b33;
    let a13 = b12 * b23 - b13 * b22;
    let a22 = b11 * b33 - b13 * b13;
    let a23 = b12 * b13 - b11 * b23;
    let a33 = b11 * b22 - b12 * b12;
    let det = b11 * a11 + b12 * a12 + b13 * a13;
    // Each minor must be > 0; NaN fails this too.
    if !(b11 > 0.0 && a33 > 0.0 && det > 0.0) {
        return None;
    }
    let inv = 1.0 / det;
    let (r1, r2, r3) = (r[0], r[1], r[2]);
    Some(Vector3::new(
        (a11 * r1 + a12 * r2 + a13 * r3) * inv,
        (a12 * r1 + a22 * r2 + a23 * r3) * inv,
        (a13 * r1 + a23 * r2 + a33 * r3) * inv,
    ))
}

impl Dynamics<3> for Arm {
    #[inline]
    fn mass_matrix(&self, q: &Vector3<f64>) -> Matrix3<f64> {
        self.mass_matrix_trig(&Trig::of(q))
    }

    /// `c_ij = Σ_k ½ (∂b_ij/∂q_k + ∂b_ik/∂q_j − ∂b_jk/∂q_i) q̇_k` (Christoffel symbols of the first kind).
    fn coriolis_matrix(&self, q: &Vector3<f64>, qd: &Vector3<f64>) -> Matrix3<f64> {
        let [d2, d3] = self.mass_matrix_partials(&Trig::of(q));
        let zero = Matrix3::zeros();
        let d = [&zero, &d2, &d3];
        Matrix3::from_fn(|i, j| {
            (0..3).map(|k| 0.5 * (d[k][(i, j)] + d[j][(i, k)] - d[i][(j, k)]) * qd[k]).sum()
        })
    }

    #[inline]
    fn gravity(&self, q: &Vector3<f64>) -> Vector3<f64> {
        self.gravity_trig(&Trig::of(q))
    }

    #[inline]
    fn bias(&self, q: &Vector3<f64>, qd: &Vector3<f64>) -> Vector3<f64> {
        self.dynamics_terms(q, qd).1
    }

    #[inline]
    fn inverse_dynamics(&self, q: &Vector3<f64>, qd: &Vector3<f64>, qdd: &Vector3<f64>) -> Vector3<f64> {
        let (b, n) = self.dynamics_terms(q, qd);
        b * qdd + n
    }

    #[inline]
    fn forward_dynamics(
        &self,
        q: &Vector3<f64>,
        qd: &Vector3<f64>,
        tau: &Vector3<f64>,
    ) -> Result<Vector3<f64>, Error> {
        check::all_finite("q", q.as_slice())?;
        check::all_finite("qd", qd.as_slice())?;
        check::all_finite("tau", tau.as_slice())?;
        let (b, n) = self.dynamics_terms(q, qd);
        solve_spd3(&b, &(tau - n)).ok_or(Error::NotPositiveDefinite)
    }
}
