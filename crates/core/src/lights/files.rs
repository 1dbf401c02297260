//! The files a light set is written to: `lights.json` (fields fixed by
//! DESIGN.md) and a glTF rig with `KHR_lights_punctual`.

use std::path::{Path, PathBuf};

use glam::{Quat, Vec3};

use super::LightSet;
use crate::image::ImageError;

#[derive(Debug, thiserror::Error)]
pub enum LightsError {
    #[error("{path}: cannot write: {error}")]
    Write {
        path: PathBuf,
        error: std::io::Error,
    },
    #[error("{path}: cannot read: {error}")]
    Read {
        path: PathBuf,
        error: std::io::Error,
    },
    #[error("{path}: not a lights.json file: {error}")]
    Parse {
        path: PathBuf,
        error: serde_json::Error,
    },
    #[error(transparent)]
    Image(#[from] ImageError),
}

impl LightSet {
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a light set always serialises")
    }

    pub fn write_json(&self, path: &Path) -> Result<(), LightsError> {
        std::fs::write(path, self.to_json() + "\n").map_err(|error| LightsError::Write {
            path: path.to_owned(),
            error,
        })
    }

    /// A glTF 2.0 document holding the lights as `KHR_lights_punctual`
    /// directional lights, one node each. A directional light shines along its
    /// node's -Z, so each node's +Z is turned onto the direction toward the
    /// light. `intensity` is the largest RGB component of the irradiance and
    /// `color` the irradiance divided by it; in glTF's units (lux) when the
    /// map's radiance is in nits.
    pub fn to_gltf(&self) -> serde_json::Value {
        use serde_json::json;
        let mut lights = Vec::new();
        let mut nodes = Vec::new();
        for (i, l) in self.lights.iter().enumerate() {
            let intensity = l.irradiance.iter().cloned().fold(0.0f64, f64::max);
            let color = if intensity > 0.0 {
                l.irradiance.map(|c| c / intensity)
            } else {
                [1.0; 3]
            };
            lights.push(json!({
                "type": "directional",
                "name": format!("median cut light {i}"),
                "color": color,
                "intensity": intensity,
            }));
            let toward = Vec3::new(
                l.direction[0] as f32,
                l.direction[1] as f32,
                l.direction[2] as f32,
            )
            .normalize();
            let q = Quat::from_rotation_arc(Vec3::Z, toward).normalize();
            nodes.push(json!({
                "name": format!("light {i}"),
                "rotation": [q.x, q.y, q.z, q.w],
                "extensions": { "KHR_lights_punctual": { "light": i } },
            }));
        }
        json!({
            "asset": { "version": "2.0", "generator": "mediancut" },
            "extensionsUsed": ["KHR_lights_punctual"],
            "extensions": { "KHR_lights_punctual": { "lights": lights } },
            "scene": 0,
            "scenes": [{ "name": "median cut light rig", "nodes": (0..nodes.len()).collect::<Vec<_>>() }],
            "nodes": nodes,
        })
    }

    pub fn write_gltf(&self, path: &Path) -> Result<(), LightsError> {
        let text = serde_json::to_string_pretty(&self.to_gltf()).expect("glTF JSON serialises");
        std::fs::write(path, text + "\n").map_err(|error| LightsError::Write {
            path: path.to_owned(),
            error,
        })
    }
}
