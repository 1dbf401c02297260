//! Helpers shared by the GPU tests: a device on lavapipe when present, and
//! a one-call render.
#![allow(dead_code)]

use glam::Vec3;
use mediancut_core::bvh::Bvh;
use mediancut_core::envmap::EnvSampler;
use mediancut_core::envmap::{EnvMap, EnvTransform};
use mediancut_core::image::Image;
use mediancut_core::lights::LightSet;
use mediancut_core::lights::{CutOptions, Placement, cut_lights};
use mediancut_core::scene::{Camera, IDENTITY_UV, Material, Scene, Texture, Triangle, Wrap};
use mediancut_gpu::renderer::RenderOutput;
use mediancut_gpu::{GpuContext, Mode, RenderSettings, Renderer, Tracer};

/// A fresh device per test, on the CPU adapter when there is one. Errors
/// that escape every error scope are collected and fail the test.
pub fn context() -> GpuContext {
    GpuContext::new_preferring_cpu().unwrap_or_else(|e| panic!("{e}"))
}

/// The tracers to test: both, where the device has ray queries (lavapipe
/// from Mesa 24 on, as CI installs); else the BVH alone, saying so
/// (`mediancut_gpu::device::ray_queries_for_tests`).
pub fn tracers(ctx: &GpuContext) -> Vec<Tracer> {
    match mediancut_gpu::device::ray_queries_for_tests(ctx, "the ray-query tracer") {
        true => vec![Tracer::Bvh, Tracer::RayQuery],
        false => vec![Tracer::Bvh],
    }
}

pub struct Job<'a> {
    pub scene: &'a Scene,
    pub map: &'a EnvMap,
    pub lights: Option<&'a LightSet>,
    pub mode: Mode,
    pub camera: Camera,
    pub size: (u32, u32),
    pub spp: u32,
    pub transform: EnvTransform,
}

pub fn render(ctx: &GpuContext, job: &Job) -> RenderOutput {
    render_with(ctx, job, Tracer::Bvh)
}

pub fn render_with(ctx: &GpuContext, job: &Job, tracer: Tracer) -> RenderOutput {
    let bvh = Bvh::build(&job.scene.triangles);
    bvh.validate().unwrap();
    let mut r = Renderer::new(&ctx.device, &ctx.queue, &ctx.lost, tracer).unwrap();
    r.upload_scene(job.scene, &bvh).unwrap();
    r.upload_environment(job.map, &EnvSampler::new(job.map))
        .unwrap();
    let owned;
    let lights = match job.lights {
        Some(l) => l,
        None => {
            owned = cut_lights(
                job.map,
                &job.transform,
                &CutOptions {
                    lights: 64,
                    placement: Placement::Centroid,
                    ..Default::default()
                },
            )
            .unwrap();
            &owned
        }
    };
    r.upload_lights(lights).unwrap();
    r.begin(RenderSettings {
        env_transform: job.transform,
        ..RenderSettings::new(job.mode, job.camera, job.size.0, job.size.1)
    })
    .unwrap();
    r.render(job.spp, &mut |_, _| {}).unwrap();
    let out = r.read().unwrap();
    let errors = ctx.errors.take();
    assert!(errors.is_empty(), "wgpu errors: {errors:?}");
    out
}

pub fn lights(map: &EnvMap, n: usize) -> LightSet {
    cut_lights(
        map,
        &EnvTransform::default(),
        &CutOptions {
            lights: n,
            placement: Placement::Centroid,
            ..Default::default()
        },
    )
    .unwrap()
}

pub fn white_scene(triangles: Vec<Triangle>, albedo: f32) -> Scene {
    Scene {
        name: "test".into(),
        triangles,
        materials: vec![Material {
            name: "white".into(),
            base_color: [albedo, albedo, albedo, 1.0],
            texture: None,
            pbr: None,
            ..Default::default()
        }],
        ..Default::default()
    }
}

pub fn look_at(eye: Vec3, target: Vec3, yfov_deg: f32) -> Camera {
    Camera {
        eye: eye.to_array(),
        target: target.to_array(),
        up: [0.0, 1.0, 0.0],
        yfov_deg,
    }
}

/// Mean RGB over pixels whose alpha is 1 (every camera sample hit geometry).
pub fn mean_over_covered(image: &Image) -> ([f64; 3], usize) {
    let mut sum = [0.0f64; 3];
    let mut n = 0;
    for p in image.pixels() {
        if p[3] >= 1.0 {
            for c in 0..3 {
                sum[c] += p[c] as f64;
            }
            n += 1;
        }
    }
    (sum.map(|s| s / n.max(1) as f64), n)
}

/// One directional light toward `direction` with the same irradiance in every channel.
pub fn one_light(direction: Vec3, irradiance: f64) -> LightSet {
    use mediancut_core::lights::{DirectionalLight, MapInfo};
    use mediancut_core::partition::{Method, Region};
    let d = direction.normalize().as_dvec3();
    LightSet {
        map: MapInfo {
            path: "test".into(),
            width: 2,
            height: 1,
            integral: [irradiance; 3],
        },
        method: Method::MedianCut,
        placement: Placement::Centroid,
        lights: vec![DirectionalLight {
            direction: d.to_array(),
            uv: [0.0, 0.0],
            irradiance: [irradiance; 3],
            region: Region {
                x0: 0,
                y0: 0,
                x1: 2,
                y1: 1,
            },
            angle_deg: 0.0,
        }],
        engine: None,
    }
}

/// A 2x1 sRGB texture, clamped, whose alpha is 0 on the left half of a
/// quad's u and 1 on its right: a cut-out for `AlphaMode::Mask`.
pub fn half_cut_out_texture() -> Texture {
    Texture {
        width: 2,
        height: 1,
        texels: vec![0x00ff_ffff, 0xffff_ffff],
        wrap_s: Wrap::ClampToEdge,
        wrap_t: Wrap::ClampToEdge,
        srgb: true,
        transform: IDENTITY_UV,
    }
}
