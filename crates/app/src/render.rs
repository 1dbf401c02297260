//! `mediancut render`: a scene, a map, a lighting, an image.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Result, bail};
use clap::{Args, ValueEnum};
use glam::Vec3;
use mediancut_core::bvh::Bvh;
use mediancut_core::distribution::EnvSampler;
use mediancut_core::scene::{Camera, Scene, default_scene};
use mediancut_gpu::renderer::RenderOutput;
use mediancut_gpu::{GpuContext, Mode, RenderSettings, Renderer};

use crate::cli::{CutArgs, EnvArgs, check_outputs, load_map, ms, write_json};

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ModeArg {
    /// The median cut lights: one shadow ray per light, no noise but aliasing.
    MedianCut,
    /// The full map, importance-sampled: the ground truth, noisy at low spp.
    Environment,
}

impl From<ModeArg> for Mode {
    fn from(m: ModeArg) -> Mode {
        match m {
            ModeArg::MedianCut => Mode::MedianCut,
            ModeArg::Environment => Mode::Environment,
        }
    }
}

#[derive(Debug, Args)]
pub struct RenderArgs {
    /// The scene (.gltf or .glb); the built-in scene when omitted.
    pub scene: Option<PathBuf>,
    /// The environment map (OpenEXR or Radiance .hdr); the built-in sky when omitted.
    #[arg(long)]
    pub env: Option<PathBuf>,
    /// Which lighting to render with.
    #[arg(long, value_enum, default_value = "median-cut")]
    pub mode: ModeArg,
    #[command(flatten)]
    pub cut: CutArgs,
    /// Samples per pixel (camera rays; in environment mode each also draws one map sample).
    #[arg(long, default_value_t = 16)]
    pub spp: u32,
    /// Image size, WIDTHxHEIGHT.
    #[arg(long, default_value = "800x600", value_parser = parse_size)]
    pub size: (u32, u32),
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
    #[arg(long, default_value_t = 40.0)]
    pub yfov: f32,
    /// Replace every material with a grey Lambertian of this albedo (0.8 when given alone).
    #[arg(long, value_name = "ALBEDO", num_args = 0..=1, default_missing_value = "0.8")]
    pub clay: Option<f32>,
    /// Exposure of the PNG in stops.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub exposure: f32,
    #[command(flatten)]
    pub env_args: EnvArgs,
    /// The tone-mapped sRGB image.
    #[arg(short = 'o', long, default_value = "render.png")]
    pub output: PathBuf,
    /// Also write linear radiance as OpenEXR (RGBA; A is the fraction of camera samples that hit geometry).
    #[arg(long, value_name = "FILE")]
    pub exr: Option<PathBuf>,
    /// Write timings and counts as JSON.
    #[arg(long, value_name = "FILE")]
    pub stats: Option<PathBuf>,
    /// Use the first adapter whose name contains NAME (e.g. llvmpipe).
    #[arg(long, value_name = "NAME")]
    pub adapter: Option<String>,
    /// Seed of the random numbers.
    #[arg(long, default_value_t = 0)]
    pub seed: u32,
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
    if w == 0 || h == 0 || w > 16384 || h > 16384 {
        return Err(format!("{w}x{h}: each side must be from 1 to 16384"));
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

/// Load a scene, or build the default one; print its warnings once.
pub fn load_scene(path: Option<&Path>) -> Result<Scene> {
    let scene = match path {
        Some(p) => Scene::load_gltf(p)?,
        None => default_scene(),
    };
    for w in &scene.warnings {
        eprintln!("warning: {}: {w}", scene.name);
    }
    Ok(scene)
}

/// The camera DESIGN.md prescribes: explicit, else the scene's (--camera
/// or its first), else an automatic framing of the bounds.
pub fn choose_camera(scene: &Scene, args: &RenderArgs) -> Result<Camera> {
    let (w, h) = args.size;
    if let (Some(eye), Some(target)) = (args.eye, args.target) {
        if (target - eye).length_squared() == 0.0 {
            bail!("--eye and --target are the same point");
        }
        return Ok(Camera {
            eye: eye.to_array(),
            target: target.to_array(),
            up: args.up.to_array(),
            yfov_deg: args.yfov,
        });
    }
    if let Some(i) = args.camera {
        return scene.cameras.get(i).copied().ok_or_else(|| {
            anyhow::anyhow!(
                "{}: camera {i} does not exist (the scene has {} perspective cameras)",
                scene.name,
                scene.cameras.len()
            )
        });
    }
    if let Some(c) = scene.cameras.first() {
        return Ok(*c);
    }
    let (min, max) = scene.bounds();
    Ok(Camera::framing(min, max, w as f32 / h as f32, args.yfov))
}

pub fn render(args: &RenderArgs) -> Result<()> {
    let start = Instant::now();
    let transform = args.env_args.transform()?;
    // Nothing the user gave us is overwritten: not the scene, not the files
    // it refers to, not the map; and no two outputs share a path.
    let mut inputs: Vec<PathBuf> = args.scene.iter().chain(args.env.iter()).cloned().collect();
    if let Some(scene) = &args.scene {
        inputs.extend(mediancut_core::scene::referenced_files(scene));
    }
    let mut outputs: Vec<&Path> = vec![&args.output];
    outputs.extend(args.exr.as_deref());
    outputs.extend(args.stats.as_deref());
    check_outputs(&outputs, &inputs)?;
    if args.spp == 0 {
        bail!("--spp must be at least 1");
    }
    if !(args.yfov > 0.0 && args.yfov < 180.0) {
        bail!(
            "--yfov must be between 0 and 180 degrees, got {}",
            args.yfov
        );
    }
    if let Some(a) = args.clay
        && !(0.0..=1.0).contains(&a)
    {
        bail!("--clay albedo must be in [0, 1], got {a}");
    }
    let mode: Mode = args.mode.into();

    let t = Instant::now();
    let mut scene = load_scene(args.scene.as_deref())?;
    if let Some(albedo) = args.clay {
        scene.make_clay(albedo);
    }
    let load_scene_ms = ms(t);
    let t = Instant::now();
    let bvh = Bvh::build(&scene.triangles);
    let bvh_ms = ms(t);

    let t = Instant::now();
    let map = load_map(args.env.as_deref())?;
    let load_map_ms = ms(t);

    let t = Instant::now();
    let lights = args.cut.cut(&map, &transform)?;
    let median_cut_ms = ms(t);
    let t = Instant::now();
    let sampler = EnvSampler::new(&map);
    let env_table_ms = ms(t);

    let camera = choose_camera(&scene, args)?;
    let (width, height) = args.size;

    let context = GpuContext::new(args.adapter.as_deref())?;
    let adapter = context.adapter_name();
    let t = Instant::now();
    let mut renderer = Renderer::new(&context.device, &context.queue)?;
    let pipelines_ms = ms(t);
    let t = Instant::now();
    renderer.upload_scene(&scene, &bvh)?;
    renderer.upload_environment(&map, &sampler)?;
    renderer.upload_lights(&lights)?;
    let upload_ms = ms(t);

    let bar = indicatif::ProgressBar::new(1);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{msg} [{bar:40}] {percent}% {elapsed} (eta {eta})",
        )
        .expect("valid template")
        .progress_chars("=> "),
    );
    bar.set_message(format!(
        "rendering {width}x{height}, {} spp, {}",
        args.spp,
        mode.name()
    ));
    let t = Instant::now();
    renderer.begin(RenderSettings {
        mode,
        camera,
        width,
        height,
        env_transform: transform,
        seed: args.seed,
    })?;
    renderer.render(args.spp, &mut |done, total| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    })?;
    let output: RenderOutput = renderer.read()?;
    let render_ms = ms(t);
    bar.finish_and_clear();

    output.image.write_png(&args.output, args.exposure)?;
    if let Some(e) = &args.exr {
        output.image.write_exr(e)?;
    }
    let total_ms = ms(start);
    // Rays per second count the work done: camera rays as traced.
    let rays = output.primary_rays_traced + output.shadow_rays;
    let rays_per_second = rays as f64 / (render_ms / 1e3);
    if let Some(path) = &args.stats {
        let stats = serde_json::json!({
            "adapter": adapter,
            "mode": mode.name(),
            "lights": match mode { Mode::MedianCut => renderer.light_count() as usize, Mode::Environment => 0 },
            "lights_requested": args.cut.lights,
            "placement": args.cut.place.name(),
            "method": args.cut.method.name(),
            "spp": args.spp,
            "width": width,
            "height": height,
            "triangles": scene.triangles.len(),
            "scene": scene.name,
            "map": map.name,
            "env_rotate_deg": transform.rotate_deg,
            "env_scale": transform.scale,
            "clay": args.clay,
            "camera": camera,
            "bvh": bvh.stats,
            "ms": {
                "load_scene": load_scene_ms,
                "load_map": load_map_ms,
                "bvh": bvh_ms,
                "median_cut": median_cut_ms,
                "env_table": env_table_ms,
                "pipelines": pipelines_ms,
                "upload": upload_ms,
                "render": render_ms,
                "total": total_ms,
            },
            "rays": {
                "primary": output.primary_rays,
                "primary_traced": output.primary_rays_traced,
                "shadow": output.shadow_rays,
                "per_second": rays_per_second,
            },
        });
        write_json(path, &stats)?;
    }
    println!(
        "{}: {} triangles, {}x{} at {} spp, {} lighting{} on {adapter}",
        scene.name,
        scene.triangles.len(),
        width,
        height,
        args.spp,
        mode.name(),
        match mode {
            Mode::MedianCut => format!(" ({} lights)", renderer.light_count()),
            Mode::Environment => String::new(),
        }
    );
    println!(
        "  render {:.0} ms: {:.2} M rays/s ({} primary, {} shadow); total {:.0} ms",
        render_ms,
        rays_per_second / 1e6,
        output.primary_rays,
        output.shadow_rays,
        total_ms
    );
    let mut wrote = vec![args.output.display().to_string()];
    wrote.extend(args.exr.iter().map(|e| e.display().to_string()));
    wrote.extend(args.stats.iter().map(|e| e.display().to_string()));
    println!("  wrote {}", wrote.join(", "));
    Ok(())
}
