//! Interleaved light evaluation in median cut mode: each light once per
//! pixel at one of its samples. It must give the exhaustive sum exactly on
//! an unshadowed plane, and converge to it in shadowed scenes as the
//! samples per pixel grow past the light count. The energy allocation
//! (shadow rays drawn in proportion to the lights' energy) must have the
//! exhaustive sum's mean, and beat interleaving at equal rays under a sun.

use crate::common;

use common::{context, look_at, white_scene};
use glam::Vec3;
use mediancut_core::EnvMap;
use mediancut_core::bvh::Bvh;
use mediancut_core::envmap::EnvSampler;
use mediancut_core::image::Image;
use mediancut_core::lights::LightSet;
use mediancut_core::scene::{Camera, Scene, default_scene, shapes};
use mediancut_core::sky::default_sky;
use mediancut_gpu::frame::plan::interleave_for;
use mediancut_gpu::{GpuContext, Mode, RenderSettings, Renderer, Tracer};

struct Frame<'a> {
    scene: &'a Scene,
    map: &'a EnvMap,
    lights: &'a LightSet,
    camera: Camera,
    size: (u32, u32),
}

fn render(ctx: &GpuContext, frame: &Frame, spp: u32, light_interleave: u32) -> (Image, u64) {
    render_with(ctx, frame, spp, light_interleave, 0, 5)
}

fn render_with(
    ctx: &GpuContext,
    frame: &Frame,
    spp: u32,
    light_interleave: u32,
    light_draws: u32,
    seed: u32,
) -> (Image, u64) {
    let mut r = Renderer::new(&ctx.device, &ctx.queue, &ctx.lost, Tracer::Bvh).unwrap();
    r.upload_scene(frame.scene, &Bvh::build(&frame.scene.triangles))
        .unwrap();
    r.upload_environment(frame.map, &EnvSampler::new(frame.map))
        .unwrap();
    r.upload_lights(frame.lights).unwrap();
    r.begin(RenderSettings {
        seed,
        light_interleave,
        light_draws,
        ..RenderSettings::new(Mode::MedianCut, frame.camera, frame.size.0, frame.size.1)
    })
    .unwrap();
    r.render(spp, &mut |_, _| {}).unwrap();
    let out = r.read().unwrap();
    let errors = ctx.errors.take();
    assert!(errors.is_empty(), "wgpu errors: {errors:?}");
    (out.image, out.shadow_rays)
}

fn rms_difference(a: &Image, b: &Image) -> (f64, f64) {
    let (mut se, mut sum, mut n) = (0.0f64, 0.0f64, 0usize);
    for (p, q) in a.pixels().iter().zip(b.pixels()) {
        for c in 0..3 {
            se += ((p[c] - q[c]) as f64).powi(2);
            sum += q[c] as f64;
            n += 1;
        }
    }
    ((se / n as f64).sqrt(), sum / n as f64)
}

#[test]
fn interleaved_equals_exhaustive_on_an_unshadowed_plane() {
    let ctx = context();
    let scene = white_scene(shapes::ground(100.0, 0.0, 0), 0.7);
    let map = default_sky(256);
    let lights = common::lights(&map, 256);
    // Straight down from 2 m with a narrow field: the plane fills the image.
    let camera = Camera {
        up: [0.0, 0.0, -1.0],
        ..look_at(Vec3::new(0.0, 2.0, 0.0), Vec3::ZERO, 30.0)
    };
    let frame = Frame {
        scene: &scene,
        map: &map,
        lights: &lights,
        camera,
        size: (24, 16),
    };
    let spp = 16;
    let (all, rays_all) = render(&ctx, &frame, spp, 1);
    let (interleaved, rays_interleaved) = render(&ctx, &frame, spp, spp);
    assert!(
        all.pixels().iter().all(|p| p[3] == 1.0),
        "the plane must fill the frame"
    );
    for (p, q) in interleaved.pixels().iter().zip(all.pixels()) {
        for c in 0..3 {
            let rel = (p[c] - q[c]).abs() / q[c].abs().max(1e-6);
            assert!(rel < 1e-4, "interleaved {p:?} vs exhaustive {q:?}");
        }
    }
    // Each light once per pixel instead of once per sample.
    assert_eq!(rays_interleaved * spp as u64, rays_all);
}

#[test]
fn interleaved_converges_to_exhaustive_in_a_shadowed_scene() {
    let ctx = context();
    let scene = default_scene();
    let map = default_sky(256);
    // Few lights, so that past 8 samples each light gets several sub-pixel
    // positions and the pixel's shadows are sampled ever more finely.
    let lights = common::lights(&map, 8);
    let frame = Frame {
        scene: &scene,
        map: &map,
        lights: &lights,
        camera: scene.cameras[0],
        size: (48, 36),
    };
    let mut errors = Vec::new();
    for spp in [8, 32, 128] {
        let (all, _) = render(&ctx, &frame, spp, 1);
        let (interleaved, _) = render(&ctx, &frame, spp, interleave_for(spp, 8));
        let (rms, mean) = rms_difference(&interleaved, &all);
        let (_, mean_interleaved) = rms_difference(&all, &interleaved);
        assert!(
            (mean_interleaved - mean).abs() < 0.02 * mean,
            "spp {spp}: mean {mean_interleaved} vs {mean}"
        );
        errors.push((spp, rms / mean));
    }
    println!("relative RMS difference, interleaved against all: {errors:?}");
    for pair in errors.windows(2) {
        assert!(pair[1].1 < pair[0].1, "does not converge: {errors:?}");
    }
    assert!(
        errors[2].1 < 0.5 * errors[0].1,
        "converges too slowly: {errors:?}"
    );
}

/// The built-in scene from its own camera.
fn built_in_frame<'a>(
    scene: &'a Scene,
    map: &'a EnvMap,
    lights: &'a LightSet,
    size: (u32, u32),
) -> Frame<'a> {
    Frame {
        scene,
        map,
        lights,
        camera: scene.cameras[0],
        size,
    }
}

/// Mean radiance over the covered pixels, the channels together.
fn covered_mean(image: &Image) -> f64 {
    let (mean, _) = common::mean_over_covered(image);
    mean.iter().sum::<f64>() / 3.0
}

#[test]
fn energy_allocation_has_the_mean_of_every_light_in_a_shadowed_scene() {
    let ctx = context();
    let scene = default_scene();
    // The built-in sky's small sun: a few lights hold most of the energy.
    let map = default_sky(256);
    let lights = common::lights(&map, 64);
    let frame = built_in_frame(&scene, &map, &lights, (48, 36));
    let n = lights.lights.len() as u32;
    let (all, _) = render_with(&ctx, &frame, 64, 1, 0, 5);
    // Four seeds of the energy allocation: their means scatter about the
    // exhaustive one by their own noise, which they measure.
    let means: Vec<f64> = (1..=4)
        .map(|seed| {
            let (energy, _) = render_with(&ctx, &frame, 16, interleave_for(16, n), n, seed);
            covered_mean(&energy)
        })
        .collect();
    let mean = means.iter().sum::<f64>() / 4.0;
    let spread = (means.iter().map(|m| (m - mean).powi(2)).sum::<f64>() / 3.0).sqrt();
    let expected = covered_mean(&all);
    println!("energy means {means:?}, exhaustive {expected}");
    assert!(
        (mean - expected).abs() < 4.0 * spread / 2.0 + 1e-3 * expected,
        "energy allocation mean {mean} (spread {spread}) vs every light {expected}"
    );
}

#[test]
fn energy_allocation_beats_interleaving_at_equal_rays_under_a_sun() {
    let ctx = context();
    let scene = default_scene();
    let map = default_sky(256);
    let lights = common::lights(&map, 256);
    let frame = built_in_frame(&scene, &map, &lights, (64, 48));
    let n = lights.lights.len() as u32;
    let spp = 16;
    // Both converge to every light at every sample.
    let (target, _) = render_with(&ctx, &frame, 256, 1, 0, 9);
    let (mut interleaved, mut energy) = ((0.0, 0), (0.0, 0));
    for seed in 1..=3 {
        let (image, rays) = render_with(&ctx, &frame, spp, interleave_for(spp, n), 0, seed);
        interleaved.0 += rms_difference(&image, &target).0.powi(2);
        interleaved.1 += rays;
        let (image, rays) = render_with(&ctx, &frame, spp, interleave_for(spp, n), n, seed);
        energy.0 += rms_difference(&image, &target).0.powi(2);
        energy.1 += rays;
    }
    // Mean squared error times rays: what a render of a given error costs
    // (the energy allocation aims a few more of its rays at lights facing
    // the surface, which interleaving skips; this charges them).
    let cost = |(mse, rays): (f64, u64)| mse / 3.0 * rays as f64;
    println!(
        "MSE x shadow rays: interleaved {:.4e} ({} rays), energy {:.4e} ({} rays)",
        cost(interleaved),
        interleaved.1,
        cost(energy),
        energy.1
    );
    assert!(
        cost(energy) < 0.9 * cost(interleaved),
        "energy {:.4e} vs interleaved {:.4e}",
        cost(energy),
        cost(interleaved)
    );
}

#[test]
fn energy_allocation_converges_to_exhaustive_as_samples_grow_past_the_lights() {
    // Past one cycle each cycle draws its lights afresh, so that a pixel's
    // own estimate converges (it must not repeat one draw per cycle).
    let ctx = context();
    let scene = default_scene();
    let map = default_sky(256);
    let lights = common::lights(&map, 8);
    let frame = built_in_frame(&scene, &map, &lights, (48, 36));
    let n = lights.lights.len() as u32;
    let mut errors = Vec::new();
    for spp in [8, 32, 128] {
        let (all, _) = render_with(&ctx, &frame, spp, 1, 0, 5);
        let (energy, _) = render_with(&ctx, &frame, spp, interleave_for(spp, n), n, 5);
        let (rms, mean) = rms_difference(&energy, &all);
        errors.push((spp, rms / mean));
    }
    println!("relative RMS difference, energy against all: {errors:?}");
    for pair in errors.windows(2) {
        assert!(pair[1].1 < pair[0].1, "does not converge: {errors:?}");
    }
    assert!(
        errors[2].1 < 0.5 * errors[0].1,
        "converges too slowly: {errors:?}"
    );
}
