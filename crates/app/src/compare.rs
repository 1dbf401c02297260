//! `mediancut compare`: the median cut study as one command. It renders a
//! converged environment-lit reference (or reuses one whose settings
//! match), then every configuration of lights and samples, and writes a
//! report: `index.html` (tables, image grid, error heat maps, an error
//! against time plot, the map's regions per method) and `summary.json`.
//!
//! Every finished render is kept with its settings (`runs/ID.json` beside
//! `runs/ID.exr`), so an interrupted study resumes where it stopped.
//!
//! Errors are against the reference, on linear radiance: RMSE over all
//! pixels and RGB channels; relative MSE, the mean of `(x - r)^2 / (r^2 +
//! 0.01)`; and the mean absolute difference of the tone-mapped 8-bit images
//! (divided by 255).

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::Args;
use mediancut_core::bvh::Bvh;
use mediancut_core::envmap::EnvSampler;
use mediancut_core::image::Image;
use mediancut_core::lights::{CutOptions, Placement, regions_figure};
use mediancut_core::partition::Method;
use mediancut_core::scene::Camera;
use mediancut_gpu::{GpuContext, Mode, RenderSettings, Renderer};
use serde::{Deserialize, Serialize};
use serde_json::json;

use crate::inputs::{
    CameraArgs, EnvArgs, LightsPerSample, LookArgs, cut, load_map, load_scene_as, ms, parse_size,
    write_json,
};

/// The epsilon of relative MSE.
pub const REL_MSE_EPSILON: f64 = 0.01;

#[derive(Debug, Args)]
pub struct CompareArgs {
    /// The scene (.gltf or .glb); the built-in scene when omitted.
    pub scene: Option<PathBuf>,
    /// The environment map; the built-in sky when omitted.
    #[arg(long)]
    pub env: Option<PathBuf>,
    /// Light counts for the median cut renders.
    #[arg(long, value_delimiter = ',', default_value = "4,16,64,256")]
    pub lights: Vec<usize>,
    /// Partition methods: median-cut, variance.
    #[arg(long, value_delimiter = ',', default_value = "median-cut,variance")]
    pub methods: Vec<Method>,
    /// Light placements: centroid, center, lum2.
    #[arg(long, value_delimiter = ',', default_value = "centroid")]
    pub place: Vec<Placement>,
    /// Samples per pixel of the environment renders.
    #[arg(long, value_delimiter = ',', default_value = "1,4,16,64")]
    pub spp: Vec<u32>,
    /// Samples per pixel of the median cut renders (antialiasing only).
    #[arg(long, default_value_t = 4)]
    pub mc_spp: u32,
    /// How median cut renders spread their lights over a pixel's samples:
    /// all (every light at every sample, the default here: the study's
    /// errors at a given spp), interleaved (each light once per pixel, far
    /// fewer shadow rays), or "all,interleaved" to compare them at equal time.
    #[arg(long, value_enum, value_delimiter = ',', default_value = "all")]
    pub lights_per_sample: Vec<LightsPerSample>,
    /// Samples per pixel of the environment-lit reference.
    #[arg(long, default_value_t = 1024)]
    pub reference_spp: u32,
    /// Image size, WIDTHxHEIGHT.
    #[arg(long, default_value = "320x240", value_parser = parse_size)]
    pub size: (u32, u32),
    #[command(flatten)]
    pub view: CameraArgs,
    #[command(flatten)]
    pub look: LookArgs,
    #[command(flatten)]
    pub env_args: EnvArgs,
    /// The report folder (created; finished renders in it are reused).
    #[arg(short = 'o', long, default_value = "report")]
    pub output: PathBuf,
    /// Use the first adapter whose name contains NAME.
    #[arg(long, value_name = "NAME")]
    pub adapter: Option<String>,
    /// Seed of the random numbers (the reference uses another, independent one).
    #[arg(long, default_value_t = 0)]
    pub seed: u32,
}

/// Everything that determines an image: equal settings, equal image.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct ImageSettings {
    scene: String,
    map: String,
    width: u32,
    height: u32,
    camera: Camera,
    env_rotate_deg: f32,
    env_scale: f32,
    clay: Option<f32>,
    mode: String,
    method: Option<String>,
    placement: Option<String>,
    lights: Option<usize>,
    lights_per_sample: Option<LightsPerSample>,
    spp: u32,
    seed: u32,
    version: String,
}

/// A finished render as stored beside its EXR.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct RunRecord {
    settings: ImageSettings,
    preprocess_ms: f64,
    render_ms: f64,
    primary_rays: u64,
    shadow_rays: u64,
    lights_used: u32,
}

/// One configuration to render.
#[derive(Debug, Clone)]
struct Job {
    id: String,
    mode: Mode,
    /// How median cut jobs cut the map; `None` for environment jobs.
    cut: Option<CutOptions>,
    /// How median cut jobs spread lights over samples.
    lights_per_sample: Option<LightsPerSample>,
    spp: u32,
}

impl Job {
    fn method(&self) -> Option<Method> {
        self.cut.map(|c| c.method)
    }
    fn placement(&self) -> Option<Placement> {
        self.cut.map(|c| c.placement)
    }
    fn lights(&self) -> Option<usize> {
        self.cut.map(|c| c.lights)
    }
}

/// Errors of an image against the reference.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Errors {
    pub rmse: f64,
    pub rel_mse: f64,
    pub mae_tonemapped: f64,
}

/// RMSE and relative MSE on linear RGB, and the mean absolute difference of
/// the tone-mapped images (both at `exposure`).
pub fn errors(image: &Image, reference: &Image, exposure: f32) -> Errors {
    let (mut se, mut rel, mut n) = (0.0f64, 0.0f64, 0usize);
    for (p, r) in image.pixels().iter().zip(reference.pixels()) {
        for c in 0..3 {
            let d = (p[c] - r[c]) as f64;
            se += d * d;
            rel += d * d / ((r[c] as f64).powi(2) + REL_MSE_EPSILON);
            n += 1;
        }
    }
    let (a, b) = (image.to_srgb8(exposure), reference.to_srgb8(exposure));
    let mut mae = 0.0f64;
    for (i, (x, y)) in a.iter().zip(&b).enumerate() {
        if i % 4 != 3 {
            mae += x.abs_diff(*y) as f64;
        }
    }
    Errors {
        rmse: (se / n as f64).sqrt(),
        rel_mse: rel / n as f64,
        mae_tonemapped: mae / (n as f64 * 255.0),
    }
}

/// A heat map of relative luminance error: black (none) through red and
/// yellow to white (100 % or more of the reference's local brightness).
pub fn heat_map(image: &Image, reference: &Image) -> Image {
    let lum = |p: &[f32; 4]| mediancut_core::color::luminance([p[0], p[1], p[2]]);
    let mean = reference.pixels().iter().map(lum).sum::<f32>() / reference.pixels().len() as f32;
    let pixels = image
        .pixels()
        .iter()
        .zip(reference.pixels())
        .map(|(p, r)| {
            let e = ((lum(p) - lum(r)).abs() / (lum(r) + 0.05 * mean).max(1e-12)).clamp(0.0, 1.0);
            // Piecewise-linear black -> red -> yellow -> white, linear values.
            let t = 3.0 * e;
            let c = [
                t.min(1.0),
                (t - 1.0).clamp(0.0, 1.0),
                (t - 2.0).clamp(0.0, 1.0),
            ];
            let lin = c.map(mediancut_core::color::linear_from_srgb);
            [lin[0], lin[1], lin[2], 1.0]
        })
        .collect();
    Image::from_pixels(image.width(), image.height(), pixels)
}

/// A saved EXR, if it is there, readable and of the expected size.
fn read_sized_exr(path: &Path, width: u32, height: u32) -> Option<Image> {
    Image::read_exr(path)
        .ok()
        .filter(|i| (i.width(), i.height()) == (width, height))
}

fn read_json<T: for<'de> Deserialize<'de>>(path: &Path) -> Option<T> {
    serde_json::from_slice(&std::fs::read(path).ok()?).ok()
}

pub fn compare(args: &CompareArgs) -> Result<()> {
    let start = Instant::now();
    let transform = args.env_args.transform()?;
    if args.lights.is_empty() && args.spp.is_empty() {
        bail!("nothing to compare: give --lights or --spp");
    }
    if args.lights.contains(&0)
        || args.spp.contains(&0)
        || args.mc_spp == 0
        || args.reference_spp == 0
    {
        bail!("--lights, --spp, --mc-spp and --reference-spp must all be at least 1");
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
            bail!(
                "{}: the report folder must not contain the inputs",
                args.output.display()
            );
        }
    }
    let runs_dir = args.output.join("runs");
    std::fs::create_dir_all(&runs_dir)
        .with_context(|| format!("{}: cannot create the report folder", args.output.display()))?;

    let scene = load_scene_as(args.scene.as_deref(), args.look.clay)?;
    let bvh = Bvh::build(&scene.triangles);
    let map = load_map(args.env.as_deref())?;
    let camera = args.view.choose(&scene, args.size)?;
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
        spp: 0,
        seed: args.seed,
        version: env!("CARGO_PKG_VERSION").into(),
    };

    let context = GpuContext::new(args.adapter.as_deref())?;
    let adapter = context.adapter_name();
    let mut renderer = Renderer::new(&context.device, &context.queue)?;
    renderer.upload_scene(&scene, &bvh)?;
    let t = Instant::now();
    let sampler = EnvSampler::new(&map);
    let env_table_ms = ms(t);
    renderer.upload_environment(&map, &sampler)?;

    let mut jobs = Vec::new();
    for &method in &args.methods {
        for &placement in &args.place {
            for &n in &args.lights {
                for &per_sample in &args.lights_per_sample {
                    jobs.push(Job {
                        id: format!(
                            "mc-{}-{}-{n}{}-{}x{}",
                            method.name(),
                            placement.name(),
                            match per_sample {
                                LightsPerSample::Interleaved => "",
                                LightsPerSample::All => "-all",
                            },
                            args.size.0,
                            args.size.1
                        ),
                        mode: Mode::MedianCut,
                        cut: Some(CutOptions {
                            lights: n,
                            placement,
                            method,
                        }),
                        lights_per_sample: Some(per_sample),
                        spp: args.mc_spp,
                    });
                }
            }
        }
    }
    for &spp in &args.spp {
        jobs.push(Job {
            id: format!("env-{spp}spp-{}x{}", args.size.0, args.size.1),
            mode: Mode::Environment,
            cut: None,
            lights_per_sample: None,
            spp,
        });
    }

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
        seed: args.seed ^ 0x9e37_79b9,
        ..base_settings.clone()
    };
    let ref_exr = args.output.join("ref.exr");
    let ref_json = args.output.join("ref.json");
    let previous_reference = (read_json::<ImageSettings>(&ref_json).as_ref()
        == Some(&reference_settings))
    .then(|| read_sized_exr(&ref_exr, width, height))
    .flatten();
    let reused_reference = previous_reference.is_some();
    let reference = match previous_reference {
        Some(image) => image,
        None => {
            bar.set_message(format!("reference, {} spp", args.reference_spp));
            let _ = std::fs::remove_file(&ref_json);
            renderer.begin(settings_for(
                &reference_settings,
                Mode::Environment,
                transform,
                0,
            ))?;
            renderer.render(args.reference_spp, &mut |_, _| bar.tick())?;
            let out = renderer.read()?;
            out.image.write_exr(&ref_exr)?;
            out.image
                .write_png(&args.output.join("ref.png"), args.look.exposure)?;
            write_json(&ref_json, &serde_json::to_value(&reference_settings)?)?;
            Image::read_exr(&ref_exr)?
        }
    };
    bar.inc(1);

    let mut records = Vec::new();
    for job in &jobs {
        bar.set_message(job.id.clone());
        let settings = ImageSettings {
            mode: job.mode.name().into(),
            method: job.method().map(|m| m.name().into()),
            placement: job.placement().map(|p| p.name().into()),
            lights: job.lights(),
            lights_per_sample: job.lights_per_sample,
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
                let t = Instant::now();
                let lights_used = match job.mode {
                    Mode::MedianCut => {
                        let options = job.cut.unwrap_or_default();
                        let set = cut(&map, &transform, &options)?;
                        renderer.upload_lights(&set)?;
                        renderer.light_count()
                    }
                    Mode::Environment => 0,
                };
                let preprocess_ms = match job.mode {
                    Mode::MedianCut => ms(t),
                    Mode::Environment => env_table_ms,
                };
                let t = Instant::now();
                renderer.begin(settings_for(&settings, job.mode, transform, lights_used))?;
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
                write_json(&record_path, &serde_json::to_value(&record)?)?;
                (record, Image::read_exr(&exr)?, false)
            }
        };
        image.write_png(
            &runs_dir.join(format!("{}.png", job.id)),
            args.look.exposure,
        )?;
        heat_map(&image, &reference)
            .write_png(&runs_dir.join(format!("{}-error.png", job.id)), 0.0)?;
        let e = errors(&image, &reference, args.look.exposure);
        records.push((job.clone(), record, e, reused));
        bar.inc(1);
    }
    bar.finish_and_clear();

    // Figures of the map: each method's regions at each light count.
    let mut figures = Vec::new();
    let placement = args.place.first().copied().unwrap_or_default();
    std::fs::create_dir_all(args.output.join("figures"))?;
    for &method in &args.methods {
        for &n in &args.lights {
            let set = cut(
                &map,
                &transform,
                &CutOptions {
                    lights: n,
                    placement,
                    method,
                },
            )?;
            let name = format!("figures/{}-{n}.png", method.name());
            regions_figure(&map, &set, None).write_png(&args.output.join(&name), 0.0)?;
            figures.push((method, n, name));
        }
    }

    let runs: Vec<serde_json::Value> = records
        .iter()
        .map(|(job, r, e, reused)| {
            json!({
                "id": job.id,
                "mode": job.mode.name(),
                "method": job.method().map(|m| m.name()),
                "placement": job.placement().map(|p| p.name()),
                "lights": job.lights(),
                "lights_per_sample": job.lights_per_sample.map(|l| l.name()),
                "lights_used": r.lights_used,
                "spp": job.spp,
                "ms": { "preprocess": r.preprocess_ms, "render": r.render_ms, "total": r.preprocess_ms + r.render_ms },
                "rays": { "primary": r.primary_rays, "shadow": r.shadow_rays },
                "rmse": e.rmse,
                "rel_mse": e.rel_mse,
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
        "scene": base_settings.scene,
        "map": map.name,
        "width": width,
        "height": height,
        "camera": camera,
        "rel_mse_epsilon": REL_MSE_EPSILON,
        "reference": { "spp": args.reference_spp, "exr": "ref.exr", "reused": reused_reference },
        "runs": runs,
        "ms": { "total": ms(start) },
    });
    write_json(&args.output.join("summary.json"), &summary)?;
    std::fs::write(args.output.join("error-vs-time.svg"), plot_svg(&records))?;
    std::fs::write(
        args.output.join("index.html"),
        report_html(&summary, &records, &figures),
    )?;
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

fn settings_for(
    s: &ImageSettings,
    mode: Mode,
    transform: mediancut_core::envmap::EnvTransform,
    lights: u32,
) -> RenderSettings {
    RenderSettings {
        mode,
        camera: s.camera,
        width: s.width,
        height: s.height,
        env_transform: transform,
        seed: s.seed,
        light_interleave: s
            .lights_per_sample
            .map_or(1, |l| l.interleave(s.spp, lights)),
    }
}

type Record = (Job, RunRecord, Errors, bool);

/// Error (RMSE) against render time, log-log, one series per lighting.
fn plot_svg(records: &[Record]) -> String {
    let (w, h, margin) = (640.0f64, 400.0f64, 60.0f64);
    let points: Vec<(String, f64, f64)> = records
        .iter()
        .filter(|r| r.2.rmse > 0.0)
        .map(|(job, rec, e, _)| {
            let series = match job.mode {
                Mode::MedianCut => format!(
                    "{} ({}, {} lights per sample)",
                    job.method().map_or("", |m| m.name()),
                    job.placement().map_or("", |p| p.name()),
                    job.lights_per_sample.map_or("", |l| l.name())
                ),
                Mode::Environment => "environment".into(),
            };
            (
                series,
                (rec.preprocess_ms + rec.render_ms).max(1e-3),
                e.rmse,
            )
        })
        .collect();
    let mut svg = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
    );
    if points.is_empty() {
        svg.push_str("<text x=\"20\" y=\"30\">no errors to plot</text></svg>\n");
        return svg;
    }
    let lx = |v: f64| v.log10();
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for (_, t, e) in &points {
        x0 = x0.min(lx(*t));
        x1 = x1.max(lx(*t));
        y0 = y0.min(lx(*e));
        y1 = y1.max(lx(*e));
    }
    let (x0, x1) = (x0.floor(), x1.ceil().max(x0.floor() + 1.0));
    let (y0, y1) = (y0.floor(), y1.ceil().max(y0.floor() + 1.0));
    let px = |t: f64| margin + (lx(t) - x0) / (x1 - x0) * (w - 2.0 * margin);
    let py = |e: f64| h - margin - (lx(e) - y0) / (y1 - y0) * (h - 2.0 * margin);
    svg.push_str(&format!(
        "<line x1=\"{m}\" y1=\"{b}\" x2=\"{r}\" y2=\"{b}\" stroke=\"black\"/>\n<line x1=\"{m}\" y1=\"{m}\" x2=\"{m}\" y2=\"{b}\" stroke=\"black\"/>\n",
        m = margin,
        b = h - margin,
        r = w - margin
    ));
    for d in x0 as i32..=x1 as i32 {
        let x = margin + (d as f64 - x0) / (x1 - x0) * (w - 2.0 * margin);
        svg.push_str(&format!(
            "<text x=\"{x}\" y=\"{}\" text-anchor=\"middle\">10^{d}</text>\n",
            h - margin + 18.0
        ));
    }
    for d in y0 as i32..=y1 as i32 {
        let y = h - margin - (d as f64 - y0) / (y1 - y0) * (h - 2.0 * margin);
        svg.push_str(&format!(
            "<text x=\"{}\" y=\"{y}\" text-anchor=\"end\">10^{d}</text>\n",
            margin - 6.0
        ));
    }
    svg.push_str(&format!(
        "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">time per image, ms (preprocessing + render)</text>\n<text x=\"14\" y=\"{}\" transform=\"rotate(-90 14 {})\" text-anchor=\"middle\">RMSE vs reference</text>\n",
        w / 2.0,
        h - 14.0,
        h / 2.0,
        h / 2.0
    ));
    let colors = [
        "#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b",
    ];
    let mut series: Vec<String> = points.iter().map(|p| p.0.clone()).collect();
    series.dedup();
    series.sort();
    series.dedup();
    for (i, name) in series.iter().enumerate() {
        let color = colors[i % colors.len()];
        let mut pts: Vec<&(String, f64, f64)> = points.iter().filter(|p| &p.0 == name).collect();
        pts.sort_by(|a, b| a.1.total_cmp(&b.1));
        let line: Vec<String> = pts
            .iter()
            .map(|p| format!("{:.1},{:.1}", px(p.1), py(p.2)))
            .collect();
        svg.push_str(&format!(
            "<polyline fill=\"none\" stroke=\"{color}\" stroke-width=\"2\" points=\"{}\"/>\n",
            line.join(" ")
        ));
        for p in &pts {
            svg.push_str(&format!(
                "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"4\" fill=\"{color}\"/>\n",
                px(p.1),
                py(p.2)
            ));
        }
        svg.push_str(&format!(
            "<rect x=\"{}\" y=\"{}\" width=\"12\" height=\"12\" fill=\"{color}\"/><text x=\"{}\" y=\"{}\">{}</text>\n",
            w - margin - 150.0,
            margin + 18.0 * i as f64 - 10.0,
            w - margin - 132.0,
            margin + 18.0 * i as f64,
            html_escape(name)
        ));
    }
    svg.push_str("</svg>\n");
    svg
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn report_html(
    summary: &serde_json::Value,
    records: &[Record],
    figures: &[(Method, usize, String)],
) -> String {
    let mut html = String::from(
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>mediancut comparison</title>\n<style>body{font-family:sans-serif;margin:2em;max-width:1400px}table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:4px 8px;text-align:right}th{background:#eee}td.l{text-align:left}.grid{display:flex;flex-wrap:wrap;gap:12px}.cell{text-align:center;font-size:13px}img{image-rendering:pixelated}</style></head><body>\n",
    );
    html.push_str("<h1>Median cut against environment lighting</h1>\n");
    html.push_str(&format!(
        "<p>Scene <b>{}</b>, map <b>{}</b>, {}x{} pixels, adapter {}. Reference: environment lighting at {} spp (<a href=\"ref.exr\">ref.exr</a>). Errors on linear radiance against the reference; relative MSE uses &epsilon; = {}; MAE is on the tone-mapped 8-bit images.</p>\n",
        html_escape(summary["scene"].as_str().unwrap_or("")),
        html_escape(summary["map"].as_str().unwrap_or("")),
        summary["width"],
        summary["height"],
        html_escape(summary["adapter"].as_str().unwrap_or("")),
        summary["reference"]["spp"],
        REL_MSE_EPSILON
    ));
    html.push_str("<h2>Timings and errors</h2>\n<table><tr><th>configuration</th><th>mode</th><th>method</th><th>placement</th><th>lights</th><th>spp</th><th>preprocess ms</th><th>render ms</th><th>total ms</th><th>rays</th><th>RMSE</th><th>rel. MSE</th><th>MAE (tone-mapped)</th></tr>\n");
    for (job, r, e, _) in records {
        html.push_str(&format!(
            "<tr><td class=\"l\">{}</td><td class=\"l\">{}</td><td class=\"l\">{}</td><td class=\"l\">{}</td><td>{}</td><td>{}</td><td>{:.1}</td><td>{:.0}</td><td>{:.0}</td><td>{}</td><td>{:.5}</td><td>{:.5}</td><td>{:.5}</td></tr>\n",
            job.id,
            job.mode.name(),
            job.method().map_or("", |m| m.name()),
            job.placement().map_or("", |p| p.name()),
            job.lights().map_or(String::new(), |n| n.to_string()),
            job.spp,
            r.preprocess_ms,
            r.render_ms,
            r.preprocess_ms + r.render_ms,
            r.primary_rays + r.shadow_rays,
            e.rmse,
            e.rel_mse,
            e.mae_tonemapped
        ));
    }
    html.push_str("</table>\n<h2>Error against time</h2>\n<p>The equal-time comparison: each point is one configuration.</p>\n<img src=\"error-vs-time.svg\" alt=\"RMSE against time\">\n");
    html.push_str("<h2>Images</h2>\n<div class=\"grid\"><div class=\"cell\"><img src=\"ref.png\" width=\"320\"><br>reference</div></div>\n<div class=\"grid\">\n");
    for (job, _, e, _) in records {
        html.push_str(&format!(
            "<div class=\"cell\"><img src=\"runs/{id}.png\" width=\"320\"><br><img src=\"runs/{id}-error.png\" width=\"320\"><br>{id}<br>RMSE {:.4}</div>\n",
            e.rmse,
            id = job.id
        ));
    }
    html.push_str("</div>\n<p>Error maps: relative luminance error, black (none) through red and yellow to white (100 %).</p>\n<h2>Regions and lights</h2>\n<div class=\"grid\">\n");
    for (method, n, path) in figures {
        html.push_str(&format!(
            "<div class=\"cell\"><img src=\"{path}\" width=\"400\"><br>{}, {n} lights</div>\n",
            method.name()
        ));
    }
    html.push_str("</div>\n</body></html>\n");
    html
}
