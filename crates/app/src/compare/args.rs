//! The command line of `mediancut compare`.

use std::path::PathBuf;

use clap::Args;
use mediancut_core::lights::Placement;
use mediancut_core::partition::Method;

use crate::inputs::{
    CameraArgs, EnvArgs, GpuArgs, LightsPerSample, LookArgs, MemoryArgs, SpecularSource, parse_size,
};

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
    /// Partition methods of the median cut renders: median-cut, variance,
    /// strata, visibility.
    #[arg(long, value_delimiter = ',', default_value = "median-cut,variance")]
    pub methods: Vec<Method>,
    /// Partition methods of the stratified renders (--strata): visibility
    /// (stratified mode's default), strata, median-cut, variance.
    #[arg(long, value_delimiter = ',', default_value = "visibility")]
    pub strata_methods: Vec<Method>,
    /// Light placements: centroid, center, lum2.
    #[arg(long, value_delimiter = ',', default_value = "centroid")]
    pub place: Vec<Placement>,
    /// Samples per pixel of the environment renders.
    #[arg(long, value_delimiter = ',', default_value = "1,4,16,64")]
    pub spp: Vec<u32>,
    /// Samples per pixel of the median cut renders (antialiasing only), or
    /// "matched": each run takes as many samples as it has lights (up to
    /// --reference-spp), so that with --lights-per-sample interleaved every
    /// light is evaluated once per pixel at a sub-pixel position of its
    /// own and outlines are anti-aliased like the reference's, for the
    /// same shadow rays.
    #[arg(long, default_value = "4", value_parser = parse_mc_spp)]
    pub mc_spp: McSpp,
    /// How median cut renders spread their lights over a pixel's samples:
    /// all (every light at every sample, the default here: the study's
    /// errors at a given spp), interleaved (each light once per pixel, far
    /// fewer shadow rays), or "all,interleaved" to compare them at equal time.
    #[arg(long, value_enum, value_delimiter = ',', default_value = "all")]
    pub lights_per_sample: Vec<LightsPerSample>,
    /// Region counts of the stratified renders (at each --spp); none by default.
    #[arg(long, value_delimiter = ',')]
    pub strata: Vec<usize>,
    /// Also render the engine rig (`render --mode engine`: the map's sun,
    /// SH9 and prefiltered ambient) at each --spp.
    #[arg(long)]
    pub engine: bool,
    /// Environment and stratified renders (and the reference) take the map
    /// samples alone; by default they add a BRDF sample, combined by MIS,
    /// as `render` does.
    #[arg(long = "no-mis")]
    pub no_mis: bool,
    /// MIS, the default (kept for scripts that ask for it).
    #[arg(long, hide = true, conflicts_with = "no_mis")]
    pub mis: bool,
    /// Stratified renders: with the unshadowed control variate (on, as
    /// `render`), without it (off), or each (on,off).
    #[arg(long, value_delimiter = ',', default_value = "on", value_parser = clap::builder::BoolishValueParser::new())]
    pub control_variate: Vec<bool>,
    /// Median cut runs' specular lobe: from the lights, from the map
    /// (`render --specular`), or both (lights,environment).
    #[arg(long, value_enum, value_delimiter = ',', default_value = "lights")]
    pub specular: Vec<SpecularSource>,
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
    pub memory: MemoryArgs,
    #[command(flatten)]
    pub env_args: EnvArgs,
    /// The report folder (created; finished renders in it are reused).
    #[arg(short = 'o', long, default_value = "report")]
    pub output: PathBuf,
    #[command(flatten)]
    pub gpu: GpuArgs,
}

/// `--mc-spp`: a sample count, or one sample per light.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum McSpp {
    Fixed(u32),
    Matched,
}

fn parse_mc_spp(s: &str) -> std::result::Result<McSpp, String> {
    match s {
        "matched" => Ok(McSpp::Matched),
        _ => s
            .parse()
            .map(McSpp::Fixed)
            .map_err(|_| format!("'{s}': a number of samples, or 'matched'")),
    }
}
