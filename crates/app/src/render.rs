//! `mediancut render`: a scene, a map, a lighting, an image.

use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::{Args, ValueEnum};
use mediancut_core::image::ToneMappedFormat;
use mediancut_gpu::renderer::RenderOutput;
use mediancut_gpu::{Mode, RenderSettings};

use crate::engine::EngineInputs;
use crate::error::{Result, usage};
use crate::inputs::{
    CameraArgs, CutArgs, EnvArgs, GpuArgs, LightsPerSample, LookArgs, MemoryArgs, SpecularSource,
    check_outputs, ms, parse_size, timed, write_json,
};
use crate::prepared::{Inputs, Prepared};
use mediancut_core::lights::SunOptions;
use mediancut_core::partition::Method;

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ModeArg {
    /// The median cut lights: one shadow ray per light, no noise but aliasing.
    MedianCut,
    /// The full map, importance-sampled: the ground truth, noisy at low spp.
    Environment,
    /// Regions of the map as its strata, one sample in each (cut for this
    /// estimator unless --method says otherwise): unbiased like environment,
    /// with far less noise.
    Stratified,
    /// What a real-time engine draws from the engine rig (`lights --sun`):
    /// the sun with its soft shadow, SH9 diffuse ambient and prefiltered
    /// glossy ambient from the map without the sun, unshadowed.
    Engine,
}

impl From<ModeArg> for Mode {
    fn from(m: ModeArg) -> Mode {
        match m {
            ModeArg::MedianCut => Mode::MedianCut,
            ModeArg::Environment => Mode::Environment,
            ModeArg::Stratified => Mode::Stratified,
            ModeArg::Engine => Mode::Engine,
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
    /// Environment and stratified mode: take the map's samples alone. By
    /// default each camera sample adds a BRDF sample to its map sample,
    /// combined by multiple importance sampling (as Mitsuba's `direct`
    /// does: right on mirrors as on matte, two shadow rays a sample); map
    /// sampling alone finds almost nothing of a polished material's lobe.
    /// Stratified mode adds it only where the specular lobe is narrow
    /// (roughness below 0.4), where its regions alone fall short.
    #[arg(long = "no-mis")]
    pub no_mis: bool,
    /// Environment mode with MIS: draw the map's samples from its plain
    /// distribution (luminance x sin theta) rather than the compensated
    /// one (only where the map stands above its mean; Karlik et al. 2019,
    /// Mitsuba's `mis_compensation`), for comparison.
    #[arg(long)]
    pub no_mis_compensation: bool,
    /// Stratified mode: leave out the control variate (each region's draw
    /// adds the region's unshadowed diffuse light, known exactly from its
    /// first moment, less the draw's own estimate of it, weighted by the
    /// pixel's visibility as its other draws saw it), for comparison.
    #[arg(long)]
    pub no_control_variate: bool,
    /// MIS, the default (kept for scripts that ask for it).
    #[arg(long, hide = true, conflicts_with = "no_mis")]
    pub mis: bool,
    /// Median cut: where glossy materials' specular lobe gets its light:
    /// from the lights (n highlights), or from the map itself by one GGX
    /// sample per camera sample with a shadow ray (reflections of the map;
    /// the lights then light the diffuse lobe only).
    #[arg(long, value_enum, default_value = "lights")]
    pub specular: SpecularSource,
    /// Environment mode: also light the scene with these directional lights
    /// (a lights.json, e.g. a sun split from the map with `lights
    /// --split-sun`, rendered with --env set to its residual), one shadow
    /// ray each.
    #[arg(long, value_name = "JSON")]
    pub light_rig: Option<PathBuf>,
    /// Engine mode: a texel may be part of the sun when its luminance is
    /// at least this many times the map's median (as `lights --sun`).
    #[arg(long, value_name = "RATIO", default_value_t = SunOptions::default().threshold)]
    pub sun_threshold: f64,
    /// Engine mode: a patch measured wider than this (degrees) is no sun.
    #[arg(long, value_name = "DEGREES", default_value_t = SunOptions::default().max_angle_deg)]
    pub sun_max_angle: f64,
    /// Engine mode: the prefiltered cube map's face size at roughness 0 (a
    /// power of two, 4 to 1024).
    #[arg(long, value_name = "TEXELS", default_value_t = mediancut_gpu::pack::engine::CUBE_SIZE)]
    pub cube_size: u32,
    /// Median cut and stratified: evaluate every light (region) at every
    /// sample (all), or each once per pixel at one of its samples
    /// (interleaved: spp times fewer shadow rays, the same sum).
    #[arg(long, value_enum, default_value = "interleaved")]
    pub lights_per_sample: LightsPerSample,
    /// Image size, WIDTHxHEIGHT.
    #[arg(long, default_value = "800x600", value_parser = parse_size)]
    pub size: (u32, u32),
    #[command(flatten)]
    pub view: CameraArgs,
    #[command(flatten)]
    pub look: LookArgs,
    #[command(flatten)]
    pub memory: MemoryArgs,
    #[command(flatten)]
    pub env_args: EnvArgs,
    /// The tone-mapped sRGB image (.png or .jpg).
    #[arg(short = 'o', long, default_value = "render.png")]
    pub output: PathBuf,
    /// Also write linear radiance as OpenEXR (RGBA; A is the fraction of camera samples that hit geometry).
    #[arg(long, value_name = "FILE")]
    pub exr: Option<PathBuf>,
    /// Write timings and counts as JSON.
    #[arg(long, value_name = "FILE")]
    pub stats: Option<PathBuf>,
    #[command(flatten)]
    pub gpu: GpuArgs,
}

impl RenderArgs {
    /// Whether the frame combines map and BRDF samples: environment and
    /// stratified mode, unless `--no-mis`.
    pub fn uses_mis(&self, mode: Mode) -> bool {
        matches!(mode, Mode::Environment | Mode::Stratified) && !self.no_mis
    }
}

pub fn render(args: &RenderArgs) -> Result<()> {
    let start = Instant::now();
    let transform = args.env_args.transform()?;
    // Nothing the user gave us is overwritten: not the scene, not the files
    // it refers to, not the map; and no two outputs share a path.
    let mut inputs: Vec<PathBuf> = args
        .scene
        .iter()
        .chain(args.env.iter())
        .chain(args.light_rig.iter())
        .cloned()
        .collect();
    if let Some(scene) = &args.scene {
        inputs.extend(mediancut_core::scene::referenced_files(scene));
    }
    let mut outputs: Vec<&Path> = vec![&args.output];
    outputs.extend(args.exr.as_deref());
    outputs.extend(args.stats.as_deref());
    check_outputs(&outputs, &inputs)?;
    if args.spp == 0 {
        return Err(usage("--spp must be at least 1"));
    }
    args.look.check()?;
    ToneMappedFormat::of(&args.output)?;
    // The camera's own checks, before any work.
    args.view.request().check()?;
    let mode: Mode = args.mode.into();
    if args.specular == SpecularSource::Environment && mode != Mode::MedianCut {
        return Err(usage(
            "--specular environment splits median cut's lighting; the other modes already sample the map's specular light",
        ));
    }
    if args.light_rig.is_some() && mode != Mode::Environment {
        return Err(usage(
            "--light-rig adds delta lights to --mode environment only",
        ));
    }
    let rig = args
        .light_rig
        .as_deref()
        .map(mediancut_core::lights::LightSet::read_json)
        .transpose()?;

    let inputs = Inputs::load(
        args.scene.as_deref(),
        args.look.clay,
        args.env.as_deref(),
        &args.memory.budgets(),
    )?;
    // Stratified mode's own default partition; median cut's for the rest.
    let method = args.cut.method(match mode {
        Mode::Stratified => Method::STRATIFIED_DEFAULT,
        _ => Method::default(),
    });
    let (lights, median_cut_ms) = timed(|| args.cut.cut(&inputs.0.map, &transform, method));
    let lights = lights?;
    let (width, height) = args.size;
    let Prepared {
        inputs,
        camera,
        context,
        tracer,
        mut renderer,
        input_times,
        gpu_times,
    } = Prepared::new(inputs, &args.view, args.size, &args.gpu, &[mode])?;
    let adapter = context.adapter_name();
    let Inputs {
        scene,
        bvh,
        map,
        sampler,
    } = &inputs;
    let t = Instant::now();
    // Stratified mode needs the regions as strata of the map; median cut
    // only the lights.
    match (mode, &rig) {
        (Mode::Stratified, _) => renderer.upload_strata(&lights, map, sampler)?,
        (_, Some(rig)) => renderer.upload_lights(rig)?,
        _ => renderer.upload_lights(&lights)?,
    }
    if mode == Mode::Engine {
        let options = SunOptions {
            threshold: args.sun_threshold,
            max_angle_deg: args.sun_max_angle,
            ..SunOptions::default()
        };
        let engine = EngineInputs::new(map, &transform, &options)?;
        engine.upload(&mut renderer, args.cube_size)?;
        println!("  engine rig: {}", engine.summary());
    }
    let upload_ms = gpu_times.upload_scene + gpu_times.upload_map + ms(t);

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
        seed: args.gpu.seed,
        light_interleave: if mode.uses_lights() || rig.is_some() {
            args.lights_per_sample
                .interleave(args.spp, renderer.light_count())
        } else {
            1
        },
        light_draws: match mode.uses_lights() {
            true => args.lights_per_sample.light_draws(renderer.light_count()),
            false => 0,
        },
        mis: args.uses_mis(mode),
        specular_from_map: args.specular == SpecularSource::Environment,
        lights_in_environment: rig.is_some(),
        mis_compensation: !args.no_mis_compensation,
        control_variate: !args.no_control_variate,
        dispatch_rays: RenderSettings::DISPATCH_RAYS,
        camera_rays: args.gpu.camera_rays.choice(),
    })?;
    renderer.render(args.spp, &mut |done, total| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    })?;
    let output: RenderOutput = renderer.read()?;
    let render_ms = ms(t);
    bar.finish_and_clear();

    let exposure = args.look.exposure_for(&output.image);
    output
        .image
        .write_tone_mapped_as_named(&args.output, exposure)?;
    if let Some(e) = &args.exr {
        output.image.write_exr(e)?;
    }
    let total_ms = ms(start);
    // Rays per second count the work done: camera rays as traced.
    let rays = output.primary_rays_traced + output.shadow_rays;
    let rays_per_second = rays as f64 / (render_ms / 1e3);
    let env_memory = renderer.env_memory();
    if let Some(path) = &args.stats {
        let stats = serde_json::json!({
            "adapter": adapter,
            "tracer": tracer.name(),
            // Where rasterized: the cells a pixel has along each side.
            "camera_rays": match renderer.camera_raster_side() {
                0 => serde_json::json!("trace"),
                k => serde_json::json!({ "raster": k }),
            },
            "mode": mode.name(),
            "lights": if mode.uses_lights() { renderer.light_count() as usize } else { 0 },
            "lights_requested": args.cut.lights,
            "placement": args.cut.place.name(),
            "method": method.name(),
            "lights_per_sample": mode.uses_lights().then(|| args.lights_per_sample.name()),
            "mis": args.uses_mis(mode),
            "mis_compensation": args.uses_mis(mode) && !args.no_mis_compensation,
            "control_variate": mode == Mode::Stratified && !args.no_control_variate,
            "specular": (mode == Mode::MedianCut).then(|| args.specular.name()),
            "spp": args.spp,
            "width": width,
            "height": height,
            "triangles": scene.triangles.len(),
            "scene": scene.name,
            // What the scene and the map were read without: one line each.
            "warnings": scene.warnings.iter().cloned().chain(map.warnings.iter().map(ToString::to_string)).collect::<Vec<_>>(),
            "map": map.name,
            "env_rotate_deg": transform.rotate_deg,
            "env_scale": transform.scale,
            "clay": args.look.clay,
            "exposure": exposure,
            "exposure_auto": args.look.exposure.is_none(),
            "camera": camera,
            "bvh": bvh.stats,
            "map_gpu": {
                "width": map.width(),
                "height": map.height(),
                "sampling_cell": env_memory.cell,
                "texture_bytes": env_memory.texture_bytes,
                "table_bytes": env_memory.table_bytes,
            },
            "ms": {
                "load_scene": input_times.load_scene,
                "load_map": input_times.load_map,
                "bvh": input_times.bvh,
                "median_cut": median_cut_ms,
                "env_table": input_times.env_table,
                "pipelines": gpu_times.pipelines,
                "upload": upload_ms,
                "upload_map": gpu_times.upload_map,
                "render": render_ms,
                "total": total_ms,
            },
            "rays": {
                "primary": output.primary_rays,
                "primary_traced": output.primary_rays_traced,
                "shadow": output.shadow_rays,
                // What the lighting gave each pixel, all its samples together.
                "shadow_per_pixel": output.shadow_rays as f64 / (width as f64 * height as f64),
                "per_second": rays_per_second,
            },
        });
        write_json(path, &stats)?;
    }
    println!(
        "{}: {} triangles, {}x{} at {} spp, {} lighting{} on {adapter} ({tracer} tracer)",
        scene.name,
        scene.triangles.len(),
        width,
        height,
        args.spp,
        mode.name(),
        match mode {
            Mode::MedianCut | Mode::Stratified => format!(
                " ({} {}, {} per sample)",
                renderer.light_count(),
                if mode == Mode::MedianCut {
                    "lights"
                } else {
                    "strata"
                },
                args.lights_per_sample.name()
            ),
            Mode::Engine => format!(" (the sun, SH9 and a {} cube map)", args.cube_size),
            Mode::Environment if args.uses_mis(mode) => " (map and BRDF sampling, MIS)".into(),
            Mode::Environment => String::new(),
        }
    );
    println!(
        "  render {:.0} ms: {:.2} M rays/s ({} primary, {} shadow, {:.1} shadow a pixel); total {:.0} ms",
        render_ms,
        rays_per_second / 1e6,
        output.primary_rays,
        output.shadow_rays,
        output.shadow_rays as f64 / (width as f64 * height as f64),
        total_ms
    );
    let mut wrote = vec![args.output.display().to_string()];
    wrote.extend(args.exr.iter().map(|e| e.display().to_string()));
    wrote.extend(args.stats.iter().map(|e| e.display().to_string()));
    println!("  wrote {}", wrote.join(", "));
    Ok(())
}
