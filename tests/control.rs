//! The six control laws (core `control`): signs, convergence, the sampled-loop bound, the
//! estimator, supervisor ranges, and the paper's headline claim.
use nalgebra::Vector3;
use rafsmc::core::control::surface::SurfaceTerms;
use rafsmc::core::control::{ControlOutput, EstimatorRate, Rasmc, Tuned};
use rafsmc::core::reference::Constant;
use rafsmc::core::{
    Arm, ArmParams, Controller, ControllerConfig, Dynamics, Experiment, Outcome, Plant, RefSample, Scenario,
    SimConfig, Simulation, State, UncertaintyConfig,
};
use rafsmc::reproduce::run_all;

const IDS: [&str; 6] = ControllerConfig::PAPER_IDS;

fn paper(exp: &str, id: &str) -> Scenario {
    Scenario::paper(exp, id).unwrap()
}

#[test]
fn every_law_keeps_the_error_bounded_on_both_experiments() {
    let scenarios: Vec<Scenario> =
        ["tracking", "pick-and-place"].iter().flat_map(|e| IDS.iter().map(move |c| paper(e, c))).collect();
    let runs = run_all(&scenarios, false, None, None, &|_, _| ()).unwrap();
    for r in &runs {
        assert_eq!(r.outcome, Outcome::Completed, "{}", r.scenario.controller.id());
        let worst = r.metrics.max_abs_e.iter().cloned().fold(0.0, f64::max);
        assert!(
            worst < 0.2,
            "{} on {}: max |e| = {worst}",
            r.scenario.controller.id(),
            r.scenario.reference_name()
        );
        assert!(r.metrics.rms_u.iter().all(|u| u.is_finite() && *u > 0.0));
    }
}

/// SMC with the reaching term's sign flipped: `u = ueq + Kr sign(s)`.
struct FlippedSmc {
    arm: Arm,
}
impl Controller<3> for FlippedSmc {
    fn control(&mut self, _t: f64, x: &State<3>, r: &RefSample<3>) -> ControlOutput<3> {
        let lam = Vector3::repeat(2.5);
        let st = SurfaceTerms::new(&self.arm, x, r, &lam);
        ControlOutput::from_torque(st.ueq + st.s.map(f64::signum) * 15000.0)
    }
    fn reset(&mut self) {}
}

#[test]
fn flipping_the_reaching_sign_makes_smc_diverge() {
    let sc = paper("tracking", "smc");
    let plant = Plant::new(sc.arm, sc.uncertainty).unwrap();
    let x0 = sc.initial.resolve(&sc.reference);
    let mut sim =
        Simulation::new(plant, FlippedSmc { arm: Arm::paper() }, sc.reference.clone(), sc.sim, x0).unwrap();
    let outcome = sim.run_observed(|_| ());
    assert!(matches!(outcome, Outcome::Diverged { .. }), "{outcome:?}");
    // The correct sign on the same plant completes with a small error.
    let ok = sc.build().unwrap().run();
    assert_eq!(ok.outcome, Outcome::Completed);
    assert!(ok.metrics.max_abs_e.iter().all(|&e| e < 0.1));
}

#[test]
fn on_the_nominal_plant_every_law_drives_s_and_e_to_zero() {
    // Tolerances after the first second, when the reaching transients are over. The switching laws
    // chatter in a band proportional to the control period (a sampled sign(s) overshoots by about
    // h·|Bo⁻¹ Kr|): SMC is run at h = 2e-6 and also compared with h = 2e-5 to show the band shrinks.
    let nominal = |c: &str, dt: f64, duration: f64| {
        let mut s = paper("tracking", c);
        s.uncertainty = UncertaintyConfig::none();
        s.sim.dt = dt;
        s.sim.duration = duration;
        s.sim.log_every = 1;
        s
    };
    let mut scenarios: Vec<Scenario> = IDS[1..].iter().map(|c| nominal(c, 2e-5, 3.0)).collect();
    scenarios.push(nominal("smc", 2e-6, 1.5));
    scenarios.push(nominal("smc", 2e-5, 1.5));
    let runs = run_all(&scenarios, true, None, None, &|_, _| ()).unwrap();
    let late_max = |r: &rafsmc::reproduce::RunReport| {
        let tr = r.trajectory.as_ref().unwrap();
        let (mut we, mut ws) = (0.0_f64, 0.0_f64);
        for i in (0..tr.len()).filter(|&i| tr.t[i] >= 1.0) {
            we = we.max(tr.e[i].iter().fold(0.0, |m, x| m.max(x.abs())));
            ws = ws.max(tr.s[i].iter().fold(0.0, |m, x| m.max(x.abs())));
        }
        (we, ws)
    };
    for (r, (te, ts)) in runs.iter().zip([
        (1e-3, 1e-2), // fsmc
        (1e-5, 1e-4), // rasmc
        (1e-5, 1e-4), // rafsmc-k
        (1e-5, 1e-4), // rafsmc-lambda
        (1e-5, 1e-4), // rafsmc-k-lambda
        (2e-3, 5e-2), // smc at h = 2e-6
    ]) {
        let (we, ws) = late_max(r);
        let id = r.scenario.controller.id();
        assert!(
            we <= te && ws <= ts,
            "{id} (h = {}): max |e| = {we:e}, max |s| = {ws:e} after 1 s",
            r.scenario.sim.dt
        );
    }
    let (fine, coarse) = (late_max(&runs[5]), late_max(&runs[6]));
    assert!(coarse.1 > 5.0 * fine.1, "SMC band does not shrink with h: {coarse:?} vs {fine:?}");
}

fn rasmc_50000(dt: f64) -> Scenario {
    let mut s = paper("tracking", "rasmc");
    s.controller = ControllerConfig::Rasmc {
        slope: [5.0; 3],
        gain: [50000.0; 3],
        g: [25000.0; 3],
        estimator_rate: EstimatorRate::InverseG,
    };
    s.sim.dt = dt;
    s.sim.duration = 1.0;
    s
}

#[test]
fn sampled_loop_stability_bound_h_below_2_over_k_plus_lambda() {
    // 2 / (K + λ) = 2 / 50005 ≈ 4.0e-5 s.
    let stable = rasmc_50000(3.8e-5).build().unwrap().run();
    assert_eq!(stable.outcome, Outcome::Completed);
    assert!(stable.metrics.max_abs_e.iter().all(|&e| e < 0.01));
    let unstable = rasmc_50000(4.2e-5).build().unwrap().run();
    match unstable.outcome {
        Outcome::Diverged { t, .. } => assert!(t > 0.0 && t < 1.0, "t = {t}"),
        o => panic!("expected divergence at h = 4.2e-5, got {o:?}"),
    }
    // Reported, not NaN: every logged value is finite.
    assert!(unstable.trajectory.q.iter().chain(&unstable.trajectory.u).flatten().all(|v| v.is_finite()));
}

#[test]
fn with_rate_g_the_estimate_converges_to_the_lumped_step_disturbance() {
    // Nominal arm, no friction, only a constant 500 N·m torque on every joint from t = 0, and a
    // set-point: then D = −Bo(q*)⁻¹ τd is constant and Dest must converge to it.
    let mut u = UncertaintyConfig::none();
    u.disturbance.enabled = true;
    u.disturbance.amplitude = [0.0; 3];
    u.onset.time = 0.0;
    let plant = Plant::new(ArmParams::paper(), u).unwrap();
    let arm = Arm::paper();
    let gamma = [EstimatorRate::G.gamma(25000.0); 3];
    let dt = 2e-5;
    let ctl =
        Rasmc::new(arm, Tuned::Fixed(Vector3::repeat(5000.0)), Tuned::Fixed(Vector3::repeat(2.5)), gamma, dt);
    let q_star = [0.4, -0.3, 0.8];
    let x0 = State::at_rest(q_star.into());
    let cfg = SimConfig { dt, duration: 5.0, ..SimConfig::default() };
    let mut sim = Simulation::new(plant, ctl, Constant(q_star), cfg, x0).unwrap();
    assert_eq!(sim.run_observed(|_| ()), Outcome::Completed);
    let d = -arm.mass_matrix(&sim.state().q).cholesky().unwrap().solve(&Vector3::repeat(500.0));
    let est = sim.controller().d_est();
    assert!((est - d).abs().max() <= 1e-3 * d.abs().max(), "Dest = {est}, D = {d}");
    assert!((sim.state().q - Vector3::from(q_star)).abs().max() < 1e-6);
}

#[test]
fn supervised_gains_and_slopes_stay_in_their_ranges() {
    for exp in ["tracking", "pick-and-place"] {
        let sc = paper(exp, "rafsmc-k-lambda");
        let ControllerConfig::RafsmcKLambda { gain_range, slope_range, .. } = sc.controller else {
            unreachable!()
        };
        let run = sc.build().unwrap().run();
        assert_eq!(run.outcome, Outcome::Completed);
        let (mut kseen, mut lseen) = ([f64::MAX, f64::MIN], [f64::MAX, f64::MIN]);
        for (k, l) in run.trajectory.k.iter().zip(&run.trajectory.lam) {
            for j in 0..3 {
                assert!(k[j] >= gain_range[0] - 1e-9 && k[j] <= gain_range[1] + 1e-9, "K = {}", k[j]);
                assert!(
                    l[j] >= slope_range[0] - 1e-12 && l[j] <= slope_range[1] + 1e-12 && l[j] > 0.0,
                    "Λ = {}",
                    l[j]
                );
                kseen = [kseen[0].min(k[j]), kseen[1].max(k[j])];
                lseen = [lseen[0].min(l[j]), lseen[1].max(l[j])];
            }
        }
        // The supervisors really move (K leaves kmin after the onset).
        assert!(kseen[1] > kseen[0] + 100.0, "{exp}: K stuck in {kseen:?}");
        assert!(lseen[1] > lseen[0] + 0.1, "{exp}: Λ stuck in {lseen:?}");
    }
}

fn total_iae(runs: &[rafsmc::reproduce::RunReport], id: &str) -> f64 {
    let r = runs.iter().find(|r| r.scenario.controller.id() == id).unwrap();
    assert_eq!(r.outcome, Outcome::Completed);
    r.metrics.iae.iter().sum()
}

#[test]
fn headline_claim_on_tracking_with_both_estimator_rates() {
    for rate in [EstimatorRate::InverseG, EstimatorRate::G] {
        let scenarios: Vec<Scenario> = IDS
            .iter()
            .map(|c| {
                let mut s = paper("tracking", c);
                s.controller.set_estimator_rate(rate);
                s
            })
            .collect();
        let runs = run_all(&scenarios, false, None, None, &|_, _| ()).unwrap();
        let iae: Vec<f64> = IDS.iter().map(|c| total_iae(&runs, c)).collect();
        let best = iae.iter().cloned().fold(f64::MAX, f64::min);
        let worst = iae.iter().cloned().fold(f64::MIN, f64::max);
        assert_eq!(best, iae[5], "{rate:?}: rafsmc-k-lambda is not the best: {iae:?}");
        assert_eq!(worst, iae[0], "{rate:?}: smc is not the worst: {iae:?}");
        for a in 2..6 {
            assert!(iae[a] < iae[1], "{rate:?}: {} does not beat fsmc: {iae:?}", IDS[a]);
        }
    }
}

#[test]
fn reset_clears_the_estimator_and_the_backward_difference() {
    for id in ["fsmc", "rafsmc-k-lambda"] {
        let mut s = paper("tracking", id);
        s.sim.duration = 2.5;
        s.controller.set_estimator_rate(EstimatorRate::G);
        let mut sim = s.build().unwrap();
        let a = sim.run();
        let b = sim.run();
        assert_eq!(a, b, "{id}");
        assert!(id == "fsmc" || a.trajectory.d_est.last().unwrap().iter().any(|d| d.abs() > 1e-3));
    }
}

#[test]
fn paper_gains_are_those_of_spec_a5() {
    let c = ControllerConfig::paper(Experiment::PickAndPlace, "rafsmc-k-lambda").unwrap();
    assert!(matches!(
        c,
        ControllerConfig::RafsmcKLambda {
            gain_range: [25000.0, 50000.0],
            slope_range: [2.5, 7.5],
            g: [25000.0, 25000.0, 25000.0],
            ..
        }
    ));
    let c = ControllerConfig::paper(Experiment::Tracking, "fsmc").unwrap();
    assert!(matches!(
        c,
        ControllerConfig::Fsmc {
            gain: [3500.0, 3500.0, 3500.0],
            slope: [2.5, 2.5, 2.5],
            input_scale: [0.2, 5e4],
            fuzzy: None
        }
    ));
    let c = ControllerConfig::paper(Experiment::PickAndPlace, "smc").unwrap();
    assert!(matches!(c, ControllerConfig::Smc { gain: [15000.0, 15000.0, 15000.0], slope: [5.0, 5.0, 5.0] }));
}

#[test]
fn bad_gains_name_the_field() {
    let mut s = paper("tracking", "rafsmc-k-lambda");
    s.controller = ControllerConfig::RafsmcKLambda {
        gain_range: [15000.0, 5000.0],
        slope_range: [0.5, 5.0],
        g: [25000.0; 3],
        estimator_rate: EstimatorRate::G,
        slope_rule: Default::default(),
        gain_tuner: None,
        slope_tuner: None,
    };
    let e = s.build().unwrap_err();
    assert!(e.to_string().contains("controller.gain_range[1]"), "{e}");
    s.controller = ControllerConfig::Smc { slope: [2.5, -1.0, 2.5], gain: [1.0; 3] };
    assert!(s.build().unwrap_err().to_string().contains("controller.slope[1]"));
    s.controller = ControllerConfig::Rasmc {
        slope: [2.5; 3],
        gain: [5000.0; 3],
        g: [0.0; 3],
        estimator_rate: EstimatorRate::G,
    };
    assert!(s.build().unwrap_err().to_string().contains("controller.g[0]"));
}

#[test]
fn the_shared_trig_path_returns_exactly_what_control_returns() {
    // The simulation hands each law the sines and cosines of q_k (`control_with_trig`); the result
    // must be the law's own `control`, bit for bit, including the internal state it leaves behind.
    use rafsmc::core::model::trig::JointTrig;
    for id in IDS.iter().copied().chain(["ctc"]) {
        let cfg = ControllerConfig::paper(Experiment::Tracking, id).unwrap();
        let mut a = cfg.build(Arm::paper(), 2e-5).unwrap();
        let mut b = a.clone();
        for k in 0..200 {
            let t = k as f64 * 2e-5;
            let s = 0.01 * k as f64;
            let x =
                State { q: Vector3::new(0.3 + s, -1.1 * s, 2.0 - s), qd: Vector3::new(1.0, -0.5 + s, 0.2) };
            let r = RefSample { q: x.q * 0.99, qd: x.qd * 1.01, qdd: Vector3::new(1.0, 2.0, 3.0) };
            let want = a.control(t, &x, &r);
            let got = b.control_with_trig(t, &x, &r, &JointTrig::new(&x.q));
            assert_eq!(got, want, "{id} at step {k}");
        }
    }
}

#[test]
fn the_simulation_applies_what_the_law_computes_on_the_state_it_saw() {
    // Replaying the logged states through a fresh copy of the law reproduces every logged output.
    for id in IDS {
        let mut sc = paper("tracking", id);
        sc.sim.duration = 0.01;
        let mut sim = sc.build().unwrap();
        let mut law = sc.controller.build(Arm::new(sc.arm).unwrap(), sc.sim.dt).unwrap();
        while let Ok(smp) = sim.step() {
            assert_eq!(law.control(smp.t, &smp.state, &smp.reference), smp.control, "{id} at k = {}", smp.k);
        }
    }
}
