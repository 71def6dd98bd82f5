//! The MCAP writer: one logger per run, fed the simulation's samples.
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::Path;

use rafsmc_core::sim::{RunResult, Sample, Trajectory};
use rafsmc_core::{ArmParams, Metrics, Outcome, Scenario};
use serde_json::{json, Value};

use super::{log_time, schemas, topics};
use crate::{scenario_io, Error};

/// Seconds of simulated time between explicit chunk flushes.
const FLUSH_EVERY_S: f64 = 1.0;

fn mcap_err(path: &str) -> impl Fn(mcap::McapError) -> Error + '_ {
    move |e| Error::Log { path: path.to_string(), message: e.to_string() }
}

fn stamp(ns: u64) -> Value {
    json!({"sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000})
}

/// Appends `x` as a JSON number (Rust's shortest round-trip form; non-finite as `null`).
fn num(out: &mut String, x: f64) {
    if x.is_finite() {
        let _ = write!(out, "{x}");
    } else {
        out.push_str("null");
    }
}

fn arr3(out: &mut String, v: &[f64]) {
    out.push('[');
    for (i, &x) in v.iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        num(out, x);
    }
    out.push(']');
}

fn stamp_into(out: &mut String, ns: u64) {
    let _ = write!(out, "{{\"sec\":{},\"nsec\":{}}}", ns / 1_000_000_000, ns % 1_000_000_000);
}

/// Appends one FrameTransform: translation `(x, 0, 0)`, rotation quaternion `(qx, qy, qz, qw)`.
fn transform_into(out: &mut String, ns: u64, parent: &str, child: &str, x: f64, q: [f64; 4]) {
    out.push_str("{\"timestamp\":");
    stamp_into(out, ns);
    let _ = write!(
        out,
        ",\"parent_frame_id\":\"{parent}\",\"child_frame_id\":\"{child}\",\"translation\":{{\"x\":"
    );
    num(out, x);
    out.push_str(",\"y\":0,\"z\":0},\"rotation\":{\"x\":");
    num(out, q[0]);
    out.push_str(",\"y\":");
    num(out, q[1]);
    out.push_str(",\"z\":");
    num(out, q[2]);
    out.push_str(",\"w\":");
    num(out, q[3]);
    out.push_str("}}");
}

/// Rotation by `theta` [rad] about z: `(0, 0, sin θ/2, cos θ/2)`.
fn rot_z(theta: f64) -> [f64; 4] {
    let (s, c) = (0.5 * theta).sin_cos();
    [0.0, 0.0, s, c]
}

/// `Rx(+90°) · Rz(θ)`: maps the arm's y-up plane onto Foxglove's z-up world, then turns joint 1.
fn base_rot(theta: f64) -> [f64; 4] {
    let h = std::f64::consts::FRAC_1_SQRT_2;
    let (sz, cz) = (0.5 * theta).sin_cos();
    [h * cz, -h * sz, h * sz, h * cz]
}

const FRAMES: [[&str; 4]; 2] =
    [["link1", "link2", "link3", "tool"], ["ref_link1", "ref_link2", "ref_link3", "ref_tool"]];

/// The `/tf` message (JSON text) of joint angles `q` and reference `q_ref` at `ns`.
pub(crate) fn transforms_into(out: &mut String, p: &ArmParams, q: &[f64; 3], q_ref: &[f64; 3], ns: u64) {
    out.clear();
    out.push_str("{\"transforms\":[");
    for (c, angles) in [q, q_ref].into_iter().enumerate() {
        let f = &FRAMES[c];
        if c > 0 {
            out.push(',');
        }
        transform_into(out, ns, "world", f[0], 0.0, base_rot(angles[0]));
        for i in 0..3 {
            out.push(',');
            let rotation = if i < 2 { rot_z(angles[i + 1]) } else { [0.0, 0.0, 0.0, 1.0] };
            transform_into(out, ns, f[i], f[i + 1], p.link_length[i], rotation);
        }
    }
    out.push_str("]}");
}

/// The `/arm/state` message (JSON text) of one sample.
pub(crate) fn state_into(out: &mut String, s: &Sample, ns: u64) {
    out.clear();
    out.push_str("{\"timestamp\":");
    stamp_into(out, ns);
    out.push_str(",\"t\":");
    num(out, s.t);
    let c = &s.control;
    for (name, v) in [
        ("q", &s.state.q),
        ("qd", &s.state.qd),
        ("q_ref", &s.reference.q),
        ("qd_ref", &s.reference.qd),
        ("e", &s.e),
        ("s", &c.s),
        ("u", &c.u),
        ("k", &c.k),
        ("lam", &c.lam),
        ("d_est", &c.d_est),
    ] {
        let _ = write!(out, ",\"{name}\":");
        arr3(out, v.as_slice());
    }
    out.push('}');
}

/// Writes one run to MCAP: create it, feed it every logged [`Sample`], then [`finish`](Self::finish).
pub struct McapLogger<W: Write + Seek> {
    writer: mcap::Writer<W>,
    path: String,
    arm: ArmParams,
    state_ch: u16,
    tf_ch: u16,
    events_ch: u16,
    metrics_ch: u16,
    seq: u32,
    last_ns: u64,
    next_flush: f64,
    buf: String,
}

impl<W: Write + Seek> McapLogger<W> {
    /// Starts a log of `scenario` on `w` (`path` names it in errors): schemas, channels, metadata,
    /// and the link geometry at t = 0.
    pub fn new(w: W, path: &str, scenario: &Scenario) -> Result<Self, Error> {
        let e = mcap_err(path);
        let opts = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .compression_threads(0)
            // zstd level 1: about twice as fast as the default 3 on these JSON records, ~10 % larger.
            .compression_level(1)
            .profile("")
            .library(concat!("rafsmc ", env!("CARGO_PKG_VERSION")));
        let mut writer = opts.create(w).map_err(&e)?;
        let channel =
            |writer: &mut mcap::Writer<W>, topic: &str, name: &str, schema: Value| -> Result<u16, Error> {
                let data = serde_json::to_vec(&schema).expect("schema serialises");
                let sid = writer.add_schema(name, "jsonschema", &data).map_err(&e)?;
                writer.add_channel(sid, topic, "json", &BTreeMap::new()).map_err(&e)
            };
        let state_ch = channel(&mut writer, topics::STATE, "rafsmc.ArmState", schemas::arm_state())?;
        let tf_ch =
            channel(&mut writer, topics::TF, "foxglove.FrameTransforms", schemas::frame_transforms())?;
        let geometry_ch =
            channel(&mut writer, topics::GEOMETRY, "foxglove.SceneUpdate", schemas::scene_update())?;
        let events_ch = channel(&mut writer, topics::EVENTS, "foxglove.Log", schemas::log())?;
        let metrics_ch = channel(&mut writer, topics::METRICS, "rafsmc.Metrics", schemas::metrics())?;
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
            state_ch,
            tf_ch,
            events_ch,
            metrics_ch,
            seq: 0,
            last_ns: log_time(0.0),
            next_flush: FLUSH_EVERY_S,
            buf: String::with_capacity(4096),
        };
        let geometry = logger.geometry(log_time(0.0));
        logger.write(geometry_ch, log_time(0.0), &geometry)?;
        Ok(logger)
    }

    fn geometry(&self, ns: u64) -> Value {
        let mut entities = Vec::new();
        for (prefix, color, width) in [
            ("", json!({"r": 0.2, "g": 0.45, "b": 0.85, "a": 1.0}), 0.08),
            ("ref_", json!({"r": 0.9, "g": 0.5, "b": 0.1, "a": 0.35}), 0.06),
        ] {
            for i in 0..3 {
                let a = self.arm.link_length[i];
                entities.push(json!({
                    "timestamp": stamp(ns), "frame_id": format!("{prefix}link{}", i + 1), "id": format!("{prefix}link{}", i + 1),
                    "lifetime": {"sec": 0, "nsec": 0}, "frame_locked": true, "metadata": [],
                    "arrows": [], "spheres": [], "cylinders": [], "lines": [], "triangles": [], "texts": [], "models": [],
                    "cubes": [{
                        "pose": {"position": {"x": 0.5 * a, "y": 0.0, "z": 0.0}, "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}},
                        "size": {"x": a, "y": width, "z": width},
                        "color": color,
                    }],
                }));
            }
        }
        json!({"deletions": [], "entities": entities})
    }

    fn write(&mut self, channel_id: u16, ns: u64, v: &Value) -> Result<(), Error> {
        let data = serde_json::to_vec(v).expect("message serialises");
        self.write_bytes(channel_id, ns, &data)
    }

    fn write_bytes(&mut self, channel_id: u16, ns: u64, data: &[u8]) -> Result<(), Error> {
        let header =
            mcap::records::MessageHeader { channel_id, sequence: self.seq, log_time: ns, publish_time: ns };
        self.seq = self.seq.wrapping_add(1);
        self.last_ns = self.last_ns.max(ns);
        self.writer.write_to_known_channel(&header, data).map_err(mcap_err(&self.path))
    }

    /// Logs one sample on `/arm/state` and `/tf` (same `log_time`). The JSON is written into one
    /// reused buffer: no per-sample allocation.
    pub fn log_sample(&mut self, s: &Sample) -> Result<(), Error> {
        let ns = log_time(s.t);
        let mut buf = std::mem::take(&mut self.buf);
        state_into(&mut buf, s, ns);
        let r = self.write_bytes(self.state_ch, ns, buf.as_bytes());
        transforms_into(&mut buf, &self.arm, &s.state.q.into(), &s.reference.q.into(), ns);
        let r = r.and_then(|_| self.write_bytes(self.tf_ch, ns, buf.as_bytes()));
        self.buf = buf;
        r?;
        if s.t >= self.next_flush {
            self.next_flush += FLUSH_EVERY_S;
            self.writer.flush().map_err(mcap_err(&self.path))?;
        }
        Ok(())
    }

    /// Logs an event on `/events` at simulated time `t` `[s]`; `level` 2 = info, 3 = warning.
    pub fn event(&mut self, t: f64, level: u8, message: &str) -> Result<(), Error> {
        let ns = log_time(t).max(self.last_ns);
        let v = json!({"timestamp": stamp(ns), "level": level, "message": message, "name": "rafsmc", "file": "", "line": 0});
        self.write(self.events_ch, ns, &v)
    }

    /// Writes the end-of-run event and `/arm/metrics`, then finishes the file.
    pub fn finish(mut self, t_end: f64, metrics: &Metrics, outcome: &Outcome) -> Result<W, Error> {
        match outcome {
            Outcome::Diverged { t, joint } => {
                self.event(*t, 3, &format!("diverged at t = {t} s on joint {}", joint + 1))?
            }
            _ => self.event(t_end, 2, &format!("end of run at t = {t_end} s"))?,
        }
        let ns = log_time(t_end).max(self.last_ns);
        let mut v = serde_json::to_value(metrics).expect("metrics serialise");
        v["outcome"] = serde_json::to_value(outcome).expect("outcome serialises");
        self.write(self.metrics_ch, ns, &v)?;
        self.writer.finish().map_err(mcap_err(&self.path))?;
        Ok(self.writer.into_inner())
    }
}

/// Runs `scenario` to the end while logging it to the MCAP file `path`.
pub fn run_logged(scenario: &Scenario, path: &Path) -> Result<RunResult, Error> {
    let name = path.display().to_string();
    let file = File::create(path).map_err(|source| Error::Io { path: name.clone(), source })?;
    let mut logger = McapLogger::new(BufWriter::new(file), &name, scenario)?;
    let mut sim = scenario.build()?;
    let n = sim.n_steps() / scenario.sim.log_every as usize + 1;
    let mut trajectory = Trajectory::with_capacity(n);
    let onset = scenario.uncertainty.onset.time;
    let uncertain = scenario.uncertainty.disturbance.enabled || scenario.uncertainty.link3_change.enabled;
    let mut onset_logged = !uncertain;
    let mut failure = None;
    let outcome = sim.run_observed(|s| {
        if failure.is_some() {
            return;
        }
        if !onset_logged && s.t >= onset - 0.5 * scenario.sim.dt {
            onset_logged = true;
            if let Err(e) = logger.event(s.t, 2, &format!("uncertainty onset at t = {onset} s")) {
                failure = Some(e);
            }
        }
        trajectory.push(s);
        if let Err(e) = logger.log_sample(s) {
            failure = Some(e);
        }
    });
    if let Some(e) = failure {
        return Err(e);
    }
    let metrics = sim.metrics();
    let t_end = match outcome {
        Outcome::Diverged { t, .. } => t,
        _ => sim.time(),
    };
    let mut w = logger.finish(t_end, &metrics, &outcome)?;
    w.flush().map_err(|source| Error::Io { path: name, source })?;
    Ok(RunResult { trajectory, metrics, outcome })
}
