//! What the lanes are given and what the app saves: scenes and maps
//! opened and sent to every lane, median cut's lights and stratified
//! mode's strata cut again (each lane takes the cut its lighting reads:
//! `ensure_lights`); the image and the lights written out.

use std::path::Path;
use std::time::Instant;

use mediancut_core::lights::{CutOptions, cut_lights};
use mediancut_core::scene::Scene;

use super::lane::Upload;
use super::{Send, ViewerApp, home_orbit};
use crate::inputs::{has_extension, read_map, read_scene};
use crate::prepared::Inputs;

impl ViewerApp {
    /// Send the same data to every lane; the first error is shown.
    pub(super) fn upload(&mut self, what: Send) {
        // The inputs are borrowed beside the lanes (another group).
        let Inputs {
            bvh, map, sampler, ..
        } = &self.inputs;
        let upload = match what {
            Send::Scene(scene) => Upload {
                scene: Some((scene, bvh)),
                map: None,
            },
            Send::Map => Upload {
                scene: None,
                map: Some((map, sampler)),
            },
        };
        let mut error = None;
        for lane in self.lanes.iter_mut() {
            if let Err(e) = lane.upload(&upload) {
                error.get_or_insert(e.to_string());
            }
        }
        if error.is_some() {
            self.panels.error = error;
        }
        self.pace.restart = true;
    }

    /// Cut median cut's lights and stratified mode's strata again (light
    /// count, placement, a method, map or transform changed).
    pub(super) fn recut(&mut self) {
        // A map has at most one light per pixel.
        let pixels = self.inputs.map.width() as usize * self.inputs.map.height() as usize;
        if self.lighting.light_count > pixels {
            self.panels.log.push(format!(
                "{}: {} lights limited to the map's {pixels} pixels",
                self.inputs.map.name, self.lighting.light_count
            ));
            self.lighting.light_count = pixels;
        }
        let t = Instant::now();
        let cut = |method| {
            cut_lights(
                &self.inputs.map,
                &self.transform(),
                &CutOptions {
                    lights: self.lighting.light_count,
                    placement: self.lighting.placement,
                    method,
                },
            )
        };
        let lights = cut(self.lighting.method);
        let median_cut_ms = t.elapsed().as_secs_f64() * 1e3;
        let strata = match (&lights, self.lighting.strata_method == self.lighting.method) {
            (Ok(set), true) => Ok(set.clone()),
            _ => cut(self.lighting.strata_method),
        };
        match (lights, strata) {
            (Ok(lights), Ok(strata)) => {
                self.lighting.median_cut_ms = median_cut_ms;
                self.lighting.lights = lights;
                self.lighting.strata = strata;
                // Each lane takes the new cut with its next frame.
                self.lighting.cut_generation += 1;
            }
            (Err(e), _) | (_, Err(e)) => {
                self.panels.error = Some(format!("{}: {e}", self.inputs.map.name))
            }
        }
        self.panels.figure = None;
        self.pace.restart = true;
    }

    pub(super) fn upload_map(&mut self) {
        self.lighting.map_generation += 1;
        self.upload(Send::Map);
    }

    /// Open a scene or a map by its extension; on failure keep what we had.
    pub fn open(&mut self, path: &Path) {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .unwrap_or("")
            .to_ascii_lowercase();
        match ext.as_str() {
            "gltf" | "glb" => match read_scene(Some(path), &self.budgets) {
                Ok(scene) => {
                    self.panels.log.extend(
                        scene
                            .warnings
                            .iter()
                            .map(|w| format!("{}: {w}", scene.name)),
                    );
                    self.inputs.set_scene(scene);
                    self.view.home = home_orbit(&self.inputs.scene, self.view.size);
                    self.view.orbit = self.view.home;
                    self.pace.scene_dirty = true;
                    self.look.exposure_pending = self.look.auto_exposure;
                    self.panels.error = None;
                }
                Err(e) => self.panels.error = Some(e.to_string()),
            },
            _ => match read_map(Some(path)) {
                Ok(map) => {
                    self.panels
                        .log
                        .extend(map.warnings.iter().map(|w| format!("{}: {w}", map.name)));
                    self.inputs.set_map(map);
                    self.panels.error = None;
                    self.look.exposure_pending = self.look.auto_exposure;
                    self.upload_map();
                    self.recut();
                }
                Err(e) => self.panels.error = Some(e.to_string()),
            },
        }
    }

    /// The scene as the lanes render it: clay applied (the BVH, of the
    /// same triangles, is the inputs').
    pub(super) fn shown_scene(&self) -> Scene {
        let mut scene = self.inputs.scene.clone();
        if self.lighting.clay {
            scene.make_clay(self.lighting.clay_albedo);
        }
        scene
    }

    pub(super) fn upload_scene(&mut self) {
        let scene = self.shown_scene();
        self.upload(Send::Scene(&scene));
        self.pace.scene_dirty = false;
    }

    pub(super) fn save_image(&mut self, path: &Path) {
        let result = self.read_frame();
        match result {
            Ok(out) => {
                let written = if has_extension(path, "exr") {
                    out.image.write_exr(path)
                } else {
                    out.image
                        .write_tone_mapped_as_named(path, self.look.exposure)
                };
                match written {
                    Ok(()) => self.panels.log.push(format!(
                        "saved {} ({} spp)",
                        path.display(),
                        out.samples
                    )),
                    Err(e) => self.panels.error = Some(e.to_string()),
                }
            }
            Err(e) => self.panels.error = Some(e.to_string()),
        }
    }

    pub(super) fn save_lights(&mut self, path: &Path) {
        let result = if has_extension(path, "gltf") {
            self.lighting.lights.write_gltf(path)
        } else {
            self.lighting.lights.write_json(path)
        };
        match result {
            Ok(()) => self.panels.log.push(format!("saved {}", path.display())),
            Err(e) => self.panels.error = Some(e.to_string()),
        }
    }
}
