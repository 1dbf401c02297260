//! GPU and CPU traversal agree ray by ray: hit or miss, triangle, distance.

use crate::common;

use glam::{Vec2, Vec3};
use mediancut_core::bvh::Bvh;
use mediancut_core::scene::{Triangle, default_scene, shapes};
use mediancut_gpu::Tracer;
use mediancut_gpu::abi::GpuRay;
use mediancut_gpu::trace::trace_rays;

/// A tiny deterministic generator.
struct Rng(u64);
impl Rng {
    fn f32(&mut self) -> f32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }
    fn unit(&mut self) -> Vec3 {
        let z = 1.0 - 2.0 * self.f32();
        let r = (1.0 - z * z).max(0.0).sqrt();
        let phi = std::f32::consts::TAU * self.f32();
        Vec3::new(r * phi.cos(), z, r * phi.sin())
    }
}

fn tri(p: [Vec3; 3]) -> Triangle {
    Triangle {
        positions: p,
        normals: None,
        uvs: [Vec2::ZERO; 3],
        material: 0,
        tangents: None,
        colors: None,
    }
}

/// Random rays through the scene's bounds, traced on the CPU and by each
/// GPU tracer.
fn compare(name: &str, triangles: &[Triangle], count: usize) {
    let ctx = common::context();
    for tracer in common::tracers(&ctx) {
        compare_with(
            &ctx,
            &format!("{name} ({tracer})"),
            triangles,
            count,
            tracer,
        );
    }
}

fn compare_with(
    ctx: &mediancut_gpu::GpuContext,
    name: &str,
    triangles: &[Triangle],
    count: usize,
    tracer: Tracer,
) {
    let bvh = Bvh::build(triangles);
    bvh.validate().unwrap();
    let (mut min, mut max) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    for t in triangles {
        for p in t.positions {
            min = min.min(p);
            max = max.max(p);
        }
    }
    if triangles.is_empty() {
        (min, max) = (-Vec3::ONE, Vec3::ONE);
    }
    let centre = 0.5 * (min + max);
    let radius = (0.5 * (max - min).length()).max(f32::MIN_POSITIVE);
    // Distances carry rounding of the order of the coordinates' magnitude,
    // whatever their own size (ray queries compute them their own way).
    let scale = radius + centre.length();
    let mut rng = Rng(0x1234_5678_9abc_def0 ^ count as u64);
    let rays: Vec<GpuRay> = (0..count)
        .map(|i| {
            // Half from outside toward the middle, half from inside in any direction.
            let (o, d) = if i % 2 == 0 {
                let o = centre + rng.unit() * radius * 1.5;
                (o, (centre + rng.unit() * radius * 0.6 - o).normalize())
            } else {
                (centre + rng.unit() * radius * 0.5 * rng.f32(), rng.unit())
            };
            GpuRay {
                origin: o.to_array(),
                t_min: 0.0,
                direction: d.to_array(),
                t_max: 3.0e38,
            }
        })
        .collect();
    let closest = trace_rays(&ctx.device, &ctx.queue, &bvh, &rays, false, tracer).unwrap();
    let any = trace_rays(&ctx.device, &ctx.queue, &bvh, &rays, true, tracer).unwrap();
    let (mut hits, mut mismatches) = (0usize, Vec::new());
    for (i, r) in rays.iter().enumerate() {
        let (o, d) = (Vec3::from(r.origin), Vec3::from(r.direction));
        let cpu = bvh.intersect(o, d, r.t_min, f32::INFINITY);
        let gpu = closest[i];
        let agree = match cpu {
            Some(h) => {
                hits += 1;
                // The same triangle at the same distance; a different triangle
                // only where two lie at the same distance (shared edges,
                // coplanar overlaps), where rounding may pick either.
                // On the same triangle, the same point: barycentrics of
                // vertices 1 and 2 within rounding (ray queries report
                // them from the driver's own intersection test).
                let same_point = gpu.triangle != h.bvh_triangle
                    || ((gpu.b1 - h.b1).abs() <= 1e-4 && (gpu.b2 - h.b2).abs() <= 1e-4);
                gpu.triangle != u32::MAX
                    && same_point
                    && (gpu.t - h.t).abs() <= 1e-5 * h.t.abs() + 1e-6 * scale
                    && (gpu.triangle == h.bvh_triangle || (gpu.t - h.t).abs() <= 1e-5 * h.t.abs())
            }
            None => gpu.triangle == u32::MAX,
        };
        if !agree {
            mismatches.push(format!("ray {i}: cpu {cpu:?} gpu {gpu:?}"));
        }
        let blocked = bvh.occluded(o, d, r.t_min, f32::INFINITY);
        if blocked != (any[i].triangle != u32::MAX) {
            mismatches.push(format!("ray {i}: any-hit cpu {blocked} gpu {:?}", any[i]));
        }
    }
    // Rays that graze an edge may fall on either side with another rounding
    // (the GPU may fuse multiply-adds); allow a handful in ten thousand.
    assert!(
        mismatches.len() * 2000 <= count.max(2000),
        "{name}: {} of {count} rays disagree:\n{}",
        mismatches.len(),
        mismatches
            .iter()
            .take(10)
            .cloned()
            .collect::<Vec<_>>()
            .join("\n")
    );
    if !triangles.is_empty() {
        assert!(
            hits > count / 20,
            "{name}: only {hits} of {count} rays hit: the test aims badly"
        );
    }
}

#[test]
fn default_scene_gpu_matches_cpu() {
    compare("default scene", &default_scene().triangles, 20_000);
}

#[test]
fn degenerate_scenes_gpu_match_cpu() {
    compare("empty", &[], 1000);
    let one = [tri([
        Vec3::new(-1.0, -1.0, 0.0),
        Vec3::new(1.0, -1.0, 0.0),
        Vec3::new(0.0, 1.0, 0.0),
    ])];
    compare("one triangle", &one, 4000);
    compare("duplicates", &vec![one[0]; 300], 4000);
    let mut rng = Rng(99);
    let coplanar: Vec<Triangle> = (0..400)
        .map(|_| {
            let c = Vec3::new(rng.f32() * 4.0, rng.f32() * 4.0, 0.0);
            tri([c, c + Vec3::X, c + Vec3::Y])
        })
        .collect();
    compare("coplanar", &coplanar, 4000);
    compare(
        "tiny",
        &shapes::sphere(Vec3::splat(1e-9), 1e-10, 32, 16, 0),
        4000,
    );
    compare(
        "huge",
        &shapes::sphere(Vec3::splat(3e8), 1e8, 32, 16, 0),
        4000,
    );
}

#[test]
#[ignore = "needs MEDIANCUT_ASSETS"]
fn real_model_gpu_matches_cpu() {
    let dir = std::env::var("MEDIANCUT_ASSETS")
        .expect("MEDIANCUT_ASSETS is not set: point it at ../shared/assets");
    let path = std::path::Path::new(&dir).join("models/CesiumMilkTruck/CesiumMilkTruck.glb");
    let scene = mediancut_core::scene::Scene::load_gltf(&path).unwrap_or_else(|e| panic!("{e}"));
    compare("CesiumMilkTruck", &scene.triangles, 20_000);
}
