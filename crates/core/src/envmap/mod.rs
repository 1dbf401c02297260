//! Equirectangular environment maps: texels, the direction <-> texel mapping,
//! exact per-pixel solid angles; the EXR / Radiance loaders ([`load`]) and
//! the importance sampler ([`sampler`]) beside it.
//!
//! The mapping is fixed by `docs/design.md` (Mitsuba 3's `envmap` convention):
//!
//! - direction to texture: `u = atan2(x, -z) / 2pi` wrapped into [0, 1), `v = acos(y) / pi`
//! - texture to direction: `phi = 2pi u`, `theta = pi v`,
//!   `d = (sin theta sin phi, cos theta, -sin theta cos phi)`
//! - row 0 is the top (+Y); the image centre looks along +Z, `u = 0.25` along +X.
//!
//! Map values are radiance; for lighting the map is piecewise constant over
//! its pixels. A map is stored in its own frame ("map space"); the optional
//! rotation about +Y and the radiance scale live in [`EnvTransform`] and are
//! applied identically by both kinds of lighting.

pub mod load;
pub mod sampler;

use std::f64::consts::PI;

use glam::{Mat3, Vec2, Vec3};

pub use load::{EnvMapError, MAX_DIMENSION, MAX_TEXELS};
pub use sampler::EnvSampler;

/// Texel components above this are clamped to it (and counted in a
/// warning): luminance sums and squares must stay finite.
pub const MAX_RADIANCE: f32 = 1e18;
/// Something about a map worth telling the user once, which did not stop the load.
#[derive(Debug, Clone, PartialEq)]
pub enum EnvMapWarning {
    /// Texels that were NaN, infinite or negative; they are treated as zero.
    InvalidTexels { count: u64 },
    /// Texels brighter than [`MAX_RADIANCE`]; they are clamped to it.
    ClampedTexels { count: u64 },
    /// The map is not 2:1. It is still used: the mapping is defined in (u, v)
    /// and the solid angles are exact for any size, but texels are not square in angle.
    NotTwoToOne { width: u32, height: u32 },
}

impl std::fmt::Display for EnvMapWarning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            EnvMapWarning::InvalidTexels { count } => write!(
                f,
                "{count} texels are NaN, infinite or negative; they are treated as zero"
            ),
            EnvMapWarning::ClampedTexels { count } => write!(
                f,
                "{count} texels are brighter than {MAX_RADIANCE:e}; they are clamped to it"
            ),
            EnvMapWarning::NotTwoToOne { width, height } => write!(
                f,
                "the map is {width}x{height}, not 2:1; it is used as an equirectangular map anyway"
            ),
        }
    }
}

/// An equirectangular environment map of linear RGB radiance.
#[derive(Debug, Clone)]
pub struct EnvMap {
    width: u32,
    height: u32,
    /// Row-major from the top-left, `height` rows of `width` texels.
    texels: Vec<[f32; 3]>,
    /// Where the map came from (a path, or the name of a generator).
    pub name: String,
    /// Warnings found while building the map; print them once.
    pub warnings: Vec<EnvMapWarning>,
}

impl EnvMap {
    /// Build a map from texels, sanitising them: NaN, infinite and negative
    /// components become zero and are counted in [`EnvMap::warnings`].
    ///
    /// # Panics
    /// If `texels.len() != width * height` or a dimension is zero: this is a
    /// programming error, not user input (the loaders check files first).
    pub fn from_texels(
        name: impl Into<String>,
        width: u32,
        height: u32,
        mut texels: Vec<[f32; 3]>,
    ) -> Self {
        assert!(width > 0 && height > 0, "an environment map needs pixels");
        assert_eq!(texels.len(), width as usize * height as usize);
        let (mut invalid, mut clamped) = (0u64, 0u64);
        for t in &mut texels {
            let (mut bad, mut bright) = (false, false);
            for c in t.iter_mut() {
                if !c.is_finite() || *c < 0.0 {
                    *c = 0.0;
                    bad = true;
                } else if *c > MAX_RADIANCE {
                    *c = MAX_RADIANCE;
                    bright = true;
                }
            }
            invalid += bad as u64;
            clamped += bright as u64;
        }
        let mut warnings = Vec::new();
        if invalid > 0 {
            warnings.push(EnvMapWarning::InvalidTexels { count: invalid });
        }
        if clamped > 0 {
            warnings.push(EnvMapWarning::ClampedTexels { count: clamped });
        }
        if width != 2 * height {
            warnings.push(EnvMapWarning::NotTwoToOne { width, height });
        }
        EnvMap {
            width,
            height,
            texels,
            name: name.into(),
            warnings,
        }
    }

    /// A map of constant radiance.
    pub fn uniform(width: u32, height: u32, radiance: [f32; 3]) -> Self {
        Self::from_texels(
            format!("uniform {radiance:?}"),
            width,
            height,
            vec![radiance; width as usize * height as usize],
        )
    }

    pub fn width(&self) -> u32 {
        self.width
    }
    pub fn height(&self) -> u32 {
        self.height
    }
    /// Texels row-major from the top-left.
    pub fn texels(&self) -> &[[f32; 3]] {
        &self.texels
    }
    #[inline]
    pub fn texel(&self, x: u32, y: u32) -> [f32; 3] {
        self.texels[y as usize * self.width as usize + x as usize]
    }
    pub fn texel_mut(&mut self, x: u32, y: u32) -> &mut [f32; 3] {
        &mut self.texels[y as usize * self.width as usize + x as usize]
    }

    /// Exact solid angle of every pixel in row `y`:
    /// `(2pi / W) (cos(pi y / H) - cos(pi (y+1) / H))`.
    #[inline]
    pub fn row_solid_angle(&self, y: u32) -> f64 {
        row_solid_angle(self.width, self.height, y)
    }

    /// The pixel that covers texture coordinates `uv`.
    #[inline]
    pub fn texel_of(&self, uv: Vec2) -> (u32, u32) {
        let x = ((uv.x * self.width as f32) as i64).clamp(0, self.width as i64 - 1) as u32;
        let y = ((uv.y * self.height as f32) as i64).clamp(0, self.height as i64 - 1) as u32;
        (x, y)
    }

    /// `sum over pixels of L dOmega` (RGB), accumulated in f64: the irradiance
    /// the whole sphere delivers to a point that sees all of it, per unit cosine.
    pub fn integral(&self) -> [f64; 3] {
        let mut total = [0.0f64; 3];
        for y in 0..self.height {
            let mut row = [0.0f64; 3];
            for x in 0..self.width {
                let t = self.texel(x, y);
                for c in 0..3 {
                    row[c] += t[c] as f64;
                }
            }
            let d_omega = self.row_solid_angle(y);
            for c in 0..3 {
                total[c] += row[c] * d_omega;
            }
        }
        total
    }
}

/// Rotation about +Y and radiance scale applied to a map when it lights a scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnvTransform {
    /// Rotation about +Y in degrees (right-handed: +90 turns +Z toward +X).
    pub rotate_deg: f32,
    /// Radiance multiplier.
    pub scale: f32,
}

impl Default for EnvTransform {
    fn default() -> Self {
        EnvTransform {
            rotate_deg: 0.0,
            scale: 1.0,
        }
    }
}

impl EnvTransform {
    /// Rotation taking map-space directions to world space.
    pub fn world_from_map(&self) -> Mat3 {
        Mat3::from_rotation_y(self.rotate_deg.to_radians())
    }
    /// Rotation taking world-space directions to map space.
    pub fn map_from_world(&self) -> Mat3 {
        self.world_from_map().transpose()
    }
}

/// Exact solid angle of a pixel in row `y` of a `width x height` map.
#[inline]
pub fn row_solid_angle(width: u32, height: u32, y: u32) -> f64 {
    let h = height as f64;
    (2.0 * PI / width as f64) * ((PI * y as f64 / h).cos() - (PI * (y + 1) as f64 / h).cos())
}

/// The first moment of the map's pixels' patches of sphere: for pixel
/// (x, y), `integral of w dOmega` over it, exactly, in map space (a vector
/// along the pixel's mean direction, a little shorter than its solid
/// angle). For the piecewise-constant map, `sum of L_texel x moment` over a
/// set of texels is `integral of L(w) w dOmega` over them, so the
/// unshadowed, unclamped cosine integral `integral of L(w) (n . w) dOmega`
/// is `n . that` for any normal n: stratified mode's control variate
/// (stratified.wgsl). The factors are kept a row and a column each.
#[derive(Debug, Clone)]
pub struct TexelMoments {
    /// Per row: `integral of sin^2 theta dtheta`, and `integral of cos theta sin theta dtheta`.
    rows: Vec<[f64; 2]>,
    /// Per column: `integral of sin phi dphi`, `integral of cos phi dphi`.
    columns: Vec<[f64; 2]>,
    d_phi: f64,
}

impl TexelMoments {
    pub fn new(width: u32, height: u32) -> Self {
        let theta = |y: u32| PI * y as f64 / height as f64;
        let phi = |x: u32| 2.0 * PI * x as f64 / width as f64;
        let rows = (0..height)
            .map(|y| {
                let (t0, t1) = (theta(y), theta(y + 1));
                let sin2 = (t1 - t0) / 2.0 - ((2.0 * t1).sin() - (2.0 * t0).sin()) / 4.0;
                let cos_sin = (t1.sin().powi(2) - t0.sin().powi(2)) / 2.0;
                [sin2, cos_sin]
            })
            .collect();
        let columns = (0..width)
            .map(|x| {
                let (p0, p1) = (phi(x), phi(x + 1));
                [p0.cos() - p1.cos(), p1.sin() - p0.sin()]
            })
            .collect();
        TexelMoments {
            rows,
            columns,
            d_phi: 2.0 * PI / width as f64,
        }
    }

    /// `integral of w dOmega` over pixel (x, y), w = (sin t sin p, cos t, -sin t cos p).
    #[inline]
    pub fn moment(&self, x: u32, y: u32) -> [f64; 3] {
        let [sin2, cos_sin] = self.rows[y as usize];
        let [sin_phi, cos_phi] = self.columns[x as usize];
        [sin2 * sin_phi, cos_sin * self.d_phi, -sin2 * cos_phi]
    }
}

/// Map-space direction to texture coordinates, `u` in [0, 1), `v` in [0, 1].
#[inline]
pub fn direction_to_uv(d: Vec3) -> Vec2 {
    let d = d.normalize();
    let mut u = d.x.atan2(-d.z) / std::f32::consts::TAU;
    if u < 0.0 {
        u += 1.0;
    }
    if u >= 1.0 {
        u -= 1.0;
    }
    let v = d.y.clamp(-1.0, 1.0).acos() / std::f32::consts::PI;
    Vec2::new(u, v)
}

/// Texture coordinates to a map-space unit direction.
#[inline]
pub fn uv_to_direction(uv: Vec2) -> Vec3 {
    let phi = std::f32::consts::TAU * uv.x;
    let theta = std::f32::consts::PI * uv.y;
    let (sin_t, cos_t) = theta.sin_cos();
    let (sin_p, cos_p) = phi.sin_cos();
    Vec3::new(sin_t * sin_p, cos_t, -sin_t * cos_p)
}

/// Texture coordinates to a map-space unit direction, in double precision.
pub fn uv_to_direction_f64(u: f64, v: f64) -> [f64; 3] {
    let phi = 2.0 * PI * u;
    let theta = PI * v;
    [
        theta.sin() * phi.sin(),
        theta.cos(),
        -theta.sin() * phi.cos(),
    ]
}

/// A map-space unit direction to texture coordinates, in double precision
/// (`u = atan2(x, -z) / 2pi` wrapped into [0, 1), `v = acos(y) / pi`).
pub fn direction_to_uv_f64(d: [f64; 3]) -> [f64; 2] {
    let u = d[0].atan2(-d[2]) / (2.0 * PI);
    let u = if u < 0.0 { u + 1.0 } else { u };
    [u.min(1.0 - f64::EPSILON), d[1].clamp(-1.0, 1.0).acos() / PI]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn texel_moments_integrate_the_direction_exactly() {
        let (w, h) = (64u32, 32u32);
        let m = TexelMoments::new(w, h);
        let mut all = [0.0f64; 3];
        let mut upper = [0.0f64; 3];
        for y in 0..h {
            for x in 0..w {
                let t = m.moment(x, y);
                // Shorter than the solid angle, along the pixel's centre.
                let len = (t[0] * t[0] + t[1] * t[1] + t[2] * t[2]).sqrt();
                assert!(len <= row_solid_angle(w, h, y) * (1.0 + 1e-12));
                let c =
                    uv_to_direction_f64((x as f64 + 0.5) / w as f64, (y as f64 + 0.5) / h as f64);
                let cos = (t[0] * c[0] + t[1] * c[1] + t[2] * c[2]) / len;
                assert!(cos > 0.999, "pixel ({x}, {y}): {t:?} against {c:?}");
                for i in 0..3 {
                    all[i] += t[i];
                    if y < h / 2 {
                        upper[i] += t[i];
                    }
                }
            }
        }
        // The sphere's first moment vanishes; the upper hemisphere's is
        // (0, pi, 0): the cosine integral over it.
        for c in all {
            assert!(c.abs() < 1e-12, "{all:?}");
        }
        assert!(upper[0].abs() < 1e-12 && upper[2].abs() < 1e-12);
        assert!((upper[1] - PI).abs() < 1e-12, "{upper:?}");
        // Against a fine midpoint rule over one pixel.
        let (x, y) = (5u32, 3u32);
        let mut sum = [0.0f64; 3];
        let n = 200;
        for j in 0..n {
            for i in 0..n {
                let u = (x as f64 + (i as f64 + 0.5) / n as f64) / w as f64;
                let v = (y as f64 + (j as f64 + 0.5) / n as f64) / h as f64;
                let d = uv_to_direction_f64(u, v);
                let d_omega =
                    2.0 * PI * PI * (PI * v).sin() / (w as f64 * h as f64 * (n * n) as f64);
                for c in 0..3 {
                    sum[c] += d[c] * d_omega;
                }
            }
        }
        let exact = m.moment(x, y);
        for c in 0..3 {
            assert!(
                (sum[c] - exact[c]).abs() < 1e-6 * row_solid_angle(w, h, y),
                "{sum:?} vs {exact:?}"
            );
        }
    }

    #[test]
    fn mapping_matches_design_md() {
        // Image centre looks along +Z, u = 0.25 along +X, the seam along -Z, top row +Y.
        let close = |a: Vec3, b: Vec3| (a - b).length() < 1e-6;
        assert!(close(uv_to_direction(Vec2::new(0.5, 0.5)), Vec3::Z));
        assert!(close(uv_to_direction(Vec2::new(0.25, 0.5)), Vec3::X));
        assert!(close(uv_to_direction(Vec2::new(0.0, 0.5)), -Vec3::Z));
        assert!(close(uv_to_direction(Vec2::new(0.75, 0.5)), -Vec3::X));
        assert!(close(uv_to_direction(Vec2::new(0.3, 0.0)), Vec3::Y));
        let uv = direction_to_uv(Vec3::X);
        assert!((uv - Vec2::new(0.25, 0.5)).length() < 1e-6);
        let uv = direction_to_uv(-Vec3::Z);
        assert!(uv.x.abs() < 1e-6 && (uv.y - 0.5).abs() < 1e-6);
    }

    #[test]
    fn round_trip_direction_uv() {
        for i in 0..97 {
            for j in 1..50 {
                let uv = Vec2::new(i as f32 / 97.0, j as f32 / 50.0);
                let back = direction_to_uv(uv_to_direction(uv));
                assert!((back - uv).length() < 1e-5, "{uv} -> {back}");
            }
        }
    }

    #[test]
    fn solid_angles_sum_to_four_pi() {
        for (w, h) in [(2, 1), (64, 32), (1024, 512), (30, 7)] {
            let total: f64 = (0..h).map(|y| row_solid_angle(w, h, y) * w as f64).sum();
            assert!((total - 4.0 * PI).abs() < 1e-12, "{w}x{h}: {total}");
        }
        let m = EnvMap::uniform(64, 32, [1.0, 1.0, 1.0]);
        let i = m.integral();
        assert!((i[0] - 4.0 * PI).abs() < 1e-9);
    }

    #[test]
    fn invalid_texels_are_counted_and_zeroed() {
        let m = EnvMap::from_texels(
            "t",
            4,
            2,
            vec![
                [f32::NAN, 1.0, 1.0],
                [-1.0, 0.0, 0.0],
                [f32::INFINITY, 0.0, 0.0],
                [1.0, 1.0, 1.0],
                [0.0; 3],
                [0.0; 3],
                [0.0; 3],
                [0.0; 3],
            ],
        );
        assert_eq!(m.warnings, vec![EnvMapWarning::InvalidTexels { count: 3 }]);
        assert_eq!(m.texel(0, 0), [0.0, 1.0, 1.0]);
        assert_eq!(m.texel(1, 0), [0.0, 0.0, 0.0]);
    }

    #[test]
    fn rotation_turns_z_toward_x() {
        let t = EnvTransform {
            rotate_deg: 90.0,
            scale: 1.0,
        };
        let d = t.world_from_map() * Vec3::Z;
        assert!((d - Vec3::X).length() < 1e-6, "{d}");
        let back = t.map_from_world() * d;
        assert!((back - Vec3::Z).length() < 1e-6);
    }
}
