//! `rafsmc replay`: re-simulate the Scenario stored in a log and compare every logged sample.
use std::path::Path;

use rafsmc_core::sim::Trajectory;

use super::reader::read_log;
use super::writer::transforms_into;
use super::{log_time, topics};
use crate::Error;

/// The first difference between a log and its re-simulation.
#[derive(Debug, Clone, PartialEq)]
pub struct Mismatch {
    /// Topic of the differing message.
    pub topic: &'static str,
    /// Simulated time of the sample `[s]`.
    pub t: f64,
    /// Field (with joint index) that differs.
    pub field: String,
    /// Value in the log.
    pub logged: f64,
    /// Value re-simulated.
    pub replayed: f64,
}

/// What [`replay`] found.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayReport {
    /// Number of `/arm/state` samples compared.
    pub samples: usize,
    /// Number of `/tf` messages compared.
    pub transforms: usize,
    /// `None` when every sample is reproduced bit for bit.
    pub mismatch: Option<Mismatch>,
}

fn columns(tr: &Trajectory, i: usize) -> [(&'static str, [f64; 3]); 10] {
    [
        ("q", tr.q[i]),
        ("qd", tr.qd[i]),
        ("q_ref", tr.q_ref[i]),
        ("qd_ref", tr.qd_ref[i]),
        ("e", tr.e[i]),
        ("s", tr.s[i]),
        ("u", tr.u[i]),
        ("k", tr.k[i]),
        ("lam", tr.lam[i]),
        ("d_est", tr.d_est[i]),
    ]
}

/// Reads `path`, re-runs its Scenario and compares every `/arm/state` and `/tf` message bit for bit.
pub fn replay(path: &Path) -> Result<ReplayReport, Error> {
    let logged = read_log(path)?;
    let mut sim = logged.scenario.build()?;
    let fresh = sim.run().trajectory;
    let mut report = ReplayReport {
        samples: logged.trajectory.len(),
        transforms: logged.transforms.len(),
        mismatch: None,
    };
    let mismatch = |topic, t, field: String, logged: f64, replayed: f64| {
        Some(Mismatch { topic, t, field, logged, replayed })
    };
    let (a, b) = (&logged.trajectory, &fresh);
    if a.len() != b.len() {
        report.mismatch = mismatch(topics::STATE, 0.0, "sample count".into(), a.len() as f64, b.len() as f64);
        return Ok(report);
    }
    for i in 0..a.len() {
        if a.t[i].to_bits() != b.t[i].to_bits() {
            report.mismatch = mismatch(topics::STATE, a.t[i], "t".into(), a.t[i], b.t[i]);
            return Ok(report);
        }
        for ((name, x), (_, y)) in columns(a, i).iter().zip(columns(b, i).iter()) {
            for j in 0..3 {
                if x[j].to_bits() != y[j].to_bits() {
                    report.mismatch = mismatch(topics::STATE, a.t[i], format!("{name}[{j}]"), x[j], y[j]);
                    return Ok(report);
                }
            }
        }
    }
    let mut buf = String::new();
    for (i, (ns, tf)) in logged.transforms.iter().enumerate() {
        let Some(&t) = b.t.get(i) else {
            report.mismatch =
                mismatch(topics::TF, f64::NAN, "message count".into(), i as f64, b.len() as f64);
            return Ok(report);
        };
        transforms_into(&mut buf, &logged.scenario.arm, &b.q[i], &b.q_ref[i], log_time(t));
        let expected: serde_json::Value = serde_json::from_str(&buf).expect("own JSON parses");
        if *ns != log_time(t) || *tf != expected {
            report.mismatch = mismatch(topics::TF, t, "transforms".into(), *ns as f64, log_time(t) as f64);
            return Ok(report);
        }
    }
    Ok(report)
}
