//! The constants that Rust and WGSL share, defined here once: the WGSL
//! source of every kernel begins with [`wgsl_prelude`], which declares each
//! of them with the value it has here, so that neither side can drift.

/// "None" for an index: a miss in a `Hit`, a material without a texture,
/// the empty tree's root.
pub const NO_HIT: u32 = u32::MAX;

/// A camera raster's visibility texel where an alpha-tested or blended
/// triangle stands in front of every opaque one (raster.wgsl): the
/// camera ray is traced.
pub const RASTER_ALPHA: u32 = u32::MAX - 1;

/// Invocations along x of every compute kernel's workgroup (`@workgroup_size`);
/// x >= 8 keeps lavapipe on Mesa 22.3 finishing (4x2 and 4x4 never did).
pub const WORKGROUP_SIZE: u32 = 64;

/// The largest image side the renderer accepts (the row permutation of
/// `pixel_index` keeps its product below 2^32 up to this).
pub const MAX_IMAGE_SIDE: u32 = 16384;

/// Texels a row of the node texture, two a node ([`super::node_texels`]).
/// The kernels read nodes, triangles, shading attributes, materials and the
/// map's texels from read-only storage textures rather than storage buffers:
/// lavapipe loads a texel for each lane with one 16-byte load, where it
/// loads a storage buffer word by word and lane by lane, each load with its
/// own bounds and mask test (docs/performance.md).
pub const NODE_ROW_TEXELS: u32 = 4096;
/// Triangles a row of the triangle texture, three texels each.
pub const TRIANGLE_ROW: u32 = 1024;
/// Shading records a row of the shading texture.
pub const SHADING_ROW: u32 = 512;
/// Texels a shading record takes (`GpuShading`, 176 bytes).
pub const SHADING_TEXELS: u32 = 11;
/// Materials a row of the material texture.
pub const MATERIAL_ROW: u32 = 512;
/// Texels a material takes (`GpuMaterial`, 80 bytes).
pub const MATERIAL_TEXELS: u32 = 6;

/// Words of a glTF texture's header in the texture set: texel offset,
/// width, height, wraps, its KHR_texture_transform (six f32, row-major
/// 2x3), and its mip level count (the levels' texels follow each other from
/// the offset).
pub const TEXTURE_HEADER_WORDS: u32 = 11;
/// The bit of a texture's wrap word that marks linear (not sRGB) texels.
pub const LINEAR_TEXTURE_BIT: u32 = 31;

/// `Params::surface_tests`: a material with alpha MASK or BLEND is in use,
/// so every ray's hits are shown to `accept_hit`.
pub const SURFACE_TESTS_ALPHA: u32 = 1;
/// `Params::surface_tests`: a single-sided material is in use, so camera
/// rays' hits are shown to `accept_hit`.
pub const SURFACE_TESTS_SIDES: u32 = 2;

/// `Material::alpha_mode`.
pub const ALPHA_OPAQUE: u32 = 0;
pub const ALPHA_MASK: u32 = 1;
pub const ALPHA_BLEND: u32 = 2;

/// `Material::model`: Lambertian `baseColor / pi` (also `--clay`).
pub const MODEL_LAMBERTIAN: u32 = 0;
/// `Material::model`: the glTF metallic-roughness BRDF.
pub const MODEL_METALLIC_ROUGHNESS: u32 = 1;

/// The lighting kernel's `LIGHTING` override, one value a [`crate::Mode`].
pub const LIGHTING_MEDIAN_CUT: u32 = 0;
pub const LIGHTING_ENVIRONMENT: u32 = 1;
pub const LIGHTING_STRATIFIED: u32 = 2;
pub const LIGHTING_ENGINE: u32 = 3;

/// Where the engine rig's SH coefficients start in `engine` (engine.wgsl),
/// after the sun's two texels and the layout's one; the header ends nine
/// later.
pub const ENGINE_SH: u32 = 3;
pub const ENGINE_HEADER_TEXELS: u32 = ENGINE_SH + 9;

/// Every shared constant by its WGSL name.
pub const SHARED: &[(&str, u32)] = &[
    ("NO_HIT", NO_HIT),
    ("RASTER_ALPHA", RASTER_ALPHA),
    ("WORKGROUP_SIZE", WORKGROUP_SIZE),
    ("MAX_IMAGE_SIDE", MAX_IMAGE_SIDE),
    ("NODE_ROW_TEXELS", NODE_ROW_TEXELS),
    ("TRIANGLE_ROW", TRIANGLE_ROW),
    ("SHADING_ROW", SHADING_ROW),
    ("SHADING_TEXELS", SHADING_TEXELS),
    ("MATERIAL_ROW", MATERIAL_ROW),
    ("MATERIAL_TEXELS", MATERIAL_TEXELS),
    ("TEXTURE_HEADER_WORDS", TEXTURE_HEADER_WORDS),
    ("LINEAR_TEXTURE_BIT", LINEAR_TEXTURE_BIT),
    ("SURFACE_TESTS_ALPHA", SURFACE_TESTS_ALPHA),
    ("SURFACE_TESTS_SIDES", SURFACE_TESTS_SIDES),
    ("ALPHA_OPAQUE", ALPHA_OPAQUE),
    ("ALPHA_MASK", ALPHA_MASK),
    ("ALPHA_BLEND", ALPHA_BLEND),
    ("MODEL_LAMBERTIAN", MODEL_LAMBERTIAN),
    ("MODEL_METALLIC_ROUGHNESS", MODEL_METALLIC_ROUGHNESS),
    ("LIGHTING_MEDIAN_CUT", LIGHTING_MEDIAN_CUT),
    ("LIGHTING_ENVIRONMENT", LIGHTING_ENVIRONMENT),
    ("LIGHTING_STRATIFIED", LIGHTING_STRATIFIED),
    ("LIGHTING_ENGINE", LIGHTING_ENGINE),
    ("ENGINE_SH", ENGINE_SH),
    ("ENGINE_HEADER_TEXELS", ENGINE_HEADER_TEXELS),
];

/// The WGSL declarations of [`SHARED`] (the first part of every kernel's
/// generated prelude; the bindings follow it).
pub fn wgsl_constants() -> String {
    let mut s = String::from("// Constants shared with Rust (mediancut_gpu::abi::constants).\n");
    for (name, value) in SHARED {
        s.push_str(&format!("const {name}: u32 = {value}u;\n"));
    }
    s
}
