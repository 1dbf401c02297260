//! Scenes: world-space triangles with Lambertian materials, textures and
//! cameras, ready to be built into a BVH. Read from glTF 2.0 by [`import`];
//! the camera a render uses is chosen by [`camera`]; the built-in scene and
//! simple geometry are in [`shapes`].

pub mod camera;
pub mod import;
pub mod shapes;
pub mod validate;

use std::path::PathBuf;

use glam::{Vec2, Vec3, Vec4};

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
    #[error("{path}: {problem}")]
    Invalid { path: PathBuf, problem: String },
    #[error(
        "{path}: the glTF importer failed on this file ({message}); it is damaged in a way our checks do not catch: please report it"
    )]
    ImporterPanic { path: PathBuf, message: String },
}

/// How texture coordinates outside [0, 1] are wrapped (glTF sampler modes).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Wrap {
    Repeat = 0,
    ClampToEdge = 1,
    MirroredRepeat = 2,
}

/// An RGBA8 texture, row-major from the top-left.
#[derive(Debug, Clone)]
pub struct Texture {
    pub width: u32,
    pub height: u32,
    /// Packed RGBA8, R in the lowest byte; colour sRGB-encoded when `srgb`
    /// (base colour), else linear (metallic-roughness); alpha linear.
    pub texels: Vec<u32>,
    pub wrap_s: Wrap,
    pub wrap_t: Wrap,
    pub srgb: bool,
    /// KHR_texture_transform of the reference that uses it, row-major 2x3:
    /// `uv' = [a b c; d e f] (u, v, 1)` ([`IDENTITY_UV`] without one).
    pub transform: [f32; 6],
}

/// The identity texture transform.
pub const IDENTITY_UV: [f32; 6] = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0];

/// KHR_texture_transform's `translation x rotation x scale`, as a 2x3
/// matrix: `(u, v)` goes to `(sx u cos + sy v sin + ox, -sx u sin + sy v
/// cos + oy)`, a counter-clockwise rotation of the UVs in glTF's UV space,
/// whose v axis points down. That is the transpose of the GLSL listing in
/// the extension's text, which rotates the other way in that space
/// (KhronosGroup/glTF issue 1563); Blender's and Babylon's importers and
/// the TextureTransformTest sample model agree with this one.
pub fn texture_transform(offset: [f32; 2], rotation: f32, scale: [f32; 2]) -> [f32; 6] {
    let (s, c) = rotation.sin_cos();
    [
        c * scale[0],
        s * scale[1],
        offset[0],
        -s * scale[0],
        c * scale[1],
        offset[1],
    ]
}

impl Texture {
    /// Bilinear lookup of the linear (decoded) colour at glTF texture
    /// coordinates (origin at the image's top-left). The GPU does the same.
    pub fn sample(&self, uv: Vec2) -> Vec4 {
        let m = self.transform;
        let uv = Vec2::new(
            m[0] * uv.x + m[1] * uv.y + m[2],
            m[3] * uv.x + m[4] * uv.y + m[5],
        );
        let x = uv.x * self.width as f32 - 0.5;
        let y = uv.y * self.height as f32 - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let texel = |ix: i64, iy: i64| -> Vec4 {
            let i = wrap_index(ix, self.width, self.wrap_s);
            let j = wrap_index(iy, self.height, self.wrap_t);
            let t = self.texels[j as usize * self.width as usize + i as usize];
            if self.srgb {
                decode_texel(t)
            } else {
                decode_linear_texel(t)
            }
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

/// Decode a packed linear RGBA8 texel.
pub fn decode_linear_texel(t: u32) -> Vec4 {
    let c = |shift: u32| ((t >> shift) & 0xff) as f32 / 255.0;
    Vec4::new(c(0), c(8), c(16), c(24))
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
    /// glTF's metallic-roughness model; `None` shades Lambertian
    /// `baseColor / pi` (the built-in scene and `--clay`).
    pub pbr: Option<MetallicRoughness>,
    /// Emitted radiance, linear RGB: emissiveFactor x
    /// KHR_materials_emissive_strength (seen by the camera; it lights
    /// nothing else, as only direct light is traced).
    pub emissive: [f32; 3],
    /// Index into [`Scene::textures`] (sRGB), multiplying `emissive`.
    pub emissive_texture: Option<usize>,
    /// glTF's normalTexture (linear, tangent space) and its scale; used on
    /// triangles that have tangents.
    pub normal_texture: Option<(usize, f32)>,
    /// How the base colour's alpha (factor x texture) covers the surface.
    pub alpha: AlphaMode,
    /// Whether the back face is seen; when not, camera rays pass through
    /// it (glTF's back-face culling), while it still casts shadows.
    pub double_sided: bool,
}

/// glTF's alphaMode.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum AlphaMode {
    /// Alpha is ignored.
    #[default]
    Opaque,
    /// Covered where alpha >= the cutoff, absent elsewhere (camera and shadow rays).
    Mask(f32),
    /// Stochastic opacity: a ray stops at the surface with probability
    /// alpha, so that samples average to alpha over the surface and 1 -
    /// alpha through it, and shadows are that fraction transmitted.
    Blend,
}

/// The metallic-roughness inputs of a material (glTF `pbrMetallicRoughness`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MetallicRoughness {
    pub metallic: f32,
    pub roughness: f32,
    /// Index into [`Scene::textures`] (linear; B = metallic, G = roughness).
    pub texture: Option<usize>,
}

impl MetallicRoughness {
    /// glTF's defaults: metallic 1, roughness 1, untextured.
    pub const GLTF_DEFAULT: MetallicRoughness = MetallicRoughness {
        metallic: 1.0,
        roughness: 1.0,
        texture: None,
    };
}

impl Default for Material {
    /// A white Lambertian, untextured.
    fn default() -> Self {
        Material {
            name: "default".into(),
            base_color: [1.0; 4],
            texture: None,
            pbr: None,
            emissive: [0.0; 3],
            emissive_texture: None,
            normal_texture: None,
            alpha: AlphaMode::Opaque,
            double_sided: true,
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
    /// World-space tangents with glTF's bitangent sign in w (`B = cross(N,
    /// T) w`), from the file's TANGENT or generated (MikkTSpace) where the
    /// material has a normal texture; `None` otherwise.
    pub tangents: Option<[Vec4; 3]>,
}

impl Triangle {
    /// Unnormalised geometric normal `(p1 - p0) x (p2 - p0)`.
    pub fn geometric_normal(&self) -> Vec3 {
        (self.positions[1] - self.positions[0]).cross(self.positions[2] - self.positions[0])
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
        // The default material is opaque and seen from both sides: geometry
        // alone, as external renderers given the same triangles see it.
        self.materials = vec![Material {
            name: format!("clay {albedo}"),
            base_color: [albedo, albedo, albedo, 1.0],
            ..Material::default()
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
}

pub use camera::{Camera, CameraError, CameraRequest};
pub use import::{generate_tangents, referenced_files};
pub use shapes::default_scene;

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
}
