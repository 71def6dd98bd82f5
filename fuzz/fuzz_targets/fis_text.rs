//! Arbitrary bytes as a `.fis` file (see `fuzzy_text.rs` for what is checked).
#![no_main]
use libfuzzer_sys::fuzz_target;

#[path = "fuzzy_text.rs"]
mod fuzzy_text;

fuzz_target!(|data: &[u8]| fuzzy_text::exercise(data, rafsmc::fuzzy_file::Format::Fis));
