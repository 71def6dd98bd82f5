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
        /// Log the run to this MCAP file (open it in Foxglove with foxglove/rafsmc.json). Ctrl-C or
        /// SIGTERM end the run with a complete log (exit code 130 / 143).
        #[arg(long)]
        log: Option<PathBuf>,
        /// Simulated time per log chunk `[s]`: a crash loses at most this much of the log.
        #[arg(long, default_value_t = rafsmc::log::DEFAULT_CHUNK_SECONDS)]
        chunk_seconds: f64,
        /// Serve the run live to Foxglove (WebSocket, "Open connection") on HOST:PORT while it runs.
        #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = "127.0.0.1:8765")]
        live: Option<String>,
        /// Pace the run: simulated seconds per wall-clock second (default 1 = real time with
        /// --live, unpaced otherwise; 0.1 = ten times slower than real time).
        #[arg(long)]
        rate: Option<f64>,
    },
    /// Write a valid MCAP file from a truncated or damaged log (everything up to its last whole chunk).
    Recover {
        /// The damaged log.
        input: PathBuf,
        /// The file to write.
        output: PathBuf,
    },
    /// Run a Monte-Carlo study from a TOML/JSON file (rafsmc_rs.study in Python: needs the wheel
    /// installed in $RAFSMC_PYTHON, default python3); writes report.json, runs.csv, iae.png.
    Study {
        /// The study file (see `python -m rafsmc_rs.study_cli --help` and the README).
        file: PathBuf,
        /// Output directory.
        #[arg(long, default_value = "study-out")]
        out: PathBuf,
    },
    /// Fuzzy systems as files: evaluate a `.fll` / `.fis` system, or convert between the formats.
    Fuzzy {
        #[command(subcommand)]
        command: FuzzyCommand,
    },
    /// Read a URDF arm: print its chain (joints, kinds, axes, masses, limits) and its mass matrix
    /// at q = 0, or what is wrong with the file.
    Arm {
        /// The URDF file (expand xacro files first).
        file: PathBuf,
        /// The link where the chain ends (default: where the moving joints end).
        #[arg(long)]
        tip: Option<String>,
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

#[derive(Subcommand)]
enum FuzzyCommand {
    /// Evaluate a system on a grid over its input ranges (default, 11 points per input) or on the
    /// rows of a CSV file (one column per input, an optional header); prints CSV (inputs, then
    /// outputs) or writes it to --csv.
    Eval {
        /// The system (`.fll` or `.fis`).
        file: PathBuf,
        /// Points per input on the grid (both ends included).
        #[arg(long, conflicts_with = "input")]
        grid: Option<usize>,
        /// Input rows (CSV, comma-separated).
        #[arg(long)]
        input: Option<PathBuf>,
        /// Write the CSV here instead of standard output.
        #[arg(long)]
        csv: Option<PathBuf>,
        /// Numeric profile: fuzzylite | matlab.
        #[arg(long, default_value = "fuzzylite")]
        profile: String,
        /// Resolution of every integral defuzzifier (replaces the file's).
        #[arg(long)]
        resolution: Option<u32>,
    },
    /// Convert IN to OUT (formats by extension, `.fll` / `.fis`); refuses what OUT's format
    /// cannot express.
    Convert {
        /// The system to read.
        input: PathBuf,
        /// The file to write.
        output: PathBuf,
    },
}

fn fuzzy(cmd: FuzzyCommand) -> Result<ExitCode, Error> {
    use rafsmc::core::fuzzy::general::Profile;
    use rafsmc::fuzzy_file;
    match cmd {
        FuzzyCommand::Convert { input, output } => {
            let loaded = fuzzy_file::read_file(&input, Profile::Fuzzylite, None)?;
            for w in &loaded.warnings {
                eprintln!("warning: {}: {w}", input.display());
            }
            fuzzy_file::write_file(&loaded.system, &output)?;
            Ok(ExitCode::SUCCESS)
        }
        FuzzyCommand::Eval { file, grid, input, csv, profile, resolution } => {
            let loaded = fuzzy_file::read_file(&file, Profile::from_name(&profile)?, resolution)?;
            for w in &loaded.warnings {
                eprintln!("warning: {}: {w}", file.display());
            }
            let mut ev = fuzzy_file::Evaluator::new(loaded.system);
            let sys = ev.system();
            let ni = sys.n_inputs();
            let mut header: Vec<String> = sys.inputs().iter().map(|v| v.name.to_string()).collect();
            header.extend(sys.outputs().iter().map(|v| v.name.to_string()));
            let x: Vec<f64> = match input {
                Some(path) => read_rows(&path, ni)?,
                None => {
                    let n = grid.unwrap_or(11);
                    if n < 2 {
                        return Err(CoreError::invalid("fuzzy.grid", n as f64, "must be >= 2").into());
                    }
                    let points = n.checked_pow(ni as u32).filter(|&p| p <= 10_000_000).ok_or_else(|| {
                        Error::from(CoreError::invalid(
                            "fuzzy.grid",
                            n as f64,
                            "the grid would exceed 10 million points",
                        ))
                    })?;
                    let axes: Vec<Vec<f64>> = sys
                        .inputs()
                        .iter()
                        .map(|v| {
                            (0..n)
                                .map(|k| {
                                    if k + 1 == n {
                                        v.max
                                    } else {
                                        v.min + (v.max - v.min) * k as f64 / (n - 1) as f64
                                    }
                                })
                                .collect()
                        })
                        .collect();
                    let mut x = Vec::with_capacity(points * ni);
                    for p in 0..points {
                        let mut rest = p;
                        // The last input varies fastest.
                        let mut row = vec![0.0; ni];
                        for i in (0..ni).rev() {
                            row[i] = axes[i][rest % n];
                            rest /= n;
                        }
                        x.extend(row);
                    }
                    x
                }
            };
            let y = ev.evaluate_many(&x, ni)?;
            let no = ev.system().n_outputs();
            let mut out = header.join(",");
            out.push('\n');
            for (xi, yi) in x.chunks_exact(ni).zip(y.chunks_exact(no)) {
                let cells: Vec<String> = xi.iter().chain(yi).map(|v| format!("{v}")).collect();
                out.push_str(&cells.join(","));
                out.push('\n');
            }
            match csv {
                Some(path) => write_file(&path, &out)?,
                None => print!("{out}"),
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}

/// Rows of `ni` numbers from a CSV file; a first line that does not parse is a header.
fn read_rows(path: &Path, ni: usize) -> Result<Vec<f64>, Error> {
    // A CSV of inputs may be large (a million rows is 30 MB): any size, but a regular file.
    let text = rafsmc::files::read_text(path, None)?;
    let mut x = Vec::new();
    for (k, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let cells: Result<Vec<f64>, _> = line.split(',').map(|c| c.trim().parse::<f64>()).collect();
        match cells {
            Ok(v) if v.len() == ni => x.extend(v),
            Ok(v) => {
                return Err(Error::Fuzzy {
                    path: path.display().to_string(),
                    line: k as u32 + 1,
                    column: 1,
                    message: format!("expected {ni} values (one per input), found {}", v.len()),
                })
            }
            Err(_) if k == 0 => {}
            Err(e) => {
                return Err(Error::Fuzzy {
                    path: path.display().to_string(),
                    line: k as u32 + 1,
                    column: 1,
                    message: format!("expected numbers: {e}"),
                })
            }
        }
    }
    Ok(x)
}

fn main() -> ExitCode {
    let stop = rafsmc::Interrupt::new();
    match run(Cli::parse(), &stop) {
        Ok(code) => code,
        Err(Error::Interrupted { signal }) => {
            eprintln!("interrupted by {signal}");
            ExitCode::from(stop.exit_code().unwrap_or(130))
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

fn write_file(path: &Path, text: &str) -> Result<(), Error> {
    std::fs::write(path, text).map_err(|source| Error::Io { path: path.display().to_string(), source })
}

fn run(cli: Cli, stop: &rafsmc::Interrupt) -> Result<ExitCode, Error> {
    match cli.command {
        Command::Run {
            scenario,
            experiment,
            controller,
            overrides,
            json,
            csv,
            log,
            chunk_seconds,
            live,
            rate,
        } => {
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
            let mut interrupted = None;
            let run = if log.is_some() || live.is_some() || rate.is_some() {
                // Signals now end the run cleanly instead of killing the process mid-chunk.
                stop.install_signal_handlers()?;
                let opts = rafsmc::log::RecordOptions {
                    log: log.clone(),
                    chunk_seconds,
                    keep_trajectory: csv.is_some(),
                    interrupt: Some(stop.clone()),
                    rate,
                    live: live.clone(),
                };
                if let Some(addr) = &live {
                    eprintln!("live view on ws://{addr} (Foxglove: Open connection → Foxglove WebSocket)");
                }
                let t0 = std::time::Instant::now();
                let r = rafsmc::log::run_recorded(&sc, &opts)?;
                interrupted = r.interrupted;
                reproduce::RunReport {
                    scenario: sc.clone(),
                    metrics: r.result.metrics,
                    outcome: r.result.outcome,
                    wall_s: t0.elapsed().as_secs_f64(),
                    trajectory: Some(r.result.trajectory),
                }
            } else {
                reproduce::run_all(std::slice::from_ref(&sc), csv.is_some(), None, None, &|_, _| ())?
                    .remove(0)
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
            if let Some(i) = interrupted {
                eprintln!("interrupted by {} at t = {} s; the log is complete up to there", i.signal, i.t);
                return Ok(ExitCode::from(stop.exit_code().unwrap_or(130)));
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
            if out.is_some() {
                // With logs to finish, a signal stops the runs cleanly (exit code 130 / 143).
                stop.install_signal_handlers()?;
            }
            let opts = reproduce::Options {
                no_study,
                record: out.is_some(),
                log_dir: out.clone(),
                interrupt: Some(stop.clone()),
            };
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
        Command::Recover { input, output } => {
            let r = rafsmc::log::recover(&input, &output)?;
            match &r.problem {
                Some(p) => eprintln!("warning: {}: {p}", input.display()),
                None => eprintln!("{}: the log was complete", input.display()),
            }
            println!(
                "{}: {} messages ({} samples, up to t = {} s) written as a valid MCAP file",
                output.display(),
                r.messages,
                r.samples,
                r.t_last
            );
            Ok(ExitCode::SUCCESS)
        }
        Command::Study { file, out } => {
            // The study engine is the Python package's (one implementation, the same draws as
            // `rafsmc_rs.study.monte_carlo`); this command runs it.
            let python = std::env::var_os("RAFSMC_PYTHON").unwrap_or_else(|| "python3".into());
            let status = std::process::Command::new(&python)
                .args(["-m", "rafsmc_rs.study_cli"])
                .arg(&file)
                .arg("--out")
                .arg(&out)
                .status();
            match status {
                Ok(s) if s.success() => Ok(ExitCode::SUCCESS),
                Ok(s) => Ok(ExitCode::from(s.code().map_or(2, |c| c.clamp(1, 255) as u8))),
                Err(e) => {
                    eprintln!(
                        "error: rafsmc study runs `{} -m rafsmc_rs.study_cli` (set RAFSMC_PYTHON to a Python with \
                         the rafsmc_rs wheel installed): {e}",
                        python.to_string_lossy()
                    );
                    Ok(ExitCode::from(2))
                }
            }
        }
        Command::Fuzzy { command } => fuzzy(command),
        Command::Arm { file, tip } => {
            let arm = rafsmc::arm::Arm::from_urdf_with(
                &file,
                &rafsmc::urdf::UrdfOptions { tip, ..Default::default() },
            )?;
            print!("{arm}");
            Ok(ExitCode::SUCCESS)
        }
        Command::Replay { file } => {
            let r = rafsmc::log::replay(&file)?;
            if let (Some(total), Some(rec)) = (r.prefix_of, &r.recovery) {
                eprintln!("warning: {}: {rec}; replaying that prefix of {total} samples", file.display());
            }
            match r.mismatch {
                None => {
                    let what = match r.prefix_of {
                        Some(total) => format!(" (the first {} of the run's {total} samples)", r.samples),
                        None => String::new(),
                    };
                    println!(
                        "{}: {} samples{what} and {} transforms reproduced bit for bit",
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
