//! Scenes larger than one storage buffer binding allows fail with an error
//! that names the limit, not with a GPU validation panic.

use glam::Vec3;
use mediancut_core::bvh::Bvh;
use mediancut_core::scene::{IDENTITY_UV, Material, Scene, Texture, Wrap, shapes};
use mediancut_gpu::{RenderError, Renderer, Tracer};

#[test]
fn a_scene_above_the_binding_limit_is_a_clear_error() {
    let context = mediancut_gpu::GpuContext::new_preferring_cpu().unwrap();
    // A device that allows only 64 KiB per storage binding.
    let limits = wgpu::Limits {
        max_storage_buffer_binding_size: 1 << 16,
        ..mediancut_gpu::context::required_limits(&context.adapter)
    };
    let (device, queue) =
        pollster::block_on(context.adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("small limits"),
            required_limits: limits,
            ..Default::default()
        }))
        .unwrap();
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
    let mut r = Renderer::new(&device, &queue, Tracer::Bvh).unwrap();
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
    let context = mediancut_gpu::GpuContext::new_preferring_cpu().unwrap();
    // WebGPU's downlevel limit: 2048 texels a side, half the BVH texture's width.
    let limits = wgpu::Limits {
        max_texture_dimension_2d: 2048,
        ..mediancut_gpu::context::required_limits(&context.adapter)
    };
    let (device, queue) =
        pollster::block_on(context.adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("narrow textures"),
            required_limits: limits,
            ..Default::default()
        }))
        .unwrap();
    let err = match Renderer::new(&device, &queue, Tracer::Bvh) {
        Ok(_) => panic!("a renderer on a device with 2048-texel textures"),
        Err(e) => e,
    };
    assert!(
        matches!(
            err,
            RenderError::TextureSideTooSmall {
                available: 2048,
                needed: 4096
            }
        ),
        "{err}"
    );
    assert!(err.to_string().contains("2048 texels a side"), "{err}");
}

#[test]
fn a_device_with_too_few_storage_textures_is_a_clear_error() {
    let context = mediancut_gpu::GpuContext::new_preferring_cpu().unwrap();
    // WebGPU's default: 4 storage textures per stage; the kernels bind 5.
    let limits = wgpu::Limits {
        max_storage_textures_per_shader_stage: 4,
        ..mediancut_gpu::context::required_limits(&context.adapter)
    };
    let (device, queue) =
        pollster::block_on(context.adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("few storage textures"),
            required_limits: limits,
            ..Default::default()
        }))
        .unwrap();
    let err = match Renderer::new(&device, &queue, Tracer::Bvh) {
        Ok(_) => panic!("a renderer on a device with 4 storage textures"),
        Err(e) => e,
    };
    assert!(
        matches!(
            err,
            RenderError::TooFewBindings {
                what: "storage textures",
                available: 4,
                needed: 5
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
    let mut r = Renderer::new(&context.device, &context.queue, Tracer::Bvh).unwrap();
    let err = r.upload_scene(&scene, &bvh).unwrap_err();
    assert!(matches!(err, RenderError::InvalidBvh(_)), "{err}");
    assert!(err.to_string().contains("reached twice"), "{err}");
}
