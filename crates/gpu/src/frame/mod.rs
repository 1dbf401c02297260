//! The frame: how its samples are laid out in dispatches ([`plan`]), how it
//! is shown on the GPU ([`display`]), and how it comes back to the host
//! ([`readback`]). The accumulation itself is the lighting kernel's
//! (frame.wgsl); the [`crate::Renderer`] drives all three.

pub mod display;
pub mod plan;
pub mod readback;
