//! The one pipeline every command that renders starts from: the inputs
//! read once ([`Inputs`]: the scene and its BVH, the map and its sampling
//! tables), and for the headless commands a renderer on a device of its own
//! with both uploaded and the camera chosen ([`Prepared`]). `render` and
//! `compare` use [`Prepared`]; the viewer, which renders on eframe's device
//! into lanes of its own, keeps an [`Inputs`].

use std::path::Path;
use std::time::Instant;

use mediancut_core::bvh::Bvh;
use mediancut_core::envmap::{EnvMap, EnvSampler};
use mediancut_core::scene::{Camera, Scene};
use mediancut_gpu::{GpuContext, Mode, Renderer, Tracer};

use crate::error::Result;
use crate::inputs::{CameraArgs, GpuArgs, load_map, load_scene_as, ms, timed};

/// A scene and a map, each with what the renderer builds from it.
pub struct Inputs {
    pub scene: Scene,
    pub bvh: Bvh,
    pub map: EnvMap,
    /// The map's importance sampler (environment and stratified modes).
    pub sampler: EnvSampler,
}

/// How long reading and preparing the inputs took, in milliseconds.
#[derive(Debug, Clone, Copy, Default)]
pub struct InputTimes {
    pub load_scene: f64,
    pub bvh: f64,
    pub load_map: f64,
    pub env_table: f64,
}

impl Inputs {
    /// The inputs of a scene and a map already read.
    pub fn new(scene: Scene, map: EnvMap) -> Self {
        Self::timed(scene, 0.0, map, 0.0).0
    }

    /// Read the scene within `budgets` (the built-in one without a path;
    /// `--clay` applied) and the map (the built-in sky without one), warnings printed once.
    pub fn load(
        scene: Option<&Path>,
        clay: Option<f32>,
        map: Option<&Path>,
        budgets: &mediancut_core::scene::Budgets,
    ) -> Result<(Self, InputTimes)> {
        let (scene, load_scene) = timed(|| load_scene_as(scene, clay, budgets));
        let scene = scene?;
        let (map, load_map) = timed(|| load_map(map));
        Ok(Self::timed(scene, load_scene, map?, load_map))
    }

    fn timed(scene: Scene, load_scene: f64, map: EnvMap, load_map: f64) -> (Self, InputTimes) {
        let (bvh, bvh_ms) = timed(|| Bvh::build(&scene.triangles));
        let (sampler, env_table) = timed(|| EnvSampler::new(&map));
        let times = InputTimes {
            load_scene,
            bvh: bvh_ms,
            load_map,
            env_table,
        };
        (
            Inputs {
                scene,
                bvh,
                map,
                sampler,
            },
            times,
        )
    }

    /// Another scene, with its BVH.
    pub fn set_scene(&mut self, scene: Scene) {
        self.bvh = Bvh::build(&scene.triangles);
        self.scene = scene;
    }

    /// Another map, with its sampler.
    pub fn set_map(&mut self, map: EnvMap) {
        self.sampler = EnvSampler::new(&map);
        self.map = map;
    }
}

/// How long the GPU side of preparing took, in milliseconds.
#[derive(Debug, Clone, Copy, Default)]
pub struct GpuTimes {
    /// Building the pipelines (the driver's kernel compilation).
    pub pipelines: f64,
    pub upload_scene: f64,
    pub upload_map: f64,
}

/// The inputs, the camera, and a renderer with the scene and the map
/// uploaded, on a device of its own: what `render` and `compare` start from.
/// The lights are theirs to cut and upload.
pub struct Prepared {
    pub inputs: Inputs,
    pub camera: Camera,
    pub context: GpuContext,
    pub tracer: Tracer,
    pub renderer: Renderer,
    pub input_times: InputTimes,
    pub gpu_times: GpuTimes,
}

impl Prepared {
    /// Choose the camera for an image of `size` (before any GPU work, so
    /// that a bad camera is reported at once), then the adapter and tracer,
    /// build the renderer with the kernels of `modes` and upload the scene
    /// and the map.
    pub fn new(
        (inputs, input_times): (Inputs, InputTimes),
        view: &CameraArgs,
        size: (u32, u32),
        gpu: &GpuArgs,
        modes: &[Mode],
    ) -> Result<Self> {
        let camera = view.choose(&inputs.scene, size)?;
        let context = GpuContext::new(gpu.adapter.as_deref())?;
        let t = Instant::now();
        let tracer = gpu.tracer.resolve(&context.device, &context.adapter)?;
        let mut renderer = new_renderer(&context, tracer, modes)?;
        let pipelines = ms(t);
        let t = Instant::now();
        renderer.upload_scene(&inputs.scene, &inputs.bvh)?;
        let upload_scene = ms(t);
        let t = Instant::now();
        renderer.upload_environment(&inputs.map, &inputs.sampler)?;
        let upload_map = ms(t);
        Ok(Prepared {
            inputs,
            camera,
            context,
            tracer,
            renderer,
            input_times,
            gpu_times: GpuTimes {
                pipelines,
                upload_scene,
                upload_map,
            },
        })
    }
}

/// A renderer on `context` with the kernels of `modes` built. On lavapipe
/// the first compilation of a kernel takes half a minute (the driver
/// caches it; later runs take a second), so a spinner says so on a
/// terminal rather than the command looking hung.
fn new_renderer(context: &GpuContext, tracer: Tracer, modes: &[Mode]) -> Result<Renderer> {
    let compiling = indicatif::ProgressBar::new_spinner();
    compiling.set_message("compiling GPU kernels (slow on lavapipe's first run; cached after)");
    compiling.enable_steady_tick(std::time::Duration::from_millis(250));
    let renderer = Renderer::new(&context.device, &context.queue, &context.lost, tracer).and_then(
        |mut renderer| {
            for &mode in modes {
                renderer.prepare(mode)?;
            }
            Ok(renderer)
        },
    );
    compiling.finish_and_clear();
    Ok(renderer?)
}
