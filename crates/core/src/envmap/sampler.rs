//! Importance sampling of an equirectangular map: the piecewise-constant
//! distribution over (u, v) that follows luminance x sin(theta), and the one
//! change of coordinates to a solid-angle density.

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
}

impl EnvSampler {
    pub fn new(map: &EnvMap) -> Self {
        let (w, h) = (map.width() as usize, map.height() as usize);
        let mut func = Vec::with_capacity(w * h);
        for y in 0..h {
            let sin_theta = (std::f32::consts::PI * (y as f32 + 0.5) / h as f32).sin();
            func.extend(
                map.texels()[y * w..(y + 1) * w]
                    .iter()
                    .map(|&t| luminance(t) * sin_theta),
            );
        }
        EnvSampler {
            distribution: PiecewiseConstant2D::new(&func, w, h),
        }
    }

    pub fn distribution(&self) -> &PiecewiseConstant2D {
        &self.distribution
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
