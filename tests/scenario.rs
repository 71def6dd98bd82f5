//! Scenarios (core `scenario`, root `scenario_io`): paper runs, TOML/JSON, unknown fields.
use rafsmc::core::{Experiment, OnsetMode, ReferenceConfig, Scenario};
use rafsmc::{scenario_io, Error};

#[test]
fn paper_tracking_scenario_has_the_spec_values() {
    let s = Scenario::paper("tracking", "ctc").unwrap();
    assert_eq!(s.sim.duration, 4.0);
    assert_eq!(s.sim.dt, 2e-5);
    assert_eq!(s.uncertainty.onset.time, 2.0);
    assert_eq!(s.uncertainty.onset.mode, OnsetMode::Event);
    assert_eq!(s.reference, ReferenceConfig::Tracking {});
    let p = Scenario::paper("pick-and-place", "ctc").unwrap();
    assert_eq!((p.sim.duration, p.uncertainty.onset.time), (12.0, 4.0));
    assert_eq!(Experiment::from_name("pick-and-place").unwrap().slope(), 5.0);
}

#[test]
fn unknown_names_are_errors() {
    let e = Scenario::paper("juggling", "ctc").unwrap_err();
    assert!(e.to_string().contains("experiment") && e.to_string().contains("juggling"), "{e}");
    let e = Scenario::paper("tracking", "pid").unwrap_err();
    assert_eq!(e.field(), Some("controller.kind"));
}

#[test]
fn toml_and_json_round_trip() {
    let s = Scenario::paper("pick-and-place", "ctc").unwrap();
    let text = scenario_io::to_toml(&s);
    assert_eq!(scenario_io::from_toml(&text).unwrap(), s);
    let json = scenario_io::to_json(&s).to_string();
    assert_eq!(scenario_io::from_json(&json).unwrap(), s);
}

#[test]
fn a_short_toml_takes_defaults_for_the_rest() {
    let s = scenario_io::from_toml(
        "[sim]\nduration = 1.5\n[controller]\nkind = \"ctc\"\nslope = [1, 2, 3]\ngain = [4, 5, 6]\n",
    )
    .unwrap();
    assert_eq!(s.sim.duration, 1.5);
    assert_eq!(s.sim.dt, 2e-5);
    assert_eq!(s.arm.link_mass, [10.0; 3]);
}

#[test]
fn unknown_fields_are_rejected_with_their_name() {
    for (text, key) in [
        ("[sim]\nstep = 1e-3\n", "step"),
        ("colour = \"red\"\n", "colour"),
        ("[arm]\nlink_mas = [1, 1, 1]\n", "link_mas"),
        ("[controller]\nkind = \"ctc\"\nslope = [1,1,1]\ngain = [1,1,1]\nextra = 1\n", "extra"),
    ] {
        match scenario_io::from_toml(text) {
            Err(Error::Parse { message, .. }) => assert!(message.contains(key), "{message}"),
            other => panic!("{text:?} gave {other:?}"),
        }
    }
    match scenario_io::from_json(r#"{"sim": {"dt": 1e-4, "bogus": 1}}"#) {
        Err(Error::Parse { message, .. }) => assert!(message.contains("bogus"), "{message}"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn invalid_values_in_files_name_the_field() {
    let e = scenario_io::from_toml("[sim]\ndt = -1e-3\n").unwrap_err();
    assert!(e.to_string().contains("sim.dt"), "{e}");
    let e = scenario_io::from_toml("[arm]\nlink_mass = [10, 0, 10]\n").unwrap_err();
    assert!(e.to_string().contains("arm.link_mass[1]"), "{e}");
    let e = scenario_io::from_json(r#"{"sim": {"substeps": 0}}"#).unwrap_err();
    assert!(e.to_string().contains("sim.substeps"), "{e}");
}

/// A scenario's `plant` is the true plant; absent, the plant is the nominal `arm` (issue 15).
#[test]
fn the_true_plant_can_differ_from_the_nominal_arm() {
    let base = Scenario::paper("tracking", "rafsmc-k-lambda").unwrap();
    let mut short = base.clone();
    short.sim.duration = 0.5;
    let same = Scenario { plant: Some(short.arm), ..short.clone() };
    let (a, b) = (short.build().unwrap().run(), same.build().unwrap().run());
    assert_eq!(a.metrics.iae.map(f64::to_bits), b.metrics.iae.map(f64::to_bits));
    assert_eq!(a.trajectory.q.last(), b.trajectory.q.last());

    let mut heavy = short.clone();
    let mut p = short.arm;
    p.link_mass = [15.0; 3];
    heavy.plant = Some(p);
    let c = heavy.build().unwrap().run();
    // The controller still uses the nominal arm: against 50 % heavier links it tracks worse.
    let total = |m: &rafsmc::core::Metrics| m.iae.iter().sum::<f64>();
    assert!(total(&c.metrics) > total(&a.metrics), "{:?} vs {:?}", c.metrics.iae, a.metrics.iae);

    // Serialised only when given; read back from TOML.
    let text = scenario_io::to_toml(&heavy);
    assert!(text.contains("[plant]"), "{text}");
    assert!(!scenario_io::to_toml(&short).contains("[plant]"));
    assert_eq!(scenario_io::from_toml(&text).unwrap(), heavy);

    let mut bad = short.clone();
    let mut p = short.arm;
    p.link_mass[1] = -2.0;
    bad.plant = Some(p);
    let e = bad.build().unwrap_err().to_string();
    assert!(e.contains("plant.link_mass[1]") && e.contains("-2"), "{e}");
}
