//! The CPU side's integration tests (maps, median cut, sampling, glTF,
//! BVH, rigs) in one binary, so that they link once and run side by side.
//! Each file is a module: `cargo test -p mediancut-core --test integration
//! strata::` runs one.

mod common;

mod brdf;
mod bvh;
mod compressed_gltf;
mod damaged_gltf;
mod gltf;
mod hostile_files;
mod loaders;
mod median_cut;
mod rigs;
mod sampling;
mod sh;
mod split_sun;
mod strata;
mod sun;
mod variance;
mod vertex_colors;
