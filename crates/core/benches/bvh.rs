//! CPU ray tracing on the built-in scene: the BVH build, and camera and
//! shadow rays per second on one core, the baseline the GPU renderer is
//! compared with (`cargo bench -p mediancut-core --bench bvh`).

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use glam::Vec3;
use mediancut_core::bvh::Bvh;
use mediancut_core::scene::default_scene;

fn bench(c: &mut Criterion) {
    let scene = default_scene();
    let camera = scene.cameras[0];
    let mut group = c.benchmark_group("built-in scene");
    group.bench_function("BVH build", |b| {
        b.iter(|| black_box(Bvh::build(black_box(&scene.triangles))))
    });
    let bvh = Bvh::build(&scene.triangles);
    // Camera rays of a 160x120 image, and shadow rays from their hits toward the sun.
    let eye = Vec3::from(camera.eye);
    let (w, h) = (160u32, 120u32);
    let rays: Vec<Vec3> = (0..w * h)
        .map(|i| camera.ray_direction((w, h), ((i % w) as f32 + 0.5, (i / w) as f32 + 0.5)))
        .collect();
    let sun = mediancut_core::sky::sun_direction();
    let origins: Vec<Vec3> = rays
        .iter()
        .filter_map(|d| {
            bvh.intersect(eye, *d, 0.0, f32::INFINITY)
                .map(|hit| eye + *d * hit.t * 0.9999)
        })
        .collect();
    group.throughput(Throughput::Elements(rays.len() as u64));
    group.bench_function("camera rays (closest hit)", |b| {
        b.iter(|| {
            let mut hits = 0u32;
            for d in &rays {
                hits += bvh.intersect(eye, *d, 0.0, f32::INFINITY).is_some() as u32;
            }
            black_box(hits)
        })
    });
    group.throughput(Throughput::Elements(origins.len() as u64));
    group.bench_function("shadow rays (any hit)", |b| {
        b.iter(|| {
            let mut blocked = 0u32;
            for o in &origins {
                blocked += bvh.occluded(*o, sun, 0.0, f32::INFINITY) as u32;
            }
            black_box(blocked)
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
