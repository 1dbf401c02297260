//! The arguments the commands share: how to cut the map into lights, place
//! it, choose the camera, the GPU and the look, each with its checks.

use clap::Args;
use glam::Vec3;
use mediancut_core::envmap::{EnvMap, EnvTransform};
use mediancut_core::lights::{CutOptions, LightSet, Placement};
use mediancut_core::partition::Method;
use mediancut_core::scene::{Budgets, Camera, CameraRequest, Scene};
use mediancut_gpu::abi::MAX_IMAGE_SIDE;
use mediancut_gpu::{CameraRays, Tracer, TracerChoice, wgpu};

use super::load::cut;
use crate::error::{Result, usage};

/// `--specular`: where median cut's specular lobe gets its light.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum SpecularSource {
    /// From the lights, as the paper does: n highlights on glossy surfaces.
    #[default]
    Lights,
    /// From the map, by GGX sampling with a shadow ray: its reflection.
    Environment,
}

impl SpecularSource {
    pub fn name(self) -> &'static str {
        match self {
            SpecularSource::Lights => "lights",
            SpecularSource::Environment => "environment",
        }
    }
}

/// `--tracer`: which tracer to build (see [`mediancut_gpu::pipelines::tracer`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum TracerArg {
    /// Ray queries where the adapter has them and is a GPU, else the BVH
    /// (on lavapipe the BVH is the faster: docs/performance.md).
    #[default]
    Auto,
    /// Our BVH, traversed in the compute shaders: any adapter.
    Bvh,
    /// The driver's acceleration structure through ray queries.
    RayQuery,
}

impl TracerArg {
    pub fn choice(self) -> TracerChoice {
        match self {
            TracerArg::Auto => TracerChoice::Auto,
            TracerArg::Bvh => TracerChoice::Bvh,
            TracerArg::RayQuery => TracerChoice::RayQuery,
        }
    }

    /// The tracer for this device; a clear error for `ray-query` where
    /// the adapter has none.
    pub fn resolve(self, device: &wgpu::Device, adapter: &wgpu::Adapter) -> Result<Tracer> {
        Ok(self.choice().resolve(device, &adapter.get_info())?)
    }
}

/// The viewer's textures, and so its render sizes, are at most this on a side.
pub const MAX_TEXTURE_SIDE: u32 = 8192;

/// How a map is cut into lights (`lights` and `render`).
#[derive(Debug, Clone, Args)]
pub struct CutArgs {
    /// Number of lights (any n >= 1; powers of two give the paper's partition).
    #[arg(short = 'n', long = "lights", default_value_t = 64, value_parser = parse_light_count)]
    pub lights: usize,
    /// Where each region's light points: centroid, center or lum2.
    #[arg(long, default_value = "centroid")]
    pub place: Placement,
    /// How the map is partitioned: median-cut (Debevec 2005), variance
    /// (variance minimization, Viriyothai & Debevec 2009), or for stratified
    /// mode's strata, strata (the region of greatest error bound split first)
    /// or visibility (the same for visibility's edges). [default: median-cut;
    /// render --mode stratified: visibility]
    #[arg(long)]
    pub method: Option<Method>,
}

impl CutArgs {
    /// The partition asked for, or `default` without --method
    /// (`Method::default()`, or `Method::STRATIFIED_DEFAULT` for stratified
    /// mode's strata).
    pub fn method(&self, default: Method) -> Method {
        self.method.unwrap_or(default)
    }

    pub fn options(&self, default: Method) -> CutOptions {
        CutOptions {
            lights: self.lights,
            placement: self.place,
            method: self.method(default),
        }
    }

    /// Cut `map` into lights as asked (`default` as for `method`).
    pub fn cut(&self, map: &EnvMap, transform: &EnvTransform, default: Method) -> Result<LightSet> {
        cut(map, transform, &self.options(default))
    }
}

/// How median cut spreads its lights over a pixel's samples.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Default,
    clap::ValueEnum,
    serde::Serialize,
    serde::Deserialize,
)]
#[serde(rename_all = "kebab-case")]
pub enum LightsPerSample {
    /// Every sample evaluates every light: n x spp shadow rays a pixel.
    All,
    /// Each light once per pixel, at one of its samples (Keller & Heidrich's
    /// interleaved sampling): n shadow rays a pixel, the same sum.
    #[default]
    Interleaved,
    /// As many shadow rays as interleaved, shared by the lights in
    /// proportion to their energy (stratified over the pixel's samples):
    /// a sun's lights get a ray at most samples, dim lights fewer than one
    /// a pixel; the same expected sum.
    Energy,
}

impl LightsPerSample {
    pub fn name(self) -> &'static str {
        match self {
            LightsPerSample::All => "all",
            LightsPerSample::Interleaved => "interleaved",
            LightsPerSample::Energy => "energy",
        }
    }

    /// The renderer's interleave for a frame of `spp` samples and `lights` lights.
    pub fn interleave(self, spp: u32, lights: u32) -> u32 {
        match self {
            LightsPerSample::All => 1,
            LightsPerSample::Interleaved | LightsPerSample::Energy => {
                mediancut_gpu::frame::plan::interleave_for(spp, lights)
            }
        }
    }

    /// The renderer's draw slots (`RenderSettings::light_draws`): one a
    /// light for the energy allocation, so that it traces as many shadow
    /// rays as interleaving; 0 otherwise.
    pub fn light_draws(self, lights: u32) -> u32 {
        match self {
            LightsPerSample::Energy => lights,
            LightsPerSample::All | LightsPerSample::Interleaved => 0,
        }
    }
}

/// How the environment map is placed in the world.
#[derive(Debug, Clone, Args)]
pub struct EnvArgs {
    /// Rotate the map about +Y by this many degrees (+90 turns +Z toward +X).
    #[arg(
        long,
        value_name = "DEGREES",
        default_value_t = 0.0,
        allow_negative_numbers = true
    )]
    pub env_rotate: f32,
    /// Multiply the map's radiance by S.
    #[arg(
        long,
        value_name = "S",
        default_value_t = 1.0,
        allow_negative_numbers = true
    )]
    pub env_scale: f32,
}

impl EnvArgs {
    pub fn transform(&self) -> Result<EnvTransform> {
        if !self.env_rotate.is_finite() {
            return Err(usage("--env-rotate must be a finite number of degrees"));
        }
        if !(self.env_scale.is_finite() && self.env_scale >= 0.0) {
            return Err(usage(format!(
                "--env-scale must be a finite number >= 0, got {}",
                self.env_scale
            )));
        }
        Ok(EnvTransform {
            rotate_deg: self.env_rotate,
            scale: self.env_scale,
        })
    }
}

/// The adapter and the random numbers (`render` and `compare`).
#[derive(Debug, Clone, Args)]
pub struct GpuArgs {
    /// Use the first adapter whose name contains NAME (e.g. llvmpipe).
    #[arg(long, value_name = "NAME")]
    pub adapter: Option<String>,
    /// How rays are traced: our BVH, or the driver's ray queries
    /// (VK_KHR_ray_query); auto takes ray queries on a GPU that has them.
    #[arg(long, value_enum, default_value_t = TracerArg::Auto)]
    pub tracer: TracerArg,
    /// Seed of the random numbers (compare's reference uses another, independent one).
    #[arg(long, default_value_t = 0)]
    pub seed: u32,
    /// How camera rays find what they see: rasterized, a pass of the
    /// rasterizer for up to 64 samples a pixel (the faster; rays that
    /// meet an alpha-tested or blended triangle first, and every ray of an
    /// image too large for the device, are traced), or traced. The same
    /// image either way, but for the noise.
    #[arg(long, value_enum, default_value_t = CameraRaysArg::Raster)]
    pub camera_rays: CameraRaysArg,
}

/// `--camera-rays` (see [`mediancut_gpu::CameraRays`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum CameraRaysArg {
    #[default]
    Raster,
    Trace,
}

impl CameraRaysArg {
    pub fn choice(self) -> CameraRays {
        match self {
            CameraRaysArg::Raster => CameraRays::Raster,
            CameraRaysArg::Trace => CameraRays::Trace,
        }
    }
}

/// The memory a scene may take while it loads (`render`, `view`, `compare`).
#[derive(Debug, Clone, Copy, Args)]
pub struct MemoryArgs {
    /// The memory one scene may take while it loads: its triangles,
    /// buffers and textures, each budget derived from this (docs/scenes.md).
    /// A file that declares more is refused before anything is allocated
    /// from it. SIZE is bytes or a number with K, M, G or T (binary units:
    /// 8G = 8GiB = 8 x 2^30 bytes).
    #[arg(long, value_name = "SIZE", value_parser = parse_bytes, default_value = "8GiB")]
    pub max_memory: u64,
}

impl MemoryArgs {
    pub fn budgets(&self) -> Budgets {
        Budgets::for_memory(self.max_memory)
    }
}

/// `--max-memory`'s SIZE: bytes, or a number (a fraction allowed) with a
/// binary unit, K, M, G or T, optionally followed by `iB` or `B`; at least
/// 1 MiB.
pub fn parse_bytes(s: &str) -> Result<u64, String> {
    let t = s.trim();
    let digits = t
        .find(|c: char| !(c.is_ascii_digit() || c == '.'))
        .unwrap_or(t.len());
    let (number, unit) = t.split_at(digits);
    let bad = || format!("'{s}' is not a size (bytes, or a number with K, M, G or T)");
    let number: f64 = number.parse().map_err(|_| bad())?;
    let shift = match unit.trim().to_ascii_uppercase().as_str() {
        "" | "B" => 0,
        "K" | "KB" | "KIB" => 10,
        "M" | "MB" | "MIB" => 20,
        "G" | "GB" | "GIB" => 30,
        "T" | "TB" | "TIB" => 40,
        _ => return Err(bad()),
    };
    let bytes = number * (1u64 << shift) as f64;
    if !bytes.is_finite() || bytes < (1u64 << 20) as f64 || bytes >= u64::MAX as f64 {
        return Err(format!("'{s}': the memory must be at least 1 MiB"));
    }
    Ok(bytes as u64)
}

/// The scene's look (`render` and `compare`): clay and exposure.
#[derive(Debug, Clone, Args)]
pub struct LookArgs {
    /// Replace every material with a grey Lambertian of this albedo (0.8 when given alone).
    #[arg(long, value_name = "ALBEDO", num_args = 0..=1, default_missing_value = "0.8")]
    pub clay: Option<f32>,
    /// Exposure of the images written, in stops (default: automatic, the
    /// median luminance of the objects at mid-grey).
    #[arg(long, allow_negative_numbers = true)]
    pub exposure: Option<f32>,
}

impl LookArgs {
    /// Refuse an albedo outside [0, 1] and an exposure that is not a number.
    pub fn check(&self) -> Result<()> {
        check_clay(self.clay)?;
        check_exposure(self.exposure)
    }

    /// The exposure to show `image` with: the one given, else automatic.
    pub fn exposure_for(&self, image: &mediancut_core::image::Image) -> f32 {
        self.exposure.unwrap_or_else(|| image.auto_exposure())
    }
}

/// `--exposure` must be a finite number of stops.
pub fn check_exposure(exposure: Option<f32>) -> Result<()> {
    match exposure {
        Some(e) if !e.is_finite() => Err(usage(format!(
            "--exposure must be a finite number of stops, got {e}"
        ))),
        _ => Ok(()),
    }
}

/// `--clay ALBEDO` must be an albedo.
fn check_clay(clay: Option<f32>) -> Result<()> {
    match clay {
        Some(a) if !(0.0..=1.0).contains(&a) => {
            Err(usage(format!("--clay albedo must be in [0, 1], got {a}")))
        }
        _ => Ok(()),
    }
}

/// Which camera renders the scene (`render` and `compare`).
#[derive(Debug, Clone, Args)]
pub struct CameraArgs {
    /// Use the scene's camera number I (glTF order).
    #[arg(long, value_name = "I", conflicts_with_all = ["eye", "target"])]
    pub camera: Option<usize>,
    /// Camera position X,Y,Z (with --target).
    #[arg(long, value_parser = parse_vec3, requires = "target", allow_negative_numbers = true)]
    pub eye: Option<Vec3>,
    /// Point the camera looks at, X,Y,Z (with --eye).
    #[arg(long, value_parser = parse_vec3, requires = "eye", allow_negative_numbers = true)]
    pub target: Option<Vec3>,
    /// Camera up vector X,Y,Z.
    #[arg(long, value_parser = parse_vec3, default_value = "0,1,0", allow_negative_numbers = true)]
    pub up: Vec3,
    /// Vertical field of view in degrees (explicit and automatic cameras).
    #[arg(long, default_value_t = Camera::DEFAULT_YFOV_DEG)]
    pub yfov: f32,
}

impl CameraArgs {
    pub fn request(&self) -> CameraRequest {
        CameraRequest {
            look: self.eye.zip(self.target),
            up: self.up,
            index: self.camera,
            yfov_deg: self.yfov,
        }
    }

    /// The camera for an image of `size` (docs/design.md's rule, in core).
    pub fn choose(&self, scene: &Scene, (w, h): (u32, u32)) -> Result<Camera> {
        Ok(scene.camera(&self.request(), w as f32 / h as f32)?)
    }
}

/// A light count: a whole number from 1.
fn parse_light_count(s: &str) -> Result<usize, String> {
    match s.trim().parse::<usize>() {
        Ok(0) => Err("the light count must be at least 1".into()),
        Ok(n) => Ok(n),
        Err(_) => Err(format!("'{s}' is not a whole number of lights")),
    }
}

pub fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("'{s}' is not WIDTHxHEIGHT"))?;
    let parse = |v: &str| {
        v.trim()
            .parse::<u32>()
            .map_err(|_| format!("'{s}' is not WIDTHxHEIGHT"))
    };
    let (w, h) = (parse(w)?, parse(h)?);
    if w == 0 || h == 0 || w > MAX_IMAGE_SIDE || h > MAX_IMAGE_SIDE {
        return Err(format!(
            "{w}x{h}: each side must be from 1 to {MAX_IMAGE_SIDE}"
        ));
    }
    Ok((w, h))
}

pub fn parse_vec3(s: &str) -> Result<Vec3, String> {
    let v: Vec<f32> = s
        .split(',')
        .map(|c| c.trim().parse::<f32>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("'{s}' is not X,Y,Z"))?;
    match v[..] {
        [x, y, z] if x.is_finite() && y.is_finite() && z.is_finite() => Ok(Vec3::new(x, y, z)),
        _ => Err(format!("'{s}' is not X,Y,Z")),
    }
}
