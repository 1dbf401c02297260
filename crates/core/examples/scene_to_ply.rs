//! Write a scene's world-space triangles as a binary PLY (positions and
//! normals, three vertices a triangle), for renderers that read PLY:
//! `scripts/mitsuba-bench.py` and `scripts/mitsuba-equal-time.py` render
//! the same geometry in Mitsuba 3.
//!
//! Usage: cargo run --release --example scene_to_ply -- [SCENE.gltf|.glb] OUT.ply
//! (the built-in scene without SCENE).

use std::io::Write;
use std::path::PathBuf;

use mediancut_core::scene::{Scene, default_scene};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<PathBuf> = std::env::args_os().skip(1).map(PathBuf::from).collect();
    let (scene, out) = match args.as_slice() {
        [out] => (default_scene(), out),
        [scene, out] => (Scene::load_gltf(scene)?, out),
        _ => return Err("usage: scene_to_ply [SCENE.gltf|.glb] OUT.ply".into()),
    };
    let n = scene.triangles.len();
    let mut bytes = format!(
        "ply\nformat binary_little_endian 1.0\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\nproperty float nx\nproperty float ny\nproperty float nz\nelement face {n}\nproperty list uchar int vertex_indices\nend_header\n",
        3 * n
    )
    .into_bytes();
    for t in &scene.triangles {
        let flat = t.geometric_normal().normalize_or_zero();
        let normals = t.normals.unwrap_or([flat; 3]);
        for (p, nrm) in t.positions.iter().zip(normals) {
            for c in p.to_array().into_iter().chain(nrm.to_array()) {
                bytes.extend_from_slice(&c.to_le_bytes());
            }
        }
    }
    for i in 0..n as i32 {
        bytes.push(3);
        for v in [3 * i, 3 * i + 1, 3 * i + 2] {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
    }
    std::fs::File::create_new(out)
        .map_err(|e| {
            format!(
                "{}: {e} (an existing file is never overwritten)",
                out.display()
            )
        })?
        .write_all(&bytes)?;
    println!("{}: {n} triangles of {}", out.display(), scene.name);
    Ok(())
}
