//! Front ends of `mediancut`: the command line ([`cli`], [`render`]).

pub mod cli;
pub mod render;
