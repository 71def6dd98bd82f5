//! Batches of closed loops on the lane-batched loop ([`rafsmc_core::sim::lanes`]): whole runs
//! ([`run_batch`], for `rollouts` and the studies) or one control period at a time with a torque
//! chosen per lane ([`step_group`], for the vector environment), with the lane
//! width and instruction set picked at run time: 4 lanes on AVX2 (the default where present),
//! 8 on AVX-512 (on request, `RAFSMC_ISA=avx512`), 4 on the baseline x86-64 (SSE2) or any other
//! target. Each choice gives the same bits (the lanes do the
//! scalar IEEE operations; no FMA contraction is ever enabled), so results do not depend on the
//! machine's vector unit, the batch, its order, or the thread count.
//!
//! ```
//! use rafsmc::batch::{run_batch, Isa};
//! use rafsmc::core::Scenario;
//! let mut s = Scenario::paper("tracking", "rafsmc-k-lambda")?;
//! s.sim.duration = 0.01; // [s]
//! let mut sims = vec![s.build()?; 5];
//! let mut logged = [0usize; 5];
//! let isa = run_batch(&mut sims, |i, _sample| logged[i] += 1);
//! assert_eq!(logged, [11; 5]); // every 1 ms and at t = 0.01 s
//! assert!(sims.iter().all(|sim| sim.metrics() == sims[0].metrics()));
//! assert!(isa.lanes() >= 1);
//! # Ok::<(), rafsmc::core::Error>(())
//! ```
use std::borrow::{Borrow, BorrowMut};

use rafsmc_core::sim::lanes::{law_form, law_kind, run_lanes_until, Drive, LaneGroup};
use rafsmc_core::{Error, Sample, Simulation};

/// The code path a batch ran on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Isa {
    /// 8 lanes, compiled for AVX-512F.
    Avx512,
    /// 4 lanes, compiled for AVX2.
    Avx2,
    /// 4 lanes, compiled for the target's baseline (SSE2 on x86-64).
    Portable,
    /// No lanes: one simulation after another on the scalar loop (`RAFSMC_ISA=scalar`; the
    /// reference the lane paths are measured and tested against).
    Scalar,
}

impl Isa {
    /// The best path this CPU supports (honours `RAFSMC_ISA=scalar|portable|avx2|avx512` to force
    /// a lower one, e.g. for benchmarks; a path the CPU lacks is never taken).
    pub fn detect() -> Isa {
        let best = best_isa();
        // AVX2 by default even where AVX-512 exists. Measured in the shipped wheel on this
        // project's machine (benches/RESULTS.md "Lanes", fourth and fifth rounds): 8 AVX-512
        // lanes ran ≈ 10 % faster than 4 AVX2 lanes on one thread, but level on both cores at
        // once (their fewer, wider groups balance worse over the threads), and batches usually
        // run on every core.
        let default = if best == Isa::Avx512 { Isa::Avx2 } else { best };
        match std::env::var("RAFSMC_ISA").as_deref() {
            Ok("scalar") => Isa::Scalar,
            Ok("portable") => Isa::Portable,
            Ok("avx2") if best != Isa::Portable => Isa::Avx2,
            Ok("avx512") => best,
            _ => default,
        }
    }

    /// Whether this CPU can run the path.
    pub fn available(self) -> bool {
        match self {
            Isa::Avx512 => best_isa() == Isa::Avx512,
            Isa::Avx2 => best_isa() != Isa::Portable,
            Isa::Portable | Isa::Scalar => true,
        }
    }

    /// Lanes per group on this path.
    pub fn lanes(self) -> usize {
        match self {
            Isa::Avx512 => 8,
            Isa::Avx2 | Isa::Portable => 4,
            Isa::Scalar => 1,
        }
    }

    /// `"avx512"`, `"avx2"` or `"portable"`.
    pub fn name(self) -> &'static str {
        match self {
            Isa::Avx512 => "avx512",
            Isa::Avx2 => "avx2",
            Isa::Portable => "portable",
            Isa::Scalar => "scalar",
        }
    }
}

#[cfg(target_arch = "x86_64")]
fn best_isa() -> Isa {
    if std::arch::is_x86_feature_detected!("avx512f") {
        Isa::Avx512
    } else if std::arch::is_x86_feature_detected!("avx2") {
        Isa::Avx2
    } else {
        Isa::Portable
    }
}

#[cfg(not(target_arch = "x86_64"))]
fn best_isa() -> Isa {
    Isa::Portable
}

/// Runs every simulation to its end on the [best lane path](Isa::detect) (a lone simulation on
/// the scalar loop), as [`Simulation::run_observed`] would one by one (see
/// [`run_lanes`](rafsmc_core::sim::lanes::run_lanes) for `observe`); returns the path taken.
pub fn run_batch<S: BorrowMut<Simulation>>(sims: &mut [S], observe: impl FnMut(usize, &Sample)) -> Isa {
    // One simulation fills one lane only: the scalar loop is faster for it.
    let isa = if sims.len() == 1 { Isa::Scalar } else { Isa::detect() };
    run_batch_on(isa, sims, observe);
    isa
}

/// [`run_batch`] on a given path (falls back to [`Isa::Portable`] if the CPU lacks it).
///
/// The lanes take the simulations in [`lane_groups`] order (alike laws and references share lane
/// groups, through references: nothing is moved); `observe` still receives each simulation's
/// own index.
pub fn run_batch_on<S: BorrowMut<Simulation>>(
    isa: Isa,
    sims: &mut [S],
    mut observe: impl FnMut(usize, &Sample),
) {
    // As `run_lanes`: a run that is already over reports its final sample.
    for (i, sim) in sims.iter_mut().enumerate() {
        let sim = sim.borrow_mut();
        if sim.is_done() {
            if let Some(s) = sim.final_sample() {
                observe(i, &s);
            }
        }
    }
    run_batch_until_on(isa, sims, usize::MAX, observe)
}

/// [`run_batch`] up to a step: every simulation that is not done advances to step index `stop`
/// or to its end, whichever comes first, and waits there for a later call (on any thread); one
/// that ends reports its final sample, one done at entry is skipped
/// ([`run_lanes_until`]). Calls with growing `stop`s, the last `usize::MAX`, observe the samples
/// and leave the bits of one [`run_batch`] call (after a first `run_batch` of no runs over, as
/// for fresh simulations). This is how `rollouts` cuts a batch into spans that threads share.
///
/// ```
/// use rafsmc::batch::{run_batch, run_batch_until};
/// use rafsmc::core::Scenario;
/// let mut s = Scenario::paper("pick-and-place", "fsmc")?;
/// s.sim.duration = 0.01; // [s], 500 steps
/// let mut a = vec![s.build()?; 6];
/// let mut b = a.clone();
/// run_batch(&mut a, |_, _| {});
/// run_batch_until(&mut b, 200, |_, _| {});
/// assert!(b.iter().all(|sim| sim.step_index() == 200 && !sim.is_done()));
/// run_batch_until(&mut b, usize::MAX, |_, _| {});
/// assert!(a.iter().zip(&b).all(|(x, y)| x.state() == y.state() && x.metrics() == y.metrics()));
/// # Ok::<(), rafsmc::core::Error>(())
/// ```
pub fn run_batch_until<S: BorrowMut<Simulation>>(
    sims: &mut [S],
    stop: usize,
    observe: impl FnMut(usize, &Sample),
) -> Isa {
    let isa = if sims.len() == 1 { Isa::Scalar } else { Isa::detect() };
    run_batch_until_on(isa, sims, stop, observe);
    isa
}

/// [`run_batch_until`] on a given path (as [`run_batch_on`]).
pub fn run_batch_until_on<S: BorrowMut<Simulation>>(
    isa: Isa,
    sims: &mut [S],
    stop: usize,
    mut observe: impl FnMut(usize, &Sample),
) {
    if isa == Isa::Scalar {
        for (i, sim) in sims.iter_mut().enumerate() {
            let sim = sim.borrow_mut();
            if sim.is_done() {
                continue;
            }
            // `run_observed`'s loop, paused at `stop`.
            let every = sim.config().log_every as usize;
            while sim.step_index() < stop {
                match sim.step() {
                    Ok(s) if s.k.is_multiple_of(every) => observe(i, &s),
                    Ok(_) => {}
                    Err(_) => break,
                }
            }
            if let Some(s) = sim.final_sample() {
                observe(i, &s);
            }
        }
        return;
    }
    let order = lane_groups(sims, isa.lanes());
    let mut all: Vec<Option<&mut Simulation>> = sims.iter_mut().map(|s| Some(s.borrow_mut())).collect();
    let mut lanes: Vec<&mut Simulation> = order.iter().filter_map(|&i| all[i].take()).collect();
    run_lanes_on(isa, &mut lanes, stop, |p, s| observe(order[p], s));
}

fn run_lanes_on(isa: Isa, sims: &mut [&mut Simulation], stop: usize, observe: impl FnMut(usize, &Sample)) {
    #[cfg(target_arch = "x86_64")]
    match isa {
        Isa::Avx512 if isa.available() => return x86::avx512(sims, stop, observe),
        Isa::Avx2 if isa.available() => return x86::avx2(sims, stop, observe),
        _ => {}
    }
    run_lanes_until::<4>(sims, stop, observe)
}

/// The order in which a batch's simulations fill the lanes: by [`law_form`] (lane groups of one
/// law take the same branches), then with equal references next to each other (a group whose
/// lanes share a reference samples it once), then by index. Only speed depends on it: every
/// order gives the same bits. References are matched against the last 16 distinct ones met, so
/// the cost stays linear in the batch.
///
/// ```
/// use rafsmc::batch::lane_order;
/// use rafsmc::core::Scenario;
/// let mut sims = Vec::new();
/// for (exp, id) in [("tracking", "ctc"), ("pick-and-place", "smc"), ("tracking", "smc"), ("tracking", "ctc")] {
///     sims.push(Scenario::paper(exp, id)?.build()?);
/// }
/// assert_eq!(lane_order(&sims), [2, 1, 0, 3]); // smc (tracking first), then ctc
/// # Ok::<(), rafsmc::core::Error>(())
/// ```
pub fn lane_order<S: Borrow<Simulation>>(sims: &[S]) -> Vec<usize> {
    lane_keys(sims).into_iter().map(|(_, _, i)| i).collect()
}

/// `(law_form, reference class, index)` of each simulation, sorted (see [`lane_order`]).
fn lane_keys<S: Borrow<Simulation>>(sims: &[S]) -> Vec<(u8, usize, usize)> {
    const SEEN: usize = 16;
    let mut seen: Vec<usize> = Vec::with_capacity(SEEN);
    let mut keys = Vec::with_capacity(sims.len());
    for (i, sim) in sims.iter().enumerate() {
        let sim = sim.borrow();
        let class = match seen.iter().position(|&j| sims[j].borrow().reference() == sim.reference()) {
            Some(at) => seen[at],
            None => {
                if seen.len() == SEEN {
                    seen.remove(0);
                }
                seen.push(i);
                i
            }
        };
        keys.push((law_form(sim), class, i));
    }
    keys.sort_unstable();
    keys
}

/// [`lane_order`] arranged for groups of `lanes`: each class's (law form and reference) whole
/// groups first, so that they fill lane groups of their own (which may then run resident, see
/// [`run_lanes`](rafsmc_core::sim::lanes::run_lanes)); then the rest of each class, by kind of
/// law (the RASMC forms together), then reference and form, so that what is left shares groups
/// of few kinds of law (a resident group computes each law present for all its lanes). Only speed
/// depends on it.
///
/// ```
/// use rafsmc::batch::lane_groups;
/// use rafsmc::core::Scenario;
/// let mut sims = Vec::new();
/// for id in ["ctc", "ctc", "ctc", "smc", "smc", "rafsmc-k", "rafsmc-lambda", "ctc", "ctc", "rafsmc-k"] {
///     sims.push(Scenario::paper("tracking", id)?.build()?);
/// }
/// // Four `ctc` make a group; the rest follows by kind of law: smc, ctc, the RASMC forms.
/// assert_eq!(lane_groups(&sims, 4), [0, 1, 2, 7, 3, 4, 8, 6, 5, 9]);
/// # Ok::<(), rafsmc::core::Error>(())
/// ```
pub fn lane_groups<S: Borrow<Simulation>>(sims: &[S], lanes: usize) -> Vec<usize> {
    let keys = lane_keys(sims);
    if lanes <= 1 {
        return keys.into_iter().map(|(_, _, i)| i).collect();
    }
    let (mut out, mut rest) = (Vec::with_capacity(keys.len()), Vec::new());
    for class in keys.chunk_by(|a, b| (a.0, a.1) == (b.0, b.1)) {
        let whole = class.len() / lanes * lanes;
        out.extend(class[..whole].iter().map(|k| k.2));
        rest.extend(
            class[whole..]
                .iter()
                .map(|&(form, reference, i)| (law_kind(sims[i].borrow()), reference, form, i)),
        );
    }
    rest.sort_unstable();
    out.extend(rest.into_iter().map(|(.., i)| i));
    out
}

/// One control period of a [`LaneGroup`] ([`LaneGroup::step`]) on `isa`: compiled for AVX2 where
/// the CPU has it (also for [`Isa::Avx512`]: the group's width is the caller's choice, 4 being
/// the one measured best), the baseline build otherwise, or lane by lane on the scalar calls the
/// drives name for [`Isa::Scalar`]. The same bits on every path. `sims` is the slice the group
/// was loaded with. This is how the vector environment steps its lanes.
///
/// # Errors
/// As [`LaneGroup::step`]: a non-finite torque or residual, before any lane moves.
#[inline]
pub fn step_group_on<const L: usize, S: BorrowMut<Simulation>>(
    isa: Isa,
    group: &mut LaneGroup<L>,
    sims: &mut [S],
    drive: &[Drive; L],
    mut observe: impl FnMut(usize, &Sample),
) -> Result<(), Error> {
    match isa {
        Isa::Scalar => {
            drive.iter().try_for_each(Drive::check)?;
            for (l, d) in drive.iter().enumerate() {
                let Some(sim) = sims.get_mut(l).map(BorrowMut::borrow_mut) else { continue };
                if sim.is_done() {
                    continue;
                }
                let sample = match d {
                    Drive::Idle => continue,
                    Drive::Controller => sim.step()?,
                    Drive::Torque(u) => sim.step_with_torque(u)?,
                    Drive::Residual(u) => sim.step_with_residual(u)?,
                };
                observe(l, &sample);
            }
            Ok(())
        }
        #[cfg(target_arch = "x86_64")]
        Isa::Avx2 | Isa::Avx512 if Isa::Avx2.available() => x86::avx2_group(group, sims, drive, observe),
        _ => group.step(sims, drive, observe),
    }
}

/// [`step_group_on`] on the path [`Isa::detect`] picks (detected once per process).
#[inline]
pub fn step_group<const L: usize, S: BorrowMut<Simulation>>(
    group: &mut LaneGroup<L>,
    sims: &mut [S],
    drive: &[Drive; L],
    observe: impl FnMut(usize, &Sample),
) -> Result<(), Error> {
    step_group_on(detected(), group, sims, drive, observe)
}

/// [`Isa::detect`], once per process (it reads `RAFSMC_ISA`).
fn detected() -> Isa {
    static ISA: std::sync::OnceLock<Isa> = std::sync::OnceLock::new();
    *ISA.get_or_init(Isa::detect)
}

/// Runs `f` inside a frame compiled for AVX2 when [`step_group`] takes an AVX2 path here (the
/// path [`Isa::detect`] picks, once per process: `RAFSMC_ISA=portable` turns both off), plainly
/// otherwise, and returns its result. Code that `f` inlines — a caller's own loop around
/// [`step_group`], with its per-lane bookkeeping — is then compiled for AVX2 too; `f` computes the
/// same bits either way (Rust contracts no `a * b + c` into an FMA, and AVX2 has none). The vector
/// environment wraps each chunk's step in it.
///
/// ```
/// let sum = rafsmc::batch::on_best_isa(|| (1..=4).map(f64::from).sum::<f64>());
/// assert_eq!(sum, 10.0);
/// ```
#[inline]
pub fn on_best_isa<R>(f: impl FnOnce() -> R) -> R {
    #[cfg(target_arch = "x86_64")]
    if matches!(detected(), Isa::Avx2 | Isa::Avx512) && Isa::Avx2.available() {
        return x86::avx2_frame(f);
    }
    f()
}

#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
mod x86 {
    //! The lane loop compiled for wider vector units. `run_lanes` is `#[inline]`-generic, so it is
    //! instantiated inside these functions and compiled with their target features.
    use super::*;

    #[target_feature(enable = "avx2")]
    fn avx2_body(sims: &mut [&mut Simulation], stop: usize, observe: impl FnMut(usize, &Sample)) {
        run_lanes_until::<4>(sims, stop, observe)
    }

    #[target_feature(enable = "avx512f")]
    fn avx512_body(sims: &mut [&mut Simulation], stop: usize, observe: impl FnMut(usize, &Sample)) {
        run_lanes_until::<8>(sims, stop, observe)
    }

    pub(super) fn avx2(sims: &mut [&mut Simulation], stop: usize, observe: impl FnMut(usize, &Sample)) {
        debug_assert!(std::arch::is_x86_feature_detected!("avx2"));
        // SAFETY: the only caller, `run_batch_on`, takes this path only after
        // `is_x86_feature_detected!("avx2")` (via `best_isa`) returned true on this CPU, which is
        // the one precondition of calling a `#[target_feature(enable = "avx2")]` function.
        unsafe { avx2_body(sims, stop, observe) }
    }

    #[target_feature(enable = "avx2")]
    fn avx2_group_body<const L: usize, S: BorrowMut<Simulation>>(
        group: &mut LaneGroup<L>,
        sims: &mut [S],
        drive: &[Drive; L],
        observe: impl FnMut(usize, &Sample),
    ) -> Result<(), Error> {
        group.step(sims, drive, observe)
    }

    pub(super) fn avx2_group<const L: usize, S: BorrowMut<Simulation>>(
        group: &mut LaneGroup<L>,
        sims: &mut [S],
        drive: &[Drive; L],
        observe: impl FnMut(usize, &Sample),
    ) -> Result<(), Error> {
        debug_assert!(std::arch::is_x86_feature_detected!("avx2"));
        // SAFETY: the only caller, `step_group_on`, takes this path only after
        // `Isa::Avx2.available()` (`is_x86_feature_detected!("avx2")`) returned true.
        unsafe { avx2_group_body(group, sims, drive, observe) }
    }

    #[target_feature(enable = "avx2")]
    fn avx2_frame_body<R>(f: impl FnOnce() -> R) -> R {
        f()
    }

    pub(super) fn avx2_frame<R>(f: impl FnOnce() -> R) -> R {
        debug_assert!(std::arch::is_x86_feature_detected!("avx2"));
        // SAFETY: the only caller, `on_best_isa`, takes this path only after
        // `Isa::Avx2.available()` returned true, as `step_group_on` does before `avx2_group`.
        unsafe { avx2_frame_body(f) }
    }

    pub(super) fn avx512(sims: &mut [&mut Simulation], stop: usize, observe: impl FnMut(usize, &Sample)) {
        debug_assert!(std::arch::is_x86_feature_detected!("avx512f"));
        // SAFETY: as for `avx2`, with `is_x86_feature_detected!("avx512f")`.
        unsafe { avx512_body(sims, stop, observe) }
    }
}
