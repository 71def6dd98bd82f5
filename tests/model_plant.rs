//! The true plant (core `model::plant`): friction, disturbance, link-3 change and onset (SPEC A2).
use nalgebra::Vector3;
use rafsmc::core::model::plant::{FRAC_1_SQRT_2, SQRT_2};
use rafsmc::core::{Arm, ArmParams, Dynamics, OnsetMode, Plant, State, UncertaintyConfig};

fn paper_plant(mode: OnsetMode) -> Plant {
    let mut u = UncertaintyConfig::paper(2.0);
    u.onset.mode = mode;
    Plant::new(ArmParams::paper(), u).unwrap()
}

#[test]
fn disturbance_matches_spec_a2_after_onset() {
    let p = paper_plant(OnsetMode::Event);
    let t = 2.7;
    let d = p.disturbance(t, true);
    let common = (2.0 * t).sin() + (1.5 * t).sin();
    let want = [
        500.0 + 500.0 * (common + (SQRT_2 * t).cos() + (FRAC_1_SQRT_2 * t).sin()),
        500.0 + 500.0 * (common + (SQRT_2 * t).cos() + (SQRT_2 * t).sin()),
        500.0 + 500.0 * (common + (FRAC_1_SQRT_2 * t).cos() + (SQRT_2 * t).sin()),
    ];
    for i in 0..3 {
        assert!((d[i] - want[i]).abs() < 1e-9, "τd[{i}] = {} vs {}", d[i], want[i]);
    }
    // Event mode: nothing before the onset.
    assert_eq!(p.disturbance(1.0, false), Vector3::zeros());
}

#[test]
fn step_mode_applies_the_sinusoids_from_zero() {
    let p = paper_plant(OnsetMode::Step);
    let before = p.disturbance(1.0, false);
    let after = p.disturbance(1.0, true);
    assert!(before.abs().max() > 1.0);
    for i in 0..3 {
        assert!((after[i] - before[i] - 500.0).abs() < 1e-9);
    }
}

#[test]
fn onset_is_decided_at_half_a_period() {
    let p = paper_plant(OnsetMode::Event);
    let h = 2e-5;
    assert!(!p.onset_active(2.0 - 0.51 * h, h));
    assert!(p.onset_active(2.0 - 0.5 * h, h));
    assert!(p.onset_active(2.0, h));
}

#[test]
fn link3_changes_at_onset() {
    let p = paper_plant(OnsetMode::Event);
    assert_eq!(p.arm(false).params(), &ArmParams::paper());
    let after = p.arm(true).params();
    assert_eq!((after.link_mass[2], after.link_inertia[2], after.com_distance[2]), (30.0, 3.0, 0.75));
    let mut u = UncertaintyConfig::paper(2.0);
    u.link3_change.enabled = false;
    let q = Plant::new(ArmParams::paper(), u).unwrap();
    assert_eq!(q.arm(true).params(), &ArmParams::paper());
}

#[test]
fn friction_is_viscous_plus_static_with_sign_zero() {
    let p = paper_plant(OnsetMode::Event);
    let f = p.friction(&Vector3::new(0.3, 0.0, -2.0));
    assert_eq!(f, Vector3::new(5.0 * 0.3 + 5.0, 0.0, -10.0 - 5.0));
    let none = Plant::new(ArmParams::paper(), UncertaintyConfig::none()).unwrap();
    assert_eq!(none.friction(&Vector3::new(1.0, 1.0, 1.0)), Vector3::zeros());
}

#[test]
fn acceleration_is_the_rigid_arm_minus_the_uncertainty() {
    let p = paper_plant(OnsetMode::Event);
    let x = State { q: Vector3::new(0.3, -0.4, 1.1), qd: Vector3::new(0.5, -1.0, 0.2) };
    let tau = Vector3::new(100.0, -50.0, 20.0);
    let t = 3.0;
    let arm = Arm::new(ArmParams::paper_link3_changed()).unwrap();
    let want =
        arm.forward_dynamics(&x.q, &x.qd, &(tau - p.friction(&x.qd) - p.disturbance(t, true))).unwrap();
    let got = p.acceleration(t, &x, &tau, true);
    assert!((got - want).abs().max() < 1e-10);
    let none = Plant::new(ArmParams::paper(), UncertaintyConfig::none()).unwrap();
    let rigid = Arm::paper().forward_dynamics(&x.q, &x.qd, &tau).unwrap();
    assert!((none.acceleration(t, &x, &tau, true) - rigid).abs().max() < 1e-12);
}

#[test]
fn bad_uncertainty_names_the_field() {
    let mut u = UncertaintyConfig::paper(2.0);
    u.friction.viscous[1] = -5.0;
    let e = Plant::new(ArmParams::paper(), u).unwrap_err();
    assert_eq!(e.field(), Some("uncertainty.friction.viscous"));
    let mut u = UncertaintyConfig::paper(2.0);
    u.link3_change.to.mass = 0.0;
    assert_eq!(
        Plant::new(ArmParams::paper(), u).unwrap_err().field(),
        Some("uncertainty.link3_change.to.mass")
    );
    let mut u = UncertaintyConfig::paper(2.0);
    u.onset.time = f64::NAN;
    assert_eq!(Plant::new(ArmParams::paper(), u).unwrap_err().field(), Some("uncertainty.onset.time"));
}

#[test]
fn the_loop_disturbance_table_equals_direct_evaluation() {
    // The loop evaluates τd per RK4 step by angle sums from sin_cos(ω t0) (itself rotated from an
    // anchor); it must equal τd(t) at the stage times t0, t0 + h/2, t0 + h, and depend on t0 only
    // (a fresh table, which anchors anew, gives the same bits).
    for mode in [OnsetMode::Event, OnsetMode::Step] {
        let p = paper_plant(mode);
        let h = 2e-5;
        let mut table = p.wave_table(h);
        for k in (0..600_000).step_by(997) {
            let t0 = k as f64 * h;
            for active in [false, true] {
                let got = table.stage_disturbances(&p, t0, active);
                assert_eq!(got, p.wave_table(h).stage_disturbances(&p, t0, active), "history-free at {t0}");
                for (stage, dt) in [0.0, 0.5 * h, h].into_iter().enumerate() {
                    let want = p.disturbance(t0 + dt, active);
                    let err = (got[stage] - want).abs().max();
                    assert!(err <= 1e-10, "{mode:?} t0 = {t0}, stage {stage}: {err:e}");
                }
            }
        }
    }
}

#[test]
fn the_disturbance_table_keeps_its_anchor_only_inside_the_anchors_window() {
    // The table skips re-anchoring while t0 stays in [t_a, t_a + T) (two compares, not a floor).
    // Whatever the history — forward by one RK4 step, back, across a window's edge by one ulp,
    // far out where t_a + T rounds, non-finite — a reused table must give a fresh table's bits.
    let p = paper_plant(OnsetMode::Step);
    let h = 2e-5;
    let mut times = Vec::new();
    for e in -12..=4 {
        let t = 2f64.powi(e);
        for m in [1.0, 2.0, 3.0, 7.0, 1000.0] {
            let edge = m * t;
            times.extend([
                edge,
                edge.next_down(),
                edge.next_up(),
                edge - h,
                edge + h,
                -edge,
                -edge.next_down(),
            ]);
        }
    }
    times.extend([0.0, -0.0, 9.007_199_254_740_992e15, 1.8e16, 2f64.powi(60), f64::INFINITY, f64::NAN, 0.5]);
    for k in 0..2000 {
        times.push(0.123 + k as f64 * h);
    }
    let bits = |w: [Vector3<f64>; 3]| w.map(|v| v.map(f64::to_bits));
    let mut table = p.wave_table(h);
    for (i, &t0) in times.iter().chain(times.iter().rev()).enumerate() {
        let got = table.stage_disturbances(&p, t0, true);
        let want = p.wave_table(h).stage_disturbances(&p, t0, true);
        assert_eq!(bits(got), bits(want), "t0 = {t0:e} (call {i})");
    }
}
