//! Camera rays by rasterization: the scene as vertices (upload), the
//! visibility target of the frame's size (begin), and one render pass a
//! block of samples, encoded before the first dispatch that reads it.
//!
//! Why: on lavapipe a camera ray's closest-hit traversal was half of a
//! sample's time (docs/performance.md), while its rasterizer draws the
//! built-in scene's 6 202 triangles into a 320x240 target in about 2 ms
//! whatever the target's size. So each pass draws k x k samples of every
//! pixel at once (a target k times the image's size along each side, up to
//! BLOCK_TEXELS), and a block of k^2 samples costs one pass. raster.wgsl
//! and frame.wgsl's `trace_camera` say how the samples are placed.

use std::cell::Cell;

use bytemuck::Zeroable;
use glam::Vec3;
use mediancut_core::bvh::Bvh;

use crate::abi::{ALPHA_OPAQUE, GpuParams, GpuRasterParams, NO_HIT, bindings};
use crate::pack::PreparedScene;
use crate::pipelines::raster::{DEPTH_FORMAT, RasterKernels, RasterVertex, VISIBILITY_FORMAT};
use crate::resources::filled_buffer;

use super::dispatch::{DISPATCHES_PER_SUBMIT, PARAMS_STRIDE};

/// Target texels a pass draws at most with more than one sample a pixel:
/// 8 MiB of visibility and as much depth. Measured (docs/performance.md):
/// at 320x240, 4 x 4 samples a pixel a pass rendered 6-30 % faster than
/// 8 x 8 (a target of 20 MiB, whose reads miss the caches that the
/// scene's textures need) and than 2 x 2 (four times the passes).
const BLOCK_TEXELS: u64 = 1 << 21;
/// Target texels of one sample a pixel at most (larger images trace).
const IMAGE_TEXELS: u64 = 1 << 25;
/// The cells along a pixel's side at most: 64 samples a block, the most a
/// dispatch takes (`frame::plan::SAMPLES_PER_DISPATCH`).
const MAX_SIDE: u32 = 8;

/// The scene as the rasterizer draws it.
struct Geometry {
    vertices: wgpu::Buffer,
    /// Vertices a draw, in the buffer's order: opaque double-sided and
    /// single-sided triangles, then alpha-tested or blended ones likewise.
    draws: [u32; 4],
    near: f32,
}

/// The frame's targets.
struct Targets {
    /// Cells along a pixel's side.
    side: u32,
    width: u32,
    height: u32,
    visibility: wgpu::Texture,
    attachment: wgpu::TextureView,
    depth: wgpu::TextureView,
}

pub(super) struct CameraRaster {
    kernels: RasterKernels,
    /// One `GpuRasterParams` a dispatch slot of a submit.
    params: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    /// `None` before a scene, for one too large for a vertex buffer and
    /// for one with no opaque triangle.
    geometry: Option<Geometry>,
    targets: Option<Targets>,
    /// The block of samples the visibility target holds.
    holds: Cell<Option<u32>>,
}

/// The cells along a pixel's side for a `width` x `height` image: the most
/// (up to 8) whose target fits the texel budgets and the device's side;
/// 0 where not even one sample a pixel does (the camera rays are traced).
pub fn raster_side(width: u32, height: u32, max_texture_side: u32) -> u32 {
    let fits = |k: u32| {
        let (w, h) = (width as u64 * k as u64, height as u64 * k as u64);
        let budget = if k > 1 { BLOCK_TEXELS } else { IMAGE_TEXELS };
        w <= max_texture_side as u64 && h <= max_texture_side as u64 && w * h <= budget
    };
    [MAX_SIDE, 4, 2, 1]
        .into_iter()
        .find(|&k| fits(k))
        .unwrap_or(0)
}

/// The offset of a block's sample points within their cells, in [0, 1)^2:
/// a hash of the frame's seed and the block.
pub fn block_jitter(seed: u32, block: u32) -> [f32; 2] {
    // splitmix64's finalizer.
    let mut z = ((seed as u64) << 32 | block as u64).wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^= z >> 31;
    let unit = |bits: u64| (bits >> 40) as f32 / (1u64 << 24) as f32;
    [unit(z), unit(z << 24)]
}

impl CameraRaster {
    pub fn new(device: &wgpu::Device) -> Self {
        let kernels = RasterKernels::new(device);
        let params = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("camera raster params"),
            size: PARAMS_STRIDE * DISPATCHES_PER_SUBMIT as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("camera raster"),
            layout: &kernels.layout,
            entries: &[wgpu::BindGroupEntry {
                binding: bindings::RASTER_PARAMS.index,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &params,
                    offset: 0,
                    size: wgpu::BufferSize::new(size_of::<GpuRasterParams>() as u64),
                }),
            }],
        });
        CameraRaster {
            kernels,
            params,
            bind_group,
            geometry: None,
            targets: None,
            holds: Cell::new(None),
        }
    }

    /// The scene's triangles in BVH order as vertices, grouped by draw
    /// (`Geometry::draws`); none for a scene whose vertices pass the
    /// device's buffer limit or that has no opaque triangle.
    pub fn upload_scene(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        bvh: &Bvh,
        prepared: &PreparedScene,
    ) {
        self.holds.set(None);
        self.geometry = None;
        let bytes = bvh.triangles.len() as u64 * 3 * size_of::<RasterVertex>() as u64;
        if bytes > device.limits().max_buffer_size {
            return;
        }
        let material = |i: usize| {
            prepared
                .materials
                .get(prepared.triangles[i].material as usize)
        };
        let opaque = |i: usize| material(i).is_none_or(|m| m.alpha_mode == ALPHA_OPAQUE);
        let double_sided = |i: usize| material(i).is_none_or(|m| m.double_sided != 0);
        let mut draws: [Vec<usize>; 4] = Default::default();
        for i in 0..bvh.triangles.len() {
            draws[2 * usize::from(!opaque(i)) + usize::from(!double_sided(i))].push(i);
        }
        if draws[0].is_empty() && draws[1].is_empty() {
            // Nothing opaque: every camera ray would be traced anyway.
            return;
        }
        let vertices: Vec<RasterVertex> = draws
            .iter()
            .flatten()
            .flat_map(|&i| {
                bvh.triangles[i].map(|p| RasterVertex {
                    position: p.to_array(),
                    triangle: i as u32,
                })
            })
            .collect();
        let draws = draws.map(|d| 3 * d.len() as u32);
        // The near plane: far below any feature of the scene.
        let (lo, hi) = bvh
            .triangles
            .iter()
            .flatten()
            .fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(*p), hi.max(*p))
            });
        let extent = (hi - lo).abs().max_element();
        let near = match extent.is_finite() && extent > 0.0 {
            true => extent * 1e-7,
            false => 1e-7,
        };
        self.geometry = Some(Geometry {
            vertices: filled_buffer(
                device,
                queue,
                "camera raster vertices",
                bytemuck::cast_slice(&vertices),
                wgpu::BufferUsages::VERTEX,
            ),
            draws,
            near,
        });
    }

    /// The cells along a pixel's side the frame rasterizes (0: it traces).
    pub fn side(&self) -> u32 {
        match (&self.geometry, &self.targets) {
            (Some(_), Some(t)) => t.side,
            _ => 0,
        }
    }

    /// Targets for a `width` x `height` frame; returns the visibility
    /// target's view for the lighting kernel when it is new. Called when a
    /// frame begins: the target then holds no block.
    pub fn begin(
        &mut self,
        device: &wgpu::Device,
        width: u32,
        height: u32,
    ) -> Option<wgpu::TextureView> {
        self.holds.set(None);
        let side = raster_side(width, height, device.limits().max_texture_dimension_2d);
        if let Some(t) = &self.targets
            && (t.side, t.width, t.height) == (side, width, height)
        {
            return None;
        }
        if side == 0 {
            // The placeholder the renderer started with, or a new one.
            return self.targets.take().map(|_| placeholder_visibility(device));
        }
        let size = wgpu::Extent3d {
            width: width * side,
            height: height * side,
            depth_or_array_layers: 1,
        };
        let texture = |label, format, usage| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size,
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let visibility = texture(
            "camera raster visibility",
            VISIBILITY_FORMAT,
            wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::STORAGE_BINDING,
        );
        let depth = texture(
            "camera raster depth",
            DEPTH_FORMAT,
            wgpu::TextureUsages::RENDER_ATTACHMENT,
        );
        let view = visibility.create_view(&Default::default());
        self.targets = Some(Targets {
            side,
            width,
            height,
            attachment: view.clone(),
            depth: depth.create_view(&Default::default()),
            visibility,
        });
        Some(view)
    }

    /// The target holds no block any more (the scene or a buffer changed).
    pub fn forget(&self) {
        self.holds.set(None);
    }

    /// Encode the pass that rasterizes block `block` of the frame whose
    /// parameters are `base`, unless the target holds it already; `slot`
    /// is the dispatch's within its submit (each has its own parameters).
    pub fn draw_block(
        &self,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        slot: usize,
        base: &GpuParams,
        block: u32,
    ) {
        let (Some(geometry), Some(targets)) = (&self.geometry, &self.targets) else {
            return;
        };
        if self.holds.get() == Some(block) {
            return;
        }
        self.holds.set(Some(block));
        // Move each sample point from its texel's centre (where the
        // rasterizer samples) to the block's offset within it, in normalized
        // device coordinates (y up, texel rows down).
        let [jx, jy] = base.raster_jitter;
        let (w, h) = (targets.visibility.width(), targets.visibility.height());
        let params = GpuRasterParams {
            eye: base.eye,
            near: geometry.near,
            right: base.right,
            up: base.up,
            forward: base.forward,
            shift: [2.0 * (0.5 - jx) / w as f32, -2.0 * (0.5 - jy) / h as f32],
            ..GpuRasterParams::zeroed()
        };
        queue.write_buffer(
            &self.params,
            slot as u64 * PARAMS_STRIDE,
            bytemuck::bytes_of(&params),
        );
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("camera raster"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &targets.attachment,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color {
                        r: NO_HIT as f64,
                        g: 0.0,
                        b: 0.0,
                        a: 0.0,
                    }),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &targets.depth,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(0.0),
                    store: wgpu::StoreOp::Discard,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_bind_group(0, &self.bind_group, &[(slot as u64 * PARAMS_STRIDE) as u32]);
        pass.set_vertex_buffer(0, geometry.vertices.slice(..));
        let k = &self.kernels;
        let pipelines = [
            &k.opaque.double_sided,
            &k.opaque.single_sided,
            &k.alpha.double_sided,
            &k.alpha.single_sided,
        ];
        let mut first = 0;
        for (pipeline, &count) in pipelines.into_iter().zip(&geometry.draws) {
            if count > 0 {
                pass.set_pipeline(pipeline);
                pass.draw(first..first + count, 0..1);
            }
            first += count;
        }
    }
}

/// A 1x1 visibility target, bound while the frame traces its camera rays.
pub(crate) fn placeholder_visibility(device: &wgpu::Device) -> wgpu::TextureView {
    device
        .create_texture(&wgpu::TextureDescriptor {
            label: Some("camera raster visibility (none)"),
            size: wgpu::Extent3d {
                width: 1,
                height: 1,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: VISIBILITY_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::STORAGE_BINDING,
            view_formats: &[],
        })
        .create_view(&Default::default())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_side_shrinks_with_the_image_and_the_device() {
        assert_eq!(raster_side(160, 120, 16384), 8);
        assert_eq!(raster_side(320, 240, 16384), 4);
        assert_eq!(raster_side(640, 480, 16384), 2);
        assert_eq!(raster_side(1920, 1080, 16384), 1);
        assert_eq!(raster_side(3840, 2160, 16384), 1);
        // The device's side binds first.
        assert_eq!(raster_side(2000, 10, 8192), 4);
        // Past the one-sample budget: traced.
        assert_eq!(raster_side(16384, 16384, 16384), 0);
        assert_eq!(raster_side(1, 1, 16384), 8);
    }

    #[test]
    fn block_offsets_are_in_the_cell_and_differ_between_blocks() {
        let mut seen = std::collections::HashSet::new();
        for seed in 0..4 {
            for block in 0..256 {
                let [x, y] = block_jitter(seed, block);
                assert!((0.0..1.0).contains(&x) && (0.0..1.0).contains(&y));
                seen.insert((x.to_bits(), y.to_bits()));
            }
        }
        assert_eq!(seen.len(), 4 * 256);
    }
}
