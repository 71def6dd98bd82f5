//! Computed-torque baseline `ctc` (not in the paper): `u = Bo (q̈d − Λ ė − K s) + no`.
//!
//! The error obeys `ë + (Λ + K) ė + K Λ e = 0` on the exact model: poles at `−λ_i` and `−k_i`.
//! It is the RASMC law of SPEC A3 without the estimator, and serves to test the simulation loop.
use nalgebra::Vector3;

use crate::control::surface::SurfaceTerms;
use crate::control::{ControlOutput, Controller};
use crate::model::arm::Arm;
use crate::model::trig::JointTrig;
use crate::model::State;
use crate::reference::RefSample;
use crate::scalar::Real;

/// Computed-torque control on the nominal model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ctc<T: Real = f64> {
    nominal: Arm<T>,
    lam: Vector3<T>,
    k: Vector3<T>,
}

impl<T: Real> Ctc<T> {
    /// `lam` = Λ `[1/s]`, `k` = K `[1/s]` per joint.
    pub fn new(nominal: Arm<T>, lam: [f64; 3], k: [f64; 3]) -> Self {
        Ctc { nominal, lam: lam.map(T::c).into(), k: k.map(T::c).into() }
    }
}

impl<T: Real> Ctc<T> {
    /// The nominal model.
    pub(crate) fn nominal(&self) -> &Arm<T> {
        &self.nominal
    }

    /// Λ `[1/s]`.
    pub(crate) fn slope(&self) -> &Vector3<T> {
        &self.lam
    }

    /// K `[1/s]`.
    pub(crate) fn gain(&self) -> &Vector3<T> {
        &self.k
    }

    /// The law from its surface terms (shared by the scalar and the lane loop).
    #[inline(always)]
    pub(crate) fn finish(&self, st: &SurfaceTerms<T>) -> ControlOutput<3, T> {
        let reach = -(st.b * self.k.component_mul(&st.s));
        ControlOutput::of_law(st, reach, self.k, self.lam, Vector3::zeros())
    }
}

impl<T: Real> Controller<3, T> for Ctc<T> {
    control_via_trig!();

    #[inline]
    fn control_with_trig(
        &mut self,
        _t: T,
        x: &State<3, T>,
        r: &RefSample<3, T>,
        trig: &JointTrig<3, T>,
    ) -> ControlOutput<3, T> {
        let st = SurfaceTerms::with_trig(&self.nominal, x, r, &self.lam, trig);
        self.finish(&st)
    }

    fn reset(&mut self) {}
}
