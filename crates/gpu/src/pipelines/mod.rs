//! Pipelines: the WGSL modules ([`shaders`]), the tracer a kernel is built
//! for ([`tracer`]), the lighting kernels' compute pipelines ([`kernels`])
//! and the camera raster's render pipelines ([`raster`]).

pub mod kernels;
pub mod raster;
pub mod shaders;
pub mod tracer;

pub use kernels::Mode;
pub use raster::CameraRays;
pub use tracer::{Tracer, TracerChoice};
