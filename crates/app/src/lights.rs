//! `mediancut lights`: a map cut into directional lights, written as JSON
//! (and glTF), with the regions figure and a summary for people.

use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::{Args, ValueEnum};
use mediancut_core::color::luminance_f64;
use mediancut_core::lights::{regions_figure, split_sun};

use crate::error::Result;
use mediancut_core::image::ToneMappedFormat;

use crate::inputs::{
    CutArgs, EnvArgs, check_exposure, check_outputs, load_map, ms, timed, write_json,
};

/// How big each light is in the rigs written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum AngleArg {
    /// A point direction: angle 0.
    Point,
    /// The angular diameter of the cone with the region's solid angle.
    Region,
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
    /// Also write the lights as a glTF file (KHR_lights_punctual; sizes in the lights' extras).
    #[arg(long, value_name = "FILE")]
    pub gltf: Option<PathBuf>,
    /// Also write an OpenUSD layer: one UsdLuxDistantLight per light (.usda).
    #[arg(long, value_name = "FILE")]
    pub usd: Option<PathBuf>,
    /// Also write a Mitsuba 3 scene of `directional` emitters (.xml).
    #[arg(long, value_name = "FILE")]
    pub mitsuba: Option<PathBuf>,
    /// Also write pbrt-v4 `distant` light sources (.pbrt).
    #[arg(long, value_name = "FILE")]
    pub pbrt: Option<PathBuf>,
    /// Each light's size: its region's solid angle as a cone (region), or
    /// none (point); written where the format has a place for it.
    #[arg(long, value_enum, default_value = "region")]
    pub angle: AngleArg,
    /// Take the sun out of the map: the densest regions become the lights,
    /// and the map without them is written to --residual, so that residual
    /// map plus lights integrate to the original.
    #[arg(long)]
    pub split_sun: bool,
    /// With --split-sun: how many regions form the sun (default: those at
    /// least 10 times as dense as the median region).
    #[arg(long, value_name = "K", requires = "split_sun")]
    pub sun_lights: Option<usize>,
    /// With --split-sun: the residual map (OpenEXR).
    #[arg(long, value_name = "EXR", default_value = "residual.exr")]
    pub residual: PathBuf,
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

/// Run `mediancut lights`.
pub fn lights(args: &LightsArgs) -> Result<()> {
    let start = Instant::now();
    let transform = args.env.transform()?;
    let inputs: Vec<PathBuf> = args.map.iter().cloned().collect();
    let mut outputs: Vec<&Path> = vec![&args.output];
    let rigs = [&args.gltf, &args.usd, &args.mitsuba, &args.pbrt];
    outputs.extend(rigs.iter().filter_map(|r| r.as_deref()));
    if !args.no_preview {
        outputs.push(&args.preview);
    }
    outputs.extend(args.stats.as_deref());
    if args.split_sun {
        outputs.push(&args.residual);
    }
    check_outputs(&outputs, &inputs)?;
    if args.sun_lights == Some(0) {
        return Err(crate::error::usage("--sun-lights must be at least 1"));
    }
    check_exposure(args.exposure)?;
    if !args.no_preview {
        ToneMappedFormat::of(&args.preview)?;
    }

    let (map, load_ms) = timed(|| load_map(args.map.as_deref()));
    let map = map?;
    let (set, cut_ms) = timed(|| -> Result<_> {
        if !args.split_sun {
            return args.cut.cut(&map, &transform);
        }
        let split =
            split_sun(&map, &transform, &args.cut.options(), args.sun_lights).map_err(|error| {
                crate::error::AppError::Cut {
                    map: map.name.clone(),
                    error,
                }
            })?;
        mediancut_core::image::Image::from_env_map(&split.residual).write_exr(&args.residual)?;
        Ok(split.lights)
    });
    let set = match args.angle {
        AngleArg::Region => set?,
        AngleArg::Point => set?.as_points(),
    };

    set.write_json(&args.output)?;
    if let Some(p) = &args.gltf {
        set.write_gltf(p)?;
    }
    if let Some(p) = &args.usd {
        set.write_usda(p)?;
    }
    if let Some(p) = &args.mitsuba {
        set.write_mitsuba(p)?;
    }
    if let Some(p) = &args.pbrt {
        set.write_pbrt(p)?;
    }
    if !args.no_preview {
        regions_figure(&map, &set, args.exposure).write_tone_mapped_as_named(&args.preview, 0.0)?;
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
    if args.split_sun {
        println!(
            "  the sun taken out as the {} densest of {} regions; the rest of the map is {}",
            set.lights.len(),
            args.cut.lights,
            args.residual.display()
        );
    }
    let mut wrote = vec![args.output.display().to_string()];
    wrote.extend(
        rigs.iter()
            .filter_map(|r| r.as_ref())
            .map(|p| p.display().to_string()),
    );
    if !args.no_preview {
        wrote.push(args.preview.display().to_string());
    }
    if args.split_sun {
        wrote.push(args.residual.display().to_string());
    }
    println!("  wrote {}", wrote.join(", "));
    Ok(())
}
