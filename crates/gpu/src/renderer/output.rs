//! What comes out of a frame: its display on the GPU (tone-mapped, or as
//! a difference from another frame), the live ray count, and the frame read
//! back to the host.

use mediancut_core::image::Image;

use super::{RenderOutput, Renderer};
use crate::abi::ACCUMULATOR_HEADER_BYTES;
use crate::error::{RenderError, validated};
use crate::frame::display::{DisplayKind, FrameView};
use crate::frame::plan::light_chunks;
use crate::frame::readback::{read_buffer, shadow_rays_of};

impl Renderer {
    pub(super) fn frame_view(&self) -> FrameView<'_> {
        FrameView {
            accumulator: &self.buffers.accumulator,
            samples: self.frame.samples_done,
            rows_ahead: self.frame.progress.rows_ahead,
        }
    }

    /// Write the frame, exposed by `exposure` stops and sRGB-encoded, into
    /// `target`: an `Rgba8Unorm` texture of the frame's size with
    /// `STORAGE_BINDING` usage (egui draws such a texture as it is).
    pub fn display(&self, target: &wgpu::TextureView, exposure: f32) -> Result<(), RenderError> {
        self.run_display(DisplayKind::Tonemap, None, target, 2f32.powf(exposure))
    }

    /// Write a heat map of this frame's difference from `other`'s (same
    /// size, same device) into `target`: relative luminance error against
    /// `other`, black (none) through red and yellow to white (100 %).
    pub fn display_difference(
        &self,
        other: &Renderer,
        target: &wgpu::TextureView,
    ) -> Result<(), RenderError> {
        self.run_display(DisplayKind::Difference, Some(other), target, 1.0)
    }

    pub(super) fn run_display(
        &self,
        kind: DisplayKind,
        other: Option<&Renderer>,
        target: &wgpu::TextureView,
        scale: f32,
    ) -> Result<(), RenderError> {
        let settings = self.settings()?;
        if let Some(o) = other {
            let theirs = o.settings()?;
            if (settings.width, settings.height) != (theirs.width, theirs.height) {
                return Err(RenderError::NotReady("the two frames differ in size"));
            }
        }
        validated(&self.device, || {
            self.display.run(
                &self.device,
                &self.queue,
                kind,
                (settings.width, settings.height),
                self.frame_view(),
                other.map(Renderer::frame_view),
                target,
                scale,
            );
            Ok(())
        })
    }

    /// Rays traced so far in this frame (camera rays plus counted shadow
    /// rays), without waiting: each call returns the count read back by an
    /// earlier call (None until one has arrived) and asks for a fresh one.
    pub fn poll_ray_count(&mut self) -> Option<u64> {
        // Nothing to count on a lost device (its buffers are gone).
        self.check_lost().ok()?;
        let settings = self.frame.settings?;
        let shadow = self
            .counter
            .poll(&self.device, &self.queue, &self.buffers.accumulator)?;
        let primary = settings.width as u64
            * (settings.height as u64 * self.frame.samples_done as u64
                + self.frame.progress.rows_ahead as u64);
        Some(shadow + primary)
    }

    /// Block until submitted work is done (progressive rendering does not wait).
    pub fn finish(&self) -> Result<(), RenderError> {
        self.wait()
    }

    /// Read the frame back: the accumulator divided by the samples taken.
    pub fn read(&self) -> Result<RenderOutput, RenderError> {
        let settings = self.settings()?;
        let accumulator = &self.buffers.accumulator;
        self.check_lost()?;
        let bytes = read_buffer(&self.device, &self.queue, accumulator, accumulator.size())
            .map_err(|e| self.check_lost().err().unwrap_or(RenderError::Gpu(e)))?;
        let (header, body) = bytes.split_at(ACCUMULATOR_HEADER_BYTES as usize);
        let sums: &[[f32; 4]] = bytemuck::cast_slice(body);
        let samples = self.frame.samples_done;
        let inv = if samples > 0 {
            1.0 / samples as f32
        } else {
            0.0
        };
        let pixels = sums.iter().map(|p| p.map(|c| c * inv)).collect();
        let primary_rays = settings.width as u64 * settings.height as u64 * samples as u64;
        let retraces = light_chunks(&self.frame_shape(&settings)) as u64;
        Ok(RenderOutput {
            image: Image::from_pixels(settings.width, settings.height, pixels),
            samples,
            primary_rays,
            primary_rays_traced: primary_rays * retraces,
            shadow_rays: shadow_rays_of(header),
        })
    }
}
