//! The fuzzy engine (core `fuzzy::{membership, variable, rules, engine}`): shapes, the fast path,
//! an independent engine (pyfuzzylite, tests/data), bad definitions, serde.
use rafsmc::core::fuzzy::engine::FuzzySystemSpec;
use rafsmc::core::fuzzy::{
    Defuzzifier, FuzzySystem, Membership, PaperSystem, RuleBase, RuleTable, SlopeRule, TNorm, Variable,
};
use rafsmc::core::Error;
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

#[test]
fn membership_shapes() {
    let tri = Membership::Triangle { a: 0.0, b: 1.0, c: 3.0 };
    assert_eq!(
        [tri.degree(-1.0), tri.degree(0.5), tri.degree(1.0), tri.degree(2.0), tri.degree(3.0)],
        [0.0, 0.5, 1.0, 0.5, 0.0]
    );
    let trap = Membership::Trapezoid { a: 0.0, b: 1.0, c: 2.0, d: 4.0 };
    assert_eq!(
        [trap.degree(0.5), trap.degree(1.5), trap.degree(3.0), trap.degree(5.0)],
        [0.5, 1.0, 0.5, 0.0]
    );
    let left = Membership::LeftShoulder { c: 0.0, d: 2.0 };
    assert_eq!(
        [left.degree(-100.0), left.degree(0.0), left.degree(1.5), left.degree(2.0)],
        [1.0, 1.0, 0.25, 0.0]
    );
    let right = Membership::RightShoulder { a: 0.0, b: 2.0 };
    assert_eq!([right.degree(-1.0), right.degree(0.5), right.degree(9.0)], [0.0, 0.25, 1.0]);
    let g = Membership::Gaussian { mean: 1.0, sigma: 2.0 };
    assert!((g.degree(3.0) - (-0.5f64).exp()).abs() < 1e-15 && g.degree(1.0) == 1.0);
    // Every shape stays in [0, 1].
    let mut rng = SmallRng::seed_from_u64(3);
    for _ in 0..2000 {
        let x = rng.random_range(-10.0..10.0);
        for m in [tri, trap, left, right, g] {
            let d = m.degree(x);
            assert!((0.0..=1.0).contains(&d));
        }
    }
}

#[test]
fn uniform_partition_has_50_percent_overlap_and_saturates() {
    let v = Variable::<7>::uniform(-1.0, 1.0).unwrap();
    assert_eq!(v.centres()[0], -1.0);
    assert_eq!(v.centres()[3], 0.0);
    assert_eq!(v.centres()[6], 1.0);
    let mut rng = SmallRng::seed_from_u64(4);
    for _ in 0..5000 {
        let x = rng.random_range(-2.0..2.0);
        let mu = v.fuzzify(x);
        let sum: f64 = mu.iter().sum();
        assert!((sum - 1.0).abs() < 1e-12, "degrees at {x} sum to {sum}");
        assert!(mu.iter().filter(|&&m| m > 0.0).count() <= 2);
    }
    assert_eq!(v.fuzzify(-5.0)[0], 1.0);
    assert_eq!(v.fuzzify(5.0)[6], 1.0);
}

fn systems() -> Vec<(&'static str, PaperSystem)> {
    vec![
        ("fsmc", PaperSystem::fsmc()),
        ("gain_tuner", PaperSystem::gain_tuner(5000.0, 15000.0).unwrap()),
        ("slope_tuner_shrink", PaperSystem::slope_tuner(0.5, 5.0, SlopeRule::Shrink).unwrap()),
        ("slope_tuner_grow", PaperSystem::slope_tuner(2.5, 7.5, SlopeRule::Grow).unwrap()),
    ]
}

#[test]
fn fast_path_equals_full_evaluation() {
    let mut rng = SmallRng::seed_from_u64(5);
    for (name, f) in systems() {
        assert!(f.has_fast_path(), "{name}");
        let r = f.input1().max() * 1.5;
        let mut worst: f64 = 0.0;
        for _ in 0..10_000 {
            let (x1, x2) = (rng.random_range(-r..r), rng.random_range(-r..r));
            worst = worst.max((f.evaluate(x1, x2) - f.evaluate_full(x1, x2)).abs());
        }
        // Also exactly on every centre and cell boundary.
        for &x1 in f.input1().centres() {
            for &x2 in f.input2().centres() {
                worst = worst.max((f.evaluate(x1, x2) - f.evaluate_full(x1, x2)).abs());
            }
        }
        assert!(worst <= 1e-15, "{name}: fast and full differ by {worst:e}");
    }
}

#[test]
fn product_tnorm_fast_path_too() {
    let v = Variable::<5>::uniform(-2.0, 3.0).unwrap();
    let out = Variable::<5>::uniform(0.0, 1.0).unwrap();
    let table = RuleTable::<5, 5>::from_fn(|i, j| ((i + 2 * j) % 5) as u8);
    let f =
        FuzzySystem::new(v, v, out, RuleBase::Table(table), TNorm::Product, Defuzzifier::CenterAverage, 0.0)
            .unwrap();
    let mut rng = SmallRng::seed_from_u64(6);
    for _ in 0..10_000 {
        let (x1, x2) = (rng.random_range(-3.0..4.0), rng.random_range(-3.0..4.0));
        assert!((f.evaluate(x1, x2) - f.evaluate_full(x1, x2)).abs() <= 1e-15);
    }
}

/// Reads the pyfuzzylite reference produced by scripts/fuzzy_reference.py.
#[test]
fn agrees_with_pyfuzzylite() {
    let text =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/fuzzy_reference.json"))
            .unwrap();
    let data: serde_json::Value = serde_json::from_str(&text).unwrap();
    let resolution = data["centroid_resolution"].as_u64().unwrap() as u32;
    let mut checked = 0;
    for (name, f) in systems() {
        let sys = data["systems"].as_array().unwrap().iter().find(|s| s["name"] == name).unwrap();
        let spec = FuzzySystemSpec::from(f.clone());
        let mut cspec = spec.clone();
        cspec.defuzzifier = Defuzzifier::Centroid { resolution };
        let centroid = PaperSystem::try_from(cspec).unwrap();
        let scale = sys["output_range"][1].as_f64().unwrap().abs();
        for p in sys["points"].as_array().unwrap() {
            let (x1, x2, y) =
                (p["x1"].as_f64().unwrap(), p["x2"].as_f64().unwrap(), p["y"].as_f64().unwrap());
            let (ours, tol) = match p["defuzzifier"].as_str().unwrap() {
                "center-average" => (f.evaluate(x1, x2), 1e-9),
                _ => (centroid.evaluate(x1, x2), 1e-6),
            };
            assert!((ours - y).abs() <= tol * scale, "{name} at ({x1}, {x2}): ours {ours} vs fuzzylite {y}");
            checked += 1;
        }
    }
    assert_eq!(checked, 4 * 2 * 29 * 29);
}

#[test]
fn nan_input_gives_the_default_or_an_error() {
    let f = PaperSystem::gain_tuner(5000.0, 15000.0).unwrap();
    assert_eq!(f.evaluate(f64::NAN, 0.0), 5000.0);
    assert_eq!(f.evaluate_full(0.0, f64::NAN), 5000.0);
    assert_eq!(f.try_evaluate(f64::NAN, 0.0).unwrap_err().field(), Some("x1"));
    assert_eq!(f.try_evaluate(0.0, f64::NAN).unwrap_err().field(), Some("x2"));
    assert_eq!(f.evaluate(f64::INFINITY, f64::NEG_INFINITY), 15000.0);
}

#[test]
fn no_rule_fires_gives_the_default() {
    let v = Variable::new(0.0, 1.0, [Membership::Triangle { a: 0.0, b: 0.5, c: 1.0 }]).unwrap();
    let out = Variable::<1>::uniform(0.0, 1.0);
    assert!(out.is_err(), "a 1-term uniform partition has no width");
    let out = Variable::new(0.0, 1.0, [Membership::Triangle { a: 0.0, b: 0.7, c: 1.0 }]).unwrap();
    let f = FuzzySystem::new(
        v,
        v,
        out,
        RuleBase::Table(RuleTable { rows: [[0]] }),
        TNorm::Min,
        Defuzzifier::CenterAverage,
        -7.0,
    )
    .unwrap();
    assert_eq!(f.evaluate(5.0, 0.5), -7.0);
    assert!((f.evaluate(0.5, 0.5) - 0.7).abs() < 1e-15);
}

#[test]
fn bad_definitions_are_errors() {
    assert!(matches!(
        Variable::<7>::uniform(1.0, 1.0),
        Err(Error::InvalidParameter { field: "fuzzy.variable.max", .. })
    ));
    assert!(Variable::<7>::uniform(1.0, -1.0).is_err());
    assert!(Variable::<7>::uniform(f64::NAN, 1.0).is_err());
    let bad_tri = Membership::Triangle { a: 1.0, b: 0.0, c: 2.0 };
    assert!(matches!(
        Variable::new(0.0, 1.0, [bad_tri]),
        Err(Error::InvalidParameter { field: "fuzzy.variable.terms", .. })
    ));
    assert!(Membership::Gaussian { mean: 0.0, sigma: 0.0 }.validate("g").is_err());
    let v = Variable::<3>::uniform(0.0, 1.0).unwrap();
    let table = RuleTable::<3, 3> { rows: [[0, 1, 2], [0, 9, 2], [0, 1, 2]] };
    let e = FuzzySystem::new(v, v, v, RuleBase::Table(table), TNorm::Min, Defuzzifier::CenterAverage, 0.0)
        .unwrap_err();
    assert_eq!(e.field(), Some("fuzzy.rules"));
    let e = FuzzySystem::new(
        v,
        v,
        v,
        RuleBase::List(Default::default()),
        TNorm::Min,
        Defuzzifier::CenterAverage,
        0.0,
    )
    .unwrap_err();
    assert!(matches!(e, Error::SizeMismatch { field: "fuzzy.rules", .. }));
    assert!(PaperSystem::gain_tuner(15000.0, 5000.0).is_err_and(|e| e.to_string().contains("gain_range[1]")));
    assert!(PaperSystem::slope_tuner(-1.0, 5.0, SlopeRule::Shrink)
        .is_err_and(|e| e.to_string().contains("slope_range[0]")));
}

#[test]
fn table_size_mismatch_in_a_file_is_an_error() {
    let json = serde_json::json!({
        "input1": {"min": -1.0, "max": 1.0}, "input2": {"min": -1.0, "max": 1.0},
        "output": {"min": -1.0, "max": 1.0},
        "table": [[0, 1, 2], [0, 1, 2]]
    });
    let e = serde_json::from_value::<PaperSystem>(json).unwrap_err().to_string();
    assert!(e.contains("fuzzy.table") && e.contains("expected 7"), "{e}");
    let e = serde_json::from_value::<PaperSystem>(serde_json::json!({"input1": {"min": 0, "max": 1}}))
        .unwrap_err();
    assert!(e.to_string().contains("input2"), "{e}");
}

#[test]
fn systems_round_trip_through_json_and_toml() {
    for (name, f) in systems() {
        let json = serde_json::to_string(&f).unwrap();
        let back: PaperSystem = serde_json::from_str(&json).unwrap();
        assert_eq!(back, f, "{name}");
        let toml_text = toml::to_string(&f).unwrap();
        let back: PaperSystem = toml::from_str(&toml_text).unwrap();
        assert_eq!(back, f, "{name}");
    }
}

#[test]
fn a_weighted_rule_list_from_json() {
    let json = serde_json::json!({
        "input1": {"min": 0.0, "max": 1.0}, "input2": {"min": 0.0, "max": 1.0},
        "output": {"min": 10.0, "max": 20.0},
        "rules": [
            {"if1": 0, "if2": null, "then": 0},
            {"if1": 6, "if2": 6, "then": 6, "weight": 0.5}
        ],
        "tnorm": "product"
    });
    let f: PaperSystem = serde_json::from_value(json).unwrap();
    assert!(!f.has_fast_path());
    assert_eq!(f.evaluate(0.0, 0.3), 10.0);
    // At (1, 1) only the second rule fires (weight 0.5): output = its centre.
    assert_eq!(f.evaluate(1.0, 1.0), 20.0);
    // At x1 = 1/12 (halfway between terms 0 and 1), x2 = 1: w0 = 0.5, w1 = 0 → 10.
    assert_eq!(f.evaluate(1.0 / 12.0, 1.0), 10.0);
}

#[test]
fn surface_sampler_fills_the_grid() {
    let f = PaperSystem::fsmc();
    let (x1, x2, y) = f.surface(5, 3).unwrap();
    assert_eq!((x1.len(), x2.len(), y.len()), (5, 3, 15));
    assert_eq!((x1[0], x1[4], x2[1]), (-1.0, 1.0, 0.0));
    for j in 0..3 {
        for i in 0..5 {
            assert_eq!(y[j * 5 + i], f.evaluate(x1[i], x2[j]));
        }
    }
    assert!(f.surface(1, 3).is_err());
    let mut out = [0.0; 4];
    assert!(f.surface_into(&mut [0.0; 2], &mut [0.0; 3], &mut out).is_err());
}
