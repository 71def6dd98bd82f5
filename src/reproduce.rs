//! `rafsmc reproduce`: the paper's twelve runs, Tables 2 and 3 beside the paper's, and the study of
//! the readings that move the ranking (estimator rate × Λ rule × onset mode).
use std::fmt::Write as _;
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use rafsmc_core::sim::Trajectory;
use rafsmc_core::{ControllerConfig, Experiment, Metrics, Outcome, Scenario};
use rayon::prelude::*;
use serde_json::{json, Value};

use crate::paper::{self, ranking};
use crate::readings::Readings;
use crate::{scenario_io, Error, Interrupt};

/// One finished run.
#[derive(Debug, Clone)]
pub struct RunReport {
    /// The scenario that was run.
    pub scenario: Scenario,
    /// Its indices.
    pub metrics: Metrics,
    /// Completed or diverged.
    pub outcome: Outcome,
    /// Wall-clock time of the run `[s]`.
    pub wall_s: f64,
    /// The logged trajectory, when it was asked for.
    pub trajectory: Option<Trajectory>,
}

/// The log file name of run `i` of `s` under a directory: `03_tracking_rafsmc-k.mcap`.
pub fn log_name(i: usize, s: &Scenario) -> String {
    format!("{i:02}_{}_{}.mcap", s.reference_name(), s.controller.id())
}

/// Runs every scenario (in parallel on the current rayon pool); results are in input order and do
/// not depend on the number of threads. With `log_dir`, each run is also logged to MCAP there
/// ([`log_name`]). `progress` is called after each run.
///
/// With `interrupt`, a raised stop request ends the logged runs in flight with complete logs, skips
/// the runs not started, and returns [`Error::Interrupted`].
pub fn run_all(
    scenarios: &[Scenario],
    record: bool,
    log_dir: Option<&Path>,
    interrupt: Option<&Interrupt>,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<RunReport>, Error> {
    for s in scenarios {
        s.validate()?;
    }
    let done = AtomicUsize::new(0);
    let total = scenarios.len();
    scenarios
        .par_iter()
        .enumerate()
        .map(|(i, s)| {
            let stopped = || Error::Interrupted {
                signal: interrupt.and_then(|x| x.signal_name()).unwrap_or("a signal"),
            };
            if interrupt.is_some_and(|x| x.signal().is_some()) {
                return Err(stopped());
            }
            let t0 = Instant::now();
            let (metrics, outcome, trajectory) = if let Some(dir) = log_dir {
                let opts = crate::log::RecordOptions {
                    log: Some(dir.join(log_name(i, s))),
                    keep_trajectory: record,
                    interrupt: interrupt.cloned(),
                    ..Default::default()
                };
                let r = crate::log::run_recorded(s, &opts)?;
                if r.interrupted.is_some() {
                    return Err(stopped());
                }
                (r.result.metrics, r.result.outcome, record.then_some(r.result.trajectory))
            } else if record {
                let r = s.build()?.run();
                (r.metrics, r.outcome, Some(r.trajectory))
            } else {
                let mut sim = s.build()?;
                let outcome = sim.run_observed(|_| ());
                (sim.metrics(), outcome, None)
            };
            let wall_s = t0.elapsed().as_secs_f64();
            progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
            Ok(RunReport { scenario: s.clone(), metrics, outcome, wall_s, trajectory })
        })
        .collect()
}

/// The ranking of the six laws for one experiment under one choice of readings.
#[derive(Debug, Clone)]
pub struct StudyRow {
    /// The readings.
    pub readings: Readings,
    /// Which experiment.
    pub experiment: Experiment,
    /// Total IAE (∫, sum over joints) per controller, in paper order; NaN if the run diverged.
    pub iae_total: [f64; 6],
}

impl StudyRow {
    /// Controller indices, best first.
    pub fn ranking(&self) -> [usize; 6] {
        ranking(&self.iae_total)
    }
}

/// Everything `reproduce` computed.
#[derive(Debug, Clone)]
pub struct Report {
    /// The twelve default runs: tracking then pick-and-place, controllers in paper order.
    pub runs: Vec<RunReport>,
    /// One row per readings combination and experiment (defaults first).
    pub study: Vec<StudyRow>,
    /// Wall time of everything `[s]`.
    pub wall_s: f64,
}

/// Options of [`reproduce`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Options {
    /// Skip the readings study.
    pub no_study: bool,
    /// Keep the default runs' trajectories.
    pub record: bool,
    /// Log the twelve default runs to MCAP files in this directory.
    pub log_dir: Option<std::path::PathBuf>,
    /// Stop request: ends the logged runs with complete logs and returns [`Error::Interrupted`].
    pub interrupt: Option<Interrupt>,
}

/// The paper's twelve scenarios with the default readings.
pub fn paper_scenarios() -> Vec<Scenario> {
    Experiment::ALL
        .iter()
        .flat_map(|&e| ControllerConfig::PAPER_IDS.iter().map(move |&c| (e, c)))
        .map(|(e, c)| Scenario::paper(e.name(), c).expect("the paper's ids are valid"))
        .collect()
}

/// Runs the twelve paper runs and (optionally) the readings study, deduplicating identical
/// scenarios (a law without an estimator does not depend on the estimator rate, and so on).
pub fn reproduce(opts: &Options, progress: &(dyn Fn(usize, usize) + Sync)) -> Result<Report, Error> {
    let t0 = Instant::now();
    let base = paper_scenarios();
    let combos = if opts.no_study { vec![Readings::study()[0]] } else { Readings::study() };
    // Every (combination, scenario) pair, mapped onto a list of distinct scenarios.
    let mut unique: Vec<Scenario> = base.clone();
    let mut index = vec![vec![0usize; base.len()]; combos.len()];
    for (ci, r) in combos.iter().enumerate() {
        for (si, s) in base.iter().enumerate() {
            let mut s = s.clone();
            r.apply(&mut s);
            index[ci][si] = match unique.iter().position(|u| *u == s) {
                Some(p) => p,
                None => {
                    unique.push(s);
                    unique.len() - 1
                }
            };
        }
    }
    // The default runs (recorded if asked) first, then the rest.
    let stop = opts.interrupt.as_ref();
    let mut runs = run_all(&unique[..base.len()], opts.record, opts.log_dir.as_deref(), stop, progress)?;
    let offset = base.len();
    let rest = run_all(&unique[offset..], false, None, stop, &|k, n| progress(offset + k, offset + n))?;
    runs.extend(rest);
    let mut study = Vec::new();
    for (ci, r) in combos.iter().enumerate() {
        for (ei, &exp) in Experiment::ALL.iter().enumerate() {
            let iae_total = core::array::from_fn(|c| {
                let run = &runs[index[ci][ei * 6 + c]];
                match run.outcome {
                    Outcome::Completed => run.metrics.iae.iter().sum(),
                    _ => f64::NAN,
                }
            });
            study.push(StudyRow { readings: *r, experiment: exp, iae_total });
        }
    }
    runs.truncate(base.len());
    Ok(Report { runs, study, wall_s: t0.elapsed().as_secs_f64() })
}

const SHORT: [&str; 6] = ["SMC", "FSMC", "RASMC", "RAFSMC-K", "RAFSMC-λ", "RAFSMC-Kλ"];

fn row3(out: &mut String, v: &[f64; 3], width: usize, prec: usize) {
    for x in v {
        let _ = write!(out, " {x:>width$.prec$}");
    }
}

/// Tables 2 and 3 in the paper's layout, ours beside the paper's, plus the study's rankings.
pub fn format_report(r: &Report) -> String {
    let mut out = String::new();
    for (ei, &exp) in Experiment::ALL.iter().enumerate() {
        let table = paper::table(exp);
        let runs = &r.runs[ei * 6..ei * 6 + 6];
        let title = match exp {
            Experiment::Tracking => "Table 2 — trajectory tracking (4 s, onset 2 s)",
            Experiment::PickAndPlace => "Table 3 — pick-and-place (12 s, onset 4 s)",
        };
        let _ = writeln!(out, "\n{title}   [paper: {}]", table.source);
        let columns: [(&str, fn(&Metrics) -> [f64; 3], fn(&Metrics) -> [f64; 3], &[[f64; 3]; 6]); 2] = [
            ("IAE", |m| m.iae, |m| m.iae_sum, &table.iae),
            ("ITAE", |m| m.itae, |m| m.itae_sum, &table.itae),
        ];
        for (name, integral, paper_sum, paper_vals) in columns {
            let _ = writeln!(
                out,
                "{name:<5} {:<10} |{:^33}|{:^30}|{:^30}|{:^21}|{:^21}",
                "", "ours ∫ (j1 j2 j3)", "ours Σ 1 ms", "paper", "ratio to SMC: ours", "ratio: paper"
            );
            let smc_int = integral(&runs[0].metrics);
            for (c, run) in runs.iter().enumerate() {
                let int = integral(&run.metrics);
                let sum = paper_sum(&run.metrics);
                let _ = write!(out, "      {:<10} |", SHORT[c]);
                row3(&mut out, &int, 10, 5);
                out.push_str(" |");
                row3(&mut out, &sum, 9, 2);
                out.push_str(" |");
                row3(&mut out, &paper_vals[c], 9, 2);
                out.push_str(" |");
                row3(&mut out, &core::array::from_fn(|j| int[j] / smc_int[j]), 6, 3);
                out.push_str(" |");
                row3(&mut out, &core::array::from_fn(|j| paper_vals[c][j] / paper_vals[0][j]), 6, 3);
                if !matches!(run.outcome, Outcome::Completed) {
                    let _ = write!(out, "  ({:?})", run.outcome);
                }
                out.push('\n');
            }
        }
    }
    let names = |rank: [usize; 6]| rank.iter().map(|&i| SHORT[i]).collect::<Vec<_>>().join(" < ");
    let _ = writeln!(out, "\nRanking by total IAE (best first), for each reading of SPEC A6:");
    for &exp in &Experiment::ALL {
        let _ = writeln!(out, "  {:<15} {:<32}: {}", exp.name(), "paper", names(paper::paper_ranking(exp)));
        for row in r.study.iter().filter(|s| s.experiment == exp) {
            let same = row.ranking() == paper::paper_ranking(exp);
            let _ = writeln!(
                out,
                "  {:<15} {:<32}: {}{}",
                "",
                row.readings.label(),
                names(row.ranking()),
                if same { "   (= paper)" } else { "" }
            );
        }
    }
    let _ = writeln!(out, "\n{} runs, wall {:.2} s", r.runs.len(), r.wall_s);
    out
}

/// The report as JSON (SPEC B4).
pub fn report_json(r: &Report) -> Value {
    let runs: Vec<Value> = r
        .runs
        .iter()
        .enumerate()
        .map(|(i, run)| {
            json!({
                "experiment": Experiment::ALL[i / 6].name(),
                "controller": run.scenario.controller.id(),
                "scenario": scenario_io::to_json(&run.scenario),
                "metrics": run.metrics,
                "outcome": run.outcome,
                "wall_s": run.wall_s,
            })
        })
        .collect();
    let rankings: Vec<Value> = r
        .study
        .iter()
        .map(|s| {
            json!({
                "experiment": s.experiment.name(),
                "readings": s.readings.label(),
                "estimator_rate": s.readings.estimator_rate,
                "slope_rule": s.readings.slope_rule,
                "onset": s.readings.onset,
                "iae_total": s.iae_total.iter().zip(ControllerConfig::PAPER_IDS).map(|(v, c)| (c.to_string(), json!(v))).collect::<serde_json::Map<_, _>>(),
                "ranking": s.ranking().iter().map(|&i| ControllerConfig::PAPER_IDS[i]).collect::<Vec<_>>(),
                "matches_paper": s.ranking() == paper::paper_ranking(s.experiment),
            })
        })
        .collect();
    let paper: serde_json::Map<String, Value> = Experiment::ALL
        .iter()
        .map(|&e| {
            let t = paper::table(e);
            (
                e.name().to_string(),
                json!({
                    "source": t.source,
                    "controllers": ControllerConfig::PAPER_IDS,
                    "iae": t.iae,
                    "itae": t.itae,
                    "ranking": paper::paper_ranking(e).iter().map(|&i| ControllerConfig::PAPER_IDS[i]).collect::<Vec<_>>(),
                }),
            )
        })
        .collect();
    json!({ "runs": runs, "rankings": rankings, "paper": paper, "wall_s": r.wall_s })
}

/// Writes a trajectory as CSV (one row per logged sample).
pub fn write_csv(path: &Path, tr: &Trajectory) -> Result<(), Error> {
    let mut s = String::from("t");
    for name in ["q", "qd", "q_ref", "qd_ref", "e", "s", "u", "k", "lam", "d_est"] {
        for j in 1..=3 {
            let _ = write!(s, ",{name}{j}");
        }
    }
    s.push('\n');
    for i in 0..tr.len() {
        let _ = write!(s, "{}", tr.t[i]);
        for col in [&tr.q, &tr.qd, &tr.q_ref, &tr.qd_ref, &tr.e, &tr.s, &tr.u, &tr.k, &tr.lam, &tr.d_est] {
            for v in col[i] {
                let _ = write!(s, ",{v}");
            }
        }
        s.push('\n');
    }
    std::fs::write(path, s).map_err(|source| Error::Io { path: path.display().to_string(), source })
}
