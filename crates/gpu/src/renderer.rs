//! The compute renderer: scene, map and lights uploaded once; each frame
//! adds samples to an accumulator in dispatches small enough to stay under
//! GPU watchdogs and to report progress; the image is the accumulator
//! divided by the samples taken, so it is exact at any point.

use glam::Vec3;
use mediancut_core::bvh::Bvh;
use mediancut_core::distribution::EnvSampler;
use mediancut_core::envmap::{EnvMap, EnvTransform};
use mediancut_core::image::Image;
use mediancut_core::lights::LightSet;
use mediancut_core::scene::{Camera, Scene};
use wgpu::util::DeviceExt;

use crate::layout::*;
use crate::shaders::{
    DIFFERENCE_KERNEL, DISPLAY_KERNEL, ENVIRONMENT_KERNEL, Kernel, MEDIAN_CUT_KERNEL,
};

/// Which lighting a frame uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// The median cut lights, one shadow ray per light.
    MedianCut,
    /// The full map, importance-sampled (the ground truth).
    Environment,
}

impl Mode {
    pub fn name(self) -> &'static str {
        match self {
            Mode::MedianCut => "median-cut",
            Mode::Environment => "environment",
        }
    }
}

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
    #[error("nothing to render: {0}")]
    NotReady(&'static str),
    #[error("the image size {width}x{height} is not usable (each side from 1 to 16384)")]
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
}

/// The scene in GPU layout: what [`Renderer::upload_scene`] sends.
pub struct PreparedScene {
    pub nodes: Vec<GpuNode>,
    pub triangles: Vec<GpuTriangle>,
    pub shading: Vec<GpuShading>,
    pub materials: Vec<GpuMaterial>,
    /// Four words per texture (offset, width, height, wraps), then texels.
    pub textures: Vec<u32>,
    /// Shadow-ray offset along the geometric normal.
    pub ray_epsilon: f32,
}

impl PreparedScene {
    pub fn new(scene: &Scene, bvh: &Bvh) -> Self {
        let nodes = bvh.nodes.iter().map(GpuNode::from).collect();
        let mut triangles = Vec::with_capacity(bvh.order.len());
        let mut shading = Vec::with_capacity(bvh.order.len());
        for (i, &original) in bvh.order.iter().enumerate() {
            let t = &scene.triangles[original as usize];
            let p = bvh.triangles[i];
            triangles.push(GpuTriangle::new(&p, t.material));
            let n = t.normals.unwrap_or([Vec3::ZERO; 3]);
            shading.push(GpuShading {
                n0: n[0].to_array(),
                flat_shaded: t.normals.is_none() as u32,
                n1: n[1].to_array(),
                _pad0: 0,
                n2: n[2].to_array(),
                _pad1: 0,
                uv0: t.uvs[0].to_array(),
                uv1: t.uvs[1].to_array(),
                uv2: t.uvs[2].to_array(),
                _pad2: [0.0; 2],
            });
        }
        let materials = scene
            .materials
            .iter()
            .map(|m| GpuMaterial {
                base_color: m.base_color,
                texture: m.texture.map_or(u32::MAX, |t| t as u32),
                _pad: [0; 3],
            })
            .collect();
        let mut textures = vec![0u32; 4 * scene.textures.len()];
        for (i, t) in scene.textures.iter().enumerate() {
            textures[4 * i] = 0; // patched below, once the header's size is known
            textures[4 * i + 1] = t.width;
            textures[4 * i + 2] = t.height;
            textures[4 * i + 3] = t.wrap_s as u32 | (t.wrap_t as u32) << 16;
        }
        for (i, t) in scene.textures.iter().enumerate() {
            textures[4 * i] = textures.len() as u32;
            textures.extend_from_slice(&t.texels);
        }
        let diagonal = mediancut_core::bvh::diagonal(bvh) as f32;
        PreparedScene {
            nodes,
            triangles,
            shading,
            materials,
            textures,
            ray_epsilon: 1e-5 * diagonal,
        }
    }
}

/// The map and its sampling tables as one f32 array (see shading.wgsl).
pub fn prepare_environment(map: &EnvMap, sampler: &EnvSampler) -> (Vec<f32>, f32) {
    let dist = sampler.distribution();
    let (w, h) = (map.width() as usize, map.height() as usize);
    let mut data = Vec::with_capacity(4 * w * h + 2 * h + 1 + h * (w + 1) + h * w);
    for t in map.texels() {
        data.extend_from_slice(&[t[0], t[1], t[2], 0.0]);
    }
    data.extend_from_slice(dist.marginal().cdf());
    data.extend_from_slice(dist.marginal().func());
    for c in dist.conditionals() {
        data.extend_from_slice(c.cdf());
    }
    for c in dist.conditionals() {
        data.extend_from_slice(c.func());
    }
    (data, dist.integral())
}

/// A finished (or partial) frame read back from the GPU.
pub struct RenderOutput {
    /// Linear radiance per pixel; alpha is the fraction of camera samples that hit geometry.
    pub image: Image,
    pub samples: u32,
    /// Camera rays, one per pixel per sample.
    pub primary_rays: u64,
    /// Camera rays actually traced: median cut retraces each camera ray
    /// once per chunk of lights (see median_cut.wgsl).
    pub primary_rays_traced: u64,
    pub shadow_rays: u64,
}

/// Rays per dispatch we aim for: about a quarter of a second on lavapipe,
/// a millisecond on a desktop GPU.
const RAYS_PER_DISPATCH: u64 = 1 << 20;
/// Most lights one median cut dispatch sums (see median_cut.wgsl).
const LIGHTS_PER_DISPATCH: u32 = 128;
/// Most samples per pixel one environment dispatch takes, which bounds the
/// work of one invocation the same way.
const SAMPLES_PER_DISPATCH: u32 = 64;
/// Dispatches per submit (each has its own 256-byte parameter block).
const DISPATCHES_PER_SUBMIT: usize = 16;
const PARAMS_STRIDE: u64 = 256;
/// Width of a workgroup row (x >= 8 keeps lavapipe happy; see the kernels).
const WORKGROUP_X: u32 = 64;
/// Placeholder and tiny buffers are padded to this, more than any element.
const MIN_BINDING_BYTES: u64 = 256;

/// One dispatch of a frame: rows `row .. row + rows`, samples
/// `first_sample .. first_sample + samples`, lights `light_offset .. light_end`.
#[derive(Debug, Clone, Copy)]
struct Dispatch {
    row: u32,
    rows: u32,
    first_sample: u32,
    samples: u32,
    light_offset: u32,
    light_end: u32,
}

pub struct Renderer {
    device: wgpu::Device,
    queue: wgpu::Queue,
    layout: wgpu::BindGroupLayout,
    median_cut: wgpu::ComputePipeline,
    environment: wgpu::ComputePipeline,
    params: wgpu::Buffer,
    nodes: wgpu::Buffer,
    triangles: wgpu::Buffer,
    shading: wgpu::Buffer,
    materials: wgpu::Buffer,
    textures: wgpu::Buffer,
    env: wgpu::Buffer,
    lights: wgpu::Buffer,
    accumulator: wgpu::Buffer,
    bind_group: Option<wgpu::BindGroup>,
    has_scene: bool,
    ray_epsilon: f32,
    env_size: Option<(u32, u32)>,
    env_integral: f32,
    light_count: u32,
    settings: Option<RenderSettings>,
    samples_done: u32,
    dispatch_rays: u64,
    /// Progressive rendering: the dispatches of the sample in progress, how
    /// many are submitted, and the rows that already have it.
    pending: Vec<Dispatch>,
    pending_next: usize,
    rows_ahead: u32,
    display_pipeline: wgpu::ComputePipeline,
    difference_pipeline: wgpu::ComputePipeline,
    display_params: wgpu::Buffer,
    /// Non-blocking read-back of the shadow-ray counter (for live statistics).
    counter: wgpu::Buffer,
    counter_state: std::sync::Arc<std::sync::atomic::AtomicU8>,
}

/// States of the counter read-back.
const COUNTER_IDLE: u8 = 0;
const COUNTER_MAPPING: u8 = 1;
const COUNTER_READY: u8 = 2;

impl Renderer {
    /// Compile both kernels and run each once on empty work, so that the
    /// driver's pipeline compilation is not counted in render times.
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue) -> Result<Self, RenderError> {
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let storage = |binding: u32, read_only: bool| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Storage { read_only },
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("render bindings"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::COMPUTE,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: true,
                        min_binding_size: wgpu::BufferSize::new(size_of::<GpuParams>() as u64),
                    },
                    count: None,
                },
                storage(1, true),
                storage(2, true),
                storage(3, true),
                storage(4, true),
                storage(5, true),
                storage(6, true),
                storage(7, true),
                storage(8, false),
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("render"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = |kernel: &Kernel| {
            let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(kernel.entry_point),
                source: wgpu::ShaderSource::Wgsl(kernel.source().into()),
            });
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(kernel.entry_point),
                layout: Some(&pipeline_layout),
                module: &module,
                entry_point: Some(kernel.entry_point),
                compilation_options: Default::default(),
                cache: None,
            })
        };
        let median_cut = pipeline(&MEDIAN_CUT_KERNEL);
        let environment = pipeline(&ENVIRONMENT_KERNEL);
        let display_module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("display"),
            source: wgpu::ShaderSource::Wgsl(DISPLAY_KERNEL.source().into()),
        });
        let display_pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("display"),
            layout: None,
            module: &display_module,
            entry_point: Some(DISPLAY_KERNEL.entry_point),
            compilation_options: Default::default(),
            cache: None,
        });
        let difference_pipeline =
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some("difference"),
                layout: None,
                module: &display_module,
                entry_point: Some(DIFFERENCE_KERNEL.entry_point),
                compilation_options: Default::default(),
                cache: None,
            });
        let display_params = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("display params"),
            size: size_of::<GpuDisplayParams>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let placeholder = |label: &str| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: MIN_BINDING_BYTES,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        };
        let params = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("params"),
            size: PARAMS_STRIDE * DISPATCHES_PER_SUBMIT as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut renderer = Renderer {
            device: device.clone(),
            queue: queue.clone(),
            layout,
            median_cut,
            environment,
            params,
            nodes: placeholder("nodes"),
            triangles: placeholder("triangles"),
            shading: placeholder("shading"),
            materials: placeholder("materials"),
            textures: placeholder("textures"),
            env: placeholder("environment"),
            lights: placeholder("lights"),
            accumulator: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("accumulator"),
                size: MIN_BINDING_BYTES,
                usage: wgpu::BufferUsages::STORAGE
                    | wgpu::BufferUsages::COPY_SRC
                    | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
            bind_group: None,
            has_scene: false,
            ray_epsilon: 0.0,
            env_size: None,
            env_integral: 0.0,
            light_count: 0,
            settings: None,
            samples_done: 0,
            dispatch_rays: RAYS_PER_DISPATCH,
            pending: Vec::new(),
            pending_next: 0,
            rows_ahead: 0,
            display_pipeline,
            difference_pipeline,
            display_params,
            counter: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("ray counter read back"),
                size: ACCUMULATOR_HEADER_BYTES,
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
            counter_state: Default::default(),
        };
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(RenderError::Gpu(e.to_string()));
        }
        renderer.warm_up()?;
        Ok(renderer)
    }

    /// One dispatch of each kernel with no pixels to do.
    fn warm_up(&mut self) -> Result<(), RenderError> {
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        self.rebuild_bind_group();
        let blank = GpuParams::zeroed();
        self.queue
            .write_buffer(&self.params, 0, bytemuck::bytes_of(&blank));
        let mut encoder = self.device.create_command_encoder(&Default::default());
        for pipeline in [&self.median_cut, &self.environment] {
            let mut pass = encoder.begin_compute_pass(&Default::default());
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, self.bind_group.as_ref(), &[0]);
            pass.dispatch_workgroups(1, 1, 1);
        }
        self.queue.submit([encoder.finish()]);
        self.wait()?;
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(RenderError::Gpu(e.to_string()));
        }
        Ok(())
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
        let padded;
        let contents = if (bytes.len() as u64) < MIN_BINDING_BYTES {
            let mut v = bytes.to_vec();
            v.resize(MIN_BINDING_BYTES as usize, 0);
            padded = v;
            &padded[..]
        } else {
            bytes
        };
        Ok(self
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(what),
                contents,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            }))
    }

    fn rebuild_bind_group(&mut self) {
        fn entry(binding: u32, buffer: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
            wgpu::BindGroupEntry {
                binding,
                resource: buffer.as_entire_binding(),
            }
        }
        self.bind_group = Some(self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("render"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                        buffer: &self.params,
                        offset: 0,
                        size: wgpu::BufferSize::new(size_of::<GpuParams>() as u64),
                    }),
                },
                entry(1, &self.nodes),
                entry(2, &self.triangles),
                entry(3, &self.shading),
                entry(4, &self.materials),
                entry(5, &self.textures),
                entry(6, &self.env),
                entry(7, &self.lights),
                entry(8, &self.accumulator),
            ],
        }));
    }

    /// Send a scene (and its BVH) to the GPU.
    pub fn upload_scene(&mut self, scene: &Scene, bvh: &Bvh) -> Result<(), RenderError> {
        let prepared = PreparedScene::new(scene, bvh);
        self.nodes = self.storage_buffer("BVH", bytemuck::cast_slice(&prepared.nodes))?;
        self.triangles =
            self.storage_buffer("triangle list", bytemuck::cast_slice(&prepared.triangles))?;
        self.shading =
            self.storage_buffer("shading data", bytemuck::cast_slice(&prepared.shading))?;
        self.materials =
            self.storage_buffer("material list", bytemuck::cast_slice(&prepared.materials))?;
        self.textures =
            self.storage_buffer("texture set", bytemuck::cast_slice(&prepared.textures))?;
        self.ray_epsilon = prepared.ray_epsilon;
        self.has_scene = true;
        self.rebuild_bind_group();
        self.samples_done = 0;
        Ok(())
    }

    /// Send an environment map and its sampling tables to the GPU.
    pub fn upload_environment(
        &mut self,
        map: &EnvMap,
        sampler: &EnvSampler,
    ) -> Result<(), RenderError> {
        let (data, integral) = prepare_environment(map, sampler);
        self.env = self.storage_buffer("environment map", bytemuck::cast_slice(&data))?;
        self.env_size = Some((map.width(), map.height()));
        self.env_integral = integral;
        self.rebuild_bind_group();
        self.samples_done = 0;
        Ok(())
    }

    /// Send the median cut lights (those that carry energy) to the GPU.
    pub fn upload_lights(&mut self, set: &LightSet) -> Result<(), RenderError> {
        let lights: Vec<GpuLight> = set
            .lights
            .iter()
            .filter(|l| l.irradiance.iter().any(|&c| c > 0.0))
            .map(|l| GpuLight {
                direction: l.direction.map(|c| c as f32),
                _pad0: 0,
                irradiance: l.irradiance.map(|c| c as f32),
                _pad1: 0,
            })
            .collect();
        self.lights = self.storage_buffer("light list", bytemuck::cast_slice(&lights))?;
        self.light_count = lights.len() as u32;
        self.rebuild_bind_group();
        self.samples_done = 0;
        Ok(())
    }

    /// Start a new frame: clears the accumulator.
    pub fn begin(&mut self, settings: RenderSettings) -> Result<(), RenderError> {
        let (w, h) = (settings.width, settings.height);
        if !(1..=16384).contains(&w) || !(1..=16384).contains(&h) {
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
        if self.accumulator.size() != bytes {
            self.accumulator = self.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("accumulator"),
                size: bytes,
                usage: wgpu::BufferUsages::STORAGE
                    | wgpu::BufferUsages::COPY_SRC
                    | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            self.rebuild_bind_group();
        }
        let mut encoder = self.device.create_command_encoder(&Default::default());
        encoder.clear_buffer(&self.accumulator, 0, None);
        self.queue.submit([encoder.finish()]);
        self.settings = Some(settings);
        self.samples_done = 0;
        self.pending.clear();
        self.pending_next = 0;
        self.rows_ahead = 0;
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

    pub fn settings(&self) -> Option<&RenderSettings> {
        self.settings.as_ref()
    }

    /// Number of lights with energy uploaded.
    pub fn light_count(&self) -> u32 {
        self.light_count
    }

    /// The dispatches that add `samples` samples per pixel.
    fn plan(&self, settings: &RenderSettings, samples: u32) -> Vec<Dispatch> {
        let (w, h) = (settings.width, settings.height);
        // Light chunks: median cut sums at most LIGHTS_PER_DISPATCH lights per dispatch.
        let chunks: Vec<(u32, u32)> = match settings.mode {
            Mode::MedianCut if self.light_count > 0 => (0..self.light_count)
                .step_by(LIGHTS_PER_DISPATCH as usize)
                .map(|k| (k, (k + LIGHTS_PER_DISPATCH).min(self.light_count)))
                .collect(),
            _ => vec![(0, 0)],
        };
        let rays_per_sample = 1 + match settings.mode {
            Mode::MedianCut => LIGHTS_PER_DISPATCH.min(self.light_count).max(1) as u64,
            Mode::Environment => 1,
        };
        let pixel_samples = (self.dispatch_rays / rays_per_sample).max(1);
        let rows = ((pixel_samples / w as u64) as u32).clamp(1, h);
        let max_per_dispatch = match settings.mode {
            Mode::MedianCut => (SAMPLES_PER_DISPATCH as u64 / rays_per_sample).max(1) as u32,
            Mode::Environment => SAMPLES_PER_DISPATCH,
        };
        let per_dispatch = if rows >= h {
            ((pixel_samples / (w as u64 * h as u64)) as u32)
                .clamp(1, max_per_dispatch.min(samples.max(1)))
        } else {
            1
        };
        let mut plan = Vec::new();
        let mut s = 0;
        while s < samples {
            let n = per_dispatch.min(samples - s);
            let mut row = 0;
            while row < h {
                for &(light_offset, light_end) in &chunks {
                    plan.push(Dispatch {
                        row,
                        rows: rows.min(h - row),
                        first_sample: self.samples_done + s,
                        samples: n,
                        light_offset,
                        light_end,
                    });
                }
                row += rows;
            }
            s += n;
        }
        plan
    }

    /// The parameters every dispatch of the frame shares.
    fn base_params(&self, settings: &RenderSettings) -> Result<GpuParams, RenderError> {
        if !self.has_scene {
            return Err(RenderError::NotReady("no scene uploaded"));
        }
        let Some((env_width, env_height)) = self.env_size else {
            return Err(RenderError::NotReady("no environment map uploaded"));
        };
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
            env_width,
            env_height,
            light_count: match settings.mode {
                Mode::MedianCut => self.light_count,
                Mode::Environment => 0,
            },
            rows: 0,
            env_scale: settings.env_transform.scale,
            env_integral: self.env_integral,
            ray_epsilon: self.ray_epsilon,
            samples: 0,
            seed: settings.seed,
            light_offset: 0,
            light_end: 0,
            _pad0: 0,
        })
    }

    /// Encode and submit dispatches (at most DISPATCHES_PER_SUBMIT), without waiting.
    fn submit(&self, settings: &RenderSettings, base: &GpuParams, dispatches: &[Dispatch]) {
        let pipeline = match settings.mode {
            Mode::MedianCut => &self.median_cut,
            Mode::Environment => &self.environment,
        };
        let bind_group = self
            .bind_group
            .as_ref()
            .expect("bind group built with the buffers");
        let mut encoder = self.device.create_command_encoder(&Default::default());
        for (slot, d) in dispatches.iter().enumerate() {
            let params = GpuParams {
                row_offset: d.row,
                rows: d.rows,
                first_sample: d.first_sample,
                samples: d.samples,
                light_offset: d.light_offset,
                light_end: d.light_end,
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
            pass.set_bind_group(0, bind_group, &[(slot as u64 * PARAMS_STRIDE) as u32]);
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
        let settings = self
            .settings
            .ok_or(RenderError::NotReady("call begin() first"))?;
        let base = self.base_params(&settings)?;
        // Finish a progressive sample in flight first, so that counts stay exact.
        while !self.pending.is_empty() {
            self.step(u64::MAX)?;
        }
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let plan = self.plan(&settings, samples);
        let total = plan.len();
        for (batch_index, batch) in plan.chunks(DISPATCHES_PER_SUBMIT).enumerate() {
            self.submit(&settings, &base, batch);
            self.wait()?;
            progress(
                (batch_index * DISPATCHES_PER_SUBMIT + batch.len()).min(total),
                total,
            );
        }
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(RenderError::Gpu(e.to_string()));
        }
        self.samples_done += samples;
        Ok(())
    }

    /// Progressive rendering for interactive use: submit about `ray_budget`
    /// rays of work (always whole bands of rows, at least one) and return
    /// without waiting. Samples are added one at a time, band by band;
    /// [`display`](Self::display) shows each pixel averaged over its own
    /// samples. Returns the rays submitted (camera rays, plus at most one
    /// shadow ray per light or per map sample).
    pub fn step(&mut self, ray_budget: u64) -> Result<u64, RenderError> {
        let settings = self
            .settings
            .ok_or(RenderError::NotReady("call begin() first"))?;
        let base = self.base_params(&settings)?;
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        if self.pending.is_empty() {
            self.pending = self.plan(&settings, 1);
            self.pending_next = 0;
            self.rows_ahead = 0;
        }
        let rays_per_pixel = |d: &Dispatch| 1 + (d.light_end - d.light_offset).max(1) as u64;
        let mut budget = ray_budget;
        let mut submitted = 0u64;
        let mut batch = Vec::new();
        while self.pending_next < self.pending.len() {
            // One band: every chunk of lights for the same rows.
            let first = self.pending[self.pending_next];
            let band_end = self.pending[self.pending_next..]
                .iter()
                .position(|d| d.row != first.row)
                .map_or(self.pending.len(), |k| self.pending_next + k);
            let band = &self.pending[self.pending_next..band_end];
            let rays: u64 = band
                .iter()
                .map(|d| {
                    d.rows as u64 * settings.width as u64 * d.samples as u64 * rays_per_pixel(d)
                })
                .sum();
            if !batch.is_empty() && rays > budget {
                break;
            }
            budget = budget.saturating_sub(rays);
            submitted += rays;
            batch.extend_from_slice(band);
            self.rows_ahead = first.row + first.rows;
            self.pending_next = band_end;
        }
        for chunk in batch.chunks(DISPATCHES_PER_SUBMIT) {
            self.submit(&settings, &base, chunk);
        }
        if self.pending_next == self.pending.len() {
            self.pending.clear();
            self.pending_next = 0;
            self.rows_ahead = 0;
            self.samples_done += 1;
        }
        match pollster::block_on(scope.pop()) {
            Some(e) => Err(RenderError::Gpu(e.to_string())),
            None => Ok(submitted),
        }
    }

    /// Rows that already have one sample more than [`samples_done`](Self::samples_done).
    pub fn rows_ahead(&self) -> u32 {
        self.rows_ahead
    }

    /// Write the frame, exposed by `exposure` stops and sRGB-encoded, into
    /// `target`: an `Rgba8Unorm` texture of the frame's size with
    /// `STORAGE_BINDING` usage (egui draws such a texture as it is).
    pub fn display(&self, target: &wgpu::TextureView, exposure: f32) -> Result<(), RenderError> {
        self.run_display(&self.display_pipeline, target, 2f32.powf(exposure), None)
    }

    /// Write a heat map of this frame's difference from `other`'s (same
    /// size, same device) into `target`: relative luminance error against
    /// `other`, black (none) through red and yellow to white (100 %).
    pub fn display_difference(
        &self,
        other: &Renderer,
        target: &wgpu::TextureView,
    ) -> Result<(), RenderError> {
        self.run_display(&self.difference_pipeline, target, 1.0, Some(other))
    }

    /// One dispatch of a display kernel over this frame (and `other`'s).
    fn run_display(
        &self,
        pipeline: &wgpu::ComputePipeline,
        target: &wgpu::TextureView,
        scale: f32,
        other: Option<&Renderer>,
    ) -> Result<(), RenderError> {
        let settings = self
            .settings
            .ok_or(RenderError::NotReady("call begin() first"))?;
        if let Some(o) = other {
            let theirs = o
                .settings
                .ok_or(RenderError::NotReady("call begin() first"))?;
            if (settings.width, settings.height) != (theirs.width, theirs.height) {
                return Err(RenderError::NotReady("the two frames differ in size"));
            }
        }
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let params = GpuDisplayParams {
            width: settings.width,
            height: settings.height,
            samples: self.samples_done,
            rows_ahead: self.rows_ahead,
            scale,
            samples_b: other.map_or(0, |o| o.samples_done),
            rows_ahead_b: other.map_or(0, |o| o.rows_ahead),
            _pad0: 0,
        };
        self.queue
            .write_buffer(&self.display_params, 0, bytemuck::bytes_of(&params));
        let mut entries = vec![
            wgpu::BindGroupEntry {
                binding: 0,
                resource: self.display_params.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: self.accumulator.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 2,
                resource: wgpu::BindingResource::TextureView(target),
            },
        ];
        if let Some(o) = other {
            entries.push(wgpu::BindGroupEntry {
                binding: 3,
                resource: o.accumulator.as_entire_binding(),
            });
        }
        let bind_group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("display"),
            layout: &pipeline.get_bind_group_layout(0),
            entries: &entries,
        });
        let mut encoder = self.device.create_command_encoder(&Default::default());
        {
            let mut pass = encoder.begin_compute_pass(&Default::default());
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, &bind_group, &[]);
            pass.dispatch_workgroups(settings.width.div_ceil(64), settings.height, 1);
        }
        self.queue.submit([encoder.finish()]);
        match pollster::block_on(scope.pop()) {
            Some(e) => Err(RenderError::Gpu(e.to_string())),
            None => Ok(()),
        }
    }

    /// Rays traced so far in this frame (camera rays plus counted shadow
    /// rays), without waiting: each call returns the count read back by an
    /// earlier call (None until one has arrived) and asks for a fresh one.
    pub fn poll_ray_count(&mut self) -> Option<u64> {
        use std::sync::atomic::Ordering;
        let settings = self.settings?;
        let mut result = None;
        if self.counter_state.load(Ordering::Acquire) == COUNTER_READY {
            if let Ok(view) = self.counter.get_mapped_range(..) {
                let words: &[u32] = bytemuck::cast_slice(&view);
                result = Some(words[0] as u64 | (words[1] as u64) << 32);
            }
            self.counter.unmap();
            self.counter_state.store(COUNTER_IDLE, Ordering::Release);
        }
        if self.counter_state.load(Ordering::Acquire) == COUNTER_IDLE {
            let mut encoder = self.device.create_command_encoder(&Default::default());
            encoder.copy_buffer_to_buffer(
                &self.accumulator,
                0,
                &self.counter,
                0,
                ACCUMULATOR_HEADER_BYTES,
            );
            self.queue.submit([encoder.finish()]);
            self.counter_state.store(COUNTER_MAPPING, Ordering::Release);
            let state = self.counter_state.clone();
            self.counter.map_async(wgpu::MapMode::Read, .., move |r| {
                state.store(
                    if r.is_ok() {
                        COUNTER_READY
                    } else {
                        COUNTER_IDLE
                    },
                    Ordering::Release,
                );
            });
            // Let wgpu run callbacks of finished work, without waiting.
            let _ = self.device.poll(wgpu::PollType::Poll);
        }
        let primary = settings.width as u64
            * (settings.height as u64 * self.samples_done as u64 + self.rows_ahead as u64);
        result.map(|shadow| shadow + primary)
    }

    /// Block until submitted work is done (progressive rendering does not wait).
    pub fn finish(&self) -> Result<(), RenderError> {
        self.wait()
    }

    /// Read the frame back: the accumulator divided by the samples taken.
    pub fn read(&self) -> Result<RenderOutput, RenderError> {
        let settings = self
            .settings
            .ok_or(RenderError::NotReady("call begin() first"))?;
        let size = self.accumulator.size();
        let staging = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("read back"),
            size,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut encoder = self.device.create_command_encoder(&Default::default());
        encoder.copy_buffer_to_buffer(&self.accumulator, 0, &staging, 0, size);
        self.queue.submit([encoder.finish()]);
        // map_async's callback runs during poll; the mapping is ready after it.
        let (tx, rx) = std::sync::mpsc::channel();
        staging.map_async(wgpu::MapMode::Read, .., move |r| {
            let _ = tx.send(r);
        });
        self.wait()?;
        rx.recv()
            .map_err(|e| RenderError::Gpu(e.to_string()))?
            .map_err(|e| RenderError::Gpu(e.to_string()))?;
        let (image, shadow_rays) = {
            let view = staging
                .get_mapped_range(..)
                .map_err(|e| RenderError::Gpu(e.to_string()))?;
            let words: &[u32] = bytemuck::cast_slice(&view[..ACCUMULATOR_HEADER_BYTES as usize]);
            let shadow_rays = words[0] as u64 | (words[1] as u64) << 32;
            let sums: &[[f32; 4]] =
                bytemuck::cast_slice(&view[ACCUMULATOR_HEADER_BYTES as usize..]);
            let inv = if self.samples_done > 0 {
                1.0 / self.samples_done as f32
            } else {
                0.0
            };
            let pixels = sums.iter().map(|p| p.map(|c| c * inv)).collect();
            (
                Image::from_pixels(settings.width, settings.height, pixels),
                shadow_rays,
            )
        };
        staging.unmap();
        Ok(RenderOutput {
            image,
            samples: self.samples_done,
            primary_rays: settings.width as u64 * settings.height as u64 * self.samples_done as u64,
            primary_rays_traced: settings.width as u64
                * settings.height as u64
                * self.samples_done as u64
                * match settings.mode {
                    Mode::MedianCut => self.light_count.div_ceil(LIGHTS_PER_DISPATCH).max(1) as u64,
                    Mode::Environment => 1,
                },
            shadow_rays,
        })
    }
}

use bytemuck::Zeroable;
