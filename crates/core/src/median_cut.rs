//! Debevec's median cut (SIGGRAPH 2005 poster): partition an equirectangular
//! map into regions of equal energy and turn each region into a directional
//! light.
//!
//! The algorithm, as implemented here:
//!
//! 1. A summed-area table of luminance x solid angle gives any region's
//!    energy in O(1).
//! 2. A region is split across its longest dimension, where its width is
//!    measured in angle at the latitude of its middle row (the paper's
//!    cos-latitude correction): width `(x1 - x0) (2pi / W) sin(theta_mid)`,
//!    height `(y1 - y0) (pi / H)`. A region one pixel wide (or tall) is split
//!    along the other axis.
//! 3. The cut is the pixel boundary that divides the region's energy most
//!    nearly in half (a binary search on the table; ties go to the lower
//!    boundary). A region with no energy is cut at its middle. Both halves
//!    always keep at least one pixel.
//!
//! **Light counts.** For `n = 2^k` every region is split `k` times, level by
//! level: exactly the paper's partition. For other `n`, the map is first cut
//! into `2^floor(log2 n)` regions, then the remaining regions needed are made
//! by splitting, one at a time, the region of greatest energy (ties: the
//! earliest region). A one-pixel region cannot be split: at a level it is
//! carried over whole, and the shortfall is made up afterwards by splitting
//! the most energetic regions that can still be split. So the result always
//! has exactly `n` regions; `n` above the map's pixel count is an error.
//!
//! **Lights.** Each region becomes one light whose RGB irradiance is the sum
//! of `L dOmega` over the region's pixels (f64), so the lights' irradiance
//! sums to the map's integral. Its direction is the region's energy centroid
//! by default ([`Placement`]).

use std::f64::consts::PI;

use crate::color::luminance;
use crate::envmap::{EnvMap, EnvTransform, row_solid_angle, uv_to_direction_f64};
use crate::lights::{DirectionalLight, LightSet, MapInfo};
use crate::sat::SummedAreaTable;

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

/// How the map is partitioned.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// Debevec 2005: split at the energy median across the longest side.
    #[default]
    MedianCut,
    /// Viriyothai & Debevec 2009: split where the larger half's variance of direction is least.
    Variance,
}

impl Method {
    pub fn name(self) -> &'static str {
        match self {
            Method::MedianCut => "median-cut",
            Method::Variance => "variance",
        }
    }
}

impl std::str::FromStr for Method {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "median-cut" | "median_cut" | "mediancut" => Ok(Method::MedianCut),
            "variance" | "variance-minimization" => Ok(Method::Variance),
            other => Err(format!(
                "unknown method '{other}' (expected median-cut or variance)"
            )),
        }
    }
}

/// Cut a map into lights with either method.
pub fn cut_lights(
    map: &EnvMap,
    transform: &EnvTransform,
    method: Method,
    options: &MedianCutOptions,
) -> Result<LightSet, MedianCutError> {
    match method {
        Method::MedianCut => median_cut(map, transform, options),
        Method::Variance => crate::variance::variance_cut(map, transform, options),
    }
}

/// Options of [`median_cut`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MedianCutOptions {
    /// Number of lights (regions), at least 1.
    pub lights: usize,
    pub placement: Placement,
}

impl Default for MedianCutOptions {
    fn default() -> Self {
        MedianCutOptions {
            lights: 64,
            placement: Placement::Centroid,
        }
    }
}

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum MedianCutError {
    #[error("the light count must be at least 1")]
    NoLights,
    #[error(
        "{lights} lights were asked of a {width}x{height} map, which has only {} pixels; ask for fewer lights",
        *width as u64 * *height as u64
    )]
    TooManyLights {
        lights: usize,
        width: u32,
        height: u32,
    },
}

/// A rectangle of pixels `[x0, x1) x [y0, y1)`, never empty.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Region {
    pub x0: u32,
    pub y0: u32,
    pub x1: u32,
    pub y1: u32,
}

impl Region {
    pub fn width(&self) -> u32 {
        self.x1 - self.x0
    }
    pub fn height(&self) -> u32 {
        self.y1 - self.y0
    }
    pub fn pixels(&self) -> u64 {
        self.width() as u64 * self.height() as u64
    }
    pub fn contains_uv(&self, u: f64, v: f64, map_width: u32, map_height: u32) -> bool {
        let (x, y) = (u * map_width as f64, v * map_height as f64);
        x >= self.x0 as f64 && x <= self.x1 as f64 && y >= self.y0 as f64 && y <= self.y1 as f64
    }
}

/// The summed-area table median cut works on: luminance x solid angle per pixel.
pub fn energy_table(map: &EnvMap) -> SummedAreaTable {
    let (w, h) = (map.width() as usize, map.height() as usize);
    let texels = map.texels();
    let mut luminance_row = vec![0.0f32; w];
    SummedAreaTable::from_rows(w, h, |y, row| {
        let omega = map.row_solid_angle(y as u32);
        for (l, t) in luminance_row.iter_mut().zip(&texels[y * w..(y + 1) * w]) {
            *l = luminance(*t);
        }
        for (e, l) in row.iter_mut().zip(&luminance_row) {
            *e = *l as f64 * omega;
        }
    })
}

/// Partition the map into exactly `n` regions (see the module docs for the rule).
pub fn partition(table: &SummedAreaTable, n: usize) -> Result<Vec<Region>, MedianCutError> {
    let (w, h) = (table.width() as u32, table.height() as u32);
    partition_by(
        w,
        h,
        n,
        |r| split(table, r),
        |r| table.integral(r.x0, r.y0, r.x1, r.y1),
    )
}

/// The recursive partition both methods share: `n` regions of a `w x h`
/// map, whole levels first (every region split by `split`, as in the
/// paper), then the rest one at a time, each time splitting the region of
/// greatest `priority` that has more than one pixel. A region that cannot
/// be split is carried over whole.
pub fn partition_by(
    w: u32,
    h: u32,
    n: usize,
    split: impl Fn(&Region) -> Option<(Region, Region)>,
    priority: impl Fn(&Region) -> f64,
) -> Result<Vec<Region>, MedianCutError> {
    if n == 0 {
        return Err(MedianCutError::NoLights);
    }
    if n as u64 > w as u64 * h as u64 {
        return Err(MedianCutError::TooManyLights {
            lights: n,
            width: w,
            height: h,
        });
    }
    let mut regions = vec![Region {
        x0: 0,
        y0: 0,
        x1: w,
        y1: h,
    }];
    let levels = usize::BITS - 1 - n.leading_zeros();
    for _ in 0..levels {
        let mut next = Vec::with_capacity(regions.len() * 2);
        for r in &regions {
            match split(r) {
                Some((a, b)) => {
                    next.push(a);
                    next.push(b);
                }
                None => next.push(*r),
            }
        }
        regions = next;
    }
    while regions.len() < n {
        let (index, _) = regions
            .iter()
            .enumerate()
            .filter(|(_, r)| r.pixels() > 1)
            .map(|(i, r)| (i, priority(r)))
            .fold((usize::MAX, f64::NEG_INFINITY), |best, cur| {
                if cur.1 > best.1 { cur } else { best }
            });
        // n <= pixel count guarantees a splittable region exists.
        let (a, b) = split(&regions[index]).expect("region has more than one pixel");
        regions[index] = a;
        regions.insert(index + 1, b);
    }
    Ok(regions)
}

/// Split a region in two across its longest angular dimension, at the
/// energy median. `None` for a single pixel.
pub fn split(table: &SummedAreaTable, r: &Region) -> Option<(Region, Region)> {
    let (w, h) = (table.width() as f64, table.height() as f64);
    let (pw, ph) = (r.width(), r.height());
    if pw <= 1 && ph <= 1 {
        return None;
    }
    let theta_mid = PI * 0.5 * (r.y0 + r.y1) as f64 / h;
    let angular_width = pw as f64 * (2.0 * PI / w) * theta_mid.sin();
    let angular_height = ph as f64 * (PI / h);
    let across_x = if pw == 1 {
        false
    } else if ph == 1 {
        true
    } else {
        angular_width >= angular_height
    };
    if across_x {
        let cut = median(r.x0, r.x1, |c| table.integral(r.x0, r.y0, c, r.y1));
        Some((Region { x1: cut, ..*r }, Region { x0: cut, ..*r }))
    } else {
        let cut = median(r.y0, r.y1, |c| table.integral(r.x0, r.y0, r.x1, c));
        Some((Region { y1: cut, ..*r }, Region { y0: cut, ..*r }))
    }
}

/// The boundary `c` in `lo+1 ..= hi-1` where the monotone prefix energy
/// `below(c)` is nearest half of `below(hi)`.
fn median(lo: u32, hi: u32, below: impl Fn(u32) -> f64) -> u32 {
    debug_assert!(hi - lo >= 2);
    let total = below(hi);
    if total <= 0.0 {
        return lo + (hi - lo) / 2;
    }
    let half = 0.5 * total;
    // First boundary whose prefix reaches half the energy.
    let (mut a, mut b) = (lo + 1, hi - 1);
    while a < b {
        let mid = a + (b - a) / 2;
        if below(mid) >= half {
            b = mid;
        } else {
            a = mid + 1;
        }
    }
    let c = a;
    if c > lo + 1 && (half - below(c - 1)) <= (below(c) - half) {
        c - 1
    } else {
        c
    }
}

/// Cut a map into `options.lights` directional lights.
///
/// The partition is made in map space; light directions are returned in
/// world space (rotated by `transform`), and irradiance is scaled by
/// `transform.scale`.
pub fn median_cut(
    map: &EnvMap,
    transform: &EnvTransform,
    options: &MedianCutOptions,
) -> Result<LightSet, MedianCutError> {
    let table = energy_table(map);
    let regions = partition(&table, options.lights)?;
    Ok(lights_from_regions(
        map,
        transform,
        &regions,
        options.placement,
        "median-cut",
    ))
}

/// Turn a partition into lights: irradiance summed over each region, the
/// direction placed per `placement`.
pub fn lights_from_regions(
    map: &EnvMap,
    transform: &EnvTransform,
    regions: &[Region],
    placement: Placement,
    method: &str,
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
        method: method.to_string(),
        placement,
        lights,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gradient_map(w: u32, h: u32) -> EnvMap {
        let texels = (0..w * h)
            .map(|i| {
                let (x, y) = (i % w, i / w);
                let v = 0.1 + (x as f32 / w as f32) * 3.0 + (y as f32 / h as f32);
                [v, 0.5 * v, 0.25]
            })
            .collect();
        EnvMap::from_texels("gradient", w, h, texels)
    }

    #[test]
    fn counts_are_exact_for_any_n() {
        let map = gradient_map(64, 32);
        let table = energy_table(&map);
        for n in [1, 2, 3, 5, 7, 16, 17, 100, 2048] {
            let regions = partition(&table, n).unwrap();
            assert_eq!(regions.len(), n);
            let pixels: u64 = regions.iter().map(Region::pixels).sum();
            assert_eq!(pixels, 64 * 32);
        }
        assert_eq!(partition(&table, 0), Err(MedianCutError::NoLights));
        assert!(partition(&table, 64 * 32 + 1).is_err());
    }

    #[test]
    fn power_of_two_is_the_level_by_level_partition() {
        let map = gradient_map(64, 32);
        let table = energy_table(&map);
        let mut level = vec![Region {
            x0: 0,
            y0: 0,
            x1: 64,
            y1: 32,
        }];
        for k in 1..=6 {
            level = level
                .iter()
                .flat_map(|r| {
                    let (a, b) = split(&table, r).unwrap();
                    [a, b]
                })
                .collect();
            assert_eq!(partition(&table, 1 << k).unwrap(), level);
        }
    }

    #[test]
    fn one_pixel_regions_are_carried_and_made_up() {
        // A 2x1 map cut into 2 lights, then a 4x2 map into all its 8 pixels.
        let map = gradient_map(4, 2);
        let table = energy_table(&map);
        let regions = partition(&table, 8).unwrap();
        assert!(regions.iter().all(|r| r.pixels() == 1));
        let map = EnvMap::from_texels("bright corner", 4, 2, {
            let mut t = vec![[0.0; 3]; 8];
            t[0] = [100.0; 3];
            t
        });
        let table = energy_table(&map);
        for n in 1..=8 {
            let regions = partition(&table, n).unwrap();
            assert_eq!(regions.len(), n);
            assert!(regions.iter().all(|r| r.pixels() >= 1));
        }
    }
}
