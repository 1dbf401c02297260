//! A frame's dispatches: the parameters they share, the plan that cuts the
//! frame into them, their encoding, and the two ways of running them:
//! blocking (`render`) and progressive (`step`).

use super::raster::block_jitter;
use super::{Progress, RenderSettings, Renderer};
use crate::abi::{GpuParams, WORKGROUP_SIZE};
use crate::error::{RenderError, validated};
use crate::frame::plan::{Dispatch, FrameShape, plan, row_stride};
use crate::pipelines::{CameraRays, Mode};

/// Dispatches per submit (each has its own parameter block).
pub(super) const DISPATCHES_PER_SUBMIT: usize = 16;
/// Bytes between parameter blocks: the dynamic-offset alignment WebGPU
/// guarantees (`min_uniform_buffer_offset_alignment`).
pub(super) const PARAMS_STRIDE: u64 = 256;

impl Renderer {
    /// Whether a frame of `settings` goes through the uploaded lights.
    fn uses_lights(&self, settings: &RenderSettings) -> bool {
        settings.mode.uses_lights()
            || (settings.mode == Mode::Environment && settings.lights_in_environment)
    }

    /// The energy allocation's draw slots (median cut and stratified only; 0: off).
    fn light_draws(&self, settings: &RenderSettings) -> u32 {
        match settings.mode.uses_lights() {
            true => settings.light_draws,
            false => 0,
        }
    }

    /// The dispatches that add `samples` samples per pixel to the frame.
    pub(super) fn plan(&self, settings: &RenderSettings, samples: u32) -> Vec<Dispatch> {
        plan(
            &self.frame_shape(settings),
            self.frame.samples_done,
            samples,
        )
    }

    /// What dispatch planning needs of the frame.
    pub(super) fn frame_shape(&self, settings: &RenderSettings) -> FrameShape {
        FrameShape {
            mode: settings.mode,
            width: settings.width,
            height: settings.height,
            // With the energy allocation the loops run over draw slots.
            light_count: match self.light_draws(settings) {
                0 => self.uploaded.light_count,
                draws => draws,
            },
            uses_lights: self.uses_lights(settings),
            mis: settings.mis && matches!(settings.mode, Mode::Environment | Mode::Stratified),
            specular_map: settings.specular_from_map && settings.mode == Mode::MedianCut,
            light_interleave: settings.light_interleave,
            dispatch_rays: settings.dispatch_rays.max(1),
            sample_block: self.raster_side(settings).pow(2),
        }
    }

    /// The cells along a pixel's side of the frame's camera raster; 0 where
    /// its camera rays are traced (asked to be, or the scene or the image
    /// does not allow the raster: `raster::CameraRaster`).
    pub(super) fn raster_side(&self, settings: &RenderSettings) -> u32 {
        match settings.camera_rays {
            CameraRays::Raster => self.raster.side(),
            CameraRays::Trace => 0,
        }
    }

    /// The parameters every dispatch of the frame shares.
    pub(super) fn base_params(&self, settings: &RenderSettings) -> Result<GpuParams, RenderError> {
        let uploaded = &self.uploaded;
        if !uploaded.scene {
            return Err(RenderError::NotReady("no scene uploaded"));
        }
        let Some(env) = uploaded.env else {
            return Err(RenderError::NotReady("no environment map uploaded"));
        };
        if settings.mode == Mode::Engine && uploaded.engine.is_none() {
            return Err(RenderError::NotReady(
                "engine mode needs an engine rig uploaded with upload_engine",
            ));
        }
        if settings.mode == Mode::Stratified && !uploaded.has_strata {
            return Err(RenderError::NotReady(
                "stratified mode needs the lights uploaded with upload_strata",
            ));
        }
        let (w, h) = (settings.width, settings.height);
        let (right, up, forward) = settings.camera.image_plane(w, h);
        let tan_half = settings.camera.tan_half_fov();
        let rot = settings.env_transform.world_from_map();
        let compensated = settings.mis && settings.mis_compensation;
        Ok(GpuParams {
            eye: settings.camera.eye,
            width: w,
            right: right.to_array(),
            height: h,
            up: up.to_array(),
            row_offset: 0,
            forward: forward.to_array(),
            first_sample: 0,
            world_from_map_x: rot.x_axis.extend(0.0).to_array(),
            world_from_map_y: rot.y_axis.extend(0.0).to_array(),
            world_from_map_z: rot.z_axis.extend(0.0).to_array(),
            env_width: env.width,
            env_height: env.height,
            light_count: if self.uses_lights(settings) {
                uploaded.light_count
            } else {
                0
            },
            rows: 0,
            env_scale: settings.env_transform.scale,
            env_integral: env.integral,
            ray_epsilon: uploaded.ray_epsilon,
            samples: 0,
            seed: settings.seed,
            light_offset: 0,
            light_end: 0,
            light_interleave: settings.light_interleave.max(1),
            env_layout: env.layout,
            mis: (settings.mis && matches!(settings.mode, Mode::Environment | Mode::Stratified))
                as u32,
            env_cell: env.cell,
            surface_tests: uploaded.surface_tests,
            specular_map: (settings.specular_from_map && settings.mode == Mode::MedianCut) as u32,
            row_stride: 1,
            // A pixel's angle, whatever the samples per pixel, so that
            // every render of a frame converges to the same image.
            texture_cone: 2.0 * tan_half / h as f32,
            light_draws: self.light_draws(settings),
            mis_integral: if compensated {
                env.mis_integral
            } else {
                env.integral
            },
            mis_layout: if compensated {
                env.mis_layout
            } else {
                env.layout
            },
            raster_jitter: [0.0; 2],
            raster_side: self.raster_side(settings),
            control_variate: (settings.control_variate && settings.mode == Mode::Stratified) as u32,
        })
    }

    /// Encode and submit dispatches (at most DISPATCHES_PER_SUBMIT), without waiting.
    pub(super) fn submit(
        &self,
        settings: &RenderSettings,
        base: &GpuParams,
        dispatches: &[Dispatch],
    ) {
        let pipeline = self.kernels.pipeline(settings.mode);
        let mut encoder = self.device.create_command_encoder(&Default::default());
        for (slot, d) in dispatches.iter().enumerate() {
            let mut params = GpuParams {
                row_offset: d.row,
                rows: d.rows,
                first_sample: d.first_sample,
                samples: d.samples,
                light_offset: d.light_offset,
                light_end: d.light_end,
                row_stride: row_stride(d.rows),
                ..*base
            };
            // The block's pass first, where the target does not hold it yet
            // (the plan keeps each dispatch within one block).
            if base.raster_side > 0 {
                let block = d.first_sample / base.raster_side.pow(2);
                params.raster_jitter = block_jitter(base.seed, block);
                self.raster
                    .draw_block(&self.queue, &mut encoder, slot, &params, block);
            }
            self.queue.write_buffer(
                &self.params,
                slot as u64 * PARAMS_STRIDE,
                bytemuck::bytes_of(&params),
            );
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some(settings.mode.name()),
                timestamp_writes: None,
            });
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, &self.bind_group, &[(slot as u64 * PARAMS_STRIDE) as u32]);
            pass.dispatch_workgroups(settings.width.div_ceil(WORKGROUP_SIZE), d.rows, 1);
        }
        self.queue.submit([encoder.finish()]);
    }

    /// Add `samples` samples per pixel to the frame, blocking until the GPU
    /// is done; `progress(done, total)` is called after each submit.
    pub fn render(
        &mut self,
        samples: u32,
        progress: &mut dyn FnMut(usize, usize),
    ) -> Result<(), RenderError> {
        self.check_lost()?;
        let settings = self.settings()?;
        let base = self.base_params(&settings)?;
        // Finish a progressive sample in flight first, so that counts stay exact.
        while !self.frame.progress.pending.is_empty() {
            self.step(u64::MAX)?;
        }
        let plan = self.plan(&settings, samples);
        validated(&self.device, || {
            let total = plan.len();
            for (batch_index, batch) in plan.chunks(DISPATCHES_PER_SUBMIT).enumerate() {
                self.submit(&settings, &base, batch);
                self.wait()?;
                progress(
                    (batch_index * DISPATCHES_PER_SUBMIT + batch.len()).min(total),
                    total,
                );
            }
            Ok(())
        })?;
        self.frame.samples_done += samples;
        Ok(())
    }

    /// Progressive rendering for interactive use: submit about `ray_budget`
    /// rays of work (always whole bands of rows, at least one) and return
    /// without waiting. Samples are added one at a time, band by band;
    /// [`display`](Self::display) shows each pixel averaged over its own
    /// samples. Returns the rays submitted at most (camera rays and every
    /// shadow ray the plan counts: Dispatch::rays).
    pub fn step(&mut self, ray_budget: u64) -> Result<u64, RenderError> {
        self.check_lost()?;
        let settings = self.settings()?;
        let base = self.base_params(&settings)?;
        if self.frame.progress.pending.is_empty() {
            self.frame.progress = Progress {
                pending: self.plan(&settings, 1),
                ..Progress::default()
            };
        }
        let p = &mut self.frame.progress;
        let mut budget = ray_budget;
        let mut submitted = 0u64;
        let mut batch = Vec::new();
        while p.next < p.pending.len() {
            // One band: every chunk of lights for the same rows.
            let first = p.pending[p.next];
            let band_end = p.pending[p.next..]
                .iter()
                .position(|d| d.row != first.row)
                .map_or(p.pending.len(), |k| p.next + k);
            let band = &p.pending[p.next..band_end];
            let rays: u64 = band.iter().map(|d| d.rays(settings.width)).sum();
            if !batch.is_empty() && rays > budget {
                break;
            }
            budget = budget.saturating_sub(rays);
            submitted += rays;
            batch.extend_from_slice(band);
            p.rows_ahead = first.row + first.rows;
            p.next = band_end;
        }
        if p.next == p.pending.len() {
            self.frame.progress = Progress::default();
            self.frame.samples_done += 1;
        }
        validated(&self.device, || {
            for chunk in batch.chunks(DISPATCHES_PER_SUBMIT) {
                self.submit(&settings, &base, chunk);
            }
            Ok(submitted)
        })
    }
}
