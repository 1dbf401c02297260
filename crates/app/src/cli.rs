//! The command line: the subcommands and their dispatch. Each command
//! lives in its own module; what they share is in [`crate::inputs`].

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};

use crate::error::Result;
use crate::inputs::{MAX_TEXTURE_SIDE, parse_size};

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
    Lights(crate::lights::LightsArgs),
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
    /// How rays are traced (as for render).
    #[arg(long, value_enum, default_value_t = crate::inputs::TracerArg::Auto)]
    pub tracer: crate::inputs::TracerArg,
    /// Render resolution, WIDTHxHEIGHT.
    #[arg(long, default_value = "640x480", value_parser = parse_view_size)]
    pub size: (u32, u32),
    #[command(flatten)]
    pub memory: crate::inputs::MemoryArgs,
}

/// The viewer's sizes: its textures are limited to [`MAX_TEXTURE_SIDE`].
fn parse_view_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = parse_size(s)?;
    if w > MAX_TEXTURE_SIDE || h > MAX_TEXTURE_SIDE {
        return Err(format!(
            "{w}x{h}: the viewer renders at most {MAX_TEXTURE_SIDE} on a side"
        ));
    }
    Ok((w, h))
}

/// Parse the process's arguments and run the command.
pub fn run() -> Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::Lights(args) => crate::lights::lights(&args),
        Command::Render(args) => crate::render::render(&args),
        Command::Compare(args) => crate::compare::compare(&args),
        Command::View(args) => crate::viewer::run(crate::viewer::ViewerOptions {
            scene: args.scene,
            env: args.env,
            adapter: args.adapter,
            tracer: args.tracer,
            prefer_cpu: false,
            size: Some(args.size),
            budgets: args.memory.budgets(),
            precompile: true,
        }),
    }
}
