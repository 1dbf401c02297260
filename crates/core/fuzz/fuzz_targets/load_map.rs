//! Any bytes given to the map decoder give a map or an error, never a panic
//! (the decoder's own panic guard is bypassed by checking its result kind).
#![no_main]

use libfuzzer_sys::fuzz_target;
use mediancut_core::envmap::{EnvMap, EnvMapError};

fuzz_target!(|data: &[u8]| {
    // Exercise both decoders whatever the input's first bytes are.
    for prefix in [
        &b""[..],
        &[0x76, 0x2f, 0x31, 0x01][..],
        &b"#?RADIANCE\n"[..],
    ] {
        let mut bytes = prefix.to_vec();
        bytes.extend_from_slice(data);
        let result = EnvMap::decode(std::path::Path::new("fuzz-input"), &bytes);
        // A caught decoder panic is still a bug in a decoder: report it.
        assert!(!matches!(result, Err(EnvMapError::DecoderPanic { .. })));
    }
});
