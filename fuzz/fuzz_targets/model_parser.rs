//! Fuzzes the model-file parser and resolver (`model::parse_str`) on arbitrary text, and the
//! symbolic derivation (`Derivation::new`) on the small models that resolve.
//!
//! Any panic, stack overflow or time-out is a bug: bad model text must give a `ModelError`.
#![no_main]

use libfuzzer_sys::fuzz_target;
use robodyn_codegen::derivation::Derivation;
use robodyn_codegen::model;

/// Largest input handed to the derivation: its cost grows quickly with the chain length, and the
/// fuzzer is after malformed inputs, not big robots.
const MAX_DERIVE_BYTES: usize = 4096;
/// Largest chain handed to the derivation.
const MAX_DERIVE_JOINTS: usize = 2;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(robot) = model::parse_str(text, "fuzz.toml", "fuzz") else {
        return;
    };
    if text.len() <= MAX_DERIVE_BYTES && robot.joints.len() <= MAX_DERIVE_JOINTS {
        let _ = Derivation::new(&robot);
    }
});
