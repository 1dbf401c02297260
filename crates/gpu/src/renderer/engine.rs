//! Engine mode's upload: the rig's header and DFG table packed
//! (`pack::engine`), and its residual map prefiltered into the cube map by
//! the prefilter kernel, one dispatch a mip, straight into the buffer the
//! lighting kernel reads.

use super::Renderer;
use crate::abi::bindings::{CUBE_OUT, ENV_TEXELS, PREFILTER_PARAMS};
use crate::abi::{GpuPrefilterParams, WORKGROUP_SIZE};
use crate::error::{RenderError, validated};
use crate::frame::readback::read_buffer;
use crate::pack::{CubeLayout, EngineRig, PackedEngine};
use crate::resources::env_texels_texture;

/// What engine mode has uploaded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct UploadedEngine {
    pub layout: CubeLayout,
    pub cube_offset: u64,
}

impl Renderer {
    /// Send an engine rig to the GPU for [`crate::Mode::Engine`]: its sun
    /// and SH coefficients, and its residual map prefiltered by the GGX
    /// lobe into a cube map of `rig.cube_size` (prefilter.wgsl). The map
    /// itself (`upload_environment`) stays the background.
    pub fn upload_engine(&mut self, rig: &EngineRig) -> Result<(), RenderError> {
        let layout = CubeLayout::new(rig.cube_size).map_err(RenderError::BadCubeSize)?;
        let packed = PackedEngine::new(rig, &layout);
        let bytes = packed.texels * 16;
        let limit = self.device.limits().max_storage_buffer_binding_size;
        if bytes > limit {
            return Err(RenderError::BufferTooLarge {
                what: format!("engine rig with a cube map of {}", rig.cube_size),
                bytes,
                limit,
            });
        }
        let (w, h) = (rig.residual.width(), rig.residual.height());
        let side = self.device.limits().max_texture_dimension_2d;
        if w > side || h > side {
            return Err(RenderError::MapTooLarge {
                width: w,
                height: h,
                limit: side,
            });
        }
        let buffer = validated(&self.device, || {
            let buffer = self.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("engine rig"),
                size: bytes,
                usage: wgpu::BufferUsages::STORAGE
                    | wgpu::BufferUsages::COPY_DST
                    | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            });
            self.queue
                .write_buffer(&buffer, 0, bytemuck::cast_slice(&packed.header));
            self.queue.write_buffer(
                &buffer,
                packed.dfg_offset * 16,
                bytemuck::cast_slice(&packed.dfg),
            );
            let residual = env_texels_texture(&self.device, &self.queue, rig.residual);
            let (pipeline, bind_layout) = self.kernels.prefilter();
            let mut encoder = self.device.create_command_encoder(&Default::default());
            for mip in 0..layout.mips {
                let s = layout.side(mip);
                let params = GpuPrefilterParams {
                    size: s,
                    offset: (packed.cube_offset + layout.offset(mip)) as u32,
                    samples: layout.samples(mip),
                    alpha: layout.alpha(mip),
                    env_width: w,
                    env_height: h,
                    _pad0: 0,
                    _pad1: 0,
                };
                let uniform = crate::resources::filled_buffer(
                    &self.device,
                    &self.queue,
                    "prefilter params",
                    bytemuck::bytes_of(&params),
                    wgpu::BufferUsages::UNIFORM,
                );
                let bind_group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("prefilter"),
                    layout: bind_layout,
                    entries: &[
                        wgpu::BindGroupEntry {
                            binding: PREFILTER_PARAMS.index,
                            resource: uniform.as_entire_binding(),
                        },
                        wgpu::BindGroupEntry {
                            binding: CUBE_OUT.index,
                            resource: buffer.as_entire_binding(),
                        },
                        wgpu::BindGroupEntry {
                            binding: ENV_TEXELS.index,
                            resource: wgpu::BindingResource::TextureView(&residual),
                        },
                    ],
                });
                let mut pass = encoder.begin_compute_pass(&Default::default());
                pass.set_pipeline(pipeline);
                pass.set_bind_group(0, &bind_group, &[]);
                pass.dispatch_workgroups((6 * s * s).div_ceil(WORKGROUP_SIZE), 1, 1);
            }
            self.queue.submit([encoder.finish()]);
            self.wait()?;
            Ok(buffer)
        })?;
        self.buffers.engine = buffer;
        self.uploaded.engine = Some(UploadedEngine {
            layout,
            cube_offset: packed.cube_offset,
        });
        self.buffers_changed();
        Ok(())
    }

    /// The prefiltered cube map uploaded with [`Self::upload_engine`], read
    /// back: its layout, and every mip's six faces in turn (+X, -X, +Y,
    /// -Y, +Z, -Z, rows top down), RGB radiance.
    pub fn engine_cube(&self) -> Result<(CubeLayout, Vec<[f32; 3]>), RenderError> {
        let Some(engine) = self.uploaded.engine else {
            return Err(RenderError::NotReady("no engine rig uploaded"));
        };
        let end = (engine.cube_offset + engine.layout.texels()) * 16;
        let bytes = read_buffer(&self.device, &self.queue, &self.buffers.engine, end)
            .map_err(RenderError::Gpu)?;
        let texels: &[[f32; 4]] = bytemuck::cast_slice(&bytes);
        let cube = texels[engine.cube_offset as usize..]
            .iter()
            .map(|t| [t[0], t[1], t[2]])
            .collect();
        Ok((engine.layout, cube))
    }
}
