//! MCAP logs (root `log`): written, read back with the `mcap` crate, replayed bit for bit.
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::PathBuf;

use rafsmc::core::{Outcome, Scenario};
use rafsmc::log::{self, topics, McapLogger, EPOCH_NS};

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("rafsmc-log-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn short(exp: &str, controller: &str, duration: f64) -> Scenario {
    let mut s = Scenario::paper(exp, controller).unwrap();
    s.sim.duration = duration;
    s
}

#[test]
fn a_log_has_every_channel_schema_rate_and_exact_values() {
    let sc = short("tracking", "rafsmc-k-lambda", 2.5);
    let path = tmp("full.mcap");
    let run = log::run_logged(&sc, &path).unwrap();
    assert_eq!(run.outcome, Outcome::Completed);
    let bytes = std::fs::read(&path).unwrap();

    let summary = mcap::Summary::read(&bytes).unwrap().expect("summary present");
    let schema_of: BTreeMap<String, (String, String)> = summary
        .channels
        .values()
        .map(|c| {
            let s = c.schema.as_ref().expect("every channel has a schema");
            (c.topic.clone(), (s.name.clone(), s.encoding.clone()))
        })
        .collect();
    let expect = [
        (topics::STATE, "rafsmc.ArmState"),
        (topics::TF, "foxglove.FrameTransforms"),
        (topics::GEOMETRY, "foxglove.SceneUpdate"),
        (topics::EVENTS, "foxglove.Log"),
        (topics::METRICS, "rafsmc.Metrics"),
    ];
    for (topic, schema) in expect {
        assert_eq!(schema_of[topic], (schema.to_string(), "jsonschema".to_string()), "{topic}");
    }
    for c in summary.channels.values() {
        assert_eq!(c.message_encoding, "json");
        let s = c.schema.as_ref().unwrap();
        let _: serde_json::Value = serde_json::from_slice(&s.data).expect("schema is JSON");
    }

    // Rate: one /arm/state and one /tf per 1 ms (log_every = 50 at h = 2e-5), and the final state
    // at t = 2.5 s → 2501 each.
    let mut counts: BTreeMap<String, usize> = BTreeMap::new();
    let mut last = 0u64;
    let mut states = Vec::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        assert!(m.log_time >= last, "log_time went back on {}", m.channel.topic);
        assert!(m.log_time >= EPOCH_NS);
        last = m.log_time;
        *counts.entry(m.channel.topic.clone()).or_default() += 1;
        let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
        if m.channel.topic == topics::STATE {
            states.push((m.log_time, v));
        } else if m.channel.topic == topics::TF {
            let stamp = &v["transforms"][0]["timestamp"];
            let ns = stamp["sec"].as_u64().unwrap() * 1_000_000_000 + stamp["nsec"].as_u64().unwrap();
            assert_eq!(ns, m.log_time, "transform timestamp equals log_time");
            assert_eq!(v["transforms"].as_array().unwrap().len(), 8);
        }
    }
    assert_eq!(counts[topics::STATE], 2501);
    assert_eq!(counts[topics::TF], 2501);
    assert_eq!(counts[topics::GEOMETRY], 1);
    assert_eq!(counts[topics::METRICS], 1);
    assert_eq!(counts[topics::EVENTS], 2, "onset and end of run");
    assert_eq!(summary.stats.as_ref().unwrap().message_count, 2501 * 2 + 4);
    assert_eq!(states.last().unwrap().1["t"].as_f64().unwrap(), 2.5, "the final state is logged");

    // Values round-trip exactly, and every message of a step shares its log_time.
    for (i, (ns, v)) in states.iter().enumerate() {
        assert_eq!(*ns, log::log_time(run.trajectory.t[i]));
        assert_eq!(v["t"].as_f64().unwrap().to_bits(), run.trajectory.t[i].to_bits());
        for j in 0..3 {
            assert_eq!(v["q"][j].as_f64().unwrap().to_bits(), run.trajectory.q[i][j].to_bits());
            assert_eq!(v["u"][j].as_f64().unwrap().to_bits(), run.trajectory.u[i][j].to_bits());
            assert_eq!(v["lam"][j].as_f64().unwrap().to_bits(), run.trajectory.lam[i][j].to_bits());
        }
    }

    // Our reader gives back the same run and the scenario from the metadata.
    let back = log::read_log(&path).unwrap();
    assert_eq!(back.scenario, sc);
    assert_eq!(back.version, env!("CARGO_PKG_VERSION"));
    assert_eq!(back.trajectory, run.trajectory);
    assert_eq!(back.metrics, Some(run.metrics));
    assert_eq!(back.outcome, Some(Outcome::Completed));
}

#[test]
fn replay_reproduces_bit_for_bit_and_spots_a_tampered_log() {
    let sc = short("pick-and-place", "fsmc", 0.8);
    let path = tmp("replay.mcap");
    log::run_logged(&sc, &path).unwrap();
    let r = log::replay(&path).unwrap();
    assert_eq!((r.samples, r.transforms, r.mismatch, r.prefix_of), (801, 801, None, None));

    // A log whose samples come from another controller than its stored scenario.
    let bad = tmp("tampered.mcap");
    let mut logger = McapLogger::new(BufWriter::new(File::create(&bad).unwrap()), "tampered", &sc).unwrap();
    let mut other = sc.clone();
    other.controller =
        rafsmc::core::ControllerConfig::paper(rafsmc::core::Experiment::PickAndPlace, "smc").unwrap();
    let mut sim = other.build().unwrap();
    let outcome = sim.run_observed(|s| logger.log_sample(s).unwrap());
    logger.finish(sim.time(), &sim.metrics(), &outcome).unwrap();
    let r = log::replay(&bad).unwrap();
    let m = r.mismatch.expect("a mismatch");
    assert_eq!(m.topic, topics::STATE);
    assert_eq!(m.t, 0.0);
    assert!(m.field.starts_with('s') || m.field.starts_with('u') || m.field.starts_with('k'), "{m:?}");
    // The CLI reports it and exits non-zero.
    let out =
        std::process::Command::new(env!("CARGO_BIN_EXE_rafsmc")).arg("replay").arg(&bad).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stdout).contains("MISMATCH on /arm/state at t = 0 s"));
    let out =
        std::process::Command::new(env!("CARGO_BIN_EXE_rafsmc")).arg("replay").arg(&path).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stdout));
}

#[test]
fn a_diverged_run_logs_a_warning_event() {
    let mut sc = short("tracking", "rasmc", 0.5);
    sc.controller = rafsmc::core::ControllerConfig::Rasmc {
        slope: [5.0; 3],
        gain: [50000.0; 3],
        g: [25000.0; 3],
        estimator_rate: Default::default(),
    };
    sc.sim.dt = 4.2e-5;
    let path = tmp("diverged.mcap");
    let run = log::run_logged(&sc, &path).unwrap();
    assert!(matches!(run.outcome, Outcome::Diverged { .. }));
    let bytes = std::fs::read(&path).unwrap();
    let events: Vec<serde_json::Value> = mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| m.unwrap())
        .filter(|m| m.channel.topic == topics::EVENTS)
        .map(|m| serde_json::from_slice(&m.data).unwrap())
        .collect();
    let last = events.last().unwrap();
    assert_eq!(last["level"], 3);
    assert!(last["message"].as_str().unwrap().starts_with("diverged at t = "));
    let back = log::read_log(&path).unwrap();
    assert!(matches!(back.outcome, Some(Outcome::Diverged { .. })));
}

#[test]
fn reading_a_missing_or_broken_file_is_an_error() {
    let e = log::read_log(&tmp("does-not-exist.mcap")).unwrap_err();
    assert!(e.to_string().contains("does-not-exist.mcap"));
    let junk = tmp("junk.mcap");
    std::fs::write(&junk, b"not an mcap file").unwrap();
    assert!(log::read_log(&junk).unwrap_err().to_string().contains("MCAP"));
}

#[test]
fn the_foxglove_layout_plots_logged_fields() {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/foxglove/rafsmc.json")).unwrap();
    let layout: serde_json::Value = serde_json::from_str(&text).unwrap();
    let panels = layout["configById"].as_object().unwrap();
    assert!(panels.keys().any(|k| k.starts_with("3D!")));
    assert_eq!(panels["Log!events"]["topicToRender"], topics::EVENTS);
    let logged_fields = ["q", "qd", "q_ref", "qd_ref", "e", "s", "u", "k", "lam", "d_est"];
    let mut plotted = Vec::new();
    for (id, cfg) in panels.iter().filter(|(k, _)| k.starts_with("Plot!")) {
        for p in cfg["paths"].as_array().unwrap() {
            let path = p["value"].as_str().unwrap();
            let rest = path.strip_prefix("/arm/state.").unwrap_or_else(|| panic!("{id}: {path}"));
            let field = rest.split('[').next().unwrap();
            assert!(logged_fields.contains(&field), "{id}: {path}");
            plotted.push(field.to_string());
        }
    }
    for f in ["e", "u", "k", "lam"] {
        assert!(plotted.iter().any(|p| p == f), "no plot of {f}");
    }
    // Every panel in the layout tree exists.
    fn leaves(v: &serde_json::Value, out: &mut Vec<String>) {
        match v {
            serde_json::Value::String(s) => out.push(s.clone()),
            serde_json::Value::Object(o) => {
                leaves(&o["first"], out);
                leaves(&o["second"], out);
            }
            _ => panic!("bad layout node {v}"),
        }
    }
    let mut ids = Vec::new();
    leaves(&layout["layout"], &mut ids);
    assert_eq!(ids.len(), panels.len());
    assert!(ids.iter().all(|i| panels.contains_key(i)));
}
