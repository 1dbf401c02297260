//! `mediancut lights`: a map cut into directional lights, written as JSON
//! (and glTF), with the regions figure and a summary for people.

use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::{Args, ValueEnum};
use mediancut_core::color::luminance_f64;
use mediancut_core::lights::{
    Ambient, EngineRig, LightSet, SunLight, SunOptions, find_sun, regions_figure, split_sun,
};
use mediancut_core::partition::Method;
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
    /// With --sun: a patch measured wider than this (degrees) is no sun
    /// (a softbox, a window, a lit cloud).
    #[arg(long, value_name = "DEGREES", default_value_t = SunOptions::default().max_angle_deg, requires = "sun")]
    pub sun_max_angle: f64,
    /// With --sun and --gltf: the face size of the prefiltered cube map the
    /// glTF's `EXT_lights_image_based` light gets (a power of two, 4 to
    /// 1024), computed on the GPU.
    #[arg(long, value_name = "TEXELS", default_value_t = mediancut_gpu::pack::engine::CUBE_SIZE, requires = "sun")]
    pub cube_size: u32,
    /// The GPU adapter for the cube map (a substring of its name).
    #[arg(long, value_name = "NAME")]
    pub adapter: Option<String>,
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
    if !(args.sun_max_angle.is_finite() && args.sun_max_angle > 0.0) {
        return Err(crate::error::usage(format!(
            "--sun-max-angle must be a positive number of degrees (got {})",
            args.sun_max_angle
        )));
    }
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
    let (mut no_sun, mut residual) = (None, None);
    let (set, cut_ms) = timed(|| -> Result<_> {
        if args.sun {
            let (set, why, rest) = engine_rig(args, &map, &transform)?;
            (no_sun, residual) = (why, Some(rest));
            return Ok(set);
        }
        if !args.split_sun {
            return args.cut.cut(&map, &transform, Method::default());
        }
        let split = split_sun(
            &map,
            &transform,
            &args.cut.options(Method::default()),
            args.sun_lights,
        )
        .map_err(|error| crate::error::AppError::Cut {
            map: map.name.clone(),
            error,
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
        match (&set.engine, &residual) {
            (Some(engine), Some(rest)) => {
                write_gltf_ibl(args, &beside(p), engine, rest, &transform, p)?
            }
            _ => beside(p).write_gltf(p)?,
        }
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
) -> Result<(LightSet, Option<String>, mediancut_core::EnvMap)> {
    let options = SunOptions {
        threshold: args.sun_threshold,
        max_angle_deg: args.sun_max_angle,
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
        method: args.cut.method(Method::default()),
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
    Ok((set, found.no_sun, found.residual))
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

/// The engine rig as glTF: the sun as a `KHR_lights_punctual` directional
/// light and the ambient as an `EXT_lights_image_based` light: the SH9
/// irradiance of the residual in the map's own frame, and the residual
/// prefiltered into a cube map on the GPU (engine mode's, `--cube-size`),
/// each face of each mip an RGBD PNG beside the glTF (mirrored left to
/// right, as the extension asks), the environment turned by `rotation`
/// (--env-rotate about +Y) and scaled by `intensity`.
fn write_gltf_ibl(
    args: &LightsArgs,
    set: &LightSet,
    engine: &EngineRig,
    residual: &mediancut_core::EnvMap,
    transform: &mediancut_core::EnvTransform,
    path: &Path,
) -> Result<()> {
    use mediancut_core::envmap::EnvTransform;
    use mediancut_gpu::pack::{EngineRig as GpuRig, EngineSun};
    // The map's own frame and units: the glTF light turns and scales them.
    let sh = Sh9::of_map(residual, &EnvTransform::default()).irradiance();
    let context = mediancut_gpu::GpuContext::new(args.adapter.as_deref())?;
    let mut renderer = mediancut_gpu::Renderer::new(
        &context.device,
        &context.queue,
        &context.lost,
        mediancut_gpu::Tracer::Bvh,
    )?;
    renderer.upload_engine(&GpuRig {
        sun: engine.sun.as_ref().map(|s| EngineSun {
            direction: s.direction,
            irradiance: s.irradiance,
            angle_deg: s.angle_deg,
        }),
        sh9_irradiance: sh.0,
        residual,
        cube_size: args.cube_size,
    })?;
    let (layout, cube) = renderer.engine_cube()?;
    // RGBD reaches 255: divide by what brings the brightest texel there,
    // and give it back in the light's intensity.
    let peak = cube
        .iter()
        .flat_map(|t| t.iter().copied())
        .fold(0.0f32, f32::max);
    let divisor = (peak / 255.0).max(1.0);
    let stem = path
        .file_stem()
        .map_or("rig".into(), |s| s.to_string_lossy().into_owned());
    let folder = path.parent().unwrap_or(Path::new(""));
    let faces = ["px", "nx", "py", "ny", "pz", "nz"];
    let mut images = Vec::new();
    let mut mips = Vec::new();
    for mip in 0..layout.mips {
        let n = layout.side(mip) as usize;
        let base = layout.offset(mip) as usize;
        let mut indices = Vec::new();
        for (f, face) in faces.iter().enumerate() {
            let texels = &cube[base + f * n * n..base + (f + 1) * n * n];
            let mirrored: Vec<[f32; 3]> = (0..n * n)
                .map(|i| {
                    let (x, y) = (i % n, i / n);
                    texels[y * n + (n - 1 - x)].map(|c| c / divisor)
                })
                .collect();
            let name = format!("{stem}-specular-{mip}-{face}.png");
            let file = folder.join(&name);
            let bytes = mediancut_core::image::encode_rgbd_png(n as u32, n as u32, &mirrored)
                .map_err(|message| mediancut_core::image::ImageError::WritePng {
                    path: file.clone(),
                    message,
                })?;
            let error = |e: std::io::Error| mediancut_core::image::ImageError::WritePng {
                path: file.clone(),
                message: e.to_string(),
            };
            mediancut_core::files::write_atomically(
                &file,
                |tmp| std::fs::write(tmp, &bytes).map_err(error),
                error,
            )?;
            indices.push(images.len());
            images.push(serde_json::json!({ "uri": name, "mimeType": "image/png" }));
        }
        mips.push(indices);
    }
    let half = (0.5 * transform.rotate_deg as f64).to_radians();
    let coefficients: Vec<[f64; 3]> = sh.0.iter().map(|c| c.map(|v| v / divisor as f64)).collect();
    let mut gltf = set.to_gltf();
    gltf["images"] = serde_json::json!(images);
    let mut used = gltf["extensionsUsed"]
        .as_array()
        .cloned()
        .unwrap_or_default();
    used.push("EXT_lights_image_based".into());
    gltf["extensionsUsed"] = used.into();
    gltf["extensions"]["EXT_lights_image_based"] = serde_json::json!({
        "lights": [{
            "name": "the map without its sun",
            "intensity": transform.scale as f64 * divisor as f64,
            "rotation": [0.0, half.sin(), 0.0, half.cos()],
            "irradianceCoefficients": coefficients,
            "specularImageSize": layout.size,
            "specularImages": mips,
            "extras": {
                "sh9_basis": mediancut_core::sh::BASIS_NOTE,
                "cube": "split-sum GGX prefiltered (Karis 2013), mip m at roughness m / (mips - 1); OpenGL face order and orientation; RGBD PNG, linear, rgb / alpha",
                "residual": engine.ambient.residual,
            },
        }]
    });
    gltf["scenes"][0]["extensions"] =
        serde_json::json!({ "EXT_lights_image_based": { "light": 0 } });
    let text = serde_json::to_string_pretty(&gltf).expect("glTF JSON serialises") + "\n";
    let error = |e: std::io::Error| mediancut_core::lights::LightsError::Write {
        path: path.to_owned(),
        error: e,
    };
    mediancut_core::files::write_atomically(
        path,
        |tmp| std::fs::write(tmp, &text).map_err(error),
        error,
    )?;
    Ok(())
}
