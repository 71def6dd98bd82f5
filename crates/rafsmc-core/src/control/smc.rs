//! Conventional sliding-mode control (paper eq. 11): `u = ueq − Kr sign(s)`.
use nalgebra::Vector3;

use crate::control::surface::SurfaceTerms;
use crate::control::{ControlOutput, Controller};
use crate::math;
use crate::model::arm::Arm;
use crate::model::trig::JointTrig;
use crate::model::State;
use crate::reference::RefSample;
use crate::scalar::Real;

/// Conventional SMC with the discontinuous reaching law (`sign(0) = 0`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Smc<T: Real = f64> {
    nominal: Arm<T>,
    lam: Vector3<T>,
    kr: Vector3<T>,
}

impl<T: Real> Smc<T> {
    /// `lam` = Λ `[1/s]`, `kr` = hitting gain Kr `[N·m]`.
    pub fn new(nominal: Arm<T>, lam: [f64; 3], kr: [f64; 3]) -> Self {
        Smc { nominal, lam: lam.map(T::c).into(), kr: kr.map(T::c).into() }
    }
}

impl<T: Real> Smc<T> {
    /// The nominal model.
    pub(crate) fn nominal(&self) -> &Arm<T> {
        &self.nominal
    }

    /// Λ `[1/s]`.
    pub(crate) fn slope(&self) -> &Vector3<T> {
        &self.lam
    }

    /// Kr `[N·m]`.
    pub(crate) fn hitting_gain(&self) -> &Vector3<T> {
        &self.kr
    }

    /// The law from its surface terms (shared by the scalar and the lane loop).
    #[inline(always)]
    pub(crate) fn finish(&self, st: &SurfaceTerms<T>) -> ControlOutput<3, T> {
        let reach = -self.kr.component_mul(&st.s.map(math::sign));
        ControlOutput::of_law(st, reach, self.kr, self.lam, Vector3::zeros())
    }
}

impl<T: Real> Controller<3, T> for Smc<T> {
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
