//! The renderer, the crate's facade: scene, map and lights uploaded once
//! (`upload`); each frame, begun with one [`RenderSettings`], adds samples
//! to an accumulator in the dispatches [`crate::frame::plan`] lays out
//! (`dispatch`); the image is the accumulator divided by the samples
//! taken, so it is exact at any point, shown or read back (`output`).

mod dispatch;
mod engine;
mod output;
mod raster;
mod upload;

pub(crate) use raster::placeholder_visibility;
pub use raster::raster_side;

use bytemuck::Zeroable;
use mediancut_core::envmap::EnvTransform;
use mediancut_core::image::Image;
use mediancut_core::scene::Camera;

use crate::abi::{ACCUMULATOR_HEADER_BYTES, GpuEnvLayout, GpuParams, MAX_IMAGE_SIDE};
use crate::abi::{WIDEST_ROW_TEXELS, bindings};
use crate::device::{LostWatch, check_device};
use crate::error::{RenderError, validated};
use crate::frame::display::DisplayKernels;
use crate::frame::plan::{Dispatch, RAYS_PER_DISPATCH};
use crate::frame::readback::RayCounter;
use crate::pipelines::kernels::RenderKernels;
use crate::pipelines::{CameraRays, Mode, Tracer};
use crate::resources::SceneBuffers;
use dispatch::{DISPATCHES_PER_SUBMIT, PARAMS_STRIDE};

/// Everything about a frame but the samples: every switch that changes a
/// frame is a field here, and a frame starts with [`Renderer::begin`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RenderSettings {
    pub mode: Mode,
    pub camera: Camera,
    pub width: u32,
    pub height: u32,
    pub env_transform: EnvTransform,
    /// Changes every random number of the frame.
    pub seed: u32,
    /// Median cut: the lights are spread over this many consecutive samples
    /// of each pixel (interleaved sampling, Keller & Heidrich 2001), each
    /// evaluated once in that cycle and weighted by it; a whole cycle sums
    /// every light. 1 evaluates every light at every sample.
    pub light_interleave: u32,
    /// Median cut and stratified: shadow rays in proportion to energy.
    /// This many draw slots, spread over `light_interleave` samples as the
    /// lights are, each drawing a light with odds its share of the energy
    /// (stratified over the slots) and weighted by the inverse, so that the
    /// sun's lights get a ray at most samples and a dim light one a pixel
    /// or fewer, with the expectation of every light at every sample. 0
    /// for one light a slot (interleaved, or all).
    pub light_draws: u32,
    /// Environment and stratified mode: add a BRDF sample (and shadow ray)
    /// to each camera sample's map samples (stratified: its regions'),
    /// combined by multiple importance sampling.
    pub mis: bool,
    /// Environment mode with MIS: draw the map's samples from the
    /// compensated distribution (`EnvSampler::compensated`: only where the
    /// map stands above its mean, the BRDF samples covering the rest),
    /// which lowers the variance at no cost. False keeps the plain one.
    pub mis_compensation: bool,
    /// Stratified mode: add to each region's draw the control variate of
    /// the unshadowed diffuse lobe, `beta c (n . M - L (n . w) / pdf)` (M
    /// the region's first moment, c the diffuse lobe's constant part, `(1 -
    /// metallic) (1 - F0) baseColor / pi`, beta the share of the pixel's
    /// other draws in the pass that reached the sky), whose mean is zero: a
    /// Lambertian draw of an unoccluded region above the horizon is then
    /// exact where beta is 1. Not where the point takes MIS. Unbiased.
    pub control_variate: bool,
    /// Median cut with `--specular environment`: the lights light the
    /// diffuse lobe only, and each camera sample adds one sample of the
    /// specular lobe (GGX visible normals) looking up the map, with a
    /// shadow ray, so that glossy reflections show the map rather than n
    /// highlights. Lambertian surfaces are unaffected.
    pub specular_from_map: bool,
    /// Environment mode: add the uploaded lights as delta lights (a sun
    /// split from its map, lighting beside the residual map), one shadow
    /// ray each, interleaved like median cut's.
    pub lights_in_environment: bool,
    /// Rays one dispatch aims for ([`RenderSettings::DISPATCH_RAYS`], about
    /// four million): smaller keeps an interactive app responsive on slow
    /// adapters. Only how the work is cut; the image is the same, but for
    /// stratified mode's control variate, whose beta is counted over the
    /// pixel's draws in one dispatch (the same mean, other noise).
    pub dispatch_rays: u64,
    /// How camera rays find what they see: rasterized in blocks of samples
    /// (where the scene allows: [`CameraRays::Raster`]) or traced. The
    /// same estimator (a box filter), with the pixel's samples stratified
    /// over it when rasterized.
    pub camera_rays: CameraRays,
}

impl RenderSettings {
    /// The default of [`RenderSettings::dispatch_rays`].
    pub const DISPATCH_RAYS: u64 = RAYS_PER_DISPATCH;

    /// A frame of `mode` through `camera` at `width` x `height` with every
    /// option at its plainest: the map unrotated at scale 1, seed 1, every
    /// light at every sample, no MIS (the compensated distribution chosen
    /// for when `mis` is set), the specular lobe from the lights, no delta
    /// lights in environment mode, dispatches of [`Self::DISPATCH_RAYS`],
    /// camera rays rasterized where the scene allows.
    /// The command line's defaults differ (interleaved lights with draws,
    /// MIS in environment mode): set the fields, as `render` does.
    pub fn new(mode: Mode, camera: Camera, width: u32, height: u32) -> Self {
        RenderSettings {
            mode,
            camera,
            width,
            height,
            env_transform: EnvTransform::default(),
            seed: 1,
            light_interleave: 1,
            light_draws: 0,
            mis: false,
            mis_compensation: true,
            control_variate: false,
            specular_from_map: false,
            lights_in_environment: false,
            dispatch_rays: Self::DISPATCH_RAYS,
            camera_rays: CameraRays::Raster,
        }
    }
}

/// A finished (or partial) frame read back from the GPU.
pub struct RenderOutput {
    /// Linear radiance per pixel; alpha is the fraction of camera samples that hit geometry.
    pub image: Image,
    pub samples: u32,
    /// Camera rays, one per pixel per sample.
    pub primary_rays: u64,
    /// Camera rays actually traced: median cut retraces each camera ray
    /// once per chunk of lights (see lighting.wgsl).
    pub primary_rays_traced: u64,
    pub shadow_rays: u64,
}

/// The GPU memory a map takes, for `--stats`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct EnvMemory {
    /// The texels' texture (RGBA f32).
    pub texture_bytes: u64,
    /// The sampling tables.
    pub table_bytes: u64,
    /// The side of the sampling cells, in texels.
    pub cell: u32,
}

/// What the kernels need to know of the uploaded map.
#[derive(Debug, Clone, Copy)]
struct UploadedEnvironment {
    width: u32,
    height: u32,
    cell: u32,
    integral: f32,
    layout: GpuEnvLayout,
    /// The tables environment mode draws from with MIS (compensated).
    mis_integral: f32,
    mis_layout: GpuEnvLayout,
}

/// What has been uploaded, beyond the buffers themselves.
#[derive(Debug, Clone, Copy, Default)]
struct Uploaded {
    scene: bool,
    /// Shadow-ray offset along the geometric normal.
    ray_epsilon: f32,
    /// `abi::SURFACE_TESTS_*` bits the scene's materials need.
    surface_tests: u32,
    env: Option<UploadedEnvironment>,
    light_count: u32,
    /// Whether the lights carry their strata (stratified mode).
    has_strata: bool,
    /// Engine mode's rig.
    engine: Option<engine::UploadedEngine>,
}

/// The progressive sample in flight: its dispatches, how many are
/// submitted, and the rows that already have it.
#[derive(Default)]
struct Progress {
    pending: Vec<Dispatch>,
    next: usize,
    rows_ahead: u32,
}

/// The frame being rendered.
#[derive(Default)]
struct Frame {
    settings: Option<RenderSettings>,
    samples_done: u32,
    progress: Progress,
}

pub struct Renderer {
    device: wgpu::Device,
    queue: wgpu::Queue,
    kernels: RenderKernels,
    display: DisplayKernels,
    /// One parameter block per dispatch of a submit.
    params: wgpu::Buffer,
    buffers: SceneBuffers,
    bind_group: wgpu::BindGroup,
    uploaded: Uploaded,
    frame: Frame,
    counter: RayCounter,
    /// Why the device was lost, once wgpu says it was.
    lost: LostWatch,
    /// Camera rays by rasterization.
    raster: raster::CameraRaster,
    /// The lightings whose kernel has run once (`prepare`), by [`Mode::ALL`].
    prepared: [bool; 4],
}

impl Renderer {
    /// A renderer whose kernels will be built for `tracer`: each lighting's
    /// on first use ([`Renderer::prepare`]). Ray queries need a device created with them
    /// ([`crate::device::device_descriptor`]; see also
    /// [`crate::TracerChoice::resolve`]). `lost` is the device's watch
    /// ([`LostWatch::install`], done once where the device is made).
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        lost: &LostWatch,
        tracer: Tracer,
    ) -> Result<Self, RenderError> {
        check_device(device, tracer == Tracer::RayQuery)?;
        let limits = device.limits();
        let (storage_buffers, storage_textures) = bindings::storage_counts(bindings::LIGHTING);
        for (what, available, needed) in [
            (
                "storage buffers",
                limits.max_storage_buffers_per_shader_stage,
                storage_buffers,
            ),
            (
                "storage textures",
                limits.max_storage_textures_per_shader_stage,
                storage_textures,
            ),
        ] {
            if available < needed {
                return Err(RenderError::TooFewBindings {
                    what,
                    available,
                    needed,
                });
            }
        }
        let side = limits.max_texture_dimension_2d;
        if side < WIDEST_ROW_TEXELS {
            return Err(RenderError::TextureSideTooSmall {
                available: side,
                needed: WIDEST_ROW_TEXELS,
            });
        }
        let (kernels, display, params, buffers, raster) = validated(device, || {
            Ok((
                RenderKernels::new(device, tracer),
                DisplayKernels::new(device),
                device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("params"),
                    size: PARAMS_STRIDE * DISPATCHES_PER_SUBMIT as u64,
                    usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                }),
                SceneBuffers::placeholders(device, queue, tracer)?,
                raster::CameraRaster::new(device),
            ))
        })?;
        let bind_group = buffers.bind_group(device, &kernels.layout, &params);
        let renderer = Renderer {
            device: device.clone(),
            queue: queue.clone(),
            kernels,
            display,
            params,
            buffers,
            bind_group,
            uploaded: Uploaded::default(),
            frame: Frame::default(),
            counter: RayCounter::new(device),
            lost: lost.clone(),
            raster,
            prepared: [false; 4],
        };
        Ok(renderer)
    }

    /// Compile `modes`' kernels for `tracer` on a device of their own from
    /// `adapter`, and return once they have run: where the driver keeps a
    /// shader cache on disk (Mesa's drivers, lavapipe among them), a
    /// renderer on another device then finds them compiled. `compiled` is
    /// called with each mode once its kernel has run. The viewer calls it
    /// on a thread of its own, so that its window does not wait for the
    /// driver. A driver compiles a kernel when it first runs (lavapipe
    /// does), so this runs each once; on its own device, it does not hold
    /// up the queue of the device that draws.
    pub fn precompile(
        adapter: &wgpu::Adapter,
        tracer: Tracer,
        modes: &[Mode],
        mut compiled: impl FnMut(Mode),
    ) -> Result<(), RenderError> {
        let (device, queue) =
            crate::device::request_device(adapter).map_err(|e| RenderError::Gpu(e.to_string()))?;
        let lost = LostWatch::install(&device);
        let mut renderer = Renderer::new(&device, &queue, &lost, tracer)?;
        for &mode in modes {
            renderer.prepare(mode)?;
            compiled(mode);
        }
        Ok(())
    }

    /// Whether `mode`'s kernel is built and has run ([`Renderer::prepare`]).
    pub fn is_prepared(&self, mode: Mode) -> bool {
        self.prepared[mode as usize]
    }

    /// Build `mode`'s kernel and run it once on empty work, unless that was
    /// done: the driver's compilation (half a minute on lavapipe the first
    /// time, a second once its shader cache has it) then falls here and
    /// not in a render's time. [`Renderer::begin`] does it for its mode;
    /// call it first to time the two apart.
    pub fn prepare(&mut self, mode: Mode) -> Result<(), RenderError> {
        if self.prepared[mode as usize] {
            return Ok(());
        }
        self.check_lost()?;
        validated(&self.device, || {
            let blank = GpuParams::zeroed();
            self.queue
                .write_buffer(&self.params, 0, bytemuck::bytes_of(&blank));
            let mut encoder = self.device.create_command_encoder(&Default::default());
            {
                let mut pass = encoder.begin_compute_pass(&Default::default());
                pass.set_pipeline(self.kernels.pipeline(mode));
                pass.set_bind_group(0, &self.bind_group, &[0]);
                pass.dispatch_workgroups(1, 1, 1);
            }
            self.queue.submit([encoder.finish()]);
            self.wait()
        })?;
        self.prepared[mode as usize] = true;
        Ok(())
    }

    fn wait(&self) -> Result<(), RenderError> {
        let polled = self
            .device
            .poll(wgpu::PollType::wait_indefinitely())
            .map(|_| ())
            .map_err(|e| RenderError::Gpu(e.to_string()));
        self.check_lost()?;
        polled
    }

    /// [`RenderError::DeviceLost`] once the device is gone. wgpu reports a
    /// loss while it maintains the device, so this polls it (without
    /// waiting) first.
    pub(crate) fn check_lost(&self) -> Result<(), RenderError> {
        let _ = self.device.poll(wgpu::PollType::Poll);
        match self.lost.reason() {
            Some(reason) => Err(RenderError::DeviceLost(reason)),
            None => Ok(()),
        }
    }

    /// After any buffer changed: a new bind group, and the frame starts over.
    fn buffers_changed(&mut self) {
        self.bind_group = self
            .buffers
            .bind_group(&self.device, &self.kernels.layout, &self.params);
        self.frame.samples_done = 0;
        self.raster.forget();
    }

    /// The GPU memory the uploaded map takes (zero before one is).
    pub fn env_memory(&self) -> EnvMemory {
        match self.uploaded.env {
            Some(env) => EnvMemory {
                texture_bytes: env.width as u64 * env.height as u64 * 16,
                table_bytes: self.buffers.env.size(),
                cell: env.cell,
            },
            None => EnvMemory::default(),
        }
    }

    /// The tracer the kernels were built with.
    pub fn tracer(&self) -> Tracer {
        self.kernels.tracer
    }

    pub fn samples_done(&self) -> u32 {
        self.frame.samples_done
    }

    /// Number of lights with energy uploaded.
    pub fn light_count(&self) -> u32 {
        self.uploaded.light_count
    }

    /// Start a new frame: clears the accumulator.
    pub fn begin(&mut self, settings: RenderSettings) -> Result<(), RenderError> {
        self.check_lost()?;
        self.prepare(settings.mode)?;
        let (w, h) = (settings.width, settings.height);
        if !(1..=MAX_IMAGE_SIDE).contains(&w) || !(1..=MAX_IMAGE_SIDE).contains(&h) {
            return Err(RenderError::BadSize {
                width: w,
                height: h,
            });
        }
        let bytes = ACCUMULATOR_HEADER_BYTES + w as u64 * h as u64 * 16;
        let limit = self.device.limits().max_storage_buffer_binding_size;
        if bytes > limit {
            return Err(RenderError::BufferTooLarge {
                what: format!("{w}x{h} image"),
                bytes,
                limit,
            });
        }
        if self.buffers.accumulator.size() != bytes {
            self.buffers.accumulator = self.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("accumulator"),
                size: bytes,
                usage: wgpu::BufferUsages::STORAGE
                    | wgpu::BufferUsages::COPY_SRC
                    | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            self.buffers_changed();
        }
        if let Some(view) = self.raster.begin(&self.device, w, h) {
            self.buffers.visibility = view;
            self.buffers_changed();
        }
        let mut encoder = self.device.create_command_encoder(&Default::default());
        encoder.clear_buffer(&self.buffers.accumulator, 0, None);
        self.queue.submit([encoder.finish()]);
        self.frame = Frame {
            settings: Some(settings),
            ..Frame::default()
        };
        Ok(())
    }

    /// The cells along a pixel's side of the frame's camera raster (k:
    /// blocks of k^2 samples a pass), 0 where the frame traces its camera
    /// rays or none has begun.
    pub fn camera_raster_side(&self) -> u32 {
        self.frame
            .settings
            .map_or(0, |settings| self.raster_side(&settings))
    }

    fn settings(&self) -> Result<RenderSettings, RenderError> {
        self.frame
            .settings
            .ok_or(RenderError::NotReady("call begin() first"))
    }
}
