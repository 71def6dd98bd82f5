//! The simulation loop (core `sim`): energy conservation, dissipation, ZOH tracking, divergence.
use nalgebra::Vector3;
use rafsmc::core::control::ControlOutput;
use rafsmc::core::reference::Constant;
use rafsmc::core::{
    Arm, ArmParams, Controller, Error, Outcome, Plant, RefSample, Scenario, SimConfig, Simulation, State,
    UncertaintyConfig,
};
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

/// Applies no torque at all.
struct Limp;
impl Controller<3> for Limp {
    fn control(&mut self, _t: f64, _x: &State<3>, _r: &RefSample<3>) -> ControlOutput<3> {
        ControlOutput::from_torque(Vector3::zeros())
    }
    fn reset(&mut self) {}
}

fn limp_sim(friction: bool, x0: State<3>) -> Simulation<Limp, Constant> {
    let mut u = UncertaintyConfig::none();
    u.friction.enabled = friction;
    let plant = Plant::new(ArmParams::paper(), u).unwrap();
    let cfg = SimConfig { dt: 1e-4, substeps: 1, duration: 5.0, log_every: 1, ..SimConfig::default() };
    Simulation::new(plant, Limp, Constant([0.0; 3]), cfg, x0).unwrap()
}

fn energy(arm: &Arm, x: &State<3>) -> f64 {
    arm.kinetic_energy(&x.q, &x.qd) + arm.potential_energy(&x.q)
}

fn random_start(seed: u64) -> State<3> {
    let mut rng = SmallRng::seed_from_u64(seed);
    State {
        q: Vector3::from_fn(|_, _| rng.random_range(-3.0..3.0)),
        qd: Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0)),
    }
}

#[test]
fn frictionless_unforced_arm_conserves_energy() {
    let arm = Arm::paper();
    for seed in 1..=3 {
        let x0 = random_start(seed);
        let e0 = energy(&arm, &x0);
        let mut sim = limp_sim(false, x0);
        let mut worst: f64 = 0.0;
        let mut n = 0;
        sim.run_observed(|s| {
            worst = worst.max((energy(&arm, &s.state) - e0).abs() / e0);
            n += 1;
        });
        assert_eq!(sim.outcome(), Outcome::Completed);
        assert_eq!(n, 50_001); // every step, and the final state
        let end = (energy(&arm, sim.state()) - e0).abs() / e0;
        assert!(worst.max(end) <= 1e-9, "relative energy drift {:e} (seed {seed})", worst.max(end));
        // The arm really moved (a test on a resting arm would prove nothing).
        assert!((sim.state().q - x0.q).norm() > 0.5);
    }
}

#[test]
fn friction_never_increases_energy() {
    let arm = Arm::paper();
    let x0 = random_start(7);
    let e0 = energy(&arm, &x0);
    let mut sim = limp_sim(true, x0);
    let mut prev = e0;
    let mut increases = 0;
    sim.run_observed(|s| {
        let e = energy(&arm, &s.state);
        if e > prev + 1e-9 * e0 {
            increases += 1;
        }
        prev = e;
    });
    assert_eq!(increases, 0);
    let e_end = energy(&arm, sim.state());
    assert!(e_end < 0.9 * e0, "friction dissipated too little: {e0} → {e_end}");
}

#[test]
fn ctc_on_nominal_plant_tracks_within_1e_6() {
    let mut sc = Scenario::paper("tracking", "ctc").unwrap();
    sc.uncertainty = UncertaintyConfig::none();
    let mut sim = sc.build().unwrap();
    let run = sim.run();
    assert_eq!(run.outcome, Outcome::Completed);
    assert_eq!(run.trajectory.len(), 4001); // t_k = 0, 1 ms, …, 3.999 s, and the final 4 s
    assert_eq!(*run.trajectory.t.last().unwrap(), 4.0);
    let worst = run
        .trajectory
        .t
        .iter()
        .zip(&run.trajectory.e)
        .filter(|(t, _)| **t >= 0.1)
        .map(|(_, e)| e.iter().fold(0.0_f64, |m, x| m.max(x.abs())))
        .fold(0.0, f64::max);
    assert!(worst <= 1e-6, "max |e| after 0.1 s = {worst:e}");
    // The reference really moved by ~2 rad, so tracking is not trivial.
    let span = run.trajectory.q_ref.iter().map(|q| q[0]).fold(f64::MIN, f64::max);
    assert!(span > 1.99);
}

#[test]
fn ctc_under_the_paper_uncertainty_is_visibly_worse() {
    let sc = Scenario::paper("tracking", "ctc").unwrap();
    let m = sc.build().unwrap().run().metrics;
    // 500 N·m disturbance and a tripled link 3 against an un-robust law: errors far above 1e-6.
    assert!(m.max_abs_e.iter().all(|&e| e > 1e-3), "{:?}", m.max_abs_e);
}

#[test]
fn substeps_refine_the_same_solution() {
    let mut a = Scenario::paper("tracking", "ctc").unwrap();
    a.sim.duration = 1.0;
    a.sim.dt = 1e-3;
    let mut b = a.clone();
    b.sim.substeps = 4;
    let ra = a.build().unwrap().run();
    let rb = b.build().unwrap().run();
    assert_eq!(ra.trajectory.len(), rb.trajectory.len());
    let d = ra.trajectory.q.last().unwrap()[2] - rb.trajectory.q.last().unwrap()[2];
    assert!(d.abs() < 1e-3 && d != 0.0, "substeps changed q by {d:e}");
}

#[test]
fn runs_are_bit_identical() {
    let sc = Scenario::paper("pick-and-place", "ctc").unwrap();
    let a = sc.build().unwrap().run();
    let b = sc.build().unwrap().run();
    assert_eq!(a, b);
    // reset() gives the same run again.
    let mut sim = sc.build().unwrap();
    let c = sim.run();
    let d = sim.run();
    assert_eq!(c, d);
}

#[test]
fn stepping_after_the_end_is_an_error() {
    let mut sc = Scenario::paper("tracking", "ctc").unwrap();
    sc.sim.duration = 1e-3;
    let mut sim = sc.build().unwrap();
    for _ in 0..50 {
        sim.step().unwrap();
    }
    assert!(sim.is_done());
    assert!(matches!(sim.step(), Err(Error::Finished { .. })));
    sim.reset();
    assert!(sim.step().is_ok());
}

#[test]
fn divergence_is_reported_not_nan() {
    let mut sc = Scenario::paper("tracking", "ctc").unwrap();
    // A huge gain at a coarse period: the sampled loop is unstable.
    sc.controller = rafsmc::core::ControllerConfig::Ctc { slope: [10.0; 3], gain: [1e6; 3] };
    sc.sim.dt = 1e-3;
    let res = sc.build().unwrap().run();
    match res.outcome {
        Outcome::Diverged { t, joint } => {
            assert!(t > 0.0 && t < 4.0, "t = {t}");
            assert!(joint < 3);
        }
        o => panic!("expected divergence, got {o:?}"),
    }
    assert!(res.trajectory.q.iter().flatten().all(|x| x.is_finite()));
}

#[test]
fn external_torque_drives_the_arm() {
    let mut sc = Scenario::paper("tracking", "ctc").unwrap();
    sc.uncertainty = UncertaintyConfig::none();
    let mut sim = sc.build().unwrap();
    let arm = Arm::paper();
    // Holding the gravity torque keeps the arm at rest at q(0) = 0 (the reference starts there).
    let g = rafsmc::core::Dynamics::gravity(&arm, &sim.state().q);
    for _ in 0..100 {
        sim.step_with_torque(&g).unwrap();
    }
    assert!(sim.state().q.abs().max() < 1e-12);
    assert!(sim.step_with_torque(&Vector3::new(f64::NAN, 0.0, 0.0)).unwrap_err().field() == Some("tau"));
}

#[test]
fn bad_sim_settings_name_the_field() {
    let cases: [(fn(&mut SimConfig), &str); 6] = [
        (|c| c.dt = 0.0, "sim.dt"),
        (|c| c.dt = -1e-3, "sim.dt"),
        (|c| c.dt = f64::NAN, "sim.dt"),
        (|c| c.duration = 0.0, "sim.duration"),
        (|c| c.substeps = 0, "sim.substeps"),
        (|c| c.log_every = 0, "sim.log_every"),
    ];
    for (mutate, field) in cases {
        let mut sc = Scenario::paper("tracking", "ctc").unwrap();
        mutate(&mut sc.sim);
        let err = sc.build().unwrap_err();
        assert_eq!(err.field(), Some(field), "{err}");
        assert!(err.to_string().contains(field));
    }
    let mut sc = Scenario::paper("tracking", "ctc").unwrap();
    sc.initial = rafsmc::core::InitialState::Given { q: [0.0, f64::NAN, 0.0], qd: [0.0; 3] };
    assert_eq!(sc.build().unwrap_err().field(), Some("initial.q"));
}

#[test]
fn a_zero_residual_is_the_controller_and_a_residual_adds_to_it() {
    let sc = Scenario::paper("pick-and-place", "rafsmc-k-lambda").unwrap();
    let (mut a, mut b, mut c) = (sc.build().unwrap(), sc.build().unwrap(), sc.build().unwrap());
    let extra = Vector3::new(10.0, -20.0, 30.0);
    for _ in 0..500 {
        let x = a.step().unwrap();
        let y = b.step_with_residual(&Vector3::zeros()).unwrap();
        assert_eq!(x, y, "bit for bit");
        let before = c.state().q;
        let z = c.step_with_residual(&extra).unwrap();
        assert_eq!(z.state.q, before);
        // The controller still ran (its surface and gain are there) and the torque is the sum.
        assert!(z.control.k.iter().all(|k| *k > 0.0));
    }
    let (mut d, mut e) = (sc.build().unwrap(), sc.build().unwrap());
    let u = d.step().unwrap().control.u;
    let v = e.step_with_residual(&extra).unwrap().control.u;
    assert_eq!(v, u + extra);
    assert_ne!(d.state(), e.state());
    assert!(e
        .step_with_residual(&Vector3::new(f64::NAN, 0.0, 0.0))
        .unwrap_err()
        .to_string()
        .contains("residual"));
}

#[test]
fn a_simulation_without_metrics_moves_with_the_same_bits_and_reports_zeros() {
    let sc = Scenario::paper("pick-and-place", "rafsmc-k-lambda").unwrap();
    let (mut on, mut off) = (sc.build().unwrap(), sc.build().unwrap());
    off.set_metrics(false);
    for _ in 0..400 {
        let (a, b) = (on.step().unwrap(), off.step().unwrap());
        assert_eq!(a.control.u, b.control.u);
    }
    assert_eq!(on.state(), off.state());
    assert!(on.metrics().iae[2] > 0.0);
    assert_eq!(off.metrics(), rafsmc::core::metrics::Metrics::default());
    // `reset` keeps the choice.
    off.reset();
    off.step().unwrap();
    assert!(!off.metrics_enabled());
    assert_eq!(off.metrics().rms_u, [0.0; 3]);
}

#[test]
fn a_run_that_may_be_stopped_is_the_run_and_stops_when_asked() {
    // What `Simulation.run()` from Python does to answer Ctrl-C: the same run, bit for bit, when
    // nobody stops it; `None` at the first poll that says stop.
    let mut sc = Scenario::paper("tracking", "rafsmc-k-lambda").unwrap();
    sc.sim.duration = 0.2;
    let whole = sc.build().unwrap().run();
    let mut polls = 0usize;
    let asked = sc
        .build()
        .unwrap()
        .run_with_stop(|| {
            polls += 1;
            false
        })
        .unwrap();
    assert_eq!(asked, whole);
    let steps = sc.build().unwrap().n_steps();
    assert_eq!(polls, steps / rafsmc::core::sim::STOP_POLL_STEPS);
    let mut sim = sc.build().unwrap();
    let mut calls = 0;
    assert!(sim
        .run_with_stop(|| {
            calls += 1;
            calls == 2
        })
        .is_none());
    assert_eq!(sim.time(), (2 * rafsmc::core::sim::STOP_POLL_STEPS) as f64 * sc.sim.dt);
}
