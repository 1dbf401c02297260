//! The viewer's side panels: the lighting toggle and its controls, the
//! file dialogs, statistics and the regions figure of the map.

use std::path::Path;

use eframe::egui;
use mediancut_core::color::luminance_f64;
use mediancut_core::lights::{Placement, regions_figure};
use mediancut_core::partition::Method;
use mediancut_gpu::Mode;

use super::{Dialog, FIGURE_HEIGHT, ViewerApp};

impl ViewerApp {
    pub(super) fn controls(&mut self, ui: &mut egui::Ui) {
        ui.heading("Lighting");
        // The toggle: the centre of the app.
        ui.horizontal(|ui| {
            for (mode, label) in [
                (Mode::Environment, "Environment"),
                (Mode::MedianCut, "Median cut"),
                (Mode::Stratified, "Stratified"),
                (Mode::Engine, "Engine rig"),
            ] {
                if ui
                    .selectable_label(self.lighting.mode == mode, label)
                    .clicked()
                {
                    self.set_mode(mode);
                }
            }
        });
        ui.label("Space toggles");
        let mut split = self.lanes.split.is_some();
        if ui
            .checkbox(&mut split, "A/B split (drag the divider)")
            .changed()
        {
            self.set_split(split);
        }
        let mut difference = self.lanes.split.as_ref().is_some_and(|s| s.difference);
        let toggled = ui
            .add_enabled(
                self.lanes.split.is_some(),
                egui::Checkbox::new(&mut difference, "difference (median cut vs environment)"),
            )
            .changed();
        if toggled && let Some(split) = &mut self.lanes.split {
            split.difference = difference;
        }
        ui.separator();

        ui.label("Median cut lights");
        let mut exponent = (self.lighting.light_count as f32).log2().round() as u32;
        let slider = ui.add(egui::Slider::new(&mut exponent, 0..=12).text("lights 2^k"));
        if slider.changed() {
            self.lighting.light_count = 1 << exponent;
            self.recut();
        }
        ui.horizontal(|ui| {
            let mut n = self.lighting.light_count;
            let drag = ui.add(egui::DragValue::new(&mut n).range(1..=4096).prefix("n = "));
            if drag.changed() && n != self.lighting.light_count {
                self.lighting.light_count = n;
                self.recut();
            }
            if ui.button("/2").clicked() && self.lighting.light_count > 1 {
                self.lighting.light_count /= 2;
                self.recut();
            }
            if ui.button("x2").clicked() && self.lighting.light_count < 4096 {
                self.lighting.light_count *= 2;
                self.recut();
            }
        });
        let before = self.lighting.placement;
        egui::ComboBox::from_label("placement")
            .selected_text(self.lighting.placement.name())
            .show_ui(ui, |ui| {
                for p in [Placement::Centroid, Placement::Center, Placement::Lum2] {
                    ui.selectable_value(&mut self.lighting.placement, p, p.name());
                }
            });
        let methods_before = (self.lighting.method, self.lighting.strata_method);
        method_box(
            ui,
            "method",
            &mut self.lighting.method,
            "how the map is cut into median cut's lights",
        );
        method_box(
            ui,
            "strata",
            &mut self.lighting.strata_method,
            "how the map is cut into stratified lighting's regions (as many as the lights): visibility by default, which splits the region of greatest energy squared times angular spread first",
        );
        if self.lighting.placement != before
            || (self.lighting.method, self.lighting.strata_method) != methods_before
        {
            self.recut();
        }
        ui.horizontal(|ui| {
            let specular = ui
                .checkbox(&mut self.lighting.specular_from_map, "specular from map")
                .on_hover_text("median cut: glossy surfaces reflect the map (one GGX sample a camera sample) instead of n highlights; the lights keep the diffuse lobe");
            // MIS is part of the environment and stratified frames'
            // settings: a change restarts them by itself. The split is the
            // renderer's state.
            ui.checkbox(&mut self.lighting.mis, "MIS")
                .on_hover_text("environment lighting: a BRDF sample beside each map sample, combined by the power heuristic; stratified: the same on narrow specular lobes (roughness below 0.4)");
            ui.checkbox(&mut self.lighting.control_variate, "control variate")
                .on_hover_text("stratified: each region's draw adds the region's unshadowed diffuse light, known exactly, less the draw's own estimate of it: weighted by the pixel's visibility as its other draws saw it: less noise on matte surfaces in the open, none added indoors");
            if specular.changed() {
                self.pace.restart = true;
            }
        });
        ui.separator();

        ui.heading("Image");
        ui.horizontal(|ui| {
            let slider =
                ui.add(egui::Slider::new(&mut self.look.exposure, -10.0..=10.0).text("exposure"));
            if slider.changed() {
                self.look.auto_exposure = false;
                self.look.exposure_pending = false;
            }
            if ui
                .selectable_label(self.look.auto_exposure, "auto")
                .on_hover_text("the objects' median luminance at mid-grey, from the first sample")
                .clicked()
            {
                self.look.auto_exposure = !self.look.auto_exposure;
                self.look.exposure_pending = self.look.auto_exposure;
            }
        });
        ui.horizontal(|ui| {
            let mut stop = self.pace.stop_at.is_some();
            ui.checkbox(&mut stop, "stop at");
            let mut n = self.pace.stop_at.unwrap_or(256);
            ui.add_enabled(
                stop,
                egui::DragValue::new(&mut n).range(1..=65536).suffix(" spp"),
            );
            self.pace.stop_at = stop.then_some(n);
        });
        let rotate = ui.add(
            egui::Slider::new(&mut self.lighting.env_rotate, -180.0..=180.0)
                .text("env rotation (deg)"),
        );
        let scale = ui.add(
            egui::Slider::new(&mut self.lighting.env_scale, 0.0..=10.0)
                .logarithmic(true)
                .text("env scale"),
        );
        if rotate.changed() || scale.changed() {
            self.recut();
        }
        ui.horizontal(|ui| {
            let c = ui.checkbox(&mut self.lighting.clay, "clay");
            let a = ui.add_enabled(
                self.lighting.clay,
                egui::Slider::new(&mut self.lighting.clay_albedo, 0.0..=1.0).text("albedo"),
            );
            if c.changed() || a.changed() {
                self.pace.scene_dirty = true;
            }
        });
        let mut size = self.view.size;
        egui::ComboBox::from_label("resolution")
            .selected_text(format!("{}x{}", size.0, size.1))
            .show_ui(ui, |ui| {
                for s in [(320, 240), (640, 480), (800, 600), (1280, 720)] {
                    ui.selectable_value(&mut size, s, format!("{}x{}", s.0, s.1));
                }
            });
        self.resize(size);
        if ui.button("Reset camera").clicked() {
            self.view.orbit = self.view.home;
            self.pace.restart = true;
        }
        ui.separator();

        ui.heading("Files");
        ui.horizontal(|ui| {
            if ui.button("Open scene...").clicked() {
                self.open_dialog(Dialog::OpenScene);
            }
            if ui.button("Open map...").clicked() {
                self.open_dialog(Dialog::OpenMap);
            }
        });
        ui.horizontal(|ui| {
            if ui.button("Save image...").clicked() {
                self.open_dialog(Dialog::SaveImage);
            }
            if ui.button("Save lights...").clicked() {
                self.open_dialog(Dialog::SaveLights);
            }
        });
        ui.label("Or drop a .gltf/.glb or .exr/.hdr on the window.");
        ui.separator();

        ui.heading("Statistics");
        ui.label(format!("adapter: {}", self.gpu.adapter));
        ui.label(format!("tracer: {}", self.lanes.main.renderer.tracer()));
        ui.label(match self.lanes.main.renderer.camera_raster_side() {
            0 => "camera rays: traced".to_string(),
            k => format!("camera rays: rasterized, {k}x{k} a pixel"),
        });
        ui.label(format!(
            "scene: {} ({} triangles)",
            self.inputs.scene.name,
            self.inputs.scene.triangles.len()
        ));
        ui.label(format!(
            "map: {} ({}x{})",
            self.inputs.map.name,
            self.inputs.map.width(),
            self.inputs.map.height()
        ));
        ui.label(format!("samples: {}", self.samples()));
        ui.label(format!("lights: {}", self.lighting.lights.lights.len()));
        ui.checkbox(&mut self.pace.show_timings, "timings");
        if self.pace.show_timings {
            ui.label(format!("median cut: {:.1} ms", self.lighting.median_cut_ms));
            ui.label(format!("frame: {:.0} ms", self.pace.frame_ms));
            ui.label(format!(
                "rays/s: {:.2} M{}",
                self.pace.rays_per_second / 1e6,
                if self.busy() {
                    ""
                } else {
                    " (while rendering)"
                }
            ));
        }
    }

    pub(super) fn open_dialog(&mut self, kind: Dialog) {
        let mut dialog = match kind {
            Dialog::OpenScene | Dialog::OpenMap => egui_file::FileDialog::open_file(),
            Dialog::SaveImage => egui_file::FileDialog::save_file().default_filename("render.png"),
            Dialog::SaveLights => {
                egui_file::FileDialog::save_file().default_filename("lights.json")
            }
        };
        dialog.open();
        self.panels.dialog = Some((kind, dialog));
    }

    pub(super) fn show_dialog(&mut self, ctx: &egui::Context) {
        let Some((_, dialog)) = &mut self.panels.dialog else {
            return;
        };
        let selected = dialog
            .show(ctx)
            .selected()
            .then(|| dialog.path().map(Path::to_path_buf))
            .flatten();
        let visible = dialog.visible();
        if let Some(path) = selected {
            let (kind, _) = self.panels.dialog.take().expect("dialog is open");
            match kind {
                Dialog::OpenScene | Dialog::OpenMap => self.open(&path),
                Dialog::SaveImage => self.save_image(&path),
                Dialog::SaveLights => self.save_lights(&path),
            }
        } else if !visible {
            self.panels.dialog = None;
        }
    }

    /// The regions of the lighting shown: stratified mode's strata, or
    /// median cut's lights.
    pub(super) fn map_panel(&mut self, ui: &mut egui::Ui) {
        let stratified = self.lighting.mode == Mode::Stratified;
        let set = match stratified {
            true => &self.lighting.strata,
            false => &self.lighting.lights,
        };
        if self
            .panels
            .figure
            .as_ref()
            .is_some_and(|f| f.0 != stratified)
        {
            self.panels.figure = None;
        }
        let (_, figure) = self.panels.figure.get_or_insert_with(|| {
            // A figure at most 1024 wide is plenty for a panel.
            let image = regions_figure(&self.inputs.map, set, None).shrunk(1024);
            let bytes = image.to_srgb8(0.0);
            let color = egui::ColorImage::from_rgba_unmultiplied(
                [image.width() as usize, image.height() as usize],
                &bytes,
            );
            let texture = ui
                .ctx()
                .load_texture("regions", color, egui::TextureOptions::LINEAR);
            (stratified, texture)
        });
        let width = ui.available_width().min(2.0 * FIGURE_HEIGHT);
        ui.add(egui::Image::new((
            figure.id(),
            egui::vec2(width, width / 2.0),
        )));
        let total = luminance_f64(set.map.integral);
        let brightest = set
            .lights
            .iter()
            .map(|l| luminance_f64(l.irradiance))
            .fold(0.0, f64::max);
        if total > 0.0 {
            let what = match stratified {
                true => format!("{} stratified regions ({})", set.lights.len(), set.method),
                false => format!("{} regions ({})", set.lights.len(), set.method),
            };
            ui.label(format!(
                "{what}; brightest {:.1} % of the energy",
                100.0 * brightest / total
            ));
        }
    }
}

/// A box choosing a partition method, labelled `label`.
fn method_box(ui: &mut egui::Ui, label: &str, method: &mut Method, hover: &str) {
    egui::ComboBox::from_label(label)
        .selected_text(method.name())
        .show_ui(ui, |ui| {
            for m in Method::ALL {
                ui.selectable_value(method, m, m.name());
            }
        })
        .response
        .on_hover_text(hover);
}
