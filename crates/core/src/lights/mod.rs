//! Directional lights extracted from a map: a partition's regions turned
//! into lights (irradiance and direction), the options of a cut, and the
//! files ([`files`]) and figure ([`figure`]) they are shown in.
//!
//! Each region becomes one light whose RGB irradiance is the sum of
//! `L dOmega` over the region's pixels (f64), so the lights' irradiance sums
//! to the map's integral. Its direction is set by [`Placement`]: by default
//! the region's energy centroid over the sphere, a mean of unit vectors (not
//! a centroid in (u, v), which points wide regions near the poles the wrong
//! way); `uv` is then that direction's texture coordinates, which may lie
//! outside a region that wraps far around a pole.

pub mod figure;
pub mod files;
pub mod split;
pub mod sun;

use std::f64::consts::PI;

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::color::luminance;
use crate::envmap::{
    EnvMap, EnvTransform, direction_to_uv_f64, row_solid_angle, uv_to_direction_f64,
};
use crate::partition::{Method, PartitionError, Region, partition_map};

pub use figure::{auto_exposure, regions_figure};

/// The mean radiance of the texels at `positions` (black for none): the
/// ring around a region that a sun is taken from, which fills it.
pub(crate) fn ring_mean(map: &EnvMap, positions: impl IntoIterator<Item = (u32, u32)>) -> [f64; 3] {
    let (mut sum, mut count) = ([0.0f64; 3], 0usize);
    for (x, y) in positions {
        let t = map.texel(x, y);
        for c in 0..3 {
            sum[c] += t[c] as f64;
        }
        count += 1;
    }
    match count {
        0 => [0.0; 3],
        n => sum.map(|c| c / n as f64),
    }
}

/// A texel split into what stays in the residual, `min(L, fill)`, and
/// what is taken into a sun: `L - kept`, so that the two add up to `L`.
pub(crate) fn take_above(texel: [f32; 3], fill: [f64; 3]) -> ([f32; 3], [f64; 3]) {
    let kept = [0, 1, 2].map(|c| (texel[c] as f64).min(fill[c]) as f32);
    let taken = [0, 1, 2].map(|c| texel[c] as f64 - kept[c] as f64);
    (kept, taken)
}
pub use files::LightsError;
pub use split::{SunSplit, split_sun};
pub use sun::{Sun, SunError, SunFound, SunOptions, find_sun};

/// Where a region's light points.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Placement {
    /// The energy centroid over the sphere: the normalised sum of
    /// `Y dOmega d` over the region's texels (`d` the texel's direction).
    #[default]
    Centroid,
    /// The centre of the region's pixel rectangle.
    Center,
    /// The same over directions with `Y^2 dOmega` weights, which pulls
    /// the light toward the region's brightest texels.
    Lum2,
}

impl Placement {
    pub fn name(self) -> &'static str {
        match self {
            Placement::Centroid => "centroid",
            Placement::Center => "center",
            Placement::Lum2 => "lum2",
        }
    }
}

impl std::str::FromStr for Placement {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "centroid" => Ok(Placement::Centroid),
            "center" | "centre" => Ok(Placement::Center),
            "lum2" => Ok(Placement::Lum2),
            other => Err(format!(
                "unknown placement '{other}' (expected centroid, center or lum2)"
            )),
        }
    }
}

/// How a map is cut into lights.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CutOptions {
    /// Number of lights (regions), at least 1.
    pub lights: usize,
    pub placement: Placement,
    pub method: Method,
}

impl Default for CutOptions {
    fn default() -> Self {
        CutOptions {
            lights: 64,
            placement: Placement::Centroid,
            method: Method::MedianCut,
        }
    }
}

/// Cut a map into `options.lights` directional lights.
///
/// The partition is made in map space; light directions are returned in
/// world space (rotated by `transform`), and irradiance is scaled by
/// `transform.scale`.
pub fn cut_lights(
    map: &EnvMap,
    transform: &EnvTransform,
    options: &CutOptions,
) -> Result<LightSet, PartitionError> {
    let regions = partition_map(map, options.method, options.lights)?;
    Ok(lights_from_regions(
        map,
        transform,
        &regions,
        options.placement,
        options.method,
    ))
}

/// One directional light: all the energy of one region of the map.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DirectionalLight {
    /// Unit vector toward the light, in world space.
    pub direction: [f64; 3],
    /// Texture coordinates of the light in the (unrotated) map.
    pub uv: [f64; 2],
    /// RGB irradiance on a surface facing the light: `sum L dOmega` over the region.
    pub irradiance: [f64; 3],
    /// The region of the map, in pixels, `x1`/`y1` exclusive.
    pub region: Region,
    /// The light's size: the angular diameter, in degrees, of the cone with
    /// the region's solid angle (0 for a point direction).
    #[serde(default)]
    pub angle_deg: f64,
}

/// Which map the lights came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MapInfo {
    pub path: String,
    pub width: u32,
    pub height: u32,
    /// `sum L dOmega` over the whole map (RGB), scale applied.
    pub integral: [f64; 3],
}

/// The result of cutting a map: what `lights.json` holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LightSet {
    pub map: MapInfo,
    pub method: Method,
    pub placement: Placement,
    pub lights: Vec<DirectionalLight>,
    /// The engine rig (`lights --sun`): one sun and the ambient light of
    /// the map without it. Absent from a plain cut's file.
    #[serde(flatten, default, skip_serializing_if = "Option::is_none")]
    pub engine: Option<EngineRig>,
}

/// What `lights --sun` adds to `lights.json` (fields fixed by
/// docs/design.md; more may be added).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EngineRig {
    /// The sun, or null for a map without one.
    pub sun: Option<SunLight>,
    pub ambient: Ambient,
}

/// The sun as one directional light.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SunLight {
    /// Unit vector toward the sun, world space.
    pub direction: [f64; 3],
    /// RGB irradiance at normal incidence, the lights' units.
    pub irradiance: [f64; 3],
    /// Angular diameter, degrees.
    pub angle_deg: f64,
    /// Its luminance-weighted irradiance (Rec. 709 Y of `irradiance`):
    /// illuminance in lux when the map's radiance is in nits.
    #[serde(default)]
    pub illuminance: f64,
    /// False when the sun is no wider than a texel of the map, so that
    /// `angle_deg` is a bound (the texel's size), not a measurement.
    #[serde(default = "yes")]
    pub resolved: bool,
    /// Its share of the map's luminous energy.
    #[serde(default)]
    pub share: f64,
    /// How many texels it was taken from.
    #[serde(default)]
    pub texels: usize,
}

fn yes() -> bool {
    true
}

/// The ambient light: the residual map and its order-2 spherical
/// harmonics (`crate::sh`: basis, order and normalisation of
/// docs/design.md), and those of the whole map for comparison.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Ambient {
    /// The residual map (the map without the sun), as written.
    pub residual: String,
    /// `L_i` of the residual.
    pub sh9_radiance: [[f64; 3]; 9],
    /// `E_i = A_l L_i` of the residual: `E(n) ~ sum_i E_i Y_i(n)`.
    pub sh9_irradiance: [[f64; 3]; 9],
    /// `L_i` of the whole map, sun included.
    #[serde(default)]
    pub map_sh9_radiance: [[f64; 3]; 9],
    /// `E_i` of the whole map, sun included.
    #[serde(default)]
    pub map_sh9_irradiance: [[f64; 3]; 9],
    /// The basis in words, for whoever reads the file.
    #[serde(default)]
    pub sh9_basis: String,
    /// The residual is in the map's own frame and units: light with it
    /// turned this many degrees about +Y (`--env-rotate`) ...
    #[serde(default)]
    pub rotate_deg: f64,
    /// ... and scaled by this (`--env-scale`), as the sun and the
    /// coefficients already are.
    #[serde(default = "one")]
    pub scale: f64,
}

fn one() -> f64 {
    1.0
}

impl LightSet {
    /// The same lights as point directions (every `angle_deg` 0).
    pub fn as_points(mut self) -> Self {
        for l in &mut self.lights {
            l.angle_deg = 0.0;
        }
        self
    }

    /// Sum of the lights' irradiance (RGB).
    pub fn total_irradiance(&self) -> [f64; 3] {
        let mut total = [0.0; 3];
        for l in &self.lights {
            for c in 0..3 {
                total[c] += l.irradiance[c];
            }
        }
        total
    }

    /// Diffuse irradiance at a surface with unit normal `n`:
    /// `sum_k E_k max(0, n . l_k)`, no shadowing.
    pub fn irradiance_at(&self, n: DVec3) -> [f64; 3] {
        let mut e = [0.0; 3];
        for l in &self.lights {
            let cos = n.dot(DVec3::from(l.direction)).max(0.0);
            for c in 0..3 {
                e[c] += l.irradiance[c] * cos;
            }
        }
        e
    }
}

/// Turn a partition into lights: irradiance summed over each region, the
/// direction placed per `placement`.
pub fn lights_from_regions(
    map: &EnvMap,
    transform: &EnvTransform,
    regions: &[Region],
    placement: Placement,
    method: Method,
) -> LightSet {
    let (w, h) = (map.width(), map.height());
    let world_from_map = transform.world_from_map().as_dmat3();
    let scale = transform.scale as f64;
    let rows: Vec<RowGeometry> = (0..h).map(|y| RowGeometry::new(w, h, y)).collect();
    // sin and cos of the longitude of each column's centre.
    let columns: Vec<(f64, f64)> = (0..w)
        .map(|x| (2.0 * PI * (x as f64 + 0.5) / w as f64).sin_cos())
        .collect();
    let lights: Vec<DirectionalLight> = regions
        .iter()
        .map(|r| {
            let mut rgb = [0.0f64; 3];
            // The weighted sum of texel directions, for the centroid.
            let mut sum = DVec3::ZERO;
            let w_us = w as usize;
            for y in r.y0..r.y1 {
                let row_geometry = &rows[y as usize];
                let start = y as usize * w_us;
                let row = &map.texels()[start + r.x0 as usize..start + r.x1 as usize];
                // Irradiance in f64: it must sum to the map's integral exactly.
                let mut row_rgb = [0.0f64; 3];
                for t in row {
                    row_rgb[0] += t[0] as f64;
                    row_rgb[1] += t[1] as f64;
                    row_rgb[2] += t[2] as f64;
                }
                for c in 0..3 {
                    rgb[c] += row_rgb[c] * row_geometry.omega;
                }
                if placement == Placement::Center {
                    continue;
                }
                // Within a row theta is fixed: sum the weights and their
                // longitude sines and cosines, then turn them into a vector.
                let (mut weight, mut weight_sin, mut weight_cos) = (0.0f64, 0.0f64, 0.0f64);
                for (t, &(sin_phi, cos_phi)) in row.iter().zip(&columns[r.x0 as usize..]) {
                    let lum = luminance(*t) as f64;
                    let wt = if placement == Placement::Lum2 {
                        lum * lum
                    } else {
                        lum
                    };
                    weight += wt;
                    weight_sin += wt * sin_phi;
                    weight_cos += wt * cos_phi;
                }
                let (sin_theta, cos_theta) = (row_geometry.sin_theta, row_geometry.cos_theta);
                sum += row_geometry.omega
                    * DVec3::new(
                        sin_theta * weight_sin,
                        cos_theta * weight,
                        -sin_theta * weight_cos,
                    );
            }
            let centre = uv_to_direction_f64(
                0.5 * (r.x0 + r.x1) as f64 / w as f64,
                0.5 * (r.y0 + r.y1) as f64 / h as f64,
            );
            // A region whose energy has no mean direction (none at all, or
            // spread evenly around it) falls back to its centre.
            let d_map = match placement {
                Placement::Center => DVec3::from(centre),
                _ => sum.try_normalize().unwrap_or(DVec3::from(centre)),
            };
            let d_world = (world_from_map * d_map).normalize();
            let solid_angle: f64 = rows[r.y0 as usize..r.y1 as usize]
                .iter()
                .map(|row| row.omega * r.width() as f64)
                .sum();
            DirectionalLight {
                direction: d_world.to_array(),
                uv: direction_to_uv_f64(d_map.to_array()),
                irradiance: rgb.map(|c| c * scale),
                region: *r,
                angle_deg: cone_diameter_deg(solid_angle),
            }
        })
        .collect();
    // The regions tile the map, so their sums are the map's integral (tests
    // check this against `EnvMap::integral`, computed independently).
    let mut integral = [0.0f64; 3];
    for l in &lights {
        for c in 0..3 {
            integral[c] += l.irradiance[c];
        }
    }
    LightSet {
        map: MapInfo {
            path: map.name.clone(),
            width: w,
            height: h,
            integral,
        },
        method,
        placement,
        lights,
        engine: None,
    }
}

/// What every texel of one map row shares: its solid angle and colatitude.
struct RowGeometry {
    omega: f64,
    sin_theta: f64,
    cos_theta: f64,
}

impl RowGeometry {
    fn new(w: u32, h: u32, y: u32) -> Self {
        let (sin_theta, cos_theta) = (PI * (y as f64 + 0.5) / h as f64).sin_cos();
        RowGeometry {
            omega: row_solid_angle(w, h, y),
            sin_theta,
            cos_theta,
        }
    }
}

/// The angular diameter (degrees) of the cone that subtends `solid_angle`:
/// `Omega = 2 pi (1 - cos(alpha))`, diameter `2 alpha`.
pub fn cone_diameter_deg(solid_angle: f64) -> f64 {
    let cos_alpha = (1.0 - solid_angle / (2.0 * PI)).clamp(-1.0, 1.0);
    2.0 * cos_alpha.acos().to_degrees()
}
