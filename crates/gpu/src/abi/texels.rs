//! The record textures' texel layout: each kind of record (nodes,
//! triangles, shading attributes, materials) as rows of RGBA32Uint texels,
//! a whole number of records to a row, as the WGSL `*_at` functions
//! address them (`node_at` in bvh.wgsl, `triangle_at` in scene.wgsl,
//! `shading_at` and `material_at` in surface.wgsl).

use super::constants::{
    MATERIAL_ROW, MATERIAL_TEXELS, NODE_ROW_TEXELS, SHADING_ROW, SHADING_TEXELS, TRIANGLE_ROW,
};
use super::records::{GpuMaterial, GpuNode, GpuShading, GpuTriangle};

/// The widest row of any record texture: the side a device's textures
/// must allow.
pub const WIDEST_ROW_TEXELS: u32 = max(
    max(NODE_ROW_TEXELS, 3 * TRIANGLE_ROW),
    max(SHADING_TEXELS * SHADING_ROW, MATERIAL_TEXELS * MATERIAL_ROW),
);

const fn max(a: u32, b: u32) -> u32 {
    if a > b { a } else { b }
}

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

/// The shading records as the shading texture's texels, [`SHADING_ROW`] to
/// a row, the last row padded with zeros; and its width and height.
pub fn shading_texels(shading: &[GpuShading]) -> (Vec<[u32; 4]>, u32, u32) {
    texel_rows(bytemuck::cast_slice(shading), SHADING_TEXELS * SHADING_ROW)
}

/// The materials as the material texture's texels, [`MATERIAL_ROW`] to a
/// row, the last row padded with zeros; and its width and height.
pub fn material_texels(materials: &[GpuMaterial]) -> (Vec<[u32; 4]>, u32, u32) {
    texel_rows(
        bytemuck::cast_slice(materials),
        MATERIAL_TEXELS * MATERIAL_ROW,
    )
}

fn texel_rows(texels: &[[u32; 4]], width: u32) -> (Vec<[u32; 4]>, u32, u32) {
    let height = (texels.len() as u32).div_ceil(width).max(1);
    let mut rows = texels.to_vec();
    rows.resize((height * width) as usize, [0; 4]);
    (rows, width, height)
}

#[cfg(test)]
mod tests {
    use super::*;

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
            // As triangle_at in geometry.wgsl.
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
    /// shading_at and material_at (materials.wgsl) address it.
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
                    colored: i % 3,
                    n2: [1.0, 1.0, f],
                    _pad1: 0,
                    uv0: [f, 0.25],
                    uv1: [0.75, f],
                    uv2: [f * 0.5, 1.0],
                    _pad2: [0.0; 2],
                    t0: [1.0, 0.0, 0.0, f],
                    t1: [0.0, 1.0, f, -1.0],
                    t2: [f, 0.0, 1.0, 1.0],
                    c0: [f, 0.25, 0.5, 1.0],
                    c1: [0.0, f, 1.0, 0.5],
                    c2: [1.0, 0.0, f, 0.0],
                }
            })
            .collect();
        let (texels, width, height) = shading_texels(&shading);
        assert_eq!((width, height), (SHADING_TEXELS * SHADING_ROW, 2));
        for (i, s) in shading.iter().enumerate() {
            let words = record(&texels, width, SHADING_ROW, SHADING_TEXELS, i as u32);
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
                dielectric: [0.04, i as f32, 0.5, 1.0],
            })
            .collect();
        let (texels, width, height) = material_texels(&materials);
        assert_eq!((width, height), (MATERIAL_TEXELS * MATERIAL_ROW, 2));
        for (i, m) in materials.iter().enumerate() {
            let words = record(&texels, width, MATERIAL_ROW, MATERIAL_TEXELS, i as u32);
            assert_eq!(
                words,
                bytemuck::cast_slice::<_, u32>(std::slice::from_ref(m)),
                "material {i}"
            );
        }
    }
}
