//! The GPU renderer's integration tests (on lavapipe where there is no
//! GPU) in one binary, so that they link once and run side by side. Each
//! file is a module: `cargo test -p mediancut-gpu --test integration
//! stratified::` runs one.

mod common;

mod camera_raster;
mod engine;
mod faults;
mod interleaved;
mod khronos_models;
mod large_maps;
mod limits;
mod materials;
mod peer_variants;
mod physics;
mod progressive;
mod shaders;
mod shading;
mod stratified;
mod tracers;
mod traversal;
