//! Importance sampling of an equirectangular map: the piecewise-constant
//! distribution over (u, v) that follows luminance x sin(theta), and the one
//! change of coordinates to a solid-angle density.
//!
//! Maps above [`MAX_SAMPLING_CELLS`] texels (8K and 16K probes) are sampled
//! on a coarser grid: cells of `cell x cell` texels, each weighted by the
//! mean of its texels' weights, a direction drawn uniformly within its
//! cell. The density is then constant over each cell while the radiance
//! varies within it, which costs some variance but no bias: the density is
//! positive wherever any texel of the cell has light. The tables shrink by
//! `cell^2` and fit a GPU binding.
//!
//! **MIS compensation** (Karlík et al. 2019, "MIS compensation: optimizing
//! sampling techniques in multiple importance sampling"; Mitsuba 3's
//! `envmap` `mis_compensation`, pbrt-v4's `compensatedDistribution`). When
//! the map's samples are combined with BRDF samples by MIS, the BRDF
//! samples already cover the map's dim, even part well; the map's strategy
//! does better to spend its samples where the radiance stands above the
//! mean. [`EnvSampler::compensated`] is the distribution with weights
//! `max(0, Y - mean Y) sin(theta)`, `mean Y` the luminance's mean over the
//! sphere. It is zero where the map is at or below its mean, so it is only
//! unbiased beside a strategy that covers those directions: use it with MIS
//! and never alone. A map with nothing above its mean (a constant one)
//! has none.

use glam::Vec2;

use super::EnvMap;
use crate::color::luminance;
use crate::distribution::PiecewiseConstant2D;

/// Importance sampling of an equirectangular map: a piecewise-constant
/// distribution over (u, v) weighted by luminance x sin(theta), so that the
/// solid-angle density follows the radiance.
#[derive(Debug, Clone)]
pub struct EnvSampler {
    distribution: PiecewiseConstant2D,
    compensated: Option<PiecewiseConstant2D>,
    cell: u32,
}

/// The most sampling cells a map gets (4096 x 2048): larger maps are
/// sampled on cells of 2x2, 4x4, ... texels.
pub const MAX_SAMPLING_CELLS: u64 = 4096 * 2048;

/// The side of the sampling cells of a `width x height` map: the smallest
/// power of two that divides both and brings the cells within
/// [`MAX_SAMPLING_CELLS`] (1 for every map up to 4096 x 2048). A map whose
/// sides are not divisible far enough keeps the finest cells they allow.
pub fn sampling_cell(width: u32, height: u32) -> u32 {
    let mut cell = 1u32;
    while (width as u64 / cell as u64) * (height as u64 / cell as u64) > MAX_SAMPLING_CELLS
        && width.is_multiple_of(2 * cell)
        && height.is_multiple_of(2 * cell)
    {
        cell *= 2;
    }
    cell
}

impl EnvSampler {
    /// The distribution of `map`, on the cells [`sampling_cell`] chooses.
    pub fn new(map: &EnvMap) -> Self {
        Self::with_cell(map, sampling_cell(map.width(), map.height()))
    }

    /// The distribution on cells of `cell x cell` texels.
    ///
    /// # Panics
    /// If `cell` does not divide both sides of the map.
    pub fn with_cell(map: &EnvMap, cell: u32) -> Self {
        let (w, h) = (map.width() as usize, map.height() as usize);
        let k = cell as usize;
        assert!(
            k >= 1 && w.is_multiple_of(k) && h.is_multiple_of(k),
            "cells of {k} texels do not tile a {w}x{h} map"
        );
        let (cw, ch) = (w / k, h / k);
        // The luminance's mean over the sphere, by the same midpoint rule
        // in theta as the weights.
        let (mut sum_y, mut sum_sin) = (0.0f64, 0.0f64);
        for y in 0..h {
            let sin_theta = (std::f32::consts::PI * (y as f32 + 0.5) / h as f32).sin() as f64;
            let row: f64 = map.texels()[y * w..(y + 1) * w]
                .iter()
                .map(|&t| luminance(t) as f64)
                .sum();
            sum_y += row * sin_theta;
            sum_sin += w as f64 * sin_theta;
        }
        let mean = (sum_y / sum_sin) as f32;
        let plain = cell_weights(map, k, luminance);
        let above = cell_weights(map, k, |t| (luminance(t) - mean).max(0.0));
        // Rounding leaves a constant map a trace above its mean: that is
        // no distribution.
        let sum = |f: &[f32]| f.iter().map(|&x| x as f64).sum::<f64>();
        let compensated =
            (sum(&above) > 1e-6 * sum(&plain)).then(|| PiecewiseConstant2D::new(&above, cw, ch));
        EnvSampler {
            distribution: PiecewiseConstant2D::new(&plain, cw, ch),
            compensated,
            cell,
        }
    }

    /// The distribution over the cells: `width / cell` columns, `height /
    /// cell` rows.
    pub fn distribution(&self) -> &PiecewiseConstant2D {
        &self.distribution
    }

    /// The MIS-compensated distribution over the same cells (see the
    /// module docs), `None` for a map with nothing above its mean. Only
    /// for use beside BRDF sampling, combined by MIS.
    pub fn compensated(&self) -> Option<&PiecewiseConstant2D> {
        self.compensated.as_ref()
    }

    /// The side of a sampling cell, in texels (1: one cell per texel).
    pub fn cell(&self) -> u32 {
        self.cell
    }

    /// Sample texture coordinates; returns `(uv, pdf over solid angle)`.
    /// The pdf is zero at the poles, where the mapping is singular.
    pub fn sample(&self, u: Vec2) -> (Vec2, f32) {
        let (uv, pdf_uv) = self.distribution.sample(u);
        let sin_theta = (std::f32::consts::PI * uv.y).sin();
        (uv, solid_angle_pdf_from_uv(pdf_uv, sin_theta))
    }

    /// The solid-angle pdf of sampling the direction with texture coordinates `uv`.
    pub fn pdf(&self, uv: Vec2) -> f32 {
        let sin_theta = (std::f32::consts::PI * uv.y).sin();
        solid_angle_pdf_from_uv(self.distribution.pdf(uv), sin_theta)
    }
}

/// The cells' weights of `map` on cells of `k x k` texels: the mean over
/// each cell of `value(texel) x sin(theta)`, each texel's weight in f32
/// (so that cells of one texel are exactly those), summed in f64.
fn cell_weights(map: &EnvMap, k: usize, value: impl Fn([f32; 3]) -> f32) -> Vec<f32> {
    let (w, h) = (map.width() as usize, map.height() as usize);
    let (cw, ch) = (w / k, h / k);
    let mut func = vec![0.0f32; cw * ch];
    let mut row = vec![0.0f64; cw];
    for cy in 0..ch {
        row.fill(0.0);
        for y in cy * k..(cy + 1) * k {
            let sin_theta = (std::f32::consts::PI * (y as f32 + 0.5) / h as f32).sin();
            for (x, &t) in map.texels()[y * w..(y + 1) * w].iter().enumerate() {
                row[x / k] += (value(t) * sin_theta) as f64;
            }
        }
        let texels = (k * k) as f64;
        for (f, &sum) in func[cy * cw..(cy + 1) * cw].iter_mut().zip(&row) {
            *f = (sum / texels) as f32;
        }
    }
    func
}

/// The one place where the (u, v) -> direction Jacobian is applied:
/// `dOmega = sin(theta) dtheta dphi = 2 pi^2 sin(theta) du dv`.
#[inline]
pub fn solid_angle_pdf_from_uv(pdf_uv: f32, sin_theta: f32) -> f32 {
    if sin_theta <= 0.0 {
        0.0
    } else {
        pdf_uv / (2.0 * std::f32::consts::PI * std::f32::consts::PI * sin_theta)
    }
}
