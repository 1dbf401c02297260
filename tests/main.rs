//! The command line's tests (render, lights, compare, the golden images,
//! the shared assets) in one binary, so that they link once and run side
//! by side. Each file is a module: `cargo test --test integration golden::`
//! runs one.

mod assets;
mod cli;
mod compare;
mod golden;
