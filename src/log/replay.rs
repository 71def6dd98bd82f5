//! `rafsmc replay`: re-simulate the Scenario stored in a log and compare every logged sample.
use std::path::Path;

use rafsmc_core::sim::Trajectory;

use super::encode::transforms_into;
use super::reader::read_log;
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
    /// For a log that holds only the start of its run (interrupted, or recovered from a
    /// truncated file): the sample count of the whole re-simulated run, of which the log's
    /// samples were checked as a prefix. `None` for a complete log.
    pub prefix_of: Option<usize>,
    /// What [`read_log`] recovered, when the file was cut short.
    pub recovery: Option<super::Recovery>,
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
/// A log of an interrupted run, or one recovered from a truncated file, must match the start of
/// the re-simulated run ([`ReplayReport::prefix_of`]).
pub fn replay(path: &Path) -> Result<ReplayReport, Error> {
    let logged = read_log(path)?;
    let mut sim = logged.scenario.build()?;
    let every = sim.config().log_every as usize;
    let whole = sim.n_steps().div_ceil(every) + 1;
    let mut report = ReplayReport {
        samples: logged.trajectory.len(),
        transforms: logged.transforms.len(),
        mismatch: None,
        prefix_of: logged.is_partial().then_some(whole),
        recovery: logged.recovery.clone(),
    };
    let mismatch = |topic, t, field: String, logged: f64, replayed: f64| {
        Some(Mismatch { topic, t, field, logged, replayed })
    };
    if !logged.is_partial() && logged.trajectory.len() != whole {
        // Told before re-simulating: a damaged duration or rate in the stored scenario must not
        // make a replay run for hours to report what the sample count already says.
        report.mismatch =
            mismatch(topics::STATE, 0.0, "sample count".into(), report.samples as f64, whole as f64);
        return Ok(report);
    }
    let fresh = if logged.is_partial() {
        // Only as far as the log goes: a prefix of a long run costs what the prefix costs.
        let n = logged.trajectory.len();
        let mut tr = Trajectory::with_capacity(n);
        while tr.len() < n {
            match sim.step() {
                Ok(s) if s.k.is_multiple_of(every) => tr.push(&s),
                Ok(_) => {}
                Err(_) => break,
            }
        }
        if tr.len() < n {
            if let Some(s) = sim.final_sample() {
                tr.push(&s);
            }
        }
        tr
    } else {
        sim.run().trajectory
    };
    let (a, b) = (&logged.trajectory, &fresh);
    if (logged.is_partial() && a.len() > b.len()) || (!logged.is_partial() && a.len() != b.len()) {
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
        // The encoder is deterministic: same values, same text. Other text (a log written by an
        // older version) is compared by value.
        let same = tf.as_slice() == buf.as_bytes()
            || serde_json::from_slice::<serde_json::Value>(tf).ok()
                == Some(serde_json::from_str::<serde_json::Value>(&buf).expect("own JSON parses"));
        if *ns != log_time(t) || !same {
            report.mismatch = mismatch(topics::TF, t, "transforms".into(), *ns as f64, log_time(t) as f64);
            return Ok(report);
        }
    }
    Ok(report)
}
