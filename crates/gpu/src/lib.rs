//! The GPU side of `mediancut`: adapter selection, the data layouts shared
//! with the WGSL kernels, and the compute renderer.
//!
//! Everything here takes `&wgpu::Device` and `&wgpu::Queue` from its caller
//! (the CLI makes its own with [`context::GpuContext`]; the app shares its
//! eframe device; tests inject theirs).

pub mod context;
pub mod layout;
pub mod renderer;
pub mod shaders;
pub mod trace;

pub use context::{ContextError, GpuContext};
pub use renderer::{Mode, RenderError, RenderSettings, Renderer};
/// The one wgpu of the workspace, re-exported for callers.
pub use wgpu;
