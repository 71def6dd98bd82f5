//! Bad input, divergence and determinism across the whole Rust face (issue "Hardening").
//!
//! The battery below generates its bad inputs from the paper scenarios themselves: every numeric
//! field of every section and of every controller kind, with NaN, ±inf, 0, negative, wrong types,
//! wrong shapes, inverted ranges and unknown keys. Each must give an error that names the field.
use rafsmc::core::{ControllerConfig, Outcome, Scenario};
use rafsmc::reproduce::run_all;
use rafsmc::scenario_io;
use toml::Value;

#[derive(Clone, Copy, Debug, PartialEq)]
enum Rule {
    /// Any finite number.
    Finite,
    /// Finite and > 0.
    Positive,
    /// Finite and >= 0.
    NonNegative,
    /// A whole number >= 1.
    Count,
    /// `[lo, hi]` with 0 < lo < hi.
    Range,
}

/// `(path, rule, array length or 0 for a scalar)` of every numeric field of a scenario.
fn numeric_fields(s: &Scenario) -> Vec<(String, Rule, usize)> {
    use Rule::*;
    let mut f: Vec<(String, Rule, usize)> = vec![
        ("arm.link_length", Positive, 3),
        ("arm.com_distance", Positive, 3),
        ("arm.link_mass", Positive, 3),
        ("arm.link_inertia", Positive, 3),
        ("arm.rotor_mass", NonNegative, 3),
        ("arm.rotor_inertia", NonNegative, 3),
        ("arm.gear_ratio", Finite, 3),
        ("arm.gravity", NonNegative, 0),
        ("uncertainty.friction.viscous", NonNegative, 3),
        ("uncertainty.friction.coulomb", NonNegative, 3),
        ("uncertainty.disturbance.offset", Finite, 3),
        ("uncertainty.disturbance.amplitude", Finite, 3),
        ("uncertainty.link3_change.to.mass", Positive, 0),
        ("uncertainty.link3_change.to.inertia", Positive, 0),
        ("uncertainty.link3_change.to.com_distance", Positive, 0),
        ("uncertainty.onset.time", Finite, 0),
        ("sim.dt", Positive, 0),
        ("sim.duration", Positive, 0),
        ("sim.substeps", Count, 0),
        ("sim.log_every", Count, 0),
        ("sim.max_abs_q", Positive, 0),
        ("sim.max_abs_qd", Positive, 0),
    ]
    .into_iter()
    .map(|(p, r, n)| (p.to_string(), r, n))
    .collect();
    let c = |name: &str, r: Rule, n: usize| (format!("controller.{name}"), r, n);
    match s.controller {
        ControllerConfig::Smc { .. } | ControllerConfig::Ctc { .. } => {
            f.extend([c("slope", Positive, 3), c("gain", Positive, 3)])
        }
        ControllerConfig::Fsmc { .. } => {
            f.extend([c("slope", Positive, 3), c("gain", Positive, 3), c("input_scale", Positive, 2)])
        }
        ControllerConfig::Rasmc { .. } => {
            f.extend([c("slope", Positive, 3), c("gain", Positive, 3), c("g", Positive, 3)])
        }
        ControllerConfig::RafsmcK { .. } => {
            f.extend([c("slope", Positive, 3), c("gain_range", Range, 2), c("g", Positive, 3)])
        }
        ControllerConfig::RafsmcLambda { .. } => {
            f.extend([c("slope_range", Range, 2), c("gain", Positive, 3), c("g", Positive, 3)])
        }
        ControllerConfig::RafsmcKLambda { .. } => {
            f.extend([c("gain_range", Range, 2), c("slope_range", Range, 2), c("g", Positive, 3)])
        }
    }
    f
}

fn get_mut<'a>(v: &'a mut Value, path: &str) -> &'a mut Value {
    path.split('.').fold(v, |v, k| v.get_mut(k).unwrap_or_else(|| panic!("no {k} in {path}")))
}

/// Every bad variant of one field: `(description, new value)`.
fn bad_values(rule: Rule, len: usize, current: &Value) -> Vec<(String, Value)> {
    let mut scalars: Vec<(&str, Value)> = vec![
        ("nan", Value::Float(f64::NAN)),
        ("inf", Value::Float(f64::INFINITY)),
        ("-inf", Value::Float(f64::NEG_INFINITY)),
    ];
    match rule {
        Rule::Positive | Rule::Range => {
            scalars.extend([("0", Value::Float(0.0)), ("-1", Value::Float(-1.0))])
        }
        Rule::NonNegative => scalars.push(("-1", Value::Float(-1.0))),
        Rule::Count => {
            scalars = vec![("0", Value::Integer(0)), ("-1", Value::Integer(-1)), ("1.5", Value::Float(1.5))]
        }
        Rule::Finite => {}
    }
    scalars.push(("a string", Value::String("x".into())));
    let mut out = Vec::new();
    if len == 0 {
        for (d, v) in scalars {
            out.push((d.to_string(), v));
        }
    } else {
        for (d, v) in scalars {
            let mut a = current.as_array().unwrap().clone();
            a[len - 1] = v;
            out.push((format!("element {d}"), Value::Array(a)));
        }
        let a = current.as_array().unwrap();
        out.push(("too short".into(), Value::Array(a[..len - 1].to_vec())));
        let mut longer = a.clone();
        longer.push(Value::Float(1.0));
        out.push(("too long".into(), Value::Array(longer)));
        out.push(("a scalar".into(), Value::Float(1.0)));
        if rule == Rule::Range {
            // An inverted range [hi, lo].
            out.push(("inverted".into(), Value::Array(vec![a[1].clone(), a[0].clone()])));
        }
    }
    out
}

fn paper_docs() -> Vec<Scenario> {
    ControllerConfig::PAPER_IDS
        .iter()
        .chain(["ctc"].iter())
        .map(|c| Scenario::paper("tracking", c).unwrap())
        .collect()
}

#[test]
fn battery_of_bad_inputs_each_names_the_field() {
    let mut checked = 0;
    let mut failures = Vec::new();
    for (si, base) in paper_docs().iter().enumerate() {
        let doc = Value::try_from(base).unwrap();
        for (path, rule, len) in numeric_fields(base) {
            // The arm and uncertainty fields are the same for every controller: test them once.
            if si > 0 && !path.starts_with("controller.") {
                continue;
            }
            let current = get_mut(&mut doc.clone(), &path).clone();
            for (what, value) in bad_values(rule, len, &current) {
                let mut d = doc.clone();
                *get_mut(&mut d, &path) = value;
                let text = toml::to_string(&d).unwrap();
                checked += 1;
                match scenario_io::from_toml(&text) {
                    Ok(_) => failures.push(format!("{path} ({what}): accepted")),
                    Err(e) if e.to_string().contains(&path) => {}
                    Err(e) => failures.push(format!("{path} ({what}): error does not name it: {e}")),
                }
            }
        }
    }
    // Unknown keys in every table, and a table replaced by a number.
    let base = Scenario::paper("tracking", "rafsmc-k-lambda").unwrap();
    let doc = Value::try_from(&base).unwrap();
    let tables = [
        "",
        "arm",
        "uncertainty",
        "uncertainty.friction",
        "uncertainty.disturbance",
        "uncertainty.link3_change",
        "uncertainty.link3_change.to",
        "uncertainty.onset",
        "reference",
        "controller",
        "sim",
        "initial",
    ];
    for t in tables {
        let mut d = doc.clone();
        let table = if t.is_empty() { &mut d } else { get_mut(&mut d, t) };
        table.as_table_mut().unwrap().insert("bogus_key".into(), Value::Integer(1));
        checked += 1;
        match scenario_io::from_toml(&toml::to_string(&d).unwrap()) {
            Err(e) if e.to_string().contains("bogus_key") => {}
            other => failures.push(format!("unknown key in [{t}]: {other:?}")),
        }
        if !t.is_empty() {
            let mut d = doc.clone();
            *get_mut(&mut d, t) = Value::Integer(7);
            checked += 1;
            match scenario_io::from_toml(&toml::to_string(&d).unwrap()) {
                Err(e) if e.to_string().contains(t.rsplit('.').next().unwrap()) => {}
                other => failures.push(format!("[{t}] = 7: {other:?}")),
            }
        }
    }
    // Unknown ids for every tagged choice.
    for (path, value) in [
        ("controller.kind", "pid"),
        ("reference.kind", "spiral"),
        ("initial.kind", "random"),
        ("uncertainty.onset.mode", "later"),
        ("controller.estimator_rate", "fast"),
        ("controller.slope_rule", "sideways"),
    ] {
        let mut d = doc.clone();
        *get_mut(&mut d, path) = Value::String(value.into());
        checked += 1;
        match scenario_io::from_toml(&toml::to_string(&d).unwrap()) {
            Err(e) if e.to_string().contains(path) && e.to_string().contains(value) => {}
            other => failures.push(format!("{path} = {value}: {other:?}")),
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {checked} bad inputs mishandled:\n{}",
        failures.len(),
        failures.join("\n")
    );
    assert!(checked >= 200, "only {checked} bad inputs");
    eprintln!("{checked} bad scenario inputs, each rejected with its field named");
}

#[test]
fn the_stability_bound_is_a_warning_with_its_value() {
    let mut s = Scenario::paper("pick-and-place", "rafsmc-k-lambda").unwrap();
    assert!(s.stability_warning().is_none(), "h = 2e-5 is inside the bound");
    s.sim.dt = 5e-5;
    let w = s.stability_warning().expect("a warning");
    assert!((w.bound - 2.0 / (50000.0 + 7.5)).abs() < 1e-18);
    let text = w.to_string();
    assert!(text.contains("sim.dt") && text.contains("3.9994e-5"), "{text}");
    assert!(s.build().is_ok(), "a warning, not an error");
}

#[test]
fn divergence_is_reported_at_the_right_time_within_one_step() {
    // ctc tracks 1 − cos(πt) closely; with |q| ≤ 1.5 rad as the bound, the run must stop when
    // qd = 1.5, i.e. at t = arccos(−0.5)/π = 2/3 s, and name joint 1.
    let mut s = Scenario::paper("tracking", "ctc").unwrap();
    s.uncertainty = rafsmc::core::UncertaintyConfig::none();
    s.sim.max_abs_q = 1.5;
    let r = s.build().unwrap().run();
    match r.outcome {
        Outcome::Diverged { t, joint } => {
            assert!((t - 2.0 / 3.0).abs() <= s.sim.dt, "t = {t}");
            assert_eq!(joint, 0);
        }
        o => panic!("{o:?}"),
    }
    // No sample past the divergence is logged.
    assert!(r.trajectory.t.last().unwrap() < &(2.0 / 3.0));
    // In a batch, per scenario.
    let mut ok = s.clone();
    ok.sim.max_abs_q = 100.0;
    let runs = run_all(&[ok, s], false, None, None, &|_, _| ()).unwrap();
    assert_eq!(runs[0].outcome, Outcome::Completed);
    assert!(matches!(runs[1].outcome, Outcome::Diverged { joint: 0, .. }));
}

fn sixteen() -> Vec<Scenario> {
    (0..16)
        .map(|i| {
            let ids =
                ["smc", "fsmc", "rasmc", "rafsmc-k", "rafsmc-lambda", "rafsmc-k-lambda", "ctc", "rafsmc-k"];
            let mut s =
                Scenario::paper(if i % 2 == 0 { "tracking" } else { "pick-and-place" }, ids[i % 8]).unwrap();
            s.sim.duration = 0.3;
            s.uncertainty.onset.time = 0.1;
            s.controller.set_estimator_rate(if i % 3 == 0 {
                rafsmc::core::control::EstimatorRate::G
            } else {
                Default::default()
            });
            s
        })
        .collect()
}

#[test]
fn sixteen_scenarios_are_bit_identical_at_1_2_and_4_threads() {
    let scenarios = sixteen();
    let runs = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| run_all(&scenarios, true, None, None, &|_, _| ()).unwrap())
    };
    let one = runs(1);
    for threads in [2, 4] {
        let other = runs(threads);
        for (a, b) in one.iter().zip(&other) {
            assert_eq!(a.trajectory, b.trajectory, "threads = {threads}");
            assert_eq!(a.metrics, b.metrics);
            assert_eq!(a.outcome, b.outcome);
        }
    }
}

#[test]
fn runs_are_bit_identical_across_processes() {
    let dir = std::env::temp_dir().join(format!("rafsmc-det-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut texts = Vec::new();
    for k in 0..2 {
        let path = dir.join(format!("run{k}.json"));
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_rafsmc"))
            .args([
                "run",
                "--experiment",
                "pick-and-place",
                "--controller",
                "rafsmc-k-lambda",
                "--duration",
                "5",
            ])
            .arg("--json")
            .arg(&path)
            .output()
            .unwrap();
        assert!(out.status.success());
        let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        texts.push(serde_json::to_string(&v["metrics"]).unwrap());
    }
    assert_eq!(texts[0], texts[1]);
}
