//! GPU data layouts: `#[repr(C)]` Pod structs that mirror the WGSL structs
//! of `shaders/` byte for byte (vec3 + u32 packing, explicit padding). The
//! sizes are pinned here; `tests/shaders.rs` checks every size and field
//! offset against naga's reflection of the WGSL.

use bytemuck::{Pod, Zeroable};

/// `Node` in common.wgsl: an inner node holds its two children's boxes,
/// 8 bits per bound and axis (a wide-BVH style compression, as in Ylitie
/// et al. 2017), so that a visit loads 8 words instead of 14; a leaf holds
/// its triangle range. See [`pack_nodes`].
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

/// The GPU form of a BVH (`mediancut_core::bvh`, whose node order it keeps):
/// each inner node's children's boxes quantized outward, on a grid of a
/// power-of-two step per axis spanning the node's own box, so that every
/// decoded box (computed as the shader does, origin + q x step, exact but
/// for one rounding) contains the exact one. Rays then find the same hits
/// as with the exact boxes (but for ties between triangles at exactly the
/// same distance); they may visit a few more nodes.
///
/// # Panics
/// On a leaf of 256 triangles or more (the builder makes at most 4), or,
/// in debug builds, a child outside its parent's box.
pub fn pack_nodes(nodes: &[mediancut_core::bvh::Node]) -> Vec<GpuNode> {
    nodes
        .iter()
        .map(|n| {
            assert!(n.count < 256, "a leaf of {} triangles", n.count);
            if n.count > 0 || n.first == u32::MAX {
                return GpuNode {
                    origin: [0.0; 3],
                    scale: n.count << 24,
                    boxes: [0; 3],
                    first: n.first,
                };
            }
            let children = [&nodes[n.first as usize], &nodes[n.first as usize + 1]];
            let mut scale = 0;
            let mut bytes = [0u8; 12];
            for axis in 0..3 {
                let origin = n.min[axis];
                let exponent = step_exponent(origin, n.max[axis]);
                let step = quantization_step(exponent);
                let decoded = |q: u32| origin + q as f32 * step;
                scale |= exponent << (8 * axis);
                for (c, child) in children.iter().enumerate() {
                    let (lo, hi) = (child.min[axis], child.max[axis]);
                    debug_assert!(
                        lo >= n.min[axis] && hi <= n.max[axis],
                        "a child outside its parent"
                    );
                    let mut q_lo = ((lo - origin) / step).floor().clamp(0.0, 255.0) as u32;
                    while q_lo > 0 && decoded(q_lo) > lo {
                        q_lo -= 1;
                    }
                    let mut q_hi = ((hi - origin) / step).ceil().clamp(0.0, 255.0) as u32;
                    while q_hi < 255 && decoded(q_hi) < hi {
                        q_hi += 1;
                    }
                    bytes[6 * c + axis] = q_lo as u8;
                    bytes[6 * c + 3 + axis] = q_hi as u8;
                }
            }
            let word = |k: usize| {
                u32::from_le_bytes([
                    bytes[4 * k],
                    bytes[4 * k + 1],
                    bytes[4 * k + 2],
                    bytes[4 * k + 3],
                ])
            };
            GpuNode {
                origin: n.min,
                scale,
                boxes: [word(0), word(1), word(2)],
                first: n.first,
            }
        })
        .collect()
}

/// Texels a row of the node texture (`NODE_ROW_TEXELS` in bvh.wgsl). The
/// kernels read the nodes and the triangles from read-only RGBA32Uint
/// storage textures rather than from storage buffers: lavapipe loads a
/// texel for each lane with one 16-byte load, where it loads a storage
/// buffer word by word and lane by lane, each load with its own bounds and
/// mask test (common.wgsl).
pub const NODE_ROW_TEXELS: u32 = 4096;
/// Triangles a row of the triangle texture (`TRIANGLE_ROW` in common.wgsl),
/// three texels each.
pub const TRIANGLE_ROW: u32 = 1024;

/// The nodes as the node texture's texels, row after row of
/// [`NODE_ROW_TEXELS`] (node `i` at texels `2i` and `2i + 1`), the last row
/// padded with zeros; and the texture's width and height.
pub fn node_texels(nodes: &[GpuNode]) -> (Vec<[u32; 4]>, u32, u32) {
    texel_rows(bytemuck::cast_slice(nodes), NODE_ROW_TEXELS)
}

/// The triangles as the triangle texture's texels, [`TRIANGLE_ROW`] to a
/// row (triangle `i` at texels `3i` .. `3i + 2`: v0 and material, e1, e2),
/// the last row padded with zeros; and the texture's width and height.
pub fn triangle_texels(triangles: &[GpuTriangle]) -> (Vec<[u32; 4]>, u32, u32) {
    texel_rows(bytemuck::cast_slice(triangles), 3 * TRIANGLE_ROW)
}

/// Shading records a row of the shading texture (`SHADING_ROW` in
/// shading.wgsl), eight texels each.
pub const SHADING_ROW: u32 = 512;
/// Materials a row of the material texture (`MATERIAL_ROW`), five texels each.
pub const MATERIAL_ROW: u32 = 512;

/// The shading records as the shading texture's texels, [`SHADING_ROW`] to
/// a row, the last row padded with zeros; and its width and height.
pub fn shading_texels(shading: &[GpuShading]) -> (Vec<[u32; 4]>, u32, u32) {
    texel_rows(bytemuck::cast_slice(shading), 8 * SHADING_ROW)
}

/// The materials as the material texture's texels, [`MATERIAL_ROW`] to a
/// row, the last row padded with zeros; and its width and height.
pub fn material_texels(materials: &[GpuMaterial]) -> (Vec<[u32; 4]>, u32, u32) {
    texel_rows(bytemuck::cast_slice(materials), 5 * MATERIAL_ROW)
}

fn texel_rows(texels: &[[u32; 4]], width: u32) -> (Vec<[u32; 4]>, u32, u32) {
    let height = (texels.len() as u32).div_ceil(width).max(1);
    let mut rows = texels.to_vec();
    rows.resize((height * width) as usize, [0; 4]);
    (rows, width, height)
}

/// The step of a biased exponent: 2^(exponent - 127), as the shader makes it
/// (child_boxes in bvh.wgsl: the exponent bits of an f32).
fn quantization_step(exponent: u32) -> f32 {
    f32::from_bits(exponent << 23)
}

/// The biased exponent of the smallest power-of-two step with which 255
/// steps from `min` reach `max` in f32 arithmetic (at least 1: a normal
/// step, which a flat axis also gets).
fn step_exponent(min: f32, max: f32) -> u32 {
    let extent = (max - min).max(0.0);
    let mut exponent = if !extent.is_finite() {
        254
    } else if extent > 0.0 {
        ((extent / 255.0).log2().ceil() as i32 + 127).clamp(1, 254) as u32
    } else {
        1
    };
    while exponent < 254 && min + 255.0 * quantization_step(exponent) < max {
        exponent += 1;
    }
    exponent
}

/// `Triangle` in common.wgsl: a vertex and the two edges from it.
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

/// `Shading` in shading.wgsl.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct GpuShading {
    pub n0: [f32; 3],
    pub flat_shaded: u32,
    pub n1: [f32; 3],
    pub _pad0: u32,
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
}

/// `Material` in shading.wgsl.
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
}

/// `Light` in shading.wgsl.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct GpuLight {
    pub direction: [f32; 3],
    /// Stratified mode: where the region's alias tables start in `strata`.
    pub tables: u32,
    pub irradiance: [f32; 3],
    /// Stratified mode: the region's share of the map's sampling weight.
    pub mass: f32,
    /// The region, `[x0, y0, x1, y1]`: in sampling cells from
    /// `PackedStrata` (what stratified mode reads), in map texels from
    /// `pack_lights` (median cut, which does not read it).
    pub region: [u32; 4],
}

/// `Params` in shading.wgsl: one per dispatch.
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
    /// Environment mode: 1 adds BRDF sampling, combined by MIS.
    pub mis: u32,
    /// The side of the map's sampling cells, in texels.
    pub env_cell: u32,
    /// Which looks at each hit some material needs: 1 alpha (every ray),
    /// 2 single-sided (camera rays); see `pack::SURFACE_TESTS_*`.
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
    pub _pad1: u32,
    pub _pad2: u32,
}

/// `EnvLayout` in shading.wgsl: where the sampling tables start in the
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

/// `Hit` in bvh.wgsl.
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

/// Bytes before `pixels` in `Accumulator` (shading.wgsl): four ray-count words.
pub const ACCUMULATOR_HEADER_BYTES: u64 = 16;

const _: () = {
    assert!(size_of::<GpuNode>() == 32);
    assert!(size_of::<GpuTriangle>() == 48);
    assert!(size_of::<GpuShading>() == 128);
    assert!(size_of::<GpuMaterial>() == 80);
    assert!(size_of::<GpuLight>() == 48);
    assert!(size_of::<GpuParams>() == 208);
    assert!(size_of::<GpuEnvLayout>() == 16);
    assert!(size_of::<GpuTraceParams>() == 16);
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
            fields!(GpuShading; n0, flat_shaded, n1, _pad0, n2, _pad1, uv0, uv1, uv2, _pad2, t0, t1, t2),
        ),
        (
            "Material",
            size_of::<GpuMaterial>(),
            fields!(GpuMaterial; base_color, texture, model, metallic, roughness, metallic_roughness_texture, emissive_texture, normal_texture, normal_scale, emissive, alpha_mode, alpha_cutoff, double_sided),
        ),
        (
            "Light",
            size_of::<GpuLight>(),
            fields!(GpuLight; direction, tables, irradiance, mass, region),
        ),
        (
            "Params",
            size_of::<GpuParams>(),
            fields!(GpuParams; eye, width, right, height, up, row_offset, forward, first_sample,
                world_from_map_x, world_from_map_y, world_from_map_z, env_width, env_height,
                light_count, rows, env_scale, env_integral, ray_epsilon, samples, seed, light_offset,
                light_end, light_interleave, env_layout, mis, env_cell, surface_tests, specular_map,
                row_stride, texture_cone, _pad1, _pad2),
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

#[cfg(test)]
mod tests {
    use super::*;
    use mediancut_core::bvh::{Bvh, Node};

    /// A node's children's boxes as the shader decodes them (child_boxes
    /// in bvh.wgsl): origin + q x step, per axis.
    fn decoded(n: &GpuNode) -> [([f32; 3], [f32; 3]); 2] {
        let bytes: Vec<u8> = n.boxes.iter().flat_map(|w| w.to_le_bytes()).collect();
        let value = |byte: usize, axis: usize| {
            let step = quantization_step((n.scale >> (8 * axis)) & 255);
            n.origin[axis] + bytes[byte] as f32 * step
        };
        let corner = |first: usize| std::array::from_fn(|axis| value(first + axis, axis));
        [(corner(0), corner(3)), (corner(6), corner(9))]
    }

    fn check(nodes: &[Node]) -> f64 {
        let packed = pack_nodes(nodes);
        assert_eq!(packed.len(), nodes.len());
        let mut growth = 0.0f64;
        let mut inner = 0;
        for (n, p) in nodes.iter().zip(&packed) {
            assert_eq!(p.first, n.first);
            assert_eq!(p.scale >> 24, n.count);
            if n.count > 0 || n.first == u32::MAX {
                continue;
            }
            inner += 1;
            for (c, (lo, hi)) in decoded(p).iter().enumerate() {
                let exact = &nodes[n.first as usize + c];
                for axis in 0..3 {
                    assert!(
                        lo[axis] <= exact.min[axis] && hi[axis] >= exact.max[axis],
                        "{lo:?}..{hi:?} must hold {exact:?}"
                    );
                    let extent = (n.max[axis] - n.min[axis]) as f64;
                    if extent > 0.0 {
                        let slack = (exact.min[axis] - lo[axis]) as f64
                            + (hi[axis] - exact.max[axis]) as f64;
                        growth = growth.max(slack / extent);
                    }
                }
            }
        }
        assert!(inner > 0);
        growth
    }

    #[test]
    fn quantized_child_boxes_hold_the_exact_ones_and_stay_tight() {
        let scene = mediancut_core::scene::default_scene();
        let growth = check(&Bvh::build(&scene.triangles).nodes);
        // Each bound moves out by less than two steps of a grid whose 255
        // steps span at most twice the parent's extent.
        assert!(
            growth < 4.0 / 255.0,
            "boxes grew by {growth} of their parent"
        );
    }

    #[test]
    fn node_texels_put_each_node_in_two_texels_of_one_row() {
        let nodes: Vec<GpuNode> = (0..NODE_ROW_TEXELS + 3)
            .map(|i| GpuNode {
                origin: [i as f32, 0.5, -1.0],
                scale: i << 8,
                boxes: [i, !i, i ^ 0x5555],
                first: u32::MAX - i,
            })
            .collect();
        let (texels, width, height) = node_texels(&nodes);
        assert_eq!(width, NODE_ROW_TEXELS);
        assert_eq!(
            height, 3,
            "4099 nodes are 8198 texels: two full rows and a padded one"
        );
        assert_eq!(texels.len(), (height * NODE_ROW_TEXELS) as usize);
        for (i, n) in nodes.iter().enumerate() {
            // As node_at in bvh.wgsl.
            let (x, y) = (
                (2 * i) % NODE_ROW_TEXELS as usize,
                (2 * i) / NODE_ROW_TEXELS as usize,
            );
            let a = texels[y * NODE_ROW_TEXELS as usize + x];
            let b = texels[y * NODE_ROW_TEXELS as usize + x + 1];
            let decoded = GpuNode {
                origin: [a[0], a[1], a[2]].map(f32::from_bits),
                scale: a[3],
                boxes: [b[0], b[1], b[2]],
                first: b[3],
            };
            assert_eq!(&decoded, n, "node {i}");
        }
        assert!(texels[2 * nodes.len()..].iter().all(|t| *t == [0; 4]));
        assert_eq!(node_texels(&[]).2, 1, "an empty tree still makes a texture");
    }

    #[test]
    fn triangle_texels_put_each_triangle_in_three_texels_of_one_row() {
        let triangles: Vec<GpuTriangle> = (0..TRIANGLE_ROW + 5)
            .map(|i| GpuTriangle {
                v0: [i as f32, -2.0, 0.25],
                material: i % 7,
                e1: [1.0, i as f32 * 0.5, 0.0],
                _pad1: 0,
                e2: [0.0, 3.0, -(i as f32)],
                _pad2: 0,
            })
            .collect();
        let (texels, width, height) = triangle_texels(&triangles);
        assert_eq!((width, height), (3 * TRIANGLE_ROW, 2));
        for (i, t) in triangles.iter().enumerate() {
            // As triangle_at in common.wgsl.
            let row = TRIANGLE_ROW as usize;
            let first = (i / row) * width as usize + 3 * (i % row);
            let [a, b, c] = [0, 1, 2].map(|k| texels[first + k]);
            let f = |t: [u32; 4]| [t[0], t[1], t[2]].map(f32::from_bits);
            let decoded = GpuTriangle {
                v0: f(a),
                material: a[3],
                e1: f(b),
                _pad1: b[3],
                e2: f(c),
                _pad2: c[3],
            };
            assert_eq!(&decoded, t, "triangle {i}");
        }
        assert!(texels[3 * triangles.len()..].iter().all(|t| *t == [0; 4]));
    }

    /// Record `i` of `stride` texels in rows of `per_row` records, as
    /// shading_at and material_at (shading.wgsl) address it.
    fn record(texels: &[[u32; 4]], width: u32, per_row: u32, stride: u32, i: u32) -> Vec<u32> {
        let first = (i / per_row) * width + stride * (i % per_row);
        (first..first + stride)
            .flat_map(|t| texels[t as usize])
            .collect()
    }

    #[test]
    fn shading_and_material_texels_keep_each_record_whole_in_one_row() {
        let shading: Vec<GpuShading> = (0..SHADING_ROW + 3)
            .map(|i| {
                let f = i as f32;
                GpuShading {
                    n0: [f, 0.5, -1.0],
                    flat_shaded: i % 2,
                    n1: [0.0, f, 2.0],
                    _pad0: 0,
                    n2: [1.0, 1.0, f],
                    _pad1: 0,
                    uv0: [f, 0.25],
                    uv1: [0.75, f],
                    uv2: [f * 0.5, 1.0],
                    _pad2: [0.0; 2],
                    t0: [1.0, 0.0, 0.0, f],
                    t1: [0.0, 1.0, f, -1.0],
                    t2: [f, 0.0, 1.0, 1.0],
                }
            })
            .collect();
        let (texels, width, height) = shading_texels(&shading);
        assert_eq!((width, height), (8 * SHADING_ROW, 2));
        for (i, s) in shading.iter().enumerate() {
            let words = record(&texels, width, SHADING_ROW, 8, i as u32);
            assert_eq!(
                words,
                bytemuck::cast_slice::<_, u32>(std::slice::from_ref(s)),
                "shading {i}"
            );
        }
        let materials: Vec<GpuMaterial> = (0..MATERIAL_ROW + 2)
            .map(|i| GpuMaterial {
                base_color: [i as f32, 0.5, 0.25, 1.0],
                texture: i,
                model: i % 2,
                metallic: 0.125,
                roughness: i as f32 / 1000.0,
                metallic_roughness_texture: u32::MAX - i,
                emissive_texture: 7,
                normal_texture: i ^ 3,
                normal_scale: 0.5,
                emissive: [0.0, i as f32, 2.0, 0.0],
                alpha_mode: i % 3,
                alpha_cutoff: 0.5,
                double_sided: 1,
                _pad: 0,
            })
            .collect();
        let (texels, width, height) = material_texels(&materials);
        assert_eq!((width, height), (5 * MATERIAL_ROW, 2));
        for (i, m) in materials.iter().enumerate() {
            let words = record(&texels, width, MATERIAL_ROW, 5, i as u32);
            assert_eq!(
                words,
                bytemuck::cast_slice::<_, u32>(std::slice::from_ref(m)),
                "material {i}"
            );
        }
    }

    #[test]
    fn quantization_survives_extreme_and_flat_boxes() {
        let node = |min: [f32; 3], max: [f32; 3], count, first| Node {
            min,
            count,
            max,
            first,
        };
        for (lo, hi) in [
            (-1e30f32, 1e30f32),
            (1e6, 1e6 + 1.0),
            (-3.0, -3.0),
            (0.0, 1e-30),
            (12345.678, 12345.679),
        ] {
            let mid = lo + (hi - lo) * 0.37;
            let nodes = [
                node([lo, 0.0, lo], [hi, 0.0, hi], 0, 1),
                node([lo, 0.0, lo], [mid, 0.0, hi], 1, 0),
                node([mid, 0.0, lo], [hi, 0.0, mid], 1, 1),
            ];
            check(&nodes);
        }
    }
}
