//! Arbitrary JSON as a 7×7 fuzzy-system definition, then evaluated at points taken from the input.
//! Outputs must never be NaN for non-NaN inputs, and the fast path must equal the full evaluation.
#![no_main]
use libfuzzer_sys::fuzz_target;
use rafsmc::core::fuzzy::PaperSystem;

fuzz_target!(|data: &[u8]| {
    if data.len() < 16 {
        return;
    }
    let (head, body) = data.split_at(16);
    let x1 = f64::from_le_bytes(head[..8].try_into().unwrap());
    let x2 = f64::from_le_bytes(head[8..].try_into().unwrap());
    let Ok(text) = std::str::from_utf8(body) else { return };
    let Ok(f) = serde_json::from_str::<PaperSystem>(text) else { return };
    for (a, b) in [(x1, x2), (0.0, 0.0), (x2, x1), (-x1, 1e300)] {
        let y = f.evaluate(a, b);
        let full = f.evaluate_full(a, b);
        if !a.is_nan() && !b.is_nan() {
            assert!(!y.is_nan(), "NaN output at ({a}, {b})");
            if f.has_fast_path() {
                assert_eq!(y.to_bits(), full.to_bits(), "fast {y} != full {full} at ({a}, {b})");
            }
        }
        assert!(f.try_evaluate(a, b).is_ok() != (a.is_nan() || b.is_nan()));
    }
    let _ = f.surface(3, 2);
});
