//! The scene on the GPU: one texture or buffer per binding of the lighting
//! kernel ([`crate::abi::bindings::LIGHTING`]), made from the packed
//! records of [`crate::pack`], and the bind group that binds them.

use std::borrow::Cow;

use mediancut_core::envmap::EnvMap;

use crate::abi::bindings::{
    ACCEL, ACCUMULATOR, ENGINE, ENV_TABLES, ENV_TEXELS, LIGHT_CDF, LIGHTS, MATERIALS, NODES,
    PARAMS, SHADING, STRATA, TEXTURES, TRIANGLES, VISIBILITY,
};
use crate::abi::{GpuParams, material_texels, node_texels, shading_texels, triangle_texels};
use crate::accel::SceneAccel;
use crate::error::RenderError;
use crate::pack::env_texels_rgba;
use crate::pipelines::Tracer;

/// Placeholder and tiny buffers are padded to this, more than any element.
const MIN_BINDING_BYTES: u64 = 256;

/// Rows of the map written to its texture per upload call, so that no
/// second copy of an 8K map is ever held whole.
const TEXEL_ROWS_PER_WRITE: u32 = 256;

/// The per-scene data on the GPU, one field a binding.
pub(crate) struct SceneBuffers {
    /// Read-only storage textures of records ([`crate::abi::texels`]).
    pub nodes: wgpu::TextureView,
    pub triangles: wgpu::TextureView,
    pub shading: wgpu::TextureView,
    pub materials: wgpu::TextureView,
    pub textures: wgpu::Buffer,
    pub env: wgpu::Buffer,
    /// The map's texels, RGBA f32.
    pub env_texels: wgpu::TextureView,
    pub lights: wgpu::Buffer,
    pub accumulator: wgpu::Buffer,
    pub strata: wgpu::Buffer,
    pub light_cdf: wgpu::Buffer,
    /// Engine mode's rig (`pack::PackedEngine` and the prefiltered cube).
    pub engine: wgpu::Buffer,
    /// The ray-query tracer's acceleration structure.
    pub accel: Option<SceneAccel>,
    /// What the camera raster saw (`renderer::raster`).
    pub visibility: wgpu::TextureView,
}

impl SceneBuffers {
    /// Empty stand-ins for every binding, so that the kernels can be bound
    /// (and warmed up) before anything is uploaded.
    pub fn placeholders(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        tracer: Tracer,
    ) -> Result<Self, RenderError> {
        let placeholder = |label: &str, extra: wgpu::BufferUsages| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: MIN_BINDING_BYTES,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST | extra,
                mapped_at_creation: false,
            })
        };
        let none = wgpu::BufferUsages::empty();
        Ok(SceneBuffers {
            nodes: texel_texture(device, queue, "BVH nodes", node_texels(&[])),
            triangles: texel_texture(device, queue, "triangles", triangle_texels(&[])),
            shading: texel_texture(device, queue, "shading", shading_texels(&[])),
            materials: texel_texture(device, queue, "materials", material_texels(&[])),
            textures: placeholder("textures", none),
            env: placeholder("environment", none),
            env_texels: env_texture(device, 1, 1).create_view(&Default::default()),
            lights: placeholder("lights", none),
            accumulator: placeholder("accumulator", wgpu::BufferUsages::COPY_SRC),
            strata: placeholder("strata", none),
            light_cdf: placeholder("light cdf", none),
            engine: placeholder("engine rig", wgpu::BufferUsages::COPY_SRC),
            accel: match tracer {
                Tracer::RayQuery => Some(SceneAccel::build(device, queue, &[], false)?),
                Tracer::Bvh => None,
            },
            visibility: crate::renderer::placeholder_visibility(device),
        })
    }

    /// The lighting kernel's bind group: `params` (one [`GpuParams`] at a
    /// dynamic offset) and every buffer, by the binding table's indices.
    pub fn bind_group(
        &self,
        device: &wgpu::Device,
        layout: &wgpu::BindGroupLayout,
        params: &wgpu::Buffer,
    ) -> wgpu::BindGroup {
        fn buffer(index: u32, buffer: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
            wgpu::BindGroupEntry {
                binding: index,
                resource: buffer.as_entire_binding(),
            }
        }
        fn texture(index: u32, view: &wgpu::TextureView) -> wgpu::BindGroupEntry<'_> {
            wgpu::BindGroupEntry {
                binding: index,
                resource: wgpu::BindingResource::TextureView(view),
            }
        }
        let mut entries = vec![
            wgpu::BindGroupEntry {
                binding: PARAMS.index,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: params,
                    offset: 0,
                    size: wgpu::BufferSize::new(size_of::<GpuParams>() as u64),
                }),
            },
            texture(NODES.index, &self.nodes),
            texture(TRIANGLES.index, &self.triangles),
            texture(SHADING.index, &self.shading),
            texture(MATERIALS.index, &self.materials),
            buffer(TEXTURES.index, &self.textures),
            buffer(ENV_TABLES.index, &self.env),
            buffer(LIGHTS.index, &self.lights),
            buffer(ACCUMULATOR.index, &self.accumulator),
            buffer(STRATA.index, &self.strata),
            buffer(LIGHT_CDF.index, &self.light_cdf),
            buffer(ENGINE.index, &self.engine),
            texture(ENV_TEXELS.index, &self.env_texels),
            texture(VISIBILITY.index, &self.visibility),
        ];
        if let Some(accel) = &self.accel {
            entries.push(wgpu::BindGroupEntry {
                binding: ACCEL.index,
                resource: accel.tlas.as_binding(),
            });
        }
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("render"),
            layout,
            entries: &entries,
        })
    }
}

/// A storage buffer holding `bytes` (padded to the smallest binding), or
/// [`RenderError::BufferTooLarge`] above the device's binding limit.
pub(crate) fn storage_buffer(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    what: &str,
    bytes: &[u8],
) -> Result<wgpu::Buffer, RenderError> {
    let limit = device.limits().max_storage_buffer_binding_size;
    if bytes.len() as u64 > limit {
        return Err(RenderError::BufferTooLarge {
            what: what.to_string(),
            bytes: bytes.len() as u64,
            limit,
        });
    }
    // Bindings may not be empty, nor smaller than one element.
    let contents = if (bytes.len() as u64) < MIN_BINDING_BYTES {
        let mut v = bytes.to_vec();
        v.resize(MIN_BINDING_BYTES as usize, 0);
        Cow::Owned(v)
    } else {
        Cow::Borrowed(bytes)
    };
    Ok(filled_buffer(
        device,
        queue,
        what,
        &contents,
        wgpu::BufferUsages::STORAGE,
    ))
}

/// A buffer of `usage` holding `contents` (padded to whole words), filled
/// through the queue. Not wgpu's `create_buffer_init`: that maps the
/// buffer at creation and panics when the device is lost, where a queue
/// write on a lost device is an error the next poll reports.
pub(crate) fn filled_buffer(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    label: &str,
    contents: &[u8],
    usage: wgpu::BufferUsages,
) -> wgpu::Buffer {
    let size =
        (contents.len() as u64).div_ceil(wgpu::COPY_BUFFER_ALIGNMENT) * wgpu::COPY_BUFFER_ALIGNMENT;
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: size.max(wgpu::COPY_BUFFER_ALIGNMENT),
        usage: usage | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let whole = contents.len() - contents.len() % 4;
    queue.write_buffer(&buffer, 0, &contents[..whole]);
    if whole < contents.len() {
        let mut tail = [0u8; 4];
        tail[..contents.len() - whole].copy_from_slice(&contents[whole..]);
        queue.write_buffer(&buffer, whole as u64, &tail);
    }
    buffer
}

/// A read-only storage texture of RGBA32Uint texels, filled: `rows` is
/// (texels, width, height), as [`crate::abi::texels`] makes them.
pub(crate) fn texel_texture(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    label: &str,
    (texels, width, height): (Vec<[u32; 4]>, u32, u32),
) -> wgpu::TextureView {
    let size = wgpu::Extent3d {
        width,
        height,
        depth_or_array_layers: 1,
    };
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size,
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba32Uint,
        usage: wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    queue.write_texture(
        texture.as_image_copy(),
        bytemuck::cast_slice(&texels),
        wgpu::TexelCopyBufferLayout {
            offset: 0,
            bytes_per_row: Some(width * 16),
            rows_per_image: Some(height),
        },
        size,
    );
    texture.create_view(&Default::default())
}

/// A texture for a map's texels: RGBA f32, a read-only storage texture (see
/// geometry.wgsl for why not a sampled one).
fn env_texture(device: &wgpu::Device, width: u32, height: u32) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some("environment map texels"),
        size: wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba32Float,
        usage: wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    })
}

/// The map's texels in a new texture, written a band of rows at a time.
pub(crate) fn env_texels_texture(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    map: &EnvMap,
) -> wgpu::TextureView {
    let (width, height) = (map.width(), map.height());
    let texture = env_texture(device, width, height);
    for y0 in (0..height).step_by(TEXEL_ROWS_PER_WRITE as usize) {
        let y1 = (y0 + TEXEL_ROWS_PER_WRITE).min(height);
        let rows = env_texels_rgba(map, y0..y1);
        queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture: &texture,
                mip_level: 0,
                origin: wgpu::Origin3d { x: 0, y: y0, z: 0 },
                aspect: wgpu::TextureAspect::All,
            },
            bytemuck::cast_slice(&rows),
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(width * 16),
                rows_per_image: Some(y1 - y0),
            },
            wgpu::Extent3d {
                width,
                height: y1 - y0,
                depth_or_array_layers: 1,
            },
        );
    }
    texture.create_view(&Default::default())
}
