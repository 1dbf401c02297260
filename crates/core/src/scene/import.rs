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
//! accessors included; normals (flat shading when absent); TEXCOORD_0; the
//! base colour factor and texture (sRGB, with the sampler's wrap modes);
//! perspective cameras.
//!
//! What is not: points and lines are skipped with a warning; orthographic
//! cameras are skipped with a warning; files that require an extension we do
//! not implement (Draco, meshopt, ...) are refused with an error that says so.
//! Other material properties (metal, roughness, emission, normal maps) are
//! ignored: the material model is Lambertian `albedo / pi` (docs/design.md).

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
];

impl Scene {
    /// Load a `.gltf` or `.glb` file. The document is validated first
    /// ([`super::validate`]); a panic anywhere inside (the glTF crate's, or
    /// a bug of ours) becomes an error naming the file.
    pub fn load_gltf(path: &Path) -> Result<Self, SceneError> {
        crate::guard::catch_panic(|| Self::load_gltf_checked(path)).unwrap_or_else(|message| {
            Err(SceneError::ImporterPanic {
                path: path.to_owned(),
                message,
            })
        })
    }

    fn load_gltf_checked(path: &Path) -> Result<Self, SceneError> {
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
        )
        .map_err(|problem| super::validate::error(path, problem))?;
        drop(header);
        let (document, buffers, images) = gltf::import(path).map_err(gltf_error)?;
        // What needs the buffers' bytes: sparse indices in order.
        super::validate::sparse_indices(&document, &buffers)
            .map_err(|problem| super::validate::error(path, problem))?;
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
                | "KHR_materials_specular" => {}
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
                let index = push_texture(&mut scene, &images, &info.texture(), srgb);
                scene.textures[index].transform = transform;
                index
            };
            let texture = pbr
                .base_color_texture()
                .map(|info| texture_of(info, true, "base colour"));
            let metallic_roughness = pbr
                .metallic_roughness_texture()
                .map(|info| texture_of(info, false, "metallic-roughness"));
            let emissive_texture = m
                .emissive_texture()
                .map(|info| texture_of(info, true, "emission"));
            let normal_texture = m.normal_texture().map(|n| {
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
                (push_texture(&mut scene, &images, &tex, false), scale)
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

/// Add a glTF texture to the scene's list (as packed RGBA8, sRGB or linear).
fn push_texture(
    scene: &mut Scene,
    images: &[gltf::image::Data],
    tex: &gltf::Texture,
    srgb: bool,
) -> usize {
    let sampler = tex.sampler();
    let wrap = |w: gltf::texture::WrappingMode| match w {
        gltf::texture::WrappingMode::Repeat => Wrap::Repeat,
        gltf::texture::WrappingMode::ClampToEdge => Wrap::ClampToEdge,
        gltf::texture::WrappingMode::MirroredRepeat => Wrap::MirroredRepeat,
    };
    let image = &images[tex.source().index()];
    scene.textures.push(Texture {
        width: image.width,
        height: image.height,
        texels: pack_image(image, srgb),
        wrap_s: wrap(sampler.wrap_s()),
        wrap_t: wrap(sampler.wrap_t()),
        srgb,
        transform: IDENTITY_UV,
    });
    scene.textures.len() - 1
}

fn add_primitive(
    scene: &mut Scene,
    prim: &gltf::Primitive,
    buffers: &[gltf::buffer::Data],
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
    let reader = prim.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
    let Some(positions) = reader.read_positions() else {
        scene
            .warnings
            .push("a primitive without positions was skipped".into());
        return;
    };
    let positions: Vec<Vec3> = positions
        .map(|p| world.transform_point3(Vec3::from(p)))
        .collect();
    let normal_matrix = Mat3::from_mat4(world).inverse().transpose();
    let normals: Option<Vec<Vec3>> = reader.read_normals().map(|ns| {
        ns.map(|n| (normal_matrix * Vec3::from(n)).normalize_or_zero())
            .collect()
    });
    let uvs: Option<Vec<Vec2>> = reader
        .read_tex_coords(0)
        .map(|t| t.into_f32().map(Vec2::from).collect());
    // Tangents transform with the model matrix; a mirroring transform flips
    // the bitangent's handedness.
    let model = Mat3::from_mat4(world);
    let handedness = model.determinant().signum();
    let tangents: Option<Vec<Vec4>> = reader.read_tangents().map(|ts| {
        ts.map(|t| {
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

/// Any glTF image as packed RGBA8: 8-bit data as it is stored (sRGB for
/// colour, linear for data textures), float data encoded as `srgb` says.
fn pack_image(image: &gltf::image::Data, srgb: bool) -> Vec<u32> {
    use gltf::image::Format;
    let px = &image.pixels;
    let n = image.width as usize * image.height as usize;
    let pack = |r: u8, g: u8, b: u8, a: u8| {
        r as u32 | (g as u32) << 8 | (b as u32) << 16 | (a as u32) << 24
    };
    let f32_at = |i: usize| f32::from_le_bytes([px[i], px[i + 1], px[i + 2], px[i + 3]]);
    let encode = |v: f32| {
        let v = v.clamp(0.0, 1.0);
        let v = if srgb {
            crate::color::srgb_from_linear(v)
        } else {
            v
        };
        (v * 255.0 + 0.5) as u8
    };
    (0..n)
        .map(|i| match image.format {
            Format::R8 => pack(px[i], px[i], px[i], 255),
            Format::R8G8 => pack(px[2 * i], px[2 * i + 1], 0, 255),
            Format::R8G8B8 => pack(px[3 * i], px[3 * i + 1], px[3 * i + 2], 255),
            Format::R8G8B8A8 => pack(px[4 * i], px[4 * i + 1], px[4 * i + 2], px[4 * i + 3]),
            // 16-bit images: the high byte (little-endian storage).
            Format::R16 => pack(px[2 * i + 1], px[2 * i + 1], px[2 * i + 1], 255),
            Format::R16G16 => pack(px[4 * i + 1], px[4 * i + 3], 0, 255),
            Format::R16G16B16 => pack(px[6 * i + 1], px[6 * i + 3], px[6 * i + 5], 255),
            Format::R16G16B16A16 => {
                pack(px[8 * i + 1], px[8 * i + 3], px[8 * i + 5], px[8 * i + 7])
            }
            Format::R32G32B32FLOAT => pack(
                encode(f32_at(12 * i)),
                encode(f32_at(12 * i + 4)),
                encode(f32_at(12 * i + 8)),
                255,
            ),
            Format::R32G32B32A32FLOAT => pack(
                encode(f32_at(16 * i)),
                encode(f32_at(16 * i + 4)),
                encode(f32_at(16 * i + 8)),
                (f32_at(16 * i + 12).clamp(0.0, 1.0) * 255.0 + 0.5) as u8,
            ),
        })
        .collect()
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
