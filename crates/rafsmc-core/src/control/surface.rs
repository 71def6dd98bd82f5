//! The sliding surface `s = ė + Λ e` and the equivalent control `ueq = Bo (q̈d − Λ ė) + no` (SPEC A3, eq. 7, 9).
use nalgebra::{Matrix3, Vector3};

use crate::model::arm::Arm;
use crate::model::trig::JointTrig;
use crate::model::State;
use crate::reference::RefSample;
use crate::scalar::Real;

/// The terms every sliding-mode law starts from, computed once per sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceTerms<T: Real = f64> {
    /// `e = q − qd` `[rad]`.
    pub e: Vector3<T>,
    /// `ė = q̇ − q̇d` `[rad/s]`.
    pub ed: Vector3<T>,
    /// `s = ė + Λ e` `[rad/s]`.
    pub s: Vector3<T>,
    /// Nominal inertia `Bo(q)` `[kg·m²]`.
    pub b: Matrix3<T>,
    /// `ueq = Bo (q̈d − Λ ė) + no(q, q̇)` `[N·m]`.
    pub ueq: Vector3<T>,
}

impl<T: Real> SurfaceTerms<T> {
    /// Evaluates the surface with slope `lam` `[1/s]` and the equivalent control on `nominal`.
    #[inline]
    pub fn new(nominal: &Arm<T>, x: &State<3, T>, r: &RefSample<3, T>, lam: &Vector3<T>) -> Self {
        Self::with_trig(nominal, x, r, lam, &JointTrig::new(&x.q))
    }

    /// [`new`](Self::new) with the sines and cosines of `x.q` already at hand.
    #[inline]
    pub fn with_trig(
        nominal: &Arm<T>,
        x: &State<3, T>,
        r: &RefSample<3, T>,
        lam: &Vector3<T>,
        trig: &JointTrig<3, T>,
    ) -> Self {
        let e = x.q - r.q;
        let ed = x.qd - r.qd;
        let s = ed + lam.component_mul(&e);
        let (b, n) = nominal.dynamics_terms_trig(trig, &x.qd);
        let ueq = b * (r.qdd - lam.component_mul(&ed)) + n;
        SurfaceTerms { e, ed, s, b, ueq }
    }
}
