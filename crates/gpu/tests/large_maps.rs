//! Maps of the size people download: an 8192x4096 map renders on any
//! adapter (its texels in a texture, its sampling tables on 2x2-texel
//! cells), in every lighting, and gives the image the same sky at
//! 4096x2048 gives through the full-resolution tables: the coarse tables
//! change the noise, not the answer.

use crate::common;

use common::{context, lights, look_at, mean_over_covered, white_scene};
use glam::Vec3;
use mediancut_core::EnvMap;
use mediancut_core::bvh::Bvh;
use mediancut_core::envmap::EnvSampler;
use mediancut_core::image::Image;
use mediancut_core::scene::{Scene, default_scene, shapes};
use mediancut_core::sky::default_sky;
use mediancut_gpu::frame::plan::interleave_for;
use mediancut_gpu::{GpuContext, Mode, RenderSettings, Renderer, Tracer};

/// One renderer with `map` uploaded once (with `regions` strata), rendering
/// each (mode, spp) asked for.
struct Bench<'a> {
    ctx: &'a GpuContext,
    renderer: Renderer,
}

impl<'a> Bench<'a> {
    fn new(ctx: &'a GpuContext, scene: &'a Scene, map: &EnvMap, regions: usize) -> Self {
        let sampler = EnvSampler::new(map);
        let mut renderer = Renderer::new(&ctx.device, &ctx.queue, &ctx.lost, Tracer::Bvh).unwrap();
        renderer
            .upload_scene(scene, &Bvh::build(&scene.triangles))
            .unwrap();
        renderer.upload_environment(map, &sampler).unwrap();
        renderer
            .upload_strata(&lights(map, regions), map, &sampler)
            .unwrap();
        Bench { ctx, renderer }
    }

    fn render(&mut self, mode: Mode, spp: u32, camera: mediancut_core::scene::Camera) -> Image {
        let r = &mut self.renderer;
        r.begin(RenderSettings {
            seed: 5,
            light_interleave: interleave_for(spp, r.light_count()),
            ..RenderSettings::new(mode, camera, 64, 48)
        })
        .unwrap();
        r.render(spp, &mut |_, _| {}).unwrap();
        let image = r.read().unwrap().image;
        let errors = self.ctx.errors.take();
        assert!(errors.is_empty(), "wgpu errors: {errors:?}");
        image
    }
}

fn mean_luminance(image: &Image) -> f64 {
    mediancut_core::color::luminance_f64(mean_over_covered(image).0)
}

#[test]
fn an_8k_uniform_map_passes_the_furnace_in_every_lighting() {
    let ctx = context();
    let map = EnvMap::uniform(8192, 4096, [1.0; 3]);
    assert_eq!(EnvSampler::new(&map).cell(), 2);
    let scene = white_scene(shapes::sphere(Vec3::ZERO, 1.0, 96, 48, 0), 1.0);
    let camera = look_at(Vec3::new(0.0, 0.0, 4.0), Vec3::ZERO, 30.0);
    let mut bench = Bench::new(&ctx, &scene, &map, 64);
    let memory = bench.renderer.env_memory();
    assert_eq!(memory.cell, 2);
    assert_eq!(memory.texture_bytes, 8192 * 4096 * 16);
    // The tables on 4096x2048 cells: about 12 bytes a cell (a weight and
    // an alias entry), within lavapipe's 128 MiB a binding.
    assert!(
        memory.table_bytes < 4096 * 2048 * 13,
        "{} bytes of tables",
        memory.table_bytes
    );
    for (mode, spp, tolerance) in [
        (Mode::Environment, 256, 0.01),
        (Mode::Stratified, 64, 0.005),
        (Mode::MedianCut, 4, 0.02),
    ] {
        let image = bench.render(mode, spp, camera);
        let (_, covered) = mean_over_covered(&image);
        assert!(covered > 500, "only {covered} pixels on the sphere");
        let mean = mean_luminance(&image);
        assert!(
            (mean - 1.0).abs() < tolerance,
            "{}: a white sphere in a uniform 8K sky renders {mean}, not 1",
            mode.name()
        );
    }
}

#[test]
fn an_8k_sky_renders_what_the_same_sky_at_4k_does() {
    let ctx = context();
    let scene = default_scene();
    let camera = scene.cameras[0];
    let big = default_sky(8192);
    assert_eq!((big.width(), big.height()), (8192, 4096));
    assert_eq!(EnvSampler::new(&big).cell(), 2);
    let small = default_sky(4096);
    assert_eq!(EnvSampler::new(&small).cell(), 1);

    // The reference: the 4K sky through full-resolution tables.
    let reference = Bench::new(&ctx, &scene, &small, 64).render(Mode::Environment, 1024, camera);
    let mut bench = Bench::new(&ctx, &scene, &big, 64);
    let reference_mean = mean_luminance(&reference);
    // (mode, spp, tolerance of the mean, of the 4x4 block error); measured
    // here: 0.0005 / 0.0023, 0.0011 / 0.0061, 0.0094 / 0.026.
    for (mode, spp, tolerance, block_tolerance) in [
        (Mode::Environment, 1024, 0.005, 0.01),
        (Mode::Stratified, 256, 0.005, 0.02),
        // Median cut's 64 point lights: its bias, not the map's size.
        (Mode::MedianCut, 4, 0.03, 0.08),
    ] {
        let image = bench.render(mode, spp, camera);
        let mean = mean_luminance(&image);
        let relative = (mean / reference_mean - 1.0).abs();
        assert!(
            relative < tolerance,
            "{} on the 8K sky: mean {mean} against {reference_mean} at 4K ({relative:.4})",
            mode.name()
        );
        // Pixel by pixel too, over 4x4 blocks that average the noise.
        let error = block_error(&image, &reference);
        assert!(
            error < block_tolerance,
            "{} on the 8K sky: {error:.4} from the 4K image",
            mode.name()
        );
    }
}

/// Relative RMS difference of two images' luminance over 4x4 blocks.
fn block_error(a: &Image, b: &Image) -> f64 {
    let (w, h) = (a.width(), a.height());
    let (mut num, mut den) = (0.0f64, 0.0f64);
    let lum = |p: [f32; 4]| mediancut_core::color::luminance([p[0], p[1], p[2]]) as f64;
    for by in 0..h / 4 {
        for bx in 0..w / 4 {
            let (mut sa, mut sb) = (0.0f64, 0.0f64);
            for y in 4 * by..4 * by + 4 {
                for x in 4 * bx..4 * bx + 4 {
                    sa += lum(a.pixel(x, y));
                    sb += lum(b.pixel(x, y));
                }
            }
            num += (sa - sb).powi(2);
            den += sb * sb;
        }
    }
    (num / den).sqrt()
}
