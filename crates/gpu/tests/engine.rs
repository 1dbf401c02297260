//! Engine mode (the engine rig as a real-time engine draws it): the
//! prefiltered cube map against a CPU integration of the same lobe; the
//! furnace, where SH9 and the split sum are exact or nearly; and the
//! approximation's error against the ground truth, printed.

use crate::common;

use common::{context, look_at, mean_over_covered, white_scene};
use glam::{DVec3, Vec3};
use mediancut_core::brdf::ggx_d;
use mediancut_core::bvh::Bvh;
use mediancut_core::envmap::{
    EnvMap, EnvSampler, EnvTransform, row_solid_angle, uv_to_direction_f64,
};
use mediancut_core::image::Image;
use mediancut_core::lights::{SunOptions, find_sun};
use mediancut_core::scene::{Camera, Scene, shapes};
use mediancut_core::sh::Sh9;
use mediancut_core::sky::default_sky;
use mediancut_gpu::pack::{CubeLayout, EngineRig, EngineSun};
use mediancut_gpu::{GpuContext, Mode, RenderSettings, Renderer, Tracer};

/// The direction through texel (x, y) of cube face `face` of side `n`
/// (OpenGL's faces, as mapping.wgsl's cube_direction).
fn cube_direction(face: usize, x: u32, y: u32, n: u32) -> DVec3 {
    let a = 2.0 * (x as f64 + 0.5) / n as f64 - 1.0;
    let b = 2.0 * (y as f64 + 0.5) / n as f64 - 1.0;
    let d = match face {
        0 => DVec3::new(1.0, -b, -a),
        1 => DVec3::new(-1.0, -b, a),
        2 => DVec3::new(a, 1.0, b),
        3 => DVec3::new(a, -1.0, -b),
        4 => DVec3::new(a, -b, 1.0),
        _ => DVec3::new(-a, -b, -1.0),
    };
    d.normalize()
}

/// The lobe the prefilter estimates, integrated over every texel of the
/// map: `sum L (r . l) D(h) dOmega / sum (r . l) D(h) dOmega`, n = v = r.
fn lobe_integral(map: &EnvMap, r: DVec3, alpha: f64) -> [f64; 3] {
    let (w, h) = (map.width(), map.height());
    let (mut sum, mut weight) = ([0.0f64; 3], 0.0f64);
    for y in 0..h {
        let omega = row_solid_angle(w, h, y);
        for x in 0..w {
            let l = DVec3::from(uv_to_direction_f64(
                (x as f64 + 0.5) / w as f64,
                (y as f64 + 0.5) / h as f64,
            ));
            let cos = r.dot(l);
            if cos <= 0.0 {
                continue;
            }
            let half = (r + l).normalize();
            let k = cos * ggx_d(r.dot(half), alpha) * omega;
            let t = map.texel(x, y);
            for c in 0..3 {
                sum[c] += t[c] as f64 * k;
            }
            weight += k;
        }
    }
    sum.map(|s| s / weight)
}

/// A map with structure at every scale: a sky gradient, bands, a bright
/// patch (no sun: the prefilter sees residuals).
fn structured_map() -> EnvMap {
    let (w, h) = (512u32, 256u32);
    let mut map = EnvMap::uniform(w, h, [0.0; 3]);
    for y in 0..h {
        for x in 0..w {
            let sky = if y < h / 2 {
                1.0 - y as f32 / h as f32
            } else {
                0.2
            };
            let band = if (x / 32) % 2 == 0 { 1.0 } else { 0.5 };
            *map.texel_mut(x, y) = [sky * band, sky * 0.8, 0.6 * band];
        }
    }
    for y in 60..80 {
        for x in 300..330 {
            *map.texel_mut(x, y) = [20.0, 15.0, 10.0];
        }
    }
    map
}

fn engine_renderer(ctx: &GpuContext, rig: &EngineRig) -> Renderer {
    let mut r = Renderer::new(&ctx.device, &ctx.queue, &ctx.lost, Tracer::Bvh).unwrap();
    r.upload_engine(rig).unwrap();
    r
}

#[test]
fn the_prefiltered_cube_map_matches_the_lobe_integrated_on_the_cpu() {
    let ctx = context();
    let map = structured_map();
    let rig = EngineRig {
        sun: None,
        sh9_irradiance: [[0.0; 3]; 9],
        residual: &map,
        cube_size: 32,
    };
    let r = engine_renderer(&ctx, &rig);
    let (layout, cube) = r.engine_cube().unwrap();
    assert_eq!(layout, CubeLayout::new(32).unwrap());
    assert_eq!(cube.len() as u64, layout.texels());
    let mut worst = 0.0f64;
    for mip in 0..layout.mips {
        let n = layout.side(mip);
        let alpha = layout.alpha(mip) as f64;
        let base = layout.offset(mip) as usize;
        for face in 0..6 {
            for (x, y) in [(0, 0), (n / 2, n / 3), (n - 1, n / 2), (n / 4, n - 1)] {
                let r = cube_direction(face, x, y, n);
                let gpu = cube[base + (face * n as usize + y as usize) * n as usize + x as usize];
                let cpu = if mip == 0 {
                    // The mirror mip: the map's texel along r.
                    let uv = mediancut_core::envmap::direction_to_uv_f64(r.to_array());
                    let (tx, ty) = map.texel_of(glam::Vec2::new(uv[0] as f32, uv[1] as f32));
                    map.texel(tx, ty).map(f64::from)
                } else if layout.roughness(mip) < 0.35 {
                    // Lobes a few texels wide: the texel sum is no reference.
                    continue;
                } else {
                    lobe_integral(&map, r, alpha)
                };
                let error = (0..3)
                    .map(|c| (gpu[c] as f64 - cpu[c]).abs() / cpu[c].max(0.05))
                    .fold(0.0, f64::max);
                worst = worst.max(error);
                assert!(
                    error < 0.02,
                    "mip {mip} (roughness {}), face {face}, texel ({x}, {y}): GPU {gpu:?}, CPU {cpu:?}",
                    layout.roughness(mip)
                );
            }
        }
    }
    println!("prefiltered cube: largest relative difference from the CPU lobe {worst:.4}");
    let errors = ctx.errors.take();
    assert!(errors.is_empty(), "wgpu errors: {errors:?}");
}

/// Render `scene` in engine mode with `rig` over `background`.
fn render_engine(
    ctx: &GpuContext,
    scene: &Scene,
    camera: Camera,
    background: &EnvMap,
    rig: &EngineRig,
    spp: u32,
) -> Image {
    let mut r = engine_renderer(ctx, rig);
    r.upload_scene(scene, &Bvh::build(&scene.triangles))
        .unwrap();
    r.upload_environment(background, &EnvSampler::new(background))
        .unwrap();
    r.begin(settings(Mode::Engine, camera, false)).unwrap();
    r.render(spp, &mut |_, _| {}).unwrap();
    let image = r.read().unwrap().image;
    let errors = ctx.errors.take();
    assert!(errors.is_empty(), "wgpu errors: {errors:?}");
    image
}

fn settings(mode: Mode, camera: Camera, mis: bool) -> RenderSettings {
    RenderSettings {
        seed: 3,
        mis,
        ..RenderSettings::new(mode, camera, 48, 48)
    }
}

/// The ground truth of the same frame (environment mode with MIS).
fn render_truth(ctx: &GpuContext, scene: &Scene, camera: Camera, map: &EnvMap, spp: u32) -> Image {
    let mut r = Renderer::new(&ctx.device, &ctx.queue, &ctx.lost, Tracer::Bvh).unwrap();
    r.upload_scene(scene, &Bvh::build(&scene.triangles))
        .unwrap();
    r.upload_environment(map, &EnvSampler::new(map)).unwrap();
    r.begin(settings(Mode::Environment, camera, true)).unwrap();
    r.render(spp, &mut |_, _| {}).unwrap();
    r.read().unwrap().image
}

#[test]
fn engine_mode_passes_the_furnace() {
    // A uniform map of radiance 1: SH9 holds it exactly, so a white
    // Lambertian sphere shows 1 everywhere; a white metal sphere shows the
    // split sum's A + B, its lobe's albedo, which the ground truth also
    // shows (single scattering, no interreflection on a convex shape).
    let ctx = context();
    let map = EnvMap::uniform(128, 64, [1.0; 3]);
    let sh = Sh9::of_map(&map, &EnvTransform::default()).irradiance();
    let rig = EngineRig {
        sun: None,
        sh9_irradiance: sh.0,
        residual: &map,
        cube_size: 16,
    };
    let camera = look_at(Vec3::new(0.0, 0.0, 4.0), Vec3::ZERO, 30.0);
    let matte = white_scene(shapes::sphere(Vec3::ZERO, 1.0, 96, 48, 0), 1.0);
    let image = render_engine(&ctx, &matte, camera, &map, &rig, 1);
    let (mean, n) = mean_over_covered(&image);
    assert!(n > 500);
    for c in mean {
        assert!((c - 1.0).abs() < 1e-3, "matte furnace: {mean:?}");
    }
    let mut metal = matte.clone();
    metal.materials[0].pbr = Some(mediancut_core::scene::MetallicRoughness {
        metallic: 1.0,
        roughness: 0.5,
        texture: None,
        dielectric: Default::default(),
    });
    let engine = mean_over_covered(&render_engine(&ctx, &metal, camera, &map, &rig, 4)).0;
    let truth = mean_over_covered(&render_truth(&ctx, &metal, camera, &map, 512)).0;
    println!("metal furnace: engine {engine:?}, truth {truth:?}");
    for c in 0..3 {
        assert!(
            (engine[c] / truth[c] - 1.0).abs() < 0.03,
            "metal furnace: engine {engine:?} against the truth {truth:?}"
        );
    }
}

#[test]
fn engine_mode_against_the_ground_truth_under_a_sun() {
    // The built-in scene under the built-in sky: the sun from the map,
    // SH9 and the cube of the rest, against the full map. The engine's
    // ambient is unshadowed, so it is brighter where objects hide the sky;
    // the error is printed (it is what the approximation costs) and bounded.
    let ctx = context();
    let map = default_sky(512);
    let found = find_sun(&map, &EnvTransform::default(), &SunOptions::default()).unwrap();
    let sun = found.sun.expect("the built-in sky has a sun");
    let sh = Sh9::of_map(&found.residual, &EnvTransform::default()).irradiance();
    let rig = EngineRig {
        sun: Some(EngineSun {
            direction: sun.direction,
            irradiance: sun.irradiance,
            angle_deg: sun.angle_deg,
        }),
        sh9_irradiance: sh.0,
        residual: &found.residual,
        cube_size: 32,
    };
    let scene = mediancut_core::scene::default_scene();
    let camera = scene.cameras[0];
    let engine = render_engine(&ctx, &scene, camera, &map, &rig, 64);
    let truth = render_truth(&ctx, &scene, camera, &map, 1024);
    let (e, t) = (mean_over_covered(&engine).0, mean_over_covered(&truth).0);
    let (mut se, mut sum, mut n) = (0.0f64, 0.0f64, 0usize);
    for (p, q) in engine.pixels().iter().zip(truth.pixels()) {
        if q[3] >= 1.0 {
            for c in 0..3 {
                se += ((p[c] - q[c]) as f64).powi(2);
                sum += q[c] as f64;
                n += 1;
            }
        }
    }
    let rmse = (se / n as f64).sqrt() / (sum / n as f64);
    println!("engine against the truth: means {e:?} and {t:?}, relative RMSE {rmse:.4}");
    for c in 0..3 {
        assert!((e[c] / t[c] - 1.0).abs() < 0.1, "means {e:?} against {t:?}");
    }
    assert!(rmse < 0.3, "relative RMSE {rmse}");
    let _ = DVec3::ZERO;
}

#[test]
fn cube_sizes_out_of_range_are_refused() {
    let ctx = context();
    let map = EnvMap::uniform(64, 32, [1.0; 3]);
    for size in [0, 3, 48, 2048] {
        let mut r = Renderer::new(&ctx.device, &ctx.queue, &ctx.lost, Tracer::Bvh).unwrap();
        let error = r
            .upload_engine(&EngineRig {
                sun: None,
                sh9_irradiance: [[0.0; 3]; 9],
                residual: &map,
                cube_size: size,
            })
            .err()
            .unwrap_or_else(|| panic!("a cube of {size} was taken"));
        assert!(error.to_string().contains("power of two"), "{error}");
    }
}
