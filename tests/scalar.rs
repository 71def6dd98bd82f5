//! The controllers' scalar (core `scalar`): `f32` sine and cosine against f64 references, and the
//! `f64` instantiation's use of libm.
use rafsmc::core::scalar::{sincos_f32, Real, SINCOS_F32_RANGE};
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

/// Largest absolute error of `sincos_f32` against f64 `sincos` of the same (f32) argument.
fn worst_error(points: impl Iterator<Item = f32>) -> (f64, f32) {
    let mut worst = (0.0_f64, 0.0_f32);
    for x in points {
        let (s, c) = sincos_f32(x);
        let (s64, c64) = libm::sincos(x as f64);
        let err = (s as f64 - s64).abs().max((c as f64 - c64).abs());
        if err > worst.0 {
            worst = (err, x);
        }
    }
    worst
}

#[test]
fn sincos_f32_is_within_8e_8_on_ten_million_points() {
    let mut rng = SmallRng::seed_from_u64(18);
    // The joints' range, densely, then the whole reduced range.
    let near = (0..5_000_000).map(|_| rng.random_range(-7.0_f32..7.0));
    let (e_near, x_near) = worst_error(near);
    let mut rng = SmallRng::seed_from_u64(19);
    let far = (0..5_000_000).map(|_| rng.random_range(-SINCOS_F32_RANGE..SINCOS_F32_RANGE));
    let (e_far, x_far) = worst_error(far);
    println!(
        "sincos_f32 worst error: {e_near:.3e} at {x_near} (|x| < 7), {e_far:.3e} at {x_far} (|x| ≤ 8192)"
    );
    assert!(e_near <= 8e-8, "{e_near:e} at x = {x_near}");
    assert!(e_far <= 8e-8, "{e_far:e} at x = {x_far}");
}

#[test]
fn sincos_f32_is_exact_at_quadrant_points_and_defers_beyond_its_range() {
    assert_eq!(sincos_f32(0.0), (0.0, 1.0));
    let (s, c) = sincos_f32(core::f32::consts::FRAC_PI_2);
    assert!((s - 1.0).abs() <= f32::EPSILON && c.abs() < 1e-7);
    let (s, c) = sincos_f32(-core::f32::consts::PI);
    assert!(s.abs() < 1e-7 && (c + 1.0).abs() <= f32::EPSILON);
    for x in [1e5_f32, -3e7, f32::MAX] {
        assert_eq!(sincos_f32(x), libm::sincosf(x), "x = {x}");
    }
    let (s, c) = sincos_f32(f32::NAN);
    assert!(s.is_nan() && c.is_nan());
    let (s, c) = sincos_f32(f32::INFINITY);
    assert!(s.is_nan() && c.is_nan());
}

#[test]
fn f64_sincos_is_libms_and_constants_round_once() {
    let mut rng = SmallRng::seed_from_u64(3);
    for _ in 0..10_000 {
        let x: f64 = rng.random_range(-10.0..10.0);
        let (a, b) = x.sincos();
        let (c, d) = libm::sincos(x);
        assert_eq!((a.to_bits(), b.to_bits()), (c.to_bits(), d.to_bits()));
    }
    assert_eq!(<f32 as Real>::c(0.1), 0.1_f32);
    assert_eq!(<f64 as Real>::c(0.1).to_bits(), 0.1_f64.to_bits());
    assert_eq!(<f32 as Real>::c(1e300), f32::INFINITY);
    assert_eq!(<f32 as Real>::NAME, "f32");
    assert_eq!(1.5_f32.to_bits_u64(), 1.5_f32.to_bits() as u64);
}
