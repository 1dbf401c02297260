//! Median cut shading on the GPU against the same sum computed on the CPU,
//! pixel by pixel, where the image is smooth enough for jittered samples to
//! average to the value at the pixel centre.

use crate::common;

use common::{Job, context, lights, look_at, render, white_scene};
use glam::Vec3;
use mediancut_core::bvh::Bvh;
use mediancut_core::envmap::EnvTransform;
use mediancut_core::scene::shapes;
use mediancut_gpu::Mode;

#[test]
fn sphere_under_a_sunny_sky_matches_a_cpu_sum() {
    let ctx = context();
    let scene = white_scene(shapes::sphere(Vec3::ZERO, 1.0, 64, 32, 0), 0.8);
    let bvh = Bvh::build(&scene.triangles);
    let map = mediancut_core::sky::default_sky(256);
    let set = lights(&map, 1024);
    let camera = look_at(Vec3::new(0.0, 0.0, 3.5), Vec3::ZERO, 40.0);
    let (w, h) = (48u32, 48u32);
    let out = render(
        &ctx,
        &Job {
            scene: &scene,
            map: &map,
            lights: Some(&set),
            mode: Mode::MedianCut,
            camera,
            size: (w, h),
            spp: 16,
            transform: EnvTransform::default(),
        },
    );
    let eye = Vec3::from(camera.eye);
    let mut worst = (0.0f32, 0, 0, 0.0, 0.0);
    let mut compared = 0;
    let mut errors: Vec<f32> = Vec::new();
    // The CPU value of a pixel: the box-filtered mean over a 4x4 grid of
    // positions in it, which is what the GPU's jittered samples estimate.
    let cpu_value = |x: u32, y: u32| -> Option<f32> {
        let mut sum = 0.0f64;
        for sy in 0..4 {
            for sx in 0..4 {
                let raster = (
                    x as f32 + (sx as f32 + 0.5) / 4.0,
                    y as f32 + (sy as f32 + 0.5) / 4.0,
                );
                let d = camera.ray_direction((w, h), raster);
                let hit = bvh.intersect(eye, d, 0.0, f32::INFINITY)?;
                let p = eye + d * hit.t;
                // The shading normal, interpolated as the GPU does.
                let original = &scene.triangles[bvh.order[hit.bvh_triangle as usize] as usize];
                let ns = original.normals.unwrap();
                let n =
                    (ns[0] * (1.0 - hit.b1 - hit.b2) + ns[1] * hit.b1 + ns[2] * hit.b2).normalize();
                let tri = bvh.triangles[hit.bvh_triangle as usize];
                let mut ng = (tri[1] - tri[0]).cross(tri[2] - tri[0]).normalize();
                if ng.dot(d) > 0.0 {
                    ng = -ng;
                }
                let origin = p + ng * (1e-5 * 3.46 + 4e-7);
                let mut e = 0.0f64;
                for l in &set.lights {
                    let ld = Vec3::new(
                        l.direction[0] as f32,
                        l.direction[1] as f32,
                        l.direction[2] as f32,
                    );
                    let c = n.dot(ld);
                    if c > 0.0 && !bvh.occluded(origin, ld, 0.0, f32::INFINITY) {
                        e += l.irradiance[1] * c as f64;
                    }
                }
                sum += 0.8 / std::f64::consts::PI * e;
            }
        }
        Some((sum / 16.0) as f32)
    };
    for y in (0..h).step_by(3) {
        for x in (0..w).step_by(3) {
            // Only pixels entirely on the sphere.
            let Some(expected) = cpu_value(x, y) else {
                continue;
            };
            let got = out.image.pixel(x, y)[1];
            // Relative to the value, or to the image's scale where it is dark.
            let rel = (got - expected).abs() / expected.max(0.05);
            compared += 1;
            errors.push(rel);
            if rel > worst.0 {
                worst = (rel, x, y, got, expected);
            }
        }
    }
    assert!(compared > 60, "compared {compared}");
    // 16 jittered samples against a 4x4 grid: noise where the sun's
    // terminator crosses a pixel, agreement everywhere else.
    errors.sort_by(f32::total_cmp);
    let median = errors[errors.len() / 2];
    assert!(median < 0.01, "median relative error {median}");
    assert!(
        worst.0 < 0.08,
        "worst pixel (error, x, y, gpu, cpu) {worst:?}"
    );
}
