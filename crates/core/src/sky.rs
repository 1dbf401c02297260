//! The built-in environment map: a procedural clear sky with a small, very
//! bright sun, so that every command has something real to work on.
//!
//! The model is ours and deliberately simple, but its dynamic range is that
//! of a real clear-sky probe: the sun's radiance is about 10^5 times the
//! sky's, and the sun delivers several times the sky's irradiance to a
//! surface facing up.
//!
//! - Sky (above the horizon): a blend from a pale horizon to a deeper blue
//!   zenith, brightened in a broad glow around the sun.
//! - Ground (below the horizon): a dim, warm, constant radiance, as a diffuse
//!   ground would reflect the sky and sun.
//! - Sun: a disc of angular radius [`SUN_RADIUS_DEG`], supersampled where it
//!   meets a pixel so that its energy does not depend on the resolution.

use glam::{Vec2, Vec3};

use crate::envmap::{EnvMap, uv_to_direction};

/// Angular radius of the sun disc (about twice the real sun's, so that it
/// covers a few texels of a 1024-wide map).
pub const SUN_RADIUS_DEG: f32 = 0.5;
/// Radiance of the sun disc (RGB, linear). The whole sky is scaled so that
/// a white surface facing the sun has a radiance near 1: renders look right
/// at exposure 0.
pub const SUN_RADIANCE: [f32; 3] = [13000.0, 12000.0, 10500.0];
/// Scale of the sky and ground radiance relative to the model's colours.
const SKY_SCALE: f32 = 0.25;

/// Direction toward the sun: 35 degrees above the horizon, from the left
/// and behind of a camera on +Z looking at the origin.
pub fn sun_direction() -> Vec3 {
    let elevation = 35f32.to_radians();
    let azimuth = Vec2::new(-0.75, 0.55).normalize();
    Vec3::new(
        elevation.cos() * azimuth.x,
        elevation.sin(),
        elevation.cos() * azimuth.y,
    )
}

/// Sky radiance for a direction above or below the horizon, without the sun disc.
fn sky_radiance(d: Vec3, sun: Vec3) -> [f32; 3] {
    if d.y < 0.0 {
        // Ground: a constant warm grey, a little lit.
        return [0.16 * SKY_SCALE, 0.13 * SKY_SCALE, 0.10 * SKY_SCALE];
    }
    let horizon = [0.85f32, 0.90, 1.0];
    let zenith = [0.18f32, 0.32, 0.75];
    let t = (1.0 - d.y).powi(4);
    let cos_sun = d.dot(sun).max(0.0);
    let glow = 0.6 * cos_sun.powi(32) + 0.25 * cos_sun.powi(4);
    let mut c = [0.0f32; 3];
    for i in 0..3 {
        c[i] = (zenith[i] + (horizon[i] - zenith[i]) * t) * (1.0 + glow) * SKY_SCALE;
    }
    c
}

/// The built-in sky as a `width x width/2` map (`width` even, at least 2).
pub fn default_sky(width: u32) -> EnvMap {
    let width = width.max(2) & !1;
    let height = width / 2;
    let sun = sun_direction();
    let cos_sun_radius = SUN_RADIUS_DEG.to_radians().cos();
    // A pixel whose centre lies within this angle of the sun may touch the disc.
    let pixel_angle = std::f32::consts::PI / height as f32;
    let near_sun = (SUN_RADIUS_DEG.to_radians() + 2.0 * pixel_angle).cos();
    const SUB: u32 = 8;
    let mut texels = Vec::with_capacity(width as usize * height as usize);
    for y in 0..height {
        for x in 0..width {
            let centre = Vec2::new(
                (x as f32 + 0.5) / width as f32,
                (y as f32 + 0.5) / height as f32,
            );
            let d = uv_to_direction(centre);
            let mut c = sky_radiance(d, sun);
            if d.dot(sun) > near_sun {
                // Fraction of the pixel (in uv, which is what the
                // piecewise-constant map integrates) covered by the disc.
                let mut covered = 0u32;
                for sy in 0..SUB {
                    for sx in 0..SUB {
                        let uv = Vec2::new(
                            (x as f32 + (sx as f32 + 0.5) / SUB as f32) / width as f32,
                            (y as f32 + (sy as f32 + 0.5) / SUB as f32) / height as f32,
                        );
                        covered += (uv_to_direction(uv).dot(sun) >= cos_sun_radius) as u32;
                    }
                }
                let f = covered as f32 / (SUB * SUB) as f32;
                for i in 0..3 {
                    c[i] = c[i] * (1.0 - f) + SUN_RADIANCE[i] * f;
                }
            }
            texels.push(c);
        }
    }
    EnvMap::from_texels("built-in sky", width, height, texels)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::color::luminance;

    #[test]
    fn sky_has_a_real_probe_dynamic_range() {
        let map = default_sky(1024);
        let lum: Vec<f32> = map.texels().iter().map(|t| luminance(*t)).collect();
        let max = lum.iter().cloned().fold(0.0, f32::max);
        let sky_median = {
            let mut above: Vec<f32> = lum[..lum.len() / 2].to_vec();
            above.sort_by(f32::total_cmp);
            above[above.len() / 2]
        };
        let ratio = max / sky_median;
        assert!((3e4..3e5).contains(&ratio), "sun / sky = {ratio}");
        // The sun disc's irradiance is close to radiance x solid angle of the disc.
        let r = SUN_RADIUS_DEG.to_radians() as f64;
        let disc = 2.0 * std::f64::consts::PI * (1.0 - r.cos());
        let mut sun_e = 0.0;
        for y in 0..map.height() {
            for x in 0..map.width() {
                let l = luminance(map.texel(x, y)) as f64;
                if l > 250.0 {
                    sun_e += l * map.row_solid_angle(y);
                }
            }
        }
        let expected = luminance(SUN_RADIANCE) as f64 * disc;
        assert!(
            (sun_e / expected - 1.0).abs() < 0.15,
            "{sun_e} vs {expected}"
        );
    }
}
