//! The `rafsmc` command line: `run` one scenario, `reproduce` the paper's tables.
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use rafsmc::core::control::EstimatorRate;
use rafsmc::core::fuzzy::SlopeRule;
use rafsmc::core::{Error as CoreError, InitialState, OnsetMode, Outcome, Scenario};
use rafsmc::readings::Readings;
use rafsmc::{reproduce, scenario_io, Error};

#[derive(Parser)]
#[command(name = "rafsmc", version, about = "Robust adaptive fuzzy sliding-mode control of a 3-DOF arm")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run one scenario (a TOML/JSON file, or a paper experiment) and print its metrics.
    Run {
        /// Scenario file (TOML, or JSON by extension).
        scenario: Option<PathBuf>,
        /// Paper experiment: tracking | pick-and-place.
        #[arg(long, conflicts_with = "scenario")]
        experiment: Option<String>,
        /// Controller id: smc | fsmc | rasmc | rafsmc-k | rafsmc-lambda | rafsmc-k-lambda | ctc.
        #[arg(long, conflicts_with = "scenario")]
        controller: Option<String>,
        #[command(flatten)]
        overrides: Overrides,
        /// Write the run (scenario, outcome, metrics) as JSON to this file.
        #[arg(long)]
        json: Option<PathBuf>,
        /// Write the logged trajectory as CSV to this file.
        #[arg(long)]
        csv: Option<PathBuf>,
        /// Log the run to this MCAP file (open it in Foxglove with foxglove/rafsmc.json).
        #[arg(long)]
        log: Option<PathBuf>,
    },
    /// Re-run the Scenario stored in an MCAP log and check every logged sample is reproduced bit for bit.
    Replay {
        /// The log.
        file: PathBuf,
    },
    /// Run the paper's twelve runs, print Tables 2 and 3 beside the paper's, and rank the six laws
    /// under every combination of the readings that matter.
    Reproduce {
        /// Directory for one MCAP log per run and the paper's figures (SVG).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Write the whole report as JSON to this file.
        #[arg(long)]
        json: Option<PathBuf>,
        /// Skip the readings study (only the twelve default runs).
        #[arg(long)]
        no_study: bool,
    },
}

/// Readings and settings that override the scenario (file or paper run).
#[derive(clap::Args, Default)]
struct Overrides {
    /// Estimator rate Γ: inverse-g (1/G, as printed) | g.
    #[arg(long)]
    estimator_rate: Option<String>,
    /// Λ supervisor rule: shrink | grow.
    #[arg(long)]
    slope_rule: Option<String>,
    /// Onset mode of the uncertainty: event | step.
    #[arg(long)]
    onset: Option<String>,
    /// Pick-and-place reference offset [rad] (e.g. -1.5707963267948966).
    #[arg(long, allow_hyphen_values = true)]
    offset: Option<f64>,
    /// Initial state: reference | zero.
    #[arg(long)]
    initial: Option<String>,
    /// Control period `[s]`.
    #[arg(long, allow_hyphen_values = true)]
    dt: Option<f64>,
    /// RK4 substeps per control period.
    #[arg(long)]
    substeps: Option<u32>,
    /// Run length `[s]`.
    #[arg(long, allow_hyphen_values = true)]
    duration: Option<f64>,
}

impl Overrides {
    fn apply(&self, s: &mut Scenario) -> Result<(), Error> {
        let readings = Readings {
            estimator_rate: self.estimator_rate.as_deref().map(EstimatorRate::from_name).transpose()?,
            slope_rule: self.slope_rule.as_deref().map(SlopeRule::from_name).transpose()?,
            onset: match self.onset.as_deref() {
                None => None,
                Some("event") => Some(OnsetMode::Event),
                Some("step") => Some(OnsetMode::Step),
                Some(o) => return Err(CoreError::unknown("onset", o, "event|step").into()),
            },
            offset: self.offset,
            initial: match self.initial.as_deref() {
                None => None,
                Some("reference") => Some(InitialState::Reference {}),
                Some("zero") => Some(InitialState::Zero {}),
                Some(o) => return Err(CoreError::unknown("initial", o, "reference|zero").into()),
            },
        };
        readings.apply(s);
        if let Some(dt) = self.dt {
            s.sim.dt = dt;
        }
        if let Some(n) = self.substeps {
            s.sim.substeps = n;
        }
        if let Some(d) = self.duration {
            s.sim.duration = d;
        }
        s.validate()?;
        Ok(())
    }
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

fn write_file(path: &Path, text: &str) -> Result<(), Error> {
    std::fs::write(path, text).map_err(|source| Error::Io { path: path.display().to_string(), source })
}

fn run(cli: Cli) -> Result<ExitCode, Error> {
    match cli.command {
        Command::Run { scenario, experiment, controller, overrides, json, csv, log } => {
            let mut sc = match scenario {
                Some(path) => scenario_io::read(&path)?,
                None => Scenario::paper(
                    experiment.as_deref().unwrap_or("tracking"),
                    controller.as_deref().unwrap_or("rafsmc-k-lambda"),
                )?,
            };
            overrides.apply(&mut sc)?;
            if let Some(w) = sc.stability_warning() {
                eprintln!("warning: {w}");
            }
            let run = match &log {
                Some(path) => {
                    let t0 = std::time::Instant::now();
                    let r = rafsmc::log::run_logged(&sc, path)?;
                    reproduce::RunReport {
                        scenario: sc.clone(),
                        metrics: r.metrics,
                        outcome: r.outcome,
                        wall_s: t0.elapsed().as_secs_f64(),
                        trajectory: Some(r.trajectory),
                    }
                }
                None => {
                    reproduce::run_all(std::slice::from_ref(&sc), csv.is_some(), None, &|_, _| ())?.remove(0)
                }
            };
            let m = &run.metrics;
            println!(
                "controller {}  steps {}  wall {:.3} s  outcome {:?}",
                sc.controller.id(),
                sc.sim.n_steps(),
                run.wall_s,
                run.outcome
            );
            println!("{:<12} {:>14} {:>14} {:>14}", "index", "joint 1", "joint 2", "joint 3");
            let rows: [(&str, [f64; 3]); 8] = [
                ("IAE", m.iae),
                ("ITAE", m.itae),
                ("IAE sum", m.iae_sum),
                ("ITAE sum", m.itae_sum),
                ("ISE", m.ise),
                ("max |e|", m.max_abs_e),
                ("RMS u", m.rms_u),
                ("chattering", m.chattering),
            ];
            for (name, v) in rows {
                println!("{name:<12} {:>14.6e} {:>14.6e} {:>14.6e}", v[0], v[1], v[2]);
            }
            if let Some(path) = json {
                let obj = serde_json::json!({
                    "scenario": scenario_io::to_json(&sc),
                    "controller": sc.controller.id(),
                    "outcome": run.outcome,
                    "metrics": m,
                    "wall_s": run.wall_s,
                });
                write_file(&path, &serde_json::to_string_pretty(&obj).expect("JSON value serialises"))?;
            }
            if let (Some(path), Some(tr)) = (csv, &run.trajectory) {
                reproduce::write_csv(&path, tr)?;
            }
            Ok(if matches!(run.outcome, Outcome::Diverged { .. }) {
                ExitCode::from(1)
            } else {
                ExitCode::SUCCESS
            })
        }
        Command::Reproduce { out, json, no_study } => {
            if let Some(dir) = &out {
                std::fs::create_dir_all(dir)
                    .map_err(|source| Error::Io { path: dir.display().to_string(), source })?;
            }
            let opts = reproduce::Options { no_study, record: out.is_some(), log_dir: out.clone() };
            let progress = |k: usize, n: usize| {
                if k == n || k.is_multiple_of(4) {
                    eprint!("\rreproduce: {k}/{n} runs");
                }
            };
            let report = reproduce::reproduce(&opts, &progress)?;
            eprintln!();
            print!("{}", reproduce::format_report(&report));
            if let Some(dir) = out {
                let figures = rafsmc::figures::write_all(&dir, &report.runs)?;
                eprintln!(
                    "wrote {} MCAP logs and {} SVG figures to {}",
                    report.runs.len(),
                    figures.len(),
                    dir.display()
                );
            }
            if let Some(path) = json {
                let text =
                    serde_json::to_string_pretty(&reproduce::report_json(&report)).expect("JSON serialises");
                write_file(&path, &text)?;
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Replay { file } => {
            let r = rafsmc::log::replay(&file)?;
            match r.mismatch {
                None => {
                    println!(
                        "{}: {} samples and {} transforms reproduced bit for bit",
                        file.display(),
                        r.samples,
                        r.transforms
                    );
                    Ok(ExitCode::SUCCESS)
                }
                Some(m) => {
                    println!(
                        "{}: MISMATCH on {} at t = {} s, field {}: logged {:e}, replayed {:e}",
                        file.display(),
                        m.topic,
                        m.t,
                        m.field,
                        m.logged,
                        m.replayed
                    );
                    Ok(ExitCode::from(1))
                }
            }
        }
    }
}
