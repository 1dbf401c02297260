//! The long-lived part of rendering: the bind group layout and the compute
//! pipelines of both lighting kernels, built once per device.

use crate::layout::GpuParams;
use crate::plan::Mode;
use crate::shaders::{ENVIRONMENT_KERNEL, Kernel, MEDIAN_CUT_KERNEL, STRATIFIED_KERNEL};
use crate::tracer::Tracer;

/// Bindings of the lighting kernels (common.wgsl, bvh.wgsl, shading.wgsl):
/// 0 the parameters (a dynamic offset per dispatch); read-only storage
/// textures 1-4, the BVH's nodes, the triangles, their shading attributes
/// and the materials, and 11, the map's texels; storage buffers 5-7, the
/// glTF textures' texels, the map's sampling tables and the lights, 8 the
/// accumulator (read-write) and 9 the strata of stratified mode; with ray
/// queries, 10 the acceleration structure (ray_query.wgsl; binding 1
/// stays in the layout unused).
pub const NODES_BINDING: u32 = 1;
pub const TRIANGLES_BINDING: u32 = 2;
pub const SHADING_BINDING: u32 = 3;
pub const MATERIALS_BINDING: u32 = 4;
/// The storage buffers bound, bindings 5-9.
pub const STORAGE_BINDINGS: u32 = 5;
/// The read-only storage textures bound: bindings 1-4 and 11.
pub const STORAGE_TEXTURE_BINDINGS: u32 = 5;
/// The acceleration structure's binding (ray-query tracer only).
pub const ACCEL_BINDING: u32 = 10;
/// The map's texels, a read-only storage texture (shading.wgsl).
pub const ENV_TEXELS_BINDING: u32 = 11;
/// The one storage binding the kernels write.
const ACCUMULATOR_BINDING: u32 = 8;

pub struct RenderKernels {
    pub tracer: Tracer,
    pub layout: wgpu::BindGroupLayout,
    median_cut: wgpu::ComputePipeline,
    environment: wgpu::ComputePipeline,
    stratified: wgpu::ComputePipeline,
}

impl RenderKernels {
    pub fn new(device: &wgpu::Device, tracer: Tracer) -> Self {
        let storage = |binding: u32| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Storage {
                    read_only: binding != ACCUMULATOR_BINDING,
                },
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
        let mut entries = vec![wgpu::BindGroupLayoutEntry {
            binding: 0,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: true,
                min_binding_size: wgpu::BufferSize::new(size_of::<GpuParams>() as u64),
            },
            count: None,
        }];
        let read_only_texture =
            |binding: u32, format: wgpu::TextureFormat| wgpu::BindGroupLayoutEntry {
                binding,
                visibility: wgpu::ShaderStages::COMPUTE,
                ty: wgpu::BindingType::StorageTexture {
                    access: wgpu::StorageTextureAccess::ReadOnly,
                    format,
                    view_dimension: wgpu::TextureViewDimension::D2,
                },
                count: None,
            };
        for binding in [
            NODES_BINDING,
            TRIANGLES_BINDING,
            SHADING_BINDING,
            MATERIALS_BINDING,
        ] {
            entries.push(read_only_texture(binding, wgpu::TextureFormat::Rgba32Uint));
        }
        entries.extend((5..5 + STORAGE_BINDINGS).map(storage));
        entries.push(read_only_texture(
            ENV_TEXELS_BINDING,
            wgpu::TextureFormat::Rgba32Float,
        ));
        if tracer == Tracer::RayQuery {
            entries.push(wgpu::BindGroupLayoutEntry {
                binding: ACCEL_BINDING,
                visibility: wgpu::ShaderStages::COMPUTE,
                ty: wgpu::BindingType::AccelerationStructure {
                    vertex_return: false,
                },
                count: None,
            });
        }
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("render bindings"),
            entries: &entries,
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("render"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = |kernel: &Kernel| {
            let module = kernel.module(device, tracer);
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(kernel.name),
                layout: Some(&pipeline_layout),
                module: &module,
                entry_point: Some(kernel.entry_point),
                compilation_options: wgpu::PipelineCompilationOptions {
                    constants: kernel.constants,
                    ..Default::default()
                },
                cache: None,
            })
        };
        RenderKernels {
            tracer,
            median_cut: pipeline(&MEDIAN_CUT_KERNEL),
            environment: pipeline(&ENVIRONMENT_KERNEL),
            stratified: pipeline(&STRATIFIED_KERNEL),
            layout,
        }
    }

    pub fn pipeline(&self, mode: Mode) -> &wgpu::ComputePipeline {
        match mode {
            Mode::MedianCut => &self.median_cut,
            Mode::Environment => &self.environment,
            Mode::Stratified => &self.stratified,
        }
    }
}
