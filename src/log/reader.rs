//! Reading a log written by [`super::McapLogger`] back into a trajectory, metrics and its Scenario,
//! including a log cut short by a crash or a kill: then everything up to the last whole chunk is
//! read and [`LoggedRun::recovery`] says what was lost.
use std::path::Path;

use rafsmc_core::sim::Trajectory;
use rafsmc_core::{Metrics, Outcome, Scenario};
use serde_json::Value;

use super::encode::Interruption;
use super::scan::{scan, Scan};
use super::topics;
use crate::{scenario_io, Error};

/// What was recovered from a truncated or damaged log.
#[derive(Debug, Clone, PartialEq)]
pub struct Recovery {
    /// Simulated time of the first and last recovered `/arm/state` sample `[s]` (NaN if none).
    pub t_first: f64,
    /// See `t_first`.
    pub t_last: f64,
    /// Number of recovered `/arm/state` samples.
    pub samples: usize,
    /// Number of whole chunks read.
    pub chunks: usize,
    /// Why reading stopped (the damaged or missing part).
    pub reason: String,
}

impl std::fmt::Display for Recovery {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "truncated log ({}): recovered {} samples from t = {} s to t = {} s in {} whole chunks",
            self.reason, self.samples, self.t_first, self.t_last, self.chunks
        )
    }
}

/// A run as stored in a log.
#[derive(Debug, Clone)]
pub struct LoggedRun {
    /// The Scenario from the `rafsmc.scenario` metadata.
    pub scenario: Scenario,
    /// The writer's version (`rafsmc.version`).
    pub version: String,
    /// Every `/arm/state` sample, in order.
    pub trajectory: Trajectory,
    /// `log_time` of each `/arm/state` sample `[ns]`.
    pub log_times: Vec<u64>,
    /// `/arm/metrics`, if the run finished.
    pub metrics: Option<Metrics>,
    /// The outcome stored with the metrics.
    pub outcome: Option<Outcome>,
    /// The `/tf` messages (JSON text as stored) with their `log_time`.
    pub transforms: Vec<(u64, Vec<u8>)>,
    /// Set when the run was stopped by a signal (the log itself is complete).
    pub interrupted: Option<Interruption>,
    /// Set when the file was cut short or damaged: what could be read.
    pub recovery: Option<Recovery>,
}

impl LoggedRun {
    /// True when the log holds only the start of its scenario's run (interrupted or truncated):
    /// a replay then checks that prefix.
    pub fn is_partial(&self) -> bool {
        self.interrupted.is_some() || self.recovery.is_some()
    }
}

fn bad(path: &str, message: impl Into<String>) -> Error {
    Error::Log { path: path.to_string(), message: message.into() }
}

fn vec3(v: &Value, field: &str, path: &str) -> Result<[f64; 3], Error> {
    let a = v[field].as_array().ok_or_else(|| bad(path, format!("/arm/state.{field} missing")))?;
    if a.len() != 3 {
        return Err(bad(path, format!("/arm/state.{field} has {} elements", a.len())));
    }
    let mut out = [0.0; 3];
    for (o, x) in out.iter_mut().zip(a) {
        *o = x.as_f64().ok_or_else(|| bad(path, format!("/arm/state.{field} is not numeric")))?;
    }
    Ok(out)
}

/// Reads the first `upto` messages of `found` into `run`; the index and error of the first that
/// does not read.
fn fill(run: &mut LoggedRun, found: &Scan, upto: usize, name: &str) -> Result<(), (usize, Error)> {
    for (i, (header, data)) in found.messages[..upto].iter().enumerate() {
        let topic = found.topic(header.channel_id).unwrap_or("");
        if topic == topics::TF {
            run.transforms.push((header.log_time, data.clone()));
            continue;
        }
        read_message(run, topic, header.log_time, data, name).map_err(|e| (i, e))?;
    }
    Ok(())
}

/// Adds one `/arm/state` or `/arm/metrics` message to `run` (others are ignored).
fn read_message(
    run: &mut LoggedRun,
    topic: &str,
    log_time: u64,
    data: &[u8],
    name: &str,
) -> Result<(), Error> {
    if topic != topics::STATE && topic != topics::METRICS {
        return Ok(());
    }
    let v: Value = serde_json::from_slice(data).map_err(|e| bad(name, format!("{topic}: {e}")))?;
    if topic == topics::STATE {
        let tr = &mut run.trajectory;
        tr.t.push(v["t"].as_f64().ok_or_else(|| bad(name, "/arm/state.t missing"))?);
        tr.q.push(vec3(&v, "q", name)?);
        tr.qd.push(vec3(&v, "qd", name)?);
        tr.q_ref.push(vec3(&v, "q_ref", name)?);
        tr.qd_ref.push(vec3(&v, "qd_ref", name)?);
        tr.e.push(vec3(&v, "e", name)?);
        tr.s.push(vec3(&v, "s", name)?);
        tr.u.push(vec3(&v, "u", name)?);
        tr.k.push(vec3(&v, "k", name)?);
        tr.lam.push(vec3(&v, "lam", name)?);
        tr.d_est.push(vec3(&v, "d_est", name)?);
        run.log_times.push(log_time);
    } else {
        run.outcome = serde_json::from_value(v["outcome"].clone()).ok();
        if let Some(i) = v.get("interrupted") {
            run.interrupted = Some(Interruption {
                signal: i["signal"].as_str().unwrap_or("a signal").to_string(),
                t: i["t"].as_f64().unwrap_or(f64::NAN),
            });
        }
        run.metrics = Some(serde_json::from_value(v).map_err(|e| bad(name, format!("/arm/metrics: {e}")))?);
    }
    Ok(())
}

/// Reads a log file written by this library. A log cut short (killed process, full disk) is read
/// up to its last whole chunk, with [`LoggedRun::recovery`] set; a file that is not MCAP, or
/// whose scenario metadata is lost, is an error.
pub fn read_log(path: &Path) -> Result<LoggedRun, Error> {
    let name = path.display().to_string();
    let bytes = crate::files::read_bounded(path, None)?;
    read_log_bytes(&bytes, &name)
}

/// [`read_log`] of a log held in memory; `name` names it in errors. Every length and size in
/// `bytes` is untrusted: damage is reported with its byte offset (or recovered around, keeping
/// the whole chunks before it), never allocated for; reading costs at most
/// [`MAX_EXPANSION`](super::MAX_EXPANSION) times `bytes.len()` plus one chunk of memory.
///
/// ```
/// let err = rafsmc::log::read_log_bytes(b"not a log", "mail.mcap").unwrap_err();
/// assert!(err.to_string().contains("mail.mcap"));
/// ```
pub fn read_log_bytes(bytes: &[u8], name: &str) -> Result<LoggedRun, Error> {
    let name = name.to_string();
    let found = scan(bytes).map_err(|e| bad(&name, e))?;
    let (mut scenario, mut version, mut recovered_from) = (None, String::new(), None);
    for (m, at) in found.metadata.iter().zip(&found.metadata_at) {
        match m.name.as_str() {
            "rafsmc.scenario" => {
                let json = m
                    .metadata
                    .get("json")
                    .ok_or_else(|| bad(&name, format!("rafsmc.scenario at byte {at} has no `json`")))?;
                let read = scenario_io::from_json(json)
                    .map_err(|e| bad(&name, format!("rafsmc.scenario metadata at byte {at}: {e}")))?;
                scenario = Some(read);
            }
            "rafsmc.version" => version = m.metadata.get("version").cloned().unwrap_or_default(),
            "rafsmc.recovered" if m.metadata.get("complete").map(String::as_str) == Some("false") => {
                recovered_from = Some(format!(
                    "rewritten by `rafsmc recover` from {}: {}",
                    m.metadata.get("source").map_or("a truncated log", String::as_str),
                    m.metadata.get("problem").map_or("", String::as_str)
                ));
            }
            _ => {}
        }
    }
    let scenario = scenario.ok_or_else(|| match &found.problem {
        Some(p) => bad(&name, format!("no rafsmc.scenario metadata before the damage ({p})")),
        None => bad(&name, "no rafsmc.scenario metadata"),
    })?;
    let mut run = LoggedRun {
        scenario,
        version,
        trajectory: Trajectory::default(),
        log_times: Vec::new(),
        metrics: None,
        outcome: None,
        transforms: Vec::new(),
        interrupted: None,
        recovery: None,
    };
    let (mut problem, mut chunks) = (found.problem.clone(), found.chunk_at.len());
    if let Err((i, e)) = fill(&mut run, &found, found.messages.len(), &name) {
        // A message that passed its chunk's CRC but does not read (a damaged writer, or a file
        // made to look whole): the run ends before the record that holds it, as at a cut.
        let at = found.message_at[i];
        let cut = found.message_at.iter().position(|&a| a == at).unwrap_or(i);
        run.trajectory = Trajectory::default();
        run.log_times.clear();
        run.transforms.clear();
        (run.metrics, run.outcome, run.interrupted) = (None, None, None);
        // The messages before it read the first time, so they read again.
        fill(&mut run, &found, cut, &name).map_err(|(_, e)| e)?;
        let why = match e {
            Error::Log { message, .. } => message,
            other => other.to_string(),
        };
        problem = Some(format!("a damaged message in the record at byte {at}: {why}"));
        chunks = found.chunk_at.iter().filter(|&&c| c < at).count();
    }
    if let Some(reason) = problem.or(recovered_from) {
        let t = &run.trajectory.t;
        run.recovery = Some(Recovery {
            t_first: t.first().copied().unwrap_or(f64::NAN),
            t_last: t.last().copied().unwrap_or(f64::NAN),
            samples: t.len(),
            chunks,
            reason,
        });
    }
    Ok(run)
}
