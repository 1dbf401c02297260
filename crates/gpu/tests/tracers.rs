//! The two tracers give the same images: the BVH in WGSL and the driver's
//! ray queries, same scene, map, lights and seed, in every lighting. Their
//! hits agree with the CPU's ray by ray (traversal.rs); here the whole
//! renderer is checked, shading data and all, pixel by pixel.

use crate::common;

use common::{context, lights};
use glam::Vec3;
use mediancut_core::bvh::Bvh;
use mediancut_core::envmap::EnvSampler;
use mediancut_core::image::Image;
use mediancut_core::scene::{CameraRequest, default_scene};
use mediancut_core::sky::default_sky;
use mediancut_gpu::device::LostWatch;
use mediancut_gpu::frame::plan::interleave_for;
use mediancut_gpu::{GpuContext, Mode, RenderSettings, Renderer, Tracer, TracerChoice};

fn render(ctx: &GpuContext, tracer: Tracer, mode: Mode, mis: bool) -> Image {
    let scene = default_scene();
    let map = default_sky(128);
    let sampler = EnvSampler::new(&map);
    let mut r = Renderer::new(&ctx.device, &ctx.queue, &ctx.lost, tracer).unwrap();
    assert_eq!(r.tracer(), tracer);
    r.upload_scene(&scene, &Bvh::build(&scene.triangles))
        .unwrap();
    r.upload_environment(&map, &sampler).unwrap();
    r.upload_strata(&lights(&map, 32), &map, &sampler).unwrap();
    let spp = 4;
    r.begin(RenderSettings {
        seed: 3,
        light_interleave: interleave_for(spp, r.light_count()),
        mis,
        ..RenderSettings::new(
            mode,
            scene
                .camera(&CameraRequest::default(), 96.0 / 72.0)
                .unwrap(),
            96,
            72,
        )
    })
    .unwrap();
    r.render(spp, &mut |_, _| {}).unwrap();
    let out = r.read().unwrap();
    let errors = ctx.errors.take();
    assert!(errors.is_empty(), "wgpu errors: {errors:?}");
    out.image
}

#[test]
fn bvh_and_ray_queries_render_the_same_images() {
    let ctx = context();
    if !common::tracers(&ctx).contains(&Tracer::RayQuery) {
        return;
    }
    for (mode, mis) in [
        (Mode::MedianCut, false),
        (Mode::Environment, false),
        (Mode::Environment, true),
        (Mode::Stratified, false),
    ] {
        let bvh = render(&ctx, Tracer::Bvh, mode, mis);
        let rq = render(&ctx, Tracer::RayQuery, mode, mis);
        // The same random numbers give the same rays; a sample may differ
        // only where a ray grazes an edge and rounding puts it on the other
        // side, so all but a few pixels agree to rounding.
        let (mut differing, mut sum_bvh, mut sum_rq) = (0usize, 0.0f64, 0.0f64);
        let mut worst = (0.0f32, 0usize);
        for (i, (a, b)) in bvh.pixels().iter().zip(rq.pixels()).enumerate() {
            let d = Vec3::from_slice(&a[..3]) - Vec3::from_slice(&b[..3]);
            let scale = 1e-3 * (1.0 + a[0].max(a[1]).max(a[2]));
            if d.abs().max_element() > scale || (a[3] - b[3]).abs() > 1e-6 {
                differing += 1;
                if d.abs().max_element() > worst.0 {
                    worst = (d.abs().max_element(), i);
                }
            }
            sum_bvh += (a[0] + a[1] + a[2]) as f64;
            sum_rq += (b[0] + b[1] + b[2]) as f64;
        }
        let pixels = bvh.pixels().len();
        assert!(
            differing * 100 <= pixels,
            "{} (mis {mis}): {differing} of {pixels} pixels differ between the tracers (worst {} at pixel {})",
            mode.name(),
            worst.0,
            worst.1
        );
        let relative = (sum_rq - sum_bvh).abs() / sum_bvh;
        assert!(
            relative < 1e-3,
            "{} (mis {mis}): image means differ by {relative:e}",
            mode.name()
        );
        assert!(
            sum_bvh > 0.0,
            "{}: a black image proves nothing",
            mode.name()
        );
    }
}

#[test]
fn ray_queries_on_a_device_without_them_are_a_clear_error() {
    let ctx = context();
    // A device made without ray queries, whatever the adapter has.
    let (device, queue) = pollster::block_on(ctx.adapter.request_device(
        &mediancut_gpu::device::device_descriptor(&ctx.adapter, "no ray queries", false),
    ))
    .unwrap();
    let info = ctx.adapter.get_info();
    let err = TracerChoice::RayQuery.resolve(&device, &info).unwrap_err();
    let message = err.to_string();
    assert!(
        message.contains("ray queries")
            && message.contains("--tracer bvh")
            && message.contains(&info.name),
        "{message}"
    );
    assert!(
        Renderer::new(
            &device,
            &queue,
            &LostWatch::install(&device),
            Tracer::RayQuery
        )
        .is_err()
    );
    // Auto and bvh fall back to the BVH there.
    assert_eq!(
        TracerChoice::Auto.resolve(&device, &info).unwrap(),
        Tracer::Bvh
    );
    assert_eq!(
        TracerChoice::Bvh.resolve(&device, &info).unwrap(),
        Tracer::Bvh
    );
}
