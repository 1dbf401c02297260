//! Front ends of `mediancut`: the command line ([`cli`] dispatching to
//! [`lights`], [`render`] and [`compare`]) and the desktop viewer
//! ([`viewer`]); [`inputs`] is what they all share. Commands import
//! `inputs`, never each other.

pub mod cli;
pub mod compare;
pub mod error;
pub mod inputs;
pub mod lights;
pub mod render;
pub mod viewer;
