//! Front ends of `mediancut`: the command line ([`cli`], [`render`],
//! [`compare`]) and
//! the desktop viewer ([`viewer`]).

pub mod cli;
pub mod compare;
pub mod render;
pub mod viewer;
