//! Reading a log written by [`super::McapLogger`] back into a trajectory, metrics and its Scenario.
use std::path::Path;

use rafsmc_core::sim::Trajectory;
use rafsmc_core::{Metrics, Outcome, Scenario};
use serde_json::Value;

use super::topics;
use crate::{scenario_io, Error};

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
    /// The raw `/tf` messages with their `log_time`.
    pub transforms: Vec<(u64, Value)>,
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

/// Reads a log file written by this library.
pub fn read_log(path: &Path) -> Result<LoggedRun, Error> {
    let name = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| Error::Io { path: name.clone(), source })?;
    let summary = mcap::Summary::read(&bytes)
        .map_err(|e| bad(&name, e.to_string()))?
        .ok_or_else(|| bad(&name, "no summary section (file not finished?)"))?;
    let (mut scenario, mut version) = (None, String::new());
    for idx in &summary.metadata_indexes {
        let m = mcap::read::metadata(&bytes, idx).map_err(|e| bad(&name, e.to_string()))?;
        match m.name.as_str() {
            "rafsmc.scenario" => {
                let json =
                    m.metadata.get("json").ok_or_else(|| bad(&name, "rafsmc.scenario has no `json`"))?;
                scenario = Some(scenario_io::from_json(json)?);
            }
            "rafsmc.version" => version = m.metadata.get("version").cloned().unwrap_or_default(),
            _ => {}
        }
    }
    let scenario = scenario.ok_or_else(|| bad(&name, "no rafsmc.scenario metadata"))?;
    let mut run = LoggedRun {
        scenario,
        version,
        trajectory: Trajectory::default(),
        log_times: Vec::new(),
        metrics: None,
        outcome: None,
        transforms: Vec::new(),
    };
    let stream = mcap::MessageStream::new(&bytes).map_err(|e| bad(&name, e.to_string()))?;
    for msg in stream {
        let msg = msg.map_err(|e| bad(&name, e.to_string()))?;
        let topic = msg.channel.topic.as_str();
        if topic != topics::STATE && topic != topics::METRICS && topic != topics::TF {
            continue;
        }
        let v: Value = serde_json::from_slice(&msg.data).map_err(|e| bad(&name, format!("{topic}: {e}")))?;
        match topic {
            topics::STATE => {
                let tr = &mut run.trajectory;
                tr.t.push(v["t"].as_f64().ok_or_else(|| bad(&name, "/arm/state.t missing"))?);
                tr.q.push(vec3(&v, "q", &name)?);
                tr.qd.push(vec3(&v, "qd", &name)?);
                tr.q_ref.push(vec3(&v, "q_ref", &name)?);
                tr.qd_ref.push(vec3(&v, "qd_ref", &name)?);
                tr.e.push(vec3(&v, "e", &name)?);
                tr.s.push(vec3(&v, "s", &name)?);
                tr.u.push(vec3(&v, "u", &name)?);
                tr.k.push(vec3(&v, "k", &name)?);
                tr.lam.push(vec3(&v, "lam", &name)?);
                tr.d_est.push(vec3(&v, "d_est", &name)?);
                run.log_times.push(msg.log_time);
            }
            topics::TF => run.transforms.push((msg.log_time, v)),
            _ => {
                run.outcome = serde_json::from_value(v["outcome"].clone()).ok();
                run.metrics =
                    Some(serde_json::from_value(v).map_err(|e| bad(&name, format!("/arm/metrics: {e}")))?);
            }
        }
    }
    Ok(run)
}
