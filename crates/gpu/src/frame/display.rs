//! The display kernels (display.wgsl): a frame's accumulator tone-mapped
//! into an RGBA8 storage texture on the GPU, or the heat map of its
//! difference from a second frame. Used by the viewer; nothing is read back.

use crate::abi::bindings::{DISPLAY_PARAMS, OUTPUT, SUMS, SUMS_B};
use crate::abi::{GpuDisplayParams, WORKGROUP_SIZE};
use crate::pipelines::shaders::{DIFFERENCE_KERNEL, DISPLAY_KERNEL};

/// Which display kernel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DisplayKind {
    /// Exposure, then sRGB.
    Tonemap,
    /// Relative luminance error against the second frame.
    Difference,
}

/// One frame as a display kernel reads it.
pub struct FrameView<'a> {
    pub accumulator: &'a wgpu::Buffer,
    pub samples: u32,
    pub rows_ahead: u32,
}

/// Both display pipelines and their parameter block, built once.
pub struct DisplayKernels {
    tonemap: wgpu::ComputePipeline,
    difference: wgpu::ComputePipeline,
    params: wgpu::Buffer,
}

impl DisplayKernels {
    pub fn new(device: &wgpu::Device) -> Self {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("display"),
            source: wgpu::ShaderSource::Wgsl(DISPLAY_KERNEL.source().into()),
        });
        let pipeline = |entry: &str| {
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(entry),
                layout: None,
                module: &module,
                entry_point: Some(entry),
                compilation_options: Default::default(),
                cache: None,
            })
        };
        DisplayKernels {
            tonemap: pipeline(DISPLAY_KERNEL.entry_point),
            difference: pipeline(DIFFERENCE_KERNEL.entry_point),
            params: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("display params"),
                size: size_of::<GpuDisplayParams>() as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
        }
    }

    /// Encode and submit one dispatch of a display kernel over a
    /// `width x height` frame (and `other`, the difference's reference).
    #[allow(clippy::too_many_arguments)]
    pub fn run(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        kind: DisplayKind,
        (width, height): (u32, u32),
        frame: FrameView,
        other: Option<FrameView>,
        target: &wgpu::TextureView,
        scale: f32,
    ) {
        let pipeline = match kind {
            DisplayKind::Tonemap => &self.tonemap,
            DisplayKind::Difference => &self.difference,
        };
        let params = GpuDisplayParams {
            width,
            height,
            samples: frame.samples,
            rows_ahead: frame.rows_ahead,
            scale,
            samples_b: other.as_ref().map_or(0, |o| o.samples),
            rows_ahead_b: other.as_ref().map_or(0, |o| o.rows_ahead),
            _pad0: 0,
        };
        queue.write_buffer(&self.params, 0, bytemuck::bytes_of(&params));
        let mut entries = vec![
            wgpu::BindGroupEntry {
                binding: DISPLAY_PARAMS.index,
                resource: self.params.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: SUMS.index,
                resource: frame.accumulator.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: OUTPUT.index,
                resource: wgpu::BindingResource::TextureView(target),
            },
        ];
        if let Some(o) = &other {
            entries.push(wgpu::BindGroupEntry {
                binding: SUMS_B.index,
                resource: o.accumulator.as_entire_binding(),
            });
        }
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("display"),
            layout: &pipeline.get_bind_group_layout(0),
            entries: &entries,
        });
        let mut encoder = device.create_command_encoder(&Default::default());
        {
            let mut pass = encoder.begin_compute_pass(&Default::default());
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, &bind_group, &[]);
            pass.dispatch_workgroups(width.div_ceil(WORKGROUP_SIZE), height, 1);
        }
        queue.submit([encoder.finish()]);
    }
}
