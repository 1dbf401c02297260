//! CPU heart of `mediancut`: environment maps and their importance sampler,
//! the partitions (median cut, variance minimization, strata), the lights cut
//! from them, glTF scenes and cameras, the BVH and image output.
//!
//! Nothing here knows about the GPU; `mediancut-gpu` consumes these types.
//! Conventions (frames, the equirectangular mapping, units) are those of
//! `docs/design.md`, summarised in [`envmap`].

pub mod brdf;
pub mod bvh;
pub mod color;
pub mod distribution;
pub mod envmap;
pub mod files;
mod guard;
pub mod image;
pub mod lights;
pub mod partition;
pub mod sat;
pub mod scene;
pub mod sh;
pub mod sky;

pub use envmap::{EnvMap, EnvTransform};
pub use lights::{CutOptions, DirectionalLight, LightSet, Placement};
pub use partition::Method;
