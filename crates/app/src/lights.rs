//! `mediancut lights`: a map cut into directional lights, written as JSON
//! (and glTF), with the regions figure and a summary for people.

use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::Args;
use mediancut_core::color::luminance_f64;
use mediancut_core::lights::regions_figure;

use crate::error::Result;
use mediancut_core::image::ToneMappedFormat;

use crate::inputs::{
    CutArgs, EnvArgs, check_exposure, check_outputs, load_map, ms, timed, write_json,
};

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

/// Run `mediancut lights`.
pub fn lights(args: &LightsArgs) -> Result<()> {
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
    check_exposure(args.exposure)?;
    if !args.no_preview {
        ToneMappedFormat::of(&args.preview)?;
    }

    let (map, load_ms) = timed(|| load_map(args.map.as_deref()));
    let map = map?;
    let (set, cut_ms) = timed(|| args.cut.cut(&map, &transform));
    let set = set?;

    set.write_json(&args.output)?;
    if let Some(g) = &args.gltf {
        set.write_gltf(g)?;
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
    let mut wrote = vec![args.output.display().to_string()];
    wrote.extend(args.gltf.iter().map(|g| g.display().to_string()));
    if !args.no_preview {
        wrote.push(args.preview.display().to_string());
    }
    println!("  wrote {}", wrote.join(", "));
    Ok(())
}
