//! Shared by the `.fll` and `.fis` targets: reading never panics; a system that reads writes back
//! to text that reads to an equal system, and evaluates without panicking.
use rafsmc::core::fuzzy::general::{fis, fll, Profile};
use rafsmc::fuzzy_file::{self, Format};

pub fn exercise(data: &[u8], format: Format) {
    for profile in [Profile::Fuzzylite, Profile::Matlab] {
        let Ok(loaded) = fuzzy_file::read_bytes(data, format, "fuzz", profile, None) else { return };
        let sys = loaded.system;
        if let Ok(text) = fll::write(&sys) {
            let back = fll::read_with(&text, profile, None).expect("written .fll reads back");
            assert_eq!(back, *sys, "round trip through .fll");
        }
        if let Ok(text) = fis::write(&sys) {
            let back = fis::read_with(&text, profile, None).expect("written .fis reads back").system;
            assert_eq!(back, *sys, "round trip through .fis");
        }
        let n = sys.n_inputs();
        let mut y = vec![0.0; sys.n_outputs()];
        for x in [0.0, 1.0, -1e3, 0.5, f64::NAN] {
            sys.evaluate(&vec![x; n], &mut y).expect("sizes match");
        }
    }
}
