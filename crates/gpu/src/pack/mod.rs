//! Host-side packing: a scene, an environment map and a light set turned
//! into the records the kernels read ([`crate::abi`]). Pure CPU work,
//! testable without a device.

pub mod engine;
pub mod environment;
pub mod lights;
pub mod nodes;
pub mod scene;

pub use engine::{CubeLayout, EngineRig, EngineSun, PackedEngine};
pub use environment::{PackedEnvironment, PackedStrata, env_texels_rgba};
pub use lights::{light_cdf, pack_lights};
pub use nodes::pack_nodes;
pub use scene::PreparedScene;
