//! CPU heart of `mediancut`: environment maps, Debevec's median cut, the
//! importance-sampling tables, glTF scenes, the BVH and image output.
//!
//! Nothing here knows about the GPU; `mediancut-gpu` consumes these types.
//! Conventions (frames, the equirectangular mapping, units) are those of
//! `DESIGN.md`, summarised in [`envmap`].

pub mod bvh;
pub mod color;
pub mod distribution;
pub mod envmap;
pub mod image;
pub mod lights;
pub mod median_cut;
pub mod sat;
pub mod scene;
pub mod sky;
pub mod variance;

pub use envmap::{EnvMap, EnvTransform};
pub use lights::{DirectionalLight, LightSet};
pub use median_cut::{MedianCutOptions, Placement};
