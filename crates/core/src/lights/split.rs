//! The sun taken out of its map: the K densest median cut regions (the
//! highest mean radiance: median cut's regions carry equal energy, so a
//! sun is a cluster of small ones) become lights, and their texels in a residual map are replaced by the
//! sky around them, so that the residual map plus the lights integrate to
//! the original map exactly. The sun then casts real (delta-light) shadows
//! while the rest of the map stays image-based light.
//!
//! **Inpainting.** Each region's texels take, channel by channel, the mean
//! radiance of the one-texel ring just outside the region (longitude wraps,
//! rows stop at the poles; texels of other removed regions are left out),
//! but never more than the texel had: `residual = min(L, ring mean)`. What
//! was taken, `L - residual >= 0`, is the light: its irradiance is the sum
//! of that times dOmega over the region, its direction the centroid of
//! that energy over the sphere, its size the region's cone.

use glam::DVec3;

use super::{CutOptions, DirectionalLight, LightSet, MapInfo, cone_diameter_deg, cut_lights};
use crate::color::luminance_f64;
use crate::envmap::{
    EnvMap, EnvTransform, direction_to_uv_f64, row_solid_angle, uv_to_direction_f64,
};
use crate::partition::{PartitionError, Region};

/// The lights taken out of a map and what is left of it.
pub struct SunSplit {
    /// The K lights (the removed energy), in world space.
    pub lights: LightSet,
    /// The map without them, in map space (the transform is not applied).
    pub residual: EnvMap,
}

/// How a region counts as part of the sun when no count is given: its mean
/// radiance is at least this many times the median region's.
pub const SUN_DENSITY_RATIO: f64 = 10.0;

/// Take the `k` densest regions of the cut `options` asks for out of
/// `map` (see the module docs); `None` takes every region at least
/// [`SUN_DENSITY_RATIO`] times as dense as the median region (at most half
/// of them, at least one).
pub fn split_sun(
    map: &EnvMap,
    transform: &EnvTransform,
    options: &CutOptions,
    k: Option<usize>,
) -> Result<SunSplit, PartitionError> {
    let cut = cut_lights(map, &EnvTransform::default(), options)?;
    // Median cut's regions carry equal energy: the sun's are the small,
    // dense ones. Rank by mean radiance (energy over solid angle).
    let density: Vec<f64> = cut
        .lights
        .iter()
        .map(|l| {
            let r = l.region;
            let omega: f64 = (r.y0..r.y1)
                .map(|y| row_solid_angle(map.width(), map.height(), y) * r.width() as f64)
                .sum();
            luminance_f64(l.irradiance) / omega
        })
        .collect();
    let mut order: Vec<usize> = (0..cut.lights.len()).collect();
    order.sort_by(|&a, &b| density[b].total_cmp(&density[a]));
    let k = k.unwrap_or_else(|| {
        let median = density[order[order.len() / 2]];
        order
            .iter()
            .take_while(|&&i| density[i] >= SUN_DENSITY_RATIO * median)
            .count()
            .clamp(1, (order.len() / 2).max(1))
    });
    let chosen: Vec<Region> = order
        .iter()
        .take(k)
        .map(|&i| cut.lights[i].region)
        .collect();
    let (w, h) = (map.width(), map.height());
    let inside = |x: u32, y: u32| {
        chosen
            .iter()
            .any(|r| x >= r.x0 && x < r.x1 && y >= r.y0 && y < r.y1)
    };
    let mut residual = map.clone();
    residual.name = format!(
        "{} without its {} brightest regions",
        map.name,
        chosen.len()
    );
    residual.warnings.clear();
    let world_from_map = transform.world_from_map().as_dmat3();
    let scale = transform.scale as f64;
    let mut lights = Vec::new();
    for r in &chosen {
        // The ring: the texels just outside the region, longitude wrapping.
        let (x0, x1, y0, y1) = (r.x0 as i64, r.x1 as i64, r.y0 as i64, r.y1 as i64);
        let rows = (x0 - 1..=x1).flat_map(|x| [(x, y0 - 1), (x, y1)]);
        let columns = (y0..y1).flat_map(|y| [(x0 - 1, y), (x1, y)]);
        let ring = rows
            .chain(columns)
            .filter(|&(_, y)| (0..h as i64).contains(&y))
            .map(|(x, y)| (x.rem_euclid(w as i64) as u32, y as u32))
            .filter(|&(x, y)| !inside(x, y));
        let fill = super::ring_mean(map, ring);
        let mut irradiance = [0.0f64; 3];
        let mut centroid = DVec3::ZERO;
        let mut solid_angle = 0.0;
        for y in r.y0..r.y1 {
            let omega = row_solid_angle(w, h, y);
            solid_angle += omega * r.width() as f64;
            for x in r.x0..r.x1 {
                let (kept, taken) = super::take_above(map.texel(x, y), fill);
                *residual.texel_mut(x, y) = kept;
                for c in 0..3 {
                    irradiance[c] += taken[c] * omega;
                }
                let d = DVec3::from(uv_to_direction_f64(
                    (x as f64 + 0.5) / w as f64,
                    (y as f64 + 0.5) / h as f64,
                ));
                centroid += luminance_f64(taken) * omega * d;
            }
        }
        let centre = DVec3::from(uv_to_direction_f64(
            0.5 * (r.x0 + r.x1) as f64 / w as f64,
            0.5 * (r.y0 + r.y1) as f64 / h as f64,
        ));
        let d_map = centroid.try_normalize().unwrap_or(centre);
        lights.push(DirectionalLight {
            direction: (world_from_map * d_map).normalize().to_array(),
            uv: direction_to_uv_f64(d_map.to_array()),
            irradiance: irradiance.map(|c| c * scale),
            region: *r,
            angle_deg: cone_diameter_deg(solid_angle),
        });
    }
    // The field keeps its meaning: the whole (original) map's integral.
    let integral = map.integral().map(|c| c * scale);
    Ok(SunSplit {
        lights: LightSet {
            map: MapInfo {
                path: map.name.clone(),
                width: w,
                height: h,
                integral,
            },
            method: cut.method,
            placement: cut.placement,
            lights,
            engine: None,
        },
        residual,
    })
}
