//! Shared joint sines and cosines: the small-angle rotation against direct `sin_cos`.
use nalgebra::Vector3;
use rafsmc::core::model::trig::{sin_cos_small, JointTrig, SMALL_ANGLE};
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

#[test]
fn the_small_angle_series_match_sin_and_cos_to_rounding() {
    let mut rng = SmallRng::seed_from_u64(11);
    for _ in 0..100_000 {
        let d: f64 = rng.random_range(-SMALL_ANGLE..=SMALL_ANGLE);
        let (s, cm1) = sin_cos_small(d);
        // sin δ to a relative 2 ulp; cos δ − 1 against 1 − cos δ = 2 sin²(δ/2), computed without cancellation.
        assert!((s - d.sin()).abs() <= 2.0 * f64::EPSILON * d.abs(), "sin {d:e}");
        let want = -2.0 * (0.5 * d).sin().powi(2);
        assert!((cm1 - want).abs() <= 4.0 * f64::EPSILON * want.abs(), "cos - 1 {d:e}");
    }
    assert_eq!(sin_cos_small(0.0), (0.0, 0.0));
}

#[test]
fn advancing_equals_direct_evaluation_within_rounding() {
    // `advanced` rotates to the exact q + δ, `sin_cos(q_new)` sees q + δ rounded (by up to
    // ulp(q_new)/2), so the two may differ by that much plus ~2 ulp of the results.
    let mut rng = SmallRng::seed_from_u64(12);
    let mut worst: f64 = 0.0;
    for _ in 0..20_000 {
        let q = Vector3::from_fn(|_, _| rng.random_range(-10.0..10.0));
        // Mostly RK4-sized moves, some at the threshold, some beyond it (direct evaluation).
        let scale = [1e-6, 1e-3, SMALL_ANGLE, 0.5][rng.random_range(0..4)];
        let dq = Vector3::from_fn(|_, _| rng.random_range(-scale..=scale));
        let q_new = q + dq;
        let moved = JointTrig::new(&q).advanced(&q_new, &dq);
        let exact = JointTrig::new(&q_new);
        for i in 0..3 {
            let bound = 2.0 * f64::EPSILON + 0.5 * f64::EPSILON * q_new[i].abs();
            let err = (moved.sin[i] - exact.sin[i]).abs().max((moved.cos[i] - exact.cos[i]).abs());
            worst = worst.max(err / bound);
        }
    }
    assert!(worst <= 1.0, "worst error / bound = {worst}");
}

#[test]
fn a_non_finite_move_is_evaluated_directly() {
    let q = Vector3::new(0.1, 0.2, 0.3);
    let dq = Vector3::new(f64::NAN, 0.0, f64::INFINITY);
    let t = JointTrig::new(&q).advanced(&(q + dq), &dq);
    assert!(t.sin[0].is_nan() && t.cos[0].is_nan());
    let base = JointTrig::new(&q);
    assert_eq!((t.sin[1], t.cos[1]), (base.sin[1], base.cos[1])); // δ = 0 moves nothing
    assert!(t.sin[2].is_nan());
}
