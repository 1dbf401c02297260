//! Which frames the lanes render and how far: the lighting of each side,
//! the toggle and the A/B split, the frame's settings and sample limits,
//! and the work of each egui frame, paced to the adapter's speed.

use crate::engine::EngineInputs;
use mediancut_core::lights::SunOptions;
use mediancut_gpu::pack::engine::CUBE_SIZE;
use std::time::Instant;

use mediancut_gpu::frame::plan::interleave_for;
use mediancut_gpu::{CameraRays, Mode, RenderSettings};

use super::lane::{Lane, Upload};
use super::state::Split;
use super::{
    INITIAL_FRAME_RAYS, MAX_SAMPLES_ENVIRONMENT, MAX_SAMPLES_MEDIAN_CUT, STRATIFIED_CYCLE,
    TARGET_FRAME_SECONDS, ViewerApp,
};

impl ViewerApp {
    /// Lose the GPU device, as a driver reset or a removed GPU would (for
    /// the fault tests: wgpu's `Device::destroy`).
    #[doc(hidden)]
    pub fn lose_device_for_tests(&self) {
        self.gpu.device.destroy();
    }

    /// Samples per pixel accumulated so far (0 once a change has asked for a restart).
    pub fn samples(&self) -> u32 {
        if self.pace.restart || self.pace.scene_dirty {
            0
        } else {
            self.lanes
                .main
                .samples_of(&self.settings(self.lighting.mode))
        }
    }

    /// Samples of the right-hand lighting of the A/B split, when it is on.
    pub fn split_samples(&self) -> Option<u32> {
        self.lanes.split.as_ref().map(|_| match &self.lanes.other {
            Some(lane) if !(self.pace.restart || self.pace.scene_dirty) => {
                lane.samples_of(&self.settings(self.other_mode()))
            }
            _ => 0,
        })
    }

    /// Whether the split shows the median cut side as its difference from the environment side.
    pub fn difference_enabled(&self) -> bool {
        self.lanes.split.as_ref().is_some_and(|s| s.difference)
    }

    /// Where the A/B divider is, as a fraction of the image width.
    pub fn divider(&self) -> Option<f32> {
        self.lanes.split.as_ref().map(|s| s.divider)
    }

    /// Whether the A/B split view is on.
    pub fn split_enabled(&self) -> bool {
        self.lanes.split.is_some()
    }

    /// Turn the A/B split view on or off: left of the divider the current
    /// lighting, right of it the other one, rendered side by side.
    pub fn set_split(&mut self, on: bool) {
        if on == self.lanes.split.is_some() {
            return;
        }
        if !on {
            // The other lane stays: toggling to it resumes its accumulation.
            self.lanes.split = None;
            return;
        }
        if self.ensure_other() {
            self.lanes.split = Some(Split {
                divider: 0.5,
                difference: false,
            });
        }
    }

    /// Make the other lighting's lane if there is none yet (it needs every
    /// upload, the scene included); false, with the error shown, if it
    /// cannot be made.
    pub(super) fn ensure_other(&mut self) -> bool {
        if self.lanes.other.is_some() {
            return true;
        }
        let lane = Lane::new(
            &self.gpu.device,
            &self.gpu.queue,
            &self.gpu.lost,
            &self.gpu.egui_renderer,
            self.view.size,
            self.lanes.main.renderer.tracer(),
        )
        .and_then(|mut lane| {
            // Everything the front lane has, without disturbing its frame.
            let scene = self.shown_scene();
            lane.upload(&Upload {
                scene: Some((&scene, &self.inputs.bvh)),
                map: Some((&self.inputs.map, &self.inputs.sampler)),
            })?;
            Ok(lane)
        });
        match lane {
            Ok(lane) => {
                self.lanes.other = Some(lane);
                true
            }
            Err(e) => {
                self.panels.error = Some(e.to_string());
                false
            }
        }
    }

    /// Toggle between the two lightings: the other lane comes to the
    /// front, with what it had accumulated.
    pub fn toggle_mode(&mut self) {
        if self.ensure_other() {
            let other = self.lanes.other.as_mut().expect("just ensured");
            std::mem::swap(&mut self.lanes.main, other);
            self.lighting.mode = self.other_mode();
        }
    }

    /// The other side of the toggle (and of the A/B split).
    pub fn other_mode(&self) -> Mode {
        match self.lighting.mode {
            Mode::MedianCut => self.lighting.unbiased,
            Mode::Environment | Mode::Stratified | Mode::Engine => Mode::MedianCut,
        }
    }

    /// Show a lighting; an unbiased one becomes the toggle's partner of median cut.
    pub fn set_mode(&mut self, mode: Mode) {
        if mode == self.lighting.mode {
            return;
        }
        match (self.lighting.mode, mode) {
            // Median cut and an unbiased lighting: the toggle.
            (Mode::MedianCut, unbiased) => {
                self.lighting.unbiased = unbiased;
                self.toggle_mode();
            }
            (_, Mode::MedianCut) => self.toggle_mode(),
            // Environment and stratified: the front lane starts the new one.
            (_, unbiased) => {
                self.lighting.unbiased = unbiased;
                self.lighting.mode = unbiased;
            }
        }
    }

    /// The frame of one lighting.
    pub(super) fn settings(&self, mode: Mode) -> RenderSettings {
        RenderSettings {
            mode,
            camera: self.view.orbit.camera(),
            width: self.view.size.0,
            height: self.view.size.1,
            env_transform: self.transform(),
            seed: 0,
            // Median cut's lights are spread over the samples it stops at,
            // so the first frames show the image and the last one completes it.
            // Stratified mode's regions go round in cycles of at most
            // STRATIFIED_CYCLE samples: a frame shows whole cycles but for
            // the last few samples, where a long cycle left part drawn
            // showed a sun's few copies unevenly (as grain) for hundreds
            // of samples; and each sample's several draws give the control
            // variate's beta others to count.
            light_interleave: match mode {
                Mode::MedianCut => interleave_for(
                    self.max_samples(mode),
                    self.lane_showing(mode).renderer.light_count(),
                ),
                Mode::Stratified => interleave_for(
                    self.max_samples(mode),
                    self.lane_showing(mode)
                        .renderer
                        .light_count()
                        .min(STRATIFIED_CYCLE),
                ),
                Mode::Environment | Mode::Engine => 1,
            },
            light_draws: 0,
            mis: matches!(mode, Mode::Environment | Mode::Stratified) && self.lighting.mis,
            specular_from_map: self.lighting.specular_from_map,
            lights_in_environment: false,
            mis_compensation: true,
            control_variate: mode == Mode::Stratified && self.lighting.control_variate,
            // Small dispatches keep the viewer responsive on slow adapters.
            dispatch_rays: INITIAL_FRAME_RAYS / 4,
            camera_rays: CameraRays::Raster,
        }
    }

    /// The lane that shows `mode`: the other lane for the split's right-hand
    /// lighting, else the main one (whose lights `ensure_lights` matches to
    /// its lighting before a frame's settings are taken).
    fn lane_showing(&self, mode: Mode) -> &Lane {
        match &self.lanes.other {
            Some(other) if mode != self.lighting.mode => other,
            _ => &self.lanes.main,
        }
    }

    /// Samples at which accumulation stops: the lighting's own limit, or
    /// the user's "stop at" when lower.
    pub(super) fn limit(&self, lighting_limit: u32) -> u32 {
        match self.pace.stop_at {
            Some(n) if n > 0 => n.min(lighting_limit),
            _ => lighting_limit,
        }
    }

    /// Samples at which a lighting stops, the user's limit included.
    pub(super) fn max_samples(&self, mode: Mode) -> u32 {
        self.limit(match mode {
            Mode::Environment | Mode::Stratified | Mode::Engine => MAX_SAMPLES_ENVIRONMENT,
            Mode::MedianCut => MAX_SAMPLES_MEDIAN_CUT,
        })
    }

    /// One frame of GPU work: restart if needed, add samples, tone-map into the texture.
    pub(super) fn advance(&mut self) {
        if self.pace.scene_dirty {
            self.upload_scene();
        }
        if let Err(e) = self.ensure_engine() {
            self.panels.error = Some(e);
        }
        if let Err(e) = self.advance_lanes() {
            self.panels.error = Some(e.to_string());
        }
    }

    /// Engine mode's rig for the map and transform shown: made when a lane
    /// first shows engine mode (or the map, rotation or scale changed since),
    /// and sent to each lane that shows it.
    pub(super) fn ensure_engine(&mut self) -> Result<(), String> {
        let modes = [self.lighting.mode, self.other_mode()];
        if !modes.contains(&Mode::Engine) {
            return Ok(());
        }
        let key = (
            self.lighting.map_generation,
            self.lighting.env_rotate,
            self.lighting.env_scale,
        );
        if self.lighting.engine.as_ref().map(|e| e.0) != Some(key) {
            let rig =
                EngineInputs::new(&self.inputs.map, &self.transform(), &SunOptions::default())
                    .map_err(|e| e.to_string())?;
            self.panels.log.push(format!(
                "{}: engine rig: {}",
                self.inputs.map.name,
                rig.summary()
            ));
            self.lighting.engine = Some((key, rig));
        }
        let Some((_, rig)) = &self.lighting.engine else {
            return Ok(());
        };
        let lanes = [
            (Some(&mut self.lanes.main), modes[0]),
            (self.lanes.other.as_mut(), modes[1]),
        ];
        for (lane, mode) in lanes {
            if let Some(lane) = lane
                && mode == Mode::Engine
                && lane.engine_key != Some(key)
            {
                rig.upload(&mut lane.renderer, CUBE_SIZE)
                    .map_err(|e| e.to_string())?;
                lane.engine_key = Some(key);
                lane.invalidate();
            }
        }
        Ok(())
    }

    /// The lights of each lane on screen for the lighting it shows
    /// (`modes`: the main lane's, the other's, shown with the split):
    /// stratified mode's strata, or median cut's lights (which the other
    /// lightings do not read).
    fn ensure_lights(
        &mut self,
        modes: [Mode; 2],
        split: bool,
    ) -> Result<(), mediancut_gpu::RenderError> {
        let lighting = &self.lighting;
        let other = self.lanes.other.as_mut().filter(|_| split);
        let lanes = [(Some(&mut self.lanes.main), modes[0]), (other, modes[1])];
        for (lane, mode) in lanes {
            let Some(lane) = lane else { continue };
            let stratified = mode == Mode::Stratified;
            let set = match stratified {
                true => &lighting.strata,
                false => &lighting.lights,
            };
            let key = (lighting.cut_generation, stratified);
            lane.ensure_lights(key, set, &self.inputs.map, &self.inputs.sampler)?;
        }
        Ok(())
    }

    /// The lighting a shown lane waits for while the compiling thread
    /// builds its kernel (`Gpu::compiled`), if any.
    pub(crate) fn waiting_for_kernel(&self) -> Option<Mode> {
        let compiled = self.gpu.compiled.as_ref()?;
        let shown = [
            Some(self.lighting.mode),
            self.lanes.split.is_some().then(|| self.other_mode()),
        ];
        shown
            .into_iter()
            .flatten()
            .find(|&m| !compiled[m as usize].load(std::sync::atomic::Ordering::Acquire))
    }

    pub(super) fn advance_lanes(&mut self) -> Result<(), mediancut_gpu::RenderError> {
        if self.waiting_for_kernel().is_some() {
            return Ok(());
        }
        // Left (or alone) the current lighting, right of the divider the other.
        let modes = [self.lighting.mode, self.other_mode()];
        // With the split on, the two lightings share the frame's work;
        // without it the other lane keeps its frame but does not grow.
        let split = self.lanes.split.is_some();
        if std::mem::take(&mut self.pace.restart) {
            self.lanes.iter_mut().for_each(Lane::invalidate);
        }
        // The lights first: a frame's interleave follows its lane's count.
        // A failed upload is shown and not retried until the cut or the
        // lighting changes; the lanes render on with what they hold.
        if let Err(e) = self.ensure_lights(modes, split) {
            self.panels.error = Some(e.to_string());
        }
        let settings = modes.map(|m| self.settings(m));
        let limits = modes.map(|m| self.max_samples(m));
        let budget = self.pace.frame_rays / if split { 2 } else { 1 };
        self.lanes.main.ensure(settings[0])?;
        self.lanes.main.step(limits[0], budget)?;
        if split && let Some(other) = &mut self.lanes.other {
            other.ensure(settings[1])?;
            other.step(limits[1], budget)?;
        }
        if self.look.exposure_pending && self.lanes.main.renderer.samples_done() >= 1 {
            self.look.exposure_pending = false;
            self.look.exposure = self.read_frame()?.image.auto_exposure();
        }
        let exposure = self.look.exposure;
        let main = &self.lanes.main;
        match (&self.lanes.split, &self.lanes.other) {
            (Some(split), Some(other)) if split.difference => {
                // The difference view: the median cut side shows its relative
                // error against the (converging) unbiased side.
                let (mc, env) = match self.lighting.mode {
                    Mode::MedianCut => (main, other),
                    Mode::Environment | Mode::Stratified | Mode::Engine => (other, main),
                };
                mc.renderer.display_difference(&env.renderer, &mc.view)?;
                env.renderer.display(&env.view, exposure)
            }
            (Some(_), Some(other)) => {
                main.renderer.display(&main.view, exposure)?;
                other.renderer.display(&other.view, exposure)
            }
            _ => main.renderer.display(&main.view, exposure),
        }
    }

    /// Whether either lane still has samples to add.
    pub(crate) fn busy(&self) -> bool {
        self.lanes.main.renderer.samples_done() < self.max_samples(self.lighting.mode)
            || (self.lanes.split.is_some()
                && self.lanes.other.as_ref().is_some_and(|o| {
                    o.renderer.samples_done() < self.max_samples(self.other_mode())
                }))
    }

    pub(super) fn resize(&mut self, size: (u32, u32)) {
        if size == self.view.size {
            return;
        }
        self.view.size = size;
        let (device, egui_renderer) = (self.gpu.device.clone(), self.gpu.egui_renderer.clone());
        for lane in self.lanes.iter_mut() {
            lane.resize(&device, &egui_renderer, size);
        }
        self.pace.restart = true;
    }

    pub(super) fn update_timing(&mut self) {
        let now = Instant::now();
        if let Some(last) = self.pace.last_frame {
            let ms = now.duration_since(last).as_secs_f64() * 1e3;
            self.pace.frame_ms = if self.pace.frame_ms == 0.0 {
                ms
            } else {
                0.9 * self.pace.frame_ms + 0.1 * ms
            };
        }
        self.pace.last_frame = Some(now);
        // Grow the work per frame while frames are quick, shrink it when
        // they are slow: as many rays as the target frame time allows.
        let grow = if self.pace.frame_ms < 1e3 * TARGET_FRAME_SECONDS {
            1.1
        } else {
            0.9
        };
        self.pace.frame_rays =
            ((self.pace.frame_rays as f64 * grow) as u64).clamp(1 << 15, 1 << 26);
        // Rays per second from the GPU's own count, read back without
        // waiting, over the time the renderer had work: an interval in
        // which no ray was added (all samples done) moves the time base on
        // and keeps the last rate, so idling does not dilute it.
        if let Some(count) = self.lanes.main.renderer.poll_ray_count() {
            match self.pace.rays_seen {
                Some((_, previous)) if count == previous && !self.busy() => {
                    self.pace.rays_seen = Some((now, count));
                }
                Some((t, previous)) if count >= previous => {
                    let dt = now.duration_since(t).as_secs_f64();
                    if dt > 0.5 {
                        self.pace.rays_per_second = (count - previous) as f64 / dt;
                        self.pace.rays_seen = Some((now, count));
                    }
                }
                // A restart cleared the count.
                _ => self.pace.rays_seen = Some((now, count)),
            }
        }
    }
}
