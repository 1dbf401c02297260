//! Directional lights extracted from a map, and the files they are written to:
//! `lights.json` (fields fixed by DESIGN.md), a glTF rig with
//! `KHR_lights_punctual`, and the paper-style figure of regions over the map.

use std::path::{Path, PathBuf};

use glam::{DVec3, Quat, Vec3};
use serde::{Deserialize, Serialize};

use crate::envmap::EnvMap;
use crate::image::{Image, ImageError, tone_map_texel};
use crate::median_cut::{Placement, Region};

/// One directional light: all the energy of one region of the map.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DirectionalLight {
    /// Unit vector toward the light, in world space.
    pub direction: [f64; 3],
    /// Texture coordinates of the light in the (unrotated) map.
    pub uv: [f64; 2],
    /// RGB irradiance on a surface facing the light: `sum L dOmega` over the region.
    pub irradiance: [f64; 3],
    /// The region of the map, in pixels, `x1`/`y1` exclusive.
    pub region: Region,
}

/// Which map the lights came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MapInfo {
    pub path: String,
    pub width: u32,
    pub height: u32,
    /// `sum L dOmega` over the whole map (RGB), scale applied.
    pub integral: [f64; 3],
}

/// The result of cutting a map: what `lights.json` holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LightSet {
    pub map: MapInfo,
    pub method: String,
    pub placement: Placement,
    pub lights: Vec<DirectionalLight>,
}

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
    /// Sum of the lights' irradiance (RGB).
    pub fn total_irradiance(&self) -> [f64; 3] {
        let mut total = [0.0; 3];
        for l in &self.lights {
            for c in 0..3 {
                total[c] += l.irradiance[c];
            }
        }
        total
    }

    /// Diffuse irradiance at a surface with unit normal `n`:
    /// `sum_k E_k max(0, n . l_k)`, no shadowing.
    pub fn irradiance_at(&self, n: DVec3) -> [f64; 3] {
        let mut e = [0.0; 3];
        for l in &self.lights {
            let cos = n.dot(DVec3::from(l.direction)).max(0.0);
            for c in 0..3 {
                e[c] += l.irradiance[c] * cos;
            }
        }
        e
    }

    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a light set always serialises")
    }

    pub fn write_json(&self, path: &Path) -> Result<(), LightsError> {
        std::fs::write(path, self.to_json() + "\n").map_err(|error| LightsError::Write {
            path: path.to_owned(),
            error,
        })
    }

    pub fn read_json(path: &Path) -> Result<Self, LightsError> {
        let text = std::fs::read_to_string(path).map_err(|error| LightsError::Read {
            path: path.to_owned(),
            error,
        })?;
        serde_json::from_str(&text).map_err(|error| LightsError::Parse {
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

/// The paper's figure: the tone-mapped map with each region's border and a
/// marker on each light. `exposure` in stops; `None` picks one that puts the
/// map's median luminance at mid-grey.
pub fn regions_figure(map: &EnvMap, set: &LightSet, exposure: Option<f32>) -> Image {
    let (w, h) = (map.width(), map.height());
    let exposure = exposure.unwrap_or_else(|| auto_exposure(map));
    let scale = 2f32.powf(exposure);
    let mut pixels: Vec<[f32; 4]> = map
        .texels()
        .iter()
        .map(|t| {
            let c = tone_map_texel(*t, scale);
            [c[0], c[1], c[2], 1.0]
        })
        .collect();
    let mut put = |x: i64, y: i64, c: [f32; 4]| {
        if x >= 0 && y >= 0 && (x as u32) < w && (y as u32) < h {
            pixels[y as usize * w as usize + x as usize] = c;
        }
    };
    // Borders: the left and top edge of every region (the right and bottom
    // edges are the neighbours' left and top, or the map's edge).
    // Lines two pixels wide from 1024 wide up, so that they survive
    // being shown smaller.
    let border = [0.1, 0.9, 0.2, 1.0];
    let thick = (w as i64 / 512).max(1);
    for l in &set.lights {
        let r = l.region;
        for t in 0..thick {
            for x in r.x0..r.x1 {
                put(x as i64, r.y0 as i64 + t, border);
            }
            for y in r.y0..r.y1 {
                put(r.x0 as i64 + t, y as i64, border);
            }
        }
    }
    // Markers: a small cross, dark outline then a bright centre.
    let marker = [1.0, 0.15, 0.1, 1.0];
    for l in &set.lights {
        let cx = (l.uv[0] * w as f64).floor() as i64;
        let cy = (l.uv[1] * h as f64).floor() as i64;
        let arm = (w as i64 / 400).clamp(1, 4);
        for d in -arm..=arm {
            put(cx + d, cy, marker);
            put(cx, cy + d, marker);
        }
    }
    Image::from_pixels(w, h, pixels)
}

/// The exposure (stops) that puts the map's median luminance at 0.18.
pub fn auto_exposure(map: &EnvMap) -> f32 {
    let mut lum: Vec<f32> = map
        .texels()
        .iter()
        .map(|t| crate::color::luminance(*t))
        .filter(|l| *l > 0.0)
        .collect();
    if lum.is_empty() {
        return 0.0;
    }
    let mid = lum.len() / 2;
    let (_, median, _) = lum.select_nth_unstable_by(mid, f32::total_cmp);
    (0.18 / *median).log2().clamp(-20.0, 20.0)
}
