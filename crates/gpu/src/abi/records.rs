//! The GPU records: `#[repr(C)]` Pod structs that mirror the WGSL structs
//! of `shaders/` byte for byte (vec3 + u32 packing, explicit padding). The
//! sizes are pinned here; `tests/shaders.rs` checks every size and field
//! offset against naga's reflection of the WGSL.

use bytemuck::{Pod, Zeroable};

use super::constants::{MATERIAL_TEXELS, SHADING_TEXELS};

/// `Node` in bvh.wgsl: an inner node holds its two children's boxes,
/// 8 bits per bound and axis (a wide-BVH style compression, as in Ylitie
/// et al. 2017), so that a visit loads 8 words instead of 14; a leaf holds
/// its triangle range. See [`crate::pack::pack_nodes`].
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct GpuNode {
    /// Inner node: its box's minimum corner, the origin of its children's
    /// quantized bounds.
    pub origin: [f32; 3],
    /// Bits 0-23: the biased exponents of the quantization step on x, y, z
    /// (step = 2^(e - 127), an f32 with only those exponent bits); bits
    /// 24-31: the leaf's triangle count, 0 for an inner node.
    pub scale: u32,
    /// Inner node: the children's bounds in steps from `origin`, one byte
    /// each: first child's min x, y, z, max x, y, z, then the second's,
    /// little-endian in three words.
    pub boxes: [u32; 3],
    /// Inner node: the first child (the second follows it); leaf: the first
    /// triangle; `u32::MAX` for the empty tree's root.
    pub first: u32,
}

/// `Triangle` in geometry.wgsl: a vertex and the two edges from it.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct GpuTriangle {
    pub v0: [f32; 3],
    pub material: u32,
    pub e1: [f32; 3],
    pub _pad1: u32,
    pub e2: [f32; 3],
    pub _pad2: u32,
}

impl GpuTriangle {
    /// The GPU form of a triangle: edges computed exactly as the CPU
    /// traversal computes them, so both intersect the same numbers.
    pub fn new(p: &mediancut_core::bvh::TrianglePositions, material: u32) -> Self {
        GpuTriangle {
            v0: p[0].to_array(),
            material,
            e1: (p[1] - p[0]).to_array(),
            _pad1: 0,
            e2: (p[2] - p[0]).to_array(),
            _pad2: 0,
        }
    }
}

/// `Shading` in materials.wgsl.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct GpuShading {
    pub n0: [f32; 3],
    pub flat_shaded: u32,
    pub n1: [f32; 3],
    /// 1 when the triangle has vertex colours (`c0`..`c2`).
    pub colored: u32,
    pub n2: [f32; 3],
    pub _pad1: u32,
    pub uv0: [f32; 2],
    pub uv1: [f32; 2],
    pub uv2: [f32; 2],
    pub _pad2: [f32; 2],
    /// Tangents (w: the bitangent's sign), all zero for none.
    pub t0: [f32; 4],
    pub t1: [f32; 4],
    pub t2: [f32; 4],
    /// Vertex colours (COLOR_0, linear RGBA), read only where `colored`.
    pub c0: [f32; 4],
    pub c1: [f32; 4],
    pub c2: [f32; 4],
}

/// `Material` in materials.wgsl.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct GpuMaterial {
    pub base_color: [f32; 4],
    pub texture: u32,
    /// 0: Lambertian `baseColor / pi`; 1: glTF metallic-roughness.
    pub model: u32,
    pub metallic: f32,
    pub roughness: f32,
    /// The metallic-roughness texture (B = metallic, G = roughness), `u32::MAX` for none.
    pub metallic_roughness_texture: u32,
    /// The emissive texture, `u32::MAX` for none.
    pub emissive_texture: u32,
    /// The normal texture (linear), `u32::MAX` for none, and its scale.
    pub normal_texture: u32,
    pub normal_scale: f32,
    /// Emitted radiance (linear RGB), and a pad.
    pub emissive: [f32; 4],
    /// 0 opaque, 1 mask (at `alpha_cutoff`), 2 blend (stochastic opacity).
    pub alpha_mode: u32,
    pub alpha_cutoff: f32,
    /// 0: camera rays pass through its back faces.
    pub double_sided: u32,
    pub _pad: u32,
    /// The dielectric's Fresnel at normal incidence (KHR_materials_ior and
    /// _specular's `f0`, RGB) and the specular layer's weight
    /// (`specularFactor`).
    pub dielectric: [f32; 4],
}

/// `Light` in lights.wgsl.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct GpuLight {
    pub direction: [f32; 3],
    /// Stratified mode: where the region's alias tables start in `strata`.
    pub tables: u32,
    pub irradiance: [f32; 3],
    /// The light's share of the energy, the odds with which the energy
    /// allocation draws it: for median cut its irradiance's luminance over
    /// all lights'; for stratified mode the region's share of the map's
    /// sampling weight.
    pub mass: f32,
    /// The region, `[x0, y0, x1, y1]`: in sampling cells from
    /// `PackedStrata` (what stratified mode reads), in map texels from
    /// `pack_lights` (median cut, which does not read it).
    pub region: [u32; 4],
    /// Stratified mode: the region's first moment, `integral of L(w) w
    /// dOmega` over the texels it draws from, in map space, one row a
    /// channel (R, G, B; w unused), a copy's part as for `irradiance`:
    /// the expectation of a draw's `L w / pdf`, the control variate's
    /// (stratified.wgsl). Zero for median cut.
    pub moment: [[f32; 4]; 3],
    /// Stratified mode: a cone in map space that holds the region, its
    /// axis (xyz) and the sine of its half-angle (w), or w = 2 where the
    /// cone would be wider than a hemisphere: a surface with map-space
    /// normal n has the whole region below its horizon where
    /// `n . axis <= -w` (`PackedStrata::new`). For median cut `[0, 0, 0,
    /// 2]`, a cone that skips nothing.
    pub cone: [f32; 4],
}

/// `Params` in frame.wgsl: one per dispatch.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct GpuParams {
    pub eye: [f32; 3],
    pub width: u32,
    pub right: [f32; 3],
    pub height: u32,
    pub up: [f32; 3],
    pub row_offset: u32,
    pub forward: [f32; 3],
    pub first_sample: u32,
    pub world_from_map_x: [f32; 4],
    pub world_from_map_y: [f32; 4],
    pub world_from_map_z: [f32; 4],
    pub env_width: u32,
    pub env_height: u32,
    pub light_count: u32,
    pub rows: u32,
    pub env_scale: f32,
    pub env_integral: f32,
    pub ray_epsilon: f32,
    pub samples: u32,
    pub seed: u32,
    pub light_offset: u32,
    pub light_end: u32,
    pub light_interleave: u32,
    /// A struct member of a uniform block: 16-byte aligned.
    pub env_layout: GpuEnvLayout,
    /// Environment and stratified mode: 1 adds BRDF sampling, combined by MIS.
    pub mis: u32,
    /// The side of the map's sampling cells, in texels.
    pub env_cell: u32,
    /// Which looks at each hit some material needs: 1 alpha (every ray),
    /// 2 single-sided (camera rays); see `abi::SURFACE_TESTS_*`.
    pub surface_tests: u32,
    /// Median cut: 1 takes the specular lobe from BRDF samples of the map
    /// (the lights then light the diffuse lobe only).
    pub specular_map: u32,
    /// This dispatch's row permutation (plan::row_stride): invocation row r
    /// shades row row_offset + (r x row_stride) mod rows.
    pub row_stride: u32,
    /// A camera ray's cone width per unit distance, for texture filtering:
    /// a pixel's angle.
    pub texture_cone: f32,
    /// Median cut and stratified: the draw slots of the energy allocation
    /// (lights.wgsl, `draw_light`), 0 for one light a slot.
    pub light_draws: u32,
    /// Environment mode with MIS: the integral of the weights of the
    /// tables at `mis_layout`.
    pub mis_integral: f32,
    /// Environment mode with MIS: where the tables of the distribution it
    /// draws from start (the compensated one's, or `env_layout`).
    pub mis_layout: GpuEnvLayout,
    /// Camera rays by rasterization (raster.wgsl): the block's offset of
    /// every sample point within its cell, in cells.
    pub raster_jitter: [f32; 2],
    /// Camera rays by rasterization: the cells a pixel has along each
    /// side (the block holds its square); 0 traces the camera rays.
    pub raster_side: u32,
    /// Stratified mode: 1 adds the unshadowed control variate to each
    /// region's draw (stratified.wgsl).
    pub control_variate: u32,
}

/// `PrefilterParams` in prefilter.wgsl: one mip of the engine rig's cube.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct GpuPrefilterParams {
    /// The face's side in texels.
    pub size: u32,
    /// Where the mip starts in the engine buffer, in vec4 texels.
    pub offset: u32,
    /// GGX samples a texel.
    pub samples: u32,
    /// GGX alpha; 0 for the mirror mip.
    pub alpha: f32,
    pub env_width: u32,
    pub env_height: u32,
    pub _pad0: u32,
    pub _pad1: u32,
}

/// `EnvLayout` in envmap.wgsl: where the sampling tables start in the
/// environment array, in f32 elements (see [`crate::pack::PackedEnvironment`]).
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq, Eq)]
pub struct GpuEnvLayout {
    /// The alias table over rows (H entries of two elements: the threshold,
    /// and the alias as an f32 value), drawn by row weight.
    pub marginal_alias: u32,
    /// One alias table per row (H x W entries of two elements), drawn by
    /// the cells' weights within the row.
    pub conditional_alias: u32,
    /// The cells' weights (H x W entries), the density's numerator.
    pub conditional_func: u32,
    pub _pad0: u32,
}

/// `RasterParams` in raster.wgsl: one a block of camera samples.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct GpuRasterParams {
    pub eye: [f32; 3],
    pub near: f32,
    pub right: [f32; 3],
    pub _pad0: f32,
    pub up: [f32; 3],
    pub _pad1: f32,
    pub forward: [f32; 3],
    pub _pad2: f32,
    pub shift: [f32; 2],
    pub _pad3: [f32; 2],
}

/// `TraceParams` in trace.wgsl.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct GpuTraceParams {
    pub ray_count: u32,
    pub any_hit: u32,
    pub _pad: [u32; 2],
}

/// `TraceRay` in trace.wgsl.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct GpuRay {
    pub origin: [f32; 3],
    pub t_min: f32,
    pub direction: [f32; 3],
    pub t_max: f32,
}

/// `Hit` in geometry.wgsl.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct GpuHit {
    pub t: f32,
    pub triangle: u32,
    pub b1: f32,
    pub b2: f32,
}

/// `DisplayParams` in display.wgsl.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct GpuDisplayParams {
    pub width: u32,
    pub height: u32,
    pub samples: u32,
    pub rows_ahead: u32,
    pub scale: f32,
    pub samples_b: u32,
    pub rows_ahead_b: u32,
    pub _pad0: u32,
}

/// Bytes before `pixels` in `Accumulator` (frame.wgsl): four ray-count words.
pub const ACCUMULATOR_HEADER_BYTES: u64 = 16;

const _: () = {
    assert!(size_of::<GpuNode>() == 32);
    assert!(size_of::<GpuTriangle>() == 48);
    assert!(size_of::<GpuShading>() == 16 * SHADING_TEXELS as usize);
    assert!(size_of::<GpuMaterial>() == 16 * MATERIAL_TEXELS as usize);
    assert!(size_of::<GpuMaterial>() == 96);
    assert!(size_of::<GpuLight>() == 112);
    assert!(size_of::<GpuParams>() == 240);
    assert!(size_of::<GpuEnvLayout>() == 16);
    assert!(size_of::<GpuPrefilterParams>() == 32);
    assert!(size_of::<GpuTraceParams>() == 16);
    assert!(size_of::<GpuRasterParams>() == 80);
    assert!(size_of::<GpuRay>() == 32);
    assert!(size_of::<GpuHit>() == 16);
    assert!(size_of::<GpuDisplayParams>() == 32);
};

/// A mirrored struct: WGSL name, Rust size, and each field's name and Rust offset.
pub type StructLayout = (&'static str, usize, Vec<(&'static str, usize)>);

/// Every mirrored struct, for the reflection test.
pub fn mirrored_structs() -> Vec<StructLayout> {
    use std::mem::offset_of;
    macro_rules! fields {
        ($t:ty; $($f:ident),*) => { vec![$((stringify!($f), offset_of!($t, $f))),*] };
    }
    vec![
        (
            "Node",
            size_of::<GpuNode>(),
            fields!(GpuNode; origin, scale, boxes, first),
        ),
        (
            "Triangle",
            size_of::<GpuTriangle>(),
            fields!(GpuTriangle; v0, material, e1, _pad1, e2, _pad2),
        ),
        (
            "Shading",
            size_of::<GpuShading>(),
            fields!(GpuShading; n0, flat_shaded, n1, colored, n2, _pad1, uv0, uv1, uv2, _pad2, t0, t1, t2, c0, c1, c2),
        ),
        (
            "Material",
            size_of::<GpuMaterial>(),
            fields!(GpuMaterial; base_color, texture, model, metallic, roughness, metallic_roughness_texture, emissive_texture, normal_texture, normal_scale, emissive, alpha_mode, alpha_cutoff, double_sided, dielectric),
        ),
        (
            "Light",
            size_of::<GpuLight>(),
            fields!(GpuLight; direction, tables, irradiance, mass, region, moment, cone),
        ),
        (
            "Params",
            size_of::<GpuParams>(),
            fields!(GpuParams; eye, width, right, height, up, row_offset, forward, first_sample,
                world_from_map_x, world_from_map_y, world_from_map_z, env_width, env_height,
                light_count, rows, env_scale, env_integral, ray_epsilon, samples, seed, light_offset,
                light_end, light_interleave, env_layout, mis, env_cell, surface_tests, specular_map,
                row_stride, texture_cone, light_draws, mis_integral, mis_layout, raster_jitter,
                raster_side),
        ),
        (
            "RasterParams",
            size_of::<GpuRasterParams>(),
            fields!(GpuRasterParams; eye, near, right, up, forward, shift),
        ),
        (
            "PrefilterParams",
            size_of::<GpuPrefilterParams>(),
            fields!(GpuPrefilterParams; size, offset, samples, alpha, env_width, env_height, _pad0, _pad1),
        ),
        (
            "EnvLayout",
            size_of::<GpuEnvLayout>(),
            fields!(GpuEnvLayout; marginal_alias, conditional_alias, conditional_func, _pad0),
        ),
        (
            "TraceParams",
            size_of::<GpuTraceParams>(),
            fields!(GpuTraceParams; ray_count, any_hit),
        ),
        (
            "TraceRay",
            size_of::<GpuRay>(),
            fields!(GpuRay; origin, t_min, direction, t_max),
        ),
        (
            "Hit",
            size_of::<GpuHit>(),
            fields!(GpuHit; t, triangle, b1, b2),
        ),
        (
            "DisplayParams",
            size_of::<GpuDisplayParams>(),
            fields!(GpuDisplayParams; width, height, samples, rows_ahead, scale, samples_b, rows_ahead_b, _pad0),
        ),
    ]
}
