//! The study's jobs: which configurations to render, everything that
//! determines an image (so that a finished render is reused exactly when
//! its settings match), and the record kept beside each saved EXR.

use std::path::Path;

use mediancut_core::envmap::EnvTransform;
use mediancut_core::image::Image;
use mediancut_core::lights::{CutOptions, Placement};
use mediancut_core::partition::Method;
use mediancut_core::scene::Camera;
use mediancut_gpu::{CameraRays, Mode, RenderSettings};
use serde::{Deserialize, Serialize};

use super::metrics::Errors;
use super::{CompareArgs, McSpp};
use crate::inputs::{LightsPerSample, SpecularSource};

/// Everything that determines an image: equal settings, equal image.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ImageSettings {
    pub scene: String,
    pub map: String,
    pub width: u32,
    pub height: u32,
    pub camera: Camera,
    pub env_rotate_deg: f32,
    pub env_scale: f32,
    pub clay: Option<f32>,
    pub mode: String,
    pub method: Option<String>,
    pub placement: Option<String>,
    pub lights: Option<usize>,
    pub lights_per_sample: Option<LightsPerSample>,
    /// Environment and stratified jobs: BRDF sampling added, by MIS.
    #[serde(default)]
    pub mis: bool,
    /// Median cut jobs: the specular lobe from the map (`--specular environment`).
    #[serde(default)]
    pub specular_from_map: bool,
    /// Stratified jobs: the unshadowed control variate (`render`'s
    /// default; records from before it had none).
    #[serde(default)]
    pub control_variate: bool,
    pub spp: u32,
    pub seed: u32,
    /// `--camera-rays` (records from before it traced them).
    #[serde(default = "traced")]
    pub camera_rays: String,
    pub version: String,
}

fn traced() -> String {
    CameraRays::Trace.name().into()
}

/// A finished render as stored beside its EXR.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RunRecord {
    pub settings: ImageSettings,
    pub preprocess_ms: f64,
    pub render_ms: f64,
    pub primary_rays: u64,
    pub shadow_rays: u64,
    pub lights_used: u32,
}

/// What a job renders.
#[derive(Debug, Clone, Copy)]
pub enum JobKind {
    /// Median cut lights, cut and spread over the samples as given.
    MedianCut {
        cut: CutOptions,
        per_sample: LightsPerSample,
        specular: SpecularSource,
    },
    /// The map, importance-sampled (with BRDF sampling and MIS when `mis`).
    Environment { mis: bool },
    /// The regions of a cut as strata of the map, interleaved over samples
    /// (with BRDF sampling and MIS when `mis`, the unshadowed control
    /// variate when `control_variate`).
    Stratified {
        cut: CutOptions,
        mis: bool,
        control_variate: bool,
    },
    /// The engine rig as a real-time engine draws it.
    Engine,
}

/// One configuration to render.
#[derive(Debug, Clone)]
pub struct Job {
    pub id: String,
    pub kind: JobKind,
    pub spp: u32,
}

impl Job {
    pub fn mode(&self) -> Mode {
        match self.kind {
            JobKind::MedianCut { .. } => Mode::MedianCut,
            JobKind::Environment { .. } => Mode::Environment,
            JobKind::Stratified { .. } => Mode::Stratified,
            JobKind::Engine => Mode::Engine,
        }
    }
    /// How the job cuts the map (median cut and stratified jobs).
    pub fn cut(&self) -> Option<CutOptions> {
        match self.kind {
            JobKind::MedianCut { cut, .. } | JobKind::Stratified { cut, .. } => Some(cut),
            JobKind::Environment { .. } | JobKind::Engine => None,
        }
    }
    pub fn lights_per_sample(&self) -> Option<LightsPerSample> {
        match self.kind {
            JobKind::MedianCut { per_sample, .. } => Some(per_sample),
            JobKind::Stratified { .. } => Some(LightsPerSample::Interleaved),
            JobKind::Environment { .. } | JobKind::Engine => None,
        }
    }
    /// Median cut jobs that take the specular lobe from the map.
    pub fn specular_from_map(&self) -> bool {
        matches!(
            self.kind,
            JobKind::MedianCut {
                specular: SpecularSource::Environment,
                ..
            }
        )
    }
    pub fn mis(&self) -> bool {
        matches!(
            self.kind,
            JobKind::Environment { mis: true } | JobKind::Stratified { mis: true, .. }
        )
    }
    /// Stratified jobs with the unshadowed control variate.
    pub fn control_variate(&self) -> bool {
        matches!(
            self.kind,
            JobKind::Stratified {
                control_variate: true,
                ..
            }
        )
    }
    pub fn method(&self) -> Option<Method> {
        self.cut().map(|c| c.method)
    }
    pub fn placement(&self) -> Option<Placement> {
        self.cut().map(|c| c.placement)
    }
    pub fn lights(&self) -> Option<usize> {
        self.cut().map(|c| c.lights)
    }
}

/// Every configuration the arguments ask for: median cut for each method,
/// placement, light count and lights-per-sample choice, then the
/// environment at each spp, then the stratified mode for each of its
/// methods, region count and spp.
pub fn plan_jobs(args: &CompareArgs) -> Vec<Job> {
    let (w, h) = args.size;
    let mut jobs = Vec::new();
    for &method in &args.methods {
        for &placement in &args.place {
            for &n in &args.lights {
                for &per_sample in &args.lights_per_sample {
                    for &specular in &args.specular {
                        let suffix = match per_sample {
                            LightsPerSample::Interleaved => "",
                            LightsPerSample::All => "-all",
                            LightsPerSample::Energy => "-energy",
                        };
                        let specular_suffix = match specular {
                            SpecularSource::Lights => "",
                            SpecularSource::Environment => "-specmap",
                        };
                        jobs.push(Job {
                            id: format!(
                                "mc-{}-{}-{n}{suffix}{specular_suffix}-{w}x{h}",
                                method.name(),
                                placement.name()
                            ),
                            kind: JobKind::MedianCut {
                                cut: CutOptions {
                                    lights: n,
                                    placement,
                                    method,
                                },
                                per_sample,
                                specular,
                            },
                            spp: match args.mc_spp {
                                McSpp::Fixed(spp) => spp,
                                McSpp::Matched => (n as u32).min(args.reference_spp),
                            },
                        });
                    }
                }
            }
        }
    }
    for &spp in &args.spp {
        jobs.push(Job {
            id: format!(
                "env-{spp}spp{}-{w}x{h}",
                if args.no_mis { "-map" } else { "" }
            ),
            kind: JobKind::Environment { mis: !args.no_mis },
            spp,
        });
    }
    if args.engine {
        for &spp in &args.spp {
            jobs.push(Job {
                id: format!("engine-{spp}spp-{w}x{h}"),
                kind: JobKind::Engine,
                spp,
            });
        }
    }
    for &method in &args.strata_methods {
        for &n in &args.strata {
            for &spp in &args.spp {
                for &control_variate in &args.control_variate {
                    jobs.push(Job {
                        id: format!(
                            "strat-{}-{n}-{spp}spp{}{}-{w}x{h}",
                            method.name(),
                            if args.no_mis { "-map" } else { "" },
                            if control_variate { "" } else { "-nocv" }
                        ),
                        kind: JobKind::Stratified {
                            cut: CutOptions {
                                lights: n,
                                placement: Placement::default(),
                                method,
                            },
                            mis: !args.no_mis,
                            control_variate,
                        },
                        spp,
                    });
                }
            }
        }
    }
    jobs
}

/// A saved EXR, if it is there, readable and of the expected size.
pub fn read_sized_exr(path: &Path, width: u32, height: u32) -> Option<Image> {
    Image::read_exr(path)
        .ok()
        .filter(|i| (i.width(), i.height()) == (width, height))
}

pub fn read_json<T: for<'de> Deserialize<'de>>(path: &Path) -> Option<T> {
    serde_json::from_slice(&std::fs::read(path).ok()?).ok()
}

pub fn settings_for(
    s: &ImageSettings,
    mode: Mode,
    transform: EnvTransform,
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
        light_draws: s.lights_per_sample.map_or(0, |l| l.light_draws(lights)),
        mis: s.mis,
        specular_from_map: false,
        lights_in_environment: false,
        mis_compensation: true,
        control_variate: s.control_variate,
        dispatch_rays: RenderSettings::DISPATCH_RAYS,
        camera_rays: match s.camera_rays == CameraRays::Trace.name() {
            true => CameraRays::Trace,
            false => CameraRays::Raster,
        },
    }
}

pub type Record = (Job, RunRecord, Errors, bool);
