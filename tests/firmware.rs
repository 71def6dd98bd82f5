//! The firmware API (core `control::firmware`) on the host: the f64 law is the simulation's law bit
//! for bit, the f32 law follows it, and bad measurements give zero torque and a flag.
use nalgebra::Vector3;
use rafsmc::core::control::firmware::{Fault, FirmwareLaw};
use rafsmc::core::{ArmParams, Controller, ControllerConfig, Experiment, RefSample, Scenario, State};

const LAWS: [&str; 7] = ["smc", "fsmc", "rasmc", "rafsmc-k", "rafsmc-lambda", "rafsmc-k-lambda", "ctc"];

fn to_f32(x: &State<3>, r: &RefSample<3>) -> (State<3, f32>, RefSample<3, f32>) {
    let c = |v: &Vector3<f64>| v.map(|a| a as f32);
    (State { q: c(&x.q), qd: c(&x.qd) }, RefSample { q: c(&r.q), qd: c(&r.qd), qdd: c(&r.qdd) })
}

#[test]
fn f64_firmware_law_is_the_simulations_law_bit_for_bit() {
    for exp in Experiment::ALL {
        for id in LAWS {
            let config = ControllerConfig::paper(exp, id).unwrap();
            let mut sim = Scenario::paper_for(exp, config.clone()).build().unwrap();
            let mut law = FirmwareLaw::<f64>::new(&config, &ArmParams::paper(), sim.config().dt).unwrap();
            // The first 0.1 s of the run: the law sees what the simulation's law saw, in order.
            for _ in 0..5000 {
                let s = sim.step().unwrap();
                let u = law.control(&s.state, &s.reference);
                let want: [f64; 3] = s.control.u.into();
                assert_eq!(u.map(f64::to_bits), want.map(f64::to_bits), "{id} at k = {}", s.k);
            }
        }
    }
}

#[test]
fn f32_law_follows_the_f64_law_on_the_same_measurements() {
    for id in LAWS {
        let exp = Experiment::Tracking;
        let config = ControllerConfig::paper(exp, id).unwrap();
        let mut sim = Scenario::paper_for(exp, config.clone()).build().unwrap();
        let mut law32 = FirmwareLaw::<f32>::new(&config, &ArmParams::paper(), 2e-5).unwrap();
        let mut law64 = FirmwareLaw::<f64>::new(&config, &ArmParams::paper(), 2e-5).unwrap();
        let mut worst = 0.0_f64;
        for _ in 0..2000 {
            let s = sim.step().unwrap();
            let (x, r) = to_f32(&s.state, &s.reference);
            let back = |v: &Vector3<f32>| v.map(|a| a as f64);
            let u32 = law32.control(&x, &r);
            let u64 = law64.control(
                &State { q: back(&x.q), qd: back(&x.qd) },
                &RefSample { q: back(&r.q), qd: back(&r.qd), qdd: back(&r.qdd) },
            );
            let scale = u64.iter().fold(1.0_f64, |m, v| m.max(v.abs()));
            for j in 0..3 {
                worst = worst.max((u32[j] as f64 - u64[j]).abs() / scale);
            }
        }
        assert!(worst < 1e-4, "{id}: f32 torque off by {worst:e} of the largest torque");
    }
}

#[test]
fn non_finite_measurements_give_zero_torque_a_flag_and_keep_the_state() {
    let config = ControllerConfig::paper(Experiment::Tracking, "rafsmc-k-lambda").unwrap();
    let mut law = FirmwareLaw::<f32>::new(&config, &ArmParams::paper(), 2e-5).unwrap();
    let mut twin = law.clone();
    let good = State { q: Vector3::new(0.1_f32, -0.2, 0.3), qd: Vector3::new(0.5, 0.0, -0.5) };
    let r = RefSample::<3, f32>::uniform(0.0, 0.1, 0.0);
    for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        for i in 0..6 {
            let mut x = good;
            if i < 3 {
                x.q[i] = bad;
            } else {
                x.qd[i - 3] = bad;
            }
            assert_eq!(law.control(&x, &r), [0.0; 3]);
            assert_eq!(law.fault(), Some(Fault::NonFiniteMeasurement));
        }
        let mut rb = r;
        rb.qdd[1] = bad;
        assert_eq!(law.control(&good, &rb), [0.0; 3]);
        assert_eq!(law.fault(), Some(Fault::NonFiniteReference));
        assert!(law.control_output(&good, &rb).is_err());
    }
    assert_eq!(law.fault_count(), 24);
    // The estimate was not touched: the law goes on exactly like a twin that saw only good samples.
    for _ in 0..3 {
        let a = law.control(&good, &r);
        let b = twin.control(&good, &r);
        assert_eq!(a.map(f32::to_bits), b.map(f32::to_bits));
        assert!(law.fault().is_none());
    }
    law.reset();
    assert_eq!(law.fault_count(), 0);
}

#[test]
fn an_overflowing_torque_is_flagged_and_resets_the_law() {
    let config = ControllerConfig::paper(Experiment::Tracking, "rasmc").unwrap();
    let mut law = FirmwareLaw::<f32>::new(&config, &ArmParams::paper(), 2e-5).unwrap();
    // Finite in f32, but K s · B overflows f32.
    let x = State { q: Vector3::new(0.0_f32, 0.0, 0.0), qd: Vector3::new(1e36, 0.0, 0.0) };
    let r = RefSample::<3, f32>::uniform(0.0, 0.0, 0.0);
    assert_eq!(law.control(&x, &r), [0.0; 3]);
    assert_eq!(law.fault(), Some(Fault::NonFiniteOutput));
    let fresh = FirmwareLaw::<f32>::new(&config, &ArmParams::paper(), 2e-5).unwrap();
    let calm = State { q: Vector3::new(0.01_f32, 0.0, 0.0), qd: Vector3::zeros() };
    let (mut a, mut b) = (law, fresh);
    assert_eq!(a.control(&calm, &r).map(f32::to_bits), b.control(&calm, &r).map(f32::to_bits));
}

#[test]
fn bad_configuration_names_the_field() {
    let mut config = ControllerConfig::paper(Experiment::Tracking, "smc").unwrap();
    let e = FirmwareLaw::<f32>::new(&config, &ArmParams::paper(), 0.0).unwrap_err().to_string();
    assert!(e.contains("sim.dt"), "{e}");
    let mut arm = ArmParams::paper();
    arm.link_mass[1] = -1.0;
    let e = FirmwareLaw::<f32>::new(&config, &arm, 2e-5).unwrap_err().to_string();
    assert!(e.contains("arm.link_mass"), "{e}");
    if let ControllerConfig::Smc { gain, .. } = &mut config {
        gain[2] = f64::NAN;
    }
    let e = FirmwareLaw::<f64>::new(&config, &ArmParams::paper(), 2e-5).unwrap_err().to_string();
    assert!(e.contains("controller.gain"), "{e}");
}

#[test]
fn every_law_implements_controller_in_f32() {
    let arm = rafsmc::core::Arm::<f32>::with_params(ArmParams::paper()).unwrap();
    let x = State { q: Vector3::new(0.3_f32, 0.2, 0.1), qd: Vector3::new(0.1, 0.0, 0.0) };
    let r = RefSample::<3, f32>::uniform(0.25, 0.0, 0.0);
    for id in LAWS {
        let mut law = ControllerConfig::paper(Experiment::Tracking, id).unwrap().build(arm, 2e-5).unwrap();
        let out = law.control(0.0, &x, &r);
        assert!(out.u.iter().all(|u| u.is_finite()), "{id}");
        assert_eq!(out.u, out.ueq + out.reach, "{id}");
        assert_eq!(out.s, (x.qd - r.qd) + out.lam.component_mul(&(x.q - r.q)), "{id}");
    }
}
