//! The command line: `mediancut lights | render | ...`.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::{Args, Parser, Subcommand};
use mediancut_core::color::luminance_f64;
use mediancut_core::envmap::{EnvMap, EnvTransform};
use mediancut_core::lights::LightSet;
use mediancut_core::lights::regions_figure;
use mediancut_core::median_cut::{MedianCutOptions, Method, Placement, cut_lights};
use mediancut_core::sky::default_sky;

/// Width of the built-in sky when no map is given.
pub const DEFAULT_SKY_WIDTH: u32 = 1024;

#[derive(Debug, Parser)]
#[command(
    name = "mediancut",
    version,
    about = "Image-based lighting: median cut lights from an HDR environment map, and GPU renders lit by them or by the full map"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Cut an environment map into directional lights (Debevec's median cut).
    Lights(LightsArgs),
    /// Render a glTF scene lit by the median cut lights or by the full map.
    Render(crate::render::RenderArgs),
    /// Open the desktop viewer, which toggles between the two lightings.
    View(ViewArgs),
    /// The median cut study: many configurations against a converged reference, as a report.
    Compare(crate::compare::CompareArgs),
}

#[derive(Debug, Args)]
pub struct ViewArgs {
    /// The scene (.gltf or .glb); the built-in scene when omitted.
    pub scene: Option<PathBuf>,
    /// The environment map; the built-in sky when omitted.
    #[arg(long)]
    pub env: Option<PathBuf>,
    /// Use the first adapter whose name contains NAME.
    #[arg(long, value_name = "NAME")]
    pub adapter: Option<String>,
    /// Render resolution, WIDTHxHEIGHT.
    #[arg(long, default_value = "640x480", value_parser = parse_view_size)]
    pub size: (u32, u32),
}

/// How a map is cut into lights (`lights` and `render`).
#[derive(Debug, Clone, Args)]
pub struct CutArgs {
    /// Number of lights (any n >= 1; powers of two give the paper's partition).
    #[arg(short = 'n', long = "lights", default_value_t = 64)]
    pub lights: usize,
    /// Where each region's light points: centroid, center or lum2.
    #[arg(long, default_value = "centroid")]
    pub place: Placement,
    /// How the map is partitioned: median-cut (Debevec 2005) or variance
    /// (variance minimization, Viriyothai & Debevec 2009).
    #[arg(long, default_value = "median-cut")]
    pub method: Method,
}

impl CutArgs {
    /// Cut `map` into lights as asked.
    pub fn cut(&self, map: &EnvMap, transform: &EnvTransform) -> Result<LightSet> {
        let options = MedianCutOptions {
            lights: self.lights,
            placement: self.place,
        };
        cut_lights(map, transform, self.method, &options).with_context(|| map.name.clone())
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
            bail!("--env-rotate must be a finite number of degrees");
        }
        if !(self.env_scale.is_finite() && self.env_scale >= 0.0) {
            bail!(
                "--env-scale must be a finite number >= 0, got {}",
                self.env_scale
            );
        }
        Ok(EnvTransform {
            rotate_deg: self.env_rotate,
            scale: self.env_scale,
        })
    }
}

#[derive(Debug, Args)]
pub struct LightsArgs {
    /// The environment map (OpenEXR or Radiance .hdr, equirectangular); the
    /// built-in sky when omitted.
    pub map: Option<PathBuf>,
    #[command(flatten)]
    pub cut: CutArgs,
    #[command(flatten)]
    pub env: EnvArgs,
    /// The lights as JSON.
    #[arg(short = 'o', long, default_value = "lights.json")]
    pub output: PathBuf,
    /// Also write the lights as a glTF file (KHR_lights_punctual).
    #[arg(long, value_name = "FILE")]
    pub gltf: Option<PathBuf>,
    /// The map with the regions and lights drawn over it (PNG).
    #[arg(long, value_name = "PNG", default_value = "regions.png")]
    pub preview: PathBuf,
    /// Do not write the preview.
    #[arg(long)]
    pub no_preview: bool,
    /// Exposure of the preview in stops (default: the map's median at mid-grey).
    #[arg(long, allow_negative_numbers = true)]
    pub exposure: Option<f32>,
    /// Write timings and counts as JSON.
    #[arg(long, value_name = "FILE")]
    pub stats: Option<PathBuf>,
}

/// The viewer's sizes: textures are limited to 8192 on a side.
fn parse_view_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = crate::render::parse_size(s)?;
    if w > 8192 || h > 8192 {
        return Err(format!(
            "{w}x{h}: the viewer renders at most 8192 on a side"
        ));
    }
    Ok((w, h))
}

/// Parse the process's arguments and run the command.
pub fn run() -> Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::Lights(args) => lights(&args),
        Command::Render(args) => crate::render::render(&args),
        Command::Compare(args) => crate::compare::compare(&args),
        Command::View(args) => crate::viewer::run(crate::viewer::ViewerOptions {
            scene: args.scene,
            env: args.env,
            adapter: args.adapter,
            prefer_cpu: false,
            size: Some(args.size),
        }),
    }
}

/// Load a map, or generate the built-in sky; print its warnings once.
pub fn load_map(path: Option<&Path>) -> Result<EnvMap> {
    let map = match path {
        Some(p) => EnvMap::load(p)?,
        None => default_sky(DEFAULT_SKY_WIDTH),
    };
    for w in &map.warnings {
        eprintln!("warning: {}: {w}", map.name);
    }
    Ok(map)
}

/// Where a path will point once written: its folder made absolute.
fn resolved(path: &Path) -> Option<PathBuf> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .map_or_else(std::env::current_dir, std::fs::canonicalize)
        .ok()?;
    Some(dir.join(path.file_name()?))
}

/// Refuse outputs that would overwrite an input (a map, a scene or a file
/// the scene refers to) or each other.
pub fn check_outputs(outputs: &[&Path], inputs: &[PathBuf]) -> Result<()> {
    let inputs: Vec<PathBuf> = inputs
        .iter()
        .filter_map(|p| std::fs::canonicalize(p).ok())
        .collect();
    let mut seen: Vec<(PathBuf, &Path)> = Vec::new();
    for output in outputs {
        let Some(out) = resolved(output) else {
            continue;
        };
        if inputs.contains(&out) {
            bail!(
                "{}: refusing to overwrite an input file with an output; choose another output path",
                output.display()
            );
        }
        if let Some((_, other)) = seen.iter().find(|(p, _)| *p == out) {
            bail!(
                "{}: given for two outputs ({} and {}); choose different paths",
                output.display(),
                other.display(),
                output.display()
            );
        }
        seen.push((out, output));
    }
    Ok(())
}

fn lights(args: &LightsArgs) -> Result<()> {
    let start = Instant::now();
    let transform = args.env.transform()?;
    let inputs: Vec<PathBuf> = args.map.iter().cloned().collect();
    let mut outputs: Vec<&Path> = vec![&args.output];
    outputs.extend(args.gltf.as_deref());
    if !args.no_preview {
        outputs.push(&args.preview);
    }
    outputs.extend(args.stats.as_deref());
    check_outputs(&outputs, &inputs)?;

    let t = Instant::now();
    let map = load_map(args.map.as_deref())?;
    let load_ms = ms(t);

    let t = Instant::now();
    let set = args.cut.cut(&map, &transform)?;
    let cut_ms = ms(t);

    set.write_json(&args.output)?;
    if let Some(g) = &args.gltf {
        set.write_gltf(g)?;
    }
    if !args.no_preview {
        regions_figure(&map, &set, args.exposure).write_png(&args.preview, 0.0)?;
    }
    let total_ms = ms(start);
    if let Some(path) = &args.stats {
        let stats = serde_json::json!({
            "mode": "median-cut",
            "method": set.method,
            "placement": set.placement,
            "lights": set.lights.len(),
            "map": { "path": map.name, "width": map.width(), "height": map.height() },
            "ms": { "load_map": load_ms, "median_cut": cut_ms, "total": total_ms },
        });
        write_json(path, &stats)?;
    }

    // A short summary for people.
    let total = set.map.integral;
    let total_y = luminance_f64(total);
    let brightest = set
        .lights
        .iter()
        .map(|l| luminance_f64(l.irradiance))
        .fold(0.0, f64::max);
    println!(
        "{}: {}x{}, cut into {} lights ({}, {}) in {:.1} ms",
        map.name,
        map.width(),
        map.height(),
        set.lights.len(),
        set.method,
        set.placement.name(),
        cut_ms
    );
    println!(
        "  map irradiance (sum of L dOmega): RGB [{:.4}, {:.4}, {:.4}], luminance {:.4}",
        total[0], total[1], total[2], total_y
    );
    if total_y > 0.0 {
        println!(
            "  brightest light carries {:.1} % of the luminous energy",
            100.0 * brightest / total_y
        );
    }
    let mut wrote = vec![args.output.display().to_string()];
    wrote.extend(args.gltf.iter().map(|g| g.display().to_string()));
    if !args.no_preview {
        wrote.push(args.preview.display().to_string());
    }
    println!("  wrote {}", wrote.join(", "));
    Ok(())
}

pub fn ms(since: Instant) -> f64 {
    since.elapsed().as_secs_f64() * 1e3
}

pub fn write_json(path: &Path, value: &serde_json::Value) -> Result<()> {
    let text = serde_json::to_string_pretty(value)? + "\n";
    std::fs::write(path, text).with_context(|| format!("{}: cannot write", path.display()))
}
