//! Fuzzy sliding-mode control (paper eq. 14): `u = ueq − Kf ⊙ uf`, `uf_i = FSMC(s_i/Ns, ṡ_i/Nṡ)`.
//!
//! `ṡ` is the backward difference of `s` over one control period (`ṡ_0 = 0`), SPEC A3/A6.
use nalgebra::Vector3;

use crate::control::surface::SurfaceTerms;
use crate::control::{ControlOutput, Controller};
use crate::fuzzy::PaperSystem;
use crate::model::arm::Arm;
use crate::model::trig::JointTrig;
use crate::model::State;
use crate::reference::RefSample;

/// Fuzzy SMC with the Table-1 inference engine.
#[derive(Debug, Clone, PartialEq)]
pub struct Fsmc {
    nominal: Arm,
    lam: Vector3<f64>,
    kf: Vector3<f64>,
    inv_ns: f64,
    inv_nsd: f64,
    dt: f64,
    fis: PaperSystem,
    prev_s: Option<Vector3<f64>>,
}

impl Fsmc {
    /// `lam` = Λ `[1/s]`, `kf` = Kf `[N·m]`, `scale = [Ns [rad/s], Nṡ [rad/s²]]`, control period `dt` `[s]`.
    pub fn new(nominal: Arm, lam: [f64; 3], kf: [f64; 3], scale: [f64; 2], dt: f64) -> Self {
        Fsmc {
            nominal,
            lam: lam.into(),
            kf: kf.into(),
            inv_ns: 1.0 / scale[0],
            inv_nsd: 1.0 / scale[1],
            dt,
            fis: PaperSystem::fsmc(),
            prev_s: None,
        }
    }
}

impl Controller<3> for Fsmc {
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
        let sd = match self.prev_s {
            Some(p) => (st.s - p) / self.dt,
            None => Vector3::zeros(),
        };
        self.prev_s = Some(st.s);
        let uf = Vector3::from_fn(|i, _| self.fis.evaluate(st.s[i] * self.inv_ns, sd[i] * self.inv_nsd));
        let reach = -self.kf.component_mul(&uf);
        ControlOutput {
            u: st.ueq + reach,
            s: st.s,
            ueq: st.ueq,
            reach,
            k: self.kf,
            lam: self.lam,
            d_est: Vector3::zeros(),
        }
    }

    fn reset(&mut self) {
        self.prev_s = None;
    }
}
