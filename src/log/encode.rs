//! The JSON text of every logged message, written straight into reused buffers.
//!
//! Numbers use the shortest text that parses back to the same `f64` (`zmij`, the formatter
//! `serde_json` itself uses; ~4× faster than `core::fmt` here), non-finite values `null`. The text
//! differs from `format!("{x}")` (`1.0` vs `1`, `1e-7` vs `0.0000001`) but parses to the same bits,
//! which is all that `read_log`, `replay` and Foxglove look at.
use rafsmc_core::sim::Sample;
use rafsmc_core::{ArmParams, Metrics, Outcome};
use serde_json::{json, Value};

/// Appends `x` as a JSON number (non-finite as `null`).
#[inline]
pub(crate) fn num(out: &mut String, x: f64) {
    if x.is_finite() {
        out.push_str(zmij::Buffer::new().format_finite(x));
    } else {
        out.push_str("null");
    }
}

fn arr3(out: &mut String, v: &[f64]) {
    out.push('[');
    num(out, v[0]);
    out.push(',');
    num(out, v[1]);
    out.push(',');
    num(out, v[2]);
    out.push(']');
}

fn stamp_into(out: &mut String, ns: u64) {
    let mut b = itoa::Buffer::new();
    out.push_str("{\"sec\":");
    out.push_str(b.format(ns / 1_000_000_000));
    out.push_str(",\"nsec\":");
    out.push_str(b.format(ns % 1_000_000_000));
    out.push('}');
}

/// Appends one FrameTransform: translation `(x, 0, 0)`, rotation quaternion `(qx, qy, qz, qw)`.
fn transform_into(out: &mut String, stamp: &str, parent: &str, child: &str, x: f64, q: [f64; 4]) {
    out.push_str("{\"timestamp\":");
    out.push_str(stamp);
    out.push_str(",\"parent_frame_id\":\"");
    out.push_str(parent);
    out.push_str("\",\"child_frame_id\":\"");
    out.push_str(child);
    out.push_str("\",\"translation\":{\"x\":");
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
    let mut stamp = String::with_capacity(40);
    stamp_into(&mut stamp, ns);
    out.clear();
    out.push_str("{\"transforms\":[");
    for (c, angles) in [q, q_ref].into_iter().enumerate() {
        let f = &FRAMES[c];
        if c > 0 {
            out.push(',');
        }
        transform_into(out, &stamp, "world", f[0], 0.0, base_rot(angles[0]));
        for i in 0..3 {
            out.push(',');
            let rotation = if i < 2 { rot_z(angles[i + 1]) } else { [0.0, 0.0, 0.0, 1.0] };
            transform_into(out, &stamp, f[i], f[i + 1], p.link_length[i], rotation);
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
    for (key, v) in [
        (",\"q\":", &s.state.q),
        (",\"qd\":", &s.state.qd),
        (",\"q_ref\":", &s.reference.q),
        (",\"qd_ref\":", &s.reference.qd),
        (",\"e\":", &s.e),
        (",\"s\":", &c.s),
        (",\"u\":", &c.u),
        (",\"k\":", &c.k),
        (",\"lam\":", &c.lam),
        (",\"d_est\":", &c.d_est),
    ] {
        out.push_str(key);
        arr3(out, v.as_slice());
    }
    out.push('}');
}

/// The `/events` message (`foxglove.Log`); `level` 2 = info, 3 = warning.
pub(crate) fn event(ns: u64, level: u8, message: &str) -> Vec<u8> {
    let v = json!({"timestamp": stamp(ns), "level": level, "message": message, "name": "rafsmc", "file": "", "line": 0});
    serde_json::to_vec(&v).expect("event serialises")
}

/// How a run ended early, stored beside the metrics.
#[derive(Debug, Clone, PartialEq)]
pub struct Interruption {
    /// The signal's name (`"SIGINT"`, `"SIGTERM"`) or what else stopped the run.
    pub signal: String,
    /// Simulated time at which the run stopped `[s]`.
    pub t: f64,
}

/// The `/arm/metrics` message: the indices, the outcome and, for a stopped run, the interruption.
pub(crate) fn metrics(metrics: &Metrics, outcome: &Outcome, interrupted: Option<&Interruption>) -> Vec<u8> {
    let mut v = serde_json::to_value(metrics).expect("metrics serialise");
    v["outcome"] = serde_json::to_value(outcome).expect("outcome serialises");
    if let Some(i) = interrupted {
        v["interrupted"] = json!({"signal": i.signal, "t": i.t});
    }
    serde_json::to_vec(&v).expect("metrics serialise")
}

fn stamp(ns: u64) -> Value {
    json!({"sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000})
}

/// The `/arm/geometry` message (`foxglove.SceneUpdate`): the links (and the reference ghost) as
/// boxes, frame-locked to their link frames.
pub(crate) fn geometry(arm: &ArmParams, ns: u64) -> Vec<u8> {
    let mut entities = Vec::new();
    for (prefix, color, width) in [
        ("", json!({"r": 0.2, "g": 0.45, "b": 0.85, "a": 1.0}), 0.08),
        ("ref_", json!({"r": 0.9, "g": 0.5, "b": 0.1, "a": 0.35}), 0.06),
    ] {
        for i in 0..3 {
            let a = arm.link_length[i];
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
    serde_json::to_vec(&json!({"deletions": [], "entities": entities})).expect("geometry serialises")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_parse_back_to_the_same_bits() {
        for x in [0.0, -0.0, 1.0, 1e-7, -2.5e300, 5e-324, std::f64::consts::PI, 0.1 + 0.2, 123456789.0] {
            let mut s = String::new();
            num(&mut s, x);
            let y: f64 = serde_json::from_str(&s).unwrap();
            assert_eq!(y.to_bits(), x.to_bits(), "{x} printed as {s}");
        }
        let mut s = String::new();
        num(&mut s, f64::NAN);
        num(&mut s, f64::INFINITY);
        assert_eq!(s, "nullnull");
    }

    #[test]
    fn stamps_split_seconds_and_nanoseconds() {
        let mut s = String::new();
        stamp_into(&mut s, 1_577_836_801_000_000_042);
        assert_eq!(s, r#"{"sec":1577836801,"nsec":42}"#);
    }
}
