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
