//! The controllers as Cortex-M4F firmware (`crates/rafsmc-m4`) under QEMU, against the host.
//!
//! `embedded_firmware_matches_host` writes test vectors (random independent steps, 1 000-step
//! sequences taken from each law's own closed-loop run around the onset of the link-3 change, and
//! NaN/inf measurements), builds the firmware with them, runs it on QEMU's `mps2-an386`
//! (`-icount shift=0`: instructions drive the virtual clock), and checks every torque: `f64` and
//! `f32` bit for bit against the same [`FirmwareLaw`] on the host, and `f32` within 1e-4 of the host
//! `f64` relative to the step's largest torque. It prints the instructions per control step and
//! the stack of every law. It needs `qemu-system-arm` and the `thumbv7em-none-eabihf` target, so it
//! is `#[ignore]`d here and run by `./scripts/embedded` (which installs both).
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use nalgebra::Vector3;
use rafsmc::core::control::firmware::{Fault, FirmwareLaw};
use rafsmc::core::{ArmParams, ControllerConfig, Experiment, Real, RefSample, Scenario, State};
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

/// Law ids in the order the firmware indexes them (`ControllerConfig::IDS`).
const LAWS: [&str; 7] = ["smc", "fsmc", "rasmc", "rafsmc-k", "rafsmc-lambda", "rafsmc-k-lambda", "ctc"];
/// The paper's control period `[s]`.
const PERIOD: f64 = 2e-5;
/// f32 torque tolerance, relative to the step's largest host-f64 torque component.
const F32_TOLERANCE: f64 = 1e-4;
/// Most memory a law may need `[bytes]`: its control call's stack, the stack of building it, and its
/// object plus a control call.
const STACK_LIMIT: usize = 8 * 1024;

/// A block of steps as the firmware reads it.
struct Block {
    exp: Experiment,
    /// Index in [`LAWS`], or `None` for every law.
    law: Option<usize>,
    /// Reset the law before every step (independent steps) instead of carrying its state.
    reset_each: bool,
    rows: Vec<[f64; 15]>,
    /// What the block is, for messages.
    name: String,
    /// Holds non-finite or overflowing inputs.
    faulty: bool,
}

fn row(x: &State<3>, r: &RefSample<3>) -> [f64; 15] {
    let mut v = [0.0; 15];
    for i in 0..3 {
        v[i] = x.q[i];
        v[3 + i] = x.qd[i];
        v[6 + i] = r.q[i];
        v[9 + i] = r.qd[i];
        v[12 + i] = r.qdd[i];
    }
    v
}

/// Random states and references: half far from the reference, half within the supervisors'
/// ±0.05 input range.
fn random_rows(seed: u64, n: usize) -> Vec<[f64; 15]> {
    let mut rng = SmallRng::seed_from_u64(seed);
    (0..n)
        .map(|k| {
            let mut v = [0.0; 15];
            for i in 0..3 {
                v[6 + i] = rng.random_range(-3.0..3.0);
                v[9 + i] = rng.random_range(-3.0..3.0);
                v[12 + i] = rng.random_range(-10.0..10.0);
                let spread = if k % 2 == 0 { 1.0 } else { 0.04 };
                v[i] = v[6 + i] + rng.random_range(-spread..spread);
                v[3 + i] = v[9 + i] + rng.random_range(-spread..spread);
            }
            v
        })
        .collect()
}

/// 1 000 consecutive control samples of the law's own paper run, from 10 ms before the onset.
fn closed_loop_rows(exp: Experiment, law: &str) -> Vec<[f64; 15]> {
    let scenario = Scenario::paper_for(exp, ControllerConfig::paper(exp, law).unwrap());
    let mut sim = scenario.build().unwrap();
    let start = ((exp.onset() - 0.01) / PERIOD).round() as usize;
    let mut rows = Vec::new();
    while rows.len() < 1000 {
        let s = sim.step().unwrap();
        if s.k >= start {
            rows.push(row(&s.state, &s.reference));
        }
    }
    rows
}

/// Valid rows with NaN and ±inf put into measurements and references, and one row whose f32
/// conversion overflows.
fn fault_rows() -> Vec<[f64; 15]> {
    let mut rows = random_rows(7, 16);
    let bad = [(1, 0, f64::NAN), (3, 4, f64::INFINITY), (5, 7, f64::NAN), (7, 13, f64::NEG_INFINITY)];
    for (r, c, v) in bad {
        rows[r][c] = v;
    }
    rows[9][12] = 1e300; // finite in f64, inf in f32
    rows[11][2] = 1e200;
    rows
}

fn blocks() -> Vec<Block> {
    let mut out = Vec::new();
    for (e, exp) in Experiment::ALL.into_iter().enumerate() {
        out.push(Block {
            exp,
            law: None,
            reset_each: true,
            rows: random_rows(100 + e as u64, 200),
            name: format!("{} random steps", exp.name()),
            faulty: false,
        });
    }
    for exp in Experiment::ALL {
        for (l, law) in LAWS.iter().enumerate() {
            out.push(Block {
                exp,
                law: Some(l),
                reset_each: false,
                rows: closed_loop_rows(exp, law),
                name: format!("{} closed-loop sequence of {law}", exp.name()),
                faulty: false,
            });
        }
    }
    out.push(Block {
        exp: Experiment::Tracking,
        law: None,
        reset_each: false,
        rows: fault_rows(),
        name: "non-finite inputs".into(),
        faulty: true,
    });
    out
}

/// The firmware's vector file: `RFMV`, version 1, block count, then per block
/// `exp u8, law u8 (255 = all), kind u8 (0 independent, 1 sequence), 0 u8, n u32, period f64`
/// and `n × 15` f64 (q, q̇, qd, q̇d, q̈d), all little-endian.
fn encode(blocks: &[Block]) -> Vec<u8> {
    let mut b = b"RFMV".to_vec();
    b.extend(1u32.to_le_bytes());
    b.extend((blocks.len() as u32).to_le_bytes());
    for blk in blocks {
        b.push(if blk.exp == Experiment::Tracking { 0 } else { 1 });
        b.push(blk.law.map_or(255, |l| l as u8));
        b.push(if blk.reset_each { 0 } else { 1 });
        b.push(0);
        b.extend((blk.rows.len() as u32).to_le_bytes());
        b.extend(PERIOD.to_le_bytes());
        for r in &blk.rows {
            for v in r {
                b.extend(v.to_le_bytes());
            }
        }
    }
    b
}

/// The fault of the last call as its telemetry code (0: none).
fn fault_code(f: Option<Fault>) -> u8 {
    f.map_or(0, Fault::code)
}

/// The host's answer for one block, law and scalar: `(fault, torque)` per step. With `via_f32` the
/// inputs are first rounded to f32 (the measurements an f32 firmware has).
fn host_run<T: Real>(blk: &Block, law: usize, via_f32: bool) -> Vec<(u8, [T; 3])> {
    let config = ControllerConfig::paper(blk.exp, LAWS[law]).unwrap();
    let mut fw = FirmwareLaw::<T>::new(&config, &ArmParams::paper(), PERIOD).unwrap();
    blk.rows
        .iter()
        .map(|v| {
            if blk.reset_each {
                fw.reset();
            }
            let c = |i: usize| T::c(if via_f32 { v[i] as f32 as f64 } else { v[i] });
            let x = State { q: Vector3::new(c(0), c(1), c(2)), qd: Vector3::new(c(3), c(4), c(5)) };
            let r = RefSample {
                q: Vector3::new(c(6), c(7), c(8)),
                qd: Vector3::new(c(9), c(10), c(11)),
                qdd: Vector3::new(c(12), c(13), c(14)),
            };
            let u = fw.control(&x, &r);
            (fault_code(fw.fault()), u)
        })
        .collect()
}

/// One `B` line of the firmware.
struct RunRecord {
    n: u64,
    ticks: u64,
    null_ticks: u64,
    stack: usize,
    build_stack: usize,
    law_bytes: usize,
}

/// The firmware's output parsed: calibration, runs by `(block, law, scalar)`, steps by the same key.
struct Device {
    instructions_per_tick: f64,
    runs: BTreeMap<(usize, usize, String), RunRecord>,
    steps: BTreeMap<(usize, usize, String), Vec<(u8, [u64; 3])>>,
    /// The interrupt-driven loop: its block, the periods it ran, and the torque bits per period.
    isr: Option<(usize, usize, Vec<[u64; 3]>)>,
}

fn parse(stdout: &str) -> Device {
    let mut dev =
        Device { instructions_per_tick: f64::NAN, runs: BTreeMap::new(), steps: BTreeMap::new(), isr: None };
    let mut ended = false;
    for line in stdout.lines() {
        let f: Vec<&str> = line.split_whitespace().collect();
        let num = |i: usize| -> u64 { f[i].parse().unwrap_or_else(|_| panic!("bad number in {line:?}")) };
        match f.first().copied() {
            Some("K") => dev.instructions_per_tick = num(2) as f64 / num(1) as f64,
            Some("B") => {
                let key = (num(1) as usize, num(2) as usize, f[3].to_string());
                dev.runs.insert(
                    key,
                    RunRecord {
                        n: num(4),
                        ticks: num(5),
                        null_ticks: num(6),
                        stack: num(7) as usize,
                        build_stack: num(8) as usize,
                        law_bytes: num(9) as usize,
                    },
                );
            }
            Some("R") => {
                let key = (num(1) as usize, num(2) as usize, f[3].to_string());
                let hex = |i: usize| {
                    u64::from_str_radix(f[i], 16).unwrap_or_else(|_| panic!("bad hex in {line:?}"))
                };
                let steps = dev.steps.entry(key).or_default();
                assert_eq!(steps.len() as u64, num(4), "steps out of order: {line:?}");
                steps.push((num(5) as u8, [hex(6), hex(7), hex(8)]));
            }
            Some("I") => dev.isr = Some((num(1) as usize, num(2) as usize, Vec::new())),
            Some("J") => {
                let hex = |i: usize| {
                    u64::from_str_radix(f[i], 16).unwrap_or_else(|_| panic!("bad hex in {line:?}"))
                };
                let isr = dev.isr.as_mut().expect("J lines follow the I line");
                assert_eq!(isr.2.len() as u64, num(1), "periods out of order: {line:?}");
                isr.2.push([hex(2), hex(3), hex(4)]);
            }
            Some("END") => ended = true,
            _ => {}
        }
    }
    assert!(ended, "the firmware did not finish; its output:\n{stdout}");
    dev
}

fn firmware_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("crates/rafsmc-m4")
}

/// Builds the firmware around `vectors` and returns the ELF's path.
fn build_firmware(vectors: &Path) -> PathBuf {
    let dir = firmware_dir();
    let target = dir.join("target");
    let mut cmd = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
    cmd.args(["build", "--release", "-j2"])
        .current_dir(&dir)
        .env("RAFSMC_M4_VECTORS", vectors)
        .env("CARGO_TARGET_DIR", &target);
    // The outer test's flags are for the host.
    for var in ["RUSTFLAGS", "CARGO_ENCODED_RUSTFLAGS", "CARGO_BUILD_TARGET", "RUSTC_WRAPPER"] {
        cmd.env_remove(var);
    }
    let status = cmd.status().expect("cargo runs");
    assert!(status.success(), "building the firmware failed ({status})");
    target.join("thumbv7em-none-eabihf/release/rafsmc-m4")
}

fn run_qemu(elf: &Path) -> String {
    let out = Command::new("timeout")
        .args(["900", "qemu-system-arm", "-machine", "mps2-an386", "-cpu", "cortex-m4", "-nographic"])
        .args(["-semihosting-config", "enable=on,target=native", "-icount", "shift=0", "-kernel"])
        .arg(elf)
        .output()
        .expect("qemu-system-arm runs (./scripts/embedded installs it)");
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "the firmware exited with {} (a panic on the target exits non-zero); stderr:\n{}\nstdout tail:\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr),
        stdout.lines().rev().take(20).collect::<Vec<_>>().join("\n")
    );
    stdout
}

/// Worst f32 error seen: relative value, block, law, step.
#[derive(Default)]
struct Worst {
    rel: f64,
    at: String,
    /// Against the f64 law on the unrounded inputs (includes the inputs' rounding to f32).
    rel_exact: f64,
}

/// Compares the device's steps of one run with the host, bit for bit; returns the steps' count.
fn compare<T: Real>(dev: &Device, b: usize, law: usize, blk: &Block, worst: &mut Worst) -> usize {
    let key = (b, law, T::NAME.to_string());
    let got = dev
        .steps
        .get(&key)
        .unwrap_or_else(|| panic!("no output for {} / {} / {}", blk.name, LAWS[law], T::NAME));
    let want = host_run::<T>(blk, law, false);
    // For f32: the f64 law on the f32 firmware's measurements, and on the exact ones (not after
    // non-finite inputs: the two scalars overflow at different magnitudes).
    let f64_refs = (T::BYTES == 4 && !blk.faulty)
        .then(|| (host_run::<f64>(blk, law, true), host_run::<f64>(blk, law, false)));
    assert_eq!(got.len(), want.len(), "{} / {}: step count", blk.name, LAWS[law]);
    for (i, ((gf, gu), (wf, wu))) in got.iter().zip(&want).enumerate() {
        let wbits = wu.map(|v| v.to_bits_u64());
        assert_eq!(
            (*gf, *gu),
            (*wf, wbits),
            "{} / {} / {} step {i}: target (fault, torque bits) differ from the host's ({:?} vs {:?})",
            blk.name,
            LAWS[law],
            T::NAME,
            gu,
            wbits
        );
        if *gf != 0 {
            assert_eq!(*gu, [0; 3], "{} step {i}: a fault must give zero torque", blk.name);
        }
        // f32 against the host's f64, where both returned a torque.
        let Some((want64, want64_exact)) = &f64_refs else { continue };
        let (f64_fault, u64) = want64[i];
        if *wf == 0 && f64_fault == 0 {
            let exact = want64_exact[i].1;
            let scale = |u: &[f64; 3]| u.iter().fold(0.0_f64, |m, v| m.max(v.abs())).max(1.0);
            for j in 0..3 {
                let rel = (wu[j].to_f64() - u64[j]).abs() / scale(&u64);
                if rel > worst.rel {
                    worst.rel = rel;
                    worst.at = format!(
                        "{} / {} step {i} joint {j}: f32 {} vs f64 {}",
                        blk.name,
                        LAWS[law],
                        wu[j].to_f64(),
                        u64[j]
                    );
                }
                worst.rel_exact = worst.rel_exact.max((wu[j].to_f64() - exact[j]).abs() / scale(&exact));
            }
        }
    }
    got.len()
}

#[test]
#[ignore = "needs qemu-system-arm and the thumbv7em-none-eabihf target: run ./scripts/embedded"]
fn embedded_firmware_matches_host() {
    let blocks = blocks();
    let vectors = Path::new(env!("CARGO_TARGET_TMPDIR")).join("rafsmc-m4-vectors.bin");
    std::fs::write(&vectors, encode(&blocks)).unwrap();
    let elf = build_firmware(&vectors);
    let dev = parse(&run_qemu(&elf));
    assert!(
        (dev.instructions_per_tick - dev.instructions_per_tick.round()).abs() < 0.01,
        "SysTick calibration is not a whole number of instructions per tick: {}",
        dev.instructions_per_tick
    );

    let mut worst = Worst::default();
    let mut checked = 0;
    for (b, blk) in blocks.iter().enumerate() {
        let laws: Vec<usize> = blk.law.map_or((0..LAWS.len()).collect(), |l| vec![l]);
        for law in laws {
            checked += compare::<f64>(&dev, b, law, blk, &mut worst);
            checked += compare::<f32>(&dev, b, law, blk, &mut worst);
        }
    }
    // The interrupt-driven loop ran the tracking sequence of rafsmc-k-lambda (law 5), one sample
    // per SysTick period, and wrote what the host's f32 law computes.
    let (isr_block, periods, torques) = dev.isr.as_ref().expect("the firmware ran its interrupt-driven loop");
    let blk = &blocks[*isr_block];
    assert_eq!(blk.law, Some(5), "interrupt-driven loop on {}", blk.name);
    assert_eq!((*periods, torques.len()), (blk.rows.len(), blk.rows.len()));
    let want = host_run::<f32>(blk, 5, false);
    for (k, (got, (_, w))) in torques.iter().zip(&want).enumerate() {
        assert_eq!(*got, w.map(|v| v.to_bits_u64()), "interrupt-driven loop, period {k}");
    }
    checked += torques.len();

    // The fault block: every bad row flagged on both scalars, the 1e300 row only in f32.
    let fault_block = blocks.len() - 1;
    for law in 0..LAWS.len() {
        let f64s = &dev.steps[&(fault_block, law, "f64".to_string())];
        let f32s = &dev.steps[&(fault_block, law, "f32".to_string())];
        for row in [1, 3, 5, 7] {
            assert_ne!(f64s[row].0, 0, "{}: row {row} not flagged in f64", LAWS[law]);
            assert_ne!(f32s[row].0, 0, "{}: row {row} not flagged in f32", LAWS[law]);
        }
        assert_eq!(f32s[9].0, 2, "{}: the 1e300 reference is inf in f32", LAWS[law]);
        assert_eq!(f64s[0].0, 0, "{}: a valid row flagged", LAWS[law]);
    }

    println!("\nFirmware on QEMU mps2-an386 (Cortex-M4F), {checked} control steps compared with the host");
    println!("(incl. {periods} periods of the SysTick-driven control loop at 50 kHz of virtual time).");
    println!("f64 and f32: every torque bit-identical to the host's FirmwareLaw. f32 vs the host's f64 law");
    println!("on the same (f32) measurements: worst {:.2e} of the step's largest torque", worst.rel);
    println!("({}); vs the f64 law on the unrounded f64 inputs: {:.2e}.", worst.at, worst.rel_exact);
    println!("SysTick calibration: {} instructions per tick.\n", dev.instructions_per_tick);
    println!("Instructions per control step (1 000-step closed-loop sequences, mean of both experiments):");
    let mut table = Vec::new();
    for (law, name) in LAWS.iter().enumerate() {
        for scalar in ["f32", "f64"] {
            let seqs: Vec<&RunRecord> = blocks
                .iter()
                .enumerate()
                .filter(|(_, blk)| blk.law == Some(law))
                .map(|(b, _)| &dev.runs[&(b, law, scalar.to_string())])
                .collect();
            let per_step: Vec<f64> = seqs
                .iter()
                .map(|r| (r.ticks - r.null_ticks) as f64 * dev.instructions_per_tick / r.n as f64)
                .collect();
            let mean = per_step.iter().sum::<f64>() / per_step.len() as f64;
            // Stack over every run of this law and scalar (random, sequence and fault blocks).
            let runs = dev.runs.iter().filter(|((_, l, s), _)| *l == law && s == scalar);
            let stack = runs.clone().map(|(_, r)| r.stack).max().unwrap();
            let build = runs.clone().map(|(_, r)| r.build_stack).max().unwrap();
            let bytes = runs.map(|(_, r)| r.law_bytes).max().unwrap();
            println!("{name} {scalar} {mean:.0} instructions/step");
            table.push((name, scalar, mean, stack, build, bytes));
        }
    }
    println!("\nStack (painted): control call / building the law, and the law's own size [bytes]:");
    for (name, scalar, _, stack, build, bytes) in &table {
        println!("{name} {scalar} stack {stack} B, build {build} B, law object {bytes} B");
    }
    // What a law needs: its control call's stack, the one-time stack of building it, and its object
    // together with a control call — each within the limit.
    for (name, scalar, _, stack, build, bytes) in &table {
        assert!(
            *stack <= STACK_LIMIT,
            "{name} {scalar}: a control call needs {stack} B of stack, over {STACK_LIMIT} B"
        );
        assert!(
            *build <= STACK_LIMIT,
            "{name} {scalar}: building the law needs {build} B of stack, over {STACK_LIMIT} B"
        );
        assert!(
            stack + bytes <= STACK_LIMIT,
            "{name} {scalar}: the law ({bytes} B) and a control call ({stack} B) need over {STACK_LIMIT} B"
        );
    }
    assert!(worst.rel <= F32_TOLERANCE, "f32 torque off the host f64 by {:.3e}: {}", worst.rel, worst.at);
}
