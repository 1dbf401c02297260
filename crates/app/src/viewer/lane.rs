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
}

/// What every lane gets: the scene, the map and the lights.
pub struct Upload<'a> {
    pub scene: Option<(&'a Scene, &'a Bvh)>,
    pub map: Option<(&'a EnvMap, &'a EnvSampler)>,
    /// The lights, with the map whose strata they are.
    pub lights: Option<(&'a LightSet, &'a EnvMap, &'a EnvSampler)>,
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
        if let Some((lights, map, sampler)) = what.lights {
            self.renderer.upload_strata(lights, map, sampler)?;
        }
        Ok(())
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
