//! Fuzzy systems from files in the loop (core `control::fuzzy_source`, `rafsmc::scenario_io`):
//! the paper's systems written to `.fll` and read back reproduce Tables 2–3 bit for bit; a
//! general system runs in both loops alike; a stored scenario holds the definition, not the path.
use rafsmc::batch::run_batch;
use rafsmc::core::control::FuzzySource;
use rafsmc::core::fuzzy::general::{fll, FuzzyEngine, Profile};
use rafsmc::core::fuzzy::PaperSystem;
use rafsmc::core::{ControllerConfig, Error as CoreError, Experiment, Scenario};
use rafsmc::scenario_io;

fn fll_of(p: &PaperSystem) -> String {
    fll::write(&FuzzyEngine::from_two_input("paper", p, Profile::Fuzzylite).unwrap()).unwrap()
}

fn inline(text: String) -> Option<FuzzySource> {
    Some(FuzzySource { fll: Some(text), ..Default::default() })
}

/// The paper's law `id` with its fuzzy systems given as `.fll` text.
fn from_files(exp: Experiment, id: &str) -> ControllerConfig {
    let mut c = ControllerConfig::paper(exp, id).unwrap();
    match &mut c {
        ControllerConfig::Fsmc { fuzzy, .. } => *fuzzy = inline(fll_of(&PaperSystem::fsmc())),
        ControllerConfig::RafsmcK { gain_range, gain_tuner, .. } => {
            *gain_tuner = inline(fll_of(&PaperSystem::gain_tuner(gain_range[0], gain_range[1]).unwrap()));
            *gain_range = [1.0, 2.0]; // unused once the system is given
        }
        ControllerConfig::RafsmcLambda { slope_range, slope_rule, slope_tuner, .. } => {
            *slope_tuner = inline(fll_of(
                &PaperSystem::slope_tuner(slope_range[0], slope_range[1], *slope_rule).unwrap(),
            ));
            *slope_range = [1.0, 2.0];
        }
        ControllerConfig::RafsmcKLambda {
            gain_range,
            slope_range,
            slope_rule,
            gain_tuner,
            slope_tuner,
            ..
        } => {
            *gain_tuner = inline(fll_of(&PaperSystem::gain_tuner(gain_range[0], gain_range[1]).unwrap()));
            *slope_tuner = inline(fll_of(
                &PaperSystem::slope_tuner(slope_range[0], slope_range[1], *slope_rule).unwrap(),
            ));
        }
        _ => unreachable!(),
    }
    c
}

#[test]
fn the_papers_systems_through_fll_reproduce_tables_2_and_3_bit_for_bit() {
    for exp in Experiment::ALL {
        for id in ["fsmc", "rafsmc-k", "rafsmc-lambda", "rafsmc-k-lambda"] {
            let plain =
                Scenario::paper_for(exp, ControllerConfig::paper(exp, id).unwrap()).build().unwrap().run();
            let own = Scenario::paper_for(exp, from_files(exp, id)).build().unwrap().run();
            let bits = |m: &rafsmc::core::Metrics| format!("{:?}", serde_json::to_value(m).unwrap());
            assert_eq!(bits(&own.metrics), bits(&plain.metrics), "{} {id}", exp.name());
            assert_eq!(own.metrics.iae.map(f64::to_bits), plain.metrics.iae.map(f64::to_bits));
            assert_eq!(
                own.trajectory.u.last().map(|u| u.map(f64::to_bits)),
                plain.trajectory.u.last().map(|u| u.map(f64::to_bits))
            );
        }
    }
}

/// A K supervisor that is not of the paper's shape: Gaussian terms, Centroid, a hedge.
const GAIN_FLL: &str = "Engine: k\nInputVariable: e\n  range: -0.05 0.05\n  term: small Gaussian 0 0.01\n  term: big Ramp 0.005 0.05\n  term: bigneg Ramp -0.005 -0.05\n\
InputVariable: ed\n  range: -0.05 0.05\n  term: small Gaussian 0 0.02\nOutputVariable: k\n  range: 5000 15000\n  aggregation: Maximum\n  \
defuzzifier: Centroid 101\n  default: 5000\n  term: low Triangle 5000 5000 10000\n  term: high Triangle 10000 15000 15000\n\
RuleBlock:\n  conjunction: Minimum\n  disjunction: Maximum\n  implication: Minimum\n  \
rule: if e is small and ed is very small then k is low\n  rule: if e is big or e is bigneg then k is high\n";

#[test]
fn a_general_system_runs_in_the_loop_and_in_lanes_alike() {
    let mut c = ControllerConfig::paper(Experiment::Tracking, "rafsmc-k").unwrap();
    if let ControllerConfig::RafsmcK { gain_tuner, .. } = &mut c {
        *gain_tuner = inline(GAIN_FLL.into());
    }
    let mut s = Scenario::paper_for(Experiment::Tracking, c);
    s.sim.duration = 0.3;
    let own = s.clone().build().unwrap().run();
    let plain = {
        let mut p = Scenario::paper("tracking", "rafsmc-k").unwrap();
        p.sim.duration = 0.3;
        p.build().unwrap().run()
    };
    assert_ne!(own.metrics.iae, plain.metrics.iae);
    assert!(own.trajectory.k.iter().all(|k| k.iter().all(|&v| (5000.0..=15000.0).contains(&v))));
    // The lane loop gives the same bits (K supervisors evaluated lane by lane).
    let mut sims: Vec<_> = (0..5).map(|_| s.clone().build().unwrap()).collect();
    run_batch(&mut sims, |_, _| {});
    for sim in &sims {
        assert_eq!(sim.metrics().iae.map(f64::to_bits), own.metrics.iae.map(f64::to_bits));
    }
}

#[test]
fn files_are_read_relative_to_the_scenario_and_stored_as_text() {
    let dir = std::env::temp_dir().join(format!("rafsmc-fuzzy-loop-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("k.fll"), GAIN_FLL).unwrap();
    std::fs::write(dir.join("fsmc.fll"), fll_of(&PaperSystem::fsmc())).unwrap();
    let toml =
        "[controller]\nkind = \"rafsmc-k\"\ngain_tuner = { file = \"k.fll\" }\n[sim]\nduration = 0.01\n";
    std::fs::write(dir.join("s.toml"), toml).unwrap();
    let s = scenario_io::read(&dir.join("s.toml")).unwrap();
    let json = scenario_io::to_json(&s).to_string();
    assert!(json.contains("\"fll\":\"Engine: k") && !json.contains("k.fll"), "{json}");
    // The stored form reads back without the file.
    let back = scenario_io::from_json(&json).unwrap();
    assert_eq!(back, s);
    let run = back.build().unwrap().run();
    assert_eq!((run.outcome, run.trajectory.len()), (rafsmc::core::Outcome::Completed, 11));
    // Errors: a missing file names it; a system of the wrong size names the field.
    let e = scenario_io::read_fuzzy_files(
        &mut scenario_with(ControllerConfig::paper(Experiment::Tracking, "fsmc").unwrap(), "nope.fll"),
        &dir,
    )
    .unwrap_err();
    assert!(e.to_string().contains("nope.fll"), "{e}");
    let three =
        GAIN_FLL.replace("RuleBlock:", "InputVariable: z\n  range: 0 1\n  term: a Ramp 0 1\nRuleBlock:");
    let mut c = ControllerConfig::paper(Experiment::Tracking, "rafsmc-k").unwrap();
    if let ControllerConfig::RafsmcK { gain_tuner, .. } = &mut c {
        *gain_tuner = inline(three);
    }
    let e = Scenario::paper_for(Experiment::Tracking, c).build().unwrap_err();
    assert_eq!(e, CoreError::SizeMismatch { field: "controller.gain_tuner", expected: 2, found: 3 });
    // A file the core was never given the text of is an error naming the field.
    let mut c = ControllerConfig::paper(Experiment::Tracking, "fsmc").unwrap();
    if let ControllerConfig::Fsmc { fuzzy, .. } = &mut c {
        *fuzzy = Some(FuzzySource { file: Some("fsmc.fll".into()), ..Default::default() });
    }
    let e = Scenario::paper_for(Experiment::Tracking, c).build().unwrap_err();
    assert!(e.to_string().contains("controller.fuzzy"), "{e}");
    // Bad text: the error gives the line and column inside it.
    let mut c = ControllerConfig::paper(Experiment::Tracking, "rafsmc-k").unwrap();
    if let ControllerConfig::RafsmcK { gain_tuner, .. } = &mut c {
        *gain_tuner = inline(GAIN_FLL.replace("Gaussian 0 0.01", "Gauss 0 0.01"));
    }
    let e = Scenario::paper_for(Experiment::Tracking, c).build().unwrap_err();
    assert!(e.to_string().starts_with("line 4, column 15: controller.gain_tuner: unknown term type"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

fn scenario_with(mut c: ControllerConfig, file: &str) -> Scenario {
    if let ControllerConfig::Fsmc { fuzzy, .. } = &mut c {
        *fuzzy = Some(FuzzySource { file: Some(file.into()), ..Default::default() });
    }
    Scenario::paper_for(Experiment::Tracking, c)
}

/// A run whose K supervisor came from a file is logged with the system's text and replays bit
/// for bit without the file.
#[test]
fn a_logged_run_with_a_file_system_replays_without_the_file() {
    let dir = std::env::temp_dir().join(format!("rafsmc-fuzzy-log-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("k.fll"), GAIN_FLL).unwrap();
    std::fs::write(
        dir.join("s.toml"),
        "[controller]\nkind = \"rafsmc-k\"\ngain_tuner = { file = \"k.fll\" }\n[sim]\nduration = 0.05\n",
    )
    .unwrap();
    let s = scenario_io::read(&dir.join("s.toml")).unwrap();
    let log = dir.join("run.mcap");
    rafsmc::log::run_logged(&s, &log).unwrap();
    std::fs::remove_file(dir.join("k.fll")).unwrap();
    let r = rafsmc::log::replay(&log).unwrap();
    assert_eq!((r.samples, r.mismatch), (51, None));
    let _ = std::fs::remove_dir_all(&dir);
}

/// The `table` form (the paper's shape by numbers, tunable field by field) with the paper's
/// centres gives the paper's runs bit for bit; other centres change the run; bad numbers name the field.
#[test]
fn a_table_by_numbers_is_the_papers_supervisor_and_names_its_fields() {
    use rafsmc::core::control::TableSource;
    let exp = Experiment::Tracking;
    let mut c = ControllerConfig::paper(exp, "rafsmc-k-lambda").unwrap();
    let (gr, sr, rule) = match &c {
        ControllerConfig::RafsmcKLambda { gain_range, slope_range, slope_rule, .. } => {
            (*gain_range, *slope_range, *slope_rule)
        }
        _ => unreachable!(),
    };
    let centres = |p: PaperSystem| -> [f64; 7] { *p.output().centres() };
    let table = |cs: [f64; 7]| {
        Some(FuzzySource {
            table: Some(TableSource { inputs: [[-0.05, 0.05]; 2], centres: cs, rules: None }),
            ..Default::default()
        })
    };
    if let ControllerConfig::RafsmcKLambda { gain_tuner, slope_tuner, .. } = &mut c {
        *gain_tuner = table(centres(PaperSystem::gain_tuner(gr[0], gr[1]).unwrap()));
        *slope_tuner = table(centres(PaperSystem::slope_tuner(sr[0], sr[1], rule).unwrap()));
    }
    let mut s = Scenario::paper_for(exp, c.clone());
    s.sim.duration = 1.0;
    let mut plain = Scenario::paper(exp.name(), "rafsmc-k-lambda").unwrap();
    plain.sim.duration = 1.0;
    let (a, b) = (s.build().unwrap().run(), plain.build().unwrap().run());
    assert_eq!(a.metrics.iae.map(f64::to_bits), b.metrics.iae.map(f64::to_bits));
    // Through TOML, as a study writes it.
    let toml = scenario_io::to_toml(&s);
    assert!(toml.contains("centres = ["), "{toml}");
    assert_eq!(scenario_io::from_toml(&toml).unwrap(), s);
    // Other centres: another run.
    if let ControllerConfig::RafsmcKLambda { gain_tuner: Some(g), .. } = &mut s.controller {
        g.table.as_mut().unwrap().centres[0] *= 2.0; // K at zero error
    }
    assert_ne!(s.build().unwrap().run().metrics.iae, a.metrics.iae);
    // Bad numbers name the field.
    if let ControllerConfig::RafsmcKLambda { gain_tuner: Some(g), .. } = &mut s.controller {
        g.table.as_mut().unwrap().inputs[0] = [0.05, -0.05];
    }
    let e = s.build().unwrap_err();
    assert!(e.to_string().contains("controller.gain_tuner"), "{e}");
}

#[test]
fn files_a_scenario_names_are_read_only_if_regular_and_small() {
    // Untrusted scenario files may name a device (never ends), a directory, or a huge file.
    let dir = std::env::temp_dir().join(format!("rafsmc-fuzzy-bounds-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("sub.fll")).unwrap();
    let huge = dir.join("huge.fll");
    let f = std::fs::File::create(&huge).unwrap();
    f.set_len(rafsmc::files::MAX_TEXT_FILE_BYTES + 1).unwrap(); // sparse: nothing is written
    let _ = std::fs::remove_file(dir.join("zero.fll"));
    std::os::unix::fs::symlink("/dev/zero", dir.join("zero.fll")).unwrap();
    for (name, says) in [
        ("zero.fll", "not a regular file"),
        ("sub.fll", "a directory"),
        ("huge.fll", "more than the limit of 16777216"),
    ] {
        let toml = format!(
            "[controller]\nkind = \"rafsmc-k\"\ngain_tuner = {{ file = \"{name}\" }}\n[sim]\nduration = 0.01\n"
        );
        std::fs::write(dir.join("s.toml"), toml).unwrap();
        let e = scenario_io::read(&dir.join("s.toml")).unwrap_err().to_string();
        assert!(e.contains(name) && e.contains(says), "{name}: {e}");
    }
    // The scenario file itself, likewise.
    let e = scenario_io::read(std::path::Path::new("/dev/zero")).unwrap_err().to_string();
    assert!(e.contains("/dev/zero") && e.contains("not a regular file"), "{e}");
    let e = rafsmc::log::read_log(std::path::Path::new("/dev/zero")).unwrap_err().to_string();
    assert!(e.contains("not a regular file"), "{e}");
    // A scenario file's parse and validation errors name it.
    std::fs::write(dir.join("bad.toml"), "[sim]\ndt = -1\n").unwrap();
    let e = scenario_io::read(&dir.join("bad.toml")).unwrap_err().to_string();
    assert!(e.contains("bad.toml") && e.contains("dt"), "{e}");
}

#[test]
fn a_sample_table_larger_than_its_bound_is_refused_before_it_is_allocated() {
    // Resolution 10^6 (the largest allowed) on 16 terms: 17 million samples, over 2^24.
    let terms: String = (0..16).map(|i| format!("  term: t{i} Triangle {i} {} {}\n", i + 1, i + 2)).collect();
    let text = |r: u32| {
        format!(
            "Engine: big\nInputVariable: x\n  range: 0 1\n  term: a Ramp 0 1\nOutputVariable: y\n  range: 0 18\n  \
             aggregation: Maximum\n  defuzzifier: Centroid {r}\n{terms}RuleBlock: b\n  conjunction: Minimum\n  \
             implication: Minimum\n  rule: if x is a then y is t3\n"
        )
    };
    let e = rafsmc::fuzzy_file::read_text(
        &text(1_000_000),
        rafsmc::fuzzy_file::Format::Fll,
        "big.fll",
        Profile::Fuzzylite,
        None,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("16777216"), "{e}");
    // A tenth of it loads.
    assert!(rafsmc::fuzzy_file::read_text(
        &text(100_000),
        rafsmc::fuzzy_file::Format::Fll,
        "ok.fll",
        Profile::Fuzzylite,
        None
    )
    .is_ok());
}
