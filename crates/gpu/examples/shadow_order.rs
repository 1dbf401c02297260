//! How much the order of shadow rays costs the tracer: the shadow rays of
//! environment mode (one map sample a camera sample, as `--no-mis`), made
//! on the CPU for the built-in scene, then traced as any-hit rays by the
//! GPU's one-ray-a-lane kernel (`trace::trace_rays`) in several orders:
//! the renderer's (neighbouring pixels of one sample side by side, the
//! lanes a SIMD group runs together), grouped by direction (the map's
//! sample binned on its (u, v), pixels in order within a bin, as a
//! wavefront split's sort would group them), and shuffled. Every order
//! traces the same rays, and each must find the same number blocked.
//!
//! Usage: cargo run --release -p mediancut-gpu --example shadow_order --
//! [MAP.exr|.hdr] [WIDTH HEIGHT SPP] (the built-in sky, 320 240 16 without).

use std::path::PathBuf;
use std::time::Instant;

use glam::{Vec2, Vec3};
use mediancut_core::EnvMap;
use mediancut_core::bvh::{self, Bvh};
use mediancut_core::envmap::{EnvSampler, uv_to_direction};
use mediancut_core::scene::camera::CameraRequest;
use mediancut_core::scene::default_scene;
use mediancut_core::sky::default_sky;
use mediancut_gpu::abi::GpuRay;
use mediancut_gpu::trace::trace_rays;
use mediancut_gpu::{GpuContext, Tracer};

/// A small PCG (O'Neill's XSH-RR): the example's own random numbers.
struct Pcg(u64);

impl Pcg {
    fn next_f32(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let x = (((self.0 >> 18) ^ self.0) >> 27) as u32;
        let r = x.rotate_right((self.0 >> 59) as u32);
        (r >> 8) as f32 / (1u32 << 24) as f32
    }
}

/// A shadow ray with the map coordinates it was drawn at.
struct Shadow {
    ray: GpuRay,
    uv: Vec2,
}

fn shadow_rays(bvh: &Bvh, map: &EnvMap, size: (u32, u32), spp: u32) -> Vec<Shadow> {
    let scene = default_scene();
    let camera = scene
        .camera(&CameraRequest::default(), size.0 as f32 / size.1 as f32)
        .expect("the built-in scene frames itself");
    let sampler = EnvSampler::new(map);
    let eye = Vec3::from(camera.eye);
    // As the renderer (pack::scene and surface.wgsl): along the geometric
    // normal, by a part of the scene's diagonal and of the point's magnitude.
    let epsilon = 1e-5 * bvh::diagonal(bvh) as f32;
    let mut rng = Pcg(0x853c49e6748fea9b);
    let mut rays = Vec::new();
    for _ in 0..spp {
        for y in 0..size.1 {
            for x in 0..size.0 {
                let sub = (x as f32 + rng.next_f32(), y as f32 + rng.next_f32());
                let d = camera.ray_direction(size, sub);
                let Some(hit) = bvh.intersect(eye, d, 0.0, f32::INFINITY) else {
                    continue;
                };
                let [a, b, c] = bvh.triangles[hit.bvh_triangle as usize];
                let mut n = (b - a).cross(c - a).normalize_or_zero();
                if n.dot(d) > 0.0 {
                    n = -n;
                }
                let p = eye + hit.t * d;
                let (uv, pdf) = sampler.sample(Vec2::new(rng.next_f32(), rng.next_f32()));
                let w = uv_to_direction(uv);
                if pdf <= 0.0 || n.dot(w) <= 0.0 {
                    continue;
                }
                let offset = epsilon + 4e-7 * p.abs().max_element();
                rays.push(Shadow {
                    ray: GpuRay {
                        origin: (p + n * offset).to_array(),
                        t_min: 0.0,
                        direction: w.to_array(),
                        t_max: f32::INFINITY,
                    },
                    uv,
                });
            }
        }
    }
    rays
}

/// One trace of `rays`: milliseconds and rays blocked.
fn time(ctx: &GpuContext, bvh: &Bvh, rays: &[GpuRay]) -> (f64, usize) {
    let start = Instant::now();
    let hits = trace_rays(&ctx.device, &ctx.queue, bvh, rays, true, Tracer::Bvh)
        .unwrap_or_else(|e| panic!("{e}"));
    let ms = start.elapsed().as_secs_f64() * 1e3;
    (ms, hits.iter().filter(|h| h.triangle != u32::MAX).count())
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (map, rest) = match args.first() {
        Some(a) if a.parse::<u32>().is_err() => (EnvMap::load(PathBuf::from(a))?, &args[1..]),
        _ => (default_sky(1024), &args[..]),
    };
    let numbers: Vec<u32> = rest.iter().map(|a| a.parse()).collect::<Result<_, _>>()?;
    let (size, spp) = match numbers.as_slice() {
        [] => ((320, 240), 16),
        [w, h, s] => ((*w, *h), *s),
        _ => return Err("usage: shadow_order [MAP] [WIDTH HEIGHT SPP]".into()),
    };
    let ctx = GpuContext::new_preferring_cpu()?;
    let scene = default_scene();
    let bvh = Bvh::build(&scene.triangles);
    let shadows = shadow_rays(&bvh, &map, size, spp);
    let n = shadows.len();
    println!(
        "{n} shadow rays ({}x{}, {spp} spp), on {}",
        size.0,
        size.1,
        ctx.adapter_name()
    );

    // Set-up and read-back alone: rays that end before the root's box.
    let empty: Vec<GpuRay> = shadows
        .iter()
        .map(|s| GpuRay {
            t_max: 0.0,
            ..s.ray
        })
        .collect();
    let mut orders: Vec<(String, Vec<usize>)> = vec![
        ("set-up and read-back (t_max 0)".into(), Vec::new()),
        (
            "the renderer's (pixels of a sample)".into(),
            (0..n).collect(),
        ),
    ];
    for (bu, bv) in [(4u32, 2u32), (16, 8), (64, 32), (256, 128)] {
        let bin = |uv: Vec2| {
            let u = ((uv.x * bu as f32) as u32).min(bu - 1);
            let v = ((uv.y * bv as f32) as u32).min(bv - 1);
            v * bu + u
        };
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by_key(|&i| bin(shadows[i].uv));
        orders.push((format!("by direction, {bu}x{bv} bins"), order));
    }
    let mut shuffled: Vec<usize> = (0..n).collect();
    let mut rng = Pcg(7);
    for i in (1..n).rev() {
        let j = ((rng.next_f32() * (i + 1) as f32) as usize).min(i);
        shuffled.swap(i, j);
    }
    orders.push(("shuffled".into(), shuffled));
    let batches: Vec<Vec<GpuRay>> = orders
        .iter()
        .map(|(_, order)| match order.is_empty() {
            true => empty.clone(),
            false => order.iter().map(|&i| shadows[i].ray).collect(),
        })
        .collect();

    // Rounds of every order in turn, so that the machine's drift falls on
    // all of them alike; the first round compiles and warms up, untimed.
    const ROUNDS: usize = 5;
    let mut times = vec![Vec::new(); orders.len()];
    let mut blocked = vec![0; orders.len()];
    for round in 0..=ROUNDS {
        for (k, rays) in batches.iter().enumerate() {
            let (ms, b) = time(&ctx, &bvh, rays);
            if round > 0 {
                times[k].push(ms);
            }
            blocked[k] = b;
        }
    }
    let overhead = median(times[0].clone());
    println!(
        "{:<40} {overhead:>8.1} ms (median of {ROUNDS})",
        orders[0].0
    );
    for k in 1..orders.len() {
        let name = &orders[k].0;
        if blocked[k] != blocked[1] {
            return Err(format!(
                "{name}: {} rays blocked, the first order {}",
                blocked[k], blocked[1]
            )
            .into());
        }
        let ms = median(times[k].clone());
        // Each round's own set-up subtracted, then the median.
        let traced = median(times[k].iter().zip(&times[0]).map(|(t, o)| t - o).collect());
        println!(
            "{name:<40} {ms:>8.1} ms, tracing {traced:>7.1} ms, {:>5.1} Mrays/s ({} blocked)",
            n as f64 / traced / 1e3,
            blocked[k]
        );
    }
    Ok(())
}
