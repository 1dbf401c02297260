//! The physics, not only the pixels: the furnace, shadows, a half-space sky
//! on a floor, and convergence of the two lightings toward each other.

use crate::common;

use common::{Job, context, lights, look_at, mean_over_covered, one_light, render, white_scene};
use glam::Vec3;
use mediancut_core::EnvMap;
use mediancut_core::bvh::Bvh;
use mediancut_core::envmap::EnvTransform;
use mediancut_core::lights::LightSet;
use mediancut_core::scene::{Scene, shapes};
use mediancut_gpu::Mode;

fn sphere_scene() -> Scene {
    white_scene(shapes::sphere(Vec3::ZERO, 1.0, 96, 48, 0), 1.0)
}

#[test]
fn furnace_white_sphere_in_a_uniform_sky_renders_one() {
    let ctx = context();
    let scene = sphere_scene();
    let map = EnvMap::uniform(128, 64, [1.0; 3]);
    let camera = look_at(Vec3::new(0.0, 0.0, 4.0), Vec3::ZERO, 30.0);
    // Environment: the mean over the object within 1 % at 256 spp.
    let env = render(
        &ctx,
        &Job {
            scene: &scene,
            map: &map,
            lights: None,
            mode: Mode::Environment,
            camera,
            size: (48, 48),
            spp: 256,
            transform: EnvTransform::default(),
        },
    );
    let (mean, n) = mean_over_covered(&env.image);
    assert!(n > 500, "only {n} pixels on the sphere");
    for c in mean {
        assert!((c - 1.0).abs() < 0.01, "environment furnace: {mean:?}");
    }
    // The background is the map.
    assert!((env.image.pixel(0, 0)[0] - 1.0).abs() < 1e-6);
    // Median cut with 256 lights within 2 %.
    let set = lights(&map, 256);
    let mc = render(
        &ctx,
        &Job {
            scene: &scene,
            map: &map,
            lights: Some(&set),
            mode: Mode::MedianCut,
            camera,
            size: (48, 48),
            spp: 4,
            transform: EnvTransform::default(),
        },
    );
    let (mean, _) = mean_over_covered(&mc.image);
    for c in mean {
        assert!((c - 1.0).abs() < 0.02, "median cut furnace: {mean:?}");
    }
    // Every covered pixel, not just the mean, is close for median cut.
    for p in mc.image.pixels().iter().filter(|p| p[3] >= 1.0) {
        assert!((p[0] - 1.0).abs() < 0.06, "median cut pixel {p:?}");
    }
}

/// A floor of albedo 0.5 (y = 0, 8 x 8) and a box floating above it.
fn floor_and_box() -> Scene {
    let mut triangles = shapes::ground(8.0, 0.0, 0);
    triangles.extend(shapes::cuboid(
        glam::Mat4::from_scale_rotation_translation(
            Vec3::splat(1.0),
            glam::Quat::IDENTITY,
            Vec3::new(0.0, 1.5, 0.0),
        ),
        0,
    ));
    white_scene(triangles, 0.5)
}

#[test]
fn a_blocked_light_gives_zero_and_an_open_one_its_cosine() {
    let ctx = context();
    let scene = floor_and_box();
    let bvh = Bvh::build(&scene.triangles);
    // Black map: only the light lights the floor.
    let map = EnvMap::uniform(16, 8, [0.0; 3]);
    let direction = Vec3::new(1.0, 1.0, 0.0).normalize();
    let set = one_light(direction, std::f64::consts::PI);
    let camera = look_at(Vec3::new(0.0, 9.0, 0.01), Vec3::ZERO, 50.0);
    let (w, h) = (64u32, 64u32);
    let out = render(
        &ctx,
        &Job {
            scene: &scene,
            map: &map,
            lights: Some(&set),
            mode: Mode::MedianCut,
            camera,
            size: (w, h),
            spp: 4,
            transform: EnvTransform::default(),
        },
    );
    // Classify each pixel on the CPU: its four corners and centre must all
    // land on the floor, all lit or all shadowed.
    let eye = Vec3::from(camera.eye);
    let lit_value = 0.5 / std::f32::consts::PI * std::f32::consts::PI * direction.y;
    let (mut lit, mut shadowed) = (0, 0);
    for y in 0..h {
        for x in 0..w {
            let mut class = None;
            let mut consistent = true;
            for (fx, fy) in [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0), (0.5, 0.5)] {
                let d = camera.ray_direction((w, h), (x as f32 + fx, y as f32 + fy));
                let Some(hit) = bvh.intersect(eye, d, 0.0, f32::INFINITY) else {
                    consistent = false;
                    break;
                };
                let p = eye + d * hit.t;
                if p.y.abs() > 1e-4 {
                    consistent = false;
                    break;
                }
                let blocked = bvh.occluded(p + Vec3::Y * 1e-4, direction, 0.0, f32::INFINITY);
                if class.is_some_and(|c| c != blocked) {
                    consistent = false;
                    break;
                }
                class = Some(blocked);
            }
            if !consistent {
                continue;
            }
            let v = out.image.pixel(x, y)[0];
            if class == Some(true) {
                assert_eq!(v, 0.0, "pixel ({x},{y}) is in the shadow");
                shadowed += 1;
            } else {
                assert!(
                    (v - lit_value).abs() < 1e-4,
                    "pixel ({x},{y}) lit: {v} vs {lit_value}"
                );
                lit += 1;
            }
        }
    }
    assert!(lit > 500 && shadowed > 50, "lit {lit}, shadowed {shadowed}");
}

#[test]
fn a_half_space_sky_lights_a_floor_as_the_cosine_integral_says() {
    // Radiance L above the horizon, nothing below: a floor of albedo a sees
    // irradiance pi L and has radiance a L.
    let ctx = context();
    let (w, h) = (128u32, 64u32);
    let radiance = 0.8f32;
    let texels = (0..w * h)
        .map(|i| {
            if i / w < h / 2 {
                [radiance; 3]
            } else {
                [0.0; 3]
            }
        })
        .collect();
    let map = EnvMap::from_texels("half space", w, h, texels);
    let scene = white_scene(shapes::ground(50.0, 0.0, 0), 0.5);
    let camera = look_at(Vec3::new(0.0, 3.0, 0.01), Vec3::ZERO, 60.0);
    let expected = 0.5 * radiance as f64;
    for (mode, spp, tolerance) in [(Mode::Environment, 256, 0.01), (Mode::MedianCut, 2, 0.02)] {
        let set = lights(&map, 256);
        let out = render(
            &ctx,
            &Job {
                scene: &scene,
                map: &map,
                lights: Some(&set),
                mode,
                camera,
                size: (32, 32),
                spp,
                transform: EnvTransform::default(),
            },
        );
        let (mean, n) = mean_over_covered(&out.image);
        assert_eq!(n, 32 * 32);
        assert!(
            (mean[0] / expected - 1.0).abs() < tolerance,
            "{mode:?}: floor {} vs {expected}",
            mean[0]
        );
    }
}

/// Relative RMS difference of two images over 4x4 blocks (which averages
/// Monte Carlo noise), on pixels both see geometry in.
fn block_error(a: &mediancut_core::image::Image, b: &mediancut_core::image::Image) -> f64 {
    let (w, h) = (a.width(), a.height());
    let (mut num, mut den) = (0.0f64, 0.0f64);
    for by in 0..h / 4 {
        for bx in 0..w / 4 {
            let (mut sa, mut sb) = (0.0f64, 0.0f64);
            for y in 4 * by..4 * by + 4 {
                for x in 4 * bx..4 * bx + 4 {
                    let (pa, pb) = (a.pixel(x, y), b.pixel(x, y));
                    sa += mediancut_core::color::luminance([pa[0], pa[1], pa[2]]) as f64;
                    sb += mediancut_core::color::luminance([pb[0], pb[1], pb[2]]) as f64;
                }
            }
            num += (sa - sb).powi(2);
            den += sb * sb;
        }
    }
    (num / den).sqrt()
}

fn check_convergence(
    scene: &Scene,
    map: &EnvMap,
    camera: mediancut_core::scene::Camera,
) -> Vec<f64> {
    let ctx = context();
    let size = (48, 48);
    fn job<'a>(
        scene: &'a Scene,
        map: &'a EnvMap,
        camera: mediancut_core::scene::Camera,
        size: (u32, u32),
        mode: Mode,
        spp: u32,
        set: Option<&'a LightSet>,
    ) -> Job<'a> {
        Job {
            scene,
            map,
            lights: set,
            mode,
            camera,
            size,
            spp,
            transform: EnvTransform::default(),
        }
    }
    let reference = render(
        &ctx,
        &job(scene, map, camera, size, Mode::Environment, 1024, None),
    )
    .image;
    let mut errors = Vec::new();
    for (n, spp) in [(4usize, 16u32), (64, 64), (1024, 256)] {
        let set = lights(map, n);
        let mc = render(
            &ctx,
            &job(scene, map, camera, size, Mode::MedianCut, 16, Some(&set)),
        )
        .image;
        let env = render(
            &ctx,
            &job(scene, map, camera, size, Mode::Environment, spp, None),
        )
        .image;
        errors.push(block_error(&mc, &reference));
        errors.push(block_error(&env, &reference));
    }
    // Both lightings approach the converged environment image.
    assert!(
        errors[4] < errors[0],
        "median cut: 1024 lights {} vs 4 lights {}",
        errors[4],
        errors[0]
    );
    assert!(
        errors[5] < errors[1],
        "environment: 256 spp {} vs 16 spp {}",
        errors[5],
        errors[1]
    );
    errors
}

#[test]
fn median_cut_and_environment_converge_together_on_a_synthetic_sky() {
    let scene = mediancut_core::scene::default_scene();
    let map = mediancut_core::sky::default_sky(256);
    let errors = check_convergence(&scene, &map, scene.cameras[0]);
    assert!(
        errors[4] < 0.05,
        "1024 lights still {} from the reference",
        errors[4]
    );
}

#[test]
#[ignore = "needs MEDIANCUT_ASSETS"]
fn median_cut_and_environment_converge_together_on_a_real_map_and_model() {
    let dir = std::path::PathBuf::from(
        std::env::var("MEDIANCUT_ASSETS")
            .expect("MEDIANCUT_ASSETS is not set: point it at ../shared/assets"),
    );
    let map = EnvMap::load(dir.join("env/studio_small_03_1k.hdr")).unwrap();
    let scene = Scene::load_gltf(&dir.join("models/BoxTextured/BoxTextured.gltf")).unwrap();
    let (min, max) = scene.bounds();
    let camera = mediancut_core::scene::Camera::framing(min, max, 1.0, 40.0);
    let errors = check_convergence(&scene, &map, camera);
    println!("errors (mc, env) at (4 lights, 16 spp), (64, 64), (1024, 256): {errors:?}");
}
