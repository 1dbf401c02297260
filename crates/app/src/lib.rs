//! Front ends of `mediancut`: the command line ([`cli`] dispatching to
//! [`lights`], [`render`] and [`compare`]) and the desktop viewer
//! ([`viewer`]). [`inputs`] (arguments, loading, output checks) and
//! [`prepared`] (the inputs read once, a renderer with them uploaded) are
//! what they all share. Commands import those, never each other.

pub mod cli;
pub mod compare;
pub mod engine;
pub mod error;
pub mod inputs;
pub mod lights;
pub mod prepared;
pub mod render;
pub mod viewer;
