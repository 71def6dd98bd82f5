//! The controllers as firmware uses them: a law built once from its configuration (no heap, no
//! simulation), then one [`FirmwareLaw::control`] call per control period on the *measured* state,
//! returning the joint torques `[N·m]` — and a zero torque with a [`Fault`] flag, never NaN, when a
//! measurement or the result is not finite.
//!
//! `T` is the scalar the law computes in: `f32` for a Cortex-M4F's single-precision FPU, `f64`
//! (bit-identical to the host's simulation laws) where double precision is affordable.
//!
//! ```
//! use rafsmc_core::control::firmware::{Fault, FirmwareLaw};
//! use rafsmc_core::{ArmParams, ControllerConfig, Experiment, RefSample, State};
//! use nalgebra::Vector3;
//!
//! let config = ControllerConfig::paper(Experiment::Tracking, "rafsmc-k-lambda")?;
//! let mut law = FirmwareLaw::<f32>::new(&config, &ArmParams::paper(), 2e-5)?;
//! let measured = State { q: Vector3::new(0.1, -0.2, 0.3), qd: Vector3::zeros() };
//! let reference = RefSample::uniform(0.0, 0.0, 0.0);
//! let tau = law.control(&measured, &reference); // [N·m]
//! assert!(tau.iter().all(|u| u.is_finite()) && law.fault().is_none());
//!
//! let broken = State { q: Vector3::new(f32::NAN, 0.0, 0.0), qd: Vector3::zeros() };
//! assert_eq!(law.control(&broken, &reference), [0.0; 3]);
//! assert_eq!(law.fault(), Some(Fault::NonFiniteMeasurement));
//! # Ok::<(), rafsmc_core::Error>(())
//! ```
//!
//! In firmware the law lives in a `static` guarded by a critical section and runs in the timer
//! interrupt of the control period. A sketch for `cortex-m` follows (sensor and driver calls are the
//! application's); `crates/rafsmc-m4/src/main.rs` runs the same pattern from its `SysTick` handler
//! under QEMU at 50 kHz, checked against the host by `./scripts/embedded`:
//!
//! ```ignore
//! #![no_std]
//! use core::cell::RefCell;
//! use cortex_m::interrupt::Mutex;
//! use rafsmc_core::control::firmware::FirmwareLaw;
//!
//! static LAW: Mutex<RefCell<Option<FirmwareLaw<f32>>>> = Mutex::new(RefCell::new(None));
//!
//! fn init(config: &rafsmc_core::ControllerConfig) {
//!     let law = FirmwareLaw::new(config, &rafsmc_core::ArmParams::paper(), 2e-5).unwrap();
//!     cortex_m::interrupt::free(|cs| LAW.borrow(cs).replace(Some(law)));
//! }
//!
//! #[interrupt]
//! fn TIM2() {
//!     let (measured, reference) = (read_encoders(), next_setpoint());
//!     cortex_m::interrupt::free(|cs| {
//!         if let Some(law) = LAW.borrow(cs).borrow_mut().as_mut() {
//!             let tau = law.control(&measured, &reference);
//!             if law.fault().is_some() {
//!                 raise_alarm();
//!             }
//!             write_drives(tau);
//!         }
//!     });
//! }
//! ```
use crate::control::{AnyController, ControlOutput, Controller, ControllerConfig};
use crate::model::arm::{Arm, ArmParams};
use crate::model::State;
use crate::reference::RefSample;
use crate::scalar::Real;
use crate::Error;

/// Why the last [`FirmwareLaw::control`] returned the safe output (zero torque).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Fault {
    /// A measured position or rate was NaN or infinite; the law's state was left as it was.
    NonFiniteMeasurement,
    /// A reference value was NaN or infinite; the law's state was left as it was.
    NonFiniteReference,
    /// The law computed a non-finite torque (overflow); its state was cleared with `reset`.
    NonFiniteOutput,
}

impl Fault {
    /// A stable number for telemetry: 1 measurement, 2 reference, 3 output (0 is left for "no fault").
    pub const fn code(self) -> u8 {
        match self {
            Fault::NonFiniteMeasurement => 1,
            Fault::NonFiniteReference => 2,
            Fault::NonFiniteOutput => 3,
        }
    }
}

/// A control law for firmware: built once, then one call per control period.
///
/// The configuration is validated in f64 and rounded to `T` when the law is built; a call costs no
/// allocation and never panics.
#[derive(Debug, Clone)]
pub struct FirmwareLaw<T: Real = f64> {
    law: AnyController<T>,
    fault: Option<Fault>,
    faults: u32,
}

impl<T: Real> FirmwareLaw<T> {
    /// The law of `config` on the nominal arm `nominal`, sampled every `period` `[s]`. Errors name
    /// the offending field (`controller.*`, `arm.*`, `sim.dt`).
    pub fn new(config: &ControllerConfig, nominal: &ArmParams, period: f64) -> Result<Self, Error> {
        let arm = Arm::<T>::with_params(*nominal)?;
        Ok(FirmwareLaw { law: config.build(arm, period)?, fault: None, faults: 0 })
    }

    /// The joint torques `[N·m]` for the `measured` state and the `reference` of this period.
    ///
    /// A non-finite measurement or reference gives `[0; 3]`, flags [`fault`](Self::fault) and
    /// leaves the law's state (estimate, previous surface) untouched; a non-finite result gives
    /// `[0; 3]`, flags [`Fault::NonFiniteOutput`] and resets the law.
    #[inline]
    pub fn control(&mut self, measured: &State<3, T>, reference: &RefSample<3, T>) -> [T; 3] {
        match self.control_output(measured, reference) {
            Ok(out) => out.u.into(),
            Err(_) => [T::zero(); 3],
        }
    }

    /// [`control`](Self::control) with every term the law computed (surface, equivalent and
    /// reaching parts, K, Λ, estimate), or the fault.
    pub fn control_output(
        &mut self,
        measured: &State<3, T>,
        reference: &RefSample<3, T>,
    ) -> Result<ControlOutput<3, T>, Fault> {
        let fault = if !all_finite(measured.q.iter().chain(measured.qd.iter())) {
            Some(Fault::NonFiniteMeasurement)
        } else if !all_finite(reference.q.iter().chain(reference.qd.iter()).chain(reference.qdd.iter())) {
            Some(Fault::NonFiniteReference)
        } else {
            None
        };
        if let Some(f) = fault {
            return Err(self.flag(f));
        }
        let out = self.law.control(T::zero(), measured, reference);
        if !all_finite(out.u.iter()) {
            self.law.reset();
            return Err(self.flag(Fault::NonFiniteOutput));
        }
        self.fault = None;
        Ok(out)
    }

    fn flag(&mut self, f: Fault) -> Fault {
        self.fault = Some(f);
        self.faults = self.faults.saturating_add(1);
        f
    }

    /// The fault of the last call, `None` when it returned the law's torque.
    pub fn fault(&self) -> Option<Fault> {
        self.fault
    }

    /// Calls that returned the safe output since the law was built or reset (saturating).
    pub fn fault_count(&self) -> u32 {
        self.faults
    }

    /// Clears the law's state and the fault record (the configuration is kept).
    pub fn reset(&mut self) {
        self.law.reset();
        self.fault = None;
        self.faults = 0;
    }

    /// The underlying law.
    pub fn law(&self) -> &AnyController<T> {
        &self.law
    }
}

#[inline]
fn all_finite<'a, T: Real>(mut xs: impl Iterator<Item = &'a T>) -> bool {
    xs.all(|x| x.is_finite())
}
