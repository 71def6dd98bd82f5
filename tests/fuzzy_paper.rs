//! The paper's fuzzy systems (core `fuzzy::paper`): hand-computed values and the properties of
//! Sec. 4, 6 and 7.
use rafsmc::core::fuzzy::paper::FSMC_TABLE;
use rafsmc::core::fuzzy::{PaperSystem, SlopeRule};
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * b.abs().max(1.0)
}

#[test]
fn table_1_is_the_clamped_index_sum() {
    for (j, row) in FSMC_TABLE.iter().enumerate() {
        for (i, &o) in row.iter().enumerate() {
            assert_eq!(o as i32, (i as i32 + j as i32 - 3).clamp(0, 6), "cell s={i}, ṡ={j}");
        }
    }
}

#[test]
fn fsmc_hand_computed_values() {
    let f = PaperSystem::fsmc();
    // Z, Z → Z.
    assert_eq!(f.evaluate(0.0, 0.0), 0.0);
    // On a centre: s = PS, ṡ = Z → PS = 1/3.
    assert!(close(f.evaluate(1.0 / 3.0, 0.0), 1.0 / 3.0));
    // Corner and beyond the range (saturation): PB, PB → PB = 1.
    assert_eq!(f.evaluate(1.0, 1.0), 1.0);
    assert_eq!(f.evaluate(2.0, 5.0), 1.0);
    // s = NB, ṡ = PB → Z.
    assert!(close(f.evaluate(-1.0, 1.0), 0.0));
    // Between centres: s = 1/6 is half Z, half PS; ṡ = Z → (0 + 1/3) / 2.
    assert!(close(f.evaluate(1.0 / 6.0, 0.0), 1.0 / 6.0));
    // s = ṡ = 0.5: PS/PM halves each; rules PS,PS→PM, PM,PS→PB, PS,PM→PB, PM,PM→PB, all w = 0.5.
    assert!(close(f.evaluate(0.5, 0.5), (2.0 / 3.0 + 3.0) / 4.0));
    // s = 0.1 (μZ 0.7, μPS 0.3), ṡ = −0.2 (μNS 0.6, μZ 0.4):
    // Z,NS→NS w .6; PS,NS→Z w .3; Z,Z→Z w .4; PS,Z→PS w .3 → (−.6/3 + .3/3) / 1.6 = −0.0625.
    assert!(close(f.evaluate(0.1, -0.2), -0.0625));
}

#[test]
fn fsmc_is_odd_bounded_and_reaches_with_the_sign_of_s() {
    let f = PaperSystem::fsmc();
    let mut rng = SmallRng::seed_from_u64(21);
    for _ in 0..20_000 {
        let (s, sd) = (rng.random_range(-1.5..1.5), rng.random_range(-1.5..1.5));
        let u = f.evaluate(s, sd);
        assert!((u + f.evaluate(-s, -sd)).abs() <= 1e-15, "not odd at ({s}, {sd})");
        assert!(u.abs() <= 1.0);
        if s * sd > 0.0 {
            assert!(u * s > 0.0, "uf({s}, {sd}) = {u} has not the sign of s");
        }
    }
}

#[test]
fn gain_tuner_hand_computed_values() {
    let f = PaperSystem::gain_tuner(5000.0, 15000.0).unwrap();
    let step = 10000.0 / 6.0;
    assert!(close(f.evaluate(0.0, 0.0), 5000.0));
    for (e, ed) in [(0.05, 0.05), (-0.05, 0.05), (0.05, -0.05), (-0.05, -0.05), (0.3, -1.0)] {
        assert!(close(f.evaluate(e, ed), 15000.0), "corner ({e}, {ed})");
    }
    // Edge of the range on one input: distance 3 → VB... index 3 = M = 10000.
    assert!(close(f.evaluate(0.05, 0.0), 10000.0));
    // On centres: e = PM (distance 2), ė = NS (distance 1) → index 3.
    assert!(close(f.evaluate(2.0 / 60.0, -1.0 / 60.0), 10000.0));
    // Halfway between Z and PS on e: (5000 + 5000 + step) / 2.
    assert!(close(f.evaluate(0.5 / 60.0, 0.0), 5000.0 + step / 2.0));
}

#[test]
fn gain_tuner_is_even_monotone_and_bounded() {
    let f = PaperSystem::gain_tuner(5000.0, 15000.0).unwrap();
    let mut rng = SmallRng::seed_from_u64(22);
    for _ in 0..20_000 {
        let (e, ed) = (rng.random_range(-0.08..0.08), rng.random_range(-0.08..0.08));
        let k = f.evaluate(e, ed);
        assert!((5000.0..=15000.0).contains(&k));
        for (a, b) in [(-e, ed), (e, -ed), (-e, -ed)] {
            assert!((f.evaluate(a, b) - k).abs() <= 1e-9, "not even at ({e}, {ed})");
        }
        // Growing |e| or |ė| never lowers K.
        let d = rng.random_range(0.0..0.02);
        assert!(f.evaluate(e.abs() + d, ed) >= k - 1e-9);
        assert!(f.evaluate(e, ed.abs() + d) >= k - 1e-9);
    }
}

#[test]
fn slope_tuners() {
    let shrink = PaperSystem::slope_tuner(0.5, 5.0, SlopeRule::Shrink).unwrap();
    assert!(close(shrink.evaluate(0.0, 0.0), 5.0));
    assert!(close(shrink.evaluate(0.05, -0.05), 0.5));
    assert!(close(shrink.evaluate(0.05, 0.0), 2.75));
    let grow = PaperSystem::slope_tuner(0.5, 5.0, SlopeRule::Grow).unwrap();
    assert!(close(grow.evaluate(0.0, 0.0), 0.5));
    assert!(close(grow.evaluate(-0.05, 0.05), 5.0));
    // shrink and grow mirror each other about the middle of the range.
    let mut rng = SmallRng::seed_from_u64(23);
    for _ in 0..1000 {
        let (e, ed) = (rng.random_range(-0.06..0.06), rng.random_range(-0.06..0.06));
        assert!((shrink.evaluate(e, ed) + grow.evaluate(e, ed) - 5.5).abs() < 1e-12);
        assert!(shrink.evaluate(e, ed) > 0.0);
    }
    assert!(SlopeRule::from_name("sideways").is_err_and(|e| e.to_string().contains("shrink|grow")));
}

#[test]
fn paired_supervisors_equal_two_evaluations_bit_for_bit() {
    // The K and Λ supervisors read the same (e, ė), so evaluate_pair locates the firing rules once;
    // the answer must be the two separate evaluations exactly, inside, outside and at the edges of
    // the range, and for a NaN input.
    let k = PaperSystem::gain_tuner(20_000.0, 50_000.0).unwrap();
    let lam = PaperSystem::slope_tuner(10.0, 100.0, SlopeRule::Shrink).unwrap();
    assert!(k.shares_firing_with(&lam));
    let mut rng = SmallRng::seed_from_u64(21);
    let mut points: Vec<(f64, f64)> =
        (0..20_000).map(|_| (rng.random_range(-0.08..0.08), rng.random_range(-0.08..0.08))).collect();
    let grid = [-0.06, -0.05, -0.05 / 3.0, 0.0, 0.05 / 3.0, 0.05, 0.06];
    points.extend(grid.iter().flat_map(|&a| grid.iter().map(move |&b| (a, b))));
    points.extend([(f64::NAN, 0.01), (0.01, f64::NAN)]);
    for (e, ed) in points {
        let (a, b) = k.evaluate_pair(&lam, e, ed);
        assert_eq!(a.to_bits(), k.evaluate(e, ed).to_bits(), "K at ({e}, {ed})");
        assert_eq!(b.to_bits(), lam.evaluate(e, ed).to_bits(), "Λ at ({e}, {ed})");
    }
    assert_eq!(k.evaluate_pair(&lam, f64::NAN, 0.0), (20_000.0, 10.0));
    // Systems on different input ranges do not share, and the pair falls back to two evaluations.
    let fsmc = PaperSystem::fsmc();
    assert!(!k.shares_firing_with(&fsmc));
    assert_eq!(k.evaluate_pair(&fsmc, 0.5, -0.2), (k.evaluate(0.5, -0.2), fsmc.evaluate(0.5, -0.2)));
}
