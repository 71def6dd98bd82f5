//! `rafsmc_core::lane`: the lane vector's sine and cosine against `libm::sincos`, bit for bit, on
//! the arguments where libm changes path (its high-word thresholds, multiples of π/2 and their
//! neighbours, tiny, huge and non-finite values) and on random ones.
use rafsmc::core::lane::Lanes;
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

fn same(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

/// Checks every argument through lanes of width `L` (the arguments in turn, so each lane sees
/// every kind of neighbour); returns how many were checked.
fn check<const L: usize>(xs: &[f64]) -> usize {
    let mut n = 0;
    for chunk in xs.chunks(L) {
        let mut v = [0.5; L];
        v[..chunk.len()].copy_from_slice(chunk);
        let (s, c) = Lanes(v).sin_cos();
        for l in 0..chunk.len() {
            let (ws, wc) = libm::sincos(v[l]);
            assert!(
                same(s.0[l], ws) && same(c.0[l], wc),
                "L = {L}, x = {:e} ({:#018x}): lanes ({:e}, {:e}), libm ({:e}, {:e})",
                v[l],
                v[l].to_bits(),
                s.0[l],
                c.0[l],
                ws,
                wc
            );
            n += 1;
        }
    }
    n
}

fn check_all_widths(xs: &[f64]) -> usize {
    check::<1>(xs);
    check::<2>(xs);
    check::<8>(xs);
    // Shifted by one so a lane group of 4 mixes the paths differently too.
    check::<4>(&xs[1.min(xs.len())..]);
    check::<4>(xs)
}

/// Each of libm's high-word thresholds, one below and one above, with several low words, both
/// signs.
fn thresholds() -> Vec<f64> {
    let his: [u32; 11] = [
        0x3e46_a09e, // 2⁻²⁷·√2: below, (x, 1)
        0x3fe9_21fb, // π/4: below, no reduction
        0x4002_d97c, // 3π/4
        0x400f_6a7a, // 5π/4
        0x4012_d97c, // 3π/2 (medium)
        0x4015_fdbc, // 7π/4
        0x4019_21fb, // 2π (medium)
        0x401c_463b, // 9π/4
        0x4139_21fb, // 2²⁰·π/2: above, the large reduction
        0x3ff9_21fb, // π/2 (medium by its low 20 bits)
        0x4009_21fb, // π
    ];
    let lows = [0u32, 1, 0x5440_0000, 0x5444_2d18, 0x7fff_ffff, 0xffff_ffff, 0x1234_5678];
    let mut xs = Vec::new();
    for hi in his {
        for h in [hi - 1, hi, hi + 1] {
            for lo in lows {
                let x = f64::from_bits((u64::from(h) << 32) | u64::from(lo));
                xs.push(x);
                xs.push(-x);
            }
        }
    }
    xs
}

#[test]
fn lane_sin_cos_has_libms_bits_at_every_path_threshold() {
    let xs = thresholds();
    assert_eq!(check_all_widths(&xs), 462);
}

#[test]
fn lane_sin_cos_has_libms_bits_near_multiples_of_half_pi() {
    // k·π/2 and its neighbours within 40 ulps: where the first reduction round cancels and libm
    // takes a second or third.
    let mut xs = Vec::new();
    let ks = (-300i64..=300).chain([1 << 10, 12_345, (1 << 20) - 1, 1 << 20, -(1 << 19) - 7]);
    for k in ks {
        let x0 = k as f64 * core::f64::consts::FRAC_PI_2;
        let mut up = x0;
        let mut down = x0;
        xs.push(x0);
        for _ in 0..40 {
            up = up.next_up();
            down = down.next_down();
            xs.push(up);
            xs.push(down);
        }
    }
    assert_eq!(check_all_widths(&xs), xs.len());
    assert!(xs.len() > 48_000);
}

#[test]
fn lane_sin_cos_has_libms_bits_on_special_and_random_arguments() {
    let mut xs = vec![
        0.0,
        -0.0,
        f64::MIN_POSITIVE,
        -f64::MIN_POSITIVE,
        f64::from_bits(1),
        -f64::from_bits(3),
        1e-300,
        1.4e-8,
        1.5e-8,
        f64::MAX,
        f64::MIN,
        1e22,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NAN,
        -f64::NAN,
    ];
    let mut rng = SmallRng::seed_from_u64(0x51c0);
    for _ in 0..40_000 {
        xs.push(rng.random_range(-8.0..8.0));
    }
    for _ in 0..20_000 {
        xs.push(rng.random_range(-2e6..2e6));
    }
    for _ in 0..20_000 {
        // Log-uniform magnitudes from 1e-12 to 1e12, either sign.
        let m = 10f64.powf(rng.random_range(-12.0..12.0));
        xs.push(if rng.random::<bool>() { m } else { -m });
    }
    for _ in 0..5_000 {
        // Any bit pattern at all.
        xs.push(f64::from_bits(rng.random::<u64>()));
    }
    assert_eq!(check_all_widths(&xs), xs.len());
}
