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

/// Computed-torque control on the nominal model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ctc {
    nominal: Arm,
    lam: Vector3<f64>,
    k: Vector3<f64>,
}

impl Ctc {
    /// `lam` = Λ `[1/s]`, `k` = K `[1/s]` per joint.
    pub fn new(nominal: Arm, lam: [f64; 3], k: [f64; 3]) -> Self {
        Ctc { nominal, lam: lam.into(), k: k.into() }
    }
}

impl Controller<3> for Ctc {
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
        let reach = -(st.b * self.k.component_mul(&st.s));
        ControlOutput {
            u: st.ueq + reach,
            s: st.s,
            ueq: st.ueq,
            reach,
            k: self.k,
            lam: self.lam,
            d_est: Vector3::zeros(),
        }
    }

    fn reset(&mut self) {}
}
