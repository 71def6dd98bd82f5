//! Performance indices (core `metrics`) on signals with known integrals.
use nalgebra::Vector3;
use rafsmc::core::MetricsAccumulator;

#[test]
fn indices_of_a_linear_error_and_a_square_wave_torque() {
    // e(t) = (t, −2t, 0.5) on [0, 2] with h = 1e-3: the trapezoid rule is exact for linear e.
    let h = 1e-3;
    let n = 2000;
    let mut acc = MetricsAccumulator::new(h);
    for k in 0..=n {
        let t = k as f64 * h;
        acc.push_error(k, t, &Vector3::new(t, -2.0 * t, 0.5));
        if k < n {
            // u alternates ±3 on joint 0, constant 4 on joint 1.
            let s = if k % 2 == 0 { 3.0 } else { -3.0 };
            acc.push_torque(&Vector3::new(s, 4.0, 0.0));
        }
    }
    let m = acc.metrics();
    let close = |a: f64, b: f64| (a - b).abs() < 1e-9 * b.abs().max(1.0);
    assert!(close(m.iae[0], 2.0) && close(m.iae[1], 4.0) && close(m.iae[2], 1.0), "{:?}", m.iae);
    // ITAE of t·t over [0, 2] = 8/3; trapezoid error h²·(b−a)/12·f'' = 1e-6·2/12·2.
    assert!((m.itae[0] - 8.0 / 3.0).abs() < 1e-6, "{}", m.itae[0]);
    assert!((m.ise[1] - 4.0 * 8.0 / 3.0).abs() < 1e-5);
    assert!(close(m.max_abs_e[1], 4.0));
    // 1 ms grid at h = 1 ms: every sample counts. Σ_{k=0}^{2000} k·1e-3 = 2001.
    assert!(close(m.iae_sum[0], 2001.0) && close(m.iae_sum[2], 0.5 * 2001.0));
    assert!(close(m.rms_u[0], 3.0) && close(m.rms_u[1], 4.0) && m.rms_u[2] == 0.0);
    // Total variation: 1999 jumps of 6 over 2 s.
    assert!(close(m.chattering[0], 1999.0 * 6.0 / 2.0) && m.chattering[1] == 0.0);
}

#[test]
fn paper_sums_use_a_1ms_grid() {
    let h = 2e-5;
    let mut acc = MetricsAccumulator::new(h);
    for k in 0..=500 {
        acc.push_error(k, k as f64 * h, &Vector3::new(1.0, 0.0, 0.0));
    }
    // k = 0, 50, …, 500: 11 grid points in 10 ms.
    assert_eq!(acc.metrics().iae_sum[0], 11.0);
    assert!((acc.metrics().iae[0] - 0.01).abs() < 1e-15);
}

#[test]
fn the_grid_sums_count_every_multiple_of_the_grid_whatever_indices_arrive() {
    // h = 2e-5: the grid is every 50th index. Indices in order, then jumps forward and back,
    // repeats and a restart at 0: each push at a multiple of 50 counts its |e| once.
    let h = 2e-5;
    let mut ks: Vec<usize> = (0..=230).collect();
    ks.extend([300, 301, 349, 350, 350, 351, 40, 49, 50, 51, 0, 1, 2, 1000, 999, 1050, 1099, 1100]);
    let mut acc = MetricsAccumulator::new(h);
    for &k in &ks {
        acc.push_error(k, k as f64 * h, &Vector3::new(1.0, 2.0, 0.0));
    }
    let on_grid = ks.iter().filter(|&&k| k % 50 == 0).count();
    // 0, 50, 100, 150, 200; 300, 350, 350; 50; 0; 1000, 1050, 1100.
    assert_eq!(on_grid, 13);
    assert_eq!(acc.metrics().iae_sum, [on_grid as f64, 2.0 * on_grid as f64, 0.0]);
}

#[test]
fn an_accumulator_turned_off_keeps_its_indices_and_restarts_its_integrals_when_on() {
    let h = 1e-3;
    let mut acc = MetricsAccumulator::new(h);
    let e = Vector3::new(1.0, 0.0, 0.0);
    for k in 0..=10 {
        acc.push_error(k, k as f64 * h, &e);
        acc.push_torque(&Vector3::new(k as f64, 0.0, 0.0));
    }
    let before = acc.metrics();
    assert!((before.iae[0] - 0.01).abs() < 1e-15);
    acc.set_enabled(false);
    assert!(!acc.is_enabled());
    for k in 11..=20 {
        acc.push_error(k, k as f64 * h, &Vector3::new(5.0, 5.0, 5.0));
        acc.push_torque(&Vector3::new(100.0, 0.0, 0.0));
    }
    // Off: nothing changed (rms and chattering are per pushed torque, so they stay too).
    assert_eq!(acc.metrics(), before);
    acc.set_enabled(true);
    // On again at k = 30: the gap 10 → 30 is not integrated, the next interval is.
    acc.push_error(30, 30.0 * h, &e);
    assert_eq!(acc.metrics().iae, before.iae);
    acc.push_error(31, 31.0 * h, &e);
    assert!((acc.metrics().iae[0] - 0.011).abs() < 1e-15);
}
