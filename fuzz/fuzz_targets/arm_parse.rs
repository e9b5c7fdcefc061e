//! Fuzz target: any text as an arm file; parsing must never panic, and accepted parameters are
//! physical (validated) and round-trip through the canonical form.
#![no_main]

use arm_model::ArmParams;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(p) = ArmParams::from_toml_str(text, "fuzz.toml") {
        assert!(p.validate("fuzz.toml").is_ok());
        let back = ArmParams::from_toml_str(&p.to_toml_string(), "back.toml").expect("round trip");
        assert_eq!(p, back);
    }
});
