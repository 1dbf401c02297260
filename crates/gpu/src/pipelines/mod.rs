//! Pipelines: the WGSL modules ([`shaders`]), the tracer a kernel is built
//! for ([`tracer`]) and the lighting kernels' compute pipelines
//! ([`kernels`]).

pub mod kernels;
pub mod shaders;
pub mod tracer;

pub use kernels::Mode;
pub use tracer::{Tracer, TracerChoice};
