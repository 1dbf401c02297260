//! The viewer's state, in groups: the GPU it renders with, its lanes, the
//! lighting and look the panels set, the camera, the pace of the work, and
//! what the panels show. Public fields are what the tests read.

use crate::engine::EngineInputs;
use std::time::Instant;

use eframe::egui;
use mediancut_core::lights::{LightSet, Placement};
use mediancut_core::partition::Method;
use mediancut_gpu::Mode;
use mediancut_gpu::wgpu;

use super::Orbit;
use super::lane::{EguiRenderer, Lane};

/// eframe's device and queue, and what the app keeps of them.
pub struct Gpu {
    pub(super) device: wgpu::Device,
    pub(super) queue: wgpu::Queue,
    pub(super) egui_renderer: EguiRenderer,
    pub adapter: String,
    /// GPU errors that escaped every error scope, shown instead of panicking.
    pub(super) errors: mediancut_gpu::device::ErrorLog,
    /// Why the device was lost, once it is: every lane's renderer watches it.
    pub(super) lost: mediancut_gpu::device::LostWatch,
    /// Each lighting's kernel compiled into the driver's cache by the
    /// viewer's compiling thread (`ViewerOptions::precompile`), by
    /// `Mode as usize`: a lane waits for its lighting's rather than
    /// compiling it on the UI thread. None without that thread.
    pub(super) compiled: Option<std::sync::Arc<[std::sync::atomic::AtomicBool; 4]>>,
}

/// The A/B split: the other lighting's lane shown right of a draggable
/// divider on the same view.
pub struct Split {
    /// Where the divider is, as a fraction of the image width.
    pub divider: f32,
    /// Show the median cut side as its error against the environment side.
    pub difference: bool,
}

/// The lanes: the lighting shown, and the other side of the toggle.
pub struct Lanes {
    /// The lighting of `mode`; with the split on, left of the divider.
    pub(super) main: Lane,
    /// The other lighting of the toggle, once it has been shown: it keeps
    /// its accumulation, so that toggling back resumes where it was; with
    /// the split on, right of the divider.
    pub(super) other: Option<Lane>,
    pub(super) split: Option<Split>,
    pub(super) dragging_divider: bool,
}

impl Lanes {
    /// Every lane: the main one, and the other lighting's once made.
    pub fn iter_mut(&mut self) -> impl Iterator<Item = &mut Lane> {
        std::iter::once(&mut self.main).chain(self.other.as_mut())
    }
}

/// How the scene is lit: the mode, the lights and what they are cut with,
/// the map's placement, and the materials' switches.
pub struct Lighting {
    pub mode: Mode,
    /// The lighting the toggle sets against median cut: environment,
    /// stratified, or the engine rig.
    pub unbiased: Mode,
    /// Median cut's lights, cut by `method`.
    pub lights: LightSet,
    /// Stratified mode's regions: the same count and placement, cut by
    /// `strata_method` (the same set again where the methods agree).
    pub strata: LightSet,
    pub light_count: usize,
    pub placement: Placement,
    pub method: Method,
    pub strata_method: Method,
    /// Counts the cuts: what each lane's lights were sent from
    /// (`Lane::lights_key`).
    pub cut_generation: u64,
    pub median_cut_ms: f64,
    pub env_rotate: f32,
    pub env_scale: f32,
    pub clay: bool,
    pub clay_albedo: f32,
    /// Environment lighting adds BRDF samples, combined by MIS, and
    /// stratified lighting on narrow lobes (`render`'s default; `--no-mis`).
    pub mis: bool,
    /// Stratified lighting adds the unshadowed control variate
    /// (`render`'s default; `--no-control-variate`).
    pub control_variate: bool,
    /// Median cut takes glossy surfaces' specular lobe from the map
    /// (`render --specular environment`).
    pub specular_from_map: bool,
    /// Counts the maps opened: with the transform, what engine mode's rig
    /// is made from.
    pub map_generation: u64,
    /// Engine mode's rig, made when first shown, with what it was made for.
    pub engine: Option<(EngineKey, EngineInputs)>,
}

/// What an engine rig is made from: the map (its generation) and the
/// rotation and scale it is lit with.
pub type EngineKey = (u64, f32, f32);

/// The exposure, set by hand or from the first sample.
pub struct Look {
    pub exposure: f32,
    /// Set the exposure from the first sample of each new scene or map
    /// (the rule of `render`: the objects' median luminance at mid-grey).
    pub auto_exposure: bool,
    /// A new scene or map awaits its automatic exposure.
    pub(super) exposure_pending: bool,
}

/// The camera and the image it makes.
pub struct View {
    pub size: (u32, u32),
    pub orbit: Orbit,
    pub(super) home: Orbit,
    /// Where the image was drawn last frame (tests aim the pointer with it).
    pub image_rect: Option<egui::Rect>,
}

/// The pace of the work: how much a frame does, when it stops, what it
/// measured, and whether the lanes must start over.
pub struct Pace {
    /// Show times and rates (off for reproducible screenshots).
    pub show_timings: bool,
    /// Stop accumulating at this many samples per pixel.
    pub stop_at: Option<u32>,
    pub(super) frame_ms: f64,
    pub(super) last_frame: Option<Instant>,
    /// The last ray count read back, and when.
    pub(super) rays_seen: Option<(Instant, u64)>,
    pub rays_per_second: f64,
    /// Rays of GPU work submitted per frame, adapted to the adapter's speed.
    pub(super) frame_rays: u64,
    /// The lanes start their frames anew.
    pub(super) restart: bool,
    /// The scene changed (or its clay did) and awaits its upload.
    pub(super) scene_dirty: bool,
}

/// What the panels show beside the image.
pub struct Panels {
    /// The last error, shown in the app until dismissed.
    pub error: Option<String>,
    /// Messages (warnings, saved files), newest last.
    pub log: Vec<String>,
    /// The map panel's figure of regions, and whether of stratified
    /// mode's strata (else median cut's lights).
    pub(super) figure: Option<(bool, egui::TextureHandle)>,
    pub(super) dialog: Option<(super::Dialog, egui_file::FileDialog)>,
}
