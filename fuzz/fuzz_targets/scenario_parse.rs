//! Fuzz target: any text as a scenario file; loading must never panic, and a scenario that
//! loads serializes and loads back to the same value.
#![no_main]

use libfuzzer_sys::fuzz_target;
use scenarios::Scenario;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(s) = Scenario::from_toml_str(text, "fuzz.toml", Path::new("/nonexistent")) {
        let back = s.to_toml_string().expect("a loaded scenario serializes");
        let again = Scenario::from_toml_str(&back, "fuzz-back.toml", Path::new("/nonexistent"))
            .expect("a serialized scenario loads");
        assert_eq!(s, again);
    }
});
