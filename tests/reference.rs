//! Reference trajectories (core `reference`): values and analytic derivatives.
use rafsmc::core::reference::{Constant, PickAndPlace, SineTerm, Sinusoids, Tracking};
use rafsmc::core::{RefSample, Reference, ReferenceConfig};

/// Central differences of q and q̇ must match the analytic q̇ and q̈.
fn check_derivatives(r: &impl Reference<3>, t0: f64, t1: f64) {
    let h = 1e-5;
    let mut t = t0;
    while t < t1 {
        let a = r.sample(t);
        let (p, m) = (r.sample(t + h), r.sample(t - h));
        for i in 0..3 {
            let dq = (p.q[i] - m.q[i]) / (2.0 * h);
            let ddq = (p.qd[i] - m.qd[i]) / (2.0 * h);
            assert!((dq - a.qd[i]).abs() < 1e-5 * (1.0 + a.qd[i].abs()), "q̇ at {t}: {dq} vs {}", a.qd[i]);
            assert!(
                (ddq - a.qdd[i]).abs() < 1e-4 * (1.0 + a.qdd[i].abs()),
                "q̈ at {t}: {ddq} vs {}",
                a.qdd[i]
            );
        }
        t += 0.0137;
    }
}

#[test]
fn tracking_is_one_minus_cos_pi_t() {
    let pi = std::f64::consts::PI;
    assert_eq!(Tracking.sample(0.0), RefSample::uniform(0.0, 0.0, pi * pi));
    let r = Tracking.sample(0.5);
    assert!((r.q[0] - 1.0).abs() < 1e-15 && (r.qd[1] - pi).abs() < 1e-15 && r.qdd[2].abs() < 1e-12);
    check_derivatives(&Tracking, 0.0, 4.0);
}

#[test]
fn pick_and_place_matches_spec_a6() {
    let pi = std::f64::consts::PI;
    let r = PickAndPlace::default();
    // t = 0: π/2 + 1 + tanh(10) ≈ 3.5708.
    assert!((r.sample(0.0).q[0] - (pi / 2.0 + 1.0 + 10f64.tanh())).abs() < 1e-15);
    // t = 2: cos(π/2) = 0 → π/2 + 1.
    assert!((r.sample(2.0).q[1] - (pi / 2.0 + 1.0)).abs() < 1e-12);
    // t = 4: π/2 + 1 − tanh(10).
    assert!((r.sample(4.0).q[2] - (pi / 2.0 + 1.0 - 10f64.tanh())).abs() < 1e-12);
    check_derivatives(&r, 0.0, 12.0);
    let shifted = PickAndPlace { offset: -pi / 2.0 };
    assert!((shifted.sample(2.0).q[0] - 1.0).abs() < 1e-12);
}

#[test]
fn sinusoids_and_constant() {
    let mut terms = rafsmc::core::heapless::Vec::new();
    terms
        .push(SineTerm { amplitude: [0.5, 1.0, 0.0], omega: [2.0, 3.0, 1.0], phase: [0.0, 0.3, 0.0] })
        .unwrap();
    terms
        .push(SineTerm { amplitude: [0.1, 0.0, 0.2], omega: [7.0, 1.0, 5.0], phase: [1.0, 0.0, 0.0] })
        .unwrap();
    let r = Sinusoids { offset: [1.0, 0.0, -1.0], terms };
    let t = 0.8;
    let a = r.sample(t);
    assert!((a.q[0] - (1.0 + 0.5 * (2.0 * t).sin() + 0.1 * (7.0 * t + 1.0).sin())).abs() < 1e-15);
    check_derivatives(&r, 0.0, 3.0);
    let c = Constant([0.1, 0.2, 0.3]).sample(5.0);
    assert_eq!(c, RefSample { q: [0.1, 0.2, 0.3].into(), qd: Default::default(), qdd: Default::default() });
    let cfg = ReferenceConfig::Sinusoids(r.clone());
    assert_eq!(cfg.sample(t), r.sample(t));
}

#[test]
fn non_finite_reference_is_rejected() {
    let r = ReferenceConfig::Constant { q: [0.0, f64::INFINITY, 0.0] };
    assert_eq!(r.validate().unwrap_err().field(), Some("reference.q"));
}
