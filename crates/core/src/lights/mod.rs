//! Directional lights extracted from a map: a partition's regions turned
//! into lights (irradiance and direction), the options of a cut, and the
//! files ([`files`]) and figure ([`figure`]) they are shown in.
//!
//! Each region becomes one light whose RGB irradiance is the sum of
//! `L dOmega` over the region's pixels (f64), so the lights' irradiance sums
//! to the map's integral. Its direction is set by [`Placement`].

pub mod figure;
pub mod files;

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::color::luminance;
use crate::envmap::{EnvMap, EnvTransform, row_solid_angle, uv_to_direction_f64};
use crate::partition::{Method, PartitionError, Region, partition_map};

pub use figure::{auto_exposure, regions_figure};
pub use files::LightsError;

/// Where a region's light points.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Placement {
    /// The centroid of luminance x solid angle over the region's pixels (the paper).
    #[default]
    Centroid,
    /// The centre of the region's pixel rectangle.
    Center,
    /// The centroid weighted by luminance squared x solid angle, which pulls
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
}

impl LightSet {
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
    let row_omega: Vec<f64> = (0..h).map(|y| row_solid_angle(w, h, y)).collect();
    let lights: Vec<DirectionalLight> = regions
        .iter()
        .map(|r| {
            let mut rgb = [0.0f64; 3];
            // Weighted sums of pixel centres for the centroid.
            let (mut weight, mut wx, mut wy) = (0.0f64, 0.0f64, 0.0f64);
            let w_us = w as usize;
            for y in r.y0..r.y1 {
                let omega = row_omega[y as usize];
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
                    rgb[c] += row_rgb[c] * omega;
                }
                if placement == Placement::Center {
                    continue;
                }
                // Centroid weights: f32 within a row is ample for a position;
                // squared luminance needs f64 to stay finite.
                let (row_weight, row_wx) = if placement == Placement::Lum2 {
                    let (mut sw, mut swx) = (0.0f64, 0.0f64);
                    for (i, t) in row.iter().enumerate() {
                        let lum = luminance(*t) as f64;
                        sw += lum * lum;
                        swx += lum * lum * i as f64;
                    }
                    (sw, swx)
                } else {
                    let (mut sw, mut swx) = (0.0f32, 0.0f32);
                    for (i, t) in row.iter().enumerate() {
                        let lum = luminance(*t);
                        sw += lum;
                        swx += lum * i as f32;
                    }
                    (sw as f64, swx as f64)
                };
                weight += row_weight * omega;
                wx += (row_wx + row_weight * (r.x0 as f64 + 0.5)) * omega;
                wy += row_weight * omega * (y as f64 + 0.5);
            }
            let centre = (0.5 * (r.x0 + r.x1) as f64, 0.5 * (r.y0 + r.y1) as f64);
            let (px, py) = match placement {
                Placement::Center => centre,
                _ if weight > 0.0 => (wx / weight, wy / weight),
                _ => centre,
            };
            let (u, v) = (px / w as f64, py / h as f64);
            let d_map = glam::DVec3::from(uv_to_direction_f64(u, v));
            let d_world = (world_from_map * d_map).normalize();
            DirectionalLight {
                direction: d_world.to_array(),
                uv: [u, v],
                irradiance: rgb.map(|c| c * scale),
                region: *r,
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
    }
}
