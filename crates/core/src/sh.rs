//! Order-2 spherical harmonics of a map: nine RGB coefficients of its
//! radiance, and of the irradiance it gives a surface of each normal
//! (Ramamoorthi and Hanrahan 2001, "An efficient representation for
//! irradiance environment maps"), the ambient light real-time engines use.
//!
//! The basis, its order and normalisation are the fixed ones of
//! docs/design.md: real harmonics of a unit direction `(x, y, z)` in the
//! world frame (glTF's, +Y up), `Y0 = 0.282095`, `Y1 = 0.488603 y`,
//! `Y2 = 0.488603 z`, `Y3 = 0.488603 x`, `Y4 = 1.092548 x y`,
//! `Y5 = 1.092548 y z`, `Y6 = 0.315392 (3 z^2 - 1)`, `Y7 = 1.092548 x z`,
//! `Y8 = 0.546274 (x^2 - y^2)`. The constants are computed here from
//! their closed forms rather than typed: `1 / (2 sqrt(pi))`, `sqrt(3 / (4
//! pi))`, `sqrt(15 / (4 pi))`, `sqrt(5 / (16 pi))` and `sqrt(15 / (16
//! pi))`, which the design's six-digit values round.
//!
//! Radiance coefficients: `L_i = sum over texels L_p Y_i(d_p) dOmega_p`,
//! `d_p` the texel's centre direction (rotated into the world) and
//! `dOmega_p` its exact solid angle. Irradiance coefficients: `E_i = A_l
//! L_i`, the clamped cosine's convolution, `A_0 = pi`, `A_1 = 2 pi / 3`,
//! `A_2 = pi / 4`, so that `E(n) ~ sum_i E_i Y_i(n)`.

use std::f64::consts::PI;

use glam::DVec3;

use crate::envmap::{EnvMap, EnvTransform, row_solid_angle, uv_to_direction_f64};

/// The basis in one line, as lights.json states it.
pub const BASIS_NOTE: &str = "real SH, order 2, of unit (x, y, z) in glTF's world frame (+Y up): Y0 = 0.282095, Y1 = 0.488603 y, Y2 = 0.488603 z, Y3 = 0.488603 x, Y4 = 1.092548 xy, Y5 = 1.092548 yz, Y6 = 0.315392 (3z^2 - 1), Y7 = 1.092548 xz, Y8 = 0.546274 (x^2 - y^2); L_i = sum L Y_i dOmega over texels; E_i = A_l L_i with A = (pi, 2pi/3, pi/4), E(n) ~ sum E_i Y_i(n) (Ramamoorthi & Hanrahan 2001)";

/// Nine RGB coefficients in the order of the module docs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sh9(pub [[f64; 3]; 9]);

/// The nine basis functions at the unit direction `d` (world frame).
pub fn basis(d: DVec3) -> [f64; 9] {
    let c0 = 0.5 / PI.sqrt();
    let c1 = (3.0 / (4.0 * PI)).sqrt();
    let c2 = (15.0 / (4.0 * PI)).sqrt();
    let c3 = (5.0 / (16.0 * PI)).sqrt();
    let c4 = (15.0 / (16.0 * PI)).sqrt();
    let (x, y, z) = (d.x, d.y, d.z);
    [
        c0,
        c1 * y,
        c1 * z,
        c1 * x,
        c2 * x * y,
        c2 * y * z,
        c3 * (3.0 * z * z - 1.0),
        c2 * x * z,
        c4 * (x * x - y * y),
    ]
}

/// The band (0, 1 or 2) of coefficient `i`.
fn band(i: usize) -> usize {
    match i {
        0 => 0,
        1..=3 => 1,
        _ => 2,
    }
}

/// The clamped cosine's convolution factor for each band.
const COSINE_LOBE: [f64; 3] = [PI, 2.0 * PI / 3.0, PI / 4.0];

impl Sh9 {
    /// The radiance coefficients of `map` lit as `transform` places it
    /// (rotation and scale), summed over every texel in f64.
    pub fn of_map(map: &EnvMap, transform: &EnvTransform) -> Self {
        let (w, h) = (map.width(), map.height());
        let world_from_map = transform.world_from_map().as_dmat3();
        let scale = transform.scale as f64;
        let mut sum = [[0.0f64; 3]; 9];
        for y in 0..h {
            let omega = row_solid_angle(w, h, y) * scale;
            for x in 0..w {
                let t = map.texel(x, y);
                if t == [0.0; 3] {
                    continue;
                }
                let d = world_from_map
                    * DVec3::from(uv_to_direction_f64(
                        (x as f64 + 0.5) / w as f64,
                        (y as f64 + 0.5) / h as f64,
                    ));
                for (s, b) in sum.iter_mut().zip(basis(d)) {
                    for c in 0..3 {
                        s[c] += t[c] as f64 * b * omega;
                    }
                }
            }
        }
        Sh9(sum)
    }

    /// The irradiance coefficients of these radiance coefficients: each
    /// band times its cosine-lobe factor.
    pub fn irradiance(&self) -> Self {
        let mut e = self.0;
        for (i, c) in e.iter_mut().enumerate() {
            *c = c.map(|v| v * COSINE_LOBE[band(i)]);
        }
        Sh9(e)
    }

    /// The function these coefficients stand for, at unit direction `d`.
    pub fn eval(&self, d: DVec3) -> [f64; 3] {
        let mut out = [0.0f64; 3];
        for (c, b) in self.0.iter().zip(basis(d)) {
            for k in 0..3 {
                out[k] += c[k] * b;
            }
        }
        out
    }
}

/// The exact irradiance of `map` (placed by `transform`) at a surface of
/// unit normal `n`, unshadowed: `sum over texels L_p max(0, n . d_p)
/// dOmega_p`, the truth that [`Sh9::irradiance`] approximates.
pub fn exact_irradiance(map: &EnvMap, transform: &EnvTransform, n: DVec3) -> [f64; 3] {
    let (w, h) = (map.width(), map.height());
    let n_map = transform.map_from_world().as_dmat3() * n;
    let scale = transform.scale as f64;
    let mut e = [0.0f64; 3];
    for y in 0..h {
        let omega = row_solid_angle(w, h, y) * scale;
        for x in 0..w {
            let d = DVec3::from(uv_to_direction_f64(
                (x as f64 + 0.5) / w as f64,
                (y as f64 + 0.5) / h as f64,
            ));
            let cos = n_map.dot(d);
            if cos > 0.0 {
                let t = map.texel(x, y);
                for c in 0..3 {
                    e[c] += t[c] as f64 * cos * omega;
                }
            }
        }
    }
    e
}
