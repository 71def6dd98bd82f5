//! Puts `memory.x` on the linker's path and the host's test vectors (`RAFSMC_M4_VECTORS`, a file
//! written by `tests/embedded.rs`) into `OUT_DIR/vectors.bin` for `include_bytes!`.
use std::{env, fs, path::PathBuf};

fn main() {
    let out = PathBuf::from(env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    fs::copy("memory.x", out.join("memory.x")).expect("memory.x is readable");
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rerun-if-changed=memory.x");
    println!("cargo:rerun-if-env-changed=RAFSMC_M4_VECTORS");
    let vectors = out.join("vectors.bin");
    match env::var_os("RAFSMC_M4_VECTORS") {
        Some(path) => {
            let path = PathBuf::from(path);
            println!("cargo:rerun-if-changed={}", path.display());
            fs::copy(&path, &vectors).unwrap_or_else(|e| panic!("RAFSMC_M4_VECTORS={}: {e}", path.display()));
        }
        // No vectors: an empty set (the firmware then only calibrates and exits).
        None => fs::write(&vectors, b"RFMV\x01\0\0\0\0\0\0\0").expect("OUT_DIR is writable"),
    }
}
