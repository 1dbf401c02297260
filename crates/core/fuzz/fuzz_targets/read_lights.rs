//! Any lights.json given to the reader gives a light set or a refusal,
//! never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use mediancut_core::LightSet;

fuzz_target!(|data: &[u8]| {
    let dir = std::env::temp_dir().join(format!("mediancut-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("lights.json");
    std::fs::write(&path, data).unwrap();
    let _ = LightSet::read_json(&path);
});
