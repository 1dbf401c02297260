//! The lights in GPU records: median cut's directional lights (their
//! regions as strata of the map are [`super::environment::PackedStrata`]).

use mediancut_core::color::luminance_f64;
use mediancut_core::lights::{DirectionalLight, LightSet};

use crate::abi::GpuLight;

/// The lights that carry energy, in GPU layout (without strata: median
/// cut only), each with its share of the lights' luminance as `mass`.
pub fn pack_lights(set: &LightSet) -> Vec<GpuLight> {
    let luminance = |l: &DirectionalLight| luminance_f64(l.irradiance).max(0.0);
    let total: f64 = set.lights.iter().map(luminance).sum();
    set.lights
        .iter()
        .filter(|l| carries_energy(l))
        .map(|l| GpuLight {
            direction: l.direction.map(|c| c as f32),
            tables: 0,
            irradiance: l.irradiance.map(|c| c as f32),
            mass: if total > 0.0 {
                (luminance(l) / total) as f32
            } else {
                0.0
            },
            region: [l.region.x0, l.region.y0, l.region.x1, l.region.y1],
            moment: [[0.0; 4]; 3],
            // Wider than a hemisphere: never skipped, should these ever
            // be drawn as strata.
            cone: [0.0, 0.0, 0.0, 2.0],
        })
        .collect()
}

/// The lights' cumulative shares (`light_cdf` in lights.wgsl): entry i the
/// sum of the masses before light i, summed in f64 and normalized, so that
/// light i is drawn with odds `cdf[i + 1] - cdf[i]`; the last entry is 1.
/// All lights without mass: uniform odds.
pub fn light_cdf(lights: &[GpuLight]) -> Vec<f32> {
    let total: f64 = lights.iter().map(|l| l.mass.max(0.0) as f64).sum();
    let n = lights.len().max(1) as f64;
    let mut cdf = Vec::with_capacity(lights.len() + 1);
    let mut sum = 0.0f64;
    cdf.push(0.0);
    for l in lights {
        sum += match total > 0.0 {
            true => l.mass.max(0.0) as f64 / total,
            false => 1.0 / n,
        };
        cdf.push(sum.min(1.0) as f32);
    }
    if let Some(last) = cdf.last_mut() {
        *last = 1.0;
    }
    cdf
}

pub(super) fn carries_energy(l: &DirectionalLight) -> bool {
    l.irradiance.iter().any(|&c| c > 0.0)
}
