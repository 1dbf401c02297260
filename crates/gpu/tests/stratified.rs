//! The unbiased modes beside plain map sampling: stratified (one sample in
//! each median cut region) and environment with MIS (map and BRDF
//! sampling). Both must converge to the environment ground truth (furnace,
//! mean and per-block agreement), and stratified must be far less noisy
//! than map sampling for the same number of shadow rays.

use crate::common;

use common::{context, look_at, mean_over_covered, white_scene};
use glam::Vec3;
use mediancut_core::EnvMap;
use mediancut_core::bvh::Bvh;
use mediancut_core::envmap::{EnvSampler, EnvTransform};
use mediancut_core::image::Image;
use mediancut_core::lights::{CutOptions, cut_lights};
use mediancut_core::partition::Method;
use mediancut_core::scene::{Camera, Scene, default_scene, shapes};
use mediancut_core::sky::default_sky;
use mediancut_gpu::frame::plan::interleave_for;
use mediancut_gpu::{GpuContext, Mode, RenderSettings, Renderer, Tracer};

struct Frame<'a> {
    scene: &'a Scene,
    map: &'a EnvMap,
    camera: Camera,
    size: (u32, u32),
}

/// Render `frame` in `mode` (strata: `regions` median cut regions) and
/// return the image and the shadow rays traced.
fn render(
    ctx: &GpuContext,
    frame: &Frame,
    mode: Mode,
    regions: usize,
    spp: u32,
    mis: bool,
) -> (Image, u64) {
    render_seeded(ctx, frame, mode, regions, spp, mis, 9)
}

/// As [`render`], with random numbers of their own: a reference must not
/// share its samples with the renders measured against it.
fn render_seeded(
    ctx: &GpuContext,
    frame: &Frame,
    mode: Mode,
    regions: usize,
    spp: u32,
    mis: bool,
    seed: u32,
) -> (Image, u64) {
    render_run(
        ctx,
        frame,
        Run {
            seed,
            ..Run::new(mode, regions, spp, mis)
        },
    )
}

/// Everything a render here can set.
#[derive(Debug, Clone, Copy)]
struct Run {
    mode: Mode,
    /// Median cut regions (lights, strata).
    regions: usize,
    spp: u32,
    mis: bool,
    seed: u32,
    /// Median cut's `--specular environment`.
    specular_from_map: bool,
    /// Environment mode's compensated distribution under MIS.
    mis_compensation: bool,
    /// Shadow rays in proportion to energy (a draw slot a region), else
    /// interleaved.
    energy: bool,
    /// How the map is cut into regions.
    method: Method,
    /// Stratified mode's unshadowed control variate.
    control_variate: bool,
    /// The map's rotation and scale.
    env_transform: EnvTransform,
}

impl Run {
    fn new(mode: Mode, regions: usize, spp: u32, mis: bool) -> Self {
        Run {
            mode,
            regions,
            spp,
            mis,
            seed: 9,
            specular_from_map: false,
            mis_compensation: true,
            energy: false,
            method: Method::MedianCut,
            control_variate: false,
            env_transform: EnvTransform::default(),
        }
    }
}

/// The one place a frame is rendered here.
fn render_run(ctx: &GpuContext, frame: &Frame, run: Run) -> (Image, u64) {
    let mut r = Renderer::new(&ctx.device, &ctx.queue, &ctx.lost, Tracer::Bvh).unwrap();
    let sampler = EnvSampler::new(frame.map);
    r.upload_scene(frame.scene, &Bvh::build(&frame.scene.triangles))
        .unwrap();
    r.upload_environment(frame.map, &sampler).unwrap();
    let cut = CutOptions {
        lights: run.regions,
        method: run.method,
        ..Default::default()
    };
    let regions = cut_lights(frame.map, &EnvTransform::default(), &cut).unwrap();
    r.upload_strata(&regions, frame.map, &sampler).unwrap();
    r.begin(RenderSettings {
        seed: run.seed,
        light_interleave: interleave_for(run.spp, r.light_count()),
        light_draws: if run.energy { r.light_count() } else { 0 },
        mis: run.mis,
        specular_from_map: run.specular_from_map,
        mis_compensation: run.mis_compensation,
        control_variate: run.control_variate,
        env_transform: run.env_transform,
        ..RenderSettings::new(run.mode, frame.camera, frame.size.0, frame.size.1)
    })
    .unwrap();
    r.render(run.spp, &mut |_, _| {}).unwrap();
    let out = r.read().unwrap();
    let errors = ctx.errors.take();
    assert!(errors.is_empty(), "wgpu errors: {errors:?}");
    (out.image, out.shadow_rays)
}

/// RMS difference over covered pixels, relative to the reference's mean there.
fn relative_rmse(image: &Image, reference: &Image) -> f64 {
    let (mut se, mut sum, mut n) = (0.0f64, 0.0f64, 0usize);
    for (p, r) in image.pixels().iter().zip(reference.pixels()) {
        if r[3] < 1.0 {
            continue;
        }
        for c in 0..3 {
            se += ((p[c] - r[c]) as f64).powi(2);
            sum += r[c] as f64;
            n += 1;
        }
    }
    (se / n as f64).sqrt() / (sum / n as f64)
}

fn mean_luminance(image: &Image) -> f64 {
    let (mean, _) = mean_over_covered(image);
    mediancut_core::color::luminance_f64(mean)
}

/// `image`'s mean luminance over the objects is within `tolerance`
/// (relative) of `reference`'s: no bias to speak of.
fn assert_mean_near(image: &Image, reference: &Image, tolerance: f64, what: &str) {
    let (mean, reference_mean) = (mean_luminance(image), mean_luminance(reference));
    assert!(
        (mean / reference_mean - 1.0).abs() < tolerance,
        "{what}: mean {mean} vs reference {reference_mean}"
    );
}

#[test]
fn furnace_in_every_unbiased_mode() {
    let ctx = context();
    let scene = white_scene(shapes::sphere(Vec3::ZERO, 1.0, 96, 48, 0), 1.0);
    let map = EnvMap::uniform(128, 64, [1.0; 3]);
    let frame = Frame {
        scene: &scene,
        map: &map,
        camera: look_at(Vec3::new(0.0, 0.0, 4.0), Vec3::ZERO, 30.0),
        size: (48, 48),
    };
    for (mode, regions, spp, mis, method, control_variate) in [
        (Mode::Stratified, 64, 64, false, Method::MedianCut, false),
        (Mode::Stratified, 7, 64, false, Method::MedianCut, false),
        (Mode::Stratified, 7, 64, false, Method::Strata, false),
        (Mode::Stratified, 7, 64, false, Method::MedianCut, true),
        (Mode::Stratified, 64, 4, true, Method::Strata, true),
        (Mode::Stratified, 64, 4, true, Method::Visibility, true),
        (Mode::Environment, 1, 256, true, Method::MedianCut, false),
    ] {
        let run = Run {
            method,
            control_variate,
            ..Run::new(mode, regions, spp, mis)
        };
        let (image, _) = render_run(&ctx, &frame, run);
        let (mean, n) = mean_over_covered(&image);
        assert!(n > 500);
        for c in mean {
            assert!(
                (c - 1.0).abs() < 0.01,
                "{} ({regions} {method} regions, mis {mis}, control variate {control_variate}): {mean:?}",
                mode.name()
            );
        }
    }
}

/// Check the unbiased modes against a converged environment render of the
/// same frame; returns the relative errors for the note.
fn check_against_reference(frame: &Frame) -> Vec<(String, f64)> {
    let ctx = context();
    let (reference, _) = render_seeded(&ctx, frame, Mode::Environment, 1, 2048, false, 1234);
    let mut out = Vec::new();
    // Unbiased: the mean over the objects within 1 % of the reference,
    // whatever the regions (the strata's and visibility's carry unequal
    // energies).
    for (name, mode, regions, spp, mis, method, control_variate) in [
        (
            "stratified 64",
            Mode::Stratified,
            64,
            256,
            false,
            Method::MedianCut,
            false,
        ),
        (
            "stratified 64 strata",
            Mode::Stratified,
            64,
            256,
            false,
            Method::Strata,
            false,
        ),
        (
            "stratified 64 visibility, control variate",
            Mode::Stratified,
            64,
            256,
            false,
            Method::Visibility,
            true,
        ),
        (
            "stratified 64, control variate, MIS",
            Mode::Stratified,
            64,
            256,
            true,
            Method::MedianCut,
            true,
        ),
        (
            "environment MIS",
            Mode::Environment,
            1,
            512,
            true,
            Method::MedianCut,
            false,
        ),
    ] {
        let run = Run {
            method,
            control_variate,
            ..Run::new(mode, regions, spp, mis)
        };
        let (image, _) = render_run(&ctx, frame, run);
        assert_mean_near(&image, &reference, 0.01, name);
        out.push((
            format!("{name}, {spp} spp"),
            relative_rmse(&image, &reference),
        ));
    }
    // Less noise for the same rays: 64 samples per pixel, each region once
    // per pixel (heavy ones more often) against 64 map samples per pixel.
    let (stratified, rays_s) = render(&ctx, frame, Mode::Stratified, 64, 64, false);
    let (environment, rays_e) = render(&ctx, frame, Mode::Environment, 1, 64, false);
    let (e_s, e_e) = (
        relative_rmse(&stratified, &reference),
        relative_rmse(&environment, &reference),
    );
    // Error falls as 1 / sqrt(rays): compare at equal shadow rays.
    let e_s_equal = e_s * (rays_s as f64 / rays_e as f64).sqrt();
    assert!(
        e_s_equal < 0.7 * e_e,
        "stratified {e_s} ({rays_s} shadow rays, so {e_s_equal} at environment's {rays_e}) is not clearly below environment {e_e}"
    );
    out.push(("stratified 64 regions, 64 spp".into(), e_s));
    out.push(("environment, 64 spp".into(), e_e));
    out
}

/// The built-in scene from its camera under `map`, checked as above.
fn check_built_in_scene_under(map: &EnvMap) {
    let scene = default_scene();
    let frame = Frame {
        scene: &scene,
        map,
        camera: scene.cameras[0],
        size: (48, 36),
    };
    println!("{:?}", check_against_reference(&frame));
}

#[test]
fn unbiased_modes_converge_to_the_environment_on_a_synthetic_sky() {
    // At 256 wide the sun is one texel and one region carrying most of the
    // light: the strata list it sqrt(n x its share) times (PackedStrata).
    check_built_in_scene_under(&default_sky(256));
}

#[test]
#[ignore = "needs MEDIANCUT_ASSETS"]
fn unbiased_modes_converge_to_the_environment_on_a_real_map() {
    let dir = std::path::PathBuf::from(
        std::env::var("MEDIANCUT_ASSETS")
            .expect("MEDIANCUT_ASSETS is not set: point it at ../shared/assets"),
    );
    check_built_in_scene_under(&EnvMap::load(dir.join("env/studio_small_03_1k.hdr")).unwrap());
}

/// A render's own noise: the RMS difference of two renders with random
/// numbers of their own over covered pixels, over the square root of two,
/// relative to their mean (no reference's noise in it).
fn own_noise(ctx: &GpuContext, frame: &Frame, run: Run) -> f64 {
    let (a, _) = render_run(ctx, frame, Run { seed: 101, ..run });
    let (b, _) = render_run(ctx, frame, Run { seed: 202, ..run });
    relative_rmse(&a, &b) / std::f64::consts::SQRT_2
}

/// `run`'s own noise with the control variate and without, printed as `what`.
fn noise_with_and_without(ctx: &GpuContext, frame: &Frame, run: Run, what: &str) -> (f64, f64) {
    let with = own_noise(
        ctx,
        frame,
        Run {
            control_variate: true,
            ..run
        },
    );
    let without = own_noise(
        ctx,
        frame,
        Run {
            control_variate: false,
            ..run
        },
    );
    println!("{what}: noise {with} with the control variate, {without} without");
    (with, without)
}

#[test]
fn the_control_variate_keeps_the_mean_and_lowers_the_noise_at_the_same_rays() {
    let ctx = context();
    let map = default_sky(256);
    let plain = Run::new(Mode::Stratified, 64, 16, true);
    let controlled = Run {
        control_variate: true,
        ..plain
    };
    // A lone sphere sees every direction above its horizon: each region
    // above it is unoccluded, and its draw exact with the control variate;
    // only regions across the horizon are left to be noisy. With the
    // coefficient beta at 1 that was 0.0085 against 0.0153 (2026-12-23).
    // Beta, the share of the pixel's other draws that reached the sky
    // (leave one out), gives 0.0085 too (2026-12-24); from the draws
    // before each one it gave 0.0096, and counted at each camera sample
    // alone (4 draws a sample here) 0.0138, both of which this bound
    // refuses.
    let sphere = white_scene(shapes::sphere(Vec3::ZERO, 1.0, 96, 48, 0), 0.8);
    let lone = Frame {
        scene: &sphere,
        map: &map,
        camera: look_at(Vec3::new(0.0, 0.5, 4.0), Vec3::ZERO, 30.0),
        size: (48, 48),
    };
    let (with, without) = noise_with_and_without(&ctx, &lone, plain, "lone sphere");
    assert!(
        with < 0.6 * without,
        "lone sphere: {with} with, {without} without"
    );
    // The built-in scene under its sun, shadows and all: the same shadow
    // rays, the mean kept, the error lower (there visibility's own noise,
    // which the control variate leaves, is most of it).
    let scene = default_scene();
    let frame = Frame {
        scene: &scene,
        map: &map,
        camera: scene.cameras[0],
        size: (64, 48),
    };
    let (reference, _) = render_seeded(&ctx, &frame, Mode::Environment, 1, 2048, true, 4321);
    let (a, rays_a) = render_run(&ctx, &frame, plain);
    let (b, rays_b) = render_run(&ctx, &frame, controlled);
    assert_eq!(rays_a, rays_b, "the control variate traces no ray");
    assert_mean_near(&b, &reference, 0.01, "control variate");
    let (e_plain, e_controlled) = (relative_rmse(&a, &reference), relative_rmse(&b, &reference));
    println!("built-in scene: error {e_controlled} with the control variate, {e_plain} without");
    assert!(
        e_controlled < e_plain,
        "built-in scene: {e_controlled} with, {e_plain} without"
    );
    // The moments live in map space: a rotated, scaled map, and draws by
    // energy, keep the mean.
    let turned = Run {
        env_transform: EnvTransform {
            rotate_deg: 70.0,
            scale: 2.5,
        },
        ..controlled
    };
    let reference_run = Run {
        mode: Mode::Environment,
        regions: 1,
        spp: 2048,
        seed: 4321,
        ..turned
    };
    let (reference, _) = render_run(&ctx, &frame, reference_run);
    for energy in [false, true] {
        let (image, _) = render_run(
            &ctx,
            &frame,
            Run {
                energy,
                spp: 256,
                ..turned
            },
        );
        assert_mean_near(
            &image,
            &reference,
            0.01,
            &format!("rotated and scaled map, energy {energy}"),
        );
    }
}

/// A closed room of white slabs lit through a skylight, a sphere inside:
/// most of what a point faces is wall.
fn skylit_room() -> Scene {
    use glam::{Mat4, Quat};
    let slab = |centre: [f32; 3], size: [f32; 3]| {
        shapes::cuboid(
            Mat4::from_scale_rotation_translation(size.into(), Quat::IDENTITY, centre.into()),
            0,
        )
    };
    let mut triangles = Vec::new();
    for (centre, size) in [
        ([0.0, -0.1, 0.0], [6.4, 0.2, 6.4]),
        ([3.1, 1.5, 0.0], [0.2, 3.2, 6.4]),
        ([-3.1, 1.5, 0.0], [0.2, 3.2, 6.4]),
        ([0.0, 1.5, 3.1], [6.4, 3.2, 0.2]),
        ([0.0, 1.5, -3.1], [6.4, 3.2, 0.2]),
        // The ceiling around a 1.5 x 1.5 skylight.
        ([0.0, 3.1, -1.975], [6.4, 0.2, 2.45]),
        ([0.0, 3.1, 1.975], [6.4, 0.2, 2.45]),
        ([-1.975, 3.1, 0.0], [2.45, 0.2, 1.5]),
        ([1.975, 3.1, 0.0], [2.45, 0.2, 1.5]),
    ] {
        triangles.extend(slab(centre, size));
    }
    triangles.extend(shapes::sphere(Vec3::new(0.8, 0.8, 0.3), 0.8, 48, 24, 0));
    white_scene(triangles, 0.8)
}

#[test]
fn the_control_variate_adds_no_noise_in_a_room_lit_through_a_skylight() {
    // Most regions are hidden from every point: a control variate with a
    // fixed coefficient would draw their cosine's spread as noise where
    // the plain draws are exactly zero; the pixel's own visibility as its
    // other draws saw it keeps it out.
    let ctx = context();
    let map = default_sky(256);
    let scene = skylit_room();
    let frame = Frame {
        scene: &scene,
        map: &map,
        camera: look_at(Vec3::new(2.5, 2.0, 2.5), Vec3::new(0.0, 0.5, 0.0), 60.0),
        size: (48, 36),
    };
    let plain = Run::new(Mode::Stratified, 64, 16, true);
    let (with, without) = noise_with_and_without(&ctx, &frame, plain, "skylit room");
    assert!(
        with < 1.05 * without,
        "skylit room: {with} with, {without} without"
    );
}

#[test]
fn a_sun_split_from_its_map_renders_like_the_map() {
    use mediancut_core::lights::{CutOptions, split_sun};
    let ctx = context();
    let scene = default_scene();
    let map = default_sky(256);
    let camera = scene.cameras[0];
    let split = split_sun(&map, &EnvTransform::default(), &CutOptions::default(), None).unwrap();
    let frame = Frame {
        scene: &scene,
        map: &map,
        camera,
        size: (48, 36),
    };
    let (reference, _) = render_seeded(&ctx, &frame, Mode::Environment, 1, 1024, false, 1234);
    // The residual map, importance-sampled, plus the sun as delta lights.
    let mut r = Renderer::new(&ctx.device, &ctx.queue, &ctx.lost, Tracer::Bvh).unwrap();
    r.upload_scene(&scene, &Bvh::build(&scene.triangles))
        .unwrap();
    r.upload_environment(&split.residual, &EnvSampler::new(&split.residual))
        .unwrap();
    r.upload_lights(&split.lights).unwrap();
    r.begin(RenderSettings {
        seed: 4,
        light_interleave: interleave_for(64, r.light_count()),
        lights_in_environment: true,
        ..RenderSettings::new(Mode::Environment, camera, 48, 36)
    })
    .unwrap();
    r.render(64, &mut |_, _| {}).unwrap();
    let combined = r.read().unwrap().image;
    assert!(ctx.errors.take().is_empty());
    assert_mean_near(
        &combined,
        &reference,
        0.01,
        "residual + lights against the map",
    );
    // And with far less noise than the map alone at the same samples.
    let (plain, _) = render(&ctx, &frame, Mode::Environment, 1, 64, false);
    let (e_split, e_plain) = (
        relative_rmse(&combined, &reference),
        relative_rmse(&plain, &reference),
    );
    assert!(e_split < e_plain, "split {e_split} vs plain {e_plain}");
}

#[test]
fn every_lighting_converges_on_a_rough_metallic_material() {
    use mediancut_core::scene::{Material, MetallicRoughness};
    let ctx = context();
    let mut triangles = shapes::sphere(Vec3::new(0.0, 1.0, 0.0), 1.0, 64, 32, 0);
    triangles.extend(shapes::ground(8.0, 0.0, 1));
    let scene = Scene {
        name: "rough metal sphere".into(),
        triangles,
        materials: vec![
            Material {
                name: "rough metal".into(),
                base_color: [0.9, 0.7, 0.4, 1.0],
                texture: None,
                pbr: Some(MetallicRoughness {
                    metallic: 0.7,
                    roughness: 0.7,
                    texture: None,
                    dielectric: Default::default(),
                }),
                ..Default::default()
            },
            Material::default(),
        ],
        ..Default::default()
    };
    let map = default_sky(256);
    let frame = Frame {
        scene: &scene,
        map: &map,
        camera: look_at(Vec3::new(0.0, 1.5, 4.5), Vec3::new(0.0, 0.8, 0.0), 35.0),
        size: (48, 36),
    };
    let (reference, _) = render_seeded(&ctx, &frame, Mode::Environment, 1, 2048, false, 1234);
    for (name, mode, regions, spp, mis, tolerance) in [
        ("stratified", Mode::Stratified, 64, 256, false, 0.01),
        ("stratified with MIS", Mode::Stratified, 64, 256, true, 0.01),
        // The metal's diffuse constant (1 - metallic) baseColor / pi
        // beside a Lambertian floor.
        (
            "stratified with the control variate",
            Mode::Stratified,
            64,
            256,
            false,
            0.01,
        ),
        (
            "environment with MIS",
            Mode::Environment,
            1,
            512,
            true,
            0.01,
        ),
        // Point lights on a rough lobe: a small bias remains.
        (
            "median cut, 1024 lights",
            Mode::MedianCut,
            1024,
            16,
            false,
            0.03,
        ),
    ] {
        let run = Run {
            control_variate: name.contains("control variate"),
            ..Run::new(mode, regions, spp, mis)
        };
        let (image, _) = render_run(&ctx, &frame, run);
        assert_mean_near(&image, &reference, tolerance, name);
    }
}

/// A glossy sphere (roughness 0.25) on a floor.
fn glossy_scene(metallic: f32) -> Scene {
    sphere_of(metallic, 0.25)
}

/// A metallic-roughness sphere on a floor.
fn sphere_of(metallic: f32, roughness: f32) -> Scene {
    use mediancut_core::scene::{Material, MetallicRoughness};
    let mut triangles = shapes::sphere(Vec3::new(0.0, 1.0, 0.0), 1.0, 64, 32, 0);
    triangles.extend(shapes::ground(8.0, 0.0, 1));
    Scene {
        name: "glossy sphere".into(),
        triangles,
        materials: vec![
            Material {
                name: "glossy".into(),
                base_color: [0.95, 0.8, 0.6, 1.0],
                pbr: Some(MetallicRoughness {
                    metallic,
                    roughness,
                    texture: None,
                    dielectric: Default::default(),
                }),
                ..Default::default()
            },
            Material::default(),
        ],
        ..Default::default()
    }
}

/// The sphere of [`sphere_of`] seen close up, small.
fn sphere_view<'a>(scene: &'a Scene, map: &'a EnvMap) -> Frame<'a> {
    Frame {
        scene,
        map,
        camera: look_at(Vec3::new(0.0, 1.2, 3.2), Vec3::new(0.0, 1.0, 0.0), 40.0),
        size: (48, 36),
    }
}

/// A sky without a sun, in broad bands: map sampling spreads its samples
/// over the whole sky, while a glossy lobe wants a small part of it.
fn banded_sky() -> EnvMap {
    let mut map = EnvMap::uniform(256, 128, [0.0; 3]);
    for y in 0..128 {
        for x in 0..256 {
            let band = if (x / 32 + y / 16) % 2 == 0 { 1.0 } else { 0.2 };
            let sky = if y < 64 { 1.0 } else { 0.3 };
            *map.texel_mut(x, y) = [band * sky, band * sky * 0.9, band * sky * 0.8];
        }
    }
    map
}

#[test]
fn median_cut_takes_the_specular_lobe_from_the_map_when_asked() {
    let ctx = context();
    let scene = glossy_scene(0.5);
    let map = banded_sky();
    let frame = sphere_view(&scene, &map);
    let (reference, _) = render_seeded(&ctx, &frame, Mode::Environment, 1, 4096, true, 1234);
    let (from_lights, _) = render(&ctx, &frame, Mode::MedianCut, 64, 64, false);
    let (split, _) = render_run(
        &ctx,
        &frame,
        Run {
            specular_from_map: true,
            ..Run::new(Mode::MedianCut, 64, 64, false)
        },
    );
    let (e_lights, e_split) = (
        relative_rmse(&from_lights, &reference),
        relative_rmse(&split, &reference),
    );
    println!("glossy, 64 lights: specular from the lights {e_lights}, from the map {e_split}");
    assert!(
        e_split < 0.5 * e_lights,
        "the specular lobe from the map ({e_split}) should be far closer to the reference than from 64 point lights ({e_lights})"
    );
    assert_mean_near(&split, &reference, 0.02, "split");
}

#[test]
fn mis_compensation_keeps_the_mean_and_lowers_the_noise_under_a_sun() {
    // The built-in scene under the built-in sky (a sun and a bright
    // horizon): under MIS the map's samples drawn only where the map
    // stands above its mean, the BRDF samples covering the rest.
    let ctx = context();
    let scene = default_scene();
    let map = default_sky(256);
    let frame = Frame {
        scene: &scene,
        map: &map,
        camera: scene.cameras[0],
        size: (64, 48),
    };
    let (reference, _) = render_seeded(&ctx, &frame, Mode::Environment, 1, 4096, false, 1234);
    let mut errors = [0.0f64; 2];
    for (compensated, error) in [false, true].into_iter().zip(&mut errors) {
        let mut squares = 0.0;
        for seed in 1..=4 {
            let (image, _) = render_run(
                &ctx,
                &frame,
                Run {
                    seed,
                    mis_compensation: compensated,
                    ..Run::new(Mode::Environment, 1, 32, true)
                },
            );
            assert_mean_near(
                &image,
                &reference,
                0.01,
                &format!("compensated {compensated}"),
            );
            squares += relative_rmse(&image, &reference).powi(2);
        }
        *error = (squares / 4.0).sqrt();
    }
    let [plain, compensated] = errors;
    println!("MIS at 32 spp, 4 seeds: plain {plain:.4}, compensated {compensated:.4}");
    assert!(
        compensated < 0.95 * plain,
        "the compensated distribution ({compensated}) is not below the plain one ({plain})"
    );
}

#[test]
fn brdf_sampling_makes_mis_pay_on_a_glossy_material() {
    let ctx = context();
    let scene = glossy_scene(1.0);
    let map = banded_sky();
    let frame = sphere_view(&scene, &map);
    let (reference, _) = render_seeded(&ctx, &frame, Mode::Environment, 1, 4096, false, 1234);
    // Unbiased with the GGX lobe's own sampling in the mix.
    let (mis, rays_mis) = render(&ctx, &frame, Mode::Environment, 1, 256, true);
    assert_mean_near(&mis, &reference, 0.01, "MIS");
    // And less noisy than map sampling alone for the same shadow rays.
    let (plain, rays_plain) = render(&ctx, &frame, Mode::Environment, 1, 512, false);
    let (e_mis, e_plain) = (
        relative_rmse(&mis, &reference),
        relative_rmse(&plain, &reference),
    );
    println!("glossy: MIS {e_mis} ({rays_mis} rays), map only {e_plain} ({rays_plain} rays)");
    assert!(
        e_mis < 0.8 * e_plain,
        "MIS {e_mis} ({rays_mis} shadow rays) is not clearly below map sampling's {e_plain} ({rays_plain})"
    );
}

#[test]
fn where_point_lights_stop_approximating_a_glossy_lobe() {
    // Median cut's 256 lights against the environment reference on a metal
    // sphere, as the roughness falls: a rough lobe integrates the lights
    // smoothly, a glossy one picks out single lights.
    let ctx = context();
    let map = default_sky(256);
    let mut errors = Vec::new();
    for roughness in [1.0f32, 0.6, 0.35, 0.15] {
        let scene = sphere_of(1.0, roughness);
        let frame = sphere_view(&scene, &map);
        let (reference, _) = render_seeded(&ctx, &frame, Mode::Environment, 1, 2048, true, 1234);
        let (lights, _) = render(&ctx, &frame, Mode::MedianCut, 256, 16, false);
        errors.push((roughness, relative_rmse(&lights, &reference)));
    }
    println!("median cut, 256 lights, metal sphere: (roughness, relative RMSE) {errors:?}");
    // Measured: 0.047, 0.043, 0.18, 5.8. Rough: close; glossy: far off
    // (the sun, one of the lights, becomes a spike).
    assert!(errors[0].1 < 0.07 && errors[1].1 < 0.07, "{errors:?}");
    assert!(errors[2].1 > 2.0 * errors[0].1, "{errors:?}");
    assert!(errors[3].1 > 10.0 * errors[0].1, "{errors:?}");
}

#[test]
fn stratified_mode_with_mis_converges_and_finds_a_mirror() {
    // A near-mirror under the banded sky: the regions alone almost never
    // land in the lobe, so each pixel is dark or a firefly; with BRDF
    // samples weighed against the strata's draws (interleaved, or drawn
    // by energy) it converges as environment mode with MIS does.
    let ctx = context();
    let scene = sphere_of(1.0, 0.03);
    let map = banded_sky();
    let frame = sphere_view(&scene, &map);
    let (reference, _) = render_seeded(&ctx, &frame, Mode::Environment, 1, 4096, true, 1234);
    let (regions_alone, rays_alone) = render(&ctx, &frame, Mode::Stratified, 64, 64, false);
    let e_alone = relative_rmse(&regions_alone, &reference);
    // The control variate on (the default) leaves the mirror's MIS alone.
    for (energy, control_variate) in [(false, false), (true, false), (false, true)] {
        let (image, rays) = render_run(
            &ctx,
            &frame,
            Run {
                energy,
                control_variate,
                ..Run::new(Mode::Stratified, 64, 64, true)
            },
        );
        assert_mean_near(&image, &reference, 0.01, &format!("MIS, energy {energy}"));
        // At equal shadow rays (error falls as 1 / sqrt(rays)).
        let e = relative_rmse(&image, &reference) * (rays as f64 / rays_alone as f64).sqrt();
        println!(
            "mirror, stratified 64 spp: with MIS (energy {energy}) {e:.4} at equal rays, regions alone {e_alone:.4}"
        );
        assert!(
            e < 0.25 * e_alone,
            "with MIS {e} (energy {energy}) is not far below the regions alone {e_alone}"
        );
    }
}
