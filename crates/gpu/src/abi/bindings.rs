//! The one binding table: every resource a kernel binds, with its group
//! index, WGSL name and kind, written once. Pipeline layouts
//! ([`layout_entries`]), bind groups (by each binding's `index`) and the
//! WGSL declarations ([`wgsl_declarations`], part of every kernel's
//! generated prelude) are all made from it.

use super::records::{
    GpuDisplayParams, GpuParams, GpuPrefilterParams, GpuRasterParams, GpuTraceParams,
};

/// What is bound, as WGSL declares it and as a bind group layout describes it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A uniform block of this WGSL struct and byte size; the lighting
    /// kernel's takes a dynamic offset per dispatch.
    Uniform {
        ty: &'static str,
        size: u64,
        dynamic_offset: bool,
    },
    /// A storage buffer of this WGSL type.
    Storage { ty: &'static str, read_only: bool },
    /// A read-only storage texture of records in RGBA32Uint texels.
    Records,
    /// A read-only storage texture of RGBA32Float texels (the map's).
    Texels,
    /// A write-only RGBA8 storage texture (the viewer's frame).
    Target,
    /// A read-only R32Uint storage texture: the camera raster's visibility
    /// target (raster.wgsl), one triangle index a texel.
    Visibility,
    /// A ray-query acceleration structure.
    AccelerationStructure,
}

/// One binding of group 0.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Binding {
    pub index: u32,
    pub name: &'static str,
    pub kind: Kind,
    /// The stages that see it: compute, but for the camera raster's vertex stage.
    pub stages: wgpu::ShaderStages,
}

const fn binding(index: u32, name: &'static str, kind: Kind) -> Binding {
    Binding {
        index,
        name,
        kind,
        stages: wgpu::ShaderStages::COMPUTE,
    }
}

// -- The lighting kernel (and, for the tracer's part, the trace kernel). --

/// The frame's parameters, one 256-byte block a dispatch.
pub const PARAMS: Binding = binding(
    0,
    "params",
    Kind::Uniform {
        ty: "Params",
        size: size_of::<GpuParams>() as u64,
        dynamic_offset: true,
    },
);
/// The BVH's nodes (`abi::node_texels`).
pub const NODES: Binding = binding(1, "nodes", Kind::Records);
/// The triangles in BVH order (`abi::triangle_texels`).
pub const TRIANGLES: Binding = binding(2, "triangles", Kind::Records);
/// Each triangle's shading attributes (`abi::shading_texels`).
pub const SHADING: Binding = binding(3, "shading", Kind::Records);
/// The materials (`abi::material_texels`).
pub const MATERIALS: Binding = binding(4, "materials", Kind::Records);
/// The glTF textures: headers, then packed RGBA8 texels (`pack::PreparedScene`).
pub const TEXTURES: Binding = binding(
    5,
    "textures",
    Kind::Storage {
        ty: "array<u32>",
        read_only: true,
    },
);
/// The map's sampling tables (`pack::PackedEnvironment`).
pub const ENV_TABLES: Binding = binding(
    6,
    "env",
    Kind::Storage {
        ty: "array<f32>",
        read_only: true,
    },
);
/// The lights, or the strata's regions (`pack::pack_lights`, `PackedStrata`).
pub const LIGHTS: Binding = binding(
    7,
    "lights",
    Kind::Storage {
        ty: "array<Light>",
        read_only: true,
    },
);
/// The frame's sums and ray counter: the one binding the kernels write.
pub const ACCUMULATOR: Binding = binding(
    8,
    "accumulator",
    Kind::Storage {
        ty: "Accumulator",
        read_only: false,
    },
);
/// Stratified mode's alias tables per region (`pack::PackedStrata`).
pub const STRATA: Binding = binding(
    9,
    "strata",
    Kind::Storage {
        ty: "array<f32>",
        read_only: true,
    },
);
/// The lights' cumulative shares of the energy (`mass`), one more entry
/// than lights, the last 1 (`pack::light_cdf`): the energy allocation
/// draws from it.
pub const LIGHT_CDF: Binding = binding(
    12,
    "light_cdf",
    Kind::Storage {
        ty: "array<f32>",
        read_only: true,
    },
);
/// The driver's acceleration structure (ray-query tracer only).
pub const ACCEL: Binding = binding(10, "scene_accel", Kind::AccelerationStructure);
/// The map's texels, RGBA f32.
pub const ENV_TEXELS: Binding = binding(11, "env_texels", Kind::Texels);

/// Engine mode's rig: the sun, the SH coefficients, the prefiltered cube
/// map and the DFG table (`engine::EngineRig`, engine.wgsl).
pub const ENGINE: Binding = binding(
    13,
    "engine",
    Kind::Storage {
        ty: "array<vec4f>",
        read_only: true,
    },
);

/// What the camera raster saw (raster.wgsl): the triangle of each camera
/// sample of the block being rendered (`renderer::raster`).
pub const VISIBILITY: Binding = binding(14, "visibility", Kind::Visibility);

/// The lighting kernel's bindings with our BVH; [`ACCEL`] joins them for
/// ray queries ([`with_tracer`]).
pub const LIGHTING: &[Binding] = &[
    PARAMS,
    NODES,
    TRIANGLES,
    SHADING,
    MATERIALS,
    TEXTURES,
    ENV_TABLES,
    LIGHTS,
    ACCUMULATOR,
    STRATA,
    ENV_TEXELS,
    LIGHT_CDF,
    ENGINE,
    VISIBILITY,
];

// -- The camera raster (raster.wgsl): a render pipeline's vertex stage. --

pub const RASTER_PARAMS: Binding = Binding {
    stages: wgpu::ShaderStages::VERTEX,
    ..binding(
        0,
        "raster",
        Kind::Uniform {
            ty: "RasterParams",
            size: size_of::<GpuRasterParams>() as u64,
            dynamic_offset: true,
        },
    )
};
pub const RASTER: &[Binding] = &[RASTER_PARAMS];

// -- The prefilter kernel (prefilter.wgsl): the engine rig's cube map. --

pub const PREFILTER_PARAMS: Binding = binding(
    0,
    "prefilter_params",
    Kind::Uniform {
        ty: "PrefilterParams",
        size: size_of::<GpuPrefilterParams>() as u64,
        dynamic_offset: false,
    },
);
/// The engine rig's buffer, written at the cube's place.
pub const CUBE_OUT: Binding = binding(
    1,
    "cube_out",
    Kind::Storage {
        ty: "array<vec4f>",
        read_only: false,
    },
);
/// The prefilter kernel reads the residual map as the lighting kernel reads its map.
pub const PREFILTER: &[Binding] = &[PREFILTER_PARAMS, CUBE_OUT, ENV_TEXELS];

// -- The trace kernel (trace.wgsl): rays in, hits out. --

pub const TRACE_PARAMS: Binding = binding(
    0,
    "trace_params",
    Kind::Uniform {
        ty: "TraceParams",
        size: size_of::<GpuTraceParams>() as u64,
        dynamic_offset: false,
    },
);
pub const RAYS: Binding = binding(
    3,
    "rays",
    Kind::Storage {
        ty: "array<TraceRay>",
        read_only: true,
    },
);
pub const HITS: Binding = binding(
    4,
    "hits",
    Kind::Storage {
        ty: "array<Hit>",
        read_only: false,
    },
);
/// The trace kernel's bindings with our BVH; [`ACCEL`] joins them for ray queries.
pub const TRACE: &[Binding] = &[TRACE_PARAMS, NODES, TRIANGLES, RAYS, HITS];

// -- The display kernels (display.wgsl). --

pub const DISPLAY_PARAMS: Binding = binding(
    0,
    "display_params",
    Kind::Uniform {
        ty: "DisplayParams",
        size: size_of::<GpuDisplayParams>() as u64,
        dynamic_offset: false,
    },
);
/// The frame shown (an accumulator, read as sums).
pub const SUMS: Binding = binding(
    1,
    "sums",
    Kind::Storage {
        ty: "AccumulatorView",
        read_only: true,
    },
);
pub const OUTPUT: Binding = binding(2, "output", Kind::Target);
/// The difference view's second frame.
pub const SUMS_B: Binding = binding(
    3,
    "sums_b",
    Kind::Storage {
        ty: "AccumulatorView",
        read_only: true,
    },
);
pub const DISPLAY: &[Binding] = &[DISPLAY_PARAMS, SUMS, OUTPUT, SUMS_B];

/// `set` as a kernel built for ray queries (`ray_queries`) binds it: with
/// [`ACCEL`] when it traces with them.
pub fn with_tracer(set: &[Binding], ray_queries: bool) -> Vec<Binding> {
    let mut all = set.to_vec();
    if ray_queries && set.contains(&NODES) {
        all.push(ACCEL);
    }
    all
}

/// How many bindings of `set` are storage buffers, and how many storage textures.
pub fn storage_counts(set: &[Binding]) -> (u32, u32) {
    let buffers = set
        .iter()
        .filter(|b| matches!(b.kind, Kind::Storage { .. }))
        .count();
    let textures = set
        .iter()
        .filter(|b| {
            matches!(
                b.kind,
                Kind::Records | Kind::Texels | Kind::Target | Kind::Visibility
            )
        })
        .count();
    (buffers as u32, textures as u32)
}

impl Binding {
    /// The WGSL declaration, `@group(0) @binding(i) var... name: type;`.
    pub fn wgsl(&self) -> String {
        let (space, ty) = match self.kind {
            Kind::Uniform { ty, .. } => ("<uniform>", ty),
            Kind::Storage {
                ty,
                read_only: true,
            } => ("<storage, read>", ty),
            Kind::Storage {
                ty,
                read_only: false,
            } => ("<storage, read_write>", ty),
            Kind::Records => ("", "texture_storage_2d<rgba32uint, read>"),
            Kind::Texels => ("", "texture_storage_2d<rgba32float, read>"),
            Kind::Target => ("", "texture_storage_2d<rgba8unorm, write>"),
            Kind::Visibility => ("", "texture_storage_2d<r32uint, read>"),
            Kind::AccelerationStructure => ("", "acceleration_structure"),
        };
        format!(
            "@group(0) @binding({}) var{space} {}: {ty};\n",
            self.index, self.name
        )
    }

    /// The bind group layout entry (for its stages).
    pub fn layout_entry(&self) -> wgpu::BindGroupLayoutEntry {
        let storage_texture = |access, format| wgpu::BindingType::StorageTexture {
            access,
            format,
            view_dimension: wgpu::TextureViewDimension::D2,
        };
        let ty = match self.kind {
            Kind::Uniform {
                size,
                dynamic_offset,
                ..
            } => wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: dynamic_offset,
                min_binding_size: wgpu::BufferSize::new(size),
            },
            Kind::Storage { read_only, .. } => wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Storage { read_only },
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            Kind::Records => storage_texture(
                wgpu::StorageTextureAccess::ReadOnly,
                wgpu::TextureFormat::Rgba32Uint,
            ),
            Kind::Texels => storage_texture(
                wgpu::StorageTextureAccess::ReadOnly,
                wgpu::TextureFormat::Rgba32Float,
            ),
            Kind::Target => storage_texture(
                wgpu::StorageTextureAccess::WriteOnly,
                wgpu::TextureFormat::Rgba8Unorm,
            ),
            Kind::Visibility => storage_texture(
                wgpu::StorageTextureAccess::ReadOnly,
                wgpu::TextureFormat::R32Uint,
            ),
            Kind::AccelerationStructure => wgpu::BindingType::AccelerationStructure {
                vertex_return: false,
            },
        };
        wgpu::BindGroupLayoutEntry {
            binding: self.index,
            visibility: self.stages,
            ty,
            count: None,
        }
    }
}

/// The layout entries of a set of bindings.
pub fn layout_entries(set: &[Binding]) -> Vec<wgpu::BindGroupLayoutEntry> {
    set.iter().map(Binding::layout_entry).collect()
}

/// The WGSL declarations of a set of bindings.
pub fn wgsl_declarations(set: &[Binding]) -> String {
    let mut s = String::from("// Bindings (mediancut_gpu::abi::bindings).\n");
    for b in set {
        s.push_str(&b.wgsl());
    }
    s
}
