//! The general fuzzy engine (core `fuzzy::general`) and its readers and writers (`fll`, `fis`,
//! `rafsmc::fuzzy_file`): every term type, operator, hedge and defuzzifier against formulas
//! written here, the MATLAB profile against hand-integrated values, round trips, the paper's fast
//! path, and a battery of malformed files.
use rafsmc::core::fuzzy::general::{fis, fll, FuzzyEngine, Memory, Profile, SNorm, TNorm};
use rafsmc::core::fuzzy::{PaperSystem, SlopeRule};
use rafsmc::core::Error as CoreError;
use rafsmc::fuzzy_file::{self, Format};
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

const DATA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/fuzzy");

fn eval(f: &FuzzyEngine, x: &[f64]) -> Vec<f64> {
    let mut y = vec![0.0; f.n_outputs()];
    f.evaluate(x, &mut y).unwrap();
    y
}

/// One input `x` on `[lo, hi]` with the single term `t <spec>`, and a Takagi–Sugeno output that
/// returns the rule's degree: `y = Σ w·1` (WeightedSum), 0 when nothing fires.
fn probe(lo: f64, hi: f64, spec: &str, hedge: &str) -> FuzzyEngine {
    let text = format!(
        "Engine: probe\nInputVariable: x\n  range: {lo} {hi}\n  term: t {spec}\nOutputVariable: y\n  range: 0 1\n  \
         defuzzifier: WeightedSum TakagiSugeno\n  default: 0\n  term: one Constant 1\nRuleBlock:\n  \
         rule: if x is {hedge} t then y is one\n"
    );
    fll::read(&text).unwrap_or_else(|e| panic!("{spec}: {e}"))
}

fn sig(x: f64, i: f64, s: f64) -> f64 {
    1.0 / (1.0 + (-s * (x - i)).exp())
}

#[test]
fn every_term_type_gives_its_formula() {
    // (spec, formula): formulas written from the shapes' definitions, away from breakpoints
    // (where fuzzylite's 1e-6 tolerance is tested separately).
    type F = Box<dyn Fn(f64) -> f64>;
    let cases: Vec<(&str, F)> = vec![
        (
            "Triangle 0 1 3",
            Box::new(|x| {
                if x <= 0.0 || x >= 3.0 {
                    0.0
                } else if x < 1.0 {
                    x
                } else {
                    (3.0 - x) / 2.0
                }
            }),
        ),
        (
            "Trapezoid 0 1 2 4",
            Box::new(|x| {
                if x <= 0.0 || x >= 4.0 {
                    0.0
                } else if x < 1.0 {
                    x
                } else if x <= 2.0 {
                    1.0
                } else {
                    (4.0 - x) / 2.0
                }
            }),
        ),
        ("Rectangle 1 2.5", Box::new(|x| if (1.0..=2.5).contains(&x) { 1.0 } else { 0.0 })),
        ("Gaussian 1 0.7", Box::new(|x| (-(x - 1.0) * (x - 1.0) / (2.0 * 0.49)).exp())),
        (
            "GaussianProduct 0.5 0.3 2 0.6",
            Box::new(|x| {
                let a = if x < 0.5 { (-(x - 0.5f64).powi(2) / (2.0 * 0.09)).exp() } else { 1.0 };
                let b = if x > 2.0 { (-(x - 2.0f64).powi(2) / (2.0 * 0.36)).exp() } else { 1.0 };
                a * b
            }),
        ),
        ("Bell 1 0.5 2", Box::new(|x| 1.0 / (1.0 + ((x - 1.0f64) / 0.5).abs().powf(4.0)))),
        ("Sigmoid 1 -4", Box::new(|x| sig(x, 1.0, -4.0))),
        ("SigmoidDifference 0 5 3 2", Box::new(|x| (sig(x, 0.0, 5.0) - sig(x, 2.0, 3.0)).abs())),
        ("SigmoidProduct 0 5 -3 2", Box::new(|x| sig(x, 0.0, 5.0) * sig(x, 2.0, -3.0))),
        (
            "PiShape 0 1 2 4",
            Box::new(|x| {
                let s = if x <= 0.0 {
                    0.0
                } else if x <= 0.5 {
                    2.0 * x * x
                } else if x < 1.0 {
                    1.0 - 2.0 * (x - 1.0) * (x - 1.0)
                } else {
                    1.0
                };
                let z = if x <= 2.0 {
                    1.0
                } else if x <= 3.0 {
                    1.0 - 2.0 * ((x - 2.0) / 2.0).powi(2)
                } else if x < 4.0 {
                    2.0 * ((x - 4.0) / 2.0).powi(2)
                } else {
                    0.0
                };
                s * z
            }),
        ),
        (
            "SShape 0 2",
            Box::new(|x: f64| {
                if x <= 0.0 {
                    0.0
                } else if x <= 1.0 {
                    2.0 * (x / 2.0).powi(2)
                } else if x < 2.0 {
                    1.0 - 2.0 * ((x - 2.0) / 2.0).powi(2)
                } else {
                    1.0
                }
            }),
        ),
        (
            "ZShape 0 2",
            Box::new(|x: f64| {
                if x <= 0.0 {
                    1.0
                } else if x <= 1.0 {
                    1.0 - 2.0 * (x / 2.0).powi(2)
                } else if x < 2.0 {
                    2.0 * ((x - 2.0) / 2.0).powi(2)
                } else {
                    0.0
                }
            }),
        ),
        (
            "Ramp 3 1",
            Box::new(|x| {
                if x >= 3.0 {
                    0.0
                } else if x <= 1.0 {
                    1.0
                } else {
                    (3.0 - x) / 2.0
                }
            }),
        ),
        (
            "Cosine 1 2",
            Box::new(|x: f64| {
                if (x - 1.0).abs() > 1.0 {
                    0.0
                } else {
                    0.5 * (1.0 + (std::f64::consts::PI * (x - 1.0)).cos())
                }
            }),
        ),
        ("Spike 1 2", Box::new(|x: f64| (-(5.0 * (x - 1.0)).abs()).exp())),
        ("Concave 1 3", Box::new(|x| if x < 3.0 { 2.0 / (5.0 - x) } else { 1.0 })),
        ("Concave 3 1", Box::new(|x| if x > 1.0 { 2.0 / (1.0 + x) } else { 1.0 })),
        ("Binary 1 inf", Box::new(|x| if x >= 1.0 { 1.0 } else { 0.0 })),
        ("Binary 1 -inf", Box::new(|x| if x <= 1.0 { 1.0 } else { 0.0 })),
        (
            "Discrete 0 0 1 1 3 0.5",
            Box::new(|x| {
                if x <= 0.0 {
                    0.0
                } else if x <= 1.0 {
                    x
                } else if x < 3.0 {
                    1.0 - 0.25 * (x - 1.0)
                } else {
                    0.5
                }
            }),
        ),
    ];
    let mut rng = SmallRng::seed_from_u64(13);
    for (spec, f) in &cases {
        let sys = probe(-2.0, 6.0, spec, "");
        let half = probe(-2.0, 6.0, &format!("{spec} 0.5"), "");
        for _ in 0..400 {
            let x: f64 = rng.random_range(-2.0..6.0);
            let want = f(x);
            let got = eval(&sys, &[x])[0];
            assert!((got - want).abs() <= 1e-12, "{spec} at {x}: {got} vs {want}");
            // The optional height scales the degree.
            let h = eval(&half, &[x])[0];
            assert!((h - 0.5 * want).abs() <= 1e-12, "{spec} height 0.5 at {x}: {h}");
        }
    }
    // Takagi–Sugeno consequents: Linear is Σ cᵢ xᵢ + c₀ of the (clamped) inputs.
    let lin = fll::read(
        "Engine: l\nInputVariable: a\n  range: 0 1\n  lock-range: true\n  term: all Rectangle 0 1\nInputVariable: b\n  range: -5 5\n  \
         term: all Rectangle -5 5\nOutputVariable: y\n  range: -100 100\n  defuzzifier: WeightedAverage\n  \
         term: l Linear 2 -3 0.5\nRuleBlock:\n  conjunction: Minimum\n  rule: if a is all and b is all then y is l\n",
    )
    .unwrap();
    assert_eq!(eval(&lin, &[0.25, 2.0])[0], 2.0 * 0.25 - 3.0 * 2.0 + 0.5);
    // lock-range clamps a = 7 to 1 before the consequent reads it.
    assert_eq!(eval(&lin, &[7.0, 2.0])[0], 2.0 - 6.0 + 0.5);
}

#[test]
fn fuzzylite_tolerance_and_the_matlab_profile_compare_differently() {
    // Within 1e-6 of the peak fuzzylite says "equal" (degree 1); MATLAB's exact comparison does not.
    let mut sys = probe(0.0, 2.0, "Triangle 0 1 2", "");
    let x = 1.0 - 5e-7;
    assert_eq!(eval(&sys, &[x])[0], 1.0);
    sys.set_profile(Profile::Matlab);
    assert_eq!(eval(&sys, &[x])[0], x);
}

#[test]
fn hedges_transform_the_degree() {
    let x = 0.3; // Ramp 0 1: μ = 0.3
    let cases: [(&str, f64); 7] = [
        ("", 0.3),
        ("not", 0.7),
        ("very", 0.09),
        ("somewhat", 0.3f64.sqrt()),
        ("extremely", 2.0 * 0.09),
        ("seldom", (0.15f64).sqrt()),
        ("not very", 1.0 - 0.09),
    ];
    for (h, want) in cases {
        let got = eval(&probe(0.0, 1.0, "Ramp 0 1", h), &[x])[0];
        assert!((got - want).abs() < 1e-15, "{h}: {got} vs {want}");
    }
    // Above ½ `extremely` and `seldom` take their other branch.
    let e = eval(&probe(0.0, 1.0, "Ramp 0 1", "extremely"), &[0.8])[0];
    assert!((e - (1.0 - 2.0 * 0.04)).abs() < 1e-15);
    let s = eval(&probe(0.0, 1.0, "Ramp 0 1", "seldom"), &[0.8])[0];
    assert!((s - (1.0 - 0.1f64.sqrt())).abs() < 1e-15);
    // `any` ignores the term: degree 1 everywhere, even where the term is 0.
    let any = fll::read(
        "Engine: a\nInputVariable: x\n  range: 0 1\n  term: t Ramp 0 1\nOutputVariable: y\n  range: 0 1\n  \
         defuzzifier: WeightedSum TakagiSugeno\n  default: 0\n  term: one Constant 1\nRuleBlock:\n  rule: if x is any then y is one\n",
    )
    .unwrap();
    assert_eq!(eval(&any, &[0.0])[0], 1.0);
}

/// `if a is r and/or b is r then y is one` with Ramp 0 1 on both inputs: y = T(a, b) or S(a, b).
fn norm_probe(op: &str, key: &str, name: &str) -> FuzzyEngine {
    let text = format!(
        "Engine: n\nInputVariable: a\n  range: 0 1\n  term: r Ramp 0 1\nInputVariable: b\n  range: 0 1\n  term: r Ramp 0 1\n\
         OutputVariable: y\n  range: 0 1\n  defuzzifier: WeightedSum TakagiSugeno\n  default: 0\n  term: one Constant 1\n\
         RuleBlock:\n  {key}: {name}\n  rule: if a is r {op} b is r then y is one\n"
    );
    fll::read(&text).unwrap()
}

#[test]
fn every_t_norm_and_s_norm_gives_its_formula() {
    let t: [(TNorm, fn(f64, f64) -> f64); 7] = [
        (TNorm::Minimum, |a, b| a.min(b)),
        (TNorm::AlgebraicProduct, |a, b| a * b),
        (TNorm::BoundedDifference, |a, b| (a + b - 1.0).max(0.0)),
        (TNorm::DrasticProduct, |a, b| if a.max(b) == 1.0 { a.min(b) } else { 0.0 }),
        (TNorm::EinsteinProduct, |a, b| a * b / (2.0 - (a + b - a * b))),
        (TNorm::HamacherProduct, |a, b| if a + b == 0.0 { 0.0 } else { a * b / (a + b - a * b) }),
        (TNorm::NilpotentMinimum, |a, b| if a + b > 1.0 { a.min(b) } else { 0.0 }),
    ];
    let s: [(SNorm, fn(f64, f64) -> f64); 9] = [
        (SNorm::Maximum, |a, b| a.max(b)),
        (SNorm::AlgebraicSum, |a, b| a + b - a * b),
        (SNorm::BoundedSum, |a, b| (a + b).min(1.0)),
        (SNorm::DrasticSum, |a, b| if a.min(b) == 0.0 { a.max(b) } else { 1.0 }),
        (SNorm::EinsteinSum, |a, b| (a + b) / (1.0 + a * b)),
        (SNorm::HamacherSum, |a, b| if a * b == 1.0 { 1.0 } else { (a + b - 2.0 * a * b) / (1.0 - a * b) }),
        (SNorm::NilpotentMaximum, |a, b| if a + b < 1.0 { a.max(b) } else { 1.0 }),
        (SNorm::NormalizedSum, |a, b| (a + b) / (a + b).max(1.0)),
        (SNorm::UnboundedSum, |a, b| a + b),
    ];
    let points = [(0.2, 0.3), (0.6, 0.7), (1.0, 0.4), (0.5, 0.25), (0.9, 0.95), (0.3, 1.0)];
    for (norm, f) in t {
        let sys = norm_probe("and", "conjunction", norm.name());
        for (a, b) in points {
            let want = f(a, b);
            assert!((eval(&sys, &[a, b])[0] - want).abs() < 1e-15, "{} ({a}, {b})", norm.name());
        }
    }
    for (norm, f) in s {
        let sys = norm_probe("or", "disjunction", norm.name());
        for (a, b) in points {
            let want = f(a, b);
            assert!((eval(&sys, &[a, b])[0] - want).abs() < 1e-15, "{} ({a}, {b})", norm.name());
        }
    }
}

/// A Mamdani system on `[0, 10]` whose single rule fires at the input's value `h` (Ramp 0 1 on
/// [0, 1]) and concludes the output term `term` with `implication`.
fn mamdani(term: &str, defuzzifier: &str, implication: &str, aggregation: &str) -> FuzzyEngine {
    let text = format!(
        "Engine: m\nInputVariable: h\n  range: 0 1\n  term: r Ramp 0 1\nOutputVariable: y\n  range: 0 10\n  \
         aggregation: {aggregation}\n  defuzzifier: {defuzzifier}\n  default: nan\n  term: t {term}\nRuleBlock:\n  \
         implication: {implication}\n  rule: if h is r then y is t\n"
    );
    fll::read(&text).unwrap()
}

#[test]
fn integral_defuzzifiers_match_hand_integration() {
    // Triangle 0 2 10 at full strength: the continuous centroid is (0 + 2 + 10) / 3 = 4; the
    // 1000-midpoint rule is within 1e-5 of it, and equal (to rounding) to the sum done here.
    let c = mamdani("Triangle 0 2 10", "Centroid 1000", "Minimum", "Maximum");
    let y = eval(&c, &[1.0])[0];
    assert!((y - 4.0).abs() < 1e-5, "{y}");
    let tri = |x: f64| if x < 2.0 { x / 2.0 } else { (10.0 - x) / 8.0 };
    let (mut num, mut den) = (0.0, 0.0);
    for i in 0..1000 {
        let x = (i as f64 + 0.5) * 0.01;
        num += x * tri(x);
        den += tri(x);
    }
    assert!((y - num / den).abs() < 1e-12);
    // Clipped at ½ by Minimum: a trapezoid 0..1..6..10 of height ½, centroid by hand:
    // areas/moments of the pieces [0,1] rise, [1,6] flat, [6,10] fall.
    let clipped = eval(&c, &[0.5])[0];
    let (a1, m1) = (0.25, 0.25 * 2.0 / 3.0);
    let (a2, m2) = (2.5, 2.5 * 3.5);
    let (a3, m3) = (1.0, 1.0 * (6.0 + 4.0 / 3.0));
    let want = (m1 + m2 + m3) / (a1 + a2 + a3);
    assert!((clipped - want).abs() < 1e-4, "{clipped} vs {want}");
    // AlgebraicProduct scales instead: the centroid does not move.
    let p = mamdani("Triangle 0 2 10", "Centroid 1000", "AlgebraicProduct", "Maximum");
    assert!((eval(&p, &[0.3])[0] - y).abs() < 1e-12);
    // A symmetric plateau: bisector, mean/smallest/largest of maximum.
    let sym = |d: &str| eval(&mamdani("Trapezoid 2 4 6 8", d, "Minimum", "Maximum"), &[1.0])[0];
    // fuzzylite 7's bisector: the midpoint whose running area is nearest half (pyfuzzylite: 4.995).
    assert!((sym("Bisector 1000") - 4.995).abs() < 1e-9);
    assert!((sym("MeanOfMaximum 1000") - 5.0).abs() < 1e-9);
    assert!((sym("SmallestOfMaximum 1000") - 4.005).abs() < 1e-9); // first midpoint >= 4
    assert!((sym("LargestOfMaximum 1000") - 5.995).abs() < 1e-9);
    // Nothing fires at h = 0: the default (nan).
    assert!(eval(&c, &[0.0])[0].is_nan());
}

#[test]
fn weighted_defuzzifiers_and_defaults() {
    let f = fll::read(
        "Engine: w\nInputVariable: x\n  range: 0 1\n  term: lo Ramp 1 0\n  term: hi Ramp 0 1\nOutputVariable: avg\n  range: 0 10\n  \
         defuzzifier: WeightedAverage\n  default: 7\n  term: a Constant 2\n  term: b Constant 8\nOutputVariable: sum\n  range: 0 10\n  \
         defuzzifier: WeightedSum\n  default: nan\n  term: a Constant 2\n  term: b Constant 8\nRuleBlock:\n  \
         rule: if x is lo then avg is a and sum is a\n  rule: if x is hi then avg is b and sum is b with 0.5\n",
    )
    .unwrap();
    let y = eval(&f, &[0.25]);
    let (w1, w2) = (0.75, 0.5 * 0.25);
    assert!((y[0] - (w1 * 2.0 + w2 * 8.0) / (w1 + w2)).abs() < 1e-15);
    assert!((y[1] - (w1 * 2.0 + w2 * 8.0)).abs() < 1e-15);
    // A NaN input fires nothing: every output takes its default.
    let n = eval(&f, &[f64::NAN]);
    assert_eq!(n[0], 7.0);
    assert!(n[1].is_nan());
}

#[test]
fn matlab_profile_samples_both_ends_and_falls_back_to_mid_range() {
    let text = std::fs::read_to_string(format!("{DATA}/tipper_matlab.fis")).unwrap();
    let r = fis::read_with(&text, Profile::Matlab, None).unwrap();
    // The padded trapmf (6 numbers for 4 parameters) is cut with a warning naming its line.
    assert_eq!(r.warnings.len(), 1);
    assert!(r.warnings[0].starts_with("line 27:"), "{:?}", r.warnings);
    let sys = r.system;
    // Hand computation at service = 5, food = 5: only rule 2 fires (good = 1): the `average`
    // triangle 10..15..20 unclipped. On MATLAB's 101 points x_k = 0.3 k its samples are
    // symmetric about 15, so the centroid is 15 exactly (to rounding).
    let y = eval(&sys, &[5.0, 5.0])[0];
    assert!((y - 15.0).abs() < 1e-12, "{y}");
    // A second method: the same sum over linspace(0, 30, 101) at service = 2, food = 5.
    let g = |x: f64, m: f64| (-(x - m) * (x - m) / (2.0 * 1.5 * 1.5)).exp();
    let (poor, good, excellent) = (g(2.0, 0.0), g(2.0, 5.0), g(2.0, 10.0));
    let tri = |x: f64, a: f64, b: f64, c: f64| {
        if x <= a || x >= c {
            0.0
        } else if x <= b {
            (x - a) / (b - a)
        } else {
            (c - x) / (c - b)
        }
    };
    let (mut num, mut den) = (0.0, 0.0);
    for k in 0..101 {
        let x = if k == 100 { 30.0 } else { k as f64 * 30.0 / 100.0 };
        let mu = tri(x, 0.0, 5.0, 10.0)
            .min(poor)
            .max(tri(x, 10.0, 15.0, 20.0).min(good))
            .max(tri(x, 20.0, 25.0, 30.0).min(excellent));
        num += mu * x;
        den += mu;
    }
    assert!((eval(&sys, &[2.0, 5.0])[0] - num / den).abs() < 1e-12);
    // Out of every term (MATLAB: nothing fires): the middle of the output range.
    let sparse = fis::read_with(
        &text
            .replace("MF1='poor':'gaussmf',[1.5 0]", "MF1='poor':'trimf',[0 1 2]")
            .replace("MF2='good':'gaussmf',[1.5 5]", "MF2='good':'trimf',[4 5 6]")
            .replace("MF3='excellent':'gaussmf',[1.5 10]", "MF3='excellent':'trimf',[8 9 10]"),
        Profile::Matlab,
        None,
    )
    .unwrap()
    .system;
    assert_eq!(eval(&sparse, &[3.0, 5.0])[0], 15.0);
    // MATLAB's som/lom pick the maximum point of smallest / largest absolute value.
    let plateau = "[System]\nName='p'\nType='mamdani'\nNumInputs=1\nNumOutputs=1\nNumRules=1\nAndMethod='min'\nOrMethod='max'\n\
        ImpMethod='min'\nAggMethod='max'\nDefuzzMethod='DEF'\n\n[Input1]\nName='x'\nRange=[0 1]\nNumMFs=1\nMF1='a':'trimf',[0 1 2]\n\n\
        [Output1]\nName='y'\nRange=[-10 10]\nNumMFs=1\nMF1='b':'trapmf',[-9 -8 -2 -1]\n\n[Rules]\n1, 1 (1) : 1\n";
    let d = |name: &str| {
        eval(&fis::read_with(&plateau.replace("DEF", name), Profile::Matlab, None).unwrap().system, &[1.0])[0]
    };
    assert!((d("som") - -2.0).abs() < 1e-12);
    assert!((d("lom") - -8.0).abs() < 1e-12);
    assert!((d("mom") - -5.0).abs() < 1e-12);
}

#[test]
fn fixtures_read_and_evaluate_as_computed_by_hand() {
    let hybrid = fuzzy_file::read_file(format!("{DATA}/hybrid_tip.fll").as_ref(), Profile::Fuzzylite, None)
        .unwrap()
        .system;
    assert_eq!(hybrid.n_inputs(), 2);
    assert_eq!(hybrid.n_outputs(), 2);
    assert_eq!(hybrid.blocks().len(), 2);
    // service = 5 (good = 1, poor = great = 0), food = 5 (bad = tasty = ½): the TS output is the
    // weighted average of rule 1 (w = 0 + ½ − 0 = ½, z = 5) and rule 2 (w = 1, z = 5 + 2.5 + 5).
    let y = eval(&hybrid, &[5.0, 5.0]);
    let want = (0.5 * 5.0 + 1.0 * 12.5) / 1.5;
    assert!((y[1] - want).abs() < 1e-12, "{}", y[1]);
    // lock-range clamps service = 12 to 10.
    assert_eq!(eval(&hybrid, &[12.0, 5.0]), eval(&hybrid, &[10.0, 5.0]));
    // CRLF, a BOM, no final newline; a chained rule reads an output's activation; lock-previous.
    let chained =
        fuzzy_file::read_file(format!("{DATA}/chained_crlf_bom.fll").as_ref(), Profile::Fuzzylite, None)
            .unwrap()
            .system;
    let mut mem = Memory::default();
    let mut y = [0.0; 2];
    chained.evaluate_with(&mut mem, None, &[0.0], &mut y).unwrap();
    assert!((y[0] - 0.75).abs() < 1e-9, "{y:?}"); // high, unclipped: symmetric about 0.75
    assert!((y[1] - 0.25).abs() < 1e-9, "{y:?}"); // power is high → inverse is low
                                                  // light = 0.5 is `dim` only: no rule concludes from it, so inverse keeps its previous value.
    chained.evaluate_with(&mut mem, None, &[0.5], &mut y).unwrap();
    assert!(y[0].is_nan());
    assert!((y[1] - 0.25).abs() < 1e-9);
    // Without memory the default.
    assert_eq!(eval(&chained, &[0.5])[1], 0.5);
}

// Boxed: a system is ~100 KB inline, and the test threads' stacks are 2 MB.
fn fixtures() -> Vec<(String, Box<FuzzyEngine>)> {
    let mut v = Vec::new();
    for name in ["hybrid_tip.fll", "chained_crlf_bom.fll", "tipper_matlab.fis", "sugeno_hedges.fis"] {
        let s = fuzzy_file::read_file(format!("{DATA}/{name}").as_ref(), Profile::Fuzzylite, None)
            .unwrap()
            .system;
        v.push((name.into(), s));
    }
    for (spec, h) in [
        ("Discrete 0 0 1 1 3 0.5 0.8", "very"),
        ("Cosine 1 2", "seldom"),
        ("Concave 1 3 0.25", "not extremely"),
    ] {
        v.push((spec.into(), Box::new(probe(-2.0, 6.0, spec, h))));
    }
    for t in TNorm::ALL {
        v.push((t.name().into(), Box::new(norm_probe("and", "conjunction", t.name()))));
    }
    for s in SNorm::ALL {
        v.push((s.name().into(), Box::new(norm_probe("or", "disjunction", s.name()))));
    }
    v.push((
        "fsmc".into(),
        Box::new(FuzzyEngine::from_two_input("fsmc", &PaperSystem::fsmc(), Profile::Fuzzylite).unwrap()),
    ));
    v
}

#[test]
fn fll_and_fis_round_trip_to_equal_systems() {
    let mut fis_ok = 0;
    for (name, sys) in fixtures() {
        let text = fll::write(&sys).unwrap();
        let back = Box::new(fll::read(&text).unwrap_or_else(|e| panic!("{name}: {e}\n{text}")));
        assert_eq!(back, sys, "{name} through .fll:\n{text}");
        assert_eq!(fll::write(&back).unwrap(), text);
        // .fis where it can express the system; otherwise an error, never a changed system.
        match fis::write(&sys) {
            Ok(t) => {
                let again = Box::new(fis::read(&t).unwrap_or_else(|e| panic!("{name}: {e}\n{t}")));
                assert_eq!(again, sys, "{name} through .fis:\n{t}");
                fis_ok += 1;
            }
            Err(e) => assert!(matches!(e, CoreError::Unsupported { format: ".fis", .. }), "{e}"),
        }
    }
    assert!(fis_ok >= 2, "{fis_ok}");
    // Every MATLAB membership function: read from .fis, it evaluates as the fuzzylite term with
    // the parameters reordered (written here by hand), and it round-trips through .fis.
    for (mf, params, fl_term) in [
        ("trimf", "[1 2 4]", "Triangle 1 2 4"),
        ("trapmf", "[0 1 2 4]", "Trapezoid 0 1 2 4"),
        ("gaussmf", "[0.7 2]", "Gaussian 2 0.7"),
        ("gauss2mf", "[0.3 1 0.6 2]", "GaussianProduct 1 0.3 2 0.6"),
        ("gbellmf", "[0.5 2 1.5]", "Bell 1.5 0.5 2"),
        ("sigmf", "[-4 1]", "Sigmoid 1 -4"),
        ("dsigmf", "[5 0 3 2]", "SigmoidDifference 0 5 3 2"),
        ("psigmf", "[5 0 -3 2]", "SigmoidProduct 0 5 -3 2"),
        ("pimf", "[0 1 2 4]", "PiShape 0 1 2 4"),
        ("smf", "[0 2]", "SShape 0 2"),
        ("zmf", "[0 2]", "ZShape 0 2"),
        ("rectmf", "[1 2.5]", "Rectangle 1 2.5"),
        ("rampmf", "[3 1]", "Ramp 3 1"),
        ("cosinemf", "[1 2]", "Cosine 1 2"),
        ("spikemf", "[1 2]", "Spike 1 2"),
        ("concavemf", "[1 3]", "Concave 1 3"),
        ("binarymf", "[1 inf]", "Binary 1 inf"),
        ("discretemf", "[0 0 1 1 3 0.5]", "Discrete 0 0 1 1 3 0.5"),
    ] {
        let text = format!(
            "[System]\nName='m'\nType='sugeno'\nNumInputs=1\nNumOutputs=1\nNumRules=1\nAndMethod='min'\nOrMethod='max'\n\
             ImpMethod='prod'\nAggMethod='sum'\nDefuzzMethod='wtsum'\n\n[Input1]\nName='x'\nRange=[-2 6]\nNumMFs=1\n\
             MF1='t':'{mf}',{params}\n\n[Output1]\nName='y'\nRange=[0 1]\nNumMFs=1\nMF1='one':'constant',[1]\n\n[Rules]\n1, 1 (1) : 1\n"
        );
        let a = Box::new(fis::read(&text).unwrap_or_else(|e| panic!("{mf}: {e}")));
        let b = probe(-2.0, 6.0, fl_term, "");
        for k in 0..=80 {
            let x = -2.0 + 0.1 * k as f64 + 0.003;
            let (ya, yb) = (eval(&a, &[x])[0], eval(&b, &[x])[0]);
            // The probe's default is 0, the .fis system's NaN: equal where the term is not 0.
            assert!(ya == yb || (ya.is_nan() && yb == 0.0), "{mf} at {x}: {ya} vs {yb}");
        }
        let again = Box::new(fis::read(&fis::write(&a).unwrap()).unwrap());
        assert_eq!(again, a, "{mf}");
    }
    // Shortest round-trip numbers: a value that needs 17 digits keeps them.
    let odd = probe(-2.0, 6.0, "Triangle 0.1 0.30000000000000004 3", "");
    assert!(fll::write(&odd).unwrap().contains("0.30000000000000004"));
    assert_eq!(fll::read(&fll::write(&odd).unwrap()).unwrap(), odd);
    // What .fis cannot say is refused: heights, two blocks, lock-range.
    assert!(fis::write(&probe(0.0, 1.0, "Ramp 0 1 0.5", "")).is_err());
    // Found by cargo-fuzz: a Takagi-Sugeno output over membership functions is not a .fis sugeno output.
    let inverse = probe(0.0, 1.0, "Ramp 0 1", "").clone();
    let text = fll::write(&inverse).unwrap().replace("term: one Constant 1", "term: one Triangle 0 0.5 1");
    assert!(matches!(fis::write(&fll::read(&text).unwrap()), Err(CoreError::Unsupported { .. })));
    // Found by cargo-fuzz: an output declared before the input, both with Discrete terms, reads
    // back equal (the point pool is laid out in variable order).
    let late = "Engine: late\nOutputVariable: y\n  range: 0 1\n  aggregation: Maximum\n  defuzzifier: Centroid 100\n  \
        term: d Discrete 0 0 0.5 1 1 0\nInputVariable: x\n  range: 0 1\n  term: e Discrete 0 1 1 0\nRuleBlock:\n  \
        implication: Minimum\n  rule: if x is e then y is d\n";
    let late = fll::read(late).unwrap();
    assert_eq!(fll::read(&fll::write(&late).unwrap()).unwrap(), late);
    // Found by cargo-fuzz: .fis has no rule-block names.
    let named = fll::read(
        &fll::write(&probe(0.0, 1.0, "Ramp 0 1", "")).unwrap().replace("RuleBlock: ", "RuleBlock: main"),
    )
    .unwrap();
    assert!(matches!(fis::write(&named), Err(CoreError::Unsupported { what: "a rule block's name", .. })));
    let all = fixtures();
    assert!(
        matches!(fis::write(&all[0].1), Err(CoreError::Unsupported { what, .. }) if what.contains("fis.rule_blocks"))
    );
}

#[test]
fn the_general_engine_reproduces_the_papers_fast_path() {
    let systems = [
        PaperSystem::fsmc(),
        PaperSystem::gain_tuner(5000.0, 15000.0).unwrap(),
        PaperSystem::slope_tuner(0.5, 5.0, SlopeRule::Shrink).unwrap(),
    ];
    for p in &systems {
        let g = FuzzyEngine::from_two_input("p", p, Profile::Fuzzylite).unwrap();
        let (lo1, hi1, lo2, hi2) = (p.input1().min(), p.input1().max(), p.input2().min(), p.input2().max());
        // A dense 1001 × 1001 grid over the ranges and a margin beyond them.
        let n = 1001;
        let mut worst = 0.0f64;
        for i in 0..n {
            for j in 0..n {
                let x1 = lo1 + (hi1 - lo1) * (1.2 * i as f64 / (n - 1) as f64 - 0.1);
                let x2 = lo2 + (hi2 - lo2) * (1.2 * j as f64 / (n - 1) as f64 - 0.1);
                let (a, b) = (p.evaluate(x1, x2), eval(&g, &[x1, x2])[0]);
                worst = worst.max((a - b).abs() / a.abs().max(1.0));
            }
        }
        assert!(worst <= 1e-15, "{worst:e}");
        // With exact comparisons (the matlab profile) the same bits at random points, including
        // ones within 1e-6 of a vertex.
        let mut m = g.clone();
        m.set_profile(Profile::Matlab);
        let mut rng = SmallRng::seed_from_u64(5);
        for _ in 0..20_000 {
            let near = |lo: f64, hi: f64, r: &mut SmallRng| {
                let k = r.random_range(0..7) as f64;
                lo + (hi - lo) * k / 6.0 + r.random_range(-2e-6..2e-6)
            };
            let (x1, x2) = if rng.random_bool(0.5) {
                (near(lo1, hi1, &mut rng), near(lo2, hi2, &mut rng))
            } else {
                (rng.random_range(lo1..hi1), rng.random_range(lo2..hi2))
            };
            assert_eq!(p.evaluate(x1, x2).to_bits(), eval(&m, &[x1, x2])[0].to_bits(), "({x1}, {x2})");
        }
        // Written to .fll and read back, the system is recognised as the fast path's table.
        let back = fll::read(&fll::write(&g).unwrap()).unwrap();
        assert_eq!(back.table_system().as_ref(), p.table_system());
    }
}

fn fll_base() -> String {
    std::fs::read_to_string(format!("{DATA}/hybrid_tip.fll")).unwrap()
}

fn fis_base() -> String {
    std::fs::read_to_string(format!("{DATA}/sugeno_hedges.fis")).unwrap()
}

/// Every malformed text is an error naming a line and column, never a panic.
#[test]
fn a_battery_of_malformed_files_gives_located_errors() {
    let mut bad: Vec<(String, Format, Vec<u8>)> = Vec::new();
    let fll_text = fll_base();
    let fis_text = fis_base();
    let mut add = |name: String, f: Format, t: String| bad.push((name, f, t.into_bytes()));
    // Truncations: each prefix that ends inside a definition.
    // A variable cut before its range; a file cut inside a word.
    let lines: Vec<&str> = fll_text.lines().collect();
    for k in 1..lines.len() {
        if lines[k].trim_start().starts_with("range:") {
            add(format!("fll truncated before line {}", k + 1), Format::Fll, lines[..k].join("\n"));
        }
    }
    for (after, keep) in [
        ("term: good Triangle", 3),
        ("if service is good then", 7),
        ("lock-range: true", 14),
        ("aggregation: Maximum", 16),
        ("then tip is mid", 11),
        ("term: mid Linear 1 0.5", 11),
        ("defuzzifier: WeightedAverage", 17),
        ("conjunction: AlgebraicProduct", 20),
    ] {
        let at = fll_text.find(after).unwrap() + keep;
        add(format!("fll cut at byte {at}"), Format::Fll, fll_text[..at].into());
    }
    let flines: Vec<&str> = fis_text.lines().collect();
    for k in [1, 5, 12, 19, 26, 33] {
        add(format!("fis truncated at line {k}"), Format::Fis, flines[..k].join("\n"));
    }
    // Unknown term types and wrong parameter counts, one per shape.
    for (shape, n) in [
        ("Triangle", 3),
        ("Trapezoid", 4),
        ("Rectangle", 2),
        ("Gaussian", 2),
        ("GaussianProduct", 4),
        ("Bell", 3),
        ("Sigmoid", 2),
        ("SigmoidDifference", 4),
        ("SigmoidProduct", 4),
        ("PiShape", 4),
        ("SShape", 2),
        ("ZShape", 2),
        ("Ramp", 2),
        ("Cosine", 2),
        ("Spike", 2),
        ("Concave", 2),
        ("Binary", 2),
    ] {
        let few = vec!["1"; n - 1].join(" ");
        let many = vec!["1"; n + 2].join(" ");
        add(
            format!("{shape} with {} parameters", n - 1),
            Format::Fll,
            fll_text.replace("term: good Triangle 0 5 10", &format!("term: good {shape} {few}")),
        );
        add(
            format!("{shape} with {} parameters", n + 2),
            Format::Fll,
            fll_text.replace("term: good Triangle 0 5 10", &format!("term: good {shape} {many}")),
        );
    }
    for unknown in ["Triangel", "Arc 0 1", "SemiEllipse 0 1", "Function x*2", "triangle 0 1 2"] {
        add(format!("unknown term {unknown}"), Format::Fll, fll_text.replace("Triangle 0 5 10", unknown));
    }
    for mf in ["trimff", "gaussmf", "linear"] {
        add(
            format!("fis bad mf {mf}"),
            Format::Fis,
            fis_text.replace("'sigmf',[6 0]", &format!("'{mf}',[1]")),
        );
    }
    // Unknown variables and terms in rules; bad syntax in rules.
    for (from, to) in [
        ("if service is good then tip is mid", "if servise is good then tip is mid"),
        ("if service is good then tip is mid", "if service is gud then tip is mid"),
        ("if service is good then tip is mid", "if service is good then tips is mid"),
        ("if service is good then tip is mid", "if service is good then tip is middle"),
        ("if service is good then tip is mid", "if service good then tip is mid"),
        ("if service is good then tip is mid", "if service is good tip is mid"),
        ("if service is good then tip is mid", "service is good then tip is mid"),
        ("if service is good then tip is mid", "if service is good then tip is mid with 1.5"),
        ("if service is good then tip is mid", "if service is good then tip is mid with x"),
        ("if service is good then tip is mid", "if service is good and then tip is mid"),
        ("if service is good then tip is mid", "if (service is good then tip is mid"),
        ("if service is good then tip is mid", "if service is good) then tip is mid"),
        ("if service is good then tip is mid", "if service is very very very very very good then tip is mid"),
        ("if service is good then tip is mid", "if service is good then tip is any"),
        ("if service is good then tip is mid", "if service is good then tip is mid and"),
        ("if service is good then tip is mid", "if service is good xor food is bad then tip is mid"),
        ("conjunction: Minimum", "conjunction: Minimun"),
        ("disjunction: Maximum", "disjunction: Max"),
        ("aggregation: Maximum", "aggregation: none"),
        ("implication: Minimum", "implication: none"),
        ("defuzzifier: Centroid 200", "defuzzifier: Centroid 0"),
        ("defuzzifier: Centroid 200", "defuzzifier: Centroid many"),
        ("defuzzifier: Centroid 200", "defuzzifier: Centroidal"),
        ("defuzzifier: WeightedAverage TakagiSugeno", "defuzzifier: WeightedAverage Tsukamoto"),
        ("activation: General", "activation: Highest 2"),
        ("lock-range: true", "lock-range: yes"),
        ("enabled: true", "enabled: 1"),
        ("default: 15", "default: inf"),
        ("range: 0 10\n  lock-range: true", "range: 10 0\n  lock-range: true"),
        ("range: 0 10\n  lock-range: true", "range: 0\n  lock-range: true"),
        ("range: 0 10\n  lock-range: true", "range: 0 inf\n  lock-range: true"),
        ("range: 0 10\n  lock-range: true", "range: nan 10\n  lock-range: true"),
        ("term: good Triangle 0 5 10", "term: good Triangle 0 nan 10"),
        ("term: good Triangle 0 5 10", "term: good Triangle 10 5 0"),
        ("term: good Triangle 0 5 10", "term: good Triangle 0 5 10 inf"),
        ("term: good Triangle 0 5 10", "term: good Gaussian 0 0"),
        ("term: good Triangle 0 5 10", "term: good Bell 0 inf 1"),
        ("term: good Triangle 0 5 10", "term: good Discrete 0 1 nan 0"),
        ("term: good Triangle 0 5 10", "term: good Discrete 3 1 1 0"),
        ("term: good Triangle 0 5 10", "term: good Constant 5"),
        ("term: mid Linear 1 0.5 5", "term: mid Linear 1 0.5 5 7"),
        ("term: mid Linear 1 0.5 5", "term: mid Linear 1 x 5"),
        ("term: mid Linear 1 0.5 5", "term: mid Linear"),
        ("term: good Triangle 0 5 10", "term: go-od Triangle 0 5 10"),
        // Found by cargo-fuzz: a rule word as a term name would not read back in a rule.
        ("term: good Triangle 0 5 10", "term: somewhat Triangle 0 5 10"),
        ("InputVariable: food", "InputVariable: then"),
        ("InputVariable: food", "InputVariable: service"),
        ("InputVariable: food", "InputVariable:"),
        ("Engine: hybrid_tip", "Engine: hybrid tip"),
        ("  description: service and food to tip", "  colour: blue"),
        ("  enabled: true\n  range: 0 10\n  lock-range: true", "  enabled true"),
        ("RuleBlock: sugeno", "RuleBlok: sugeno"),
    ] {
        assert!(fll_text.contains(from), "{from}");
        add(format!("fll `{to}`"), Format::Fll, fll_text.replacen(from, to, 1));
    }
    // .fis specifics.
    for (from, to) in [
        ("NumInputs=2", "NumInputs=3"),
        ("NumRules=4", "NumRules=5"),
        ("NumMFs=3", "NumMFs=4"),
        ("Type='sugeno'", "Type='tsk'"),
        ("Type='sugeno'", "Type=sugeno"),
        ("DefuzzMethod='wtaver'", "DefuzzMethod='centroid'"),
        ("DefuzzMethod='wtaver'", "DefuzzMethod='middle'"),
        ("AndMethod='prod'", "AndMethod='product'"),
        ("AndMethod='prod'", "AndMethod=''"),
        ("Range=[-1 1]", "Range=[1 -1]"),
        ("Range=[-1 1]", "Range=[-1]"),
        ("Range=[-1 1]", "Range=-1 1"),
        ("MF1='neg':'sigmf',[-6 0]", "MF1='neg':'sigmf',[-6 x]"),
        ("MF1='neg':'sigmf',[-6 0]", "MF1='neg':'sigmf',[-6]"),
        ("MF1='neg':'sigmf',[-6 0]", "MF1='neg','sigmf'"),
        ("MF1='neg':'sigmf',[-6 0]", "MF2='neg':'sigmf',[-6 0]"),
        ("MF1='neg':'sigmf',[-6 0]", "MF1=neg:'sigmf',[-6 0]"),
        ("1 -1, 1 1 (1) : 1", "1 -1 1 1 (1) : 1"),
        ("1 -1, 1 1 (1) : 1", "1 -1, 1 1 (1) : 3"),
        ("1 -1, 1 1 (1) : 1", "1 -1, 1 1 (2) : 1"),
        ("1 -1, 1 1 (1) : 1", "1 -1, 1 1 1 : 1"),
        ("1 -1, 1 1 (1) : 1", "4 -1, 1 1 (1) : 1"),
        ("1 -1, 1 1 (1) : 1", "1.7 -1, 1 1 (1) : 1"),
        ("1 -1, 1 1 (1) : 1", "0 0, 1 1 (1) : 1"),
        ("1 -1, 1 1 (1) : 1", "1 -1, 0 0 (1) : 1"),
        ("1 -1, 1 1 (1) : 1", "1 -1, 1 (1) : 1"),
        ("[Input2]", "[Input3]"),
        ("[Input2]", "[Inputs]"),
        ("[System]", "[Sistem]"),
        ("Name='a'", "Name='a b'"),
        ("Name='a'", "Colour='a'"),
        ("MF1='lo':'constant',[-5]", "MF1='very':'constant',[-5]"),
        // Found by cargo-fuzz: a multi-byte character inside a bracketed list.
        ("MF1='neg':'sigmf',[-6 0]", "MF1='neg':'sigmf',[-6\u{feff} 0]"),
        ("Range=[-1 1]", "Range=[\u{e9}-1 1]"),
        // Found by cargo-fuzz: two outputs of one name.
        ("Name='z'", "Name='y'"),
    ] {
        assert!(fis_text.contains(from), "{from}");
        add(format!("fis `{to}`"), Format::Fis, fis_text.replacen(from, to, 1));
    }
    // Very large or deep: 10 000 rules, 100 nested parentheses, a 2000-proposition rule.
    let mut many = fll_text.clone();
    for _ in 0..10_000 {
        many.push_str("  rule: if service is good then ts_tip is mid\n");
    }
    add("10 000 rules".into(), Format::Fll, many);
    let deep = format!("{}service is good{}", "(".repeat(100), ")".repeat(100));
    add(
        "100 nested parentheses".into(),
        Format::Fll,
        fll_text.replacen("if service is good then tip is mid", &format!("if {deep} then tip is mid"), 1),
    );
    let long = vec!["service is good"; 2000].join(" and ");
    add(
        "2000 propositions".into(),
        Format::Fll,
        fll_text.replacen("if service is good then tip is mid", &format!("if {long} then tip is mid"), 1),
    );
    // Empty and garbage.
    add("empty fll".into(), Format::Fll, String::new());
    add("empty fis".into(), Format::Fis, String::new());
    add("fis as fll".into(), Format::Fll, fis_text.clone());
    add("fll as fis".into(), Format::Fis, fll_text.clone());
    let mut bytes = fll_text.clone().into_bytes();
    bytes[300] = 0xff;
    bad.push(("non-UTF-8 fll".into(), Format::Fll, bytes));
    let mut bytes = fis_text.clone().into_bytes();
    bytes[50] = 0xc3;
    bad.push(("non-UTF-8 fis".into(), Format::Fis, bytes));
    assert!(bad.len() >= 100, "{}", bad.len());
    println!("{} malformed texts", bad.len());
    for (name, format, bytes) in &bad {
        match fuzzy_file::read_bytes(bytes, *format, "bad.txt", Profile::Fuzzylite, None) {
            Ok(_) => panic!("{name}: accepted"),
            Err(rafsmc::Error::Fuzzy { path, line, column, message }) => {
                assert_eq!(path, "bad.txt");
                assert!(line >= 1 && column >= 1, "{name}: line {line}, column {column}: {message}");
                assert!(!message.is_empty());
            }
            Err(e) => panic!("{name}: unlocated error {e}"),
        }
    }
    // The two ends of the battery, spelled out: the column points at the culprit.
    let e = fll::read(&fll_text.replacen("term: good Triangle 0 5 10", "term: good Triangel 0 5 10", 1))
        .unwrap_err();
    assert_eq!(
        e,
        CoreError::syntax(10, 14, &e.to_string().split(": ").skip(1).collect::<Vec<_>>().join(": "))
    );
    let CoreError::Syntax { line, column, message } = fll::read(&fll_text.replacen(
        "if service is good then tip is mid",
        "if service is gud then tip is mid",
        1,
    ))
    .unwrap_err() else {
        panic!()
    };
    assert_eq!((line, column), (47, 23));
    assert!(message.contains("\"gud\""), "{message}");
}

/// `rafsmc fuzzy eval` and `rafsmc fuzzy convert`.
#[test]
fn the_cli_evaluates_and_converts() {
    let exe = env!("CARGO_BIN_EXE_rafsmc");
    let out = std::process::Command::new(exe)
        .args(["fuzzy", "eval", &format!("{DATA}/hybrid_tip.fll"), "--grid", "3"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "service,food,tip,ts_tip");
    assert_eq!(lines.len(), 10);
    let row: Vec<f64> = lines[5].split(',').map(|c| c.parse().unwrap()).collect();
    assert_eq!(&row[..2], &[5.0, 5.0]);
    assert!((row[3] - 10.0).abs() < 1e-12, "{row:?}");
    let dir = std::env::temp_dir().join(format!("rafsmc-cli-fuzzy-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("in.csv");
    std::fs::write(&csv, "a,b\n0.5,2\n-1,0\n").unwrap();
    let o = dir.join("out.csv");
    let st = std::process::Command::new(exe)
        .args(["fuzzy", "eval", &format!("{DATA}/sugeno_hedges.fis"), "--input"])
        .arg(&csv)
        .arg("--csv")
        .arg(&o)
        .status()
        .unwrap();
    assert!(st.success());
    let got = std::fs::read_to_string(&o).unwrap();
    let sys = fis::read(&std::fs::read_to_string(format!("{DATA}/sugeno_hedges.fis")).unwrap()).unwrap();
    let want = eval(&sys, &[-1.0, 0.0]);
    assert_eq!(got.lines().nth(2).unwrap(), format!("-1,0,{},{}", want[0], want[1]));
    // convert .fis → .fll reads back to the same system; .fll with two blocks → .fis is refused.
    let fll_out = dir.join("s.fll");
    let st = std::process::Command::new(exe)
        .args(["fuzzy", "convert", &format!("{DATA}/sugeno_hedges.fis")])
        .arg(&fll_out)
        .status()
        .unwrap();
    assert!(st.success());
    assert_eq!(fll::read(&std::fs::read_to_string(&fll_out).unwrap()).unwrap(), sys);
    let bad = std::process::Command::new(exe)
        .args(["fuzzy", "convert", &format!("{DATA}/hybrid_tip.fll")])
        .arg(dir.join("h.fis"))
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("fis.rule_blocks"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// Whether output `o` is a fuzzylite-profile `Centroid` (whose sampled form may add its samples
/// from running sums, in another order than the on-the-spot form).
fn summed_centroid(sys: &FuzzyEngine, o: usize) -> bool {
    sys.profile() == Profile::Fuzzylite
        && matches!(
            sys.outputs()[o].defuzzifier,
            Some(rafsmc::core::fuzzy::general::Defuzzifier::Centroid { .. })
        )
}

/// The sampled output terms (`fill_samples`, used by `rafsmc::fuzzy_file::Evaluator` and the
/// binding) give the bits of computing every membership on the spot, for every fixture and
/// defuzzifier, but a fuzzylite `Centroid`, which may come from running sums instead: within
/// 1e-13 of its output range there.
#[test]
fn sampled_terms_give_the_same_bits() {
    let mut rng = SmallRng::seed_from_u64(21);
    let mut systems = fixtures();
    for d in
        ["Centroid 333", "Bisector 200", "MeanOfMaximum 500", "SmallestOfMaximum 100", "LargestOfMaximum 100"]
    {
        for (imp, agg) in [
            ("Minimum", "Maximum"),
            ("AlgebraicProduct", "Maximum"),
            ("Minimum", "AlgebraicSum"),
            ("EinsteinProduct", "Maximum"),
        ] {
            systems.push((format!("{d} {imp} {agg}"), Box::new(mamdani("Triangle 0 2 10", d, imp, agg))));
        }
    }
    for (name, sys) in &systems {
        let mut table = vec![0.0; sys.samples_len()];
        sys.fill_samples(&mut table).unwrap();
        let ranges: Vec<(f64, f64)> = sys.inputs().iter().map(|v| (v.min, v.max)).collect();
        for _ in 0..300 {
            let x: Vec<f64> = ranges.iter().map(|&(lo, hi)| rng.random_range(lo - 0.1..=hi + 0.1)).collect();
            let a = eval(sys, &x);
            let mut b = vec![0.0; sys.n_outputs()];
            sys.evaluate_with(&mut Memory::default(), Some(&table), &x, &mut b).unwrap();
            for (o, (&a, &b)) in a.iter().zip(&b).enumerate() {
                let span = sys.outputs()[o].max - sys.outputs()[o].min;
                if summed_centroid(sys, o) && !a.is_nan() {
                    assert!((a - b).abs() <= 1e-13 * span.max(1.0), "{name} at {x:?}: {a} vs {b}");
                } else {
                    assert_eq!(a.to_bits(), b.to_bits(), "{name} at {x:?}: {a} vs {b}");
                }
            }
        }
    }
}

/// The centroid from running sums (sampled fuzzylite `Centroid`, `Maximum` aggregation, terms
/// that rise to one peak and fall, activated terms that do not overlap) against numpy's pairwise
/// sum of the samples written here, over resolutions, degrees down to 1e-12 (where a plain
/// difference of running sums would lose digits), both implications and several terms at once;
/// and against the pass over the samples where the terms overlap (no sums then).
#[test]
fn the_centroid_from_running_sums_matches_the_sum_of_samples() {
    let mut rng = SmallRng::seed_from_u64(31);
    for res in [7, 100, 200, 333, 1000, 4097] {
        for imp in ["Minimum", "AlgebraicProduct"] {
            // Three terms apart (or, `far` false, the third a Gaussian, nonzero everywhere: it
            // overlaps the rest and the sums are not used), fired by three rules whose weights
            // bring the degrees down to 1e-13 (a Ramp's own degree is 0 within fuzzylite's 1e-6).
            for (far, w) in [
                (true, [1.0, 1.0, 1.0]),
                (true, [1e-9, 1.0, 1e-3]),
                (true, [1.0, 1e-12, 1e-6]),
                (false, [1.0, 1e-6, 1.0]),
            ] {
                let g = if far { "Triangle 7 8.5 10" } else { "Gaussian 8 0.7" };
                let text = format!(
                    "Engine: s\nInputVariable: a\n  range: 0 1\n  term: r Ramp 0 1\nInputVariable: b\n  range: 0 1\n  \
                     term: r Ramp 0 1\nInputVariable: c\n  range: 0 1\n  term: r Ramp 0 1\nOutputVariable: y\n  range: -2 10\n  \
                     aggregation: Maximum\n  defuzzifier: Centroid {res}\n  default: nan\n  term: lo Trapezoid -2 -1.5 0 1\n  \
                     term: mid Triangle 1.5 3 6.5\n  term: hi {g}\nRuleBlock:\n  implication: {imp}\n  \
                     rule: if a is r then y is lo with {}\n  rule: if b is r then y is mid with {}\n  \
                     rule: if c is r then y is hi with {}\n",
                    w[0], w[1], w[2]
                );
                let sys = fll::read(&text).unwrap();
                let mut table = vec![0.0; sys.samples_len()];
                sys.fill_samples(&mut table).unwrap();
                for _ in 0..40 {
                    let inputs: Vec<f64> = (0..3)
                        .map(|_| if rng.random_bool(0.3) { 1.0 } else { rng.random_range(0.01..1.0) })
                        .collect();
                    let d: Vec<f64> = (0..3).map(|t| w[t] * inputs[t]).collect();
                    let mut got = [0.0];
                    sys.evaluate_with(&mut Memory::default(), Some(&table), &inputs, &mut got).unwrap();
                    // The aggregate at each midpoint, and numpy's pairwise sums of it.
                    let dx = 12.0 / res as f64;
                    let (mut sy, mut sxy) = (Vec::new(), Vec::new());
                    for k in 0..res {
                        let x = -2.0 + (k as f64 + 0.5) * dx;
                        let tri = |a: f64, b: f64, c: f64| {
                            if x <= a || x >= c {
                                0.0
                            } else if x < b {
                                (x - a) / (b - a)
                            } else if x == b {
                                1.0
                            } else {
                                (c - x) / (c - b)
                            }
                        };
                        let lo = if !(-2.0..=1.0).contains(&x) {
                            0.0
                        } else if x < -1.5 {
                            (x + 2.0) / 0.5
                        } else if x <= 0.0 {
                            1.0
                        } else {
                            1.0 - x
                        };
                        let hi = if far {
                            tri(7.0, 8.5, 10.0)
                        } else {
                            (-(x - 8.0) * (x - 8.0) / (2.0 * 0.49)).exp()
                        };
                        let mu = [lo, tri(1.5, 3.0, 6.5), hi];
                        let y = (0..3)
                            .map(|t| if imp == "Minimum" { mu[t].min(d[t]) } else { mu[t] * d[t] })
                            .fold(0.0f64, f64::max);
                        sy.push(y);
                        sxy.push(y * x);
                    }
                    let want = pairwise(&sxy) / pairwise(&sy);
                    let tol = 1e-14;
                    assert!(
                        (got[0] - want).abs() <= tol * want.abs().max(1.0),
                        "resolution {res}, {imp}, far {far}, degrees {d:?}: {} vs {want}",
                        got[0]
                    );
                }
            }
        }
    }
}

/// The running sums are kept while they fit in `SUMS_MAX_VALUES` (a table of `r·(T + 1)` samples
/// plus `(r + 1)·(1 + 4T)` sums); past that the centroid is the pass over the samples, with numpy's
/// bits.
#[test]
fn running_sums_are_kept_up_to_their_cap() {
    use rafsmc::core::fuzzy::general::SUMS_MAX_VALUES;
    let sys = |res: usize| mamdani("Triangle 0 2 10", &format!("Centroid {res}"), "Minimum", "Maximum");
    assert_eq!(sys(1000).samples_len(), 1000 * 2 + 1001 * 5);
    let big = SUMS_MAX_VALUES / 5; // (r + 1)·5 > SUMS_MAX_VALUES
    assert_eq!(sys(big).samples_len(), big * 2);
    let s = sys(big);
    let mut table = vec![0.0; s.samples_len()];
    s.fill_samples(&mut table).unwrap();
    let mut sampled = [0.0];
    s.evaluate_with(&mut Memory::default(), Some(&table), &[0.4], &mut sampled).unwrap();
    assert_eq!(sampled[0].to_bits(), eval(&s, &[0.4])[0].to_bits());
}

/// numpy's `pairwise_sum` (block 128, 8 running sums), written out.
fn pairwise(a: &[f64]) -> f64 {
    let n = a.len();
    if n < 8 {
        let mut s = 0.0;
        for &v in a {
            s += v;
        }
        s
    } else if n <= 128 {
        let mut r = [0.0; 8];
        r.copy_from_slice(&a[..8]);
        let mut i = 8;
        while i < n - n % 8 {
            for j in 0..8 {
                r[j] += a[i + j];
            }
            i += 8;
        }
        let mut s = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
        while i < n {
            s += a[i];
            i += 1;
        }
        s
    } else {
        let n2 = n / 2 - (n / 2) % 8;
        pairwise(&a[..n2]) + pairwise(&a[n2..])
    }
}

/// A grid of `n × n` rules `if a is Ti and b is Tj then y is C(i+j)` over `n` triangles per input
/// on [-1, 1], weighted average over constants, with `conj` as the conjunction; and an `or` rule
/// and a hedged rule at the end, which are never skipped.
fn grid(n: usize, conj: &str) -> (FuzzyEngine, Vec<(f64, f64, f64)>) {
    let step = 2.0 / (n - 1) as f64;
    let tri: Vec<(f64, f64, f64)> = (0..n)
        .map(|i| (-1.0 + (i as f64 - 1.0) * step, -1.0 + i as f64 * step, -1.0 + (i as f64 + 1.0) * step))
        .collect();
    let mut t = String::from("Engine: grid\n");
    for v in ["a", "b"] {
        t += &format!("InputVariable: {v}\n  range: -1 1\n");
        for (i, (l, m, r)) in tri.iter().enumerate() {
            t += &format!("  term: T{i} Triangle {l} {m} {r}\n");
        }
    }
    t += "OutputVariable: y\n  range: -10 10\n  defuzzifier: WeightedAverage\n  default: nan\n";
    for k in 0..2 * n - 1 {
        t += &format!("  term: C{k} Constant {}\n", k as f64 * 0.37 - 1.1);
    }
    t += &format!("RuleBlock:\n  conjunction: {conj}\n  disjunction: Maximum\n  activation: General\n");
    for j in 0..n {
        for i in 0..n {
            t += &format!("  rule: if a is T{i} and b is T{j} then y is C{}\n", i + j);
        }
    }
    t += "  rule: if a is T0 or b is T1 then y is C1\n  rule: if a is very T2 then y is C3 with 0.5\n";
    (fll::read(&t).unwrap(), tri)
}

/// The engine evaluates only the rules that can fire (an index of the terms of nonzero degree,
/// up to and past 64 rules); a plain evaluation of every rule, written here from the
/// definitions, gives the same bits.
#[test]
fn skipping_rules_that_cannot_fire_changes_nothing() {
    let mu = |x: f64, (l, m, r): (f64, f64, f64)| {
        if x <= l || x >= r {
            0.0
        } else if x < m {
            (x - l) / (m - l)
        } else {
            (r - x) / (r - m)
        }
    };
    let mut rng = SmallRng::seed_from_u64(5);
    let mut checked = 0;
    for (n, conj) in [
        (7, "Minimum"),
        (9, "Minimum"),
        (7, "AlgebraicProduct"),
        (9, "AlgebraicProduct"),
        (9, "BoundedDifference"),
    ] {
        let (sys, tri) = grid(n, conj);
        let t: fn(f64, f64) -> f64 = match conj {
            "Minimum" => f64::min,
            "AlgebraicProduct" => |a, b| a * b,
            _ => |a: f64, b: f64| (a + b - 1.0).max(0.0),
        };
        'points: for _ in 0..3000 {
            let (a, b) = (rng.random_range(-1.0..=1.0), rng.random_range(-1.0..=1.0));
            // Away from the breakpoints, where fuzzylite's 1e-6 tolerance would take over.
            for &(l, m, r) in &tri {
                if [l, m, r].iter().any(|&p| (a - p).abs() < 1e-5 || (b - p).abs() < 1e-5) {
                    continue 'points;
                }
            }
            let (mut sum, mut weights) = (0.0, 0.0);
            let mut fire = |d: f64, k: usize| {
                if d > 0.0 {
                    sum += d * (k as f64 * 0.37 - 1.1);
                    weights += d;
                }
            };
            for j in 0..n {
                for i in 0..n {
                    fire(t(mu(a, tri[i]), mu(b, tri[j])), i + j);
                }
            }
            fire(mu(a, tri[0]).max(mu(b, tri[1])), 1);
            fire(0.5 * (mu(a, tri[2]) * mu(a, tri[2])), 3);
            let want = sum / weights;
            let got = eval(&sys, &[a, b])[0];
            assert_eq!(got.to_bits(), want.to_bits(), "{n}×{n} {conj} at ({a}, {b}): {got} vs {want}");
            checked += 1;
        }
    }
    assert!(checked > 14_000, "{checked} points checked");
}

/// fuzzylite's `Centroid` adds its samples in numpy's pairwise order (pyfuzzylite's
/// `(x * y).sum(axis=1) / y.sum(axis=1)`): the same bits as numpy's `pairwise_sum`, written here
/// from numpy's C source, over memberships written from the definition — at resolutions below,
/// at and past numpy's block of 128, and odd ones.
#[test]
fn the_centroid_adds_in_numpys_pairwise_order() {
    let mut rng = SmallRng::seed_from_u64(8);
    for res in [5, 100, 128, 200, 333, 1000, 4097] {
        let sys = mamdani("Triangle 0 2 10", &format!("Centroid {res}"), "Minimum", "Maximum");
        let mut table = vec![0.0; sys.samples_len()];
        sys.fill_samples(&mut table).unwrap();
        for _ in 0..50 {
            // One rule of degree `x` (a Ramp 0 1 on [0, 1]): the output triangle clipped at it.
            let x = rng.random_range(0.05..0.95);
            let d = x;
            let dx = 10.0 / res as f64;
            let xs: Vec<f64> = (0..res).map(|k| 0.0 + (k as f64 + 0.5) * dx).collect();
            let y: Vec<f64> = xs
                .iter()
                .map(|&v| {
                    let m = if v <= 0.0 || v >= 10.0 {
                        0.0
                    } else if v < 2.0 {
                        v / 2.0
                    } else {
                        (10.0 - v) / 8.0
                    };
                    m.min(d)
                })
                .collect();
            let xy: Vec<f64> = y.iter().zip(&xs).map(|(a, b)| a * b).collect();
            let want = pairwise(&xy) / pairwise(&y);
            let got = eval(&sys, &[x])[0];
            let mut sampled = [0.0];
            sys.evaluate_with(&mut Memory::default(), Some(&table), &[x], &mut sampled).unwrap();
            assert_eq!(got.to_bits(), want.to_bits(), "resolution {res}, x = {x}: {got} vs {want}");
            // Sampled, the one clipped triangle comes from running sums ([`Sums`]): rounding apart.
            assert!((sampled[0] - want).abs() <= 1e-13 * want.abs(), "sampled, resolution {res}, x = {x}");
        }
    }
}

/// `fuzzy_file::evaluate_rows` splits independent rows over threads: the same bits as one row at a
/// time for any thread count; a `lock-previous` system keeps its rows in order.
#[test]
fn rows_give_the_same_bits_on_any_thread_count() {
    let (grid, _) = grid(9, "Minimum");
    let path = format!("{DATA}/tipper_matlab.fis");
    let tipper =
        fuzzy_file::read_file(std::path::Path::new(&path), Profile::Fuzzylite, Some(200)).unwrap().system;
    let locked = "Engine: locked\nInputVariable: x\n  range: 0 1\n  term: low Ramp 0.5 0\nOutputVariable: y\n  range: 0 1\n  \
                  lock-previous: true\n  defuzzifier: WeightedAverage\n  default: 0.25\n  term: c Constant 0.75\n\
                  RuleBlock:\n  rule: if x is low then y is c\n";
    let locked = fll::read(locked).unwrap();
    assert!(locked.is_stateful() && !grid.is_stateful());
    let mut rng = SmallRng::seed_from_u64(13);
    for sys in [&grid, &*tipper, &locked] {
        let ni = sys.n_inputs();
        let ranges: Vec<(f64, f64)> = sys.inputs().iter().map(|v| (v.min, v.max)).collect();
        let x: Vec<f64> =
            (0..9000 * ni).map(|i| rng.random_range(ranges[i % ni].0..=ranges[i % ni].1)).collect();
        let mut table = vec![0.0; sys.samples_len()];
        sys.fill_samples(&mut table).unwrap();
        let mut want = vec![0.0; 9000];
        let mut mem = Memory::default();
        for (xi, yi) in x.chunks_exact(ni).zip(want.chunks_exact_mut(1)) {
            sys.evaluate_with(&mut mem, Some(&table), xi, yi).unwrap();
        }
        for threads in [Some(1), Some(2), Some(3), None] {
            let mut y = vec![0.0; 9000];
            fuzzy_file::evaluate_rows(sys, &table, &mut Memory::default(), &x, &mut y, threads).unwrap();
            let bits = |v: &[f64]| v.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&y), bits(&want), "{} on {threads:?} threads", sys.name);
        }
        let err =
            fuzzy_file::evaluate_rows(sys, &table, &mut Memory::default(), &x[1..], &mut [0.0; 9000], None);
        let err = err.expect_err("a ragged batch is refused").to_string();
        assert!(err.contains("fuzzy.rows"), "{}: {err}", sys.name);
        assert_eq!(fuzzy_file::pieces(sys, 9000, 2), if sys.is_stateful() { 1 } else { 16 }, "{}", sys.name);
        assert_eq!(fuzzy_file::pieces(sys, 3000, 2), if sys.is_stateful() { 1 } else { 5 }, "{}", sys.name);
        assert_eq!(fuzzy_file::pieces(sys, 9000, 1), 1, "{}: one thread is the calling thread", sys.name);
        assert_eq!(fuzzy_file::pieces(sys, 1023, 2), 1, "{}: a small batch stays on one thread", sys.name);
    }
}

/// `FuzzyEngine::evaluate_rows` takes the rows of a common system eight at a time
/// (`batches()`): each row has the bits of one row at a time, the memory ends the same, for any
/// batch length, with NaN rows (their block goes one row at a time) and inputs off the ranges
/// or on the terms' breakpoints; systems it does not batch go one row at a time.
#[test]
fn rows_in_blocks_give_the_bits_of_one_row_at_a_time() {
    let tipper_text = std::fs::read_to_string(format!("{DATA}/tipper_matlab.fis")).unwrap();
    let read = |text: &str, profile| {
        fuzzy_file::read_text(text, Format::Fis, "t", profile, Some(200)).unwrap().system
    };
    let tipper = read(&tipper_text, Profile::Fuzzylite);
    let product = read(&tipper_text.replace("ImpMethod='min'", "ImpMethod='prod'"), Profile::Fuzzylite);
    let overlapping = read(&tipper_text.replace("[10 15 20]", "[8 15 22]"), Profile::Fuzzylite);
    let sums = read(&tipper_text.replace("OrMethod='max'", "OrMethod='probor'"), Profile::Fuzzylite);
    // The grids without their hedged rule (a hedge is not batched).
    // (Boxed: a system holds its capacities inline, and ten of them would fill a test
    // thread's stack.)
    let plain = |n, conj| {
        let text = fll::write(&grid(n, conj).0).unwrap();
        let keep: Vec<&str> = text.lines().filter(|l| !l.contains(" very ")).collect();
        Box::new(fll::read(&keep.join("\n")).unwrap())
    };
    let (grid_min, grid_prod, grid_einstein) =
        (plain(9, "Minimum"), plain(7, "AlgebraicProduct"), plain(5, "EinsteinProduct"));
    let mut grid_matlab = grid_min.clone();
    grid_matlab.set_profile(Profile::Matlab);
    let table7 =
        Box::new(FuzzyEngine::from_two_input("fsmc", &PaperSystem::fsmc(), Profile::Fuzzylite).unwrap());
    let locked_range = Box::new(fll::read(
        "Engine: lr\nInputVariable: x\n  range: 0 1\n  lock-range: true\n  term: low Ramp 0.5 0\n  term: high Ramp 0.5 1\n\
         OutputVariable: y\n  range: 0 1\n  lock-range: true\n  defuzzifier: WeightedSum\n  default: nan\n  \
         term: c Constant 0.75\n  term: d Constant 2\nRuleBlock:\n  rule: if x is low then y is c\n  \
         rule: if x is high then y is d with 0.5\n",
    )
    .unwrap());
    let mut batched: Vec<(String, &FuzzyEngine)> = vec![
        ("tipper".into(), &*tipper),
        ("tipper, product".into(), &*product),
        ("tipper, overlapping outputs".into(), &*overlapping),
        ("tipper, algebraic sum".into(), &*sums),
        ("grid min".into(), &*grid_min),
        ("grid product".into(), &*grid_prod),
        ("grid einstein".into(), &*grid_einstein),
        ("grid matlab".into(), &*grid_matlab),
        ("7x7".into(), &*table7),
        ("locked range".into(), &*locked_range),
    ];
    for (name, sys) in &batched {
        assert!(sys.batches(), "{name} goes eight rows at a time");
    }
    let fixtures = fixtures();
    let unbatched: Vec<&str> =
        fixtures.iter().filter(|(_, s)| !s.batches()).map(|(n, _)| n.as_str()).collect();
    // (Hedges, a hybrid of two defuzzifiers, a chained output, the integral defuzzifiers other
    // than Centroid; every t-norm and s-norm probe and the tipper are batched.)
    let one_at_a_time = [
        "hybrid_tip.fll",
        "chained_crlf_bom.fll",
        "sugeno_hedges.fis",
        "Discrete 0 0 1 1 3 0.5 0.8",
        "Cosine 1 2",
        "Concave 1 3 0.25",
    ];
    assert_eq!(unbatched, one_at_a_time, "the fixtures that go one row at a time");
    batched.extend(fixtures.iter().map(|(n, s)| (n.clone(), &**s)));
    let mut rng = SmallRng::seed_from_u64(29);
    for (name, sys) in batched {
        let ni = sys.n_inputs();
        let no = sys.n_outputs();
        let mut table = vec![0.0; sys.samples_len()];
        sys.fill_samples(&mut table).unwrap();
        // Off the ranges by a margin, and now and then on a breakpoint of the terms.
        let marks: Vec<Vec<f64>> = sys
            .inputs()
            .iter()
            .map(|v| {
                v.terms
                    .iter()
                    .flat_map(|t| {
                        let mut p = [0.0; 4];
                        let k = t.shape.params(&mut p);
                        p[..k].to_vec()
                    })
                    .collect()
            })
            .collect();
        for len in [1usize, 7, 8, 9, 16, 63, 64, 67, 1000] {
            let x: Vec<f64> = (0..len * ni)
                .map(|i| {
                    let v = &sys.inputs()[i % ni];
                    let m = &marks[i % ni];
                    match rng.random_range(0..20) {
                        0 if len > 20 => f64::NAN,
                        1..=3 if !m.is_empty() => m[rng.random_range(0..m.len())],
                        _ => rng.random_range(v.min - 1.0..=v.max + 1.0),
                    }
                })
                .collect();
            let (mut want, mut mem_want) = (vec![0.0; len * no], Memory::default());
            for (xi, yi) in x.chunks_exact(ni).zip(want.chunks_exact_mut(no)) {
                sys.evaluate_with(&mut mem_want, Some(&table), xi, yi).unwrap();
            }
            let (mut y, mut mem) = (vec![0.0; len * no], Memory::default());
            sys.evaluate_rows(&mut mem, Some(&table), &x, &mut y).unwrap();
            let bits = |v: &[f64]| v.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&y), bits(&want), "{name}, {len} rows");
            let memory = |m: &Memory| {
                let (v, p) = m.values();
                (bits(&v), bits(&p))
            };
            assert_eq!(
                memory(&mem),
                memory(&mem_want),
                "{name}, {len} rows: the memory ends as one row at a time leaves it"
            );
            // A sample table of the wrong length is refused, batched or not.
            let err =
                sys.evaluate_rows(&mut mem, Some(&[0.0; 3]), &x, &mut y).expect_err("a short sample table");
            assert!(err.to_string().contains("fuzzy.samples"), "{name}: {err}");
        }
    }
}
