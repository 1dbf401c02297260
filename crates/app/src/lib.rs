//! Front ends of `mediancut`: the command line ([`cli`], [`render`]) and
//! the desktop viewer ([`viewer`]).

pub mod cli;
pub mod render;
pub mod viewer;
