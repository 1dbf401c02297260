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

mod files;
mod frames;
mod lane;
mod orbit;
mod panels;
mod setup;
mod state;
mod viewport;

pub use orbit::Orbit;
pub use setup::{ViewerOptions, run, wgpu_setup};

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use eframe::egui;
use mediancut_core::color::count;
use mediancut_core::envmap::EnvTransform;
use mediancut_core::lights::{CutOptions, Placement, cut_lights};
use mediancut_core::partition::Method;
use mediancut_core::scene::{CameraRequest, Scene, default_scene};
use mediancut_gpu::Mode;
use mediancut_gpu::wgpu;

use crate::inputs::{MAX_TEXTURE_SIDE, read_map, read_scene};
use lane::{Lane, Upload};
use state::{Gpu, Lanes, Lighting, Look, Pace, Panels, View};

use crate::prepared::Inputs;

/// Samples at which accumulation stops (per lighting).
const MAX_SAMPLES_ENVIRONMENT: u32 = 4096;
/// Stratified lighting's cycle of samples at most (`settings`): every
/// region once per cycle.
const STRATIFIED_CYCLE: u32 = 16;
const MAX_SAMPLES_MEDIAN_CUT: u32 = 64;
/// Rays of GPU work submitted per frame before adapting to the adapter's speed.
const INITIAL_FRAME_RAYS: u64 = 1 << 18;
/// Height of the map figure in its panel.
const FIGURE_HEIGHT: f32 = 200.0;
/// The frame time the per-frame work aims for: responsive, yet most of
/// the frame is rendering.
const TARGET_FRAME_SECONDS: f64 = 0.12;

/// What [`ViewerApp::upload`] sends to every lane: a scene, or the app's
/// own map (with its sampler). The lights go to each lane as its lighting
/// needs them (`ensure_lights`).
enum Send<'a> {
    /// The scene as shown (with the inputs' BVH).
    Scene(&'a Scene),
    Map,
}

enum Dialog {
    OpenScene,
    OpenMap,
    SaveImage,
    SaveLights,
}

/// The app's state, in the groups of [`state`]. Public fields are what
/// the tests read.
pub struct ViewerApp {
    gpu: Gpu,
    lanes: Lanes,
    /// The scene (without clay: `shown_scene` applies it) and the map, with
    /// the BVH and the sampler.
    pub inputs: Inputs,
    pub lighting: Lighting,
    pub look: Look,
    pub view: View,
    pub pace: Pace,
    pub panels: Panels,
    /// What a scene opened or dropped may take (`--max-memory`).
    budgets: mediancut_core::scene::Budgets,
}

/// The lighting the window opens in.
const START_MODE: Mode = Mode::Environment;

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
        let scene = read_scene(options.scene.as_deref(), &options.budgets).unwrap_or_else(|e| {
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
        let gpu_errors = mediancut_gpu::device::ErrorLog::install(&device);
        let lost = mediancut_gpu::device::LostWatch::install(&device);
        // Within the device's texture limit (see `wgpu_setup`).
        let size = options.size.map_or((640, 480), |(w, h)| {
            (w.clamp(1, MAX_TEXTURE_SIDE), h.clamp(1, MAX_TEXTURE_SIDE))
        });
        let main = Lane::new(&device, &queue, &lost, &state.renderer, size, tracer)
            .map_err(|e| e.to_string())?;
        // Every lighting's kernel compiles on a thread, on a device of its
        // own, into the driver's shader cache (START_MODE's first): a lane
        // waits for its lighting's there and then finds it compiled, so
        // that neither the first frame nor a switch holds the window up
        // (half a minute a kernel on lavapipe's first run).
        let compiled = options.precompile.then(|| {
            let compiled: std::sync::Arc<[AtomicBool; 4]> = std::sync::Arc::default();
            let (adapter, done, ctx) =
                (state.adapter.clone(), compiled.clone(), cc.egui_ctx.clone());
            std::thread::spawn(move || {
                let order: Vec<Mode> = std::iter::once(START_MODE)
                    .chain(Mode::ALL.into_iter().filter(|&m| m != START_MODE))
                    .collect();
                let result = mediancut_gpu::Renderer::precompile(&adapter, tracer, &order, |m| {
                    done[m as usize].store(true, Ordering::Release);
                    ctx.request_repaint();
                });
                if let Err(e) = result {
                    // The lanes compile their own, as without the thread.
                    eprintln!("mediancut: compiling the kernels ahead failed: {e}");
                    done.iter().for_each(|d| d.store(true, Ordering::Release));
                    ctx.request_repaint();
                }
            });
            compiled
        });
        let home = home_orbit(&scene, size);
        let t = Instant::now();
        let lights = cut_lights(&map, &EnvTransform::default(), &CutOptions::default())
            .map_err(|e| e.to_string())?;
        let median_cut_ms = t.elapsed().as_secs_f64() * 1e3;
        let strata = cut_lights(
            &map,
            &EnvTransform::default(),
            &CutOptions {
                method: Method::STRATIFIED_DEFAULT,
                ..CutOptions::default()
            },
        )
        .map_err(|e| e.to_string())?;
        let mut app = ViewerApp {
            gpu: Gpu {
                device,
                queue: queue.clone(),
                egui_renderer: state.renderer.clone(),
                adapter,
                errors: gpu_errors,
                lost,
                compiled,
            },
            lanes: Lanes {
                main,
                other: None,
                split: None,
                dragging_divider: false,
            },
            inputs: Inputs::new(scene, map),
            lighting: Lighting {
                mode: START_MODE,
                unbiased: Mode::Environment,
                lights,
                strata,
                light_count: 64,
                placement: Placement::Centroid,
                method: Method::MedianCut,
                strata_method: Method::STRATIFIED_DEFAULT,
                cut_generation: 0,
                median_cut_ms,
                env_rotate: 0.0,
                env_scale: 1.0,
                clay: false,
                clay_albedo: 0.8,
                mis: false,
                control_variate: true,
                specular_from_map: false,
                map_generation: 0,
                engine: None,
            },
            look: Look {
                exposure: 0.0,
                auto_exposure: true,
                exposure_pending: true,
            },
            view: View {
                size,
                orbit: home,
                home,
                image_rect: None,
            },
            pace: Pace {
                show_timings: true,
                stop_at: None,
                frame_ms: 0.0,
                last_frame: None,
                rays_seen: None,
                rays_per_second: 0.0,
                frame_rays: INITIAL_FRAME_RAYS,
                restart: true,
                scene_dirty: true,
            },
            panels: Panels {
                error,
                log,
                figure: None,
                dialog: None,
            },
            budgets: options.budgets,
        };
        // The lights were cut above, once, and go to the lane with its first
        // frame (ensure_lights), as the scene does.
        app.lanes
            .main
            .upload(&Upload {
                scene: None,
                map: Some((&app.inputs.map, &app.inputs.sampler)),
            })
            .map_err(|e| e.to_string())?;
        Ok(app)
    }

    fn transform(&self) -> EnvTransform {
        EnvTransform {
            rotate_deg: self.lighting.env_rotate,
            scale: self.lighting.env_scale,
        }
    }

    /// The device and queue the app renders with (eframe's).
    pub fn gpu(&self) -> (&wgpu::Device, &wgpu::Queue) {
        (&self.gpu.device, &self.gpu.queue)
    }

    /// The texture egui shows: the tone-mapped frame.
    pub fn frame_texture(&self) -> &wgpu::Texture {
        &self.lanes.main.texture
    }

    /// The frame so far, read back from the GPU (waits for submitted work).
    pub fn read_frame(
        &self,
    ) -> Result<mediancut_gpu::renderer::RenderOutput, mediancut_gpu::RenderError> {
        self.lanes.main.renderer.finish()?;
        self.lanes.main.renderer.read()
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
                let mode = match self.lighting.mode {
                    Mode::Environment => format!("Environment: {}", samples(self.samples())),
                    Mode::Engine => format!("Engine rig: {}", samples(self.samples())),
                    Mode::MedianCut => format!(
                        "Median cut: {}, {}",
                        count(self.lighting.lights.lights.len(), "light", "lights"),
                        samples(self.samples())
                    ),
                    Mode::Stratified => format!(
                        "Stratified: {}, {}",
                        count(self.lighting.strata.lights.len(), "region", "regions"),
                        samples(self.samples())
                    ),
                };
                ui.strong(mode);
                if let Some(m) = self.waiting_for_kernel() {
                    ui.label(format!(
                        "compiling the {} kernel (half a minute the first time on lavapipe; cached after)",
                        m.name()
                    ));
                }
                if self.panels.error.is_none()
                    && let Some(last) = self.panels.log.last()
                {
                    ui.label(last);
                }
            });
            // Errors in full, wrapped to the window, until dismissed.
            if let Some(e) = self.panels.error.clone() {
                ui.horizontal_wrapped(|ui| {
                    ui.colored_label(egui::Color32::from_rgb(230, 80, 60), format!("error: {e}"));
                    if ui.small_button("dismiss").clicked() {
                        self.panels.error = None;
                    }
                });
            }
        });
        egui::CentralPanel::default().show(ui, |ui| self.viewport(ui));
        self.show_dialog(&ctx);

        self.advance();
        if let Some(e) = self.gpu.errors.take().pop() {
            self.panels.error = Some(format!("GPU: {e}"));
        }
        self.update_timing();
        if self.waiting_for_kernel().is_some() {
            // The compiling thread repaints when it is done.
            ctx.request_repaint_after(std::time::Duration::from_millis(250));
        } else if self.busy() {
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
