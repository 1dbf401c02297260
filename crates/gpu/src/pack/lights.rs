//! The lights in GPU records: median cut's directional lights (their
//! regions as strata of the map are [`super::environment::PackedStrata`]).

use mediancut_core::lights::{DirectionalLight, LightSet};

use crate::abi::GpuLight;

/// The lights that carry energy, in GPU layout (without strata: median cut only).
pub fn pack_lights(set: &LightSet) -> Vec<GpuLight> {
    set.lights
        .iter()
        .filter(|l| carries_energy(l))
        .map(|l| GpuLight {
            direction: l.direction.map(|c| c as f32),
            tables: 0,
            irradiance: l.irradiance.map(|c| c as f32),
            mass: 0.0,
            region: [l.region.x0, l.region.y0, l.region.x1, l.region.y1],
        })
        .collect()
}

pub(super) fn carries_energy(l: &DirectionalLight) -> bool {
    l.irradiance.iter().any(|&c| c > 0.0)
}
