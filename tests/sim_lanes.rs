//! The lane-batched loop (core `sim::lanes`): every lane gets the bits of the scalar loop, for
//! random batches of mixed scenarios (all laws, both experiments, random plants, initial states,
//! `dt`, `substeps`, durations, onsets, logging, diverging runs; supervised laws on tables,
//! t-norms and general systems of their own), any batch size, lane width and instruction-set path
//! (`rafsmc::batch`).
use rafsmc::core::reference::{ReferenceConfig, SineTerm, Sinusoids};
use rafsmc::core::sim::lanes::run_lanes;
use rafsmc::core::{ControllerConfig, InitialState, Outcome, Sample, Scenario, Simulation};
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

/// A random scenario; about one in eight diverges (a control period far above the stability bound,
/// or a tight rate bound).
pub fn random_scenario(rng: &mut SmallRng) -> Scenario {
    let ids = ["smc", "fsmc", "rasmc", "rafsmc-k", "rafsmc-lambda", "rafsmc-k-lambda", "ctc"];
    let exp = if rng.random_bool(0.5) { "tracking" } else { "pick-and-place" };
    let mut s = Scenario::paper(exp, ids[rng.random_range(0..ids.len())]).unwrap();
    s.sim.dt = [2e-5, 5e-5, 1e-4][rng.random_range(0..3)];
    s.sim.substeps = rng.random_range(1..=3);
    s.sim.duration = rng.random_range(0.002..0.03);
    s.sim.log_every = rng.random_range(1..=40);
    s.uncertainty.onset.time = rng.random_range(0.0..s.sim.duration);
    if rng.random_bool(0.3) {
        s.uncertainty.friction.enabled = false;
    }
    if rng.random_bool(0.2) {
        s.uncertainty.disturbance.enabled = false;
    }
    let mut plant = s.arm;
    for m in plant.link_mass.iter_mut() {
        *m *= rng.random_range(0.8..1.2);
    }
    s.plant = Some(plant);
    if rng.random_bool(0.5) {
        let r = s.reference.clone();
        let x0 = s.initial.resolve(&r);
        let q: [f64; 3] = core::array::from_fn(|i| x0.q[i] + rng.random_range(-0.05..0.05));
        let qd: [f64; 3] = core::array::from_fn(|_| rng.random_range(-0.5..0.5));
        s.initial = InitialState::Given { q, qd };
    }
    if rng.random_bool(0.1) {
        let mut terms = rafsmc::core::heapless::Vec::new();
        let _ = terms.push(SineTerm {
            amplitude: [0.3, -0.2, 0.1],
            omega: [2.0, 3.0, 5.0],
            phase: [0.0, 1.0, 2.0],
        });
        s.reference = ReferenceConfig::Sinusoids(Sinusoids { offset: [0.5, 0.2, -0.1], terms });
        s.initial = InitialState::Zero {};
    }
    if let ControllerConfig::Rasmc { gain, .. } = &mut s.controller {
        gain[0] *= rng.random_range(0.5..1.5);
    }
    match rng.random_range(0..16) {
        0 => s.sim.dt = 2e-3,
        1 => s.sim.max_abs_qd = 0.3,
        _ => {}
    }
    s
}

/// Everything a run leaves, as text (`{:?}` prints every f64 so that it reads back to its bits).
fn record(sim: &Simulation, samples: &[Sample]) -> String {
    format!("{:?}|{:?}|{:?}|{}|{:?}", sim.outcome(), sim.metrics(), sim.state(), sim.step_index(), samples)
}

fn scalar(scenarios: &[Scenario]) -> Vec<String> {
    scenarios
        .iter()
        .map(|s| {
            let mut sim = s.build().unwrap();
            let mut samples = Vec::new();
            sim.run_observed(|smp| samples.push(*smp));
            record(&sim, &samples)
        })
        .collect()
}

fn lanes<const L: usize>(scenarios: &[Scenario]) -> Vec<String> {
    let mut sims: Vec<Simulation> = scenarios.iter().map(|s| s.build().unwrap()).collect();
    let mut samples = vec![Vec::new(); sims.len()];
    run_lanes::<L>(&mut sims, |i, smp| samples[i].push(*smp));
    sims.iter().zip(&samples).map(|(sim, smp)| record(sim, smp)).collect()
}

#[test]
fn lanes_give_the_scalar_bits_for_random_mixed_batches() {
    let mut rng = SmallRng::seed_from_u64(17);
    let mut diverged = 0;
    let mut total = 0;
    for size in [1usize, 2, 3, 4, 5, 7, 8, 9, 16, 31, 67] {
        let batch: Vec<Scenario> = (0..size).map(|_| random_scenario(&mut rng)).collect();
        let want = scalar(&batch);
        diverged += want.iter().filter(|r| r.starts_with("Diverged")).count();
        total += size;
        assert_eq!(lanes::<4>(&batch), want, "L = 4, batch of {size}");
        assert_eq!(lanes::<8>(&batch), want, "L = 8, batch of {size}");
        assert_eq!(lanes::<1>(&batch), want, "L = 1, batch of {size}");
    }
    // The batches did exercise diverging lanes next to healthy ones.
    assert!(diverged >= 5 && diverged < total / 2, "{diverged} of {total} diverged");
}

#[test]
fn a_lane_group_runs_the_paper_runs_to_the_end_with_their_metrics() {
    let mut batch = Vec::new();
    for exp in ["tracking", "pick-and-place"] {
        for id in ControllerConfig::PAPER_IDS {
            let mut s = Scenario::paper(exp, id).unwrap();
            // Past both onsets (2 s and 4 s) would take long in a test: move the onset early.
            s.sim.duration = 0.2;
            s.uncertainty.onset.time = 0.1;
            batch.push(s);
        }
    }
    let want = scalar(&batch);
    assert_eq!(lanes::<4>(&batch), want);
    assert!(want.iter().all(|r| r.starts_with("Completed")));
}

#[test]
fn a_finished_simulation_in_the_batch_only_reports_its_final_sample() {
    let s = Scenario::paper("tracking", "rasmc").unwrap();
    let mut done = s.build().unwrap();
    done.run_observed(|_| {});
    let mut sims = vec![done.clone(), s.build().unwrap()];
    let mut counts = [0usize; 2];
    let mut last_t = [0.0; 2];
    let mut small = s.clone();
    small.sim.duration = 0.01;
    sims[1] = small.build().unwrap();
    run_lanes::<4>(&mut sims, |i, smp| {
        counts[i] += 1;
        last_t[i] = smp.t;
    });
    // The completed run reports its sample at t = duration once more, as run_observed would.
    assert_eq!(counts[0], 1);
    assert_eq!(last_t[0], 4.0);
    assert_eq!(sims[0].outcome(), Outcome::Completed);
    // 0.01 s at 2e-5 s = 500 steps, logged every 50: k = 0, 50, …, 450 and the final sample.
    assert_eq!(counts[1], 11);
    assert_eq!(last_t[1], 0.01);
}

#[test]
fn every_instruction_set_path_gives_the_scalar_bits() {
    use rafsmc::batch::{run_batch_on, Isa};
    let mut rng = SmallRng::seed_from_u64(2011);
    let batch: Vec<Scenario> = (0..40).map(|_| random_scenario(&mut rng)).collect();
    let want = scalar(&batch);
    // Paths the CPU lacks fall back to the portable one, so every arm runs somewhere.
    for isa in [Isa::Scalar, Isa::Portable, Isa::Avx2, Isa::Avx512] {
        let mut sims: Vec<Simulation> = batch.iter().map(|s| s.build().unwrap()).collect();
        let mut samples = vec![Vec::new(); sims.len()];
        run_batch_on(isa, &mut sims, |i, smp| samples[i].push(*smp));
        let got: Vec<String> = sims.iter().zip(&samples).map(|(sim, smp)| record(sim, smp)).collect();
        assert_eq!(got, want, "{isa:?}");
    }
}

#[test]
fn lanes_that_share_a_reference_give_the_scalar_bits() {
    // A Monte-Carlo batch: one reference (the pick-and-place tanh profile), different plants,
    // one lane diverging mid-batch (its neighbours keep sampling the shared reference).
    let mut rng = SmallRng::seed_from_u64(99);
    let batch: Vec<Scenario> = (0..13)
        .map(|i| {
            let mut s = Scenario::paper("pick-and-place", "rafsmc-k-lambda").unwrap();
            s.sim.duration = 0.02;
            s.uncertainty.onset.time = 0.01;
            let mut p = s.arm;
            p.link_mass[0] *= rng.random_range(0.8..1.2);
            s.plant = Some(p);
            if i == 5 {
                s.sim.max_abs_qd = 1e-3;
            }
            s
        })
        .collect();
    let want = scalar(&batch);
    assert!(
        want[5].starts_with("Diverged") && want.iter().filter(|r| r.starts_with("Completed")).count() == 12
    );
    assert_eq!(lanes::<4>(&batch), want);
    assert_eq!(lanes::<8>(&batch), want);
}

#[test]
fn lanes_that_share_a_disturbance_give_the_scalar_bits() {
    // One dt and substeps: the lanes' disturbance tables are equal, and while the lanes move in
    // lockstep the group sums the waves once. Around that: onsets at random times and in both
    // modes (each lane's own cases on the shared sums), disturbances switched off, one plant with
    // other amplitudes (its own waves), durations that end lanes at different times (the next
    // scenario starts at t = 0 beside lanes further on), one diverging lane.
    use rafsmc::core::OnsetMode;
    let mut rng = SmallRng::seed_from_u64(4242);
    let ids = ["smc", "fsmc", "rasmc", "rafsmc-k", "rafsmc-lambda", "rafsmc-k-lambda", "ctc"];
    for round in 0..4 {
        let substeps = 1 + round % 2;
        let batch: Vec<Scenario> = (0..23)
            .map(|i| {
                let exp = if rng.random_bool(0.5) { "tracking" } else { "pick-and-place" };
                let mut s = Scenario::paper(exp, ids[rng.random_range(0..ids.len())]).unwrap();
                s.sim.substeps = substeps;
                s.sim.duration = [0.004, 0.01, 0.016][rng.random_range(0..3)];
                s.uncertainty.onset.time = rng.random_range(0.0..s.sim.duration);
                if rng.random_bool(0.5) {
                    s.uncertainty.onset.mode = OnsetMode::Step;
                }
                if rng.random_bool(0.2) {
                    s.uncertainty.disturbance.enabled = false;
                }
                if i == 7 {
                    s.uncertainty.disturbance.amplitude[1] *= 3.0;
                }
                if i == 11 {
                    s.sim.max_abs_qd = 1e-3;
                }
                s
            })
            .collect();
        let want = scalar(&batch);
        assert!(want[11].starts_with("Diverged"), "round {round}");
        assert_eq!(lanes::<4>(&batch), want, "L = 4, round {round}");
        assert_eq!(lanes::<8>(&batch), want, "L = 8, round {round}");
    }
}

#[test]
fn a_batch_runs_in_its_lane_order_and_reports_in_its_own() {
    use rafsmc::batch::{lane_order, run_batch_on, Isa};
    let mut rng = SmallRng::seed_from_u64(7);
    let batch: Vec<Scenario> = (0..29).map(|_| random_scenario(&mut rng)).collect();
    let sims: Vec<Simulation> = batch.iter().map(|s| s.build().unwrap()).collect();
    let order = lane_order(&sims);
    // A permutation that puts equal laws together, equal references together within a law.
    let mut seen = order.clone();
    seen.sort_unstable();
    assert_eq!(seen, (0..29).collect::<Vec<_>>());
    let form = |i: usize| rafsmc::core::sim::lanes::law_form(&sims[i]);
    assert!(order.windows(2).all(|w| form(w[0]) <= form(w[1])), "{order:?}");
    for w in order.windows(2) {
        if form(w[0]) == form(w[1]) && sims[w[0]].reference() == sims[w[1]].reference() {
            assert!(w[0] < w[1], "equal keys keep the index order: {order:?}");
        }
    }
    assert_ne!(order, (0..29).collect::<Vec<_>>(), "the random batch was already in order");
    // The batch ends in its own order, each simulation with its own samples.
    let want = scalar(&batch);
    let mut run = sims.clone();
    let mut samples = vec![Vec::new(); run.len()];
    run_batch_on(Isa::Portable, &mut run, |i, smp| samples[i].push(*smp));
    let got: Vec<String> = run.iter().zip(&samples).map(|(sim, smp)| record(sim, smp)).collect();
    assert_eq!(got, want);
}

/// A random drive for one lane and period: the law, a torque, a residual (zero one time in
/// four), or idle.
fn random_drive(rng: &mut SmallRng) -> rafsmc::core::sim::lanes::Drive {
    use rafsmc::core::sim::lanes::Drive;
    let tau = nalgebra::Vector3::from_fn(|_, _| rng.random_range(-400.0..400.0));
    match rng.random_range(0..8) {
        0 => Drive::Idle,
        1 | 2 => Drive::Controller,
        3 | 4 => Drive::Torque(tau),
        5 => Drive::Residual(nalgebra::Vector3::zeros()),
        _ => Drive::Residual(tau * 0.1),
    }
}

#[test]
fn a_lane_group_steps_each_drive_with_the_scalar_bits() {
    use rafsmc::batch::{step_group_on, Isa};
    use rafsmc::core::sim::lanes::{Drive, LaneGroup};
    let mut rng = SmallRng::seed_from_u64(314);
    let mut moved = 0usize;
    for round in 0..12 {
        let n = 1 + round % 4;
        let batch: Vec<Scenario> = (0..n).map(|_| random_scenario(&mut rng)).collect();
        let periods = 120;
        let plan: Vec<[Drive; 4]> =
            (0..periods).map(|_| core::array::from_fn(|_| random_drive(&mut rng))).collect();
        // A lane replaced mid-run (an environment's reset), at a random period.
        let swap = (rng.random_range(0..periods), rng.random_range(0..n), random_scenario(&mut rng));
        // The scalar calls, lane by lane.
        let mut want_sims: Vec<Simulation> = batch.iter().map(|s| s.build().unwrap()).collect();
        let mut want_samples = vec![Vec::new(); n];
        for (p, drive) in plan.iter().enumerate() {
            if p == swap.0 {
                want_sims[swap.1] = swap.2.build().unwrap();
                want_samples[swap.1].clear();
            }
            for (l, sim) in want_sims.iter_mut().enumerate() {
                if sim.is_done() {
                    continue;
                }
                let smp = match drive[l] {
                    Drive::Idle => continue,
                    Drive::Controller => sim.step().unwrap(),
                    Drive::Torque(u) => sim.step_with_torque(&u).unwrap(),
                    Drive::Residual(u) => sim.step_with_residual(&u).unwrap(),
                };
                moved += 1;
                want_samples[l].push(smp);
            }
        }
        let want: Vec<String> = want_sims.iter().zip(&want_samples).map(|(s, m)| record(s, m)).collect();
        let run = |isa: Isa| {
            let mut sims: Vec<Simulation> = batch.iter().map(|s| s.build().unwrap()).collect();
            let mut samples = vec![Vec::new(); n];
            let mut group = LaneGroup::<4>::new();
            group.load(&sims);
            for (p, drive) in plan.iter().enumerate() {
                if p == swap.0 {
                    sims[swap.1] = swap.2.build().unwrap();
                    samples[swap.1].clear();
                    group.load(&sims);
                }
                step_group_on(isa, &mut group, &mut sims, drive, |l, smp| samples[l].push(*smp)).unwrap();
            }
            sims.iter().zip(&samples).map(|(s, m)| record(s, m)).collect::<Vec<String>>()
        };
        for isa in [Isa::Scalar, Isa::Portable, Isa::Avx2] {
            assert_eq!(run(isa), want, "round {round}, {isa:?}");
            // Inside the vector environment's frame (the caller's loop compiled for AVX2).
            assert_eq!(
                rafsmc::batch::on_best_isa(|| run(isa)),
                want,
                "round {round}, {isa:?} in on_best_isa"
            );
        }
    }
    assert!(moved > 1500, "{moved} scalar steps");
}

#[test]
fn a_lane_group_refuses_a_non_finite_torque_before_any_lane_moves() {
    use rafsmc::core::sim::lanes::{Drive, LaneGroup};
    let s = Scenario::paper("tracking", "smc").unwrap();
    let mut sims = vec![s.build().unwrap(), s.build().unwrap()];
    let mut group = LaneGroup::<4>::new();
    group.load(&sims);
    let bad = nalgebra::Vector3::new(1.0, f64::NAN, 0.0);
    for (d, field) in [(Drive::Torque(bad), "tau"), (Drive::Residual(bad), "residual")] {
        let e =
            group.step(&mut sims, &[Drive::Controller, d, Drive::Idle, Drive::Idle], |_, _| {}).unwrap_err();
        assert!(e.to_string().contains(field), "{e}");
        assert_eq!(sims[0].step_index(), 0);
        assert_eq!(sims[1].step_index(), 0);
    }
    // A slice shorter than the lanes loaded.
    let e = group.step(&mut sims[..1], &[Drive::Controller; 4], |_, _| {}).unwrap_err();
    assert!(matches!(e, rafsmc::core::Error::SizeMismatch { expected: 2, found: 1, .. }), "{e:?}");
}

/// A supervised law on tables of its own: random input ranges (narrow ones put the errors on the
/// shoulders, wide ones inside the cells), centres and rules by numbers, the product t-norm
/// (through `.fll`), or a general system; so a lane group holds different tables, t-norms and
/// kinds side by side.
/// A supervisor or FSMC system of a lane's own for outputs in about `range`: the paper's (`None`),
/// a table by numbers, the paper's table with the product t-norm (as `.fll`), or a general system;
/// `tables_only` leaves out the general one.
fn random_source(
    rng: &mut SmallRng,
    range: [f64; 2],
    tables_only: bool,
) -> Option<rafsmc::core::control::FuzzySource> {
    use rafsmc::core::control::{FuzzySource, TableSource};
    use rafsmc::core::fuzzy::general::{fll, FuzzyEngine, Profile};
    use rafsmc::core::fuzzy::PaperSystem;
    let width = |rng: &mut SmallRng| 10f64.powi(rng.random_range(-4..=0));
    let (w1, w2) = (width(rng), 10.0 * width(rng));
    let inputs = [[-w1 * rng.random_range(0.5..1.5), w1], [-w2, w2 * rng.random_range(0.5..1.5)]];
    let centre = |rng: &mut SmallRng| rng.random_range(0.5 * range[0]..1.5 * range[1]);
    match rng.random_range(0..if tables_only { 3 } else { 4 }) {
        0 => None,
        1 => Some(FuzzySource {
            table: Some(TableSource {
                inputs,
                centres: core::array::from_fn(|_| centre(rng)),
                rules: rng.random_bool(0.5).then(|| core::array::from_fn(|_| core::array::from_fn(|_| rng.random_range(0..7)))),
            }),
            ..Default::default()
        }),
        2 => {
            let p = PaperSystem::gain_tuner(range[0], range[1]).unwrap();
            let text = fll::write(&FuzzyEngine::from_two_input("k", &p, Profile::Fuzzylite).unwrap()).unwrap();
            let text = text.replace("conjunction: Minimum", "conjunction: AlgebraicProduct");
            assert!(text.contains("AlgebraicProduct"));
            Some(FuzzySource { fll: Some(text), ..Default::default() })
        }
        _ => Some(FuzzySource {
            fll: Some(format!(
                "Engine: g\nInputVariable: e\n  range: -1 1\n  term: z Gaussian 0 {w1}\n  term: p Ramp 0 {w1}\n\
                 InputVariable: ed\n  range: -1 1\n  term: z Gaussian 0 {w2}\nOutputVariable: y\n  range: {} {}\n  \
                 aggregation: Maximum\n  defuzzifier: Centroid 51\n  default: {}\n  term: lo Triangle {} {} {}\n  \
                 term: hi Triangle {} {} {}\nRuleBlock:\n  conjunction: Minimum\n  disjunction: Maximum\n  \
                 implication: Minimum\n  rule: if e is z and ed is z then y is lo\n  rule: if e is p then y is hi\n",
                range[0], range[1], range[0], range[0], range[0], range[1], range[0], range[1], range[1]
            )),
            ..Default::default()
        }),
    }
}

fn random_supervised(rng: &mut SmallRng) -> Scenario {
    let ids = ["rasmc", "rafsmc-k", "rafsmc-lambda", "rafsmc-k-lambda", "ctc", "smc"];
    let mut s = random_scenario(rng);
    let exp =
        if matches!(s.reference, ReferenceConfig::Sinusoids(_)) { "tracking" } else { "pick-and-place" };
    let mut paper = Scenario::paper(exp, ids[rng.random_range(0..ids.len())]).unwrap();
    supervise(rng, &mut paper.controller, false);
    s.controller = paper.controller;
    s
}

/// Gives `controller` (of the RASMC family) supervisors of its own ([`random_source`]).
fn supervise(rng: &mut SmallRng, controller: &mut ControllerConfig, tables_only: bool) {
    let source = |rng: &mut SmallRng, range: [f64; 2]| random_source(rng, range, tables_only);
    match controller {
        ControllerConfig::RafsmcK { gain_range, gain_tuner, .. } => *gain_tuner = source(rng, *gain_range),
        ControllerConfig::RafsmcLambda { slope_range, slope_tuner, .. } => {
            *slope_tuner = source(rng, *slope_range)
        }
        ControllerConfig::RafsmcKLambda { gain_range, slope_range, gain_tuner, slope_tuner, .. } => {
            *gain_tuner = source(rng, *gain_range);
            *slope_tuner = source(rng, *slope_range);
        }
        _ => {}
    }
}

#[test]
fn lanes_give_the_scalar_bits_with_each_lane_on_tables_of_its_own() {
    let mut rng = SmallRng::seed_from_u64(2026);
    let mut kinds = [0usize; 3];
    for size in [1usize, 3, 4, 6, 8, 13, 29] {
        let batch: Vec<Scenario> = (0..size).map(|_| random_supervised(&mut rng)).collect();
        for s in &batch {
            let text = format!("{:?}", s.controller);
            kinds[0] += text.matches("table: Some").count();
            kinds[1] += text.matches("AlgebraicProduct").count();
            kinds[2] += text.matches("Gaussian").count();
        }
        let want = scalar(&batch);
        assert_eq!(lanes::<4>(&batch), want, "L = 4, batch of {size}");
        assert_eq!(lanes::<8>(&batch), want, "L = 8, batch of {size}");
    }
    // Tables by numbers, product tables and general systems all ran.
    assert!(kinds.iter().all(|&n| n >= 3), "{kinds:?}");
}

/// A group's worth of alike scenarios in lockstep, as `run_lanes` runs resident (one law, `dt`,
/// duration, reference and disturbance), each lane with its own plant, initial state, gains,
/// onset, friction and logging; with `diverge`, one lane's gain is raised until it leaves its
/// bounds.
fn lockstep_batch(rng: &mut SmallRng, id: &str, size: usize, diverge: bool) -> Vec<Scenario> {
    let exp = if rng.random_bool(0.5) { "tracking" } else { "pick-and-place" };
    let dt = [2e-5, 5e-5][rng.random_range(0..2)];
    let duration = rng.random_range(0.005..0.03);
    let wild = rng.random_range(0..size);
    (0..size)
        .map(|i| {
            let mut s = Scenario::paper(exp, id).unwrap();
            s.sim.dt = dt;
            s.sim.duration = duration;
            s.sim.log_every = rng.random_range(1..=40);
            s.uncertainty.onset.time = rng.random_range(0.0..duration);
            s.uncertainty.friction.enabled = rng.random_bool(0.7);
            let mut plant = s.arm;
            for m in plant.link_mass.iter_mut() {
                *m *= rng.random_range(0.8..1.2);
            }
            s.plant = Some(plant);
            let x0 = s.initial.resolve(&s.reference.clone());
            let q: [f64; 3] = core::array::from_fn(|j| x0.q[j] + rng.random_range(-0.05..0.05));
            let qd: [f64; 3] = core::array::from_fn(|_| rng.random_range(-0.5..0.5));
            s.initial = InitialState::Given { q, qd };
            let f = if diverge && i == wild { 1e5 } else { rng.random_range(0.5..1.5) };
            match &mut s.controller {
                ControllerConfig::Ctc { gain, .. }
                | ControllerConfig::Smc { gain, .. }
                | ControllerConfig::Fsmc { gain, .. }
                | ControllerConfig::Rasmc { gain, .. }
                | ControllerConfig::RafsmcLambda { gain, .. } => gain[0] *= f,
                ControllerConfig::RafsmcK { gain_range, .. }
                | ControllerConfig::RafsmcKLambda { gain_range, .. } => gain_range[1] *= f,
            }
            s
        })
        .collect()
}

#[test]
fn lockstep_groups_of_every_law_give_the_scalar_bits() {
    let mut rng = SmallRng::seed_from_u64(1618);
    let ids = ["smc", "fsmc", "rasmc", "rafsmc-k", "rafsmc-lambda", "rafsmc-k-lambda", "ctc"];
    let mut diverged = 0;
    for (n, id) in ids.iter().cycle().take(28).enumerate() {
        let size = [4, 8, 12, 5][n % 4];
        let batch = lockstep_batch(&mut rng, id, size, n % 3 == 0);
        let want = scalar(&batch);
        diverged += want.iter().filter(|r| r.starts_with("Diverged")).count();
        assert_eq!(lanes::<4>(&batch), want, "{id}, L = 4, batch of {size}");
        assert_eq!(lanes::<8>(&batch), want, "{id}, L = 8, batch of {size}");
    }
    assert!(diverged >= 5, "{diverged} lanes diverged");
    // Supervisors of their own (tables, product t-norm, general systems) in lockstep too.
    for _ in 0..6 {
        let template = random_supervised(&mut rng);
        let mut batch = lockstep_batch(&mut rng, "rafsmc-k-lambda", 8, false);
        for s in batch.iter_mut() {
            s.controller = template.controller.clone();
        }
        assert_eq!(lanes::<4>(&batch), scalar(&batch), "{:?}", template.controller);
    }
}

#[test]
fn lockstep_groups_with_laws_and_systems_of_their_own_give_the_scalar_bits() {
    // Resident groups whose lanes differ in their supervisors, FSMC system or law: RASMC's forms
    // side by side (fixed, tables by numbers, product t-norm, general systems); FSMC lanes each on
    // a table of its own (the lanes' table path) or with general systems among them (the scalar
    // call per lane); and groups of several laws, one lane's gain raised until it diverges.
    let mut rng = SmallRng::seed_from_u64(2718);
    let ids = ["rasmc", "rafsmc-k", "rafsmc-lambda", "rafsmc-k-lambda", "fsmc", "smc", "ctc"];
    let (mut general, mut diverged) = (0, 0);
    for round in 0..18 {
        let tables_only = round % 2 == 0;
        // 0: RASMC's forms, 1: FSMC, 2: every law.
        let laws = match round % 3 {
            0 => &ids[..4],
            1 => &ids[4..5],
            _ => &ids[..],
        };
        let size = [4, 8, 12, 5][round % 4];
        let mut batch = lockstep_batch(&mut rng, "ctc", size, false);
        let wild = (round % 3 == 2 && round % 2 == 1).then(|| rng.random_range(0..size));
        for (i, s) in batch.iter_mut().enumerate() {
            let exp = if matches!(s.reference, ReferenceConfig::Sinusoids(_)) {
                "tracking"
            } else {
                "pick-and-place"
            };
            let mut c = Scenario::paper(exp, laws[rng.random_range(0..laws.len())]).unwrap().controller;
            supervise(&mut rng, &mut c, tables_only);
            match &mut c {
                ControllerConfig::Fsmc { fuzzy, gain, .. } => {
                    *fuzzy = random_source(&mut rng, [0.1, 1.0], tables_only);
                    gain[0] *= if wild == Some(i) { 1e5 } else { 1.0 };
                }
                ControllerConfig::Ctc { gain, .. }
                | ControllerConfig::Smc { gain, .. }
                | ControllerConfig::Rasmc { gain, .. }
                | ControllerConfig::RafsmcLambda { gain, .. } => {
                    gain[0] *= if wild == Some(i) { 1e5 } else { 1.0 }
                }
                ControllerConfig::RafsmcK { gain_range, .. }
                | ControllerConfig::RafsmcKLambda { gain_range, .. } => {
                    gain_range[1] *= if wild == Some(i) { 1e5 } else { 1.0 }
                }
            }
            general += format!("{c:?}").matches("Gaussian").count();
            s.controller = c;
        }
        let want = scalar(&batch);
        diverged += want.iter().filter(|r| r.starts_with("Diverged")).count();
        assert_eq!(lanes::<4>(&batch), want, "round {round}, L = 4");
        assert_eq!(lanes::<8>(&batch), want, "round {round}, L = 8");
    }
    assert!(general >= 3 && diverged >= 2, "{general} general systems, {diverged} lanes diverged");
}

#[test]
fn lockstep_groups_without_metrics_give_the_scalar_bits() {
    let mut rng = SmallRng::seed_from_u64(314);
    for id in ["rafsmc-k-lambda", "ctc", "fsmc"] {
        let batch = lockstep_batch(&mut rng, id, 8, true);
        let build = || -> Vec<Simulation> {
            batch
                .iter()
                .map(|s| {
                    let mut sim = s.build().unwrap();
                    sim.set_metrics(false);
                    sim
                })
                .collect()
        };
        let mut want = build();
        for sim in want.iter_mut() {
            sim.run_observed(|_| {});
        }
        let mut got = build();
        run_lanes::<4>(&mut got, |_, _| {});
        for (a, b) in got.iter().zip(&want) {
            assert_eq!(record(a, &[]), record(b, &[]), "{id}");
        }
    }
}

/// Increasing stops inside `0..=n` (a repeat, 0 and `n` itself now and then), for cutting runs of
/// up to `n` steps into spans.
fn random_stops(rng: &mut SmallRng, n: usize) -> Vec<usize> {
    let mut stops: Vec<usize> = (0..rng.random_range(1..=5)).map(|_| rng.random_range(0..=n)).collect();
    match rng.random_range(0..4) {
        0 => stops.push(0),
        1 => stops.push(n),
        2 => stops.push(stops[0]),
        _ => {}
    }
    stops.sort_unstable();
    stops
}

/// [`lanes`] in spans: `run_lanes_until` at each stop, then to the end; after each call every run
/// not done waits at the stop.
fn lanes_in_spans<const L: usize>(scenarios: &[Scenario], stops: &[usize], metrics: bool) -> Vec<String> {
    use rafsmc::core::sim::lanes::run_lanes_until;
    let mut sims: Vec<Simulation> = scenarios.iter().map(|s| s.build().unwrap()).collect();
    sims.iter_mut().for_each(|s| s.set_metrics(metrics));
    let mut samples = vec![Vec::new(); sims.len()];
    for &stop in stops.iter().chain(&[usize::MAX]) {
        run_lanes_until::<L>(&mut sims, stop, |i, smp| samples[i].push(*smp));
        for sim in &sims {
            assert!(sim.is_done() || sim.step_index() == stop, "stop {stop}: at {}", sim.step_index());
        }
    }
    assert!(sims.iter().all(Simulation::is_done));
    sims.iter().zip(&samples).map(|(sim, smp)| record(sim, smp)).collect()
}

fn scalar_with_metrics(scenarios: &[Scenario], metrics: bool) -> Vec<String> {
    if metrics {
        return scalar(scenarios);
    }
    scenarios
        .iter()
        .map(|s| {
            let mut sim = s.build().unwrap();
            sim.set_metrics(false);
            let mut samples = Vec::new();
            sim.run_observed(|smp| samples.push(*smp));
            record(&sim, &samples)
        })
        .collect()
}

#[test]
fn runs_cut_into_spans_give_the_scalar_bits() {
    // Paused lanes hand their state, estimator, FSMC memory, metrics and logging phase back to
    // their simulations, and take them up again in any lane: random mixed batches (the general
    // step, lanes refilled mid-span) and lockstep groups of every law (resident), with diverging
    // lanes, supervisors and systems of their own, metrics on and off, cut at random steps.
    let mut rng = SmallRng::seed_from_u64(1729);
    let longest = |b: &[Scenario]| b.iter().map(|s| s.sim.n_steps()).max().unwrap_or(0);
    let mut diverged = 0;
    for size in [1usize, 3, 4, 5, 9, 16, 31] {
        let batch: Vec<Scenario> = (0..size).map(|_| random_scenario(&mut rng)).collect();
        let want = scalar(&batch);
        diverged += want.iter().filter(|r| r.starts_with("Diverged")).count();
        let stops = random_stops(&mut rng, longest(&batch));
        assert_eq!(lanes_in_spans::<4>(&batch, &stops, true), want, "L = 4, batch of {size}, {stops:?}");
        assert_eq!(lanes_in_spans::<8>(&batch, &stops, true), want, "L = 8, batch of {size}, {stops:?}");
        assert_eq!(lanes_in_spans::<1>(&batch, &stops, true), want, "L = 1, batch of {size}, {stops:?}");
    }
    let ids = ["smc", "fsmc", "rasmc", "rafsmc-k", "rafsmc-lambda", "rafsmc-k-lambda", "ctc"];
    for (n, id) in ids.iter().cycle().take(21).enumerate() {
        let size = [4, 8, 5][n % 3];
        let mut batch = lockstep_batch(&mut rng, id, size, n % 3 == 0);
        if n % 4 == 1 {
            let template = random_supervised(&mut rng);
            for s in batch.iter_mut().filter(|s| s.controller.id() == template.controller.id()) {
                s.controller = template.controller.clone();
            }
        }
        let metrics = n % 5 != 2;
        let want = scalar_with_metrics(&batch, metrics);
        diverged += want.iter().filter(|r| r.starts_with("Diverged")).count();
        let stops = random_stops(&mut rng, longest(&batch));
        let got = lanes_in_spans::<4>(&batch, &stops, metrics);
        assert_eq!(got, want, "{id}, L = 4, batch of {size}, {stops:?}, metrics {metrics}");
        assert_eq!(lanes_in_spans::<8>(&batch, &stops, metrics), want, "{id}, L = 8, {stops:?}");
    }
    assert!(diverged >= 5, "{diverged} runs diverged");
}

#[test]
fn every_instruction_set_path_runs_in_spans_with_the_scalar_bits() {
    use rafsmc::batch::{run_batch_until_on, Isa};
    let mut rng = SmallRng::seed_from_u64(1105);
    let batch: Vec<Scenario> = (0..24).map(|_| random_scenario(&mut rng)).collect();
    let want = scalar(&batch);
    let n = batch.iter().map(|s| s.sim.n_steps()).max().unwrap_or(0);
    for isa in [Isa::Scalar, Isa::Portable, Isa::Avx2, Isa::Avx512] {
        let mut sims: Vec<Simulation> = batch.iter().map(|s| s.build().unwrap()).collect();
        let mut samples = vec![Vec::new(); sims.len()];
        for stop in [n / 7, n / 3, n / 3, n - 1, usize::MAX] {
            run_batch_until_on(isa, &mut sims, stop, |i, smp| samples[i].push(*smp));
            assert!(sims.iter().all(|s| s.is_done() || s.step_index() == stop), "{isa:?}, stop {stop}");
        }
        let got: Vec<String> = sims.iter().zip(&samples).map(|(sim, smp)| record(sim, smp)).collect();
        assert_eq!(got, want, "{isa:?}");
    }
}
