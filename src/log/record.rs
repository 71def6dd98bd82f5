//! Running a scenario while recording it: to an MCAP file, to the live view, or both.
//!
//! The simulation thread only copies each logged [`Sample`] (≈ 0.4 kB) into a batch; a writer
//! thread encodes the JSON, compresses the chunks and feeds the live server. The bytes written do
//! not depend on that split (one writer, samples in order), and a run records the same log whether
//! it runs alone or beside others. A stop request ([`Interrupt`]) ends the run at the next logged
//! sample with a complete log whose last event says so.
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{sync_channel, Receiver};
use std::time::{Duration, Instant};

use rafsmc_core::sim::{RunResult, Sample, Trajectory};
use rafsmc_core::{Metrics, Outcome, Scenario};

use super::encode::{self, Interruption};
use super::log_time;
use super::writer::{check_chunk_seconds, McapLogger, DEFAULT_CHUNK_SECONDS};
#[cfg(feature = "live")]
use super::writer::{end_message, event_ns};
use crate::{Error, Interrupt};

/// How to record a run: where to, how often to cut chunks, whether to keep the trajectory in
/// memory, what may stop it, and how fast to run it.
#[derive(Debug, Clone)]
pub struct RecordOptions {
    /// The MCAP file to write, if any.
    pub log: Option<PathBuf>,
    /// Simulated time per MCAP chunk `[s]` (default 1 s): a crash loses at most the open chunk.
    pub chunk_seconds: f64,
    /// Keep every logged sample in the returned [`RunResult`] (default true; off for long runs
    /// that only need the file).
    pub keep_trajectory: bool,
    /// Stops the run cleanly when raised (by a signal handler or another thread).
    pub interrupt: Option<Interrupt>,
    /// Pace the run: simulated seconds per wall-clock second (1.0 = real time, 0.1 = slow motion).
    /// `None` runs as fast as it can; with `live` it defaults to real time.
    pub rate: Option<f64>,
    /// Serve the run live over the Foxglove WebSocket protocol on this `HOST:PORT`
    /// (cargo feature `live`; without it, asking for it is an error).
    pub live: Option<String>,
}

impl Default for RecordOptions {
    fn default() -> Self {
        RecordOptions {
            log: None,
            chunk_seconds: DEFAULT_CHUNK_SECONDS,
            keep_trajectory: true,
            interrupt: None,
            rate: None,
            live: None,
        }
    }
}

/// A recorded run: its result, and how it was stopped if it was.
#[derive(Debug, Clone, PartialEq)]
pub struct Recorded {
    /// Trajectory (empty unless kept), metrics so far, outcome (`Running` when interrupted).
    pub result: RunResult,
    /// Set when an [`Interrupt`] stopped the run.
    pub interrupted: Option<Interruption>,
}

/// Runs `scenario` to the end while logging it to the MCAP file `path` (chunks every 1 s of
/// simulated time; the trajectory is returned as well).
pub fn run_logged(scenario: &Scenario, path: &Path) -> Result<RunResult, Error> {
    let opts = RecordOptions { log: Some(path.to_path_buf()), ..RecordOptions::default() };
    Ok(run_recorded(scenario, &opts)?.result)
}

/// What the simulation thread hands the writer thread.
enum Item {
    Samples(Vec<Sample>),
    Event { t: f64, level: u8, text: String },
    End { t_end: f64, metrics: Metrics, outcome: Outcome, interrupted: Option<Interruption> },
}

/// Samples per batch: large enough that the channel costs nothing per sample, small enough that
/// the live view lags by at most this many logging periods when paced.
const BATCH: usize = 32;

/// Batches in flight between the two threads.
const IN_FLIGHT: usize = 8;

/// Where the writer thread sends what it encodes.
struct Sinks {
    mcap: Option<McapLogger<BufWriter<File>>>,
    #[cfg(feature = "live")]
    live: Option<super::live::LiveServer>,
}

/// Checks the options before anything runs.
fn validate(opts: &RecordOptions) -> Result<(), Error> {
    check_chunk_seconds(opts.chunk_seconds)?;
    if let Some(r) = opts.rate {
        if !(r.is_finite() && r > 0.0) {
            return Err(rafsmc_core::Error::invalid("rate", r, "a finite rate > 0 (1 = real time)").into());
        }
    }
    #[cfg(not(feature = "live"))]
    if let Some(addr) = &opts.live {
        return Err(Error::Live {
            addr: addr.clone(),
            message: "this build has no live view (cargo feature `live`)".into(),
        });
    }
    Ok(())
}

impl Sinks {
    /// Creates the log file (on the writer thread: creating or truncating a file costs ~0.5 ms
    /// on some file systems, which would otherwise delay the start of the run).
    fn open_file(&mut self, scenario: &Scenario, opts: &RecordOptions) -> Result<(), Error> {
        if let Some(path) = &opts.log {
            let name = path.display().to_string();
            let file = File::create(path).map_err(|source| Error::Io { path: name.clone(), source })?;
            self.mcap = Some(
                McapLogger::new(BufWriter::new(file), &name, scenario)?
                    .with_chunk_seconds(opts.chunk_seconds)?,
            );
        }
        Ok(())
    }

    /// The writer thread's loop: encode, write, serve, until the end of the run.
    #[cfg_attr(not(feature = "live"), allow(unused_variables))]
    fn drain(
        &mut self,
        scenario: &Scenario,
        chunk_seconds: f64,
        rx: Receiver<Item>,
    ) -> Result<Option<BufWriter<File>>, Error> {
        let arm = scenario.arm;
        let (mut state, mut tf) = (String::with_capacity(1024), String::with_capacity(2048));
        #[cfg(feature = "live")]
        let geometry = encode::geometry(&arm, log_time(0.0));
        #[cfg(feature = "live")]
        let mut next_geometry = 0.0;
        // The live view stamps events as the file does (never before the last message).
        #[cfg(feature = "live")]
        let mut last_ns = log_time(0.0);
        while let Ok(item) = rx.recv() {
            match item {
                Item::Samples(batch) => {
                    for s in batch.iter() {
                        let ns = log_time(s.t);
                        encode::state_into(&mut state, s, ns);
                        encode::transforms_into(&mut tf, &arm, &s.state.q.into(), &s.reference.q.into(), ns);
                        #[cfg(feature = "live")]
                        if let Some(live) = &self.live {
                            if s.t >= next_geometry {
                                live.geometry(ns, &geometry);
                                next_geometry = ((s.t / chunk_seconds).floor() + 1.0) * chunk_seconds;
                            }
                            live.sample(ns, state.as_bytes(), tf.as_bytes());
                            last_ns = last_ns.max(ns);
                        }
                        if let Some(m) = &mut self.mcap {
                            m.write_sample(s.t, state.as_bytes(), tf.as_bytes())?;
                        }
                    }
                }
                Item::Event { t, level, text } => {
                    #[cfg(feature = "live")]
                    if let Some(live) = &self.live {
                        let ns = event_ns(t, last_ns);
                        live.event(ns, &encode::event(ns, level, &text));
                        last_ns = ns;
                    }
                    if let Some(m) = &mut self.mcap {
                        m.event(t, level, &text)?;
                    }
                }
                Item::End { t_end, metrics, outcome, interrupted } => {
                    #[cfg(feature = "live")]
                    if let Some(live) = self.live.take() {
                        let (t, level, text) = end_message(t_end, &outcome, interrupted.as_ref());
                        let ns = event_ns(t, last_ns);
                        live.event(ns, &encode::event(ns, level, &text));
                        let data = encode::metrics(&metrics, &outcome, interrupted.as_ref());
                        live.metrics(event_ns(t_end, ns), &data);
                        live.stop();
                    }
                    return match self.mcap.take() {
                        Some(m) => Ok(Some(m.finish_run(t_end, &metrics, &outcome, interrupted.as_ref())?)),
                        None => Ok(None),
                    };
                }
            }
        }
        // The simulation side stopped without an end (it failed): leave the file as a crash would.
        Ok(None)
    }
}

/// Sleeps the simulation thread so that simulated time advances at `rate` × wall-clock time.
struct Pacer {
    start: Instant,
    rate: f64,
}

impl Pacer {
    /// How long to wait before the sample at `t` `[s]`, if the run is ahead of the clock by more
    /// than a millisecond.
    fn wait(&self, t: f64) -> Option<Duration> {
        let due = Duration::from_secs_f64(t / self.rate);
        let now = self.start.elapsed();
        (due > now + Duration::from_millis(1)).then(|| due - now)
    }
}

/// Runs `scenario` while recording it as `opts` asks; see [`RecordOptions`].
///
/// When it returns, the log file is complete and flushed to the operating system; the writer
/// thread closes its descriptor just after (closing, like truncating, can take a fraction of a
/// millisecond that the caller need not wait for).
pub fn run_recorded(scenario: &Scenario, opts: &RecordOptions) -> Result<Recorded, Error> {
    validate(opts)?;
    let mut sim = scenario.build()?;
    // The live server binds before the run starts, so a busy port is an error, not a late surprise.
    let mut sinks = Sinks {
        mcap: None,
        #[cfg(feature = "live")]
        live: match &opts.live {
            Some(addr) => Some(super::live::LiveServer::start(addr)?),
            None => None,
        },
    };
    let rate = opts.rate.or(opts.live.as_ref().map(|_| 1.0));
    let every = scenario.sim.log_every as usize;
    let mut trajectory = if opts.keep_trajectory {
        Trajectory::with_capacity(sim.n_steps().div_ceil(every) + 1)
    } else {
        Trajectory::default()
    };
    let onset = scenario.uncertainty.onset.time;
    let uncertain = scenario.uncertainty.disturbance.enabled || scenario.uncertainty.link3_change.enabled;
    let (tx, rx) = sync_channel::<Item>(IN_FLIGHT);
    let (done_tx, done_rx) = sync_channel::<Result<(), Error>>(1);
    let (own_scenario, own_opts) = (scenario.clone(), opts.clone());
    std::thread::Builder::new()
        .name("rafsmc-log".into())
        .spawn(move || {
            let written = sinks
                .open_file(&own_scenario, &own_opts)
                .and_then(|_| sinks.drain(&own_scenario, own_opts.chunk_seconds, rx));
            let (result, file) = match written {
                Ok(file) => (Ok(()), file),
                Err(e) => (Err(e), None),
            };
            let _ = done_tx.send(result);
            drop(file);
        })
        .map_err(|source| Error::Io { path: "log writer thread".into(), source })?;

    let pacer = rate.map(|rate| Pacer { start: Instant::now(), rate });
    let mut onset_logged = !uncertain;
    let mut batch: Vec<Sample> = Vec::with_capacity(BATCH);
    let mut interrupted = None;
    let mut sent = true;
    let flush = |batch: &mut Vec<Sample>| {
        batch.is_empty()
            || tx.send(Item::Samples(std::mem::replace(batch, Vec::with_capacity(BATCH)))).is_ok()
    };
    while let Ok(s) = sim.step() {
        if !s.k.is_multiple_of(every) {
            continue;
        }
        if !onset_logged && s.t >= onset - 0.5 * scenario.sim.dt {
            onset_logged = true;
            let text = format!("uncertainty onset at t = {onset} s");
            sent = flush(&mut batch) && tx.send(Item::Event { t: s.t, level: 2, text }).is_ok();
        }
        if let Some(p) = &pacer {
            if let Some(d) = p.wait(s.t) {
                sent = sent && flush(&mut batch);
                std::thread::sleep(d);
            }
        }
        if opts.keep_trajectory {
            trajectory.push(&s);
        }
        batch.push(s);
        if batch.len() == BATCH {
            sent = sent && flush(&mut batch);
        }
        if let Some(stop) = &opts.interrupt {
            if let Some(name) = stop.signal_name() {
                interrupted = Some(Interruption { signal: name.to_string(), t: s.t });
                break;
            }
        }
        if !sent {
            break;
        }
    }
    if interrupted.is_none() && sent {
        if let Some(s) = sim.final_sample() {
            if opts.keep_trajectory {
                trajectory.push(&s);
            }
            batch.push(s);
        }
    }
    let metrics = sim.metrics();
    let outcome = sim.outcome();
    let t_end = match (&interrupted, outcome) {
        (Some(i), _) => i.t,
        (None, Outcome::Diverged { t, .. }) => t,
        _ => sim.time(),
    };
    let sent = sent
        && flush(&mut batch)
        && tx.send(Item::End { t_end, metrics, outcome, interrupted: interrupted.clone() }).is_ok();
    drop(tx);
    // The writer's own error (a full disk, a path that cannot be created) comes first.
    let written = done_rx.recv().map_err(|_| Error::Log {
        path: opts.log.as_ref().map_or_else(|| "live view".into(), |p| p.display().to_string()),
        message: "the log writer thread stopped without an answer".into(),
    })?;
    written?;
    if !sent {
        return Err(Error::Log { path: "log writer".into(), message: "the writer stopped early".into() });
    }
    Ok(Recorded { result: RunResult { trajectory, metrics, outcome }, interrupted })
}
