//! Ray queries on the GPU, one ray per invocation: the same traversal the
//! renderer uses, exposed so that tests can compare it with the CPU's.

use mediancut_core::bvh::Bvh;
use wgpu::util::DeviceExt;

use crate::layout::{
    GpuHit, GpuNode, GpuRay, GpuTraceParams, GpuTriangle, node_texels, pack_nodes, triangle_texels,
};
use crate::renderer::RenderError;
use crate::shaders::TRACE_KERNEL;
use crate::tracer::{SceneAccel, Tracer};

/// Trace `rays` against `bvh` with `tracer`: closest hits, or (with
/// `any_hit`) whether each ray is blocked (`triangle != u32::MAX`).
pub fn trace_rays(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    bvh: &Bvh,
    rays: &[GpuRay],
    any_hit: bool,
    tracer: Tracer,
) -> Result<Vec<GpuHit>, RenderError> {
    crate::tracer::check_device(device, tracer)?;
    // As Renderer::upload_scene: the traversal ends because the BVH is a tree.
    bvh.validate_tree()?;
    let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let nodes: Vec<GpuNode> = pack_nodes(&bvh.nodes);
    let mut triangles: Vec<GpuTriangle> = bvh
        .triangles
        .iter()
        .map(|p| GpuTriangle::new(p, 0))
        .collect();
    if triangles.is_empty() {
        triangles.push(bytemuck::Zeroable::zeroed());
    }
    let module = TRACE_KERNEL.module(device, tracer);
    let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some("trace"),
        layout: None,
        module: &module,
        entry_point: Some(TRACE_KERNEL.entry_point),
        compilation_options: Default::default(),
        cache: None,
    });
    let init = |label: &str, contents: &[u8], usage: wgpu::BufferUsages| {
        device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(label),
            contents,
            usage,
        })
    };
    let params = GpuTraceParams {
        ray_count: rays.len() as u32,
        any_hit: any_hit as u32,
        _pad: [0; 2],
    };
    let storage = wgpu::BufferUsages::STORAGE;
    let params_buffer = init(
        "trace params",
        bytemuck::bytes_of(&params),
        wgpu::BufferUsages::UNIFORM,
    );
    let texture = |label, rows| crate::renderer::texel_texture(device, queue, label, rows);
    let nodes_view = texture("nodes", node_texels(&nodes));
    let triangles_view = texture("triangles", triangle_texels(&triangles));
    let mut padded_rays = rays.to_vec();
    if padded_rays.is_empty() {
        padded_rays.push(bytemuck::Zeroable::zeroed());
    }
    let rays_buffer = init("rays", bytemuck::cast_slice(&padded_rays), storage);
    let hits_size = (padded_rays.len() * size_of::<GpuHit>()) as u64;
    let hits_buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("hits"),
        size: hits_size,
        usage: storage | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let accel = match tracer {
        Tracer::RayQuery => Some(SceneAccel::build(device, queue, &bvh.triangles, false)?),
        Tracer::Bvh => None,
    };
    // Each tracer's module declares only the bindings it uses: the nodes
    // and triangles (1, 2: textures) for the BVH, the acceleration
    // structure (10) for ray queries.
    let mut entries = vec![
        wgpu::BindGroupEntry {
            binding: 0,
            resource: params_buffer.as_entire_binding(),
        },
        wgpu::BindGroupEntry {
            binding: 3,
            resource: rays_buffer.as_entire_binding(),
        },
        wgpu::BindGroupEntry {
            binding: 4,
            resource: hits_buffer.as_entire_binding(),
        },
    ];
    match &accel {
        Some(a) => entries.push(wgpu::BindGroupEntry {
            binding: crate::kernels::ACCEL_BINDING,
            resource: a.tlas.as_binding(),
        }),
        None => entries.extend([
            wgpu::BindGroupEntry {
                binding: crate::kernels::NODES_BINDING,
                resource: wgpu::BindingResource::TextureView(&nodes_view),
            },
            wgpu::BindGroupEntry {
                binding: crate::kernels::TRIANGLES_BINDING,
                resource: wgpu::BindingResource::TextureView(&triangles_view),
            },
        ]),
    }
    let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("trace"),
        layout: &pipeline.get_bind_group_layout(0),
        entries: &entries,
    });
    let mut encoder = device.create_command_encoder(&Default::default());
    {
        let mut pass = encoder.begin_compute_pass(&Default::default());
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &bind_group, &[]);
        pass.dispatch_workgroups((rays.len() as u32).div_ceil(64).max(1), 1, 1);
    }
    queue.submit([encoder.finish()]);
    let bytes = crate::readback::read_buffer(device, queue, &hits_buffer, hits_size)
        .map_err(RenderError::Gpu)?;
    let hits = bytemuck::cast_slice::<u8, GpuHit>(&bytes)[..rays.len()].to_vec();
    if let Some(e) = pollster::block_on(scope.pop()) {
        return Err(RenderError::Gpu(e.to_string()));
    }
    Ok(hits)
}
