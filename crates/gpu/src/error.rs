//! The renderer's one error type, and the one place wgpu error scopes are
//! pushed and popped ([`validated`]).

use crate::abi::MAX_IMAGE_SIDE;

#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error(
        "the {what} needs {bytes} bytes in one storage buffer, above this adapter's limit of {limit} bytes (max_storage_buffer_binding_size); use a smaller {what}"
    )]
    BufferTooLarge {
        what: String,
        bytes: u64,
        limit: u64,
    },
    #[error("the GPU reported an error: {0}")]
    Gpu(String),
    #[error(
        "the GPU device was lost ({0}): a driver reset, a GPU removed or out of memory; nothing more can be rendered on it (start again)"
    )]
    DeviceLost(String),
    #[error(
        "this device allows {available} {what} per shader stage; the renderer binds {needed} (request the adapter's own limit, as mediancut_gpu::device::required_limits does)"
    )]
    TooFewBindings {
        what: &'static str,
        available: u32,
        needed: u32,
    },
    #[error(
        "this device allows textures of {available} texels a side; the renderer's widest record texture (shading attributes) is {needed} wide (request the adapter's own limit, as mediancut_gpu::device::required_limits does)"
    )]
    TextureSideTooSmall { available: u32, needed: u32 },
    #[error(
        "--tracer ray-query: the adapter '{adapter}' ({driver}) has no ray queries (VK_KHR_ray_query); use --tracer bvh or auto, or a driver that has them (lavapipe from Mesa 24 or later, or a GPU with ray tracing)"
    )]
    NoRayQueries { adapter: String, driver: String },
    #[error(
        "the scene has {triangles} triangles, above this adapter's limit of {limit} per acceleration structure; use --tracer bvh"
    )]
    TooManyTriangles { triangles: usize, limit: usize },
    #[error(
        "the scene has {count} {what}, above this adapter's limit of {limit} ({per_row} a row of a texture of max_texture_dimension_2d rows); split the scene"
    )]
    SceneTooLarge {
        what: &'static str,
        count: usize,
        limit: usize,
        per_row: u32,
    },
    #[error(
        "the map is {width}x{height}, above this adapter's texture limit of {limit} texels a side; downsample it"
    )]
    MapTooLarge { width: u32, height: u32, limit: u32 },
    #[error(transparent)]
    InvalidBvh(#[from] mediancut_core::bvh::InvalidBvh),
    #[error("{0}")]
    BadCubeSize(String),
    #[error("nothing to render: {0}")]
    NotReady(&'static str),
    #[error("the image size {width}x{height} is not usable (each side from 1 to {MAX_IMAGE_SIDE})")]
    BadSize { width: u32, height: u32 },
}

/// Run `f` inside a validation error scope: any wgpu validation error it
/// causes becomes [`RenderError::Gpu`] (the one place scopes are pushed
/// and popped).
pub fn validated<T>(
    device: &wgpu::Device,
    f: impl FnOnce() -> Result<T, RenderError>,
) -> Result<T, RenderError> {
    let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let result = f();
    match pollster::block_on(scope.pop()) {
        Some(e) => Err(RenderError::Gpu(e.to_string())),
        None => result,
    }
}
