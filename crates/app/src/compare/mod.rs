//! `mediancut compare`: the median cut study as one command. It renders a
//! converged environment-lit reference (or reuses one whose settings
//! match), then every configuration of lights and samples, and writes a
//! report: `index.html` (tables, image grid, error heat maps, an error
//! against time plot, the map's regions per method) and `summary.json`.
//!
//! Every finished render is kept with its settings (`runs/ID.json` beside
//! `runs/ID.exr`), so an interrupted study resumes where it stopped.
//!
//! `args` holds the command line, [`jobs`] lays out and records the configurations, [`metrics`] measures
//! them, [`report`] writes the page.
//!
//! Errors are against the reference, on linear radiance: RMSE over all
//! pixels and RGB channels; relative MSE, the mean of `(x - r)^2 / (r^2 +
//! 0.01)`; and the mean absolute difference of the tone-mapped 8-bit images
//! (divided by 255).

mod args;
mod jobs;
mod metrics;
mod report;

pub use args::{CompareArgs, McSpp};
pub use metrics::{Errors, REL_MSE_EPSILON, errors, heat_map, noise_floor};

use crate::engine::EngineInputs;
use jobs::{ImageSettings, JobKind, RunRecord, plan_jobs, read_json, read_sized_exr, settings_for};
use mediancut_core::lights::SunOptions;
use mediancut_gpu::pack::engine::CUBE_SIZE;
use report::{plot_svg, report_html};

use std::time::Instant;

use mediancut_core::image::Image;
use mediancut_core::lights::{CutOptions, regions_figure};
use mediancut_core::partition::Method;
use mediancut_gpu::{Mode, RenderSettings, Renderer};
use serde_json::json;

use crate::error::{Result, io, usage};
use crate::inputs::{LightsPerSample, cut, ms, write_json, write_text};
use crate::prepared::{Inputs, Prepared};

/// Run `mediancut compare`.
pub fn compare(args: &CompareArgs) -> Result<()> {
    let start = Instant::now();
    let transform = args.env_args.transform()?;
    args.look.check()?;
    if args.lights.is_empty() && args.spp.is_empty() {
        return Err(usage("nothing to compare: give --lights or --spp"));
    }
    if args.lights.contains(&0)
        || args.spp.contains(&0)
        || args.mc_spp == McSpp::Fixed(0)
        || args.reference_spp == 0
    {
        return Err(usage(
            "--lights, --spp, --mc-spp and --reference-spp must all be at least 1",
        ));
    }
    if args.mc_spp == McSpp::Matched && args.lights_per_sample.contains(&LightsPerSample::All) {
        return Err(usage(
            "--mc-spp matched gives each light a sample of its own: use it with --lights-per-sample interleaved (with all, n lights at n samples is n^2 shadow rays a pixel)",
        ));
    }
    for input in [args.scene.as_deref(), args.env.as_deref()]
        .into_iter()
        .flatten()
    {
        if let (Ok(a), Ok(b)) = (
            std::fs::canonicalize(input),
            std::fs::canonicalize(&args.output),
        ) && a.starts_with(&b)
        {
            return Err(usage(format!(
                "{}: the report folder must not contain the inputs",
                args.output.display()
            )));
        }
    }
    let runs_dir = args.output.join("runs");
    std::fs::create_dir_all(&runs_dir)
        .map_err(io(&args.output, "cannot create the report folder"))?;

    let inputs = Inputs::load(
        args.scene.as_deref(),
        args.look.clay,
        args.env.as_deref(),
        &args.memory.budgets(),
    )?;
    // Each lighting's kernel is built when its first render begins (a job's
    // before its timer starts), so a report that reuses its runs builds none.
    let mut prepared = Prepared::new(inputs, &args.view, args.size, &args.gpu, &[])?;
    let (map, sampler) = (&prepared.inputs.map, &prepared.inputs.sampler);
    let (camera, tracer) = (prepared.camera, prepared.tracer);
    let renderer = &mut prepared.renderer;
    let env_table_ms = prepared.input_times.env_table;
    let (width, height) = args.size;
    let base_settings = ImageSettings {
        scene: args
            .scene
            .as_ref()
            .map_or("built-in scene".into(), |p| p.display().to_string()),
        map: map.name.clone(),
        width,
        height,
        camera,
        env_rotate_deg: transform.rotate_deg,
        env_scale: transform.scale,
        clay: args.look.clay,
        mode: String::new(),
        method: None,
        placement: None,
        lights: None,
        lights_per_sample: None,
        mis: false,
        specular_from_map: false,
        control_variate: false,
        spp: 0,
        seed: args.gpu.seed,
        camera_rays: args.gpu.camera_rays.choice().name().into(),
        version: env!("CARGO_PKG_VERSION").into(),
    };

    let adapter = prepared.context.adapter_name();

    let jobs = plan_jobs(args);

    let bar = indicatif::ProgressBar::new(jobs.len() as u64 + 1);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{msg:40} [{bar:30}] {pos}/{len} {elapsed} (eta {eta})",
        )
        .expect("valid template")
        .progress_chars("=> "),
    );

    // The reference: environment lighting with many samples, an independent seed.
    let reference_settings = ImageSettings {
        mode: "environment".into(),
        spp: args.reference_spp,
        // The ground truth combines map and BRDF samples, unless --no-mis.
        mis: !args.no_mis,
        seed: args.gpu.seed ^ 0x9e37_79b9,
        ..base_settings.clone()
    };
    let ref_exr = args.output.join("ref.exr");
    let ref_json = args.output.join("ref.json");
    let previous_reference = (read_json::<ImageSettings>(&ref_json).as_ref()
        == Some(&reference_settings))
    .then(|| read_sized_exr(&ref_exr, width, height))
    .flatten();
    let reused_reference = previous_reference.is_some();
    let noise_json = args.output.join("ref-noise.json");
    let (reference, noise) = match previous_reference {
        Some(image) => (image, read_json::<serde_json::Value>(&noise_json)),
        None => {
            prepare_kernel(renderer, Mode::Environment, &bar)?;
            bar.set_message(format!("reference, {} spp", args.reference_spp));
            let _ = std::fs::remove_file(&ref_json);
            // Two independent halves: their mean is the reference, their
            // difference measures its own noise (the floor of every error).
            let halves = [
                args.reference_spp / 2,
                args.reference_spp - args.reference_spp / 2,
            ];
            let mut images = Vec::new();
            for (k, &spp) in halves.iter().enumerate().filter(|(_, s)| **s > 0) {
                let half = ImageSettings {
                    seed: reference_settings.seed ^ (k as u32).wrapping_mul(0x5bd1_e995),
                    ..reference_settings.clone()
                };
                renderer.begin(settings_for(&half, Mode::Environment, transform, 0))?;
                renderer.render(spp, &mut |_, _| bar.tick())?;
                images.push((renderer.read()?.image, spp));
            }
            let reference = weighted_mean(&images);
            reference.write_exr(&ref_exr)?;
            let noise = (images.len() == 2).then(|| {
                let (all, objects) = noise_floor(&images[0].0, &images[1].0, &reference);
                json!({ "rmse": all, "rmse_objects": objects })
            });
            match &noise {
                Some(n) => write_json(&noise_json, n)?,
                None => {
                    let _ = std::fs::remove_file(&noise_json);
                }
            }
            write_json(&ref_json, &json!(reference_settings))?;
            (Image::read_exr(&ref_exr)?, noise)
        }
    };
    // One exposure for every picture of the report: the one given, else
    // the reference's automatic one.
    let exposure = args.look.exposure_for(&reference);
    reference.write_png(&args.output.join("ref.png"), exposure)?;
    bar.inc(1);

    let mut records = Vec::new();
    let mut engine_uploaded = false;
    for job in &jobs {
        bar.set_message(job.id.clone());
        let settings = ImageSettings {
            mode: job.mode().name().into(),
            method: job.method().map(|m| m.name().into()),
            placement: job.placement().map(|p| p.name().into()),
            lights: job.lights(),
            lights_per_sample: job.lights_per_sample(),
            mis: job.mis(),
            specular_from_map: job.specular_from_map(),
            control_variate: job.control_variate(),
            spp: job.spp,
            ..base_settings.clone()
        };
        let exr = runs_dir.join(format!("{}.exr", job.id));
        let record_path = runs_dir.join(format!("{}.json", job.id));
        let previous = read_json::<RunRecord>(&record_path)
            .filter(|r| r.settings == settings)
            .and_then(|r| Some((r, read_sized_exr(&exr, width, height)?)));
        // Metrics and pictures always come from the saved EXR.
        let (record, image, reused) = match previous {
            Some((r, image)) => (r, image, true),
            None => {
                // The record is written last: a render interrupted before it is redone.
                let _ = std::fs::remove_file(&record_path);
                // The driver's compilation stays out of the job's times.
                prepare_kernel(renderer, job.mode(), &bar)?;
                bar.set_message(job.id.clone());
                let t = Instant::now();
                let (lights_used, preprocess_ms) = match job.kind {
                    JobKind::MedianCut { cut: options, .. } => {
                        renderer.upload_lights(&cut(map, &transform, &options)?)?;
                        (renderer.light_count(), ms(t))
                    }
                    JobKind::Stratified { cut: options, .. } => {
                        let set = cut(map, &transform, &options)?;
                        renderer.upload_strata(&set, map, sampler)?;
                        (renderer.light_count(), ms(t))
                    }
                    JobKind::Environment { .. } => (0, env_table_ms),
                    JobKind::Engine => {
                        // One rig for every engine job: the sun, SH9, the cube.
                        if !engine_uploaded {
                            EngineInputs::new(map, &transform, &SunOptions::default())?
                                .upload(renderer, CUBE_SIZE)?;
                            engine_uploaded = true;
                        }
                        (0, ms(t))
                    }
                };
                let t = Instant::now();
                renderer.begin(RenderSettings {
                    specular_from_map: job.specular_from_map(),
                    ..settings_for(&settings, job.mode(), transform, lights_used)
                })?;
                renderer.render(job.spp, &mut |_, _| bar.tick())?;
                let out = renderer.read()?;
                let render_ms = ms(t);
                out.image.write_exr(&exr)?;
                let record = RunRecord {
                    settings: settings.clone(),
                    preprocess_ms,
                    render_ms,
                    primary_rays: out.primary_rays,
                    shadow_rays: out.shadow_rays,
                    lights_used,
                };
                write_json(&record_path, &json!(record))?;
                (record, Image::read_exr(&exr)?, false)
            }
        };
        image.write_png(&runs_dir.join(format!("{}.png", job.id)), exposure)?;
        heat_map(&image, &reference)
            .write_png(&runs_dir.join(format!("{}-error.png", job.id)), 0.0)?;
        let e = errors(&image, &reference, exposure);
        records.push((job.clone(), record, e, reused));
        bar.inc(1);
    }
    bar.finish_and_clear();

    // Figures of the map: each method's regions at each light count, and
    // each stratified method's at each region count.
    let mut figures = Vec::new();
    let placement = args.place.first().copied().unwrap_or_default();
    let figures_dir = args.output.join("figures");
    std::fs::create_dir_all(&figures_dir).map_err(io(&figures_dir, "cannot create"))?;
    let mut cuts: Vec<(Method, usize)> = Vec::new();
    let mc_cuts = args
        .methods
        .iter()
        .flat_map(|&m| args.lights.iter().map(move |&n| (m, n)));
    let strata_cuts =
        (args.strata_methods.iter()).flat_map(|&m| args.strata.iter().map(move |&n| (m, n)));
    for pair in mc_cuts.chain(strata_cuts) {
        if !cuts.contains(&pair) {
            cuts.push(pair);
        }
    }
    for (method, n) in cuts {
        let set = cut(
            map,
            &transform,
            &CutOptions {
                lights: n,
                placement,
                method,
            },
        )?;
        let name = format!("figures/{}-{n}.png", method.name());
        regions_figure(map, &set, None).write_png(&args.output.join(&name), 0.0)?;
        figures.push((method, n, name));
    }

    let runs: Vec<serde_json::Value> = records
        .iter()
        .map(|(job, r, e, reused)| {
            json!({
                "id": job.id,
                "mode": job.mode().name(),
                "method": job.method().map(|m| m.name()),
                "placement": job.placement().map(|p| p.name()),
                "lights": job.lights(),
                "lights_per_sample": job.lights_per_sample().map(|l| l.name()),
                "mis": job.mis(),
                "control_variate": (job.mode() == Mode::Stratified).then(|| job.control_variate()),
                "specular": (job.mode() == Mode::MedianCut).then(|| if job.specular_from_map() { "environment" } else { "lights" }),
                "lights_used": r.lights_used,
                "spp": job.spp,
                "ms": { "preprocess": r.preprocess_ms, "render": r.render_ms, "total": r.preprocess_ms + r.render_ms },
                "rays": { "primary": r.primary_rays, "shadow": r.shadow_rays },
                "rmse": e.rmse,
                "rel_mse": e.rel_mse,
                "rmse_objects": e.rmse_objects,
                "rel_mse_objects": e.rel_mse_objects,
                "mae_tonemapped": e.mae_tonemapped,
                "exr": format!("runs/{}.exr", job.id),
                "png": format!("runs/{}.png", job.id),
                "error_png": format!("runs/{}-error.png", job.id),
                "reused": reused,
            })
        })
        .collect();
    let summary = json!({
        "adapter": adapter,
        "tracer": tracer.name(),
        "scene": base_settings.scene,
        "map": map.name,
        "width": width,
        "height": height,
        "camera": camera,
        "rel_mse_epsilon": REL_MSE_EPSILON,
        "exposure": exposure,
        "reference": {
            "spp": args.reference_spp,
            "exr": "ref.exr",
            "reused": reused_reference,
            // Its own noise: RMSE no configuration can go below.
            "noise_rmse": noise.as_ref().map(|n| n["rmse"].clone()),
            "noise_rmse_objects": noise.as_ref().map(|n| n["rmse_objects"].clone()),
        },
        "runs": runs,
        "ms": { "total": ms(start) },
    });
    write_json(&args.output.join("summary.json"), &summary)?;
    let plot = args.output.join("error-vs-time.svg");
    write_text(&plot, &plot_svg(&records))?;
    let page = args.output.join("index.html");
    write_text(&page, &report_html(&summary, &records, &figures))?;
    println!(
        "{} configurations ({} reused), reference {} spp ({}); report in {}",
        records.len(),
        records.iter().filter(|r| r.3).count(),
        args.reference_spp,
        if reused_reference {
            "reused"
        } else {
            "rendered"
        },
        args.output.join("index.html").display()
    );
    Ok(())
}

/// The per-pixel mean of images, weighted by their samples.
fn weighted_mean(images: &[(Image, u32)]) -> Image {
    let total: u32 = images.iter().map(|(_, n)| n).sum();
    let (first, _) = &images[0];
    let pixels = (0..first.pixels().len())
        .map(|i| {
            let mut p = [0.0f32; 4];
            for (image, n) in images {
                for c in 0..4 {
                    p[c] += image.pixels()[i][c] * *n as f32;
                }
            }
            p.map(|v| v / total as f32)
        })
        .collect();
    Image::from_pixels(first.width(), first.height(), pixels)
}

/// Build `mode`'s kernel ([`Renderer::prepare`]), saying so on the bar
/// while it is built the first time: lavapipe's first compilation of a
/// kernel takes half a minute, which the bar would otherwise spend on the
/// job's name without moving.
fn prepare_kernel(renderer: &mut Renderer, mode: Mode, bar: &indicatif::ProgressBar) -> Result<()> {
    if !renderer.is_prepared(mode) {
        bar.set_message(format!("compiling the {} kernel", mode.name()));
    }
    Ok(renderer.prepare(mode)?)
}
