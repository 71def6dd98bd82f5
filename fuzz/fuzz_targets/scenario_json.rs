//! Arbitrary text as a JSON scenario: parse, validate, build, step. Errors are fine; panics are not.
#![no_main]
use libfuzzer_sys::fuzz_target;

#[path = "common.rs"]
mod common;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        if let Ok(s) = rafsmc::scenario_io::from_json(text) {
            common::exercise(s);
        }
    }
});
