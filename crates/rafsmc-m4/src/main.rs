//! rafsmc's controllers as Cortex-M4F firmware (QEMU `mps2-an386`): runs the host's test vectors
//! through [`FirmwareLaw`] for every law in `f64` and `f32`, and prints over semihosting the bits of
//! every torque, the SysTick ticks of every run (with `-icount shift=0` one tick is a fixed number
//! of instructions, calibrated here) and the stack each run needed. `tests/embedded.rs` writes the
//! vectors, runs this under QEMU and compares with the host.
//!
//! Last, an interrupt-driven control loop: the SysTick exception, every 20 µs of virtual time (the
//! paper's 50 kHz), reads the next measurement of one closed-loop sequence, runs the f32
//! `rafsmc-k-lambda` law held in a critical-section `static`, and writes the torque out, while the
//! main loop sleeps in `wfi` — the pattern of [`FirmwareLaw`]'s module docs, run for real.
//!
//! Output lines (space-separated):
//! `K ticks instructions` (calibration), `B block law scalar n ticks null_ticks stack build_stack
//! law_bytes` per run, `R block law scalar i fault u0 u1 u2` per step (bits in hex), `I block
//! periods` and `J i u0 u1 u2` for the interrupt-driven loop, `END`.
#![no_std]
#![no_main]

use core::cell::RefCell;
use core::fmt::Write as _;
use core::hint::black_box;
use core::sync::atomic::{AtomicBool, AtomicU32, Ordering};

use cortex_m::interrupt::Mutex;
use cortex_m::peripheral::syst::SystClkSource;
use cortex_m::peripheral::SYST;
use cortex_m_rt::{entry, exception};
use cortex_m_semihosting::{debug, hio};
use nalgebra::Vector3;
use panic_semihosting as _;
use rafsmc_core::control::firmware::{Fault, FirmwareLaw};
use rafsmc_core::{ArmParams, ControllerConfig, Experiment, Real, RefSample, State};

/// The host's vectors (see `tests/embedded.rs` for the layout).
static VECTORS: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/vectors.bin"));
/// Longest block the buffers hold.
const MAX_STEPS: usize = 1000;
/// Law ids, in `ControllerConfig::IDS` order (the vectors name a law by its index here).
const LAWS: [&str; 7] = ["smc", "fsmc", "rasmc", "rafsmc-k", "rafsmc-lambda", "rafsmc-k-lambda", "ctc"];
/// Values per step: measured q, q̇, reference q, q̇, q̈.
const WIDTH: usize = 15;
/// Stack painted below the current stack pointer before a run, and its pattern.
const PAINT_BYTES: usize = 32 * 1024;
const PAINT: u32 = 0x5AA5_C33C;

/// SysTick wrap-arounds (the counter is 24 bits), while SysTick measures time.
static WRAPS: AtomicU32 = AtomicU32::new(0);
/// True once SysTick paces the interrupt-driven control loop instead.
static PACING: AtomicBool = AtomicBool::new(false);
/// SysTick ticks per control period in the interrupt-driven loop: 500 at the 25 MHz SysTick clock
/// is 20 µs (50 kHz), 20 000 instructions of virtual time.
const PERIOD_TICKS: u32 = 500;
/// The law index the interrupt-driven loop runs (`rafsmc-k-lambda`).
const LOOP_LAW: usize = 5;

/// What the control interrupt owns: the law, its measurements (here, one recorded closed-loop
/// sequence standing in for the encoders) and where its torques go (standing in for the drives).
struct ControlLoop {
    law: FirmwareLaw<f32>,
    measured: &'static [[f32; WIDTH]; MAX_STEPS],
    drives: &'static mut [[f32; 3]; MAX_STEPS],
    n: usize,
    k: usize,
}

static CONTROL: Mutex<RefCell<Option<ControlLoop>>> = Mutex::new(RefCell::new(None));

#[exception]
fn SysTick() {
    if !PACING.load(Ordering::Relaxed) {
        WRAPS.fetch_add(1, Ordering::Relaxed);
        return;
    }
    // One control period: read the measurement, run the law, write the torque.
    cortex_m::interrupt::free(|cs| {
        if let Some(c) = CONTROL.borrow(cs).borrow_mut().as_mut() {
            if c.k < c.n {
                let (measured, reference) = sample(&c.measured[c.k]);
                c.drives[c.k] = c.law.control(&measured, &reference);
                c.k += 1;
            }
        }
    });
}

/// Runs block `b`'s sequence through the f32 law from the SysTick interrupt, one sample per
/// period, and prints the torques.
fn interrupt_loop(out: &mut Out, syst: &mut SYST, b: &Block, index: usize, buf: Buffers<f32>) {
    let mut c = Cursor { at: b.data };
    for row in buf.x[..b.n].iter_mut() {
        for v in row.iter_mut() {
            *v = c.f64() as f32;
        }
    }
    let config = ControllerConfig::paper(b.exp, LAWS[LOOP_LAW]).expect("a known law id");
    let law = build::<f32>(&config, b.period);
    cortex_m::interrupt::free(|cs| {
        CONTROL.borrow(cs).replace(Some(ControlLoop { law, measured: buf.x, drives: buf.u, n: b.n, k: 0 }))
    });
    PACING.store(true, Ordering::Relaxed);
    syst.set_reload(PERIOD_TICKS - 1);
    syst.clear_current();
    let done =
        || cortex_m::interrupt::free(|cs| CONTROL.borrow(cs).borrow().as_ref().is_some_and(|c| c.k >= c.n));
    while !done() {
        cortex_m::asm::wfi();
    }
    syst.disable_interrupt();
    let c = cortex_m::interrupt::free(|cs| CONTROL.borrow(cs).take()).expect("the loop is there");
    out.line(format_args!("I {index} {}", c.k));
    for (k, u) in c.drives[..c.n].iter().enumerate() {
        let [u0, u1, u2] = u.map(f32::to_bits);
        out.line(format_args!("J {k} {u0:08x} {u1:08x} {u2:08x}"));
    }
}

/// Ticks since the counter started (monotone across wraps).
fn ticks() -> u64 {
    loop {
        let w0 = WRAPS.load(Ordering::Relaxed);
        let cur = SYST::get_current();
        let w1 = WRAPS.load(Ordering::Relaxed);
        if w0 == w1 {
            return (w0 as u64) * (1 << 24) + (0x00FF_FFFF - cur) as u64;
        }
    }
}

/// Ticks of a loop of `2 n` instructions (`subs`, `bne`), to turn ticks into instructions.
fn calibrate() -> (u64, u64) {
    let n: u32 = 2_000_000;
    let t0 = ticks();
    // SAFETY: a register-only countdown loop; it touches no memory and no stack.
    unsafe {
        core::arch::asm!("2:", "subs {0}, {0}, #1", "bne 2b", inout(reg) n => _, options(nomem, nostack));
    }
    (ticks() - t0, 2 * n as u64)
}

/// Fills the stack below the caller's frame with [`PAINT`]; returns the painted range's low end.
#[inline(never)]
fn paint() -> usize {
    let sp = cortex_m::register::msp::read() as usize;
    let lo = sp - PAINT_BYTES;
    let mut a = lo;
    while a < sp - 256 {
        // SAFETY: [lo, sp − 256) lies in RAM below the live stack (4 MiB of RAM, the stack at its
        // top, data at its bottom), so no live value is there.
        unsafe { (a as *mut u32).write_volatile(PAINT) };
        a += 4;
    }
    lo
}

/// Bytes of stack used below `top` since [`paint`] (the lowest word no longer painted).
fn used_below(lo: usize, top: usize) -> usize {
    let mut a = lo;
    // SAFETY: reads of the range `paint` wrote.
    while a < top && unsafe { (a as *const u32).read_volatile() } == PAINT {
        a += 4;
    }
    top.saturating_sub(a)
}

/// Little-endian reader over the vectors.
struct Cursor {
    at: usize,
}

impl Cursor {
    fn bytes<const N: usize>(&mut self) -> [u8; N] {
        let mut b = [0; N];
        b.copy_from_slice(&VECTORS[self.at..self.at + N]);
        self.at += N;
        b
    }
    fn u8(&mut self) -> u8 {
        self.bytes::<1>()[0]
    }
    fn u32(&mut self) -> u32 {
        u32::from_le_bytes(self.bytes())
    }
    fn f64(&mut self) -> f64 {
        f64::from_le_bytes(self.bytes())
    }
}

/// One block of steps: the experiment whose gains the laws take, the law (255: every law), whether
/// the law is reset before every step (independent steps) or carries its state (a sequence).
struct Block {
    exp: Experiment,
    law: u8,
    reset_each: bool,
    n: usize,
    period: f64,
    data: usize,
}

fn read_block(c: &mut Cursor) -> Block {
    let exp = if c.u8() == 0 { Experiment::Tracking } else { Experiment::PickAndPlace };
    let law = c.u8();
    let reset_each = c.u8() == 0;
    let _pad = c.u8();
    let n = c.u32() as usize;
    let period = c.f64();
    let data = c.at;
    c.at += n * WIDTH * 8;
    assert!(n <= MAX_STEPS, "block longer than MAX_STEPS");
    Block { exp, law, reset_each, n, period, data }
}

#[inline(always)]
fn sample<T: Real>(v: &[T; WIDTH]) -> (State<3, T>, RefSample<3, T>) {
    let x = State { q: Vector3::new(v[0], v[1], v[2]), qd: Vector3::new(v[3], v[4], v[5]) };
    let r = RefSample {
        q: Vector3::new(v[6], v[7], v[8]),
        qd: Vector3::new(v[9], v[10], v[11]),
        qdd: Vector3::new(v[12], v[13], v[14]),
    };
    (x, r)
}

/// The fault of the last call as its telemetry code (0: none).
fn fault_code(f: Option<Fault>) -> u8 {
    f.map_or(0, Fault::code)
}

/// The timed loop: one `control` per step.
#[inline(never)]
fn drive<T: Real>(
    law: &mut FirmwareLaw<T>,
    x: &[[T; WIDTH]],
    u: &mut [[T; 3]],
    f: &mut [u8],
    reset_each: bool,
) {
    for i in 0..x.len() {
        if reset_each {
            law.reset();
        }
        let (s, r) = sample(&x[i]);
        u[i] = law.control(&s, &r);
        f[i] = fault_code(law.fault());
    }
}

/// The same loop without the law (its cost is subtracted from [`drive`]'s).
#[inline(never)]
fn drive_null<T: Real>(x: &[[T; WIDTH]], u: &mut [[T; 3]], f: &mut [u8]) {
    for i in 0..x.len() {
        let (s, r) = black_box(sample(&x[i]));
        u[i] = [s.q[0], s.qd[1], r.qdd[2]];
        f[i] = black_box(0);
    }
}

#[inline(never)]
fn build<T: Real>(config: &ControllerConfig, period: f64) -> FirmwareLaw<T> {
    FirmwareLaw::new(config, &ArmParams::paper(), period).expect("the paper's laws build")
}

/// Buffers of one scalar type.
struct Buffers<T: 'static> {
    x: &'static mut [[T; WIDTH]; MAX_STEPS],
    u: &'static mut [[T; 3]; MAX_STEPS],
    f: &'static mut [u8; MAX_STEPS],
}

struct Out {
    stream: hio::HostStream,
}

impl Out {
    fn line(&mut self, args: core::fmt::Arguments<'_>) {
        let mut s: heapless::String<192> = heapless::String::new();
        // A line longer than the buffer is a bug in this file: fail loudly.
        s.write_fmt(args).expect("output line fits");
        s.push('\n').expect("output line fits");
        self.stream.write_all(s.as_bytes()).expect("semihosting write");
    }
}

fn run<T: Real>(out: &mut Out, b: &Block, index: usize, law: usize, buf: &mut Buffers<T>) {
    let n = b.n;
    let mut c = Cursor { at: b.data };
    for row in buf.x[..n].iter_mut() {
        for v in row.iter_mut() {
            *v = T::c(c.f64());
        }
    }
    let config = ControllerConfig::paper(b.exp, LAWS[law]).expect("a known law id");
    let top = cortex_m::register::msp::read() as usize;
    let lo = paint();
    let mut fw = build::<T>(&config, b.period);
    let build_stack = used_below(lo, top);
    // The loop without the law first, so the law's outputs are what is left in the buffers.
    let t2 = ticks();
    drive_null(&buf.x[..n], &mut buf.u[..n], &mut buf.f[..n]);
    let t3 = ticks();
    let lo = paint();
    let t0 = ticks();
    drive(&mut fw, &buf.x[..n], &mut buf.u[..n], &mut buf.f[..n], b.reset_each);
    let t1 = ticks();
    let stack = used_below(lo, top);
    let law_bytes = core::mem::size_of::<FirmwareLaw<T>>();
    out.line(format_args!(
        "B {index} {law} {} {n} {} {} {stack} {build_stack} {law_bytes}",
        T::NAME,
        t1 - t0,
        t3 - t2
    ));
    for i in 0..n {
        let [u0, u1, u2] = buf.u[i].map(|v| v.to_bits_u64());
        let w = T::BYTES * 2;
        out.line(format_args!("R {index} {law} {} {i} {} {u0:0w$x} {u1:0w$x} {u2:0w$x}", T::NAME, buf.f[i]));
    }
}

#[entry]
fn main() -> ! {
    let mut cp = cortex_m::Peripherals::take().expect("first take");
    cp.SYST.set_clock_source(SystClkSource::Core);
    cp.SYST.set_reload(0x00FF_FFFF);
    cp.SYST.clear_current();
    cp.SYST.enable_interrupt();
    cp.SYST.enable_counter();
    // A cleared counter reloads on its first tick without counting a wrap: wait for that.
    while SYST::get_current() == 0 {}

    let mut out = Out { stream: hio::hstdout().expect("semihosting stdout") };
    let (kt, ki) = calibrate();
    out.line(format_args!("K {kt} {ki}"));

    let mut b64 = Buffers::<f64> {
        x: cortex_m::singleton!(: [[f64; WIDTH]; MAX_STEPS] = [[0.0; WIDTH]; MAX_STEPS]).expect("once"),
        u: cortex_m::singleton!(: [[f64; 3]; MAX_STEPS] = [[0.0; 3]; MAX_STEPS]).expect("once"),
        f: cortex_m::singleton!(: [u8; MAX_STEPS] = [0; MAX_STEPS]).expect("once"),
    };
    let mut b32 = Buffers::<f32> {
        x: cortex_m::singleton!(: [[f32; WIDTH]; MAX_STEPS] = [[0.0; WIDTH]; MAX_STEPS]).expect("once"),
        u: cortex_m::singleton!(: [[f32; 3]; MAX_STEPS] = [[0.0; 3]; MAX_STEPS]).expect("once"),
        f: cortex_m::singleton!(: [u8; MAX_STEPS] = [0; MAX_STEPS]).expect("once"),
    };

    let mut c = Cursor { at: 0 };
    assert!(&c.bytes::<4>() == b"RFMV", "vectors: bad magic");
    assert!(c.u32() == 1, "vectors: unknown version");
    let blocks = c.u32() as usize;
    let mut loop_block = None;
    for index in 0..blocks {
        let b = read_block(&mut c);
        let laws = if b.law == 255 { 0..LAWS.len() } else { b.law as usize..b.law as usize + 1 };
        for law in laws {
            run::<f64>(&mut out, &b, index, law, &mut b64);
            run::<f32>(&mut out, &b, index, law, &mut b32);
        }
        if loop_block.is_none() && b.law as usize == LOOP_LAW && !b.reset_each {
            loop_block = Some((index, b));
        }
    }
    if let Some((index, b)) = loop_block {
        interrupt_loop(&mut out, &mut cp.SYST, &b, index, b32);
    }
    out.line(format_args!("END"));
    debug::exit(debug::EXIT_SUCCESS);
    #[allow(clippy::empty_loop)]
    loop {}
}
