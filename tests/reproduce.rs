//! `rafsmc reproduce` and the CLI (root `reproduce`, `paper`, `main`).
use std::process::Command;

use rafsmc::core::Experiment;
use rafsmc::paper;
use rafsmc::reproduce::{self, Options};

#[test]
fn paper_tables_are_the_printed_values() {
    assert_eq!(paper::TABLE_2.iae[0], [59.77, 46.33, 53.23]);
    assert_eq!(paper::TABLE_2.itae[5], [16.82, 13.94, 11.35]);
    assert_eq!(paper::TABLE_3.iae[5], [100.78, 101.76, 100.76]);
    // Table 3's ITAE is printed in units of 10³.
    assert_eq!(paper::TABLE_3.itae[0][0], 3656.5);
    // Both tables rank: RAFSMC-Kλ < RAFSMC-K < RAFSMC-λ < RASMC < FSMC < SMC.
    for e in Experiment::ALL {
        assert_eq!(paper::paper_ranking(e), [5, 3, 4, 2, 1, 0]);
    }
    assert!((paper::TABLE_2.iae_ratio()[5][0] - 8.31 / 59.77).abs() < 1e-15);
}

/// The twelve runs' metrics are the golden file's to the last bit (JSON numbers are printed
/// shortest-round-trip, so parsing them back gives the exact f64).
#[test]
fn paper_metrics_are_bit_identical_to_the_golden_file() {
    let golden: serde_json::Value =
        serde_json::from_str(include_str!("data/paper_metrics.json")).expect("valid golden JSON");
    let report = reproduce::reproduce(&Options { no_study: true, ..Options::default() }, &|_, _| ()).unwrap();
    let j = reproduce::report_json(&report);
    let runs = j["runs"].as_array().unwrap();
    let want = golden["runs"].as_array().unwrap();
    assert_eq!(runs.len(), want.len());
    for (got, want) in runs.iter().zip(want) {
        assert_eq!(got["experiment"], want["experiment"]);
        assert_eq!(got["controller"], want["controller"]);
        for (key, w) in want["metrics"].as_object().unwrap() {
            let g = &got["metrics"][key];
            for (i, (a, b)) in g.as_array().unwrap().iter().zip(w.as_array().unwrap()).enumerate() {
                let (a, b) = (a.as_f64().unwrap(), b.as_f64().unwrap());
                assert_eq!(
                    a.to_bits(),
                    b.to_bits(),
                    "{} / {} {key}[{i}]: {a:e} vs golden {b:e}",
                    want["experiment"],
                    want["controller"]
                );
            }
        }
    }
}

#[test]
fn reproduce_runs_the_twelve_and_reports_json() {
    let report = reproduce::reproduce(&Options { no_study: true, ..Options::default() }, &|_, _| ()).unwrap();
    assert_eq!(report.runs.len(), 12);
    assert_eq!(report.study.len(), 2);
    // Its wall time is measured in the benchmarks (benches/RESULTS.md), not asserted here.
    assert!(report.wall_s > 0.0);
    let j = reproduce::report_json(&report);
    let runs = j["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 12);
    assert_eq!(runs[0]["experiment"], "tracking");
    assert_eq!(runs[11]["experiment"], "pick-and-place");
    assert_eq!(runs[5]["controller"], "rafsmc-k-lambda");
    for key in ["iae", "itae", "iae_sum", "itae_sum", "ise", "max_abs_e", "rms_u", "chattering"] {
        assert_eq!(runs[3]["metrics"][key].as_array().unwrap().len(), 3, "{key}");
    }
    assert_eq!(runs[0]["scenario"]["controller"]["kind"], "smc");
    assert_eq!(j["rankings"].as_array().unwrap().len(), 2);
    assert_eq!(j["rankings"][0]["ranking"][0], "rafsmc-k-lambda");
    assert_eq!(j["paper"]["tracking"]["iae"][0][0], 59.77);
    // The text report has both tables and the ranking section.
    let text = reproduce::format_report(&report);
    assert!(text.contains("Table 2") && text.contains("Table 3") && text.contains("Ranking by total IAE"));
    // iae_sum on a 1 ms grid is ≈ 1000 × the integral for a smooth error.
    let m = &report.runs[2].metrics;
    assert!((m.iae_sum[0] / m.iae[0] - 1000.0).abs() < 5.0, "{} vs {}", m.iae_sum[0], m.iae[0]);
}

fn rafsmc() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rafsmc"))
}

#[test]
fn cli_run_accepts_every_reading_and_writes_json() {
    let dir = std::env::temp_dir().join(format!("rafsmc-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let json = dir.join("run.json");
    let out = rafsmc()
        .args([
            "run",
            "--experiment",
            "pick-and-place",
            "--controller",
            "rafsmc-lambda",
            "--estimator-rate",
            "g",
        ])
        .args([
            "--slope-rule",
            "grow",
            "--onset",
            "step",
            "--offset",
            "-1.5707963267948966",
            "--initial",
            "zero",
        ])
        .args(["--duration", "0.5", "--json"])
        .arg(&json)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let c = &v["scenario"]["controller"];
    assert_eq!(
        (c["kind"].as_str(), c["estimator_rate"].as_str(), c["slope_rule"].as_str()),
        (Some("rafsmc-lambda"), Some("g"), Some("grow"))
    );
    assert_eq!(v["scenario"]["uncertainty"]["onset"]["mode"], "step");
    assert_eq!(v["scenario"]["initial"]["kind"], "zero");
    assert_eq!(v["scenario"]["reference"]["offset"], -std::f64::consts::FRAC_PI_2);
    assert_eq!(v["metrics"]["iae"].as_array().unwrap().len(), 3);
    // A scenario file with the same content re-runs to the same metrics.
    let toml_path = dir.join("s.toml");
    let sc: rafsmc::core::Scenario = serde_json::from_value(v["scenario"].clone()).unwrap();
    std::fs::write(&toml_path, rafsmc::scenario_io::to_toml(&sc)).unwrap();
    let json2 = dir.join("run2.json");
    let out = rafsmc().arg("run").arg(&toml_path).arg("--json").arg(&json2).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v2: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json2).unwrap()).unwrap();
    assert_eq!(v["metrics"], v2["metrics"]);
}

#[test]
fn cli_errors_name_the_bad_value() {
    for (args, needle) in [
        (vec!["run", "--controller", "pid"], "pid"),
        (vec!["run", "--estimator-rate", "fast"], "estimator_rate"),
        (vec!["run", "--onset", "later"], "onset"),
        (vec!["run", "--dt", "-1"], "sim.dt"),
        (vec!["run", "--experiment", "juggling"], "juggling"),
    ] {
        let out = rafsmc().args(&args).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(needle), "{args:?}: {err}");
    }
}

#[test]
fn cli_reproduce_writes_one_log_per_run_and_the_json() {
    let dir = std::env::temp_dir().join(format!("rafsmc-repro-{}", std::process::id()));
    let json = dir.join("report.json");
    let out = rafsmc()
        .args(["reproduce", "--no-study", "--out"])
        .arg(&dir)
        .arg("--json")
        .arg(&json)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("Table 2") && stdout.contains("RAFSMC-Kλ"));
    let mut logs: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.ends_with(".mcap"))
        .collect();
    logs.sort();
    assert_eq!(logs.len(), 12);
    assert_eq!(logs[0], "00_tracking_smc.mcap");
    assert_eq!(logs[11], "11_pick-and-place_rafsmc-k-lambda.mcap");
    let back = rafsmc::log::read_log(&dir.join(&logs[11])).unwrap();
    assert_eq!(back.trajectory.len(), 12001);
    assert_eq!(*back.trajectory.t.last().unwrap(), 12.0, "ends at the final time, not 12 - 1 ms");
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["runs"].as_array().unwrap().len(), 12);
    assert_eq!(v["runs"][11]["metrics"], serde_json::to_value(back.metrics.unwrap()).unwrap());
}
