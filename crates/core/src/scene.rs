//! Scenes: glTF 2.0 files flattened into world-space triangles with
//! Lambertian materials, textures and cameras; the built-in default scene;
//! and the camera a render uses.
//!
//! What is read: `.gltf` with external or embedded (data URI) buffers, and
//! `.glb`; the default scene's node hierarchy with matrix and TRS
//! transforms (a mesh may be instanced by several nodes; negative
//! determinants are fine since triangles are two-sided); TRIANGLES,
//! TRIANGLE_STRIP and TRIANGLE_FAN primitives, indexed or not, sparse
//! accessors included; normals (flat shading when absent); TEXCOORD_0; the
//! base colour factor and texture (sRGB, with the sampler's wrap modes);
//! perspective cameras.
//!
//! What is not: points and lines are skipped with a warning; orthographic
//! cameras are skipped with a warning; files that require an extension we do
//! not implement (Draco, meshopt, ...) are refused with an error that says so.
//! Other material properties (metal, roughness, emission, normal maps) are
//! ignored: the material model is Lambertian `albedo / pi` (DESIGN.md).

use std::path::{Path, PathBuf};

use glam::{Mat3, Mat4, Vec2, Vec3, Vec4};

use crate::color::linear_from_srgb;

#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error("{path}: cannot read the glTF file: {message}")]
    Gltf { path: PathBuf, message: String },
    #[error(
        "{path}: the file requires the glTF extension {extension}, which mediancut does not implement; re-export the model without it"
    )]
    UnsupportedExtension { path: PathBuf, extension: String },
    #[error("{path}: the file refers to {referenced}, which cannot be read: {error}")]
    MissingFile {
        path: PathBuf,
        referenced: PathBuf,
        error: std::io::Error,
    },
    #[error("{path}: the scene has no triangles{detail}")]
    NoTriangles { path: PathBuf, detail: String },
    #[error("{path}: camera {index} does not exist (the file has {count} perspective cameras)")]
    NoSuchCamera {
        path: PathBuf,
        index: usize,
        count: usize,
    },
}

/// Extensions that change nothing for us, or that we read.
const KNOWN_EXTENSIONS: &[&str] = &[
    "KHR_lights_punctual",
    "KHR_materials_emissive_strength",
    "KHR_materials_unlit",
    "KHR_materials_pbrSpecularGlossiness",
    "KHR_texture_transform",
];

/// How texture coordinates outside [0, 1] are wrapped (glTF sampler modes).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Wrap {
    Repeat = 0,
    ClampToEdge = 1,
    MirroredRepeat = 2,
}

/// An sRGB-encoded RGBA8 texture, row-major from the top-left.
#[derive(Debug, Clone)]
pub struct Texture {
    pub width: u32,
    pub height: u32,
    /// Packed RGBA8, R in the lowest byte, sRGB-encoded colour, linear alpha.
    pub texels: Vec<u32>,
    pub wrap_s: Wrap,
    pub wrap_t: Wrap,
}

impl Texture {
    /// Bilinear lookup of the linear (decoded) colour at glTF texture
    /// coordinates (origin at the image's top-left). The GPU does the same.
    pub fn sample(&self, uv: Vec2) -> Vec4 {
        let x = uv.x * self.width as f32 - 0.5;
        let y = uv.y * self.height as f32 - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let texel = |ix: i64, iy: i64| -> Vec4 {
            let i = wrap_index(ix, self.width, self.wrap_s);
            let j = wrap_index(iy, self.height, self.wrap_t);
            decode_texel(self.texels[j as usize * self.width as usize + i as usize])
        };
        let (x0, y0) = (x0 as i64, y0 as i64);
        let top = texel(x0, y0).lerp(texel(x0 + 1, y0), fx);
        let bottom = texel(x0, y0 + 1).lerp(texel(x0 + 1, y0 + 1), fx);
        top.lerp(bottom, fy)
    }
}

fn wrap_index(i: i64, n: u32, wrap: Wrap) -> u32 {
    let n = n as i64;
    match wrap {
        Wrap::Repeat => i.rem_euclid(n) as u32,
        Wrap::ClampToEdge => i.clamp(0, n - 1) as u32,
        Wrap::MirroredRepeat => {
            let period = 2 * n;
            let m = i.rem_euclid(period);
            (if m < n { m } else { period - 1 - m }) as u32
        }
    }
}

/// Decode a packed sRGB RGBA8 texel to linear RGBA.
pub fn decode_texel(t: u32) -> Vec4 {
    let c = |shift: u32| ((t >> shift) & 0xff) as f32 / 255.0;
    Vec4::new(
        linear_from_srgb(c(0)),
        linear_from_srgb(c(8)),
        linear_from_srgb(c(16)),
        c(24),
    )
}

/// A Lambertian material: albedo = base colour factor x texture (decoded).
#[derive(Debug, Clone, PartialEq)]
pub struct Material {
    pub name: String,
    /// Linear RGBA base colour factor.
    pub base_color: [f32; 4],
    /// Index into [`Scene::textures`].
    pub texture: Option<usize>,
}

impl Default for Material {
    /// glTF's default material: white, untextured.
    fn default() -> Self {
        Material {
            name: "default".into(),
            base_color: [1.0; 4],
            texture: None,
        }
    }
}

/// One world-space triangle with its shading attributes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Triangle {
    pub positions: [Vec3; 3],
    /// Vertex normals, or `None` for flat shading.
    pub normals: Option<[Vec3; 3]>,
    pub uvs: [Vec2; 3],
    pub material: u32,
}

impl Triangle {
    /// Unnormalised geometric normal `(p1 - p0) x (p2 - p0)`.
    pub fn geometric_normal(&self) -> Vec3 {
        (self.positions[1] - self.positions[0]).cross(self.positions[2] - self.positions[0])
    }
}

/// A perspective camera: where it is and where it looks.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Camera {
    pub eye: [f32; 3],
    pub target: [f32; 3],
    pub up: [f32; 3],
    /// Vertical field of view in degrees.
    pub yfov_deg: f32,
}

impl Camera {
    /// An orthonormal (right, up, forward) basis; the camera looks along forward.
    pub fn basis(&self) -> (Vec3, Vec3, Vec3) {
        let eye = Vec3::from(self.eye);
        let forward = (Vec3::from(self.target) - eye).normalize();
        let mut up = Vec3::from(self.up);
        if up.cross(forward).length_squared() < 1e-12 {
            up = if forward.y.abs() < 0.9 {
                Vec3::Y
            } else {
                Vec3::Z
            };
        }
        let right = forward.cross(up).normalize();
        let up = right.cross(forward);
        (right, up, forward)
    }

    /// A camera from a world-from-camera matrix (which may include scale):
    /// the camera sits at the origin of its frame and looks down its -Z.
    pub fn from_world_from_camera(world_from_camera: Mat4, yfov_deg: f32) -> Self {
        let eye = world_from_camera.transform_point3(Vec3::ZERO);
        let forward = world_from_camera.transform_vector3(Vec3::NEG_Z).normalize();
        let up = world_from_camera.transform_vector3(Vec3::Y).normalize();
        Camera {
            eye: eye.to_array(),
            target: (eye + forward).to_array(),
            up: up.to_array(),
            yfov_deg,
        }
    }

    /// The default vertical field of view of an automatic framing.
    pub const DEFAULT_YFOV_DEG: f32 = 40.0;

    /// A camera that frames a bounding box from the front (+Z), a little
    /// to the right and above, so that the whole box is in view with a
    /// vertical field of view of `yfov_deg`.
    pub fn framing(min: Vec3, max: Vec3, aspect: f32, yfov_deg: f32) -> Self {
        let centre = 0.5 * (min + max);
        let radius = (0.5 * (max - min).length()).max(1e-6);
        // The narrower of the two fields of view must hold the bounding sphere.
        let half_y = (0.5 * yfov_deg).to_radians();
        let half_x = (half_y.tan() * aspect).atan();
        let half = half_y.min(half_x);
        let distance = radius / half.sin() * 1.05;
        let direction = Vec3::new(0.35, 0.35, 1.0).normalize();
        let eye = centre + direction * distance;
        Camera {
            eye: eye.to_array(),
            target: centre.to_array(),
            up: [0.0, 1.0, 0.0],
            yfov_deg,
        }
    }
}

/// A scene ready to be built into a BVH: world-space triangles and what
/// shading needs.
#[derive(Debug, Clone, Default)]
pub struct Scene {
    pub name: String,
    pub triangles: Vec<Triangle>,
    pub materials: Vec<Material>,
    pub textures: Vec<Texture>,
    /// The file's perspective cameras, in the order of their nodes in the file.
    pub cameras: Vec<Camera>,
    /// What was skipped or approximated, to tell the user once.
    pub warnings: Vec<String>,
}

impl Scene {
    /// Axis-aligned bounds of all triangles.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        let mut min = Vec3::splat(f32::INFINITY);
        let mut max = Vec3::splat(f32::NEG_INFINITY);
        for t in &self.triangles {
            for p in t.positions {
                min = min.min(p);
                max = max.max(p);
            }
        }
        (min, max)
    }

    /// Replace every material with one grey Lambertian of the given albedo.
    pub fn make_clay(&mut self, albedo: f32) {
        self.materials = vec![Material {
            name: format!("clay {albedo}"),
            base_color: [albedo, albedo, albedo, 1.0],
            texture: None,
        }];
        self.textures.clear();
        for t in &mut self.triangles {
            t.material = 0;
        }
    }

    /// The albedo of a triangle at barycentrics (b1, b2), as the GPU computes it.
    pub fn albedo(&self, triangle: usize, b1: f32, b2: f32) -> Vec3 {
        let t = &self.triangles[triangle];
        let m = &self.materials[t.material as usize];
        let mut albedo = Vec4::from(m.base_color);
        if let Some(tex) = m.texture {
            let uv = t.uvs[0] * (1.0 - b1 - b2) + t.uvs[1] * b1 + t.uvs[2] * b2;
            albedo *= self.textures[tex].sample(uv);
        }
        albedo.truncate()
    }

    /// Load a `.gltf` or `.glb` file.
    pub fn load_gltf(path: &Path) -> Result<Self, SceneError> {
        let gltf_error = |e: gltf::Error| SceneError::Gltf {
            path: path.to_owned(),
            message: e.to_string(),
        };
        // Refuse what we cannot read before the importer fails obscurely.
        let bytes = std::fs::read(path).map_err(|e| SceneError::Gltf {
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
        for referenced in referenced_uris(&header, path) {
            if let Err(error) = std::fs::metadata(&referenced) {
                return Err(SceneError::MissingFile {
                    path: path.to_owned(),
                    referenced,
                    error,
                });
            }
        }
        drop(header);
        let (document, buffers, images) = gltf::import(path).map_err(gltf_error)?;
        let mut scene = Scene {
            name: path.display().to_string(),
            ..Default::default()
        };
        for extension in document.extensions_used() {
            match extension {
                "KHR_texture_transform" => scene.warnings.push(
                    "KHR_texture_transform is ignored: textures are applied untransformed".into(),
                ),
                "KHR_materials_pbrSpecularGlossiness" => scene.warnings.push(
                    "KHR_materials_pbrSpecularGlossiness is ignored: materials use their metallic-roughness base colour (white if absent)".into(),
                ),
                _ => {}
            }
        }

        // Materials: glTF's, then the default material at the end.
        for m in document.materials() {
            let pbr = m.pbr_metallic_roughness();
            let texture = pbr.base_color_texture().map(|info| {
                if info.tex_coord() != 0 {
                    scene.warnings.push(format!(
                        "material '{}' uses TEXCOORD_{} for its base colour; TEXCOORD_0 is used",
                        m.name().unwrap_or("unnamed"),
                        info.tex_coord()
                    ));
                }
                let tex = info.texture();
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
                    texels: pack_image(image),
                    wrap_s: wrap(sampler.wrap_s()),
                    wrap_t: wrap(sampler.wrap_t()),
                });
                scene.textures.len() - 1
            });
            scene.materials.push(Material {
                name: m.name().unwrap_or("unnamed").to_string(),
                base_color: pbr.base_color_factor(),
                texture,
            });
        }
        let default_material = scene.materials.len() as u32;
        scene.materials.push(Material::default());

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
    let Ok(bytes) = std::fs::read(path) else {
        return Vec::new();
    };
    match gltf::Gltf::from_slice_without_validation(&bytes) {
        Ok(gltf) => referenced_uris(&gltf, path),
        Err(_) => Vec::new(),
    }
}

fn referenced_uris(gltf: &gltf::Gltf, path: &Path) -> Vec<PathBuf> {
    let dir = path.parent().unwrap_or(Path::new("."));
    let resolve = |uri: &str| -> Option<PathBuf> {
        if uri.starts_with("data:") {
            return None;
        }
        // URIs are percent-encoded; spaces are the usual case.
        Some(dir.join(uri.replace("%20", " ")))
    };
    let mut out = Vec::new();
    for b in gltf.buffers() {
        if let gltf::buffer::Source::Uri(uri) = b.source() {
            out.extend(resolve(uri));
        }
    }
    for i in gltf.images() {
        if let gltf::image::Source::Uri { uri, .. } = i.source() {
            out.extend(resolve(uri));
        }
    }
    out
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
    let mut out_of_range = 0usize;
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
        };
        scene.triangles.push(tri);
    }
    if out_of_range > 0 {
        scene.warnings.push(format!(
            "{out_of_range} triangles with out-of-range indices or non-finite positions were skipped"
        ));
    }
}

/// Convert any glTF image to packed sRGB RGBA8.
fn pack_image(image: &gltf::image::Data) -> Vec<u32> {
    use gltf::image::Format;
    let px = &image.pixels;
    let n = image.width as usize * image.height as usize;
    let pack = |r: u8, g: u8, b: u8, a: u8| {
        r as u32 | (g as u32) << 8 | (b as u32) << 16 | (a as u32) << 24
    };
    let f32_at = |i: usize| f32::from_le_bytes([px[i], px[i + 1], px[i + 2], px[i + 3]]);
    let encode = |v: f32| (crate::color::srgb_from_linear(v.clamp(0.0, 1.0)) * 255.0 + 0.5) as u8;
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

/// Builders of simple geometry, for the default scene and for tests.
pub mod shapes {
    use super::*;

    /// A UV sphere.
    pub fn sphere(
        centre: Vec3,
        radius: f32,
        segments: u32,
        rings: u32,
        material: u32,
    ) -> Vec<Triangle> {
        let point = |i: u32, j: u32| {
            let phi = std::f32::consts::TAU * i as f32 / segments as f32;
            let theta = std::f32::consts::PI * j as f32 / rings as f32;
            Vec3::new(
                theta.sin() * phi.cos(),
                theta.cos(),
                theta.sin() * phi.sin(),
            )
        };
        let mut out = Vec::new();
        for j in 0..rings {
            for i in 0..segments {
                let n = [
                    point(i, j),
                    point(i + 1, j),
                    point(i + 1, j + 1),
                    point(i, j + 1),
                ];
                let mut push = |a: usize, b: usize, c: usize| {
                    out.push(Triangle {
                        positions: [
                            centre + radius * n[a],
                            centre + radius * n[b],
                            centre + radius * n[c],
                        ],
                        normals: Some([n[a], n[b], n[c]]),
                        uvs: [Vec2::ZERO; 3],
                        material,
                    })
                };
                if j != 0 {
                    push(0, 1, 2);
                }
                if j != rings - 1 {
                    push(0, 2, 3);
                }
            }
        }
        out
    }

    /// An axis-aligned box, flat-shaded, transformed by `world`.
    pub fn cuboid(world: Mat4, material: u32) -> Vec<Triangle> {
        let mut out = Vec::new();
        for axis in 0..3 {
            for sign in [-1.0f32, 1.0] {
                let n = Vec3::from({
                    let mut a = [0.0; 3];
                    a[axis] = sign;
                    a
                });
                let u = Vec3::from({
                    let mut a = [0.0; 3];
                    a[(axis + 1) % 3] = 1.0;
                    a
                });
                let v = n.cross(u);
                let c = 0.5 * n;
                let q = [
                    c - 0.5 * u - 0.5 * v,
                    c + 0.5 * u - 0.5 * v,
                    c + 0.5 * u + 0.5 * v,
                    c - 0.5 * u + 0.5 * v,
                ]
                .map(|p| world.transform_point3(p));
                out.push(quad_triangle([q[0], q[1], q[2]], material));
                out.push(quad_triangle([q[0], q[2], q[3]], material));
            }
        }
        out
    }

    /// A horizontal square of side `size` centred on the origin at height `y`.
    pub fn ground(size: f32, y: f32, material: u32) -> Vec<Triangle> {
        let h = 0.5 * size;
        let q = [
            Vec3::new(-h, y, -h),
            Vec3::new(h, y, -h),
            Vec3::new(h, y, h),
            Vec3::new(-h, y, h),
        ];
        vec![
            quad_triangle([q[0], q[2], q[1]], material),
            quad_triangle([q[0], q[3], q[2]], material),
        ]
    }

    fn quad_triangle(p: [Vec3; 3], material: u32) -> Triangle {
        Triangle {
            positions: p,
            normals: None,
            uvs: [Vec2::ZERO; 3],
            material,
        }
    }
}

/// The built-in scene: a ground plane with a sphere, a box, a small sphere
/// and a pillar that shadow the ground and each other, and a camera.
pub fn default_scene() -> Scene {
    use shapes::*;
    let material = |name: &str, rgb: [f32; 3]| Material {
        name: name.into(),
        base_color: [rgb[0], rgb[1], rgb[2], 1.0],
        texture: None,
    };
    let materials = vec![
        material("ground", [0.55, 0.55, 0.52]),
        material("white", [0.8, 0.8, 0.8]),
        material("red", [0.75, 0.18, 0.12]),
        material("blue", [0.15, 0.3, 0.7]),
        material("gold", [0.8, 0.6, 0.2]),
    ];
    let mut triangles = ground(14.0, 0.0, 0);
    triangles.extend(sphere(Vec3::new(0.0, 1.0, 0.0), 1.0, 64, 32, 1));
    triangles.extend(cuboid(
        Mat4::from_scale_rotation_translation(
            Vec3::splat(1.2),
            glam::Quat::from_rotation_y(0.5),
            Vec3::new(-2.3, 0.6, 0.6),
        ),
        2,
    ));
    triangles.extend(sphere(Vec3::new(1.9, 0.55, 1.2), 0.55, 48, 24, 3));
    triangles.extend(cuboid(
        Mat4::from_scale_rotation_translation(
            Vec3::new(0.5, 2.6, 0.5),
            glam::Quat::from_rotation_y(0.2),
            Vec3::new(1.6, 1.3, -1.6),
        ),
        4,
    ));
    Scene {
        name: "built-in scene".into(),
        triangles,
        materials,
        textures: Vec::new(),
        cameras: vec![Camera {
            eye: [0.6, 3.0, 7.8],
            target: [0.0, 0.8, 0.0],
            up: [0.0, 1.0, 0.0],
            yfov_deg: 40.0,
        }],
        warnings: Vec::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_modes() {
        assert_eq!(wrap_index(-1, 4, Wrap::Repeat), 3);
        assert_eq!(wrap_index(5, 4, Wrap::ClampToEdge), 3);
        assert_eq!(wrap_index(4, 4, Wrap::MirroredRepeat), 3);
        assert_eq!(wrap_index(-1, 4, Wrap::MirroredRepeat), 0);
        assert_eq!(wrap_index(8, 4, Wrap::MirroredRepeat), 0);
    }

    #[test]
    fn camera_under_a_scaled_parent_keeps_its_view() {
        let world =
            Mat4::from_scale(Vec3::splat(3.0)) * Mat4::from_translation(Vec3::new(0.0, 1.0, 2.0));
        let c = Camera::from_world_from_camera(world, 45.0);
        assert_eq!(c.eye, [0.0, 3.0, 6.0]);
        let (_, up, forward) = c.basis();
        assert!((forward - Vec3::NEG_Z).length() < 1e-6);
        assert!((up - Vec3::Y).length() < 1e-6);
    }

    #[test]
    fn default_scene_is_closed_and_framed() {
        let s = default_scene();
        assert!(s.triangles.len() > 1000);
        let (min, max) = s.bounds();
        assert!(min.y >= -1e-6 && max.y > 2.0);
    }
}
