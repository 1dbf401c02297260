//! The scene in GPU records: triangles in BVH order with their shading
//! attributes, materials, and the glTF textures with their mip chains.

use glam::Vec3;
use mediancut_core::bvh::Bvh;
use mediancut_core::scene::{AlphaMode, Scene};

use super::nodes::pack_nodes;
use crate::abi::{
    ALPHA_BLEND, ALPHA_MASK, ALPHA_OPAQUE, GpuMaterial, GpuNode, GpuShading, GpuTriangle,
    LINEAR_TEXTURE_BIT, MODEL_LAMBERTIAN, MODEL_METALLIC_ROUGHNESS, NO_HIT, SURFACE_TESTS_ALPHA,
    SURFACE_TESTS_SIDES, TEXTURE_HEADER_WORDS,
};

/// The scene in GPU layout: what [`crate::Renderer::upload_scene`] sends.
pub struct PreparedScene {
    pub nodes: Vec<GpuNode>,
    pub triangles: Vec<GpuTriangle>,
    pub shading: Vec<GpuShading>,
    pub materials: Vec<GpuMaterial>,
    /// A header of [`TEXTURE_HEADER_WORDS`] words per texture, then the texels.
    pub textures: Vec<u32>,
    /// Shadow-ray offset along the geometric normal.
    pub ray_epsilon: f32,
    /// Which looks at each ray hit some material needs, a mask of
    /// [`SURFACE_TESTS_ALPHA`] (every ray) and [`SURFACE_TESTS_SIDES`]
    /// (camera rays): the traversal then calls accept_hit (materials.wgsl).
    pub surface_tests: u32,
}

impl PreparedScene {
    pub fn new(scene: &Scene, bvh: &Bvh) -> Self {
        let nodes = pack_nodes(&bvh.nodes);
        let mut triangles = Vec::with_capacity(bvh.order.len());
        let mut shading = Vec::with_capacity(bvh.order.len());
        for (i, &original) in bvh.order.iter().enumerate() {
            let t = &scene.triangles[original as usize];
            let p = bvh.triangles[i];
            triangles.push(GpuTriangle::new(&p, t.material));
            let n = t.normals.unwrap_or([Vec3::ZERO; 3]);
            let tangent = t.tangents.unwrap_or_default();
            let colors = t.colors.unwrap_or([glam::Vec4::ONE; 3]);
            shading.push(GpuShading {
                n0: n[0].to_array(),
                flat_shaded: t.normals.is_none() as u32,
                n1: n[1].to_array(),
                colored: t.colors.is_some() as u32,
                n2: n[2].to_array(),
                _pad1: 0,
                uv0: t.uvs[0].to_array(),
                uv1: t.uvs[1].to_array(),
                uv2: t.uvs[2].to_array(),
                _pad2: [0.0; 2],
                t0: tangent[0].to_array(),
                t1: tangent[1].to_array(),
                t2: tangent[2].to_array(),
                c0: colors[0].to_array(),
                c1: colors[1].to_array(),
                c2: colors[2].to_array(),
            });
        }
        let materials = scene
            .materials
            .iter()
            .map(|m| GpuMaterial {
                base_color: m.base_color,
                texture: m.texture.map_or(NO_HIT, |t| t as u32),
                model: match m.pbr {
                    Some(_) => MODEL_METALLIC_ROUGHNESS,
                    None => MODEL_LAMBERTIAN,
                },
                metallic: m.pbr.map_or(0.0, |p| p.metallic),
                roughness: m.pbr.map_or(1.0, |p| p.roughness),
                metallic_roughness_texture: m
                    .pbr
                    .and_then(|p| p.texture)
                    .map_or(NO_HIT, |t| t as u32),
                emissive_texture: m.emissive_texture.map_or(NO_HIT, |t| t as u32),
                normal_texture: m.normal_texture.map_or(NO_HIT, |(t, _)| t as u32),
                normal_scale: m.normal_texture.map_or(1.0, |(_, s)| s),
                emissive: [m.emissive[0], m.emissive[1], m.emissive[2], 0.0],
                alpha_mode: match m.alpha {
                    AlphaMode::Opaque => ALPHA_OPAQUE,
                    AlphaMode::Mask(_) => ALPHA_MASK,
                    AlphaMode::Blend => ALPHA_BLEND,
                },
                alpha_cutoff: match m.alpha {
                    AlphaMode::Mask(cutoff) => cutoff,
                    _ => 0.0,
                },
                double_sided: m.double_sided as u32,
                _pad: 0,
                dielectric: {
                    let d = m.pbr.map_or(Default::default(), |p| p.dielectric);
                    let f0 = d.f0();
                    [f0[0], f0[1], f0[2], d.specular]
                },
            })
            .collect::<Vec<_>>();
        // Whether any triangle's material needs a look at each hit.
        let mut used = vec![false; scene.materials.len()];
        for t in &scene.triangles {
            if let Some(u) = used.get_mut(t.material as usize) {
                *u = true;
            }
        }
        let in_use = || scene.materials.iter().zip(&used).filter(|(_, u)| **u);
        let surface_tests = (in_use().any(|(m, _)| m.alpha != AlphaMode::Opaque) as u32
            * SURFACE_TESTS_ALPHA)
            | (in_use().any(|(m, _)| !m.double_sided) as u32 * SURFACE_TESTS_SIDES);
        let h = TEXTURE_HEADER_WORDS as usize;
        let mut textures = vec![0u32; h * scene.textures.len()];
        for (i, t) in scene.textures.iter().enumerate() {
            textures[h * i] = 0; // patched below, once the header's size is known
            textures[h * i + 1] = t.width;
            textures[h * i + 2] = t.height;
            textures[h * i + 3] =
                t.wrap_s as u32 | (t.wrap_t as u32) << 16 | (!t.srgb as u32) << LINEAR_TEXTURE_BIT;
            for (k, m) in t.transform.iter().enumerate() {
                textures[h * i + 4 + k] = m.to_bits();
            }
        }
        for (i, t) in scene.textures.iter().enumerate() {
            let chain = t.mip_chain();
            textures[h * i] = textures.len() as u32;
            textures[h * i + 10] = chain.len() as u32;
            for level in &chain {
                textures.extend_from_slice(&level.texels);
            }
        }
        let diagonal = mediancut_core::bvh::diagonal(bvh) as f32;
        PreparedScene {
            nodes,
            triangles,
            shading,
            materials,
            textures,
            ray_epsilon: 1e-5 * diagonal,
            surface_tests,
        }
    }
}
