//! glTF 2.0 files flattened into a [`Scene`]: world-space triangles with
//! Lambertian materials, textures and cameras.
//!
//! What is read: `.gltf` with external or embedded (data URI) buffers, and
//! `.glb`; the default scene's node hierarchy with matrix and TRS
//! transforms (a mesh may be instanced by several nodes; under a negative
//! determinant each triangle's winding is reversed, so that its front face
//! stays the outside, as glTF says, for single-sided materials and normal
//! maps); TRIANGLES,
//! TRIANGLE_STRIP and TRIANGLE_FAN primitives, indexed or not, sparse
//! accessors included, quantized (KHR_mesh_quantization) or compressed
//! (EXT_meshopt_compression) ones too; normals (flat shading when absent),
//! tangents, TEXCOORD_0 and COLOR_0; glTF's metallic-roughness material
//! with its textures (PNG, JPEG, WebP, KTX2), normal maps, emission, ior and
//! specular; perspective cameras. Buffers and images are read by
//! [`super::data`], after [`super::validate`].
//!
//! What is not: points and lines are skipped with a warning; orthographic
//! cameras are skipped with a warning; files that require an extension we
//! do not implement (Draco, AVIF, ...) are refused with an error that says
//! so and names the command that converts them (docs/scenes.md).

use std::path::{Path, PathBuf};

use glam::{Mat3, Mat4, Vec2, Vec3, Vec4};

use super::{
    Camera, IDENTITY_UV, Material, Scene, SceneError, Texture, Triangle, Wrap, texture_transform,
};

/// Extensions that change nothing for us, or that we read.
const KNOWN_EXTENSIONS: &[&str] = &[
    "KHR_lights_punctual",
    "KHR_materials_emissive_strength",
    "KHR_materials_ior",
    "KHR_materials_specular",
    "KHR_materials_unlit",
    "KHR_materials_pbrSpecularGlossiness",
    "KHR_texture_transform",
    "KHR_mesh_quantization",
    "EXT_meshopt_compression",
    "EXT_texture_webp",
    "KHR_texture_basisu",
];

/// For an extension we cannot honour, what turns the file into one we read.
fn conversion_hint(extension: &str) -> String {
    let copy = "npx @gltf-transform/cli copy IN.glb OUT.glb";
    match extension {
        // glTF-Transform decodes Draco on reading and writes plain geometry.
        "KHR_draco_mesh_compression" => {
            format!("decode it with glTF-Transform (`{copy}`), or compress with meshopt instead, which mediancut reads")
        }
        "EXT_texture_avif" => "convert its textures (`npx @gltf-transform/cli png IN.glb OUT.glb`) or export PNG, JPEG or WebP textures".into(),
        _ => "re-export the model without it".into(),
    }
}

impl Scene {
    /// Load a `.gltf` or `.glb` file. The document is validated first
    /// ([`super::validate`]); a panic anywhere inside (the glTF crate's, or
    /// a bug of ours) becomes an error naming the file.
    pub fn load_gltf(path: &Path) -> Result<Self, SceneError> {
        Self::load_gltf_within(path, &super::validate::Budgets::default())
    }

    /// [`Scene::load_gltf`] within `budgets` (the default's are for 8 GiB
    /// of memory).
    pub fn load_gltf_within(
        path: &Path,
        budgets: &super::validate::Budgets,
    ) -> Result<Self, SceneError> {
        crate::guard::catch_panic(|| Self::load_gltf_checked(path, budgets)).unwrap_or_else(
            |message| {
                Err(SceneError::ImporterPanic {
                    path: path.to_owned(),
                    message,
                })
            },
        )
    }

    fn load_gltf_checked(
        path: &Path,
        budgets: &super::validate::Budgets,
    ) -> Result<Self, SceneError> {
        let gltf_error = |e: gltf::Error| SceneError::Gltf {
            path: path.to_owned(),
            message: e.to_string(),
        };
        // Refuse what we cannot read before the importer fails obscurely.
        let bytes = crate::files::read_regular_file(path).map_err(|e| SceneError::Gltf {
            path: path.to_owned(),
            message: e.to_string(),
        })?;
        let header = gltf::Gltf::from_slice_without_validation(&bytes).map_err(gltf_error)?;
        for extension in header.extensions_required() {
            if !KNOWN_EXTENSIONS.contains(&extension) {
                return Err(SceneError::UnsupportedExtension {
                    path: path.to_owned(),
                    extension: extension.to_string(),
                    hint: conversion_hint(extension),
                });
            }
        }
        // Every file it refers to a regular file, before anything reads one.
        for referenced in referenced_uris(&header, path) {
            if let Err(error) = crate::files::regular_file_len(&referenced) {
                return Err(SceneError::MissingFile {
                    path: path.to_owned(),
                    referenced,
                    error,
                });
            }
        }
        let dir = path.parent().unwrap_or(Path::new("."));
        super::validate::validate(
            header.document.as_json(),
            &super::validate::BufferSources {
                blob: header.blob.as_deref(),
                dir,
            },
            budgets,
        )
        .map_err(|problem| super::validate::error(path, problem))?;
        // The glTF crate's own checks (required fields, enumerations), but
        // for the extensions it does not know and we read.
        crate_checks(header.document.as_json())
            .map_err(|problem| super::validate::error(path, problem))?;
        let gltf::Gltf { document, blob } = header;
        let invalid = |problem| super::validate::error(path, problem);
        let buffers = super::data::buffers(document.as_json(), blob, dir).map_err(invalid)?;
        let images = super::data::images(document.as_json(), &buffers, dir).map_err(invalid)?;
        // What needs the buffers' bytes: sparse indices in order.
        super::validate::sparse_indices(&document, &buffers).map_err(invalid)?;
        let mut scene = Scene {
            name: path.display().to_string(),
            ..Default::default()
        };
        for extension in document.extensions_used() {
            match extension {
                // Read for every texture but normal maps (the glTF crate
                // shows no transform on those).
                "KHR_texture_transform" if document.materials().any(|m| m.normal_texture().is_some()) => {
                    scene.warnings.push(
                        "KHR_texture_transform is not applied to normal textures: they are used untransformed".into(),
                    )
                }
                "KHR_materials_pbrSpecularGlossiness" => scene.warnings.push(
                    "KHR_materials_pbrSpecularGlossiness is ignored: materials use their metallic-roughness base colour (white if absent)".into(),
                ),
                "KHR_lights_punctual" => scene.warnings.push(
                    "KHR_lights_punctual is ignored: the file's lights do not light the scene (the map does)".into(),
                ),
                "KHR_materials_unlit" => scene.warnings.push(
                    "KHR_materials_unlit is ignored: unlit materials are shaded by the lighting".into(),
                ),
                // Read: KHR_texture_transform above; emissive strength, ior
                // and specular with the materials.
                "KHR_texture_transform"
                | "KHR_materials_emissive_strength"
                | "KHR_materials_ior"
                | "KHR_materials_specular"
                | "KHR_mesh_quantization"
                | "EXT_meshopt_compression"
                | "EXT_texture_webp"
                | "KHR_texture_basisu" => {}
                // Only ever optional here (a required one was refused):
                // the textures' PNG or JPEG fallbacks are used.
                "EXT_texture_avif" | "MSFT_texture_dds" => scene.warnings.push(format!(
                    "{extension} images are not decoded: textures use their fallback image where they have one"
                )),
                other => scene.warnings.push(format!(
                    "the glTF extension {other} is used by the file but ignored by mediancut"
                )),
            }
        }
        // What the importer leaves out: rendered in the rest pose.
        for (count, what) in [
            (document.animations().count(), "animations"),
            (document.skins().count(), "skins"),
            (
                document
                    .meshes()
                    .flat_map(|m| m.primitives())
                    .filter(|p| p.morph_targets().next().is_some())
                    .count(),
                "primitives with morph targets",
            ),
        ] {
            if count > 0 {
                scene.warnings.push(format!(
                    "{count} {what} ignored: the scene is rendered in its rest pose"
                ));
            }
        }

        // Materials: glTF's, then the default material at the end.
        for m in document.materials() {
            let pbr = m.pbr_metallic_roughness();
            let mut texture_of = |info: gltf::texture::Info, srgb: bool, what: &str| {
                if info.tex_coord() != 0 {
                    scene.warnings.push(format!(
                        "material '{}' uses TEXCOORD_{} for its {what}; TEXCOORD_0 is used",
                        m.name().unwrap_or("unnamed"),
                        info.tex_coord()
                    ));
                }
                let transform = info.texture_transform().map_or(IDENTITY_UV, |t| {
                    if t.tex_coord().is_some_and(|c| c != 0) {
                        scene.warnings.push(format!(
                            "material '{}' asks KHR_texture_transform for TEXCOORD_{} on its {what}; TEXCOORD_0 is used",
                            m.name().unwrap_or("unnamed"),
                            t.tex_coord().unwrap_or(0)
                        ));
                    }
                    texture_transform(t.offset(), t.rotation(), t.scale())
                });
                let index = push_texture(&mut scene, &images, &info.texture(), srgb, what)?;
                scene.textures[index].transform = transform;
                Some(index)
            };
            let texture = pbr
                .base_color_texture()
                .and_then(|info| texture_of(info, true, "base colour"));
            let metallic_roughness = pbr
                .metallic_roughness_texture()
                .and_then(|info| texture_of(info, false, "metallic-roughness"));
            let emissive_texture = m
                .emissive_texture()
                .and_then(|info| texture_of(info, true, "emission"));
            let normal_texture = m.normal_texture().and_then(|n| {
                let tex = n.texture();
                let scale = n.scale();
                // A NormalTexture is not a texture::Info; read it the same way.
                if n.tex_coord() != 0 {
                    scene.warnings.push(format!(
                        "material '{}' uses TEXCOORD_{} for its normal map; TEXCOORD_0 is used",
                        m.name().unwrap_or("unnamed"),
                        n.tex_coord()
                    ));
                }
                push_texture(&mut scene, &images, &tex, false, "normal map").map(|t| (t, scale))
            });
            let strength = m.emissive_strength().unwrap_or(1.0);
            scene.materials.push(Material {
                name: m.name().unwrap_or("unnamed").to_string(),
                base_color: pbr.base_color_factor(),
                texture,
                pbr: Some(super::MetallicRoughness {
                    metallic: pbr.metallic_factor(),
                    roughness: pbr.roughness_factor(),
                    texture: metallic_roughness,
                    dielectric: dielectric(&m, &mut scene.warnings),
                }),
                emissive: m.emissive_factor().map(|c| c * strength),
                emissive_texture,
                normal_texture,
                alpha: match m.alpha_mode() {
                    gltf::material::AlphaMode::Opaque => super::AlphaMode::Opaque,
                    gltf::material::AlphaMode::Mask => {
                        super::AlphaMode::Mask(m.alpha_cutoff().unwrap_or(0.5))
                    }
                    gltf::material::AlphaMode::Blend => super::AlphaMode::Blend,
                },
                double_sided: m.double_sided(),
            });
        }
        // Primitives without a material: glTF's default material.
        let default_material = scene.materials.len() as u32;
        scene.materials.push(Material {
            name: "glTF default".into(),
            pbr: Some(super::MetallicRoughness::GLTF_DEFAULT),
            double_sided: false,
            ..Material::default()
        });

        let gltf_scene = document
            .default_scene()
            .or_else(|| document.scenes().next());
        let mut skipped_modes = std::collections::BTreeMap::<String, usize>::new();
        // Cameras in the order of their nodes in the file, whatever the hierarchy.
        let mut cameras: Vec<(usize, Camera)> = Vec::new();
        if let Some(s) = gltf_scene {
            let mut stack: Vec<(gltf::Node, Mat4)> =
                s.nodes().map(|n| (n, Mat4::IDENTITY)).collect();
            while let Some((node, parent)) = stack.pop() {
                let world = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
                if let Some(camera) = node.camera() {
                    match camera.projection() {
                        gltf::camera::Projection::Perspective(p) => cameras.push((
                            node.index(),
                            Camera::from_world_from_camera(world, p.yfov().to_degrees()),
                        )),
                        gltf::camera::Projection::Orthographic(_) => scene
                            .warnings
                            .push("an orthographic camera was skipped".into()),
                    }
                }
                if let Some(mesh) = node.mesh() {
                    for prim in mesh.primitives() {
                        add_primitive(
                            &mut scene,
                            &prim,
                            &buffers,
                            world,
                            default_material,
                            &mut skipped_modes,
                        );
                    }
                }
                for child in node.children() {
                    stack.push((child, world));
                }
            }
        }
        cameras.sort_by_key(|(node, _)| *node);
        scene.cameras = cameras.into_iter().map(|(_, c)| c).collect();
        for (mode, count) in skipped_modes {
            scene.warnings.push(format!(
                "{count} primitives of mode {mode} were skipped: only triangles are rendered"
            ));
        }
        if scene.triangles.is_empty() {
            return Err(SceneError::NoTriangles {
                path: path.to_owned(),
                detail: if scene.warnings.is_empty() {
                    String::new()
                } else {
                    format!(" ({})", scene.warnings.join("; "))
                },
            });
        }
        Ok(scene)
    }
}

/// The files a glTF file refers to (external buffers and images), resolved
/// against its folder; the file itself is not included. Empty when the file
/// cannot be parsed.
pub fn referenced_files(path: &Path) -> Vec<PathBuf> {
    let Ok(bytes) = crate::files::read_regular_file(path) else {
        return Vec::new();
    };
    match gltf::Gltf::from_slice_without_validation(&bytes) {
        Ok(gltf) => referenced_uris(&gltf, path),
        Err(_) => Vec::new(),
    }
}

fn referenced_uris(gltf: &gltf::Gltf, path: &Path) -> Vec<PathBuf> {
    let dir = path.parent().unwrap_or(Path::new("."));
    let resolve = |uri: &str| super::validate::resolve_uri(dir, uri);
    // From the JSON itself: the crate's accessors unwrap indices and MIME
    // types that a damaged file may lack, and this runs before validation.
    let json = gltf.document.as_json();
    let buffers = json.buffers.iter().filter_map(|b| b.uri.as_deref());
    let images = json.images.iter().filter_map(|i| i.uri.as_deref());
    buffers.chain(images).filter_map(resolve).collect()
}

/// The glTF crate's own validation of `root`, less its refusal of the
/// required extensions it does not know (we checked those against ours).
fn crate_checks(root: &gltf::json::Root) -> Result<(), super::validate::Problem> {
    use gltf::json::validation::Validate;
    let mut first = None;
    root.validate(root, gltf::json::Path::new, &mut |path, error| {
        let path = path().to_string();
        if first.is_none() && !path.starts_with("extensionsRequired") {
            first = Some(super::validate::Problem {
                path,
                message: error.to_string(),
            });
        }
    });
    first.map_or(Ok(()), Err)
}

/// Add a glTF texture to the scene's list (as packed RGBA8, sRGB or
/// linear); `None`, with a warning, where its image is in a format we do
/// not decode and it has no other.
fn push_texture(
    scene: &mut Scene,
    images: &[Option<::image::DynamicImage>],
    tex: &gltf::Texture,
    srgb: bool,
    what: &str,
) -> Option<usize> {
    let sampler = tex.sampler();
    let wrap = |w: gltf::texture::WrappingMode| match w {
        gltf::texture::WrappingMode::Repeat => Wrap::Repeat,
        gltf::texture::WrappingMode::ClampToEdge => Wrap::ClampToEdge,
        gltf::texture::WrappingMode::MirroredRepeat => Wrap::MirroredRepeat,
    };
    // EXT_texture_webp's or KHR_texture_basisu's image first, then the
    // texture's own source (the fallback of a texture we do not decode).
    let image = super::validate::texture_images(tex.extensions(), tex.source().map(|s| s.index()))
        .find_map(|i| images.get(i).and_then(Option::as_ref));
    let Some(image) = image else {
        scene.warnings.push(format!(
            "texture {} ({what}) has no image in a format mediancut decodes (PNG, JPEG, WebP, KTX2): it is left out",
            tex.index()
        ));
        return None;
    };
    scene.textures.push(Texture {
        width: image.width(),
        height: image.height(),
        texels: pack_image(image, srgb),
        wrap_s: wrap(sampler.wrap_s()),
        wrap_t: wrap(sampler.wrap_t()),
        srgb,
        transform: IDENTITY_UV,
    });
    Some(scene.textures.len() - 1)
}

fn add_primitive(
    scene: &mut Scene,
    prim: &gltf::Primitive,
    buffers: &[Vec<u8>],
    world: Mat4,
    default_material: u32,
    skipped: &mut std::collections::BTreeMap<String, usize>,
) {
    use gltf::mesh::Mode;
    let mode = prim.mode();
    if !matches!(
        mode,
        Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan
    ) {
        *skipped.entry(format!("{mode:?}")).or_default() += 1;
        return;
    }
    let get = |b: gltf::Buffer| buffers.get(b.index()).map(Vec::as_slice);
    let reader = prim.reader(get);
    // Float attributes, or KHR_mesh_quantization's integers (normalized
    // or not), as floats.
    let attribute = |semantic: gltf::Semantic| prim.get(&semantic);
    let Some(positions) =
        attribute(gltf::Semantic::Positions).and_then(|a| read_floats::<3>(a, get))
    else {
        scene
            .warnings
            .push("a primitive without positions was skipped".into());
        return;
    };
    let positions: Vec<Vec3> = positions
        .into_iter()
        .map(|p| world.transform_point3(Vec3::from(p)))
        .collect();
    let normal_matrix = Mat3::from_mat4(world).inverse().transpose();
    let normals: Option<Vec<Vec3>> = attribute(gltf::Semantic::Normals)
        .and_then(|a| read_floats::<3>(a, get))
        .map(|ns| {
            ns.into_iter()
                .map(|n| (normal_matrix * Vec3::from(n)).normalize_or_zero())
                .collect()
        });
    let uvs: Option<Vec<Vec2>> = attribute(gltf::Semantic::TexCoords(0))
        .and_then(|a| read_floats::<2>(a, get))
        .map(|t| t.into_iter().map(Vec2::from).collect());
    // Tangents transform with the model matrix; a mirroring transform flips
    // the bitangent's handedness.
    let model = Mat3::from_mat4(world);
    let handedness = model.determinant().signum();
    let tangents: Option<Vec<Vec4>> = attribute(gltf::Semantic::Tangents)
        .and_then(|a| read_floats::<4>(a, get))
        .map(|ts| {
            ts.into_iter()
                .map(|t| {
                    let xyz = (model * Vec3::new(t[0], t[1], t[2])).normalize_or_zero();
                    xyz.extend(if t[3] < 0.0 { -handedness } else { handedness })
                })
                .collect()
        });
    // COLOR_0 in any of glTF's forms (VEC3/VEC4, float or normalized
    // u8/u16), as linear RGBA (alpha 1 for VEC3).
    let colors: Option<Vec<Vec4>> = reader
        .read_colors(0)
        .map(|c| c.into_rgba_f32().map(Vec4::from).collect());
    let normal_mapped = prim.material().normal_texture().is_some();
    let indices: Vec<u32> = match reader.read_indices() {
        Some(i) => i.into_u32().collect(),
        None => (0..positions.len() as u32).collect(),
    };
    let material = prim
        .material()
        .index()
        .map_or(default_material, |i| i as u32);
    let mut corners: Vec<[u32; 3]> = Vec::new();
    match mode {
        Mode::Triangles => {
            for c in indices.chunks_exact(3) {
                corners.push([c[0], c[1], c[2]]);
            }
        }
        Mode::TriangleStrip => {
            for i in 2..indices.len() {
                // Keep a consistent winding: every other triangle is flipped.
                if i % 2 == 0 {
                    corners.push([indices[i - 2], indices[i - 1], indices[i]]);
                } else {
                    corners.push([indices[i - 1], indices[i - 2], indices[i]]);
                }
            }
        }
        Mode::TriangleFan => {
            for i in 2..indices.len() {
                corners.push([indices[i - 1], indices[i], indices[0]]);
            }
        }
        _ => unreachable!("filtered above"),
    }
    // A mirroring transform turns counter-clockwise into clockwise: swap
    // two corners (their attributes follow them) to keep the front face.
    if world.determinant() < 0.0 {
        for c in &mut corners {
            c.swap(1, 2);
        }
    }
    let mut out_of_range = 0usize;
    let first = scene.triangles.len();
    for c in corners {
        if c.iter().any(|&i| i as usize >= positions.len()) {
            out_of_range += 1;
            continue;
        }
        let p = c.map(|i| positions[i as usize]);
        if !(p[0].is_finite() && p[1].is_finite() && p[2].is_finite()) {
            out_of_range += 1;
            continue;
        }
        let tri = Triangle {
            positions: p,
            normals: normals.as_ref().and_then(|n| {
                let ns = c.map(|i| n.get(i as usize).copied().unwrap_or(Vec3::ZERO));
                ns.iter().all(|n| n.length_squared() > 0.0).then_some(ns)
            }),
            uvs: uvs.as_ref().map_or([Vec2::ZERO; 3], |u| {
                c.map(|i| u.get(i as usize).copied().unwrap_or(Vec2::ZERO))
            }),
            material,
            tangents: match normal_mapped {
                true => tangents
                    .as_ref()
                    .map(|t| c.map(|i| t.get(i as usize).copied().unwrap_or(Vec4::ZERO))),
                false => None,
            },
            colors: colors
                .as_ref()
                .map(|v| c.map(|i| v.get(i as usize).copied().unwrap_or(Vec4::ONE))),
        };
        scene.triangles.push(tri);
    }
    // A normal-mapped primitive without TANGENT: MikkTSpace, as glTF asks.
    if normal_mapped && tangents.is_none() {
        if uvs.is_none() {
            scene.warnings.push(
                "a normal-mapped primitive has no TEXCOORD_0: its normal map is not applied".into(),
            );
        } else {
            if let Err(e) = generate_tangents(&mut scene.triangles[first..]) {
                scene.warnings.push(format!(
                    "tangents could not be generated ({e}): a normal map is not applied"
                ));
            }
        }
    }
    if out_of_range > 0 {
        scene.warnings.push(format!(
            "{out_of_range} triangles with out-of-range indices or non-finite positions were skipped"
        ));
    }
}

/// An accessor's elements as floats, whatever their component type:
/// normalized integers mapped to [0, 1] or [-1, 1] as glTF 2.0 (3.11)
/// says, other integers taken as they are (`KHR_mesh_quantization`;
/// the node transforms carry the scale). Sparse accessors included.
fn read_floats<'a, 's, const N: usize>(
    accessor: gltf::Accessor<'a>,
    get: impl Clone + Fn(gltf::Buffer<'a>) -> Option<&'s [u8]>,
) -> Option<Vec<[f32; N]>>
where
    [f32; N]: gltf::accessor::Item,
    [i8; N]: gltf::accessor::Item,
    [u8; N]: gltf::accessor::Item,
    [i16; N]: gltf::accessor::Item,
    [u16; N]: gltf::accessor::Item,
    [u32; N]: gltf::accessor::Item,
{
    use gltf::accessor::{DataType, Iter};
    fn each<T: Copy, const N: usize>(
        items: impl Iterator<Item = [T; N]>,
        f: impl Fn(T) -> f32,
    ) -> Vec<[f32; N]> {
        items.map(|v| v.map(&f)).collect()
    }
    let normalized = accessor.normalized();
    Some(match (accessor.data_type(), normalized) {
        (DataType::F32, _) => Iter::<[f32; N]>::new(accessor, get)?.collect(),
        (DataType::I8, true) => each(Iter::<[i8; N]>::new(accessor, get)?, |c| {
            (c as f32 / 127.0).max(-1.0)
        }),
        (DataType::U8, true) => each(Iter::<[u8; N]>::new(accessor, get)?, |c| c as f32 / 255.0),
        (DataType::I16, true) => each(Iter::<[i16; N]>::new(accessor, get)?, |c| {
            (c as f32 / 32767.0).max(-1.0)
        }),
        (DataType::U16, true) => each(Iter::<[u16; N]>::new(accessor, get)?, |c| {
            c as f32 / 65535.0
        }),
        (DataType::I8, false) => each(Iter::<[i8; N]>::new(accessor, get)?, |c| c as f32),
        (DataType::U8, false) => each(Iter::<[u8; N]>::new(accessor, get)?, |c| c as f32),
        (DataType::I16, false) => each(Iter::<[i16; N]>::new(accessor, get)?, |c| c as f32),
        (DataType::U16, false) => each(Iter::<[u16; N]>::new(accessor, get)?, |c| c as f32),
        (DataType::U32, _) => each(Iter::<[u32; N]>::new(accessor, get)?, |c| c as f32),
    })
}

/// A decoded image as packed RGBA8: 8- and 16-bit data as stored (sRGB
/// for colour, linear for data textures; 16 bits rounded to 8; grey
/// expanded to RGB), float data encoded as `srgb` says.
fn pack_image(image: &::image::DynamicImage, srgb: bool) -> Vec<u32> {
    use ::image::DynamicImage;
    let encode = |v: f32| {
        let v = v.clamp(0.0, 1.0);
        let v = if srgb {
            crate::color::srgb_from_linear(v)
        } else {
            v
        };
        (v * 255.0 + 0.5) as u8
    };
    match image {
        DynamicImage::ImageRgb32F(_) | DynamicImage::ImageRgba32F(_) => image
            .to_rgba32f()
            .pixels()
            .map(|p| {
                let alpha = (p[3].clamp(0.0, 1.0) * 255.0 + 0.5) as u8;
                u32::from_le_bytes([encode(p[0]), encode(p[1]), encode(p[2]), alpha])
            })
            .collect(),
        _ => image
            .to_rgba8()
            .pixels()
            .map(|p| u32::from_le_bytes(p.0))
            .collect(),
    }
}

/// MikkTSpace tangents for triangles (unwelded: three corners each), from
/// their positions, normals (the geometric one where a triangle has none)
/// and TEXCOORD_0; a corner the algorithm cannot give one keeps none.
pub fn generate_tangents(triangles: &mut [Triangle]) -> Result<(), String> {
    struct Soup<'a>(&'a mut [Triangle]);
    impl bevy_mikktspace::Geometry for Soup<'_> {
        fn num_faces(&self) -> usize {
            self.0.len()
        }
        fn num_vertices_of_face(&self, _face: usize) -> usize {
            3
        }
        fn position(&self, face: usize, vert: usize) -> [f32; 3] {
            self.0[face].positions[vert].to_array()
        }
        fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
            let t = &self.0[face];
            t.normals
                .map_or_else(|| t.geometric_normal().normalize_or_zero(), |n| n[vert])
                .to_array()
        }
        // MikkTSpace works with v up; glTF's v points down the image, so
        // it is flipped here, as glTF's exporters do, which gives the
        // bitangent sign glTF's files carry.
        fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
            let uv = self.0[face].uvs[vert];
            [uv.x, 1.0 - uv.y]
        }
        fn set_tangent(
            &mut self,
            tangent_space: Option<bevy_mikktspace::TangentSpace>,
            face: usize,
            vert: usize,
        ) {
            let t = tangent_space.map_or(Vec4::ZERO, |s| Vec4::from(s.tangent_encoded()));
            self.0[face].tangents.get_or_insert([Vec4::ZERO; 3])[vert] = t;
        }
    }
    bevy_mikktspace::generate_tangents(&mut Soup(triangles)).map_err(|e| e.to_string())
}

/// A material's dielectric Fresnel from KHR_materials_ior and
/// KHR_materials_specular (their factors; a specular texture is warned
/// about and left out). An ior below 1 or not finite, or factors outside
/// their ranges, are warned about and replaced by glTF's defaults.
fn dielectric(m: &gltf::Material, warnings: &mut Vec<String>) -> super::Dielectric {
    let name = m.name().unwrap_or("unnamed");
    let mut d = super::Dielectric::GLTF_DEFAULT;
    if let Some(ior) = m.ior() {
        // ior 0 is the extension's way of saying "a perfect mirror" only
        // with transmission, which we do not render: the default then.
        if ior.is_finite() && ior >= 1.0 {
            d.ior = ior;
        } else {
            warnings.push(format!(
                "material '{name}': KHR_materials_ior's ior {ior} is not 1 or more; 1.5 is used"
            ));
        }
    }
    if let Some(s) = m.specular() {
        let factor = s.specular_factor();
        let color = s.specular_color_factor();
        if factor.is_finite() && (0.0..=1.0).contains(&factor) {
            d.specular = factor;
        } else {
            warnings.push(format!(
                "material '{name}': KHR_materials_specular's specularFactor {factor} is not in [0, 1]; 1 is used"
            ));
        }
        if color.iter().all(|c| c.is_finite() && *c >= 0.0) {
            d.specular_color = color;
        } else {
            warnings.push(format!(
                "material '{name}': KHR_materials_specular's specularColorFactor {color:?} is not finite and non-negative; white is used"
            ));
        }
        if s.specular_texture().is_some() || s.specular_color_texture().is_some() {
            warnings.push(format!(
                "material '{name}': KHR_materials_specular's textures are not read; its factors are used"
            ));
        }
    }
    d
}
