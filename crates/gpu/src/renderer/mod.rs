//! The compute renderer: scene, map and lights uploaded once; each frame
//! adds samples to an accumulator in the dispatches [`crate::plan`] lays
//! out; the image is the accumulator divided by the samples taken, so it is
//! exact at any point. Pipelines live in [`crate::kernels`] and
//! [`crate::display`], host-side packing in [`crate::pack`], read-back in
//! [`crate::readback`].

use std::borrow::Cow;

use bytemuck::Zeroable;
use mediancut_core::bvh::Bvh;
use mediancut_core::envmap::{EnvMap, EnvSampler, EnvTransform};
use mediancut_core::image::Image;
use mediancut_core::lights::LightSet;
use mediancut_core::scene::{Camera, Scene};
use wgpu::util::DeviceExt;

use crate::display::{DisplayKernels, DisplayKind, FrameView};
use crate::kernels::{RenderKernels, STORAGE_BINDINGS, STORAGE_TEXTURE_BINDINGS};
use crate::layout::*;
use crate::pack::{PackedEnvironment, PackedStrata, PreparedScene, env_texels_rgba, pack_lights};
pub use crate::plan::Mode;
use crate::plan::{Dispatch, FrameShape, RAYS_PER_DISPATCH, light_chunks, plan};
use crate::readback::{RayCounter, read_buffer, shadow_rays_of};
use crate::tracer::{SceneAccel, Tracer, check_device};

/// The largest image side the renderer accepts.
pub const MAX_IMAGE_SIDE: u32 = 16384;

#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error(
        "the {what} needs {bytes} bytes in one storage buffer, above this adapter's limit of {limit} bytes (max_storage_buffer_binding_size); use a smaller {what}"
    )]
    BufferTooLarge {
        what: String,
        bytes: u64,
        limit: u64,
    },
    #[error("the GPU reported an error: {0}")]
    Gpu(String),
    #[error(
        "this device allows {available} {what} per shader stage; the renderer binds {needed} (request the adapter's own limit, as mediancut_gpu::context::required_limits does)"
    )]
    TooFewBindings {
        what: &'static str,
        available: u32,
        needed: u32,
    },
    #[error(
        "this device allows textures of {available} texels a side; the renderer's BVH texture is {needed} wide (request the adapter's own limit, as mediancut_gpu::context::required_limits does)"
    )]
    TextureSideTooSmall { available: u32, needed: u32 },
    #[error(
        "--tracer ray-query: the adapter '{adapter}' ({driver}) has no ray queries (VK_KHR_ray_query); use --tracer bvh or auto, or a driver that has them (lavapipe from Mesa 24 or later, or a GPU with ray tracing)"
    )]
    NoRayQueries { adapter: String, driver: String },
    #[error(
        "the scene has {triangles} triangles, above this adapter's limit of {limit} per acceleration structure; use --tracer bvh"
    )]
    TooManyTriangles { triangles: usize, limit: usize },
    #[error(
        "the scene has {count} {what}, above this adapter's limit of {limit} ({per_row} a row of a texture of max_texture_dimension_2d rows); split the scene"
    )]
    SceneTooLarge {
        what: &'static str,
        count: usize,
        limit: usize,
        per_row: u32,
    },
    #[error(
        "the map is {width}x{height}, above this adapter's texture limit of {limit} texels a side; downsample it"
    )]
    MapTooLarge { width: u32, height: u32, limit: u32 },
    #[error(transparent)]
    InvalidBvh(#[from] mediancut_core::bvh::InvalidBvh),
    #[error("nothing to render: {0}")]
    NotReady(&'static str),
    #[error("the image size {width}x{height} is not usable (each side from 1 to {MAX_IMAGE_SIDE})")]
    BadSize { width: u32, height: u32 },
}

/// Everything about a frame but the samples.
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
    /// Environment mode: add a BRDF sample (and shadow ray) to
    /// each map sample, combined by multiple importance sampling.
    pub mis: bool,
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

/// Dispatches per submit (each has its own 256-byte parameter block).
const DISPATCHES_PER_SUBMIT: usize = 16;
const PARAMS_STRIDE: u64 = 256;
/// Width of a workgroup row (x >= 8 keeps lavapipe happy; see the kernels).
const WORKGROUP_X: u32 = 64;
/// Placeholder and tiny buffers are padded to this, more than any element.
const MIN_BINDING_BYTES: u64 = 256;

/// The per-scene data on the GPU: one texture or buffer per binding of the
/// kernels.
struct SceneBuffers {
    /// The BVH's nodes and triangles (bindings 1 and 2, read-only storage
    /// textures: layout::node_texels, triangle_texels).
    nodes: wgpu::TextureView,
    triangles: wgpu::TextureView,
    /// Bindings 3 and 4, read-only storage textures as well.
    shading: wgpu::TextureView,
    materials: wgpu::TextureView,
    textures: wgpu::Buffer,
    env: wgpu::Buffer,
    /// The map's texels (binding 11).
    env_texels: wgpu::TextureView,
    lights: wgpu::Buffer,
    accumulator: wgpu::Buffer,
    strata: wgpu::Buffer,
    /// The ray-query tracer's acceleration structure (binding 10).
    accel: Option<SceneAccel>,
}

/// What the kernels need to know of the uploaded map.
#[derive(Debug, Clone, Copy)]
struct UploadedEnvironment {
    width: u32,
    height: u32,
    cell: u32,
    integral: f32,
    layout: GpuEnvLayout,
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

/// Rows of the map written to its texture per upload call, so that no
/// second copy of an 8K map is ever held whole.
const TEXEL_ROWS_PER_WRITE: u32 = 256;

/// The progressive sample in flight: its dispatches, how many are
/// submitted, and the rows that already have it.
#[derive(Default)]
struct Progress {
    pending: Vec<Dispatch>,
    next: usize,
    rows_ahead: u32,
}

pub struct Renderer {
    device: wgpu::Device,
    queue: wgpu::Queue,
    kernels: RenderKernels,
    display: DisplayKernels,
    params: wgpu::Buffer,
    buffers: SceneBuffers,
    bind_group: wgpu::BindGroup,
    has_scene: bool,
    ray_epsilon: f32,
    surface_tests: u32,
    /// Median cut: the specular lobe from the map (set_specular_from_map).
    specular_from_map: bool,
    env: Option<UploadedEnvironment>,
    light_count: u32,
    /// Whether the lights uploaded carry their strata (stratified mode).
    has_strata: bool,
    /// Environment mode with the lights as delta lights too.
    lights_in_environment: bool,
    settings: Option<RenderSettings>,
    samples_done: u32,
    dispatch_rays: u64,
    progress: Progress,
    counter: RayCounter,
}

impl Renderer {
    /// Compile the kernels for `tracer` and run each once on empty work, so
    /// that the driver's pipeline compilation is not counted in render
    /// times. Ray queries need a device created with them
    /// ([`crate::context::device_descriptor`]; see also
    /// [`crate::TracerChoice::resolve`]).
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        tracer: Tracer,
    ) -> Result<Self, RenderError> {
        check_device(device, tracer)?;
        let limits = device.limits();
        for (what, available, needed) in [
            (
                "storage buffers",
                limits.max_storage_buffers_per_shader_stage,
                STORAGE_BINDINGS,
            ),
            (
                "storage textures",
                limits.max_storage_textures_per_shader_stage,
                STORAGE_TEXTURE_BINDINGS,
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
        let side = device.limits().max_texture_dimension_2d;
        if side < NODE_ROW_TEXELS {
            return Err(RenderError::TextureSideTooSmall {
                available: side,
                needed: NODE_ROW_TEXELS,
            });
        }
        let placeholder = |label: &str, extra: wgpu::BufferUsages| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: MIN_BINDING_BYTES,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST | extra,
                mapped_at_creation: false,
            })
        };
        let none = wgpu::BufferUsages::empty();
        let (kernels, display, params, buffers) = validated(device, || {
            Ok((
                RenderKernels::new(device, tracer),
                DisplayKernels::new(device),
                device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("params"),
                    size: PARAMS_STRIDE * DISPATCHES_PER_SUBMIT as u64,
                    usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                }),
                SceneBuffers {
                    nodes: texel_texture(device, queue, "BVH nodes", node_texels(&[])),
                    triangles: texel_texture(device, queue, "triangles", triangle_texels(&[])),
                    shading: texel_texture(device, queue, "shading", shading_texels(&[])),
                    materials: texel_texture(device, queue, "materials", material_texels(&[])),
                    textures: placeholder("textures", none),
                    env: placeholder("environment", none),
                    env_texels: env_texture(device, 1, 1).create_view(&Default::default()),
                    lights: placeholder("lights", none),
                    accumulator: placeholder("accumulator", wgpu::BufferUsages::COPY_SRC),
                    strata: placeholder("strata", none),
                    accel: match tracer {
                        Tracer::RayQuery => Some(SceneAccel::build(device, queue, &[], false)?),
                        Tracer::Bvh => None,
                    },
                },
            ))
        })?;
        let bind_group = bind_group(device, &kernels.layout, &params, &buffers);
        let renderer = Renderer {
            device: device.clone(),
            queue: queue.clone(),
            kernels,
            display,
            params,
            buffers,
            bind_group,
            has_scene: false,
            ray_epsilon: 0.0,
            surface_tests: 0,
            specular_from_map: false,
            env: None,
            light_count: 0,
            has_strata: false,
            lights_in_environment: false,
            settings: None,
            samples_done: 0,
            dispatch_rays: RAYS_PER_DISPATCH,
            progress: Progress::default(),
            counter: RayCounter::new(device),
        };
        renderer.warm_up()?;
        Ok(renderer)
    }

    /// One dispatch of each kernel with no pixels to do.
    fn warm_up(&self) -> Result<(), RenderError> {
        validated(&self.device, || {
            let blank = GpuParams::zeroed();
            self.queue
                .write_buffer(&self.params, 0, bytemuck::bytes_of(&blank));
            let mut encoder = self.device.create_command_encoder(&Default::default());
            for mode in [Mode::MedianCut, Mode::Environment, Mode::Stratified] {
                let mut pass = encoder.begin_compute_pass(&Default::default());
                pass.set_pipeline(self.kernels.pipeline(mode));
                pass.set_bind_group(0, &self.bind_group, &[0]);
                pass.dispatch_workgroups(1, 1, 1);
            }
            self.queue.submit([encoder.finish()]);
            self.wait()
        })
    }

    fn wait(&self) -> Result<(), RenderError> {
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map(|_| ())
            .map_err(|e| RenderError::Gpu(e.to_string()))
    }

    fn storage_buffer(&self, what: &str, bytes: &[u8]) -> Result<wgpu::Buffer, RenderError> {
        let limit = self.device.limits().max_storage_buffer_binding_size;
        if bytes.len() as u64 > limit {
            return Err(RenderError::BufferTooLarge {
                what: what.to_string(),
                bytes: bytes.len() as u64,
                limit,
            });
        }
        // Bindings may not be empty, nor smaller than one element.
        let contents = if (bytes.len() as u64) < MIN_BINDING_BYTES {
            let mut v = bytes.to_vec();
            v.resize(MIN_BINDING_BYTES as usize, 0);
            Cow::Owned(v)
        } else {
            Cow::Borrowed(bytes)
        };
        Ok(self
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(what),
                contents: &contents,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            }))
    }

    /// After any buffer changed: a new bind group, and the frame starts over.
    fn buffers_changed(&mut self) {
        self.bind_group = bind_group(
            &self.device,
            &self.kernels.layout,
            &self.params,
            &self.buffers,
        );
        self.samples_done = 0;
    }

    /// The GPU memory the uploaded map takes (zero before one is).
    pub fn env_memory(&self) -> EnvMemory {
        match self.env {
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

    /// Send a scene (and its BVH) to the GPU; with ray queries, build its
    /// acceleration structure from the BVH's triangle order.
    pub fn upload_scene(&mut self, scene: &Scene, bvh: &Bvh) -> Result<(), RenderError> {
        // The kernels' traversal ends because the BVH is a tree
        // (shaders::Kernel::module): a BVH built elsewhere is checked here.
        bvh.validate_tree()?;
        let prepared = PreparedScene::new(scene, bvh);
        // Every check before anything is replaced, so that a refused scene
        // leaves the previous one whole.
        let side = self.device.limits().max_texture_dimension_2d as usize;
        for (what, count, per_row) in [
            ("BVH nodes", prepared.nodes.len(), NODE_ROW_TEXELS / 2),
            // Shading records, one per triangle, take the most texels.
            ("triangles", prepared.shading.len(), SHADING_ROW),
            ("triangles", prepared.triangles.len(), TRIANGLE_ROW),
            ("materials", prepared.materials.len(), MATERIAL_ROW),
        ] {
            let limit = side * per_row as usize;
            if count > limit {
                return Err(RenderError::SceneTooLarge {
                    what,
                    count,
                    limit,
                    per_row,
                });
            }
        }
        let texture_set =
            self.storage_buffer("texture set", bytemuck::cast_slice(&prepared.textures))?;
        let accel = match self.tracer() {
            Tracer::RayQuery => Some(validated(&self.device, || {
                SceneAccel::build(
                    &self.device,
                    &self.queue,
                    &bvh.triangles,
                    prepared.surface_tests != 0,
                )
            })?),
            Tracer::Bvh => None,
        };
        let textures = validated(&self.device, || {
            let texture = |label, rows| texel_texture(&self.device, &self.queue, label, rows);
            Ok([
                texture("BVH nodes", node_texels(&prepared.nodes)),
                texture("triangles", triangle_texels(&prepared.triangles)),
                texture("shading", shading_texels(&prepared.shading)),
                texture("materials", material_texels(&prepared.materials)),
            ])
        })?;
        [
            self.buffers.nodes,
            self.buffers.triangles,
            self.buffers.shading,
            self.buffers.materials,
        ] = textures;
        self.buffers.textures = texture_set;
        if accel.is_some() {
            self.buffers.accel = accel;
        }
        self.ray_epsilon = prepared.ray_epsilon;
        self.surface_tests = prepared.surface_tests;
        self.has_scene = true;
        self.buffers_changed();
        Ok(())
    }

    /// Send an environment map and its sampling tables to the GPU.
    pub fn upload_environment(
        &mut self,
        map: &EnvMap,
        sampler: &EnvSampler,
    ) -> Result<(), RenderError> {
        let packed = PackedEnvironment::new(map, sampler);
        let side = self.device.limits().max_texture_dimension_2d;
        if packed.width > side || packed.height > side {
            return Err(RenderError::MapTooLarge {
                width: packed.width,
                height: packed.height,
                limit: side,
            });
        }
        self.buffers.env = self.storage_buffer(
            "environment map's sampling tables",
            bytemuck::cast_slice(&packed.data),
        )?;
        let texture = validated(&self.device, || {
            let texture = env_texture(&self.device, packed.width, packed.height);
            for y0 in (0..packed.height).step_by(TEXEL_ROWS_PER_WRITE as usize) {
                let y1 = (y0 + TEXEL_ROWS_PER_WRITE).min(packed.height);
                let rows = env_texels_rgba(map, y0..y1);
                self.queue.write_texture(
                    wgpu::TexelCopyTextureInfo {
                        texture: &texture,
                        mip_level: 0,
                        origin: wgpu::Origin3d { x: 0, y: y0, z: 0 },
                        aspect: wgpu::TextureAspect::All,
                    },
                    bytemuck::cast_slice(&rows),
                    wgpu::TexelCopyBufferLayout {
                        offset: 0,
                        bytes_per_row: Some(packed.width * 16),
                        rows_per_image: Some(y1 - y0),
                    },
                    wgpu::Extent3d {
                        width: packed.width,
                        height: y1 - y0,
                        depth_or_array_layers: 1,
                    },
                );
            }
            Ok(texture)
        })?;
        self.buffers.env_texels = texture.create_view(&Default::default());
        // Finish the copies now, so that they count as the upload's time
        // (an 8K map's 512 MiB), not the first frame's.
        self.queue.submit([]);
        self.wait()?;
        self.env = Some(UploadedEnvironment {
            width: packed.width,
            height: packed.height,
            cell: packed.cell,
            integral: packed.integral,
            layout: packed.layout,
        });
        self.buffers_changed();
        Ok(())
    }

    /// Send the median cut lights (those that carry energy) to the GPU.
    pub fn upload_lights(&mut self, set: &LightSet) -> Result<(), RenderError> {
        self.send_lights(&pack_lights(set), &[], false)
    }

    /// Send the lights with their regions as strata of `map`'s sampling
    /// distribution: what median cut and stratified mode need.
    pub fn upload_strata(
        &mut self,
        set: &LightSet,
        map: &EnvMap,
        sampler: &EnvSampler,
    ) -> Result<(), RenderError> {
        let strata = PackedStrata::new(set, map, sampler);
        self.send_lights(&strata.lights, &strata.tables, true)
    }

    fn send_lights(
        &mut self,
        lights: &[GpuLight],
        tables: &[f32],
        has_strata: bool,
    ) -> Result<(), RenderError> {
        self.buffers.lights = self.storage_buffer("light list", bytemuck::cast_slice(lights))?;
        self.buffers.strata = self.storage_buffer("strata", bytemuck::cast_slice(tables))?;
        self.light_count = lights.len() as u32;
        self.has_strata = has_strata;
        self.buffers_changed();
        Ok(())
    }

    /// Start a new frame: clears the accumulator.
    pub fn begin(&mut self, settings: RenderSettings) -> Result<(), RenderError> {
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
        let mut encoder = self.device.create_command_encoder(&Default::default());
        encoder.clear_buffer(&self.buffers.accumulator, 0, None);
        self.queue.submit([encoder.finish()]);
        self.settings = Some(settings);
        self.samples_done = 0;
        self.progress = Progress::default();
        Ok(())
    }

    /// Rays one dispatch aims for (default about a million): smaller keeps
    /// an interactive app responsive on slow adapters.
    pub fn set_dispatch_rays(&mut self, rays: u64) {
        self.dispatch_rays = rays.max(1);
    }

    pub fn samples_done(&self) -> u32 {
        self.samples_done
    }

    /// Number of lights with energy uploaded.
    pub fn light_count(&self) -> u32 {
        self.light_count
    }

    /// Environment mode adds the uploaded lights as delta lights (a sun
    /// split from its map, lighting beside the residual map), one shadow
    /// ray each, interleaved like median cut's.
    pub fn set_lights_in_environment(&mut self, on: bool) {
        self.lights_in_environment = on;
    }

    /// Median cut with `--specular environment`: the lights light the
    /// diffuse lobe only, and each camera sample adds one sample of the
    /// specular lobe (GGX visible normals) looking up the map, with a
    /// shadow ray, so that glossy reflections show the map rather than n
    /// highlights. Lambertian surfaces are unaffected.
    pub fn set_specular_from_map(&mut self, on: bool) {
        self.specular_from_map = on;
    }

    fn uses_lights(&self, mode: Mode) -> bool {
        mode.uses_lights() || (mode == Mode::Environment && self.lights_in_environment)
    }

    fn frame(&self) -> Result<RenderSettings, RenderError> {
        self.settings
            .ok_or(RenderError::NotReady("call begin() first"))
    }

    /// The dispatches that add `samples` samples per pixel to the frame.
    fn plan(&self, settings: &RenderSettings, samples: u32) -> Vec<Dispatch> {
        plan(&self.frame_shape(settings), self.samples_done, samples)
    }

    /// What dispatch planning needs of the frame.
    fn frame_shape(&self, settings: &RenderSettings) -> FrameShape {
        FrameShape {
            mode: settings.mode,
            width: settings.width,
            height: settings.height,
            light_count: self.light_count,
            uses_lights: self.uses_lights(settings.mode),
            mis: settings.mis && settings.mode == Mode::Environment,
            specular_map: self.specular_from_map && settings.mode == Mode::MedianCut,
            light_interleave: settings.light_interleave,
            dispatch_rays: self.dispatch_rays,
        }
    }

    /// The parameters every dispatch of the frame shares.
    fn base_params(&self, settings: &RenderSettings) -> Result<GpuParams, RenderError> {
        if !self.has_scene {
            return Err(RenderError::NotReady("no scene uploaded"));
        }
        let Some(env) = self.env else {
            return Err(RenderError::NotReady("no environment map uploaded"));
        };
        if settings.mode == Mode::Stratified && !self.has_strata {
            return Err(RenderError::NotReady(
                "stratified mode needs the lights uploaded with upload_strata",
            ));
        }
        let (w, h) = (settings.width, settings.height);
        let (right, up, forward) = settings.camera.basis();
        let tan_half = (0.5 * settings.camera.yfov_deg.to_radians()).tan();
        let aspect = w as f32 / h as f32;
        let rot = settings.env_transform.world_from_map();
        Ok(GpuParams {
            eye: settings.camera.eye,
            width: w,
            right: (right * tan_half * aspect).to_array(),
            height: h,
            up: (up * tan_half).to_array(),
            row_offset: 0,
            forward: forward.to_array(),
            first_sample: 0,
            world_from_map_x: rot.x_axis.extend(0.0).to_array(),
            world_from_map_y: rot.y_axis.extend(0.0).to_array(),
            world_from_map_z: rot.z_axis.extend(0.0).to_array(),
            env_width: env.width,
            env_height: env.height,
            light_count: if self.uses_lights(settings.mode) {
                self.light_count
            } else {
                0
            },
            rows: 0,
            env_scale: settings.env_transform.scale,
            env_integral: env.integral,
            ray_epsilon: self.ray_epsilon,
            samples: 0,
            seed: settings.seed,
            light_offset: 0,
            light_end: 0,
            light_interleave: settings.light_interleave.max(1),
            env_layout: env.layout,
            mis: settings.mis as u32,
            env_cell: env.cell,
            surface_tests: self.surface_tests,
            specular_map: (self.specular_from_map && settings.mode == Mode::MedianCut) as u32,
            row_stride: 1,
            // A pixel's angle, whatever the samples per pixel, so that
            // every render of a frame converges to the same image.
            texture_cone: 2.0 * tan_half / h as f32,
            _pad1: 0,
            _pad2: 0,
        })
    }

    /// Encode and submit dispatches (at most DISPATCHES_PER_SUBMIT), without waiting.
    fn submit(&self, settings: &RenderSettings, base: &GpuParams, dispatches: &[Dispatch]) {
        let pipeline = self.kernels.pipeline(settings.mode);
        let mut encoder = self.device.create_command_encoder(&Default::default());
        for (slot, d) in dispatches.iter().enumerate() {
            let params = GpuParams {
                row_offset: d.row,
                rows: d.rows,
                first_sample: d.first_sample,
                samples: d.samples,
                light_offset: d.light_offset,
                light_end: d.light_end,
                row_stride: crate::plan::row_stride(d.rows),
                ..*base
            };
            self.queue.write_buffer(
                &self.params,
                slot as u64 * PARAMS_STRIDE,
                bytemuck::bytes_of(&params),
            );
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some(settings.mode.name()),
                timestamp_writes: None,
            });
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, &self.bind_group, &[(slot as u64 * PARAMS_STRIDE) as u32]);
            pass.dispatch_workgroups(settings.width.div_ceil(WORKGROUP_X), d.rows, 1);
        }
        self.queue.submit([encoder.finish()]);
    }

    /// Add `samples` samples per pixel to the frame, blocking until the GPU
    /// is done; `progress(done, total)` is called after each submit.
    pub fn render(
        &mut self,
        samples: u32,
        progress: &mut dyn FnMut(usize, usize),
    ) -> Result<(), RenderError> {
        let settings = self.frame()?;
        let base = self.base_params(&settings)?;
        // Finish a progressive sample in flight first, so that counts stay exact.
        while !self.progress.pending.is_empty() {
            self.step(u64::MAX)?;
        }
        let plan = self.plan(&settings, samples);
        validated(&self.device, || {
            let total = plan.len();
            for (batch_index, batch) in plan.chunks(DISPATCHES_PER_SUBMIT).enumerate() {
                self.submit(&settings, &base, batch);
                self.wait()?;
                progress(
                    (batch_index * DISPATCHES_PER_SUBMIT + batch.len()).min(total),
                    total,
                );
            }
            Ok(())
        })?;
        self.samples_done += samples;
        Ok(())
    }

    /// Progressive rendering for interactive use: submit about `ray_budget`
    /// rays of work (always whole bands of rows, at least one) and return
    /// without waiting. Samples are added one at a time, band by band;
    /// [`display`](Self::display) shows each pixel averaged over its own
    /// samples. Returns the rays submitted at most (camera rays and every
    /// shadow ray the plan counts: Dispatch::rays).
    pub fn step(&mut self, ray_budget: u64) -> Result<u64, RenderError> {
        let settings = self.frame()?;
        let base = self.base_params(&settings)?;
        if self.progress.pending.is_empty() {
            self.progress = Progress {
                pending: self.plan(&settings, 1),
                ..Progress::default()
            };
        }
        let p = &mut self.progress;
        let mut budget = ray_budget;
        let mut submitted = 0u64;
        let mut batch = Vec::new();
        while p.next < p.pending.len() {
            // One band: every chunk of lights for the same rows.
            let first = p.pending[p.next];
            let band_end = p.pending[p.next..]
                .iter()
                .position(|d| d.row != first.row)
                .map_or(p.pending.len(), |k| p.next + k);
            let band = &p.pending[p.next..band_end];
            let rays: u64 = band.iter().map(|d| d.rays(settings.width)).sum();
            if !batch.is_empty() && rays > budget {
                break;
            }
            budget = budget.saturating_sub(rays);
            submitted += rays;
            batch.extend_from_slice(band);
            p.rows_ahead = first.row + first.rows;
            p.next = band_end;
        }
        let finished = p.next == p.pending.len();
        if finished {
            self.progress = Progress::default();
            self.samples_done += 1;
        }
        validated(&self.device, || {
            for chunk in batch.chunks(DISPATCHES_PER_SUBMIT) {
                self.submit(&settings, &base, chunk);
            }
            Ok(submitted)
        })
    }

    fn frame_view(&self) -> FrameView<'_> {
        FrameView {
            accumulator: &self.buffers.accumulator,
            samples: self.samples_done,
            rows_ahead: self.progress.rows_ahead,
        }
    }

    /// Write the frame, exposed by `exposure` stops and sRGB-encoded, into
    /// `target`: an `Rgba8Unorm` texture of the frame's size with
    /// `STORAGE_BINDING` usage (egui draws such a texture as it is).
    pub fn display(&self, target: &wgpu::TextureView, exposure: f32) -> Result<(), RenderError> {
        self.run_display(DisplayKind::Tonemap, None, target, 2f32.powf(exposure))
    }

    /// Write a heat map of this frame's difference from `other`'s (same
    /// size, same device) into `target`: relative luminance error against
    /// `other`, black (none) through red and yellow to white (100 %).
    pub fn display_difference(
        &self,
        other: &Renderer,
        target: &wgpu::TextureView,
    ) -> Result<(), RenderError> {
        self.run_display(DisplayKind::Difference, Some(other), target, 1.0)
    }

    fn run_display(
        &self,
        kind: DisplayKind,
        other: Option<&Renderer>,
        target: &wgpu::TextureView,
        scale: f32,
    ) -> Result<(), RenderError> {
        let settings = self.frame()?;
        if let Some(o) = other {
            let theirs = o.frame()?;
            if (settings.width, settings.height) != (theirs.width, theirs.height) {
                return Err(RenderError::NotReady("the two frames differ in size"));
            }
        }
        validated(&self.device, || {
            self.display.run(
                &self.device,
                &self.queue,
                kind,
                (settings.width, settings.height),
                self.frame_view(),
                other.map(Renderer::frame_view),
                target,
                scale,
            );
            Ok(())
        })
    }

    /// Rays traced so far in this frame (camera rays plus counted shadow
    /// rays), without waiting: each call returns the count read back by an
    /// earlier call (None until one has arrived) and asks for a fresh one.
    pub fn poll_ray_count(&mut self) -> Option<u64> {
        let settings = self.settings?;
        let shadow = self
            .counter
            .poll(&self.device, &self.queue, &self.buffers.accumulator)?;
        let primary = settings.width as u64
            * (settings.height as u64 * self.samples_done as u64 + self.progress.rows_ahead as u64);
        Some(shadow + primary)
    }

    /// Block until submitted work is done (progressive rendering does not wait).
    pub fn finish(&self) -> Result<(), RenderError> {
        self.wait()
    }

    /// Read the frame back: the accumulator divided by the samples taken.
    pub fn read(&self) -> Result<RenderOutput, RenderError> {
        let settings = self.frame()?;
        let accumulator = &self.buffers.accumulator;
        let bytes = read_buffer(&self.device, &self.queue, accumulator, accumulator.size())
            .map_err(RenderError::Gpu)?;
        let (header, body) = bytes.split_at(ACCUMULATOR_HEADER_BYTES as usize);
        let sums: &[[f32; 4]] = bytemuck::cast_slice(body);
        let inv = if self.samples_done > 0 {
            1.0 / self.samples_done as f32
        } else {
            0.0
        };
        let pixels = sums.iter().map(|p| p.map(|c| c * inv)).collect();
        let primary_rays =
            settings.width as u64 * settings.height as u64 * self.samples_done as u64;
        let retraces = light_chunks(&self.frame_shape(&settings)) as u64;
        Ok(RenderOutput {
            image: Image::from_pixels(settings.width, settings.height, pixels),
            samples: self.samples_done,
            primary_rays,
            primary_rays_traced: primary_rays * retraces,
            shadow_rays: shadow_rays_of(header),
        })
    }
}

/// A read-only storage texture of RGBA32Uint texels, filled: `rows` is
/// (texels, width, height), as layout::node_texels, triangle_texels,
/// shading_texels and material_texels make them.
pub(crate) fn texel_texture(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    label: &str,
    (texels, width, height): (Vec<[u32; 4]>, u32, u32),
) -> wgpu::TextureView {
    let size = wgpu::Extent3d {
        width,
        height,
        depth_or_array_layers: 1,
    };
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size,
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba32Uint,
        usage: wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    queue.write_texture(
        texture.as_image_copy(),
        bytemuck::cast_slice(&texels),
        wgpu::TexelCopyBufferLayout {
            offset: 0,
            bytes_per_row: Some(width * 16),
            rows_per_image: Some(height),
        },
        size,
    );
    texture.create_view(&Default::default())
}

/// A texture for a map's texels: RGBA f32, a read-only storage texture (see triangle_at in common.wgsl for why not a sampled one).
fn env_texture(device: &wgpu::Device, width: u32, height: u32) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some("environment map texels"),
        size: wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba32Float,
        usage: wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    })
}

/// Run `f` inside a validation error scope: any wgpu validation error it
/// causes becomes [`RenderError::Gpu`] (the one place scopes are pushed
/// and popped).
fn validated<T>(
    device: &wgpu::Device,
    f: impl FnOnce() -> Result<T, RenderError>,
) -> Result<T, RenderError> {
    let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let result = f();
    match pollster::block_on(scope.pop()) {
        Some(e) => Err(RenderError::Gpu(e.to_string())),
        None => result,
    }
}

fn bind_group(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    params: &wgpu::Buffer,
    b: &SceneBuffers,
) -> wgpu::BindGroup {
    let storage = [&b.textures, &b.env, &b.lights, &b.accumulator, &b.strata];
    let mut entries = vec![wgpu::BindGroupEntry {
        binding: 0,
        resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
            buffer: params,
            offset: 0,
            size: wgpu::BufferSize::new(size_of::<GpuParams>() as u64),
        }),
    }];
    entries.extend(
        storage
            .iter()
            .enumerate()
            .map(|(i, buffer)| wgpu::BindGroupEntry {
                binding: i as u32 + 5,
                resource: buffer.as_entire_binding(),
            }),
    );
    entries.push(wgpu::BindGroupEntry {
        binding: crate::kernels::NODES_BINDING,
        resource: wgpu::BindingResource::TextureView(&b.nodes),
    });
    for (binding, view) in [
        (crate::kernels::TRIANGLES_BINDING, &b.triangles),
        (crate::kernels::SHADING_BINDING, &b.shading),
        (crate::kernels::MATERIALS_BINDING, &b.materials),
    ] {
        entries.push(wgpu::BindGroupEntry {
            binding,
            resource: wgpu::BindingResource::TextureView(view),
        });
    }
    entries.push(wgpu::BindGroupEntry {
        binding: crate::kernels::ENV_TEXELS_BINDING,
        resource: wgpu::BindingResource::TextureView(&b.env_texels),
    });
    if let Some(accel) = &b.accel {
        entries.push(wgpu::BindGroupEntry {
            binding: crate::kernels::ACCEL_BINDING,
            resource: accel.tlas.as_binding(),
        });
    }
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("render"),
        layout,
        entries: &entries,
    })
}
