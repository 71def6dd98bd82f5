//! The sliding surface `s = ė + Λ e` and the equivalent control `ueq = Bo (q̈d − Λ ė) + no` (SPEC A3, eq. 7, 9).
use nalgebra::{Matrix3, Vector3};

use crate::model::arm::Arm;
use crate::model::trig::JointTrig;
use crate::model::State;
use crate::reference::RefSample;

/// The terms every sliding-mode law starts from, computed once per sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceTerms {
    /// `e = q − qd` `[rad]`.
    pub e: Vector3<f64>,
    /// `ė = q̇ − q̇d` `[rad/s]`.
    pub ed: Vector3<f64>,
    /// `s = ė + Λ e` `[rad/s]`.
    pub s: Vector3<f64>,
    /// Nominal inertia `Bo(q)` `[kg·m²]`.
    pub b: Matrix3<f64>,
    /// `ueq = Bo (q̈d − Λ ė) + no(q, q̇)` `[N·m]`.
    pub ueq: Vector3<f64>,
}

impl SurfaceTerms {
    /// Evaluates the surface with slope `lam` `[1/s]` and the equivalent control on `nominal`.
    #[inline]
    pub fn new(nominal: &Arm, x: &State<3>, r: &RefSample<3>, lam: &Vector3<f64>) -> Self {
        Self::with_trig(nominal, x, r, lam, &JointTrig::new(&x.q))
    }

    /// [`new`](Self::new) with the sines and cosines of `x.q` already at hand.
    #[inline]
    pub fn with_trig(
        nominal: &Arm,
        x: &State<3>,
        r: &RefSample<3>,
        lam: &Vector3<f64>,
        trig: &JointTrig<3>,
    ) -> Self {
        let e = x.q - r.q;
        let ed = x.qd - r.qd;
        let s = ed + lam.component_mul(&e);
        let (b, n) = nominal.dynamics_terms_trig(trig, &x.qd);
        let ueq = b * (r.qdd - lam.component_mul(&ed)) + n;
        SurfaceTerms { e, ed, s, b, ueq }
    }
}
