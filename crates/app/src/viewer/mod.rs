//! `mediancut view`: the desktop app. It renders through `mediancut-gpu` on
//! eframe's own wgpu device; the frame is tone-mapped on the GPU into a
//! texture that egui draws, so the image never goes through the CPU.
//!
//! The centre of the app is the toggle between Environment lighting
//! (importance sampling, accumulating while the view is still) and Median
//! cut lighting (n lights). Any change restarts accumulation; work is spread
//! over frames so that the window stays responsive on slow adapters.
//!
//! - [`setup`]: options, wgpu setup, the window.
//! - [`lane`]: one renderer and the texture it displays into; the A/B split
//!   is two lanes driven by the same code.
//! - [`orbit`]: the camera.  [`panels`], [`viewport`]: what is drawn.

mod lane;
mod orbit;
mod panels;
mod setup;
mod viewport;

pub use orbit::Orbit;
pub use setup::{ViewerOptions, run, wgpu_setup};

use std::path::{Path, PathBuf};
use std::time::Instant;

use eframe::egui;
use mediancut_core::bvh::Bvh;
use mediancut_core::color::count;
use mediancut_core::envmap::{EnvMap, EnvSampler, EnvTransform};
use mediancut_core::lights::{CutOptions, LightSet, Placement, cut_lights};
use mediancut_core::partition::Method;
use mediancut_core::scene::{CameraRequest, Scene, default_scene};
use mediancut_gpu::plan::interleave_for;
use mediancut_gpu::wgpu;
use mediancut_gpu::{Mode, RenderSettings};

use crate::inputs::{MAX_TEXTURE_SIDE, has_extension, read_map, read_scene};
use lane::{EguiRenderer, Lane, Upload};

/// Samples at which accumulation stops (per lighting).
const MAX_SAMPLES_ENVIRONMENT: u32 = 4096;
const MAX_SAMPLES_MEDIAN_CUT: u32 = 64;
/// Rays of GPU work submitted per frame before adapting to the adapter's speed.
const INITIAL_FRAME_RAYS: u64 = 1 << 18;
/// Height of the map figure in its panel.
const FIGURE_HEIGHT: f32 = 200.0;
/// The frame time the per-frame work aims for: responsive, yet most of
/// the frame is rendering.
const TARGET_FRAME_SECONDS: f64 = 0.12;

/// The A/B split: the other lighting's lane shown right of a draggable
/// divider on the same view.
struct Split {
    /// Where the divider is, as a fraction of the image width.
    divider: f32,
    /// Show the median cut side as its error against the environment side.
    difference: bool,
}

/// What [`ViewerApp::upload`] sends to every lane: a scene, or the app's
/// own map (with its sampler), or lights (strata of the app's map).
enum Send<'a> {
    Scene(&'a Scene, &'a Bvh),
    Map,
    Lights(&'a LightSet),
}

enum Dialog {
    OpenScene,
    OpenMap,
    SaveImage,
    SaveLights,
}

/// The app's state. Public fields are what the tests read.
pub struct ViewerApp {
    device: wgpu::Device,
    queue: wgpu::Queue,
    /// The lighting of `mode`; with the split on, left of the divider.
    main: Lane,
    /// The other lighting of the toggle, once it has been shown: it keeps
    /// its accumulation, so that toggling back resumes where it was; with
    /// the split on, right of the divider.
    other: Option<Lane>,
    egui_renderer: EguiRenderer,
    pub adapter: String,
    pub scene: Scene,
    pub map: EnvMap,
    /// The map's importance sampler (environment and stratified modes).
    sampler: EnvSampler,
    pub lights: LightSet,
    pub mode: Mode,
    /// The unbiased lighting the toggle sets against median cut:
    /// environment or stratified.
    pub unbiased: Mode,
    pub light_count: usize,
    pub placement: Placement,
    pub method: Method,
    pub exposure: f32,
    /// Set the exposure from the first sample of each new scene or map
    /// (the rule of `render`: the objects' median luminance at mid-grey).
    pub auto_exposure: bool,
    /// A new scene or map awaits its automatic exposure.
    exposure_pending: bool,
    pub env_rotate: f32,
    pub env_scale: f32,
    pub clay: bool,
    pub clay_albedo: f32,
    /// Environment lighting adds BRDF samples, combined by MIS (`render --mis`).
    pub mis: bool,
    /// Median cut takes glossy surfaces' specular lobe from the map
    /// (`render --specular environment`).
    pub specular_from_map: bool,
    pub size: (u32, u32),
    pub orbit: Orbit,
    home: Orbit,
    /// The last error, shown in the app until dismissed.
    pub error: Option<String>,
    /// Messages (warnings, saved files), newest last.
    pub log: Vec<String>,
    pub median_cut_ms: f64,
    /// Show times and rates (off for reproducible screenshots).
    pub show_timings: bool,
    /// Stop accumulating at this many samples per pixel.
    pub stop_at: Option<u32>,
    frame_ms: f64,
    last_frame: Option<Instant>,
    /// The last ray count read back, and when.
    rays_seen: Option<(Instant, u64)>,
    pub rays_per_second: f64,
    frame_rays: u64,
    figure: Option<egui::TextureHandle>,
    restart: bool,
    scene_dirty: bool,
    dialog: Option<(Dialog, egui_file::FileDialog)>,
    split: Option<Split>,
    dragging_divider: bool,
    /// Where the image was drawn last frame (tests aim the pointer with it).
    pub image_rect: Option<egui::Rect>,
    /// GPU errors that escaped every error scope, shown instead of panicking.
    gpu_errors: mediancut_gpu::context::ErrorLog,
}

impl ViewerApp {
    pub fn new(cc: &eframe::CreationContext<'_>, options: &ViewerOptions) -> Result<Self, String> {
        let state = cc
            .wgpu_render_state
            .as_ref()
            .ok_or("the viewer needs eframe's wgpu renderer")?;
        let device = state.device.clone();
        let queue = state.queue.clone();
        let adapter = state.adapter.get_info().name;
        let tracer = options
            .tracer
            .choice()
            .resolve(&device, &state.adapter.get_info())
            .map_err(|e| e.to_string())?;
        let mut log = Vec::new();
        // Start from the files given, falling back to the built-ins with
        // every error shown: the app always opens.
        let mut errors = Vec::new();
        let scene = read_scene(options.scene.as_deref()).unwrap_or_else(|e| {
            errors.push(format!("{e}; showing the built-in scene"));
            default_scene()
        });
        let map = read_map(options.env.as_deref()).unwrap_or_else(|e| {
            errors.push(format!("{e}; showing the built-in sky"));
            read_map(None).expect("the built-in sky always builds")
        });
        let error = (!errors.is_empty()).then(|| errors.join("\n"));
        log.extend(
            scene
                .warnings
                .iter()
                .map(|w| format!("{}: {w}", scene.name)),
        );
        log.extend(map.warnings.iter().map(|w| format!("{}: {w}", map.name)));
        let gpu_errors = mediancut_gpu::context::ErrorLog::install(&device);
        // Within the device's texture limit (see `wgpu_setup`).
        let size = options.size.map_or((640, 480), |(w, h)| {
            (w.clamp(1, MAX_TEXTURE_SIDE), h.clamp(1, MAX_TEXTURE_SIDE))
        });
        let main = Lane::new(
            &device,
            &queue,
            &state.renderer,
            size,
            INITIAL_FRAME_RAYS / 4,
            tracer,
        )
        .map_err(|e| e.to_string())?;
        let home = home_orbit(&scene, size);
        let t = Instant::now();
        let lights = cut_lights(&map, &EnvTransform::default(), &CutOptions::default())
            .map_err(|e| e.to_string())?;
        let median_cut_ms = t.elapsed().as_secs_f64() * 1e3;
        let mut app = ViewerApp {
            device,
            queue: queue.clone(),
            main,
            other: None,
            egui_renderer: state.renderer.clone(),
            adapter,
            scene,
            sampler: EnvSampler::new(&map),
            map,
            lights,
            mode: Mode::Environment,
            unbiased: Mode::Environment,
            light_count: 64,
            placement: Placement::Centroid,
            method: Method::MedianCut,
            exposure: 0.0,
            auto_exposure: true,
            exposure_pending: true,
            env_rotate: 0.0,
            env_scale: 1.0,
            clay: false,
            clay_albedo: 0.8,
            mis: false,
            specular_from_map: false,
            size,
            orbit: home,
            home,
            error,
            log,
            median_cut_ms,
            show_timings: true,
            stop_at: None,
            frame_ms: 0.0,
            last_frame: None,
            rays_seen: None,
            rays_per_second: 0.0,
            frame_rays: INITIAL_FRAME_RAYS,
            figure: None,
            restart: true,
            scene_dirty: true,
            dialog: None,
            split: None,
            dragging_divider: false,
            image_rect: None,
            gpu_errors,
        };
        // The lights were cut above, once; the scene follows on the first frame.
        app.main
            .upload(&Upload {
                scene: None,
                map: Some((&app.map, &app.sampler)),
                lights: Some((&app.lights, &app.map, &app.sampler)),
            })
            .map_err(|e| e.to_string())?;
        Ok(app)
    }

    fn transform(&self) -> EnvTransform {
        EnvTransform {
            rotate_deg: self.env_rotate,
            scale: self.env_scale,
        }
    }

    /// Samples per pixel accumulated so far (0 once a change has asked for a restart).
    pub fn samples(&self) -> u32 {
        if self.restart || self.scene_dirty {
            0
        } else {
            self.main.samples_of(&self.settings(self.mode))
        }
    }

    /// Samples of the right-hand lighting of the A/B split, when it is on.
    pub fn split_samples(&self) -> Option<u32> {
        self.split.as_ref().map(|_| match &self.other {
            Some(lane) if !(self.restart || self.scene_dirty) => {
                lane.samples_of(&self.settings(self.other_mode()))
            }
            _ => 0,
        })
    }

    /// Whether the split shows the median cut side as its difference from the environment side.
    pub fn difference_enabled(&self) -> bool {
        self.split.as_ref().is_some_and(|s| s.difference)
    }

    /// Where the A/B divider is, as a fraction of the image width.
    pub fn divider(&self) -> Option<f32> {
        self.split.as_ref().map(|s| s.divider)
    }

    /// Whether the A/B split view is on.
    pub fn split_enabled(&self) -> bool {
        self.split.is_some()
    }

    /// Turn the A/B split view on or off: left of the divider the current
    /// lighting, right of it the other one, rendered side by side.
    pub fn set_split(&mut self, on: bool) {
        if on == self.split.is_some() {
            return;
        }
        if !on {
            // The other lane stays: toggling to it resumes its accumulation.
            self.split = None;
            return;
        }
        if self.ensure_other() {
            self.split = Some(Split {
                divider: 0.5,
                difference: false,
            });
        }
    }

    /// Make the other lighting's lane if there is none yet (it needs every
    /// upload, the scene included); false, with the error shown, if it
    /// cannot be made.
    fn ensure_other(&mut self) -> bool {
        if self.other.is_some() {
            return true;
        }
        let lane = Lane::new(
            &self.device,
            &self.queue,
            &self.egui_renderer,
            self.size,
            INITIAL_FRAME_RAYS / 4,
            self.main.renderer.tracer(),
        )
        .and_then(|mut lane| {
            // Everything the front lane has, without disturbing its frame.
            let (scene, bvh) = self.shown_scene();
            lane.upload(&Upload {
                scene: Some((&scene, &bvh)),
                map: Some((&self.map, &self.sampler)),
                lights: Some((&self.lights, &self.map, &self.sampler)),
            })?;
            Ok(lane)
        });
        match lane {
            Ok(lane) => {
                self.other = Some(lane);
                true
            }
            Err(e) => {
                self.error = Some(e.to_string());
                false
            }
        }
    }

    /// Every lane: the main one, and the other lighting's once made.
    fn lanes_mut(&mut self) -> impl Iterator<Item = &mut Lane> {
        std::iter::once(&mut self.main).chain(self.other.as_mut())
    }

    /// Send the same data to every lane; the first error is shown.
    fn upload(&mut self, what: Send) {
        // The map and its sampler are borrowed beside the lanes (other fields).
        let (map, sampler) = (&self.map, &self.sampler);
        let upload = match what {
            Send::Scene(scene, bvh) => Upload {
                scene: Some((scene, bvh)),
                map: None,
                lights: None,
            },
            Send::Map => Upload {
                scene: None,
                map: Some((map, sampler)),
                lights: None,
            },
            Send::Lights(set) => Upload {
                scene: None,
                map: None,
                lights: Some((set, map, sampler)),
            },
        };
        let mut error = None;
        for lane in std::iter::once(&mut self.main).chain(self.other.as_mut()) {
            if let Err(e) = lane.upload(&upload) {
                error.get_or_insert(e.to_string());
            }
        }
        if error.is_some() {
            self.error = error;
        }
        self.restart = true;
    }

    /// Toggle between the two lightings: the other lane comes to the
    /// front, with what it had accumulated.
    pub fn toggle_mode(&mut self) {
        if self.ensure_other() {
            let other = self.other.as_mut().expect("just ensured");
            std::mem::swap(&mut self.main, other);
            self.mode = self.other_mode();
        }
    }

    /// Median cut again (light count, placement, map or transform changed).
    fn recut(&mut self) {
        // A map has at most one light per pixel.
        let pixels = self.map.width() as usize * self.map.height() as usize;
        if self.light_count > pixels {
            self.log.push(format!(
                "{}: {} lights limited to the map's {pixels} pixels",
                self.map.name, self.light_count
            ));
            self.light_count = pixels;
        }
        let t = Instant::now();
        match cut_lights(
            &self.map,
            &self.transform(),
            &CutOptions {
                lights: self.light_count,
                placement: self.placement,
                method: self.method,
            },
        ) {
            Ok(set) => {
                self.median_cut_ms = t.elapsed().as_secs_f64() * 1e3;
                self.upload(Send::Lights(&set));
                self.lights = set;
            }
            Err(e) => self.error = Some(format!("{}: {e}", self.map.name)),
        }
        self.figure = None;
        self.restart = true;
    }

    fn upload_map(&mut self) {
        self.sampler = EnvSampler::new(&self.map);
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
            "gltf" | "glb" => match read_scene(Some(path)) {
                Ok(scene) => {
                    self.log.extend(
                        scene
                            .warnings
                            .iter()
                            .map(|w| format!("{}: {w}", scene.name)),
                    );
                    self.scene = scene;
                    self.home = home_orbit(&self.scene, self.size);
                    self.orbit = self.home;
                    self.scene_dirty = true;
                    self.exposure_pending = self.auto_exposure;
                    self.error = None;
                }
                Err(e) => self.error = Some(e.to_string()),
            },
            _ => match read_map(Some(path)) {
                Ok(map) => {
                    self.log
                        .extend(map.warnings.iter().map(|w| format!("{}: {w}", map.name)));
                    self.map = map;
                    self.error = None;
                    self.exposure_pending = self.auto_exposure;
                    self.upload_map();
                    self.recut();
                }
                Err(e) => self.error = Some(e.to_string()),
            },
        }
    }

    /// The scene as the lanes render it (clay applied) and its BVH.
    fn shown_scene(&self) -> (Scene, Bvh) {
        let mut scene = self.scene.clone();
        if self.clay {
            scene.make_clay(self.clay_albedo);
        }
        let bvh = Bvh::build(&scene.triangles);
        (scene, bvh)
    }

    fn upload_scene(&mut self) {
        let (scene, bvh) = self.shown_scene();
        self.upload(Send::Scene(&scene, &bvh));
        self.scene_dirty = false;
    }

    /// The other side of the toggle (and of the A/B split).
    pub fn other_mode(&self) -> Mode {
        match self.mode {
            Mode::MedianCut => self.unbiased,
            Mode::Environment | Mode::Stratified => Mode::MedianCut,
        }
    }

    /// Show a lighting; an unbiased one becomes the toggle's partner of median cut.
    pub fn set_mode(&mut self, mode: Mode) {
        if mode == self.mode {
            return;
        }
        match (self.mode, mode) {
            // Median cut and an unbiased lighting: the toggle.
            (Mode::MedianCut, unbiased) => {
                self.unbiased = unbiased;
                self.toggle_mode();
            }
            (_, Mode::MedianCut) => self.toggle_mode(),
            // Environment and stratified: the front lane starts the new one.
            (_, unbiased) => {
                self.unbiased = unbiased;
                self.mode = unbiased;
            }
        }
    }

    /// The frame of one lighting.
    fn settings(&self, mode: Mode) -> RenderSettings {
        RenderSettings {
            mode,
            camera: self.orbit.camera(),
            width: self.size.0,
            height: self.size.1,
            env_transform: self.transform(),
            seed: 0,
            // Median cut's lights are spread over the samples it stops at,
            // so the first frames show the image and the last one completes it.
            light_interleave: match mode {
                Mode::MedianCut | Mode::Stratified => {
                    interleave_for(self.max_samples(mode), self.main.renderer.light_count())
                }
                Mode::Environment => 1,
            },
            mis: mode == Mode::Environment && self.mis,
        }
    }

    /// Samples at which accumulation stops: the lighting's own limit, or
    /// the user's "stop at" when lower.
    fn limit(&self, lighting_limit: u32) -> u32 {
        match self.stop_at {
            Some(n) if n > 0 => n.min(lighting_limit),
            _ => lighting_limit,
        }
    }

    /// Samples at which a lighting stops, the user's limit included.
    fn max_samples(&self, mode: Mode) -> u32 {
        self.limit(match mode {
            Mode::Environment | Mode::Stratified => MAX_SAMPLES_ENVIRONMENT,
            Mode::MedianCut => MAX_SAMPLES_MEDIAN_CUT,
        })
    }

    /// One frame of GPU work: restart if needed, add samples, tone-map into the texture.
    fn advance(&mut self) {
        if self.scene_dirty {
            self.upload_scene();
        }
        if let Err(e) = self.advance_lanes() {
            self.error = Some(e.to_string());
        }
    }

    fn advance_lanes(&mut self) -> Result<(), mediancut_gpu::RenderError> {
        // Left (or alone) the current lighting, right of the divider the other.
        let modes = [self.mode, self.other_mode()];
        let settings = modes.map(|m| self.settings(m));
        let limits = modes.map(|m| self.max_samples(m));
        // With the split on, the two lightings share the frame's work;
        // without it the other lane keeps its frame but does not grow.
        let split = self.split.is_some();
        let budget = self.frame_rays / if split { 2 } else { 1 };
        if std::mem::take(&mut self.restart) {
            self.lanes_mut().for_each(Lane::invalidate);
        }
        let specular_from_map = self.specular_from_map;
        self.lanes_mut()
            .for_each(|l| l.renderer.set_specular_from_map(specular_from_map));
        self.main.ensure(settings[0])?;
        self.main.step(limits[0], budget)?;
        if split && let Some(other) = &mut self.other {
            other.ensure(settings[1])?;
            other.step(limits[1], budget)?;
        }
        if self.exposure_pending && self.main.renderer.samples_done() >= 1 {
            self.exposure_pending = false;
            self.exposure = self.read_frame()?.image.auto_exposure();
        }
        let exposure = self.exposure;
        let main = &self.main;
        match (&self.split, &self.other) {
            (Some(split), Some(other)) if split.difference => {
                // The difference view: the median cut side shows its relative
                // error against the (converging) unbiased side.
                let (mc, env) = match self.mode {
                    Mode::MedianCut => (main, other),
                    Mode::Environment | Mode::Stratified => (other, main),
                };
                mc.renderer.display_difference(&env.renderer, &mc.view)?;
                env.renderer.display(&env.view, exposure)
            }
            (Some(_), Some(other)) => {
                main.renderer.display(&main.view, exposure)?;
                other.renderer.display(&other.view, exposure)
            }
            _ => main.renderer.display(&main.view, exposure),
        }
    }

    /// Whether either lane still has samples to add.
    pub(crate) fn busy(&self) -> bool {
        self.main.renderer.samples_done() < self.max_samples(self.mode)
            || (self.split.is_some()
                && self.other.as_ref().is_some_and(|o| {
                    o.renderer.samples_done() < self.max_samples(self.other_mode())
                }))
    }

    fn resize(&mut self, size: (u32, u32)) {
        if size == self.size {
            return;
        }
        self.size = size;
        let (device, egui_renderer) = (self.device.clone(), self.egui_renderer.clone());
        for lane in self.lanes_mut() {
            lane.resize(&device, &egui_renderer, size);
        }
        self.restart = true;
    }

    fn update_timing(&mut self) {
        let now = Instant::now();
        if let Some(last) = self.last_frame {
            let ms = now.duration_since(last).as_secs_f64() * 1e3;
            self.frame_ms = if self.frame_ms == 0.0 {
                ms
            } else {
                0.9 * self.frame_ms + 0.1 * ms
            };
        }
        self.last_frame = Some(now);
        // Grow the work per frame while frames are quick, shrink it when
        // they are slow: as many rays as the target frame time allows.
        let grow = if self.frame_ms < 1e3 * TARGET_FRAME_SECONDS {
            1.1
        } else {
            0.9
        };
        self.frame_rays = ((self.frame_rays as f64 * grow) as u64).clamp(1 << 15, 1 << 26);
        // Rays per second from the GPU's own count, read back without
        // waiting, over the time the renderer had work: an interval in
        // which no ray was added (all samples done) moves the time base on
        // and keeps the last rate, so idling does not dilute it.
        if let Some(count) = self.main.renderer.poll_ray_count() {
            match self.rays_seen {
                Some((_, previous)) if count == previous && !self.busy() => {
                    self.rays_seen = Some((now, count));
                }
                Some((t, previous)) if count >= previous => {
                    let dt = now.duration_since(t).as_secs_f64();
                    if dt > 0.5 {
                        self.rays_per_second = (count - previous) as f64 / dt;
                        self.rays_seen = Some((now, count));
                    }
                }
                // A restart cleared the count.
                _ => self.rays_seen = Some((now, count)),
            }
        }
    }

    /// The device and queue the app renders with (eframe's).
    pub fn gpu(&self) -> (&wgpu::Device, &wgpu::Queue) {
        (&self.device, &self.queue)
    }

    /// The texture egui shows: the tone-mapped frame.
    pub fn frame_texture(&self) -> &wgpu::Texture {
        &self.main.texture
    }

    /// The frame so far, read back from the GPU (waits for submitted work).
    pub fn read_frame(
        &self,
    ) -> Result<mediancut_gpu::renderer::RenderOutput, mediancut_gpu::RenderError> {
        self.main.renderer.finish()?;
        self.main.renderer.read()
    }

    fn save_image(&mut self, path: &Path) {
        let result = self.read_frame();
        match result {
            Ok(out) => {
                let written = if has_extension(path, "exr") {
                    out.image.write_exr(path)
                } else {
                    out.image.write_tone_mapped_as_named(path, self.exposure)
                };
                match written {
                    Ok(()) => {
                        self.log
                            .push(format!("saved {} ({} spp)", path.display(), out.samples))
                    }
                    Err(e) => self.error = Some(e.to_string()),
                }
            }
            Err(e) => self.error = Some(e.to_string()),
        }
    }

    fn save_lights(&mut self, path: &Path) {
        let result = if has_extension(path, "gltf") {
            self.lights.write_gltf(path)
        } else {
            self.lights.write_json(path)
        };
        match result {
            Ok(()) => self.log.push(format!("saved {}", path.display())),
            Err(e) => self.error = Some(e.to_string()),
        }
    }
}

impl eframe::App for ViewerApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        // Dropped files, and the keyboard toggle.
        let dropped: Vec<PathBuf> = ctx.input(|i| {
            i.raw
                .dropped_files
                .iter()
                .map(|f| f.path().to_path_buf())
                .filter(|p| !p.as_os_str().is_empty())
                .collect()
        });
        for path in dropped {
            self.open(&path);
        }
        if ctx.input(|i| i.key_pressed(egui::Key::Space)) && !ctx.egui_wants_keyboard_input() {
            self.toggle_mode();
        }

        egui::Panel::left("controls")
            .resizable(false)
            .default_size(290.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| self.controls(ui));
            });
        egui::Panel::bottom("map").resizable(false).show(ui, |ui| {
            self.map_panel(ui);
        });
        egui::Panel::top("status").show(ui, |ui| {
            ui.horizontal(|ui| {
                let mode = match self.mode {
                    Mode::Environment => format!("Environment: {}", samples(self.samples())),
                    Mode::MedianCut => format!(
                        "Median cut: {}, {}",
                        count(self.lights.lights.len(), "light", "lights"),
                        samples(self.samples())
                    ),
                    Mode::Stratified => format!(
                        "Stratified: {}, {}",
                        count(self.lights.lights.len(), "region", "regions"),
                        samples(self.samples())
                    ),
                };
                ui.strong(mode);
                if self.error.is_none()
                    && let Some(last) = self.log.last()
                {
                    ui.label(last);
                }
            });
            // Errors in full, wrapped to the window, until dismissed.
            if let Some(e) = self.error.clone() {
                ui.horizontal_wrapped(|ui| {
                    ui.colored_label(egui::Color32::from_rgb(230, 80, 60), format!("error: {e}"));
                    if ui.small_button("dismiss").clicked() {
                        self.error = None;
                    }
                });
            }
        });
        egui::CentralPanel::default().show(ui, |ui| self.viewport(ui));
        self.show_dialog(&ctx);

        self.advance();
        if let Some(e) = self.gpu_errors.take().pop() {
            self.error = Some(format!("GPU: {e}"));
        }
        self.update_timing();
        if self.busy() {
            ctx.request_repaint();
        }
    }
}

/// The scene's own camera (the first), else a framing of its bounds (the
/// rule every command follows, with nothing asked for), orbiting about the
/// middle of the scene.
fn home_orbit(scene: &Scene, size: (u32, u32)) -> Orbit {
    let camera = scene
        .camera(&CameraRequest::default(), size.0 as f32 / size.1 as f32)
        .expect("the default request names no camera and a valid field of view");
    let (min, max) = scene.bounds();
    Orbit::about(&camera, 0.5 * (min + max))
}

fn samples(n: u32) -> String {
    count(n as usize, "sample", "samples")
}
