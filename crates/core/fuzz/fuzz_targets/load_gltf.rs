//! Any glTF given to the scene loader, as JSON (.gltf) or binary (.glb),
//! gives a scene or a refusal, never a panic, an abort or a hang; and a
//! panic the importer's own guard caught (`SceneError::ImporterPanic`:
//! damage our checks let through) is a finding too.
//!
//! The mutator knows glTF's structure (`glTF_mutator.rs`): besides
//! libFuzzer's byte mutations, it sets one field of the JSON (in a .glb,
//! of its JSON chunk) to an edge value: -1, 0, 2^31, 2^32, 2^53, a huge
//! float, a string, null, an empty array or object.
#![no_main]

use libfuzzer_sys::{fuzz_mutator, fuzz_target};
use mediancut_core::scene::{Scene, SceneError};

#[path = "../src/gltf_mutator.rs"]
mod gltf_mutator;

fuzz_target!(|data: &[u8]| {
    // Each process writes its input to a file of its own: the loader reads
    // paths, and resolves the file's relative URIs beside it, in
    // MEDIANCUT_FUZZ_DIR when set (scripts/fuzz.sh puts the seed models'
    // buffers and images there, so that their .gltf seeds load whole).
    let dir = std::env::var_os("MEDIANCUT_FUZZ_DIR")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| {
            std::env::temp_dir().join(format!("mediancut-fuzz-{}", std::process::id()))
        });
    std::fs::create_dir_all(&dir).unwrap();
    let name = if data.starts_with(b"glTF") {
        "input.glb"
    } else {
        "input.gltf"
    };
    let path = dir.join(name);
    std::fs::write(&path, data).unwrap();
    if let Err(SceneError::ImporterPanic { message, .. }) = Scene::load_gltf(&path) {
        panic!("the importer panicked on input our checks let through: {message}");
    }
});

fuzz_mutator!(|data: &mut [u8], size: usize, max_size: usize, seed: u32| {
    gltf_mutator::mutate(data, size, max_size, seed)
});
