//! One lane of the viewer: a renderer and the texture egui shows, which the
//! renderer's display kernel writes on the GPU. The single view is one lane;
//! the A/B split is two, uploaded, restarted and advanced by the same code.

use std::sync::Arc;

use eframe::egui;
use eframe::egui_wgpu;
use mediancut_core::bvh::Bvh;
use mediancut_core::envmap::{EnvMap, EnvSampler};
use mediancut_core::lights::LightSet;
use mediancut_core::scene::Scene;
use mediancut_gpu::device::LostWatch;
use mediancut_gpu::wgpu;
use mediancut_gpu::{RenderError, RenderSettings, Renderer, Tracer};

pub type EguiRenderer = Arc<egui::mutex::RwLock<egui_wgpu::Renderer>>;

pub struct Lane {
    pub renderer: Renderer,
    pub texture: wgpu::Texture,
    pub view: wgpu::TextureView,
    pub texture_id: egui::TextureId,
    /// The frame being accumulated; `None` once an upload invalidated it.
    begun: Option<RenderSettings>,
    /// What the engine rig uploaded to this lane was made from.
    pub engine_key: Option<super::state::EngineKey>,
    /// The cut its lights came from (`Lighting::cut_generation`), and
    /// whether as stratified mode's strata or as median cut's lights.
    pub lights_key: Option<(u64, bool)>,
    /// The key of an upload that failed: not tried again (each try packs
    /// the whole map's tables) until another is asked for.
    failed_key: Option<(u64, bool)>,
}

/// What every lane gets: the scene and the map (the lights go to each lane
/// as its lighting needs them: `ViewerApp::ensure_lights`).
pub struct Upload<'a> {
    pub scene: Option<(&'a Scene, &'a Bvh)>,
    pub map: Option<(&'a EnvMap, &'a EnvSampler)>,
}

impl Lane {
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        lost: &LostWatch,
        egui_renderer: &EguiRenderer,
        size: (u32, u32),
        tracer: Tracer,
    ) -> Result<Self, RenderError> {
        let renderer = Renderer::new(device, queue, lost, tracer)?;
        let (texture, view) = make_texture(device, size);
        let texture_id =
            egui_renderer
                .write()
                .register_native_texture(device, &view, wgpu::FilterMode::Linear);
        Ok(Lane {
            renderer,
            texture,
            view,
            texture_id,
            begun: None,
            engine_key: None,
            lights_key: None,
            failed_key: None,
        })
    }

    pub fn upload(&mut self, what: &Upload) -> Result<(), RenderError> {
        self.begun = None;
        if let Some((scene, bvh)) = what.scene {
            self.renderer.upload_scene(scene, bvh)?;
        }
        if let Some((map, sampler)) = what.map {
            self.renderer.upload_environment(map, sampler)?;
        }
        Ok(())
    }

    /// Send `set` as stratified mode's strata of `map` or as median cut's
    /// lights, unless this lane has it already (`key`, as `lights_key`).
    pub fn ensure_lights(
        &mut self,
        key: (u64, bool),
        set: &LightSet,
        map: &EnvMap,
        sampler: &EnvSampler,
    ) -> Result<(), RenderError> {
        if self.lights_key == Some(key) || self.failed_key == Some(key) {
            return Ok(());
        }
        self.lights_key = None;
        self.invalidate();
        let sent = match key.1 {
            // Strata index the map's tables: never those of another map
            // (a cut that failed after a new map was opened).
            true if (set.map.width, set.map.height) != (map.width(), map.height()) => {
                Err(RenderError::NotReady("regions cut from another map"))
            }
            true => self.renderer.upload_strata(set, map, sampler),
            false => self.renderer.upload_lights(set),
        };
        match sent {
            Ok(()) => self.lights_key = Some(key),
            Err(_) => self.failed_key = Some(key),
        }
        sent
    }

    /// Add samples within `budget` rays unless `limit` samples are done:
    /// as many as the budget holds, so that cheap samples (median cut with
    /// one light each) do not take a frame apiece, except that a frame just
    /// begun shows its first sample alone (at once, and what the automatic
    /// exposure is taken from).
    pub fn step(&mut self, limit: u32, budget: u64) -> Result<(), RenderError> {
        let first = self.renderer.samples_done() == 0;
        let mut left = budget;
        while self.renderer.samples_done() < limit && left > 0 {
            let used = self.renderer.step(left)?;
            if used == 0 || (first && self.renderer.samples_done() > 0) {
                break;
            }
            left = left.saturating_sub(used);
        }
        Ok(())
    }

    /// Accumulate `settings`' frame: a new frame when they differ from the
    /// one in progress (or an upload came between), else carry on with it.
    pub fn ensure(&mut self, settings: RenderSettings) -> Result<(), RenderError> {
        if self.begun != Some(settings) {
            self.renderer.begin(settings)?;
            self.begun = Some(settings);
        }
        Ok(())
    }

    /// Forget the frame in progress: the next `ensure` starts anew.
    pub fn invalidate(&mut self) {
        self.begun = None;
    }

    /// Samples of `settings`' frame so far (0 when another is in progress).
    pub fn samples_of(&self, settings: &RenderSettings) -> u32 {
        if self.begun.as_ref() == Some(settings) {
            self.renderer.samples_done()
        } else {
            0
        }
    }

    /// A new texture of `size` behind the same egui texture id.
    pub fn resize(
        &mut self,
        device: &wgpu::Device,
        egui_renderer: &EguiRenderer,
        size: (u32, u32),
    ) {
        let (texture, view) = make_texture(device, size);
        egui_renderer.write().update_egui_texture_from_wgpu_texture(
            device,
            &view,
            wgpu::FilterMode::Linear,
            self.texture_id,
        );
        (self.texture, self.view) = (texture, view);
    }
}

fn make_texture(device: &wgpu::Device, (w, h): (u32, u32)) -> (wgpu::Texture, wgpu::TextureView) {
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("viewer frame"),
        size: wgpu::Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba8Unorm,
        usage: wgpu::TextureUsages::STORAGE_BINDING
            | wgpu::TextureUsages::TEXTURE_BINDING
            | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    });
    let view = texture.create_view(&Default::default());
    (texture, view)
}
