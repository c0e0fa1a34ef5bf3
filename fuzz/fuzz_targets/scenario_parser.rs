//! Any text through the scenario parser and the expansion guard: it either parses into a
//! checked scenario set or returns an input error; it never panics or runs away.
#![no_main]

use libfuzzer_sys::fuzz_target;
use ridesweep::error::ErrorKind;
use ridesweep::scenario::{Expansion, Scenarios};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    match Scenarios::parse(text, "fuzz.toml", std::path::Path::new("/nonexistent")) {
        Ok(file) => {
            // Expand only what stays small: the parser bounds every list, not the product.
            let small = file.sweeps.iter().all(|s| s.classes.len() * s.seeds.len() <= 64)
                && file.factors.iter().map(|(_, l)| l.len()).product::<usize>() <= 64;
            if small {
                if let Err(e) = Expansion::new(&file, None) {
                    assert_eq!(e.kind, ErrorKind::Input, "{e}");
                }
            }
        }
        Err(e) => assert_eq!(e.kind, ErrorKind::Input, "{e}"),
    }
});
