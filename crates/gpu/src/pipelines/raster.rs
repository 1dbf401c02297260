//! The camera raster's render pipelines (raster.wgsl): what each camera
//! sample of a block sees, drawn by the rasterizer into a visibility target
//! that the lighting kernel reads (frame.wgsl's `trace_camera`). The
//! targets and the per-block drawing are [`crate::renderer`]'s.

use bytemuck::{Pod, Zeroable};

use super::shaders::RASTER_KERNEL;
use super::tracer::Tracer;
use crate::abi::bindings;

/// The visibility target: one triangle index (BVH order) a texel, `NO_HIT`
/// where a sample sees no triangle.
pub const VISIBILITY_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R32Uint;
/// Reversed depth (near / z, greater wins): raster.wgsl.
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// Whether to trace camera rays or rasterize them (a frame's choice,
/// `RenderSettings::camera_rays`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum CameraRays {
    /// Found by the rasterizer, one pass a block of samples, where the
    /// device can draw the image (else traced); where an alpha-tested or
    /// blended triangle stands in front, traced.
    #[default]
    Raster,
    /// Traced through the BVH (or the driver's acceleration structure).
    Trace,
}

impl CameraRays {
    /// The name `--camera-rays` and `--stats` use.
    pub fn name(self) -> &'static str {
        match self {
            CameraRays::Raster => "raster",
            CameraRays::Trace => "trace",
        }
    }
}

/// One corner of a triangle in the raster's vertex buffer: its position
/// and the triangle's index in BVH order (the same for all three corners).
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct RasterVertex {
    pub position: [f32; 3],
    pub triangle: u32,
}

/// The pipelines, in the order a pass draws with them: opaque triangles
/// first, writing depth and their index; then alpha-tested and blended
/// ones, tested against that depth without writing it, marking what they
/// cover `RASTER_ALPHA` (raster.wgsl).
pub struct RasterKernels {
    pub layout: wgpu::BindGroupLayout,
    pub opaque: Sides,
    pub alpha: Sides,
}

/// Double-sided triangles drawn whichever side the camera sees,
/// single-sided ones with their back faces culled (camera rays pass
/// through a single-sided material's back: materials.wgsl's
/// `accept_hit`). Front faces wind counter-clockwise, as glTF's do and as
/// the tracers' geometric normal, cross(e1, e2), assumes.
pub struct Sides {
    pub double_sided: wgpu::RenderPipeline,
    pub single_sided: wgpu::RenderPipeline,
}

impl RasterKernels {
    pub fn new(device: &wgpu::Device) -> Self {
        let entries = bindings::layout_entries(bindings::RASTER);
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("camera raster bindings"),
            entries: &entries,
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("camera raster"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let module = RASTER_KERNEL.module(device, Tracer::Bvh);
        let attributes = wgpu::vertex_attr_array![0 => Float32x3, 1 => Uint32];
        let pipeline = |cull_mode, alpha: bool| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(RASTER_KERNEL.name),
                layout: Some(&pipeline_layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some("raster_vertex"),
                    compilation_options: Default::default(),
                    buffers: &[Some(wgpu::VertexBufferLayout {
                        array_stride: size_of::<RasterVertex>() as u64,
                        step_mode: wgpu::VertexStepMode::Vertex,
                        attributes: &attributes,
                    })],
                },
                primitive: wgpu::PrimitiveState {
                    front_face: wgpu::FrontFace::Ccw,
                    cull_mode,
                    ..Default::default()
                },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    depth_write_enabled: Some(!alpha),
                    depth_compare: Some(wgpu::CompareFunction::Greater),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some(match alpha {
                        false => "raster_fragment",
                        true => "raster_fragment_alpha",
                    }),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format: VISIBILITY_FORMAT,
                        blend: None,
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let sides = |alpha| Sides {
            double_sided: pipeline(None, alpha),
            single_sided: pipeline(Some(wgpu::Face::Back), alpha),
        };
        RasterKernels {
            opaque: sides(false),
            alpha: sides(true),
            layout,
        }
    }
}
