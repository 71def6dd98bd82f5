//! The `rafsmc` command line: run one scenario (more commands arrive with later features).
use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use rafsmc::core::{Outcome, Scenario};
use rafsmc::scenario_io;

#[derive(Parser)]
#[command(
    name = "rafsmc",
    version,
    about = "Robust adaptive fuzzy sliding-mode control of a 3-DOF arm"
)]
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
        /// Controller id.
        #[arg(long, conflicts_with = "scenario")]
        controller: Option<String>,
        /// Write the run (scenario, outcome, metrics) as JSON to this file.
        #[arg(long)]
        json: Option<PathBuf>,
    },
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

fn run(cli: Cli) -> Result<ExitCode, rafsmc::Error> {
    match cli.command {
        Command::Run {
            scenario,
            experiment,
            controller,
            json,
        } => {
            let sc = match scenario {
                Some(path) => scenario_io::read(&path)?,
                None => Scenario::paper(
                    experiment.as_deref().unwrap_or("tracking"),
                    controller.as_deref().unwrap_or("ctc"),
                )?,
            };
            let mut sim = sc.build()?;
            let t0 = std::time::Instant::now();
            let res = sim.run();
            let wall = t0.elapsed().as_secs_f64();
            let m = &res.metrics;
            println!(
                "controller {}  steps {}  wall {:.3} s  outcome {:?}",
                sc.controller.id(),
                sim.n_steps(),
                wall,
                res.outcome
            );
            println!(
                "{:<12} {:>14} {:>14} {:>14}",
                "index", "joint 1", "joint 2", "joint 3"
            );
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
                    "outcome": res.outcome,
                    "metrics": m,
                    "wall_s": wall,
                });
                let text = serde_json::to_string_pretty(&obj).expect("JSON value serialises");
                std::fs::write(&path, text).map_err(|source| rafsmc::Error::Io {
                    path: path.display().to_string(),
                    source,
                })?;
            }
            Ok(if matches!(res.outcome, Outcome::Diverged { .. }) {
                ExitCode::from(1)
            } else {
                ExitCode::SUCCESS
            })
        }
    }
}
