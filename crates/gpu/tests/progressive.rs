//! Progressive rendering (what the app uses): stepping sample by sample
//! gives the frame a blocking render gives, and the display kernel writes
//! what the CPU tone mapping writes.

use crate::common;

use mediancut_core::bvh::Bvh;
use mediancut_core::envmap::EnvSampler;
use mediancut_core::scene::default_scene;
use mediancut_core::sky::default_sky;
use mediancut_gpu::{Mode, RenderSettings, Renderer, Tracer};

fn read_texture(
    ctx: &mediancut_gpu::GpuContext,
    texture: &wgpu::Texture,
    w: u32,
    h: u32,
) -> Vec<u8> {
    let row = (w * 4).div_ceil(256) * 256;
    let buffer = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size: (row * h) as u64,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    encoder.copy_texture_to_buffer(
        texture.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(row),
                rows_per_image: Some(h),
            },
        },
        wgpu::Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: 1,
        },
    );
    ctx.queue.submit([encoder.finish()]);
    buffer.map_async(wgpu::MapMode::Read, .., |r| r.unwrap());
    ctx.device
        .poll(wgpu::PollType::wait_indefinitely())
        .unwrap();
    let view = buffer.get_mapped_range(..).unwrap();
    let mut out = Vec::new();
    for y in 0..h {
        out.extend_from_slice(&view[(y * row) as usize..(y * row + w * 4) as usize]);
    }
    out
}

#[test]
fn stepping_equals_rendering_and_display_equals_tone_mapping() {
    let ctx = common::context();
    let scene = default_scene();
    let map = default_sky(256);
    let lights = common::lights(&map, 200);
    let (w, h) = (40u32, 30u32);
    for mode in [Mode::MedianCut, Mode::Environment] {
        let settings = RenderSettings {
            seed: 3,
            ..RenderSettings::new(mode, scene.cameras[0], w, h)
        };
        let mut r = Renderer::new(&ctx.device, &ctx.queue, &ctx.lost, Tracer::Bvh).unwrap();
        r.upload_scene(&scene, &Bvh::build(&scene.triangles))
            .unwrap();
        r.upload_environment(&map, &EnvSampler::new(&map)).unwrap();
        r.upload_lights(&lights).unwrap();
        r.begin(settings).unwrap();
        r.render(3, &mut |_, _| {}).unwrap();
        let blocking = r.read().unwrap().image;

        // Small steps: several bands per sample.
        r.begin(RenderSettings {
            dispatch_rays: 2000,
            ..settings
        })
        .unwrap();
        let mut steps = 0;
        while r.samples_done() < 3 {
            r.step(1000).unwrap();
            steps += 1;
        }
        assert!(
            steps >= 6,
            "{mode:?}: {steps} steps for 3 samples: the bands are not small"
        );
        r.finish().unwrap();
        let stepped = r.read().unwrap().image;
        for (a, b) in blocking.pixels().iter().zip(stepped.pixels()) {
            for c in 0..4 {
                assert!(
                    (a[c] - b[c]).abs() <= 1e-5 * a[c].abs().max(1.0),
                    "{mode:?}: {a:?} vs {b:?}"
                );
            }
        }

        // Display writes the tone-mapped frame into a texture.
        let texture = ctx.device.create_texture(&wgpu::TextureDescriptor {
            label: None,
            size: wgpu::Extent3d {
                width: w,
                height: h,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Rgba8Unorm,
            usage: wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        r.display(&texture.create_view(&Default::default()), -1.0)
            .unwrap();
        let shown = read_texture(&ctx, &texture, w, h);
        let expected = stepped.to_srgb8(-1.0);
        for (i, (a, b)) in shown.iter().zip(&expected).enumerate() {
            assert!(
                a.abs_diff(*b) <= 1,
                "{mode:?}: byte {i}: display {a} vs CPU {b}"
            );
        }
        // A frame's difference from itself is black everywhere.
        r.display_difference(&r, &texture.create_view(&Default::default()))
            .unwrap();
        let same = read_texture(&ctx, &texture, w, h);
        assert!(
            same.chunks_exact(4)
                .all(|p| p[0] == 0 && p[1] == 0 && p[2] == 0),
            "{mode:?}"
        );
    }
    assert!(ctx.errors.take().is_empty());
}
