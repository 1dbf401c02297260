//! The GPU side of `mediancut`: adapter selection, the data layouts shared
//! with the WGSL kernels, and the compute renderer.
//!
//! Everything here takes `&wgpu::Device` and `&wgpu::Queue` from its caller
//! (the CLI makes its own with [`context::GpuContext`]; the app shares its
//! eframe device; tests inject theirs).
//!
//! - [`context`]: instance, adapter ranking and device; the no-adapter error.
//! - [`layout`]: Pod structs mirrored in WGSL (checked against naga).
//! - [`pack`]: scene, map and lights packed into those layouts (CPU only).
//! - [`plan`]: which rows, samples and lights each dispatch covers (pure).
//! - [`kernels`], [`display`]: the long-lived compute pipelines.
//! - [`renderer`]: buffers, dispatch, progressive accumulation.
//! - [`readback`]: blocking and non-blocking reads of GPU buffers.
//! - [`shaders`], [`trace`]: WGSL sources, and a ray-by-ray trace kernel for tests.
//! - [`tracer`]: our BVH or the driver's ray queries, and the acceleration structure.

pub mod context;
pub mod display;
pub mod kernels;
pub mod layout;
pub mod pack;
pub mod plan;
pub mod readback;
pub mod renderer;
pub mod shaders;
pub mod trace;
pub mod tracer;

pub use context::{ContextError, GpuContext};
pub use renderer::{Mode, RenderError, RenderSettings, Renderer};
pub use tracer::{Tracer, TracerChoice};
/// The one wgpu of the workspace, re-exported for callers.
pub use wgpu;
