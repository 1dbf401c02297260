//! Scenes: world-space triangles with Lambertian materials, textures and
//! cameras, ready to be built into a BVH. Read from glTF 2.0 by [`import`];
//! the camera a render uses is chosen by [`camera`]; the built-in scene and
//! simple geometry are in [`shapes`].

pub mod camera;
mod data;
pub mod import;
pub mod shapes;
pub mod validate;

use std::path::PathBuf;

use glam::{Vec2, Vec3, Vec4};

use crate::color::{linear_from_srgb, srgb_from_linear};

#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error("{path}: cannot read the glTF file: {message}")]
    Gltf { path: PathBuf, message: String },
    #[error(
        "{path}: the file requires the glTF extension {extension}, which mediancut does not implement; {hint}"
    )]
    UnsupportedExtension {
        path: PathBuf,
        extension: String,
        /// What turns the file into one we read.
        hint: String,
    },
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

/// One level of a texture's mip chain ([`Texture::mip_chain`]).
#[derive(Debug, Clone, PartialEq)]
pub struct MipLevel {
    pub width: u32,
    pub height: u32,
    /// Packed RGBA8 as the texture's own texels.
    pub texels: Vec<u32>,
}

impl Texture {
    /// Bilinear lookup of the linear (decoded) colour at glTF texture
    /// coordinates (origin at the image's top-left), in the full-resolution
    /// image. The GPU does the same.
    pub fn sample(&self, uv: Vec2) -> Vec4 {
        self.bilinear(self.width, self.height, &self.texels, self.transformed(uv))
    }

    /// The mip chain the GPU samples: level 0 is the texture; each next
    /// level halves both sides (rounding down, at least 1 texel), each texel
    /// the mean in linear colour of the 2x2 texels above it, or 3 where an
    /// odd side's last texel folds into the last one below it, so that
    /// every texel of a level counts in the next. Stored encoded as the
    /// texture is.
    pub fn mip_chain(&self) -> Vec<MipLevel> {
        let decode = |t: u32| {
            if self.srgb {
                decode_texel(t)
            } else {
                decode_linear_texel(t)
            }
        };
        let encode = |c: Vec4| {
            let rgb = c
                .truncate()
                .to_array()
                .map(|x| if self.srgb { srgb_from_linear(x) } else { x });
            let byte = |x: f32| (x.clamp(0.0, 1.0) * 255.0).round() as u32;
            byte(rgb[0]) | byte(rgb[1]) << 8 | byte(rgb[2]) << 16 | byte(c.w) << 24
        };
        let mut chain = vec![MipLevel {
            width: self.width,
            height: self.height,
            texels: self.texels.clone(),
        }];
        while let Some(last) = chain.last().filter(|l| l.width > 1 || l.height > 1) {
            let (w, h) = ((last.width / 2).max(1), (last.height / 2).max(1));
            // The texels of the level above that texel i of this one covers.
            let span = |i: u32, n: u32, above: u32| {
                let end = if i + 1 == n && above > 2 * n {
                    above - 1
                } else {
                    (2 * i + 1).min(above - 1)
                };
                2 * i..=end
            };
            let texels = (0..h)
                .flat_map(|y| (0..w).map(move |x| (x, y)))
                .map(|(x, y)| {
                    let (mut sum, mut n) = (Vec4::ZERO, 0.0);
                    for sy in span(y, h, last.height) {
                        for sx in span(x, w, last.width) {
                            sum += decode(last.texels[(sy * last.width + sx) as usize]);
                            n += 1.0;
                        }
                    }
                    encode(sum / n)
                })
                .collect();
            chain.push(MipLevel {
                width: w,
                height: h,
                texels,
            });
        }
        chain
    }

    /// The level of detail for a footprint of `uv_footprint_log2` (log2 of
    /// the length, in glTF texture coordinates, that a ray cone spans on
    /// the surface): log2 of that length in texels of level 0, after the
    /// texture transform (which scales areas by its determinant).
    pub fn level_of_detail(&self, uv_footprint_log2: f32) -> f32 {
        let m = self.transform;
        let det = (m[0] * m[4] - m[1] * m[3]).abs();
        uv_footprint_log2
            + 0.5
                * (self.width as f32 * self.height as f32 * det)
                    .max(1e-30)
                    .log2()
    }

    /// Trilinear lookup in `chain` (this texture's [`Self::mip_chain`]) for a
    /// footprint of `uv_footprint_log2`: between the two levels around the
    /// level of detail, the full-resolution bilinear lookup below level 0.
    /// The GPU does the same.
    pub fn sample_footprint(&self, chain: &[MipLevel], uv: Vec2, uv_footprint_log2: f32) -> Vec4 {
        let lod = self.level_of_detail(uv_footprint_log2);
        let st = self.transformed(uv);
        let at = |l: &MipLevel| self.bilinear(l.width, l.height, &l.texels, st);
        if lod.is_nan() || lod <= 0.0 || chain.len() <= 1 {
            return at(&chain[0]);
        }
        let lod = lod.min((chain.len() - 1) as f32);
        let l0 = lod.floor() as usize;
        let l1 = (l0 + 1).min(chain.len() - 1);
        at(&chain[l0]).lerp(at(&chain[l1]), lod - l0 as f32)
    }

    fn transformed(&self, uv: Vec2) -> Vec2 {
        let m = self.transform;
        Vec2::new(
            m[0] * uv.x + m[1] * uv.y + m[2],
            m[3] * uv.x + m[4] * uv.y + m[5],
        )
    }

    fn bilinear(&self, width: u32, height: u32, texels: &[u32], st: Vec2) -> Vec4 {
        let x = st.x * width as f32 - 0.5;
        let y = st.y * height as f32 - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let texel = |ix: i64, iy: i64| -> Vec4 {
            let i = wrap_index(ix, width, self.wrap_s);
            let j = wrap_index(iy, height, self.wrap_t);
            let t = texels[j as usize * width as usize + i as usize];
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
    /// The dielectric's Fresnel (KHR_materials_ior and _specular).
    pub dielectric: Dielectric,
}

/// The dielectric part's Fresnel: KHR_materials_ior's `ior` and
/// KHR_materials_specular's `specularFactor` and `specularColorFactor`
/// (their textures are not read: the loader warns).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dielectric {
    pub ior: f32,
    pub specular: f32,
    pub specular_color: [f32; 3],
}

impl Dielectric {
    /// glTF's defaults: ior 1.5, specular 1, white (f0 = 0.04).
    pub const GLTF_DEFAULT: Dielectric = Dielectric {
        ior: 1.5,
        specular: 1.0,
        specular_color: [1.0; 3],
    };

    /// `f0 = min(((ior - 1) / (ior + 1))^2 specularColor, 1)`.
    pub fn f0(&self) -> [f32; 3] {
        let r = ((self.ior - 1.0) / (self.ior + 1.0)).powi(2);
        self.specular_color.map(|c| (r * c).min(1.0))
    }
}

impl Default for Dielectric {
    fn default() -> Self {
        Self::GLTF_DEFAULT
    }
}

impl MetallicRoughness {
    /// glTF's defaults: metallic 1, roughness 1, untextured.
    pub const GLTF_DEFAULT: MetallicRoughness = MetallicRoughness {
        metallic: 1.0,
        roughness: 1.0,
        texture: None,
        dielectric: Dielectric::GLTF_DEFAULT,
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
    /// Vertex colours (glTF's `COLOR_0`, linear RGBA), which multiply the
    /// material's base colour and alpha; `None` for none (white).
    pub colors: Option<[Vec4; 3]>,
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
            t.colors = None;
        }
    }

    /// The albedo of a triangle at barycentrics (b1, b2) from the
    /// full-resolution base colour texture (the GPU filters camera hits by
    /// their footprint: Texture::sample_footprint) and the vertex colours.
    pub fn albedo(&self, triangle: usize, b1: f32, b2: f32) -> Vec3 {
        self.base_color(triangle, b1, b2).truncate()
    }

    /// The base colour and alpha of a triangle at barycentrics (b1, b2):
    /// the material's factor times its texture (full resolution) times the
    /// interpolated vertex colour, as glTF defines it.
    pub fn base_color(&self, triangle: usize, b1: f32, b2: f32) -> Vec4 {
        let t = &self.triangles[triangle];
        let m = &self.materials[t.material as usize];
        let b0 = 1.0 - b1 - b2;
        let mut color = Vec4::from(m.base_color);
        if let Some(tex) = m.texture {
            let uv = t.uvs[0] * b0 + t.uvs[1] * b1 + t.uvs[2] * b2;
            color *= self.textures[tex].sample(uv);
        }
        if let Some(c) = t.colors {
            color *= c[0] * b0 + c[1] * b1 + c[2] * b2;
        }
        color
    }
}

pub use camera::{Camera, CameraError, CameraRequest};
pub use import::{generate_tangents, referenced_files};
pub use shapes::default_scene;
pub use validate::Budgets;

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

    /// An 8x8 black-and-white checker of single texels.
    fn checker(srgb: bool) -> Texture {
        Texture {
            width: 8,
            height: 8,
            texels: (0..64u32)
                .map(|i| {
                    if (i % 8 + i / 8) % 2 == 0 {
                        0xff00_0000
                    } else {
                        0xffff_ffff
                    }
                })
                .collect(),
            wrap_s: Wrap::Repeat,
            wrap_t: Wrap::Repeat,
            srgb,
            transform: IDENTITY_UV,
        }
    }

    #[test]
    fn mip_levels_average_in_linear_colour_down_to_one_texel() {
        for srgb in [false, true] {
            let t = checker(srgb);
            let chain = t.mip_chain();
            let sides: Vec<_> = chain.iter().map(|l| (l.width, l.height)).collect();
            assert_eq!(sides, [(8, 8), (4, 4), (2, 2), (1, 1)]);
            // Every 2x2 block holds two black and two white texels: mid grey
            // in linear light (sRGB 0.5 is byte 188), alpha 1.
            let grey = if srgb { 188 } else { 128 };
            for level in &chain[1..] {
                assert!(
                    level
                        .texels
                        .iter()
                        .all(|&x| x == grey | grey << 8 | grey << 16 | 255 << 24)
                );
            }
            let mean = if srgb {
                decode_texel(chain[3].texels[0])
            } else {
                decode_linear_texel(chain[3].texels[0])
            };
            assert!((mean.x - 0.5).abs() < 3e-3, "{mean}");
        }
        // Odd sides: 5x3 -> 2x1 -> 1x1.
        let odd = Texture {
            width: 5,
            height: 3,
            texels: vec![0xffff_ffff; 15],
            ..checker(false)
        };
        let sides: Vec<_> = odd
            .mip_chain()
            .iter()
            .map(|l| (l.width, l.height))
            .collect();
        assert_eq!(sides, [(5, 3), (2, 1), (1, 1)]);
        // Every texel counts: the next level of a 3x3 texture is the mean of
        // all nine, and 5 wide pairs columns 0-1 and folds 2-4.
        let grey = |g: u32| g | g << 8 | g << 16 | 255 << 24;
        let three = Texture {
            width: 3,
            height: 3,
            texels: (0..9).map(|i| grey(10 * i)).collect(),
            ..checker(false)
        };
        assert_eq!(three.mip_chain()[1].texels, [grey(40)]);
        let row = Texture {
            width: 5,
            height: 1,
            texels: [0, 10, 20, 30, 110].map(grey).to_vec(),
            ..checker(false)
        };
        assert_eq!(row.mip_chain()[1].texels, [grey(5), grey(53)]);
    }

    #[test]
    fn footprints_choose_levels_by_their_size_in_texels() {
        let t = checker(false);
        let chain = t.mip_chain();
        let uv = Vec2::new(0.3, 0.55);
        // Below one texel (8 texels a unit: log2(1/8) = -3): the image itself.
        assert_eq!(t.sample_footprint(&chain, uv, -3.5), t.sample(uv));
        assert_eq!(
            t.sample_footprint(&chain, uv, f32::NEG_INFINITY),
            t.sample(uv)
        );
        // Two texels and wider: a level of mid grey.
        for footprint in [-2.0, -1.0, 0.0, 5.0] {
            let c = t.sample_footprint(&chain, uv, footprint);
            assert!((c.x - 128.0 / 255.0).abs() < 1e-6, "{footprint}: {c}");
        }
        // Half way between level 0 and 1.
        let half = t.sample_footprint(&chain, uv, -2.5);
        let grey = 128.0 / 255.0;
        let expected = t.sample(uv).lerp(Vec4::new(grey, grey, grey, 1.0), 0.5);
        assert!(
            (half - expected).abs().max_element() < 1e-6,
            "{half} vs {expected}"
        );
        // A texture transform that scales uv by 4 covers 4x the texels.
        let scaled = Texture {
            transform: texture_transform([0.0, 0.0], 0.0, [4.0, 4.0]),
            ..t.clone()
        };
        assert!((scaled.level_of_detail(-5.0) - (t.level_of_detail(-5.0) + 2.0)).abs() < 1e-6);
    }
}
