//! Our decoders judged by a peer's encoders: shared models put through
//! glTF-Transform's `quantize` (KHR_mesh_quantization), `meshopt`
//! (EXT_meshopt_compression with quantization and its filters) and `webp`
//! (EXT_texture_webp), and Basis Universal's KTX2 encoder (ETC1S and
//! UASTC, KHR_texture_basisu), by `scripts/gltf-transform-variants.sh`, render as
//! the originals do, with the same seed; their lossless twins (`meshopt
//! --level medium`, without filters, against `quantize`; `webp --lossless`
//! against the PNGs) decode bit for bit to the same triangles and texels;
//! and the `draco` variant is refused with the command that converts it.
//!
//! CI makes the variants (npm @gltf-transform/cli) and names their folder
//! in MEDIANCUT_PEER_VARIANTS; without it each test says it was skipped.
use crate::common;

use std::path::PathBuf;

use common::{Job, context, look_at, render};
use glam::Vec3;
use mediancut_core::envmap::{EnvMap, EnvTransform};
use mediancut_core::image::Image;
use mediancut_core::scene::{Camera, Scene, SceneError, Triangle};
use mediancut_gpu::Mode;

const MODELS: [&str; 2] = ["CesiumMilkTruck", "WaterBottle"];
/// Each lossy variant (model, file) and the relative L1 difference its
/// render may have from the original's. Measured on lavapipe (2026-12-22):
/// the truck 0.18 %, 0.26 % and 0.21 %; the bottle 0.22 %, 1.3 % (meshopt's
/// 8-bit octahedral normals and tangents under its normal map), 2.5 % (WebP
/// at quality 80 on its normal and metallic-roughness maps), and KTX2_ETC1S
/// and KTX2_UASTC below. A texture or an attribute lost or misread moves a
/// render by tens of percent.
fn variants() -> Vec<(&'static str, String, f64)> {
    let mut all = Vec::new();
    for name in MODELS {
        for (variant, tolerance) in [("quantize", 0.01), ("meshopt", 0.025), ("webp", 0.04)] {
            all.push((name, format!("{name}-{variant}.glb"), tolerance));
        }
    }
    // Basis Universal's encoder on the bottle's PNGs (scripts/ktx2-variant.py).
    all.push((
        "WaterBottle",
        "WaterBottle-ktx2-etc1s.gltf".into(),
        KTX2_ETC1S,
    ));
    all.push((
        "WaterBottle",
        "WaterBottle-ktx2-uastc.gltf".into(),
        KTX2_UASTC,
    ));
    all
}

/// The KTX2 variants' tolerances. Measured on lavapipe (2026-12-22):
/// ETC1S (Basis' small, lossy codec) 3.6 %, UASTC 0.27 %.
const KTX2_ETC1S: f64 = 0.06;
const KTX2_UASTC: f64 = 0.01;
/// Their textures' mean texel error bounds, in 8-bit steps a channel
/// (alpha included). Measured: UASTC 0.06 to 0.20, ETC1S 0 to 1.56; a
/// swapped channel or a texture from the wrong slot is tens of steps.
const KTX2_UASTC_TEXELS: f64 = 0.5;
const KTX2_ETC1S_TEXELS: f64 = 3.0;

/// The mean absolute difference of two textures' texels, in 8-bit steps
/// over every channel.
fn texel_error(a: &mediancut_core::scene::Texture, b: &mediancut_core::scene::Texture) -> f64 {
    let bytes = |t: &mediancut_core::scene::Texture| -> Vec<u8> {
        t.texels.iter().flat_map(|p| p.to_le_bytes()).collect()
    };
    let (a, b) = (bytes(a), bytes(b));
    let sum: u64 = a.iter().zip(&b).map(|(x, y)| x.abs_diff(*y) as u64).sum();
    sum as f64 / a.len().max(1) as f64
}

fn variants_dir() -> Option<PathBuf> {
    match std::env::var_os("MEDIANCUT_PEER_VARIANTS") {
        Some(dir) => Some(PathBuf::from(dir)),
        None => {
            println!(
                "SKIPPED: MEDIANCUT_PEER_VARIANTS is not set (scripts/gltf-transform-variants.sh makes the variants)"
            );
            None
        }
    }
}

fn assets() -> PathBuf {
    PathBuf::from(
        std::env::var("MEDIANCUT_ASSETS")
            .expect("MEDIANCUT_ASSETS is not set: point it at ../shared/assets"),
    )
}

fn original(name: &str) -> Scene {
    let dir = assets().join("models").join(name);
    let file = ["glb", "gltf"]
        .iter()
        .map(|ext| dir.join(format!("{name}.{ext}")))
        .find(|p| p.exists())
        .unwrap_or_else(|| panic!("no {name}.glb or .gltf in {}", dir.display()));
    Scene::load_gltf(&file).unwrap_or_else(|e| panic!("{e}"))
}

/// Three quarters from the front, framing the model.
fn camera(scene: &Scene) -> Camera {
    let (min, max) = scene.bounds();
    let centre = 0.5 * (min + max);
    let radius = 0.5 * (max - min).length();
    let eye = centre + radius * 2.6 * Vec3::new(0.6, 0.35, 1.0).normalize();
    look_at(eye, centre, 40.0)
}

/// Median cut (64 lights) at 4 spp, seed 1: the same samples for the
/// original and its variants.
fn job<'a>(scene: &'a Scene, map: &'a EnvMap, camera: Camera) -> Job<'a> {
    Job {
        scene,
        map,
        lights: None,
        mode: Mode::MedianCut,
        camera,
        size: (320, 240),
        spp: 4,
        transform: EnvTransform::default(),
    }
}

/// Sum of |a - b| over sum of |a|, over every channel of every pixel.
fn relative_l1(a: &Image, b: &Image) -> f64 {
    let (mut diff, mut total) = (0.0f64, 0.0f64);
    for (p, q) in a.pixels().iter().zip(b.pixels()) {
        for c in 0..3 {
            diff += (p[c] - q[c]).abs() as f64;
            total += p[c].abs() as f64;
        }
    }
    diff / total.max(1e-30)
}

#[test]
#[ignore = "needs MEDIANCUT_ASSETS"]
fn peer_encoded_variants_render_as_the_originals() {
    let Some(dir) = variants_dir() else { return };
    let map =
        EnvMap::load(assets().join("env/studio_small_03_1k.hdr")).unwrap_or_else(|e| panic!("{e}"));
    let ctx = context();
    let mut last: Option<(&str, Scene, Camera, Image)> = None;
    for (name, file, tolerance) in variants() {
        // The original's render, once per model.
        if last.as_ref().is_none_or(|(n, ..)| *n != name) {
            let reference = original(name);
            let camera = camera(&reference);
            let expected = render(&ctx, &job(&reference, &map, camera)).image;
            last = Some((name, reference, camera, expected));
        }
        let Some((_, reference, camera, expected)) = &last else {
            unreachable!("set above")
        };
        let (min, max) = reference.bounds();
        let diagonal = (max - min).length();
        let file = dir.join(file);
        let scene = Scene::load_gltf(&file).unwrap_or_else(|e| panic!("{e}"));
        // No word of the encoding: only what the original is warned about.
        let new: Vec<&String> = scene
            .warnings
            .iter()
            .filter(|w| !reference.warnings.contains(w))
            .collect();
        assert!(new.is_empty(), "{}: {new:?}", file.display());
        assert_eq!(
            scene.triangles.len(),
            reference.triangles.len(),
            "{}",
            file.display()
        );
        // Quantized positions: within a few 2^-14 of the box (glTF-Transform's default 14 bits).
        let (vmin, vmax) = scene.bounds();
        let moved = (vmin - min).length().max((vmax - max).length()) / diagonal;
        assert!(moved < 1e-3, "{}: bounds moved {moved}", file.display());
        let sizes = |s: &Scene| {
            s.textures
                .iter()
                .map(|t| (t.width, t.height))
                .collect::<Vec<_>>()
        };
        assert_eq!(sizes(&scene), sizes(reference), "{}", file.display());
        // KTX2: each texture transcoded near its PNG (UASTC within a
        // step or two; ETC1S coarser), in the texture's own slot.
        if let Some(bound) = match file.to_string_lossy() {
            f if f.contains("ktx2-uastc") => Some(KTX2_UASTC_TEXELS),
            f if f.contains("ktx2-etc1s") => Some(KTX2_ETC1S_TEXELS),
            _ => None,
        } {
            for (i, (t, u)) in reference.textures.iter().zip(&scene.textures).enumerate() {
                let error = texel_error(t, u);
                println!(
                    "{}: texture {i}: {error:.2} steps a channel",
                    file.display()
                );
                assert!(
                    error < bound,
                    "{}: texture {i}: {error} steps a channel",
                    file.display()
                );
            }
        }
        let image = render(&ctx, &job(&scene, &map, *camera)).image;
        let l1 = relative_l1(expected, &image);
        println!("{}: relative L1 difference {l1:.5}", file.display());
        assert!(
            l1 < tolerance,
            "{}: relative L1 difference {l1}, above {tolerance}",
            file.display()
        );
    }
}

#[test]
#[ignore = "needs MEDIANCUT_ASSETS"]
fn a_draco_variant_is_refused_with_the_command_that_converts_it() {
    let Some(dir) = variants_dir() else { return };
    for name in MODELS {
        let file = dir.join(format!("{name}-draco.glb"));
        let error = Scene::load_gltf(&file).unwrap_err();
        assert!(
            matches!(error, SceneError::UnsupportedExtension { ref extension, .. } if extension == "KHR_draco_mesh_compression"),
            "{error}"
        );
        let message = error.to_string();
        assert!(
            message.contains("gltf-transform") && message.contains(&file.display().to_string()),
            "{message}"
        );
    }
}

/// A triangle's attributes as bits, its corners rotated to start at the
/// least (an index encoder may rotate a triangle's corners, keeping its
/// winding).
fn triangle_bits(t: &Triangle) -> Vec<u32> {
    let corner = |i: usize| {
        let mut bits: Vec<u32> = t.positions[i].to_array().map(f32::to_bits).to_vec();
        if let Some(n) = t.normals {
            bits.extend(n[i].to_array().map(f32::to_bits));
        }
        bits.extend(t.uvs[i].to_array().map(f32::to_bits));
        if let Some(tangents) = t.tangents {
            bits.extend(tangents[i].to_array().map(f32::to_bits));
        }
        bits
    };
    let corners = [corner(0), corner(1), corner(2)];
    let first = (0..3).min_by_key(|&i| corners[i].clone()).unwrap_or(0);
    let mut bits = vec![t.material];
    for k in 0..3 {
        bits.extend(&corners[(first + k) % 3]);
    }
    bits
}

fn sorted_triangles(scene: &Scene) -> Vec<Vec<u32>> {
    let mut all: Vec<Vec<u32>> = scene.triangles.iter().map(triangle_bits).collect();
    all.sort();
    all
}

#[test]
#[ignore = "needs MEDIANCUT_ASSETS"]
fn lossless_peer_variants_decode_bit_for_bit() {
    let Some(dir) = variants_dir() else { return };
    let load = |file: PathBuf| Scene::load_gltf(&file).unwrap_or_else(|e| panic!("{e}"));
    for name in MODELS {
        // meshopt without filters: exactly the quantized attributes.
        let quantized = load(dir.join(format!("{name}-quantize.glb")));
        let meshopt = load(dir.join(format!("{name}-meshopt-medium.glb")));
        let (a, b) = (sorted_triangles(&quantized), sorted_triangles(&meshopt));
        assert_eq!(a.len(), b.len(), "{name}");
        let differing = a.iter().zip(&b).filter(|(x, y)| x != y).count();
        assert_eq!(
            differing,
            0,
            "{name}: {differing} of {} triangles differ",
            a.len()
        );
        // Lossless WebP: exactly the PNGs' texels.
        let reference = original(name);
        let webp = load(dir.join(format!("{name}-webp-lossless.glb")));
        assert_eq!(webp.textures.len(), reference.textures.len(), "{name}");
        for (i, (t, u)) in reference.textures.iter().zip(&webp.textures).enumerate() {
            assert_eq!(
                (t.width, t.height),
                (u.width, u.height),
                "{name} texture {i}"
            );
            let differing = t
                .texels
                .iter()
                .zip(&u.texels)
                .filter(|(x, y)| x != y)
                .count();
            assert_eq!(
                differing, 0,
                "{name} texture {i}: {differing} texels differ"
            );
        }
        println!(
            "{name}: {} triangles and {} textures decoded bit for bit",
            a.len(),
            webp.textures.len()
        );
    }
}
