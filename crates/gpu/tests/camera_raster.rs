//! Camera rays by rasterization (the default) against traced ones: the same
//! estimator, so the same image but for the noise, on the built-in scene,
//! on a shared model of single-sided materials, on each side of one quad,
//! where alpha-tested and blended triangles stand in front of the opaque
//! ones the rasterizer draws, and in a scene of alpha alone (traced).

use crate::common;

use common::{context, look_at, white_scene};
use glam::Vec3;
use mediancut_core::bvh::Bvh;
use mediancut_core::envmap::{EnvMap, EnvSampler};
use mediancut_core::image::Image;
use mediancut_core::scene::{AlphaMode, Camera, CameraRequest, Material, Scene, Triangle, shapes};
use mediancut_gpu::{CameraRays, GpuContext, Mode, RenderSettings, Renderer, Tracer};

struct Rendered {
    image: Image,
    /// The raster's cells along a pixel's side (0: traced).
    side: u32,
}

fn render(
    ctx: &GpuContext,
    scene: &Scene,
    map: &EnvMap,
    camera: Camera,
    (spp, seed): (u32, u32),
    camera_rays: CameraRays,
    tracer: Tracer,
) -> Rendered {
    let bvh = Bvh::build(&scene.triangles);
    let mut r = Renderer::new(&ctx.device, &ctx.queue, &ctx.lost, tracer).unwrap();
    r.upload_scene(scene, &bvh).unwrap();
    r.upload_environment(map, &EnvSampler::new(map)).unwrap();
    r.begin(RenderSettings {
        seed,
        camera_rays,
        ..RenderSettings::new(Mode::Environment, camera, 64, 48)
    })
    .unwrap();
    r.render(spp, &mut |_, _| {}).unwrap();
    let side = r.camera_raster_side();
    let image = r.read().unwrap().image;
    let errors = ctx.errors.take();
    assert!(errors.is_empty(), "wgpu errors: {errors:?}");
    Rendered { image, side }
}

fn mean(image: &Image, channel: usize) -> f64 {
    image
        .pixels()
        .iter()
        .map(|p| p[channel] as f64)
        .sum::<f64>()
        / image.pixels().len() as f64
}

fn rmse(a: &Image, b: &Image) -> f64 {
    let n = a.pixels().len() as f64;
    let sum: f64 = a
        .pixels()
        .iter()
        .zip(b.pixels())
        .map(|(p, q)| {
            (0..3)
                .map(|c| (p[c] as f64 - q[c] as f64).powi(2))
                .sum::<f64>()
        })
        .sum();
    (sum / (3.0 * n)).sqrt()
}

fn shared_model(name: &str) -> Option<Scene> {
    let dir = std::env::var("MEDIANCUT_ASSETS").ok()?;
    let path = std::path::Path::new(&dir).join(format!("models/{name}/{name}.glb"));
    Some(Scene::load_gltf(&path).unwrap_or_else(|e| panic!("{e}")))
}

/// The same scene with camera rays rasterized and traced: coverage and
/// radiance agree in the mean, and against a traced reference the
/// rasterized image's error is no larger (its samples are stratified over
/// each pixel, the traced ones independent).
fn assert_raster_matches_trace(ctx: &GpuContext, scene: &Scene, map: &EnvMap, what: &str) {
    let (min, max) = scene.bounds();
    let camera = scene
        .camera(&CameraRequest::default(), 64.0 / 48.0)
        .unwrap_or_else(|_| Camera::framing(min, max, 64.0 / 48.0, 40.0));
    let reference = render(
        ctx,
        scene,
        map,
        camera,
        (1024, 99),
        CameraRays::Trace,
        Tracer::Bvh,
    );
    for tracer in common::tracers(ctx) {
        let (mut traced_error, mut raster_error) = (0.0, 0.0);
        for seed in 1..=3 {
            let traced = render(
                ctx,
                scene,
                map,
                camera,
                (32, seed),
                CameraRays::Trace,
                tracer,
            );
            let raster = render(
                ctx,
                scene,
                map,
                camera,
                (32, seed),
                CameraRays::Raster,
                tracer,
            );
            assert_eq!((traced.side, raster.side), (0, 8), "{what}");
            for channel in 0..4 {
                let (t, r, truth) = (
                    mean(&traced.image, channel),
                    mean(&raster.image, channel),
                    mean(&reference.image, channel),
                );
                // Coverage (alpha) and radiance, over the whole image.
                assert!(
                    (r - truth).abs() <= 0.01 * truth.abs() + 1e-4,
                    "{what} ({tracer}), channel {channel}: raster {r}, traced {t}, reference {truth}"
                );
            }
            traced_error += rmse(&traced.image, &reference.image);
            raster_error += rmse(&raster.image, &reference.image);
        }
        assert!(
            raster_error <= 1.05 * traced_error,
            "{what} ({tracer}): RMSE rasterized {raster_error}, traced {traced_error}"
        );
    }
}

#[test]
fn rasterized_camera_rays_see_what_traced_ones_see() {
    let ctx = context();
    let map = mediancut_core::sky::default_sky(128);
    let mut scene = shapes::default_scene();
    scene.make_clay(0.8);
    assert_raster_matches_trace(&ctx, &scene, &map, "built-in scene");
}

#[test]
#[ignore = "needs MEDIANCUT_ASSETS"]
fn rasterized_camera_rays_see_single_sided_models_as_traced_ones() {
    let ctx = context();
    let map = mediancut_core::sky::default_sky(128);
    // Every material of the milk truck is single-sided.
    let scene = shared_model("CesiumMilkTruck").expect("MEDIANCUT_ASSETS is not set");
    assert!(scene.materials.iter().all(|m| !m.double_sided));
    assert_raster_matches_trace(&ctx, &scene, &map, "CesiumMilkTruck");
}

/// A 2x2 quad in the plane z = 0 whose front faces +z (counter-clockwise
/// seen from there), of one material.
fn quad(material: Material) -> Scene {
    let p = |x: f32, y: f32| Vec3::new(x, y, 0.0);
    let tri = |c: [Vec3; 3]| Triangle {
        positions: c,
        normals: None,
        uvs: [glam::Vec2::ZERO; 3],
        material: 0,
        tangents: None,
        colors: None,
    };
    let mut scene = white_scene(
        vec![
            tri([p(-1.0, -1.0), p(1.0, -1.0), p(1.0, 1.0)]),
            tri([p(-1.0, -1.0), p(1.0, 1.0), p(-1.0, 1.0)]),
        ],
        0.5,
    );
    scene.materials = vec![material];
    scene
}

#[test]
fn a_single_sided_quad_is_seen_from_its_front_only() {
    let ctx = context();
    let map = EnvMap::uniform(8, 4, [1.0; 3]);
    let front = look_at(Vec3::new(0.0, 0.0, 4.0), Vec3::ZERO, 20.0);
    let back = look_at(Vec3::new(0.0, 0.0, -4.0), Vec3::ZERO, 20.0);
    for double_sided in [false, true] {
        let scene = quad(Material {
            double_sided,
            ..Default::default()
        });
        for (camera, side) in [(front, "front"), (back, "back")] {
            for rays in [CameraRays::Raster, CameraRays::Trace] {
                let out = render(&ctx, &scene, &map, camera, (4, 1), rays, Tracer::Bvh);
                // The middle pixel: covered where the quad is seen.
                let alpha = out.image.pixel(32, 24)[3];
                let seen = double_sided || side == "front";
                assert_eq!(
                    alpha,
                    if seen { 1.0 } else { 0.0 },
                    "double-sided {double_sided}, from the {side}, {rays:?}"
                );
            }
        }
    }
}

#[test]
fn a_scene_without_opaque_triangles_traces_its_camera_rays() {
    let ctx = context();
    let map = EnvMap::uniform(8, 4, [1.0; 3]);
    let camera = look_at(Vec3::new(0.0, 0.0, 4.0), Vec3::ZERO, 40.0);
    let scene = quad(Material {
        base_color: [0.5, 0.5, 0.5, 0.5],
        alpha: AlphaMode::Blend,
        ..Default::default()
    });
    let run = |rays| render(&ctx, &scene, &map, camera, (16, 1), rays, Tracer::Bvh);
    let (raster, traced) = (run(CameraRays::Raster), run(CameraRays::Trace));
    assert_eq!(raster.side, 0);
    // The same path, so the same image, bit for bit.
    assert!(raster.image.pixels() == traced.image.pixels());
}

#[test]
fn alpha_tested_and_blended_triangles_are_traced_in_front_of_the_raster() {
    // A half-transparent quad (blended: stochastic opacity) in front of an
    // opaque one, and a cut-out quad (masked) in front of it.
    let ctx = context();
    let map = EnvMap::uniform(8, 4, [1.0; 3]);
    let camera = look_at(Vec3::new(0.0, 0.0, 4.0), Vec3::ZERO, 40.0);
    let at = |scene: Scene, z: f32| -> Vec<Triangle> {
        scene
            .triangles
            .into_iter()
            .map(|mut t| {
                t.positions = t.positions.map(|p| p + Vec3::new(0.0, 0.0, z));
                t
            })
            .collect()
    };
    let mut triangles = at(quad(Material::default()), -1.0);
    for (material, z) in [(1, 0.0), (2, 0.5)] {
        triangles.extend(at(quad(Material::default()), z).into_iter().map(|mut t| {
            t.material = material;
            t.uvs = t.positions.map(|p| glam::Vec2::new((p.x + 1.0) / 2.0, 0.5));
            t
        }));
    }
    let scene = Scene {
        name: "alpha in front".into(),
        triangles,
        materials: vec![
            Material::default(),
            Material {
                base_color: [0.2, 0.2, 0.2, 0.5],
                alpha: AlphaMode::Blend,
                double_sided: true,
                ..Default::default()
            },
            Material {
                base_color: [0.0, 0.0, 0.0, 1.0],
                texture: Some(0),
                alpha: AlphaMode::Mask(0.5),
                double_sided: true,
                ..Default::default()
            },
        ],
        // Alpha 0 on the left half, 1 on the right.
        textures: vec![common::half_cut_out_texture()],
        ..Default::default()
    };
    let raster = render(
        &ctx,
        &scene,
        &map,
        camera,
        (256, 1),
        CameraRays::Raster,
        Tracer::Bvh,
    );
    let traced = render(
        &ctx,
        &scene,
        &map,
        camera,
        (256, 2),
        CameraRays::Trace,
        Tracer::Bvh,
    );
    assert_eq!((raster.side, traced.side), (8, 0));
    // The quads cover columns 16 to 48 and rows 8 to 40. Left of the
    // middle: through the cut-out, half the time the blended grey and half
    // the opaque quad behind; right: the mask's black.
    let block = |image: &Image, x0: u32| {
        let mut sum = [0.0f64; 4];
        for y in 18..30 {
            for x in x0..x0 + 12 {
                let p = image.pixel(x, y);
                (0..4).for_each(|c| sum[c] += p[c] as f64 / 144.0);
            }
        }
        sum
    };
    for x0 in [18, 34] {
        let (r, t) = (block(&raster.image, x0), block(&traced.image, x0));
        // The blend's stochastic opacity leaves these means about 1 % of
        // noise at 256 spp (seeds of either path: 0.449-0.457).
        assert!(
            (r[0] - t[0]).abs() <= 0.03 * t[0].max(0.01),
            "columns from {x0}: raster {r:?}, traced {t:?}"
        );
        assert!(
            (r[3] - t[3]).abs() <= 0.01,
            "coverage {} and {}",
            r[3],
            t[3]
        );
    }
    assert_eq!(block(&raster.image, 34)[0], 0.0);
    assert!(block(&raster.image, 18)[0] > 0.1);
    let (r, t) = (mean(&raster.image, 0), mean(&traced.image, 0));
    assert!((r - t).abs() <= 0.005 * t, "mean: raster {r}, traced {t}");
}
