//! Front ends of `mediancut`: the command line ([`cli`]).

pub mod cli;
