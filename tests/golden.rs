//! Golden images of the built-in scene under the built-in sky, one per
//! lighting. A missing golden is a failure; `UPDATE_GOLDEN=1` writes new ones
//! (look at them before committing).

use std::path::PathBuf;

use mediancut_core::bvh::Bvh;
use mediancut_core::envmap::EnvSampler;
use mediancut_core::envmap::EnvTransform;
use mediancut_core::lights::{CutOptions, Placement, cut_lights};
use mediancut_core::scene::default_scene;
use mediancut_core::sky::default_sky;
use mediancut_gpu::{CameraRays, GpuContext, Mode, RenderSettings, Renderer, Tracer};

/// The tolerance, in one place: mean absolute difference of 8-bit sRGB
/// values, and the fraction of values allowed to differ by more than `LARGE`.
const MEAN_ABS: f64 = 1.5;
const LARGE: u8 = 24;
const LARGE_FRACTION: f64 = 0.005;

/// Each golden holds for both tracers: the BVH, and ray queries where the
/// driver has them (CI's Mesa 25 does; elsewhere they are skipped out loud,
/// unless `MEDIANCUT_REQUIRE_RAY_QUERIES=1`).
fn golden(mode: Mode, spp: u32, name: &str) {
    golden_of(default_scene(), mode, spp, name);
}

/// The built-in scene with glTF metallic-roughness materials: a polished
/// gold sphere and pillar, a rough red dielectric box, a half-metal blue
/// sphere (the white sphere, pillar, box and small sphere of the scene).
fn glossy_scene() -> mediancut_core::scene::Scene {
    use mediancut_core::scene::MetallicRoughness;
    let mut scene = default_scene();
    for (name, metallic, roughness) in [
        ("white", 1.0, 0.3),
        ("gold", 1.0, 0.15),
        ("red", 0.0, 0.5),
        ("blue", 0.5, 0.35),
    ] {
        let m = scene
            .materials
            .iter_mut()
            .find(|m| m.name == name)
            .expect("a material of the built-in scene");
        m.pbr = Some(MetallicRoughness {
            metallic,
            roughness,
            texture: None,
            dielectric: Default::default(),
        });
    }
    scene
}

fn golden_of(scene: mediancut_core::scene::Scene, mode: Mode, spp: u32, name: &str) {
    let ctx = GpuContext::new_preferring_cpu().unwrap_or_else(|e| panic!("{e}"));
    golden_with(&ctx, &scene, Tracer::Bvh, mode, spp, name);
    if mediancut_gpu::device::ray_queries_for_tests(&ctx, &format!("{name} with ray queries")) {
        golden_with(&ctx, &scene, Tracer::RayQuery, mode, spp, name);
    }
}

fn golden_with(
    ctx: &GpuContext,
    scene: &mediancut_core::scene::Scene,
    tracer: Tracer,
    mode: Mode,
    spp: u32,
    name: &str,
) {
    let map = default_sky(512);
    let transform = EnvTransform::default();
    let lights = cut_lights(
        &map,
        &transform,
        &CutOptions {
            lights: 64,
            placement: Placement::Centroid,
            ..Default::default()
        },
    )
    .unwrap();
    let mut r = Renderer::new(&ctx.device, &ctx.queue, &ctx.lost, tracer).unwrap();
    r.upload_scene(scene, &Bvh::build(&scene.triangles))
        .unwrap();
    r.upload_environment(&map, &EnvSampler::new(&map)).unwrap();
    r.upload_lights(&lights).unwrap();
    r.begin(RenderSettings {
        env_transform: transform,
        seed: 0,
        // The goldens hold the traced camera rays' sub-pixel positions (at 4
        // spp their edges differ from the raster's by noise alone);
        // crates/gpu/tests/camera_raster.rs holds the two to each other.
        camera_rays: CameraRays::Trace,
        ..RenderSettings::new(mode, scene.cameras[0], 160, 120)
    })
    .unwrap();
    r.render(spp, &mut |_, _| {}).unwrap();
    let image = r.read().unwrap().image;
    let actual = image.to_srgb8(0.0);

    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/golden")
        .join(name);
    if std::env::var_os("UPDATE_GOLDEN").is_some() && tracer == Tracer::Bvh {
        image.write_png(&path, 0.0).unwrap();
        return;
    }
    let expected = image::open(&path)
        .unwrap_or_else(|e| panic!("{}: missing or unreadable golden ({e}); run with UPDATE_GOLDEN=1 to create it, and look at it", path.display()))
        .to_rgba8();
    assert_eq!((expected.width(), expected.height()), (160, 120));
    let (mut sum, mut large, mut n) = (0u64, 0usize, 0usize);
    for (a, e) in actual
        .chunks_exact(4)
        .zip(expected.as_raw().chunks_exact(4))
    {
        for c in 0..3 {
            let d = a[c].abs_diff(e[c]);
            sum += d as u64;
            large += (d > LARGE) as usize;
            n += 1;
        }
    }
    let mean = sum as f64 / n as f64;
    let large_fraction = large as f64 / n as f64;
    if mean > MEAN_ABS || large_fraction > LARGE_FRACTION {
        let failed = std::env::temp_dir().join(format!("actual-{tracer}-{name}"));
        image.write_png(&failed, 0.0).unwrap();
        panic!(
            "{name} ({tracer} tracer): mean difference {mean:.3} (max {MEAN_ABS}), {:.3} % of values off by more than {LARGE} (max {} %); this render is in {}",
            100.0 * large_fraction,
            100.0 * LARGE_FRACTION,
            failed.display()
        );
    }
}

#[test]
fn golden_median_cut() {
    golden(Mode::MedianCut, 4, "default-median-cut.png");
}

#[test]
fn golden_environment() {
    golden(Mode::Environment, 64, "default-environment.png");
}

#[test]
fn golden_glossy_median_cut() {
    golden_of(glossy_scene(), Mode::MedianCut, 4, "glossy-median-cut.png");
}

#[test]
fn golden_glossy_environment() {
    golden_of(
        glossy_scene(),
        Mode::Environment,
        64,
        "glossy-environment.png",
    );
}
