//! The MCAP writer: one logger per run, fed the simulation's samples.
//!
//! Chunks are closed by simulated time ([`McapLogger::with_chunk_seconds`], 1 s by default) and
//! every closed chunk is flushed to the file, so a crash or a kill loses at most the open chunk:
//! [`read_log`](super::read_log) and [`recover`](super::recover) read everything before it.
use std::collections::BTreeMap;
use std::io::{Seek, Write};

use rafsmc_core::sim::Sample;
use rafsmc_core::{ArmParams, Metrics, Outcome, Scenario};
use serde_json::Value;

use super::encode::{self, Interruption};
use super::{log_time, schemas, topics};
use crate::{scenario_io, Error};

/// Default simulated time per chunk `[s]`.
pub const DEFAULT_CHUNK_SECONDS: f64 = 1.0;

fn mcap_err(path: &str) -> impl Fn(mcap::McapError) -> Error + '_ {
    move |e| Error::Log { path: path.to_string(), message: e.to_string() }
}

/// The logs' write options: zstd level 1 chunks (about twice as fast as the default 3 on these
/// JSON records, ~10 % larger), compressed on the calling thread.
pub(crate) fn write_options() -> mcap::WriteOptions {
    mcap::WriteOptions::new()
        .compression(Some(mcap::Compression::Zstd))
        .compression_threads(0)
        .compression_level(1)
        // Chunks are closed by simulated time; the size bound only guards very slow logging rates.
        .chunk_size(Some(16 << 20))
        .profile("")
        .library(concat!("rafsmc ", env!("CARGO_PKG_VERSION")))
}

/// Channel ids of the logged topics.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Channels {
    pub state: u16,
    pub tf: u16,
    pub geometry: u16,
    pub events: u16,
    pub metrics: u16,
}

/// Writes one run to MCAP: create it, feed it every logged [`Sample`], then [`finish`](Self::finish).
pub struct McapLogger<W: Write + Seek> {
    writer: mcap::Writer<W>,
    path: String,
    arm: ArmParams,
    ch: Channels,
    seq: u32,
    last_ns: u64,
    chunk_seconds: f64,
    next_flush: f64,
    state_buf: String,
    tf_buf: String,
}

impl<W: Write + Seek> McapLogger<W> {
    /// Starts a log of `scenario` on `w` (`path` names it in errors): schemas, channels, metadata,
    /// and the link geometry at t = 0, flushed at once so that even a log killed in its first
    /// chunk keeps its scenario.
    pub fn new(w: W, path: &str, scenario: &Scenario) -> Result<Self, Error> {
        let e = mcap_err(path);
        let mut writer = write_options().create(w).map_err(&e)?;
        let channel =
            |writer: &mut mcap::Writer<W>, topic: &str, name: &str, schema: Value| -> Result<u16, Error> {
                let data = serde_json::to_vec(&schema).expect("schema serialises");
                let sid = writer.add_schema(name, "jsonschema", &data).map_err(&e)?;
                writer.add_channel(sid, topic, "json", &BTreeMap::new()).map_err(&e)
            };
        let ch = Channels {
            state: channel(&mut writer, topics::STATE, "rafsmc.ArmState", schemas::arm_state())?,
            tf: channel(&mut writer, topics::TF, "foxglove.FrameTransforms", schemas::frame_transforms())?,
            geometry: channel(
                &mut writer,
                topics::GEOMETRY,
                "foxglove.SceneUpdate",
                schemas::scene_update(),
            )?,
            events: channel(&mut writer, topics::EVENTS, "foxglove.Log", schemas::log())?,
            metrics: channel(&mut writer, topics::METRICS, "rafsmc.Metrics", schemas::metrics())?,
        };
        let scenario_json =
            serde_json::to_string(&scenario_io::to_json(scenario)).expect("scenario serialises");
        for (name, key, value) in [
            ("rafsmc.scenario", "json", scenario_json),
            ("rafsmc.version", "version", env!("CARGO_PKG_VERSION").to_string()),
        ] {
            let metadata = mcap::records::Metadata {
                name: name.into(),
                metadata: BTreeMap::from([(key.into(), value)]),
            };
            writer.write_metadata(&metadata).map_err(&e)?;
        }
        let mut logger = McapLogger {
            writer,
            path: path.to_string(),
            arm: scenario.arm,
            ch,
            seq: 0,
            last_ns: log_time(0.0),
            chunk_seconds: DEFAULT_CHUNK_SECONDS,
            next_flush: DEFAULT_CHUNK_SECONDS,
            state_buf: String::with_capacity(1024),
            tf_buf: String::with_capacity(2048),
        };
        let geometry = encode::geometry(&logger.arm, log_time(0.0));
        logger.write_bytes(ch.geometry, log_time(0.0), &geometry)?;
        logger.writer.flush().map_err(mcap_err(&logger.path))?;
        Ok(logger)
    }

    /// Closes a chunk every `seconds` of simulated time `[s]` (> 0; default 1 s): what a crash
    /// may lose at most.
    pub fn with_chunk_seconds(mut self, seconds: f64) -> Result<Self, Error> {
        check_chunk_seconds(seconds)?;
        self.chunk_seconds = seconds;
        self.next_flush = seconds;
        Ok(self)
    }

    /// Writes one message on channel `channel_id` at `ns` (never before the last one).
    pub(crate) fn write_bytes(&mut self, channel_id: u16, ns: u64, data: &[u8]) -> Result<(), Error> {
        let header =
            mcap::records::MessageHeader { channel_id, sequence: self.seq, log_time: ns, publish_time: ns };
        self.seq = self.seq.wrapping_add(1);
        self.last_ns = self.last_ns.max(ns);
        self.writer.write_to_known_channel(&header, data).map_err(mcap_err(&self.path))
    }

    /// Writes one sample's encoded `/arm/state` and `/tf` at simulated time `t` `[s]`, closing the
    /// chunk when `t` has reached the next chunk boundary.
    pub(crate) fn write_sample(&mut self, t: f64, state: &[u8], tf: &[u8]) -> Result<(), Error> {
        let ns = log_time(t);
        self.write_bytes(self.ch.state, ns, state)?;
        self.write_bytes(self.ch.tf, ns, tf)?;
        if t >= self.next_flush {
            // Boundaries on a fixed grid (k · chunk_seconds), whatever the logging rate.
            self.next_flush = ((t / self.chunk_seconds).floor() + 1.0) * self.chunk_seconds;
            self.writer.flush().map_err(mcap_err(&self.path))?;
        }
        Ok(())
    }

    /// Logs one sample on `/arm/state` and `/tf` (same `log_time`). The JSON is written into
    /// reused buffers: no per-sample allocation.
    pub fn log_sample(&mut self, s: &Sample) -> Result<(), Error> {
        let ns = log_time(s.t);
        let (mut state, mut tf) = (std::mem::take(&mut self.state_buf), std::mem::take(&mut self.tf_buf));
        encode::state_into(&mut state, s, ns);
        encode::transforms_into(&mut tf, &self.arm, &s.state.q.into(), &s.reference.q.into(), ns);
        let r = self.write_sample(s.t, state.as_bytes(), tf.as_bytes());
        (self.state_buf, self.tf_buf) = (state, tf);
        r
    }

    /// `log_time` of an event at `t` `[s]`: never before the last message.
    pub(crate) fn event_time(&self, t: f64) -> u64 {
        event_ns(t, self.last_ns)
    }

    /// Logs an event on `/events` at simulated time `t` `[s]`; `level` 2 = info, 3 = warning.
    pub fn event(&mut self, t: f64, level: u8, message: &str) -> Result<(), Error> {
        let ns = self.event_time(t);
        self.write_bytes(self.ch.events, ns, &encode::event(ns, level, message))
    }

    /// Writes the end-of-run event and `/arm/metrics`, then finishes the file.
    pub fn finish(self, t_end: f64, metrics: &Metrics, outcome: &Outcome) -> Result<W, Error> {
        self.finish_run(t_end, metrics, outcome, None)
    }

    /// [`finish`](Self::finish) for a run that ended normally (`interrupted` = `None`) or was
    /// stopped early: then the last event says so (a warning) and `/arm/metrics` carries it.
    pub fn finish_run(
        mut self,
        t_end: f64,
        metrics: &Metrics,
        outcome: &Outcome,
        interrupted: Option<&Interruption>,
    ) -> Result<W, Error> {
        let (t, level, text) = end_message(t_end, outcome, interrupted);
        self.event(t, level, &text)?;
        let ns = self.event_time(t_end);
        let data = encode::metrics(metrics, outcome, interrupted);
        self.write_bytes(self.ch.metrics, ns, &data)?;
        self.writer.finish().map_err(mcap_err(&self.path))?;
        let mut w = self.writer.into_inner();
        w.flush().map_err(|source| Error::Io { path: self.path.clone(), source })?;
        Ok(w)
    }
}

/// `log_time` of an event (or the metrics) at `t` `[s]` after messages up to `last_ns`: events
/// never go back in time, in the file as on the live view.
pub(crate) fn event_ns(t: f64, last_ns: u64) -> u64 {
    log_time(t).max(last_ns)
}

/// The chunk length must be a finite time > 0 `[s]`.
pub(crate) fn check_chunk_seconds(seconds: f64) -> Result<(), Error> {
    if seconds.is_finite() && seconds > 0.0 {
        Ok(())
    } else {
        Err(rafsmc_core::Error::invalid("log.chunk_seconds", seconds, "a finite time > 0 [s]").into())
    }
}

/// Time, level and text of the end-of-run event.
pub(crate) fn end_message(
    t_end: f64,
    outcome: &Outcome,
    interrupted: Option<&Interruption>,
) -> (f64, u8, String) {
    match (outcome, interrupted) {
        (Outcome::Diverged { t, joint }, _) => {
            (*t, 3, format!("diverged at t = {t} s on joint {}", joint + 1))
        }
        (_, Some(i)) => (i.t, 3, format!("interrupted by {} at t = {} s", i.signal, i.t)),
        _ => (t_end, 2, format!("end of run at t = {t_end} s")),
    }
}
