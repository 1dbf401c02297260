//! Ray queries on the GPU, one ray per invocation: the same traversal the
//! renderer uses, exposed so that tests can compare it with the CPU's.

use mediancut_core::bvh::Bvh;

use crate::abi::bindings::{ACCEL, HITS, NODES, RAYS, TRACE_PARAMS, TRIANGLES};
use crate::abi::{
    GpuHit, GpuNode, GpuRay, GpuTraceParams, GpuTriangle, WORKGROUP_SIZE, node_texels,
    triangle_texels,
};
use crate::accel::SceneAccel;
use crate::device::check_device;
use crate::error::{RenderError, validated};
use crate::frame::readback::read_buffer;
use crate::pack::pack_nodes;
use crate::pipelines::Tracer;
use crate::pipelines::shaders::TRACE_KERNEL;
use crate::resources::texel_texture;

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
    check_device(device, tracer == Tracer::RayQuery)?;
    // As Renderer::upload_scene: the traversal ends because the BVH is a tree.
    bvh.validate_tree()?;
    validated(device, || {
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
            crate::resources::filled_buffer(device, queue, label, contents, usage)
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
        let texture = |label, rows| texel_texture(device, queue, label, rows);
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
        // The pipeline's layout is derived from what the entry point uses: the
        // nodes and triangles for the BVH, the acceleration structure for ray
        // queries.
        let mut entries = vec![
            wgpu::BindGroupEntry {
                binding: TRACE_PARAMS.index,
                resource: params_buffer.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: RAYS.index,
                resource: rays_buffer.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: HITS.index,
                resource: hits_buffer.as_entire_binding(),
            },
        ];
        match &accel {
            Some(a) => entries.push(wgpu::BindGroupEntry {
                binding: ACCEL.index,
                resource: a.tlas.as_binding(),
            }),
            None => entries.extend([
                wgpu::BindGroupEntry {
                    binding: NODES.index,
                    resource: wgpu::BindingResource::TextureView(&nodes_view),
                },
                wgpu::BindGroupEntry {
                    binding: TRIANGLES.index,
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
            pass.dispatch_workgroups((rays.len() as u32).div_ceil(WORKGROUP_SIZE).max(1), 1, 1);
        }
        queue.submit([encoder.finish()]);
        let bytes =
            read_buffer(device, queue, &hits_buffer, hits_size).map_err(RenderError::Gpu)?;
        Ok(bytemuck::cast_slice::<u8, GpuHit>(&bytes)[..rays.len()].to_vec())
    })
}
