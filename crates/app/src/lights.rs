//! `mediancut lights`: a map cut into directional lights, written as JSON
//! (and glTF), with the regions figure and a summary for people.

use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::{Args, ValueEnum};
use mediancut_core::color::luminance_f64;
use mediancut_core::lights::{
    Ambient, EngineRig, LightSet, SunLight, SunOptions, find_sun, regions_figure, split_sun,
};
use mediancut_core::sh::Sh9;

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
    /// Also write a Python script that builds the rig in Blender: Sun
    /// lamps, and with --sun the World lit by the residual (.py).
    #[arg(long, value_name = "FILE")]
    pub blender: Option<PathBuf>,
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
    /// The engine rig: the sun as one directional light (direction,
    /// irradiance, angular diameter), the map without it written to
    /// --residual, and the ambient light as nine spherical-harmonic
    /// coefficients, all in lights.json; a map without a sun says so.
    #[arg(long, conflicts_with = "split_sun")]
    pub sun: bool,
    /// With --sun: a texel may be part of the sun when its luminance is at
    /// least this many times the map's median.
    #[arg(long, value_name = "RATIO", default_value_t = SunOptions::default().threshold, requires = "sun")]
    pub sun_threshold: f64,
    /// With --split-sun or --sun: the residual map (OpenEXR).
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
    let rigs = [
        &args.gltf,
        &args.usd,
        &args.mitsuba,
        &args.pbrt,
        &args.blender,
    ];
    outputs.extend(rigs.iter().filter_map(|r| r.as_deref()));
    if !args.no_preview {
        outputs.push(&args.preview);
    }
    outputs.extend(args.stats.as_deref());
    if args.split_sun || args.sun {
        outputs.push(&args.residual);
    }
    check_outputs(&outputs, &inputs)?;
    if !(args.sun_threshold.is_finite() && args.sun_threshold > 1.0) {
        return Err(crate::error::usage(format!(
            "--sun-threshold must be a ratio above 1 (got {})",
            args.sun_threshold
        )));
    }
    if args.sun_lights == Some(0) {
        return Err(crate::error::usage("--sun-lights must be at least 1"));
    }
    check_exposure(args.exposure)?;
    if !args.no_preview {
        ToneMappedFormat::of(&args.preview)?;
    }

    let (map, load_ms) = timed(|| load_map(args.map.as_deref()));
    let map = map?;
    let mut no_sun = None;
    let (set, cut_ms) = timed(|| -> Result<_> {
        if args.sun {
            let (set, why) = engine_rig(args, &map, &transform)?;
            no_sun = why;
            return Ok(set);
        }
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
    // Each rig names the residual from where the rig itself is.
    let beside = |rig: &Path| {
        let mut set = set.clone();
        if let Some(engine) = &mut set.engine {
            engine.ambient.residual = residual_reference(&args.residual, rig);
        }
        set
    };
    if let Some(p) = &args.gltf {
        beside(p).write_gltf(p)?;
    }
    if let Some(p) = &args.usd {
        beside(p).write_usda(p)?;
    }
    if let Some(p) = &args.mitsuba {
        beside(p).write_mitsuba(p)?;
    }
    if let Some(p) = &args.pbrt {
        beside(p).write_pbrt(p)?;
    }
    if let Some(p) = &args.blender {
        beside(p).write_blender(p)?;
    }
    if !args.no_preview {
        regions_figure(&map, &set, args.exposure).write_tone_mapped_as_named(&args.preview, 0.0)?;
    }
    let total_ms = ms(start);
    if let Some(path) = &args.stats {
        let stats = serde_json::json!({
            "mode": if args.sun { "sun" } else { "median-cut" },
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
    if args.sun {
        println!(
            "{}: {}x{}, the engine rig (one sun, SH9 ambient) in {:.1} ms",
            map.name,
            map.width(),
            map.height(),
            cut_ms
        );
    } else {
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
    }
    println!(
        "  map irradiance (sum of L dOmega): RGB [{:.4}, {:.4}, {:.4}], luminance {:.4}",
        total[0], total[1], total[2], total_y
    );
    if total_y > 0.0 && !args.sun {
        println!(
            "  brightest light carries {:.1} % of the luminous energy",
            100.0 * brightest / total_y
        );
    }
    if args.sun {
        match set.engine.as_ref().and_then(|e| e.sun.as_ref()) {
            Some(sun) => println!(
                "  sun toward [{:.4}, {:.4}, {:.4}], {:.2} degrees across{}, irradiance RGB [{:.4}, {:.4}, {:.4}] ({:.1} % of the light); the rest of the map is {}",
                sun.direction[0],
                sun.direction[1],
                sun.direction[2],
                sun.angle_deg,
                if sun.resolved {
                    ""
                } else {
                    " at most (no wider than a texel)"
                },
                sun.irradiance[0],
                sun.irradiance[1],
                sun.irradiance[2],
                100.0 * sun.share,
                args.residual.display()
            ),
            None => println!(
                "  no sun: {}; the ambient is the whole map ({})",
                no_sun.as_deref().unwrap_or("none found"),
                args.residual.display()
            ),
        }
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
    if args.split_sun || args.sun {
        wrote.push(args.residual.display().to_string());
    }
    println!("  wrote {}", wrote.join(", "));
    Ok(())
}

/// `lights --sun`: the sun as the one light, the residual written, and the
/// ambient's spherical harmonics; with the reason when there is no sun.
fn engine_rig(
    args: &LightsArgs,
    map: &mediancut_core::EnvMap,
    transform: &mediancut_core::EnvTransform,
) -> Result<(LightSet, Option<String>)> {
    let options = SunOptions {
        threshold: args.sun_threshold,
        ..SunOptions::default()
    };
    let found =
        find_sun(map, transform, &options).map_err(|error| crate::error::AppError::Sun {
            map: map.name.clone(),
            error,
        })?;
    mediancut_core::image::Image::from_env_map(&found.residual).write_exr(&args.residual)?;
    let residual_sh = Sh9::of_map(&found.residual, transform);
    let map_sh = Sh9::of_map(map, transform);
    let sun = found.sun.as_ref().map(|s| SunLight {
        direction: s.direction,
        irradiance: s.irradiance,
        angle_deg: s.angle_deg,
        illuminance: luminance_f64(s.irradiance),
        resolved: s.resolved,
        share: s.share,
        texels: s.texels,
    });
    let lights = found
        .sun
        .iter()
        .map(|s| mediancut_core::DirectionalLight {
            direction: s.direction,
            uv: s.uv,
            irradiance: s.irradiance,
            region: s.region,
            angle_deg: s.angle_deg,
        })
        .collect();
    let set = LightSet {
        map: mediancut_core::lights::MapInfo {
            path: map.name.clone(),
            width: map.width(),
            height: map.height(),
            integral: map.integral().map(|c| c * transform.scale as f64),
        },
        method: args.cut.method,
        placement: args.cut.place,
        lights,
        engine: Some(EngineRig {
            sun,
            ambient: Ambient {
                residual: residual_reference(&args.residual, &args.output),
                sh9_radiance: residual_sh.0,
                sh9_irradiance: residual_sh.irradiance().0,
                map_sh9_radiance: map_sh.0,
                map_sh9_irradiance: map_sh.irradiance().0,
                sh9_basis: mediancut_core::sh::BASIS_NOTE.into(),
                rotate_deg: transform.rotate_deg as f64,
                scale: transform.scale as f64,
            },
        }),
    };
    Ok((set, found.no_sun))
}

/// The residual as a file beside it names it: its file name when the two
/// sit in one folder, else its absolute path (as given when that fails).
fn residual_reference(residual: &Path, file: &Path) -> String {
    let parent = |p: &Path| p.parent().map(Path::to_path_buf).unwrap_or_default();
    if parent(residual) == parent(file)
        && let Some(name) = residual.file_name()
    {
        return name.to_string_lossy().into_owned();
    }
    std::path::absolute(residual)
        .unwrap_or_else(|_| residual.to_owned())
        .display()
        .to_string()
}
