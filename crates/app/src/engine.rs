//! The engine rig for engine mode, made once from a map and shared by the
//! commands that render it: the sun found in the map (`lights::sun`), the
//! map without it, and its SH irradiance, uploaded with the residual's
//! prefiltered cube map (`Renderer::upload_engine`).

use mediancut_core::EnvMap;
use mediancut_core::envmap::EnvTransform;
use mediancut_core::lights::{SunFound, SunOptions, find_sun};
use mediancut_core::sh::Sh9;
use mediancut_gpu::Renderer;
use mediancut_gpu::pack::{EngineRig, EngineSun};

use crate::error::{AppError, Result};

/// A map's engine rig, as engine mode lights a scene with it.
pub struct EngineInputs {
    pub found: SunFound,
    /// `E_i` of the residual, world frame, scale applied.
    pub sh9_irradiance: Sh9,
}

impl EngineInputs {
    /// Find the sun of `map` (placed by `transform`) with `options`.
    pub fn new(map: &EnvMap, transform: &EnvTransform, options: &SunOptions) -> Result<Self> {
        let found = find_sun(map, transform, options).map_err(|error| AppError::Sun {
            map: map.name.clone(),
            error,
        })?;
        let sh9_irradiance = Sh9::of_map(&found.residual, transform).irradiance();
        Ok(EngineInputs {
            found,
            sh9_irradiance,
        })
    }

    /// Upload it to `renderer`, the residual prefiltered into a cube map
    /// of `cube_size`.
    pub fn upload(&self, renderer: &mut Renderer, cube_size: u32) -> Result<()> {
        renderer.upload_engine(&EngineRig {
            sun: self.found.sun.as_ref().map(|s| EngineSun {
                direction: s.direction,
                irradiance: s.irradiance,
                angle_deg: s.angle_deg,
            }),
            sh9_irradiance: self.sh9_irradiance.0,
            residual: &self.found.residual,
            cube_size,
        })?;
        Ok(())
    }

    /// One line for people: the sun, or why there is none.
    pub fn summary(&self) -> String {
        match (&self.found.sun, &self.found.no_sun) {
            (Some(s), _) => format!(
                "sun toward [{:.3}, {:.3}, {:.3}], {:.2} degrees, {:.1} % of the light",
                s.direction[0],
                s.direction[1],
                s.direction[2],
                s.angle_deg,
                100.0 * s.share
            ),
            (None, Some(why)) => format!("no sun ({why}): ambient light only"),
            (None, None) => "no sun: ambient light only".into(),
        }
    }
}
