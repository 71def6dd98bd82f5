//! Arbitrary bytes as an MCAP log: `read_log_bytes` gives a run (a prefix of whole chunks, with
//! its recovery note) or an error, never a panic, an abort or an allocation of a size the bytes
//! declare (`scripts/fuzz` runs this target under `-malloc_limit_mb`). Seeds: a 0.3 s log and
//! damaged copies of it (`fuzz/seeds/log_bytes`, made by `python/tests/damage.py`).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(run) = rafsmc::log::read_log_bytes(data, "fuzz.mcap") {
        let n = run.trajectory.len();
        assert_eq!(run.log_times.len(), n, "one log time per sample");
        assert!(run.trajectory.q.len() == n && run.trajectory.d_est.len() == n);
        if let Some(r) = &run.recovery {
            assert_eq!(r.samples, n);
        }
    }
});
