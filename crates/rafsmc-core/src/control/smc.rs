//! Conventional sliding-mode control (paper eq. 11): `u = ueq − Kr sign(s)`.
use nalgebra::Vector3;

use crate::control::surface::SurfaceTerms;
use crate::control::{ControlOutput, Controller};
use crate::math;
use crate::model::arm::Arm;
use crate::model::trig::JointTrig;
use crate::model::State;
use crate::reference::RefSample;

/// Conventional SMC with the discontinuous reaching law (`sign(0) = 0`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Smc {
    nominal: Arm,
    lam: Vector3<f64>,
    kr: Vector3<f64>,
}

impl Smc {
    /// `lam` = Λ `[1/s]`, `kr` = hitting gain Kr `[N·m]`.
    pub fn new(nominal: Arm, lam: [f64; 3], kr: [f64; 3]) -> Self {
        Smc { nominal, lam: lam.into(), kr: kr.into() }
    }
}

impl Controller<3> for Smc {
    control_via_trig!();

    #[inline]
    fn control_with_trig(
        &mut self,
        _t: f64,
        x: &State<3>,
        r: &RefSample<3>,
        trig: &JointTrig<3>,
    ) -> ControlOutput<3> {
        let st = SurfaceTerms::with_trig(&self.nominal, x, r, &self.lam, trig);
        let reach = -self.kr.component_mul(&st.s.map(math::sign));
        ControlOutput {
            u: st.ueq + reach,
            s: st.s,
            ueq: st.ueq,
            reach,
            k: self.kr,
            lam: self.lam,
            d_est: Vector3::zeros(),
        }
    }

    fn reset(&mut self) {}
}
