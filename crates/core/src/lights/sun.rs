//! One sun taken out of a map, as real-time engines want it: a single
//! directional light (direction, irradiance, angular diameter) and the map
//! without it, whose ambient light ([`crate::sh`]) and reflections the
//! engine draws from the map's other texels. Sun plus residual integrate
//! to the original map exactly.
//!
//! **Which texels are the sun.** A texel is bright enough when its
//! luminance is at least [`SunOptions::threshold`] times the map's median
//! texel luminance (weighted by solid angle, over the texels that have
//! light: a sky-only map's black lower half does not count). The sun is the connected set
//! of bright texels that holds the brightest one: 8-neighbours, longitude
//! wrapping across the seam and rows continuing across each pole (texel
//! `x` of the top row touches texels `x + W/2` of the same row). Other
//! bright patches (a window's reflection, a second lamp) stay in the map.
//! The patch then takes in the texels around it, one texel deep, so that
//! the faint edge of the sun's disk (texels it barely covers, below the
//! threshold) goes with it: they give only what they hold above the ring
//! beyond them.
//!
//! A map has no sun when no texel is bright enough, when the patch holds
//! less than [`SunOptions::min_share`] of the map's luminous energy (an
//! overcast sky's brightest cloud), or when it is too wide to be a sun
//! ([`SunOptions::max_angle_deg`], measured as below): the sun is 0.53
//! degrees across, and a capture's lens and resolution blur it to a few
//! degrees, while a studio's softbox, a window or a lit cloud is wider.
//!
//! **Residual and energy.** The patch's texels keep, channel by channel,
//! the mean of the one-texel ring around the patch (the sky beside the
//! sun), or less where they had less: `residual = min(L, ring mean)`, as
//! [`super::split`] fills its regions. What was taken, `L - residual`,
//! summed with each texel's solid angle, is the sun's irradiance.
//!
//! **Direction and size.** The direction is the normalised mean of the
//! texel directions weighted by the energy taken from each (a mean of unit
//! vectors over the sphere, so a sun near a pole or across the seam is
//! placed right). The angular diameter is that of the uniform disk with
//! the same spread: over a disk of angular radius `r`, `1 - cos` of the
//! angle to its centre is uniform on `[0, 1 - cos r]`, so its energy-
//! weighted mean `m` gives `cos r = 1 - 2 m`. Binning the disk into texels
//! adds each texel's own spread, `(du^2 + dv^2) / 12` in squared radians
//! for a texel `du` wide and `dv` high (`du` the longitude step times
//! `sin theta`), which is taken off `m` (halved, as `1 - cos a ~ a^2 / 2`)
//! before the diameter is computed. A sun no bigger than a texel is not
//! resolved: its diameter is then reported as at most a texel's
//! ([`Sun::resolved`] false).

use std::collections::VecDeque;
use std::f64::consts::PI;

use glam::DVec3;

use crate::color::luminance_f64;
use crate::envmap::{
    EnvMap, EnvMapWarning, EnvTransform, direction_to_uv_f64, row_solid_angle, uv_to_direction_f64,
};

/// How a sun is looked for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SunOptions {
    /// A texel may be part of the sun when its luminance is at least this
    /// many times the map's median texel luminance.
    pub threshold: f64,
    /// A patch wider than this (its measured angular diameter, degrees)
    /// is not a sun.
    pub max_angle_deg: f64,
    /// Nor one that holds less than this share of the map's luminous
    /// energy (`sum Y dOmega`).
    pub min_share: f64,
}

impl Default for SunOptions {
    fn default() -> Self {
        SunOptions {
            threshold: 100.0,
            max_angle_deg: 6.0,
            min_share: 0.1,
        }
    }
}

/// The smallest map a sun is looked for in: texels at most 360/64 = 5.6
/// degrees wide.
pub const MIN_SUN_MAP_WIDTH: u32 = 64;

/// The sun of a map.
#[derive(Debug, Clone, PartialEq)]
pub struct Sun {
    /// Unit vector toward the sun, in world space.
    pub direction: [f64; 3],
    /// Its texture coordinates in the (unrotated) map.
    pub uv: [f64; 2],
    /// RGB irradiance on a surface facing it: `sum (L - residual) dOmega`
    /// over its texels (scale applied).
    pub irradiance: [f64; 3],
    /// Angular diameter, degrees (see the module docs).
    pub angle_deg: f64,
    /// False when the sun is no wider than a texel: `angle_deg` is then
    /// the texel's size, a bound rather than a measurement.
    pub resolved: bool,
    /// How many texels it was taken from.
    pub texels: usize,
    /// Its share of the map's luminous energy.
    pub share: f64,
    /// The bounding rectangle of its texels, in pixels (`x1`/`y1`
    /// exclusive; for a sun across the seam, the whole width).
    pub region: crate::partition::Region,
}

/// What was found: the sun (if any), the map without it, and why there is
/// none when there is none.
pub struct SunFound {
    pub sun: Option<Sun>,
    /// The map without the sun, in map space (the transform is not
    /// applied); the map itself when there is no sun.
    pub residual: EnvMap,
    /// Why there is no sun, for people (`None` when there is one).
    pub no_sun: Option<String>,
}

/// Why a map cannot be searched for a sun.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SunError {
    #[error(
        "a {width}x{height} map is too small to find a sun in (its texels are {degrees:.1} degrees wide; at least {MIN_SUN_MAP_WIDTH} texels across are needed)"
    )]
    TooSmall {
        width: u32,
        height: u32,
        degrees: f64,
    },
    #[error(
        "the sun is clipped: {count} of its texels have R = G = B = {value}, the largest value in the map, so its energy was cut off when the map was made; a sun needs a map that holds its full radiance (an HDR capture with exposures short enough for the sun)"
    )]
    Clipped { count: usize, value: f32 },
    #[error(
        "{count} texels of the map are NaN, infinite, negative or clamped, so the sun's energy cannot be measured; repair the map first"
    )]
    DamagedTexels { count: u64 },
}

/// Look for the sun of `map` (see the module docs).
pub fn find_sun(
    map: &EnvMap,
    transform: &EnvTransform,
    options: &SunOptions,
) -> Result<SunFound, SunError> {
    let (w, h) = (map.width(), map.height());
    if w < MIN_SUN_MAP_WIDTH || h < MIN_SUN_MAP_WIDTH / 2 {
        return Err(SunError::TooSmall {
            width: w,
            height: h,
            degrees: 360.0 / w as f64,
        });
    }
    let damaged: u64 = map
        .warnings
        .iter()
        .map(|warning| match warning {
            EnvMapWarning::InvalidTexels { count } | EnvMapWarning::ClampedTexels { count } => {
                *count
            }
            EnvMapWarning::NotTwoToOne { .. } => 0,
        })
        .sum();
    if damaged > 0 {
        return Err(SunError::DamagedTexels { count: damaged });
    }
    let none = |why: String| SunFound {
        sun: None,
        residual: map.clone(),
        no_sun: Some(why),
    };
    let lum: Vec<f64> = map
        .texels()
        .iter()
        .map(|&t| luminance_f64(t.map(f64::from)))
        .collect();
    let omega: Vec<f64> = (0..h).map(|y| row_solid_angle(w, h, y)).collect();
    let total: f64 = (0..h as usize)
        .map(|y| {
            omega[y]
                * lum[y * w as usize..(y + 1) * w as usize]
                    .iter()
                    .sum::<f64>()
        })
        .sum();
    let median = weighted_median(&lum, &omega, w as usize);
    let (peak_index, &peak) = lum
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(b.1))
        .expect("a map has texels");
    if peak <= 0.0 || total <= 0.0 {
        return Ok(none("the map is black".into()));
    }
    let level = options.threshold * median;
    if peak < level {
        return Ok(none(format!(
            "no texel is {} times the median luminance ({median:.4e}); the brightest is {:.1} times",
            options.threshold,
            peak / median
        )));
    }
    let patch = dilated(bright_patch(&lum, w, h, peak_index, level), w, h);

    // The ring around the patch fills it.
    let inside: std::collections::HashSet<usize> = patch.iter().copied().collect();
    let mut seen = std::collections::HashSet::new();
    let ring = patch
        .iter()
        .flat_map(|&i| neighbours(i, w, h))
        .filter(|n| !inside.contains(n) && seen.insert(*n))
        .map(|n| ((n % w as usize) as u32, (n / w as usize) as u32));
    let fill = super::ring_mean(map, ring);
    let mut residual = map.clone();
    residual.name = format!("{} without its sun", map.name);
    residual.warnings.clear();
    let mut irradiance = [0.0f64; 3];
    let mut weighted = DVec3::ZERO;
    let mut taken_texels = Vec::with_capacity(patch.len());
    for &i in &patch {
        let (x, y) = ((i % w as usize) as u32, (i / w as usize) as u32);
        let (kept, taken) = super::take_above(map.texel(x, y), fill);
        *residual.texel_mut(x, y) = kept;
        let o = omega[y as usize];
        for c in 0..3 {
            irradiance[c] += taken[c] * o;
        }
        let energy = luminance_f64(taken) * o;
        let d = texel_direction(x, y, w, h);
        weighted += energy * d;
        taken_texels.push((x, y, energy, d));
    }
    let taken_y = luminance_f64(irradiance);
    let share = taken_y / total;
    if share < options.min_share {
        return Ok(none(format!(
            "the brightest patch holds {:.1} % of the map's light, less than a sun's {:.0} %",
            100.0 * share,
            100.0 * options.min_share
        )));
    }
    let Some(d_map) = weighted.try_normalize() else {
        return Ok(none("the brightest patch has no mean direction".into()));
    };
    // The spread: the energy-weighted mean of 1 - cos to the centre, less
    // the texels' own.
    let (mut spread, mut texel_spread) = (0.0f64, 0.0f64);
    for &(_, y, energy, d) in &taken_texels {
        spread += energy * (1.0 - d.dot(d_map));
        let sin_theta = (PI * (y as f64 + 0.5) / h as f64).sin();
        let du = 2.0 * PI / w as f64 * sin_theta;
        let dv = PI / h as f64;
        texel_spread += energy * (du * du + dv * dv) / 24.0;
    }
    let energy: f64 = taken_texels.iter().map(|t| t.2).sum();
    let m = (spread - texel_spread) / energy;
    // A texel's size at the sun, the bound for one that is not resolved.
    let (_, y_sun) = uv_to_texel(direction_to_uv_f64(d_map.to_array()), w, h);
    let texel_deg = super::cone_diameter_deg(omega[y_sun as usize]);
    let measured_deg = if m > 0.0 {
        2.0 * (1.0 - 2.0 * m).clamp(-1.0, 1.0).acos().to_degrees()
    } else {
        0.0
    };
    let resolved = measured_deg > texel_deg;
    if measured_deg > options.max_angle_deg {
        return Ok(none(format!(
            "the brightest patch is {measured_deg:.1} degrees across, wider than a sun ({} at most): a lamp, a window or a cloud",
            options.max_angle_deg
        )));
    }
    clipped(map, &patch)?;
    let scale = transform.scale as f64;
    let world_from_map = transform.world_from_map().as_dmat3();
    Ok(SunFound {
        sun: Some(Sun {
            direction: (world_from_map * d_map).normalize().to_array(),
            uv: direction_to_uv_f64(d_map.to_array()),
            irradiance: irradiance.map(|c| c * scale),
            angle_deg: if resolved { measured_deg } else { texel_deg },
            resolved,
            texels: patch.len(),
            share,
            region: bounds(&patch, w),
        }),
        residual,
        no_sun: None,
    })
}

/// The median of the positive values of `lum`, each texel weighted by its
/// row's solid angle.
fn weighted_median(lum: &[f64], omega: &[f64], w: usize) -> f64 {
    let mut pairs: Vec<(f64, f64)> = lum
        .iter()
        .enumerate()
        .filter(|(_, l)| **l > 0.0)
        .map(|(i, &l)| (l, omega[i / w]))
        .collect();
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let half = 0.5 * pairs.iter().map(|p| p.1).sum::<f64>();
    let mut acc = 0.0;
    for (l, o) in pairs {
        acc += o;
        if acc >= half {
            return l;
        }
    }
    0.0
}

/// The 8-connected texels of luminance at least `level` around `start`.
fn bright_patch(lum: &[f64], w: u32, h: u32, start: usize, level: f64) -> Vec<usize> {
    let mut seen = vec![false; lum.len()];
    let mut patch = Vec::new();
    let mut queue = VecDeque::from([start]);
    seen[start] = true;
    while let Some(i) = queue.pop_front() {
        patch.push(i);
        for n in neighbours(i, w, h) {
            if !seen[n] && lum[n] >= level {
                seen[n] = true;
                queue.push_back(n);
            }
        }
    }
    patch
}

/// `patch` and the texels that touch it.
fn dilated(mut patch: Vec<usize>, w: u32, h: u32) -> Vec<usize> {
    let mut inside: std::collections::HashSet<usize> = patch.iter().copied().collect();
    for i in 0..patch.len() {
        for n in neighbours(patch[i], w, h) {
            if inside.insert(n) {
                patch.push(n);
            }
        }
    }
    patch
}

/// The texels around texel `i`: longitude wraps, and past a pole the rows
/// continue on the far side (column `x + W/2` of the same row).
fn neighbours(i: usize, w: u32, h: u32) -> impl Iterator<Item = usize> {
    let (w, h) = (w as i64, h as i64);
    let (x, y) = (i as i64 % w, i as i64 / w);
    (-1..=1i64)
        .flat_map(move |dy| (-1..=1i64).map(move |dx| (dx, dy)))
        .filter(|&d| d != (0, 0))
        .map(move |(dx, dy)| {
            let (mut nx, mut ny) = (x + dx, y + dy);
            if ny < 0 || ny >= h {
                ny = if ny < 0 { 0 } else { h - 1 };
                nx += w / 2;
            }
            (ny * w + nx.rem_euclid(w)) as usize
        })
        .filter(move |&n| n != i)
}

fn texel_direction(x: u32, y: u32, w: u32, h: u32) -> DVec3 {
    DVec3::from(uv_to_direction_f64(
        (x as f64 + 0.5) / w as f64,
        (y as f64 + 0.5) / h as f64,
    ))
}

fn uv_to_texel(uv: [f64; 2], w: u32, h: u32) -> (u32, u32) {
    let x = ((uv[0] * w as f64) as i64).clamp(0, w as i64 - 1) as u32;
    let y = ((uv[1] * h as f64) as i64).clamp(0, h as i64 - 1) as u32;
    (x, y)
}

/// Refuse a patch whose top is flat and grey at the map's largest value:
/// every channel saturated, as a capture that clips does, where a real
/// sun's colour is never exactly grey.
fn clipped(map: &EnvMap, patch: &[usize]) -> Result<(), SunError> {
    let max = map
        .texels()
        .iter()
        .flat_map(|t| t.iter().copied())
        .fold(0.0f32, f32::max);
    let count = patch
        .iter()
        .filter(|&&i| map.texels()[i] == [max; 3])
        .count();
    if count >= 3 {
        return Err(SunError::Clipped { count, value: max });
    }
    Ok(())
}

/// The pixel rectangle holding the patch (for a patch across the seam or
/// a pole, its columns span the width).
fn bounds(patch: &[usize], w: u32) -> crate::partition::Region {
    let xs = patch.iter().map(|&i| (i % w as usize) as u32);
    let ys = patch.iter().map(|&i| (i / w as usize) as u32);
    crate::partition::Region {
        x0: xs.clone().min().unwrap_or(0),
        y0: ys.clone().min().unwrap_or(0),
        x1: xs.max().unwrap_or(0) + 1,
        y1: ys.max().unwrap_or(0) + 1,
    }
}
