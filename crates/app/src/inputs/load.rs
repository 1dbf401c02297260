//! Reading the inputs: the scene and the map (with their built-in
//! defaults, warnings printed once) and the lights cut from a map.

use std::path::Path;

use mediancut_core::envmap::{EnvMap, EnvMapError, EnvTransform};
use mediancut_core::lights::{CutOptions, LightSet, cut_lights};
use mediancut_core::scene::{Budgets, Scene, SceneError, default_scene};
use mediancut_core::sky::default_sky;

use crate::error::{AppError, Result};

/// Width of the built-in sky when no map is given.
pub const DEFAULT_SKY_WIDTH: u32 = 1024;

/// The scene at `path` within `budgets`, or the built-in scene.
pub fn read_scene(path: Option<&Path>, budgets: &Budgets) -> Result<Scene, SceneError> {
    match path {
        Some(p) => Scene::load_gltf_within(p, budgets),
        None => Ok(default_scene()),
    }
}

/// The map at `path`, or the built-in sky.
pub fn read_map(path: Option<&Path>) -> Result<EnvMap, EnvMapError> {
    match path {
        Some(p) => EnvMap::load(p),
        None => Ok(default_sky(DEFAULT_SKY_WIDTH)),
    }
}

/// [`read_scene`], its warnings printed once.
pub fn load_scene(path: Option<&Path>, budgets: &Budgets) -> Result<Scene> {
    let scene = read_scene(path, budgets)?;
    for w in &scene.warnings {
        eprintln!("warning: {}: {w}", scene.name);
    }
    Ok(scene)
}

/// [`read_map`], its warnings printed once.
pub fn load_map(path: Option<&Path>) -> Result<EnvMap> {
    let map = read_map(path)?;
    for w in &map.warnings {
        eprintln!("warning: {}: {w}", map.name);
    }
    Ok(map)
}

/// Read the scene and apply `--clay` (checked by [`LookArgs::check`]).
pub fn load_scene_as(path: Option<&Path>, clay: Option<f32>, budgets: &Budgets) -> Result<Scene> {
    let mut scene = load_scene(path, budgets)?;
    if let Some(albedo) = clay {
        scene.make_clay(albedo);
    }
    Ok(scene)
}

/// Cut `map` into lights; errors name the map.
pub fn cut(map: &EnvMap, transform: &EnvTransform, options: &CutOptions) -> Result<LightSet> {
    cut_lights(map, transform, options).map_err(|error| AppError::Cut {
        map: map.name.clone(),
        error,
    })
}
