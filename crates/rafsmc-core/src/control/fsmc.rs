//! Fuzzy sliding-mode control (paper eq. 14): `u = ueq − Kf ⊙ uf`, `uf_i = FSMC(s_i/Ns, ṡ_i/Nṡ)`.
//!
//! `ṡ` is the backward difference of `s` over one control period (`ṡ_0 = 0`), SPEC A3/A6.
use nalgebra::Vector3;

use crate::control::surface::SurfaceTerms;
use crate::control::{ControlOutput, Controller};
use crate::fuzzy::PaperTable;
use crate::model::arm::Arm;
use crate::model::trig::JointTrig;
use crate::model::State;
use crate::reference::RefSample;
use crate::scalar::Real;

/// Fuzzy SMC with the Table-1 inference engine.
#[derive(Debug, Clone, PartialEq)]
pub struct Fsmc<T: Real = f64> {
    nominal: Arm<T>,
    lam: Vector3<T>,
    kf: Vector3<T>,
    inv_ns: T,
    inv_nsd: T,
    dt: T,
    fis: PaperTable<T>,
    /// A general system given in the configuration, used instead of `fis`.
    #[cfg(any(feature = "std", feature = "serde"))]
    general: Option<crate::control::GeneralFis>,
    prev_s: Option<Vector3<T>>,
}

impl<T: Real> Fsmc<T> {
    /// `lam` = Λ `[1/s]`, `kf` = Kf `[N·m]`, `scale = [Ns [rad/s], Nṡ [rad/s²]]`, control period `dt` `[s]`.
    #[inline(always)]
    pub fn new(nominal: Arm<T>, lam: [f64; 3], kf: [f64; 3], scale: [f64; 2], dt: f64) -> Self {
        Fsmc {
            nominal,
            lam: lam.map(T::c).into(),
            kf: kf.map(T::c).into(),
            inv_ns: T::c(1.0 / scale[0]),
            inv_nsd: T::c(1.0 / scale[1]),
            dt: T::c(dt),
            fis: PaperTable::fsmc_in(),
            #[cfg(any(feature = "std", feature = "serde"))]
            general: None,
            prev_s: None,
        }
    }

    /// Uses `own` instead of Table 1 (inputs s/Ns, ṡ/Nṡ; output scaled by Kf).
    #[cfg(any(feature = "std", feature = "serde"))]
    pub fn set_system(&mut self, own: crate::control::LoadedFis) {
        match own {
            crate::control::LoadedFis::Table(t) => {
                self.fis = t.cast();
                self.general = None;
            }
            crate::control::LoadedFis::General(g) => self.general = Some(g),
        }
    }
}

impl<T: Real> Fsmc<T> {
    /// The nominal model.
    pub(crate) fn nominal(&self) -> &Arm<T> {
        &self.nominal
    }

    /// Λ `[1/s]`.
    pub(crate) fn slope(&self) -> &Vector3<T> {
        &self.lam
    }

    /// The law from its surface terms (shared by the scalar and the lane loop); advances `ṡ`'s
    /// backward difference.
    #[inline(always)]
    pub(crate) fn finish(&mut self, st: &SurfaceTerms<T>) -> ControlOutput<3, T> {
        let uf = self.fuzzy_part(&st.s);
        let reach = -self.kf.component_mul(&uf);
        ControlOutput::of_law(st, reach, self.kf, self.lam, Vector3::zeros())
    }

    /// `uf` at the surface `s` `[rad/s]` (advances the backward difference `ṡ`).
    #[inline(always)]
    pub(crate) fn fuzzy_part(&mut self, s: &Vector3<T>) -> Vector3<T> {
        let sd = match self.prev_s {
            Some(p) => (s - p) / self.dt,
            None => Vector3::zeros(),
        };
        self.prev_s = Some(*s);
        let (x1, x2) = (s * self.inv_ns, sd * self.inv_nsd);
        #[cfg(any(feature = "std", feature = "serde"))]
        let uf = match &mut self.general {
            Some(g) => Vector3::from_fn(|i, _| T::c(g.evaluate(i, x1[i].to_f64(), x2[i].to_f64()))),
            None => Vector3::from_fn(|i, _| self.fis.evaluate(x1[i], x2[i])),
        };
        #[cfg(not(any(feature = "std", feature = "serde")))]
        let uf = Vector3::from_fn(|i, _| self.fis.evaluate(x1[i], x2[i]));
        uf
    }

    /// The parts of [`fuzzy_part`](Self::fuzzy_part) a lane loop runs for all its lanes at
    /// once: the 7 × 7 table (`None` when a general system replaces it), `1/Ns`, `1/Nṡ`, the
    /// control period `[s]` and the last surface `[rad/s]`.
    pub(crate) fn table_parts(&self) -> Option<(&PaperTable<T>, T, T, T, Option<Vector3<T>>)> {
        #[cfg(any(feature = "std", feature = "serde"))]
        if self.general.is_some() {
            return None;
        }
        Some((&self.fis, self.inv_ns, self.inv_nsd, self.dt, self.prev_s))
    }

    /// Sets the last surface `[rad/s]` (the lane loop keeps it in its lanes while it runs).
    pub(crate) fn set_prev_s(&mut self, s: Vector3<T>) {
        self.prev_s = Some(s);
    }

    /// Kf `[N·m]`.
    pub(crate) fn gain(&self) -> &Vector3<T> {
        &self.kf
    }
}

impl<T: Real> Controller<3, T> for Fsmc<T> {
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

    fn reset(&mut self) {
        self.prev_s = None;
        #[cfg(any(feature = "std", feature = "serde"))]
        if let Some(g) = &mut self.general {
            g.reset();
        }
    }
}
