//! The study's measures of an image against the reference: RMSE and
//! relative MSE on linear radiance, the mean absolute difference of the
//! tone-mapped images, and the heat map of relative luminance error.

use mediancut_core::color::luminance;
use mediancut_core::image::Image;
use serde::Serialize;

/// The epsilon of relative MSE.
pub const REL_MSE_EPSILON: f64 = 0.01;

/// Errors of an image against the reference.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Errors {
    pub rmse: f64,
    pub rel_mse: f64,
    pub mae_tonemapped: f64,
    /// RMSE over the pixels the objects fully cover ([`covered`]): the
    /// lighting's error without the anti-aliased outline; `None` when the
    /// objects cover no pixel.
    pub rmse_objects: Option<f64>,
    pub rel_mse_objects: Option<f64>,
}

/// Whether a reference pixel is fully covered by the objects (every one of
/// its camera samples hit geometry).
pub fn covered(reference_pixel: &[f32; 4]) -> bool {
    reference_pixel[3] >= 0.999
}

/// RMSE and relative MSE on linear RGB, over all pixels and over the
/// covered ones, and the mean absolute difference of the tone-mapped
/// images (both at `exposure`).
pub fn errors(image: &Image, reference: &Image, exposure: f32) -> Errors {
    let (mut se, mut rel, mut n) = (0.0f64, 0.0f64, 0usize);
    let (mut se_o, mut rel_o, mut n_o) = (0.0f64, 0.0f64, 0usize);
    for (p, r) in image.pixels().iter().zip(reference.pixels()) {
        for c in 0..3 {
            let d = (p[c] - r[c]) as f64;
            let relative = d * d / ((r[c] as f64).powi(2) + REL_MSE_EPSILON);
            se += d * d;
            rel += relative;
            n += 1;
            if covered(r) {
                se_o += d * d;
                rel_o += relative;
                n_o += 1;
            }
        }
    }
    let (a, b) = (image.to_srgb8(exposure), reference.to_srgb8(exposure));
    let mut mae = 0.0f64;
    for (i, (x, y)) in a.iter().zip(&b).enumerate() {
        if i % 4 != 3 {
            mae += x.abs_diff(*y) as f64;
        }
    }
    Errors {
        rmse: (se / n as f64).sqrt(),
        rel_mse: rel / n as f64,
        mae_tonemapped: mae / (n as f64 * 255.0),
        rmse_objects: (n_o > 0).then(|| (se_o / n_o as f64).sqrt()),
        rel_mse_objects: (n_o > 0).then(|| rel_o / n_o as f64),
    }
}

/// The reference's own noise, from its two independent halves: the RMS of
/// their difference over all pixels and over the covered ones, halved
/// (the reference is their mean, so its noise is half their difference's).
pub fn noise_floor(half_a: &Image, half_b: &Image, reference: &Image) -> (f64, Option<f64>) {
    let (mut se, mut n, mut se_o, mut n_o) = (0.0f64, 0usize, 0.0f64, 0usize);
    for ((a, b), r) in half_a
        .pixels()
        .iter()
        .zip(half_b.pixels())
        .zip(reference.pixels())
    {
        for c in 0..3 {
            let d = (a[c] - b[c]) as f64;
            se += d * d;
            n += 1;
            if covered(r) {
                se_o += d * d;
                n_o += 1;
            }
        }
    }
    (
        0.5 * (se / n as f64).sqrt(),
        (n_o > 0).then(|| 0.5 * (se_o / n_o as f64).sqrt()),
    )
}

/// A heat map of relative luminance error: black (none) through red and
/// yellow to white (100 % or more of the reference's local brightness).
pub fn heat_map(image: &Image, reference: &Image) -> Image {
    let lum = |p: &[f32; 4]| luminance([p[0], p[1], p[2]]);
    let mean = reference.pixels().iter().map(lum).sum::<f32>() / reference.pixels().len() as f32;
    let pixels = image
        .pixels()
        .iter()
        .zip(reference.pixels())
        .map(|(p, r)| {
            // The background and the objects' outline: not the lighting's
            // error, shown dim so that the eye goes to the objects.
            if !covered(r) {
                return [0.004, 0.004, 0.006, 1.0];
            }
            let e = ((lum(p) - lum(r)).abs() / (lum(r) + 0.05 * mean).max(1e-12)).clamp(0.0, 1.0);
            // Piecewise-linear black -> red -> yellow -> white, linear values.
            let t = 3.0 * e;
            let c = [
                t.min(1.0),
                (t - 1.0).clamp(0.0, 1.0),
                (t - 2.0).clamp(0.0, 1.0),
            ];
            let lin = c.map(mediancut_core::color::linear_from_srgb);
            [lin[0], lin[1], lin[2], 1.0]
        })
        .collect();
    Image::from_pixels(image.width(), image.height(), pixels)
}
