//! Criterion benches, one group per core module (`cargo bench`).
use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::Vector3;
use rafsmc::core::fuzzy::PaperSystem;
use rafsmc::core::{Arm, Dynamics, Scenario};

fn model(c: &mut Criterion) {
    let arm = Arm::paper();
    let q = Vector3::new(0.3, -0.7, 1.1);
    let qd = Vector3::new(0.5, -1.0, 2.0);
    let tau = Vector3::new(100.0, -20.0, 5.0);
    let mut g = c.benchmark_group("model");
    g.bench_function("mass_matrix", |b| b.iter(|| arm.mass_matrix(black_box(&q))));
    g.bench_function("bias", |b| b.iter(|| arm.bias(black_box(&q), black_box(&qd))));
    g.bench_function("forward_dynamics", |b| {
        b.iter(|| arm.forward_dynamics(black_box(&q), black_box(&qd), black_box(&tau)))
    });
    g.finish();
}

fn fuzzy(c: &mut Criterion) {
    let f = PaperSystem::fsmc();
    let mut g = c.benchmark_group("fuzzy");
    g.bench_function("fsmc_7x7/fast", |b| b.iter(|| f.evaluate(black_box(0.137), black_box(-0.42))));
    g.bench_function("fsmc_7x7/full", |b| b.iter(|| f.evaluate_full(black_box(0.137), black_box(-0.42))));
    g.finish();
}

fn sim(c: &mut Criterion) {
    let mut g = c.benchmark_group("sim");
    let mut sc = Scenario::paper("tracking", "ctc").expect("paper scenario");
    sc.sim.duration = 1e9 * sc.sim.dt; // never runs out inside a bench
    let mut sim = sc.build().expect("valid scenario");
    g.bench_function("closed_loop_step/ctc", |b| b.iter(|| black_box(sim.step().expect("running"))));
    g.finish();
}

/// A whole short run with and without MCAP logging (logging must add little to the run itself).
fn log(c: &mut Criterion) {
    let mut sc = Scenario::paper("tracking", "rafsmc-k-lambda").expect("paper scenario");
    sc.sim.duration = 0.5;
    let path = std::env::temp_dir().join(format!("rafsmc-bench-{}.mcap", std::process::id()));
    let mut g = c.benchmark_group("log");
    g.sample_size(10);
    g.bench_function("run_0.5s/unlogged", |b| b.iter(|| sc.build().expect("valid").run()));
    g.bench_function("run_0.5s/logged", |b| {
        b.iter(|| rafsmc::log::run_logged(&sc, &path).expect("log written"))
    });
    g.finish();
    let _ = std::fs::remove_file(&path);
}

criterion_group!(benches, model, fuzzy, sim, log);
criterion_main!(benches);
