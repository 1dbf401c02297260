//! `mediancut view`: the desktop app. It renders through `mediancut-gpu` on
//! eframe's own wgpu device; the frame is tone-mapped on the GPU into a
//! texture that egui draws, so the image never goes through the CPU.
//!
//! The centre of the app is the toggle between Environment lighting
//! (importance sampling, accumulating while the view is still) and Median
//! cut lighting (n lights). Any change restarts accumulation; work is spread
//! over frames so that the window stays responsive on slow adapters.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use eframe::egui;
use eframe::egui_wgpu;
use glam::Vec3;
use mediancut_core::bvh::Bvh;
use mediancut_core::color::luminance_f64;
use mediancut_core::envmap::{EnvMap, EnvSampler, EnvTransform};
use mediancut_core::lights::{CutOptions, LightSet, Placement, cut_lights, regions_figure};
use mediancut_core::partition::Method;
use mediancut_core::scene::{Camera, CameraRequest, Scene, default_scene};

use crate::inputs::{MAX_TEXTURE_SIDE, read_map, read_scene};
use mediancut_gpu::wgpu;
use mediancut_gpu::{Mode, RenderSettings, Renderer};

/// How the viewer starts.
#[derive(Debug, Clone, Default)]
pub struct ViewerOptions {
    pub scene: Option<PathBuf>,
    pub env: Option<PathBuf>,
    pub adapter: Option<String>,
    /// Prefer a CPU adapter (tests).
    pub prefer_cpu: bool,
    /// Render resolution.
    pub size: Option<(u32, u32)>,
}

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

/// The wgpu setup the app asks eframe for: Vulkan (or `WGPU_BACKEND`), the
/// adapter named by `--adapter` or else the best kind, with the renderer's limits.
pub fn wgpu_setup(adapter: Option<String>, prefer_cpu: bool) -> egui_wgpu::WgpuSetup {
    let mut setup = egui_wgpu::WgpuSetupCreateNew::without_display_handle();
    setup.instance_descriptor.backends = mediancut_gpu::context::backends();
    let wanted = mediancut_gpu::context::wanted_adapter(adapter.as_deref());
    setup.native_adapter_selector = Some(Arc::new(move |adapters: &[wgpu::Adapter], _surface| {
        mediancut_gpu::context::choose_adapter(adapters, wanted.as_deref(), prefer_cpu)
            .map_err(|e| e.to_string())
    }));
    setup.device_descriptor = Arc::new(|adapter| wgpu::DeviceDescriptor {
        label: Some("mediancut viewer"),
        required_limits: wgpu::Limits {
            max_texture_dimension_2d: MAX_TEXTURE_SIDE,
            ..mediancut_gpu::context::required_limits(adapter)
        },
        ..Default::default()
    });
    egui_wgpu::WgpuSetup::CreateNew(setup)
}

/// Run the app until its window closes.
pub fn run(options: ViewerOptions) -> anyhow::Result<()> {
    let native_options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title("mediancut")
            .with_inner_size([1200.0, 760.0])
            .with_drag_and_drop(true),
        renderer: eframe::Renderer::Wgpu,
        wgpu_options: egui_wgpu::WgpuConfiguration {
            wgpu_setup: wgpu_setup(options.adapter.clone(), options.prefer_cpu),
            ..Default::default()
        },
        ..Default::default()
    };
    eframe::run_native(
        "mediancut",
        native_options,
        Box::new(move |cc| {
            ViewerApp::new(cc, &options)
                .map(|app| Box::new(app) as Box<dyn eframe::App>)
                .map_err(|e| e.into())
        }),
    )
    .map_err(|e| anyhow::anyhow!("the viewer failed: {e}"))
}

/// An orbiting camera: a target, a distance and two angles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Orbit {
    pub target: Vec3,
    pub distance: f32,
    /// Rotation about +Y, radians (0 looks along -Z).
    pub yaw: f32,
    /// Elevation, radians.
    pub pitch: f32,
    pub yfov_deg: f32,
}

impl Orbit {
    pub fn from_camera(c: &Camera) -> Self {
        let eye = Vec3::from(c.eye);
        let target = Vec3::from(c.target);
        let offset = eye - target;
        let distance = offset.length().max(1e-6);
        let d = offset / distance;
        Orbit {
            target,
            distance,
            yaw: d.x.atan2(d.z),
            pitch: d.y.clamp(-1.0, 1.0).asin(),
            yfov_deg: c.yfov_deg,
        }
    }

    pub fn camera(&self) -> Camera {
        let d = Vec3::new(
            self.pitch.cos() * self.yaw.sin(),
            self.pitch.sin(),
            self.pitch.cos() * self.yaw.cos(),
        );
        Camera {
            eye: (self.target + d * self.distance).to_array(),
            target: self.target.to_array(),
            up: [0.0, 1.0, 0.0],
            yfov_deg: self.yfov_deg,
        }
    }
}

/// The A/B split: a second renderer with the other lighting, shown right
/// of a draggable divider on the same view.
struct Split {
    renderer: Renderer,
    texture: wgpu::Texture,
    view: wgpu::TextureView,
    texture_id: egui::TextureId,
    /// Where the divider is, as a fraction of the image width.
    divider: f32,
    /// Show the median cut side as its error against the environment side.
    difference: bool,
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
    renderer: Renderer,
    egui_renderer: Arc<egui::mutex::RwLock<egui_wgpu::Renderer>>,
    pub adapter: String,
    pub scene: Scene,
    pub map: EnvMap,
    pub lights: LightSet,
    pub mode: Mode,
    pub light_count: usize,
    pub placement: Placement,
    pub method: Method,
    pub exposure: f32,
    pub env_rotate: f32,
    pub env_scale: f32,
    pub clay: bool,
    pub clay_albedo: f32,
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
    texture: wgpu::Texture,
    texture_view: wgpu::TextureView,
    texture_id: egui::TextureId,
    figure: Option<egui::TextureHandle>,
    restart: bool,
    scene_dirty: bool,
    dialog: Option<(Dialog, egui_file::FileDialog)>,
    split: Option<Split>,
    dragging_divider: bool,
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
        let mut log = Vec::new();
        let mut error = None;
        // Start from the files given, falling back to the built-ins with the
        // error shown: the app always opens.
        let scene = read_scene(options.scene.as_deref()).unwrap_or_else(|e| {
            error = Some(e.to_string());
            default_scene()
        });
        let map = read_map(options.env.as_deref()).unwrap_or_else(|e| {
            error = Some(e.to_string());
            read_map(None).expect("the built-in sky always builds")
        });
        log.extend(
            scene
                .warnings
                .iter()
                .map(|w| format!("{}: {w}", scene.name)),
        );
        log.extend(map.warnings.iter().map(|w| format!("{}: {w}", map.name)));
        let gpu_errors = mediancut_gpu::context::ErrorLog::install(&device);
        let mut renderer = Renderer::new(&device, &queue).map_err(|e| e.to_string())?;
        renderer.set_dispatch_rays(INITIAL_FRAME_RAYS / 4);
        // Within the device's texture limit (see `wgpu_setup`).
        let size = options.size.map_or((640, 480), |(w, h)| {
            (w.clamp(1, MAX_TEXTURE_SIDE), h.clamp(1, MAX_TEXTURE_SIDE))
        });
        let (texture, texture_view) = make_texture(&device, size);
        let texture_id = state.renderer.write().register_native_texture(
            &device,
            &texture_view,
            wgpu::FilterMode::Linear,
        );
        let home = Orbit::from_camera(&initial_camera(&scene, size));
        let lights = cut_lights(&map, &EnvTransform::default(), &CutOptions::default())
            .map_err(|e| e.to_string())?;
        let mut app = ViewerApp {
            device,
            queue: queue.clone(),
            renderer,
            egui_renderer: state.renderer.clone(),
            adapter,
            scene,
            map,
            lights,
            mode: Mode::Environment,
            light_count: 64,
            placement: Placement::Centroid,
            method: Method::MedianCut,
            exposure: 0.0,
            env_rotate: 0.0,
            env_scale: 1.0,
            clay: false,
            clay_albedo: 0.8,
            size,
            orbit: home,
            home,
            error,
            log,
            median_cut_ms: 0.0,
            show_timings: true,
            stop_at: None,
            frame_ms: 0.0,
            last_frame: None,
            rays_seen: None,
            rays_per_second: 0.0,
            frame_rays: INITIAL_FRAME_RAYS,
            texture,
            texture_view,
            texture_id,
            figure: None,
            restart: true,
            scene_dirty: true,
            dialog: None,
            split: None,
            dragging_divider: false,
            gpu_errors,
        };
        app.upload_map().map_err(|e| e.to_string())?;
        app.recut();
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
            self.renderer.samples_done()
        }
    }

    /// Samples of the right-hand lighting of the A/B split, when it is on.
    pub fn split_samples(&self) -> Option<u32> {
        self.split.as_ref().map(|s| {
            if self.restart || self.scene_dirty {
                0
            } else {
                s.renderer.samples_done()
            }
        })
    }

    /// Whether the split shows the median cut side as its difference from the environment side.
    pub fn difference_enabled(&self) -> bool {
        self.split.as_ref().is_some_and(|s| s.difference)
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
            if let Some(split) = self.split.take() {
                self.egui_renderer.write().free_texture(&split.texture_id);
            }
            return;
        }
        let result = (|| -> Result<Split, mediancut_gpu::RenderError> {
            let mut renderer = Renderer::new(&self.device, &self.queue)?;
            renderer.set_dispatch_rays(INITIAL_FRAME_RAYS / 4);
            renderer.upload_environment(&self.map, &EnvSampler::new(&self.map))?;
            renderer.upload_lights(&self.lights)?;
            let (texture, view) = make_texture(&self.device, self.size);
            let texture_id = self.egui_renderer.write().register_native_texture(
                &self.device,
                &view,
                wgpu::FilterMode::Linear,
            );
            Ok(Split {
                renderer,
                texture,
                view,
                texture_id,
                divider: 0.5,
                difference: false,
            })
        })();
        match result {
            Ok(split) => {
                self.split = Some(split);
                // The new renderer needs the scene too.
                self.scene_dirty = true;
            }
            Err(e) => self.error = Some(e.to_string()),
        }
    }

    fn other_mode(&self) -> Mode {
        match self.mode {
            Mode::Environment => Mode::MedianCut,
            Mode::MedianCut => Mode::Environment,
        }
    }

    /// Toggle between the two lightings.
    pub fn toggle_mode(&mut self) {
        self.mode = match self.mode {
            Mode::Environment => Mode::MedianCut,
            Mode::MedianCut => Mode::Environment,
        };
        self.restart = true;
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
                if let Err(e) = self.renderer.upload_lights(&set) {
                    self.error = Some(e.to_string());
                }
                if let Some(split) = &mut self.split
                    && let Err(e) = split.renderer.upload_lights(&set)
                {
                    self.error = Some(e.to_string());
                }
                self.lights = set;
            }
            Err(e) => self.error = Some(format!("{}: {e}", self.map.name)),
        }
        self.figure = None;
        self.restart = true;
    }

    fn upload_map(&mut self) -> Result<(), mediancut_gpu::RenderError> {
        let sampler = EnvSampler::new(&self.map);
        self.renderer.upload_environment(&self.map, &sampler)?;
        if let Some(split) = &mut self.split {
            split.renderer.upload_environment(&self.map, &sampler)?;
        }
        self.restart = true;
        Ok(())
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
                    self.home = Orbit::from_camera(&initial_camera(&self.scene, self.size));
                    self.orbit = self.home;
                    self.scene_dirty = true;
                    self.error = None;
                }
                Err(e) => self.error = Some(e.to_string()),
            },
            _ => match read_map(Some(path)) {
                Ok(map) => {
                    self.log
                        .extend(map.warnings.iter().map(|w| format!("{}: {w}", map.name)));
                    self.map = map;
                    if let Err(e) = self.upload_map() {
                        self.error = Some(e.to_string());
                    } else {
                        self.error = None;
                    }
                    self.recut();
                }
                Err(e) => self.error = Some(e.to_string()),
            },
        }
    }

    fn upload_scene(&mut self) {
        let mut scene = self.scene.clone();
        if self.clay {
            scene.make_clay(self.clay_albedo);
        }
        let bvh = Bvh::build(&scene.triangles);
        if let Err(e) = self.renderer.upload_scene(&scene, &bvh) {
            self.error = Some(e.to_string());
        }
        if let Some(split) = &mut self.split
            && let Err(e) = split.renderer.upload_scene(&scene, &bvh)
        {
            self.error = Some(e.to_string());
        }
        self.scene_dirty = false;
        self.restart = true;
    }

    fn settings(&self) -> RenderSettings {
        RenderSettings {
            mode: self.mode,
            camera: self.orbit.camera(),
            width: self.size.0,
            height: self.size.1,
            env_transform: self.transform(),
            seed: 0,
            // Median cut's lights are spread over the samples it stops at,
            // so the first frames show the image and the last one completes it.
            light_interleave: match self.mode {
                Mode::MedianCut => mediancut_gpu::plan::interleave_for(
                    self.limit(MAX_SAMPLES_MEDIAN_CUT),
                    self.renderer.light_count(),
                ),
                Mode::Environment => 1,
            },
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

    fn max_samples(&self) -> u32 {
        self.limit(max_samples(self.mode))
    }

    /// One frame of GPU work: restart if needed, add samples, tone-map into the texture.
    fn advance(&mut self) {
        if self.scene_dirty {
            self.upload_scene();
        }
        let other = RenderSettings {
            mode: self.other_mode(),
            light_interleave: match self.other_mode() {
                Mode::MedianCut => mediancut_gpu::plan::interleave_for(
                    self.limit(MAX_SAMPLES_MEDIAN_CUT),
                    self.renderer.light_count(),
                ),
                Mode::Environment => 1,
            },
            ..self.settings()
        };
        let other_max = self.limit(max_samples(other.mode));
        if self.restart {
            if let Err(e) = self.renderer.begin(self.settings()) {
                self.error = Some(e.to_string());
                return;
            }
            if let Some(split) = &mut self.split
                && let Err(e) = split.renderer.begin(other)
            {
                self.error = Some(e.to_string());
                return;
            }
            self.restart = false;
        }
        // With the split on, the two lightings share the frame's work.
        let budget = if self.split.is_some() {
            self.frame_rays / 2
        } else {
            self.frame_rays
        };
        if self.renderer.samples_done() < self.max_samples()
            && let Err(e) = self.renderer.step(budget)
        {
            self.error = Some(e.to_string());
            return;
        }
        if let Err(e) = self.renderer.display(&self.texture_view, self.exposure) {
            self.error = Some(e.to_string());
        }
        if let Some(split) = &mut self.split {
            let result = if split.renderer.samples_done() < other_max {
                split.renderer.step(budget).map(|_| ())
            } else {
                Ok(())
            };
            // The difference view: the median cut side shows its relative
            // error against the (converging) environment side.
            let shown = result.and_then(|_| match (split.difference, self.mode) {
                (true, Mode::Environment) => split
                    .renderer
                    .display_difference(&self.renderer, &split.view),
                (true, Mode::MedianCut) => self
                    .renderer
                    .display_difference(&split.renderer, &self.texture_view)
                    .and_then(|_| split.renderer.display(&split.view, self.exposure)),
                (false, _) => split.renderer.display(&split.view, self.exposure),
            });
            if let Err(e) = shown {
                self.error = Some(e.to_string());
            }
        }
    }

    /// Whether either renderer still has samples to add.
    fn busy(&self) -> bool {
        self.renderer.samples_done() < self.max_samples()
            || self.split.as_ref().is_some_and(|s| {
                s.renderer.samples_done() < self.limit(max_samples(self.other_mode()))
            })
    }

    fn resize(&mut self, size: (u32, u32)) {
        if size == self.size {
            return;
        }
        self.size = size;
        (self.texture, self.texture_view) = self.replace_texture(self.texture_id);
        if let Some(id) = self.split.as_ref().map(|s| s.texture_id) {
            let (texture, view) = self.replace_texture(id);
            let split = self.split.as_mut().expect("checked above");
            split.texture = texture;
            split.view = view;
        }
        self.restart = true;
    }

    /// A new texture of the current size behind an egui texture id.
    fn replace_texture(&self, id: egui::TextureId) -> (wgpu::Texture, wgpu::TextureView) {
        let (texture, view) = make_texture(&self.device, self.size);
        self.egui_renderer
            .write()
            .update_egui_texture_from_wgpu_texture(
                &self.device,
                &view,
                wgpu::FilterMode::Linear,
                id,
            );
        (texture, view)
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
        // Rays per second from the GPU's own count, read back without waiting.
        if let Some(count) = self.renderer.poll_ray_count() {
            match self.rays_seen {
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
        &self.texture
    }

    /// The frame so far, read back from the GPU (waits for submitted work).
    pub fn read_frame(
        &self,
    ) -> Result<mediancut_gpu::renderer::RenderOutput, mediancut_gpu::RenderError> {
        self.renderer.finish()?;
        self.renderer.read()
    }

    fn save_image(&mut self, path: &Path) {
        let result = self.read_frame();
        match result {
            Ok(out) => {
                let is_exr = path
                    .extension()
                    .and_then(|e| e.to_str())
                    .is_some_and(|e| e.eq_ignore_ascii_case("exr"));
                let written = if is_exr {
                    out.image.write_exr(path)
                } else {
                    out.image.write_png(path, self.exposure)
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
        let is_gltf = path
            .extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| e.eq_ignore_ascii_case("gltf"));
        let result = if is_gltf {
            self.lights.write_gltf(path)
        } else {
            self.lights.write_json(path)
        };
        match result {
            Ok(()) => self.log.push(format!("saved {}", path.display())),
            Err(e) => self.error = Some(e.to_string()),
        }
    }

    fn controls(&mut self, ui: &mut egui::Ui) {
        ui.heading("Lighting");
        // The toggle: the centre of the app.
        ui.horizontal(|ui| {
            let env = ui.selectable_label(self.mode == Mode::Environment, "Environment");
            let mc = ui.selectable_label(self.mode == Mode::MedianCut, "Median cut");
            if (env.clicked() && self.mode != Mode::Environment)
                || (mc.clicked() && self.mode != Mode::MedianCut)
            {
                self.toggle_mode();
            }
        });
        ui.label("Space toggles");
        let mut split = self.split.is_some();
        if ui
            .checkbox(&mut split, "A/B split (drag the divider)")
            .changed()
        {
            self.set_split(split);
        }
        let mut difference = self.split.as_ref().is_some_and(|s| s.difference);
        let toggled = ui
            .add_enabled(
                self.split.is_some(),
                egui::Checkbox::new(&mut difference, "difference (median cut vs environment)"),
            )
            .changed();
        if toggled && let Some(split) = &mut self.split {
            split.difference = difference;
        }
        ui.separator();

        ui.label("Median cut lights");
        let mut exponent = (self.light_count as f32).log2().round() as u32;
        let slider = ui.add(egui::Slider::new(&mut exponent, 0..=12).text("lights 2^k"));
        if slider.changed() {
            self.light_count = 1 << exponent;
            self.recut();
        }
        ui.horizontal(|ui| {
            let mut n = self.light_count;
            let drag = ui.add(egui::DragValue::new(&mut n).range(1..=4096).prefix("n = "));
            if drag.changed() && n != self.light_count {
                self.light_count = n;
                self.recut();
            }
            if ui.button("/2").clicked() && self.light_count > 1 {
                self.light_count /= 2;
                self.recut();
            }
            if ui.button("x2").clicked() && self.light_count < 4096 {
                self.light_count *= 2;
                self.recut();
            }
        });
        let before = self.placement;
        egui::ComboBox::from_label("placement")
            .selected_text(self.placement.name())
            .show_ui(ui, |ui| {
                for p in [Placement::Centroid, Placement::Center, Placement::Lum2] {
                    ui.selectable_value(&mut self.placement, p, p.name());
                }
            });
        let method_before = self.method;
        egui::ComboBox::from_label("method")
            .selected_text(self.method.name())
            .show_ui(ui, |ui| {
                for m in [Method::MedianCut, Method::Variance] {
                    ui.selectable_value(&mut self.method, m, m.name());
                }
            });
        if self.placement != before || self.method != method_before {
            self.recut();
        }
        ui.separator();

        ui.heading("Image");
        ui.add(egui::Slider::new(&mut self.exposure, -10.0..=10.0).text("exposure (stops)"));
        ui.horizontal(|ui| {
            let mut stop = self.stop_at.is_some();
            ui.checkbox(&mut stop, "stop at");
            let mut n = self.stop_at.unwrap_or(256);
            ui.add_enabled(
                stop,
                egui::DragValue::new(&mut n).range(1..=65536).suffix(" spp"),
            );
            self.stop_at = stop.then_some(n);
        });
        let rotate = ui.add(
            egui::Slider::new(&mut self.env_rotate, -180.0..=180.0).text("env rotation (deg)"),
        );
        let scale = ui.add(
            egui::Slider::new(&mut self.env_scale, 0.0..=10.0)
                .logarithmic(true)
                .text("env scale"),
        );
        if rotate.changed() || scale.changed() {
            self.recut();
        }
        ui.horizontal(|ui| {
            let c = ui.checkbox(&mut self.clay, "clay");
            let a = ui.add_enabled(
                self.clay,
                egui::Slider::new(&mut self.clay_albedo, 0.0..=1.0).text("albedo"),
            );
            if c.changed() || a.changed() {
                self.scene_dirty = true;
            }
        });
        let mut size = self.size;
        egui::ComboBox::from_label("resolution")
            .selected_text(format!("{}x{}", size.0, size.1))
            .show_ui(ui, |ui| {
                for s in [(320, 240), (640, 480), (800, 600), (1280, 720)] {
                    ui.selectable_value(&mut size, s, format!("{}x{}", s.0, s.1));
                }
            });
        self.resize(size);
        if ui.button("Reset camera").clicked() {
            self.orbit = self.home;
            self.restart = true;
        }
        ui.separator();

        ui.heading("Files");
        ui.horizontal(|ui| {
            if ui.button("Open scene...").clicked() {
                self.open_dialog(Dialog::OpenScene);
            }
            if ui.button("Open map...").clicked() {
                self.open_dialog(Dialog::OpenMap);
            }
        });
        ui.horizontal(|ui| {
            if ui.button("Save image...").clicked() {
                self.open_dialog(Dialog::SaveImage);
            }
            if ui.button("Save lights...").clicked() {
                self.open_dialog(Dialog::SaveLights);
            }
        });
        ui.label("Or drop a .gltf/.glb or .exr/.hdr on the window.");
        ui.separator();

        ui.heading("Statistics");
        ui.label(format!("adapter: {}", self.adapter));
        ui.label(format!(
            "scene: {} ({} triangles)",
            self.scene.name,
            self.scene.triangles.len()
        ));
        ui.label(format!(
            "map: {} ({}x{})",
            self.map.name,
            self.map.width(),
            self.map.height()
        ));
        ui.label(format!("samples: {}", self.samples()));
        ui.label(format!("lights: {}", self.lights.lights.len()));
        ui.checkbox(&mut self.show_timings, "timings");
        if self.show_timings {
            ui.label(format!("median cut: {:.1} ms", self.median_cut_ms));
            ui.label(format!("frame: {:.0} ms", self.frame_ms));
            ui.label(format!("rays/s: {:.2} M", self.rays_per_second / 1e6));
        }
    }

    fn open_dialog(&mut self, kind: Dialog) {
        let mut dialog = match kind {
            Dialog::OpenScene | Dialog::OpenMap => egui_file::FileDialog::open_file(),
            Dialog::SaveImage => egui_file::FileDialog::save_file().default_filename("render.png"),
            Dialog::SaveLights => {
                egui_file::FileDialog::save_file().default_filename("lights.json")
            }
        };
        dialog.open();
        self.dialog = Some((kind, dialog));
    }

    fn show_dialog(&mut self, ctx: &egui::Context) {
        let Some((_, dialog)) = &mut self.dialog else {
            return;
        };
        let selected = dialog
            .show(ctx)
            .selected()
            .then(|| dialog.path().map(Path::to_path_buf))
            .flatten();
        let visible = dialog.visible();
        if let Some(path) = selected {
            let (kind, _) = self.dialog.take().expect("dialog is open");
            match kind {
                Dialog::OpenScene | Dialog::OpenMap => self.open(&path),
                Dialog::SaveImage => self.save_image(&path),
                Dialog::SaveLights => self.save_lights(&path),
            }
        } else if !visible {
            self.dialog = None;
        }
    }

    fn map_panel(&mut self, ui: &mut egui::Ui) {
        let figure = self.figure.get_or_insert_with(|| {
            // A figure at most 1024 wide is plenty for a panel.
            let image = regions_figure(&self.map, &self.lights, None).shrunk(1024);
            let bytes = image.to_srgb8(0.0);
            let color = egui::ColorImage::from_rgba_unmultiplied(
                [image.width() as usize, image.height() as usize],
                &bytes,
            );
            ui.ctx()
                .load_texture("regions", color, egui::TextureOptions::LINEAR)
        });
        let width = ui.available_width().min(2.0 * FIGURE_HEIGHT);
        ui.add(egui::Image::new((
            figure.id(),
            egui::vec2(width, width / 2.0),
        )));
        let total = luminance_f64(self.lights.map.integral);
        let brightest = self
            .lights
            .lights
            .iter()
            .map(|l| luminance_f64(l.irradiance))
            .fold(0.0, f64::max);
        if total > 0.0 {
            ui.label(format!(
                "{} regions; brightest light {:.1} % of the energy",
                self.lights.lights.len(),
                100.0 * brightest / total
            ));
        }
    }

    fn viewport(&mut self, ui: &mut egui::Ui) {
        let available = ui.available_size();
        let aspect = self.size.0 as f32 / self.size.1 as f32;
        let size = if available.x / available.y > aspect {
            egui::vec2(available.y * aspect, available.y)
        } else {
            egui::vec2(available.x, available.x / aspect)
        };
        let (rect, response) = ui.allocate_exact_size(size, egui::Sense::click_and_drag());
        let full = egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0));
        match &mut self.split {
            None => {
                ui.painter()
                    .image(self.texture_id, rect, full, egui::Color32::WHITE);
            }
            Some(split) => {
                // Left of the divider this lighting, right of it the other.
                let d = split.divider;
                let x = rect.left() + d * rect.width();
                let left = egui::Rect::from_min_max(rect.min, egui::pos2(x, rect.bottom()));
                let right = egui::Rect::from_min_max(egui::pos2(x, rect.top()), rect.max);
                ui.painter().image(
                    self.texture_id,
                    left,
                    egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(d, 1.0)),
                    egui::Color32::WHITE,
                );
                ui.painter().image(
                    split.texture_id,
                    right,
                    egui::Rect::from_min_max(egui::pos2(d, 0.0), egui::pos2(1.0, 1.0)),
                    egui::Color32::WHITE,
                );
                ui.painter().line_segment(
                    [egui::pos2(x, rect.top()), egui::pos2(x, rect.bottom())],
                    egui::Stroke::new(2.0, egui::Color32::WHITE),
                );
                let name = |m: Mode| match m {
                    Mode::Environment => "Environment",
                    Mode::MedianCut => "Median cut",
                };
                let font = egui::FontId::proportional(14.0);
                ui.painter().text(
                    left.left_top() + egui::vec2(6.0, 4.0),
                    egui::Align2::LEFT_TOP,
                    name(self.mode),
                    font.clone(),
                    egui::Color32::WHITE,
                );
                ui.painter().text(
                    right.right_top() + egui::vec2(-6.0, 4.0),
                    egui::Align2::RIGHT_TOP,
                    name(match self.mode {
                        Mode::Environment => Mode::MedianCut,
                        Mode::MedianCut => Mode::Environment,
                    }),
                    font,
                    egui::Color32::WHITE,
                );
                // Dragging near the divider moves it instead of the camera.
                if response.drag_started()
                    && let Some(p) = response.interact_pointer_pos()
                {
                    self.dragging_divider = (p.x - x).abs() < 8.0;
                }
                if self.dragging_divider {
                    if let Some(p) = response.interact_pointer_pos() {
                        split.divider = ((p.x - rect.left()) / rect.width()).clamp(0.0, 1.0);
                    }
                    if response.drag_stopped() {
                        self.dragging_divider = false;
                    }
                    return;
                }
            }
        }
        // Orbit (left drag), pan (right or middle drag, or shift), zoom (scroll).
        let delta = response.drag_delta();
        let shift = ui.input(|i| i.modifiers.shift);
        if delta != egui::Vec2::ZERO {
            if response.dragged_by(egui::PointerButton::Primary) && !shift {
                self.orbit.yaw -= delta.x * 0.01;
                self.orbit.pitch = (self.orbit.pitch + delta.y * 0.01).clamp(-1.5, 1.5);
            } else {
                let camera = self.orbit.camera();
                let (right, up, _) = camera.basis();
                let scale =
                    self.orbit.distance * (0.5 * self.orbit.yfov_deg.to_radians()).tan() * 2.0
                        / rect.height();
                self.orbit.target += (-right * delta.x + up * delta.y) * scale;
            }
            self.restart = true;
        }
        if response.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            if scroll != 0.0 {
                self.orbit.distance *= (-scroll * 0.002).exp();
                self.restart = true;
            }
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
                    Mode::Environment => format!("Environment: {} samples", self.samples()),
                    Mode::MedianCut => format!(
                        "Median cut: {} lights, {} samples",
                        self.lights.lights.len(),
                        self.samples()
                    ),
                };
                ui.strong(mode);
                if let Some(e) = self.error.clone() {
                    ui.colored_label(egui::Color32::from_rgb(230, 80, 60), format!("error: {e}"));
                    if ui.small_button("dismiss").clicked() {
                        self.error = None;
                    }
                } else if let Some(last) = self.log.last() {
                    ui.label(last);
                }
            });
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

/// Samples at which a lighting stops accumulating.
fn max_samples(mode: Mode) -> u32 {
    match mode {
        Mode::Environment => MAX_SAMPLES_ENVIRONMENT,
        Mode::MedianCut => MAX_SAMPLES_MEDIAN_CUT,
    }
}

/// The scene's own camera (the first), else a framing of its bounds: the
/// rule every command follows, with nothing asked for.
fn initial_camera(scene: &Scene, size: (u32, u32)) -> Camera {
    scene
        .camera(&CameraRequest::default(), size.0 as f32 / size.1 as f32)
        .expect("the default request names no camera and a valid field of view")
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
