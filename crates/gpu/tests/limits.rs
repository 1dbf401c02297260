//! Scenes larger than one storage buffer binding allows, devices with too
//! few bindings or too narrow textures, and BVHs that are not trees fail
//! with an error that names the problem, not with a GPU validation panic.

use glam::Vec3;
use mediancut_core::bvh::Bvh;
use mediancut_core::scene::{IDENTITY_UV, Material, Scene, Texture, Wrap, shapes};
use mediancut_gpu::device::LostWatch;
use mediancut_gpu::{RenderError, Renderer, Tracer};

/// A device on the CPU adapter with the renderer's limits, changed by `change`.
fn device_with(label: &str, change: impl FnOnce(&mut wgpu::Limits)) -> (wgpu::Device, wgpu::Queue) {
    let context = mediancut_gpu::GpuContext::new_preferring_cpu().unwrap();
    let mut limits = mediancut_gpu::device::required_limits(&context.adapter);
    change(&mut limits);
    pollster::block_on(context.adapter.request_device(&wgpu::DeviceDescriptor {
        label: Some(label),
        required_limits: limits,
        ..Default::default()
    }))
    .unwrap()
}

/// The error of a renderer on `device`, which must refuse it.
fn refusal(device: &wgpu::Device, queue: &wgpu::Queue) -> RenderError {
    match Renderer::new(device, queue, &LostWatch::install(device), Tracer::Bvh) {
        Ok(_) => panic!("a renderer on a device it should refuse"),
        Err(e) => e,
    }
}

#[test]
fn a_scene_above_the_binding_limit_is_a_clear_error() {
    // A device that allows only 64 KiB per storage binding.
    let (device, queue) = device_with("small limits", |l| {
        l.max_storage_buffer_binding_size = 1 << 16
    });
    // The geometry lives in textures; the glTF textures' texels (a 256 KiB
    // image) in a storage buffer.
    let scene = Scene {
        name: "big".into(),
        triangles: shapes::sphere(Vec3::ZERO, 1.0, 16, 8, 0),
        materials: vec![Material {
            texture: Some(0),
            ..Material::default()
        }],
        textures: vec![Texture {
            width: 256,
            height: 256,
            texels: vec![0xff80_8080; 256 * 256],
            wrap_s: Wrap::Repeat,
            wrap_t: Wrap::Repeat,
            srgb: true,
            transform: IDENTITY_UV,
        }],
        ..Default::default()
    };
    let mut r = Renderer::new(&device, &queue, &LostWatch::install(&device), Tracer::Bvh).unwrap();
    let err = r
        .upload_scene(&scene, &Bvh::build(&scene.triangles))
        .unwrap_err();
    assert!(matches!(err, RenderError::BufferTooLarge { .. }), "{err}");
    let message = err.to_string();
    assert!(
        message.contains("65536") && message.contains("max_storage_buffer_binding_size"),
        "{message}"
    );
}

#[test]
fn a_device_with_too_narrow_textures_is_a_clear_error() {
    // WebGPU's downlevel limit: 2048 texels a side, less than the widest
    // record texture (the shading records' rows).
    let (device, queue) = device_with("narrow textures", |l| l.max_texture_dimension_2d = 2048);
    let err = refusal(&device, &queue);
    assert!(
        matches!(
            err,
            RenderError::TextureSideTooSmall {
                available: 2048,
                needed: mediancut_gpu::abi::WIDEST_ROW_TEXELS
            }
        ),
        "{err}"
    );
    assert!(err.to_string().contains("2048 texels a side"), "{err}");
}

#[test]
fn a_device_with_too_few_storage_textures_is_a_clear_error() {
    // WebGPU's default: 4 storage textures per stage; the kernels bind 6.
    let (device, queue) = device_with("few storage textures", |l| {
        l.max_storage_textures_per_shader_stage = 4
    });
    let err = refusal(&device, &queue);
    assert!(
        matches!(
            err,
            RenderError::TooFewBindings {
                what: "storage textures",
                available: 4,
                needed: 6
            }
        ),
        "{err}"
    );
}

#[test]
fn a_bvh_that_is_not_a_tree_is_refused_before_upload() {
    // The kernels' traversal ends because the BVH is a tree; a cycle must
    // not reach them.
    let context = mediancut_gpu::GpuContext::new_preferring_cpu().unwrap();
    let scene = mediancut_core::scene::default_scene();
    let mut bvh = Bvh::build(&scene.triangles);
    let inner = (1..bvh.nodes.len())
        .find(|&i| bvh.nodes[i].count == 0)
        .unwrap();
    bvh.nodes[inner].first = 0;
    let mut r = Renderer::new(&context.device, &context.queue, &context.lost, Tracer::Bvh).unwrap();
    let err = r.upload_scene(&scene, &bvh).unwrap_err();
    assert!(matches!(err, RenderError::InvalidBvh(_)), "{err}");
    assert!(err.to_string().contains("reached twice"), "{err}");
}

#[test]
fn kernels_compile_ahead_on_a_device_of_their_own() {
    // What the viewer does on a thread: every lighting, engine mode's
    // before any rig is uploaded, run once on empty work without a
    // validation error, on a second device from the same adapter.
    let context = mediancut_gpu::GpuContext::new_preferring_cpu().unwrap();
    let mut compiled = Vec::new();
    Renderer::precompile(
        &context.adapter,
        Tracer::Bvh,
        &mediancut_gpu::Mode::ALL,
        |m| compiled.push(m),
    )
    .unwrap();
    assert_eq!(compiled, mediancut_gpu::Mode::ALL);
    // The first device's renderer then prepares its own, twice over (the
    // second a no-op), without an error.
    let mut r = Renderer::new(&context.device, &context.queue, &context.lost, Tracer::Bvh).unwrap();
    for mode in [
        mediancut_gpu::Mode::MedianCut,
        mediancut_gpu::Mode::Environment,
    ] {
        r.prepare(mode).unwrap();
        r.prepare(mode).unwrap();
    }
}
