//! The GPU side of `mediancut`: the compute renderer on wgpu.
//!
//! Everything here takes `&wgpu::Device` and `&wgpu::Queue` from its caller
//! (the CLI makes its own with [`device::GpuContext`]; the app shares its
//! eframe device; tests inject theirs).
//!
//! The modules are layers, each using only those listed before it:
//! - [`abi`]: what Rust and WGSL share, written once: the `Pod` records, their
//!   texel layout, the binding table, the shared constants.
//! - [`error`]: [`RenderError`], and the one error-scope helper.
//! - [`device`]: instance, adapter ranking, the device's limits and features.
//! - [`pack`]: scene, map, lights and strata packed into records (CPU only).
//! - [`accel`]: the ray-query tracer's acceleration structure.
//! - [`resources`]: the packed records as GPU textures and buffers, and their bind group.
//! - [`pipelines`]: WGSL modules, the tracer choice, the lighting pipelines.
//! - [`frame`]: dispatch planning, display, read-back.
//! - [`renderer`]: the [`Renderer`] facade that drives them.
//! - [`trace`]: a ray-by-ray trace kernel, for tests of the traversal.

pub mod abi;
pub mod accel;
pub mod device;
pub mod error;
pub mod frame;
pub mod pack;
pub mod pipelines;
pub mod renderer;
pub mod resources;
pub mod trace;

pub use device::{ContextError, GpuContext};
pub use error::RenderError;
pub use pipelines::{CameraRays, Mode, Tracer, TracerChoice};
pub use renderer::{RenderSettings, Renderer};
/// The one wgpu of the workspace, re-exported for callers.
pub use wgpu;
