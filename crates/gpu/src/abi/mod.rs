//! The GPU ABI: everything the Rust side and the WGSL kernels must agree
//! on, each written once. [`records`]: the `Pod` structs mirrored in WGSL
//! (a test checks every size and offset against naga's reflection);
//! [`texels`]: how records lie in the record textures; [`bindings`]: the one
//! binding table; [`constants`]: the shared constants, emitted into every
//! kernel's WGSL as a generated prelude.

pub mod bindings;
pub mod constants;
pub mod records;
pub mod texels;

pub use constants::*;
pub use records::*;
pub use texels::{
    WIDEST_ROW_TEXELS, material_texels, node_texels, shading_texels, triangle_texels,
};
