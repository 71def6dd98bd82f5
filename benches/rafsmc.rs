//! Criterion benches, one group per module (`cargo bench`; `cargo bench -- model` for one group).
use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::Vector3;
use rafsmc::core::fuzzy::PaperSystem;
use rafsmc::core::reference::Tracking;
use rafsmc::core::{Arm, Controller, ControllerConfig, Dynamics, Reference, Scenario, State};
use rafsmc::reproduce::run_all;

const LAWS: [&str; 7] = ["smc", "fsmc", "rasmc", "rafsmc-k", "rafsmc-lambda", "rafsmc-k-lambda", "ctc"];

fn model(c: &mut Criterion) {
    let arm = Arm::paper();
    let q = Vector3::new(0.3, -0.7, 1.1);
    let qd = Vector3::new(0.5, -1.0, 2.0);
    let tau = Vector3::new(100.0, -20.0, 5.0);
    let mut g = c.benchmark_group("model");
    g.bench_function("mass_matrix", |b| b.iter(|| arm.mass_matrix(black_box(&q))));
    g.bench_function("bias", |b| b.iter(|| arm.bias(black_box(&q), black_box(&qd))));
    g.bench_function("coriolis_matrix", |b| b.iter(|| arm.coriolis_matrix(black_box(&q), black_box(&qd))));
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

/// The general engine on systems read from text: a tipper-like Mamdani system (2 inputs, 3 rules,
/// Centroid 200) and the Table-1 system as 49 rules (center average), with sampled output terms.
fn fuzzy_general(c: &mut Criterion) {
    use rafsmc::core::fuzzy::general::{FuzzyEngine, Profile};
    use rafsmc::fuzzy_file::{self, Evaluator, Format};
    let tipper =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/fuzzy/tipper_matlab.fis"))
            .unwrap();
    let tipper =
        fuzzy_file::read_text(&tipper, Format::Fis, "tipper", Profile::Fuzzylite, Some(200)).unwrap().system;
    let table =
        Box::new(FuzzyEngine::from_two_input("fsmc", &PaperSystem::fsmc(), Profile::Fuzzylite).unwrap());
    let mut g = c.benchmark_group("fuzzy_general");
    for (name, sys, x) in
        [("tipper_centroid200", tipper, [6.3, 2.9]), ("table_7x7_center_average", table, [0.137, -0.42])]
    {
        // 4096 rows of pseudo-random inputs over the ranges, on one thread: per-point cost
        // across the terms' and rules' branches (divide the time by 4096).
        let ranges: Vec<(f64, f64)> = sys.inputs().iter().map(|v| (v.min, v.max)).collect();
        let mut seed = 0x9e37_79b9_7f4a_7c15u64;
        let rows: Vec<f64> = (0..4096 * ranges.len())
            .map(|i| {
                seed ^= seed << 13;
                seed ^= seed >> 7;
                seed ^= seed << 17;
                let (lo, hi) = ranges[i % ranges.len()];
                lo + (hi - lo) * (seed >> 11) as f64 / (1u64 << 53) as f64
            })
            .collect();
        let mut samples = vec![0.0; sys.samples_len()];
        sys.fill_samples(&mut samples).unwrap();
        let mut out = vec![0.0; 4096];
        g.bench_function(format!("{name}/rows4096"), |b| {
            b.iter(|| {
                fuzzy_file::evaluate_rows(
                    &sys,
                    &samples,
                    &mut Default::default(),
                    black_box(&rows),
                    &mut out,
                    Some(1),
                )
            })
        });
        let mut ev = Evaluator::new(sys);
        let mut y = [0.0];
        g.bench_function(name, |b| b.iter(|| ev.evaluate(black_box(&x), &mut y).map(|_| y[0])));
    }
    g.finish();
}

fn control(c: &mut Criterion) {
    let mut g = c.benchmark_group("control");
    let x = State { q: Vector3::new(0.31, 0.29, 0.33), qd: Vector3::new(1.0, 0.9, 1.1) };
    let r = Tracking.sample(0.2);
    for id in LAWS {
        let mut law = ControllerConfig::paper(rafsmc::core::Experiment::Tracking, id)
            .and_then(|cfg| cfg.build(Arm::paper(), 2e-5))
            .expect("paper law");
        g.bench_function(id, |b| b.iter(|| law.control(black_box(0.2), black_box(&x), black_box(&r))));
    }
    g.finish();
}

/// The firmware API (`control::firmware`) on the host, in both scalars: what an f32 build costs
/// relative to f64 on a desktop core (the Cortex-M4F figures come from `./scripts/embedded`).
fn firmware(c: &mut Criterion) {
    use rafsmc::core::control::firmware::FirmwareLaw;
    use rafsmc::core::{ArmParams, RefSample};
    let mut g = c.benchmark_group("firmware");
    let cfg =
        ControllerConfig::paper(rafsmc::core::Experiment::Tracking, "rafsmc-k-lambda").expect("paper law");
    let r = Tracking.sample(0.2);
    let x = State { q: Vector3::new(0.31, 0.29, 0.33), qd: Vector3::new(1.0, 0.9, 1.1) };
    let mut law64 = FirmwareLaw::<f64>::new(&cfg, &ArmParams::paper(), 2e-5).expect("builds");
    g.bench_function("rafsmc-k-lambda/f64", |b| b.iter(|| law64.control(black_box(&x), black_box(&r))));
    let x32 = State { q: x.q.map(|v| v as f32), qd: x.qd.map(|v| v as f32) };
    let r32 =
        RefSample { q: r.q.map(|v| v as f32), qd: r.qd.map(|v| v as f32), qdd: r.qdd.map(|v| v as f32) };
    let mut law32 = FirmwareLaw::<f32>::new(&cfg, &ArmParams::paper(), 2e-5).expect("builds");
    g.bench_function("rafsmc-k-lambda/f32", |b| b.iter(|| law32.control(black_box(&x32), black_box(&r32))));
    g.finish();
}

fn sim(c: &mut Criterion) {
    let mut g = c.benchmark_group("sim");
    for id in LAWS {
        let mut sc = Scenario::paper("tracking", id).expect("paper scenario");
        sc.sim.duration = 1e9 * sc.sim.dt; // never runs out inside a bench
        let mut sim = sc.build().expect("valid scenario");
        // Past the onset: disturbance and the changed link 3 are active.
        for _ in 0..110_000 {
            sim.step().expect("running");
        }
        g.bench_function(format!("closed_loop_step/{id}"), |b| {
            b.iter(|| black_box(sim.step().expect("running")))
        });
    }
    g.finish();
}

fn experiment(c: &mut Criterion) {
    let mut g = c.benchmark_group("experiment");
    g.sample_size(10).measurement_time(Duration::from_secs(8));
    let sc = Scenario::paper("tracking", "rafsmc-k-lambda").expect("paper scenario");
    g.bench_function("tracking_4s/rafsmc-k-lambda", |b| {
        b.iter(|| {
            let mut sim = sc.build().expect("valid");
            sim.run_observed(|_| ())
        })
    });
    g.finish();
}

fn rollouts(c: &mut Criterion) {
    let mut g = c.benchmark_group("rollouts");
    g.sample_size(10).measurement_time(Duration::from_secs(8));
    let scenarios: Vec<Scenario> = (0..16)
        .map(|i| {
            let mut s = Scenario::paper("tracking", LAWS[i % 6]).expect("paper scenario");
            s.sim.duration = 0.25;
            s
        })
        .collect();
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("pool");
        g.bench_function(format!("16x0.25s/threads={threads}"), |b| {
            b.iter(|| pool.install(|| run_all(&scenarios, false, None, None, &|_, _| ()).expect("runs")))
        });
    }
    g.finish();
}

/// 64 mixed scenarios (both experiments, the seven laws, each 0.05 s = 2 500 steps, 2 000 past
/// the onset), one thread: one at a time on the scalar loop, and on each lane path this CPU has;
/// then 64 of one law, and 64 driven by a fixed torque (no law), scalar against AVX2 × 4.
fn lanes(c: &mut Criterion) {
    use rafsmc::batch::{run_batch_on, Isa};
    let mut g = c.benchmark_group("lanes");
    g.sample_size(10).measurement_time(Duration::from_secs(6));
    let sims = batch_of_64(|i| LAWS[(i / 2) % 7]);
    g.throughput(criterion::Throughput::Elements(64 * 2500));
    g.bench_function("64_mixed/scalar", |b| {
        b.iter(|| {
            let mut v = sims.clone();
            for s in &mut v {
                s.run_observed(|_| ());
            }
            v
        })
    });
    for isa in [Isa::Portable, Isa::Avx2, Isa::Avx512] {
        if !isa.available() {
            continue;
        }
        g.bench_function(format!("64_mixed/{}x{}", isa.name(), isa.lanes()), |b| {
            b.iter(|| {
                let mut v = sims.clone();
                run_batch_on(isa, &mut v, |_, _| ());
                v
            })
        });
    }
    // One law at a time: how far the lanes get past the scalar loop when every lane runs the
    // cheapest law (`ctc`, no fuzzy supervisor) or the paper's (`rafsmc-k-lambda`).
    for law in ["ctc", "rafsmc-k-lambda"] {
        let sims = batch_of_64(|_| law);
        for isa in [Isa::Scalar, Isa::Avx2].into_iter().filter(|i| i.available()) {
            g.bench_function(format!("64_{law}/{}", path_name(isa)), |b| {
                b.iter(|| {
                    let mut v = sims.clone();
                    run_batch_on(isa, &mut v, |_, _| ());
                    v
                })
            });
        }
    }
    // No law at all: a fixed torque through `LaneGroup` (the vector environment's path), so the
    // plant, τd, the reference, the metrics and the bookkeeping are all that is timed.
    {
        use rafsmc::batch::step_group_on;
        use rafsmc::core::sim::lanes::{Drive, LaneGroup};
        let sims = batch_of_64(|_| "ctc");
        let drive = [Drive::Torque(Vector3::new(1.0, -0.5, 0.2)); 4];
        for isa in [Isa::Scalar, Isa::Avx2].into_iter().filter(|i| i.available()) {
            g.bench_function(format!("64_torque_only/{}", path_name(isa)), |b| {
                b.iter(|| {
                    let mut v = sims.clone();
                    for chunk in v.chunks_mut(4) {
                        let mut group = LaneGroup::<4>::new();
                        group.load(chunk);
                        for _ in 0..2500 {
                            step_group_on(isa, &mut group, chunk, &drive, |_, _| ()).expect("finite torque");
                        }
                    }
                    v
                })
            });
        }
    }
    g.finish();
}

/// 64 scenarios of 0.05 s (onset at 0.01 s), tracking and pick-and-place in turn, scenario `i`
/// under `law(i)`.
fn batch_of_64(law: impl Fn(usize) -> &'static str) -> Vec<rafsmc::core::Simulation> {
    (0..64)
        .map(|i| {
            let exp = if i % 2 == 0 { "tracking" } else { "pick-and-place" };
            let mut s = Scenario::paper(exp, law(i)).expect("paper scenario");
            s.sim.duration = 0.05;
            s.uncertainty.onset.time = 0.01;
            s.build().expect("valid")
        })
        .collect()
}

/// A lane path's bench name: `scalar`, or the ISA and its lane count (`avx2x4`).
fn path_name(isa: rafsmc::batch::Isa) -> String {
    match isa {
        rafsmc::batch::Isa::Scalar => "scalar".into(),
        _ => format!("{}x{}", isa.name(), isa.lanes()),
    }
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
    // The ratio itself, from interleaved pairs (the machine is shared: adjacent runs see the same load).
    let mut ratios: Vec<f64> = (0..41)
        .map(|_| {
            let t0 = std::time::Instant::now();
            black_box(sc.build().expect("valid").run());
            let plain = t0.elapsed().as_secs_f64();
            let t0 = std::time::Instant::now();
            black_box(rafsmc::log::run_logged(&sc, &path).expect("log written"));
            t0.elapsed().as_secs_f64() / plain
        })
        .collect();
    ratios.sort_by(f64::total_cmp);
    println!(
        "log/overhead: logged / unlogged wall time, 0.5 s run at 1 kHz, median of 41 interleaved pairs = {:.3} \
         (overhead {:+.1} %; quartiles {:.3}–{:.3})",
        ratios[20],
        (ratios[20] - 1.0) * 100.0,
        ratios[10],
        ratios[30]
    );
    let _ = std::fs::remove_file(&path);
}

/// `example-robot-data`'s robots directory (`RAFSMC_ROBOTS`, else where `scripts/python-env`
/// installs the wheel into `.venv`), if present.
fn robots_dir() -> Option<std::path::PathBuf> {
    if let Ok(d) = std::env::var("RAFSMC_ROBOTS") {
        return Some(d.into());
    }
    let lib = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(".venv/lib");
    std::fs::read_dir(lib).ok()?.flatten().find_map(|e| {
        let d = e.path().join("site-packages/cmeel.prefix/share/example-robot-data/robots");
        d.is_dir().then_some(d)
    })
}

/// A scalar that counts its arithmetic: the flops of one call of a chain algorithm.
#[derive(Clone, Copy)]
struct Counted(f64);
static FLOPS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
fn tick() {
    FLOPS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
}
macro_rules! counted_op {
    ($tr:ident, $f:ident, $op:tt) => {
        impl std::ops::$tr for Counted {
            type Output = Counted;
            fn $f(self, b: Counted) -> Counted {
                tick();
                Counted(self.0 $op b.0)
            }
        }
    };
}
counted_op!(Add, add, +);
counted_op!(Sub, sub, -);
counted_op!(Mul, mul, *);
counted_op!(Div, div, /);
impl std::ops::Neg for Counted {
    type Output = Counted;
    fn neg(self) -> Counted {
        Counted(-self.0)
    }
}
impl rafsmc::core::model::chain::spatial::Num for Counted {
    fn of(x: f64) -> Self {
        Counted(x)
    }
    fn sin_cos(self) -> (Self, Self) {
        let (s, c) = self.0.sin_cos();
        (Counted(s), Counted(c))
    }
    fn sqrt(self) -> Self {
        tick();
        Counted(self.0.sqrt())
    }
}

fn chain_arm<const N: usize>(
    c: &mut Criterion,
    name: &str,
    config: &rafsmc::core::model::chain::ChainConfig<N>,
    flops: &mut Vec<String>,
) {
    use rafsmc::core::model::chain::algorithms as alg;
    use rafsmc::core::model::chain::{Chain, ChainData};
    let chain = Chain::<N>::new(config).unwrap();
    let mut data = ChainData::<N>::new();
    let q: [f64; N] = std::array::from_fn(|i| 0.3 - 0.2 * i as f64);
    let qd: [f64; N] = std::array::from_fn(|i| 0.5 + 0.1 * i as f64);
    let x: [f64; N] = std::array::from_fn(|i| 1.0 - 0.3 * i as f64);
    let mut g = c.benchmark_group(format!("chain/{name}"));
    g.bench_function("rnea", |b| {
        b.iter(|| alg::rnea(&chain, &mut data, black_box(&q), black_box(&qd), black_box(&x)))
    });
    g.bench_function("bias", |b| {
        b.iter(|| alg::rnea(&chain, &mut data, black_box(&q), black_box(&qd), &[0.0; N]))
    });
    g.bench_function("crba", |b| b.iter(|| alg::crba(&chain, &mut data, black_box(&q))));
    g.bench_function("aba", |b| {
        b.iter(|| alg::aba(&chain, &mut data, black_box(&q), black_box(&qd), black_box(&x)))
    });
    g.bench_function("crba_cholesky", |b| {
        b.iter(|| alg::forward_dynamics_crba(&chain, &mut data, black_box(&q), black_box(&qd), black_box(&x)))
    });
    g.bench_function("forward_dynamics", |b| {
        b.iter(|| alg::forward_dynamics(&chain, &mut data, black_box(&q), black_box(&qd), black_box(&x)))
    });
    g.bench_function("coriolis", |b| {
        b.iter(|| alg::coriolis(&chain, &mut data, black_box(&q), black_box(&qd)))
    });
    g.finish();
    // Flops of one call of each, counted.
    let counted = Chain::<N, Counted>::new(config).unwrap();
    let mut cd = ChainData::<N, Counted>::new();
    let (cq, cqd, cx) = (q.map(Counted), qd.map(Counted), x.map(Counted));
    let count = |f: &mut dyn FnMut()| {
        FLOPS.store(0, std::sync::atomic::Ordering::Relaxed);
        f();
        FLOPS.load(std::sync::atomic::Ordering::Relaxed)
    };
    let rnea = count(&mut || {
        black_box(alg::rnea(&counted, &mut cd, &cq, &cqd, &cx));
    });
    let crba = count(&mut || {
        black_box(alg::crba(&counted, &mut cd, &cq));
    });
    let aba = count(&mut || {
        black_box(alg::aba(&counted, &mut cd, &cq, &cqd, &cx));
    });
    let chol = count(&mut || {
        black_box(alg::forward_dynamics_crba(&counted, &mut cd, &cq, &cqd, &cx));
    });
    flops.push(format!("\"{name}\": {{\"n\": {N}, \"rnea\": {rnea}, \"crba\": {crba}, \"aba\": {aba}, \"crba_cholesky\": {chol}}}"));
}

/// The serial chain on the paper's arm (its URDF, against the closed form) and on UR5 and Panda
/// from `example-robot-data` when installed; writes the counted flops to
/// `target/criterion/chain/flops.json` for `compare_peers.py`.
fn chain(c: &mut Criterion) {
    use rafsmc::arm::Arm as UrdfArm;
    use rafsmc::urdf::UrdfOptions;
    let mut flops = Vec::new();
    let paper = rafsmc::core::ArmParams::paper().chain_config().unwrap();
    chain_arm::<3>(c, "paper", &paper, &mut flops);
    match robots_dir() {
        None => eprintln!("chain: example-robot-data not found (set RAFSMC_ROBOTS): UR5 and Panda skipped"),
        Some(dir) => {
            let load = |path: &str, tip: Option<&str>| {
                let opts = UrdfOptions { tip: tip.map(String::from), ..Default::default() };
                UrdfArm::from_urdf_with(dir.join(path), &opts).unwrap()
            };
            let ur5 = load("ur_description/urdf/ur5_robot.urdf", None);
            let cfg = |a: &UrdfArm| (a.joint_configs().to_vec(), a.urdf().tool, a.gravity_vector());
            let (j, tool, gravity) = cfg(&ur5);
            let ur5c = rafsmc::core::model::chain::ChainConfig::<6> {
                joints: std::array::from_fn(|i| j[i]),
                tool,
                gravity,
            };
            chain_arm::<6>(c, "ur5", &ur5c, &mut flops);
            let panda = load("panda_description/urdf/panda.urdf", Some("panda_hand"));
            let (j, tool, gravity) = cfg(&panda);
            let pc = rafsmc::core::model::chain::ChainConfig::<7> {
                joints: std::array::from_fn(|i| j[i]),
                tool,
                gravity,
            };
            chain_arm::<7>(c, "panda", &pc, &mut flops);
        }
    }
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("target/criterion/chain");
    let _ = std::fs::create_dir_all(&dir);
    let _ = std::fs::write(dir.join("flops.json"), format!("{{{}}}\n", flops.join(", ")));
}

criterion_group!(
    benches,
    model,
    chain,
    fuzzy,
    fuzzy_general,
    control,
    firmware,
    sim,
    experiment,
    rollouts,
    lanes,
    log
);
criterion_main!(benches);
