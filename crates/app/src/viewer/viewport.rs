//! The viewer's image: the frame (or the A/B split with its divider), and
//! orbiting, panning and zooming with the mouse.

use eframe::egui;
use mediancut_gpu::Mode;

use super::ViewerApp;

impl ViewerApp {
    pub(super) fn viewport(&mut self, ui: &mut egui::Ui) {
        let available = ui.available_size();
        let aspect = self.view.size.0 as f32 / self.view.size.1 as f32;
        let size = if available.x / available.y > aspect {
            egui::vec2(available.y * aspect, available.y)
        } else {
            egui::vec2(available.x, available.x / aspect)
        };
        let (rect, response) = ui.allocate_exact_size(size, egui::Sense::click_and_drag());
        self.view.image_rect = Some(rect);
        let full = egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0));
        let other_mode = self.other_mode();
        match (&mut self.lanes.split, &self.lanes.other) {
            (None, _) | (_, None) => {
                ui.painter()
                    .image(self.lanes.main.texture_id, rect, full, egui::Color32::WHITE);
            }
            (Some(split), Some(other)) => {
                // Left of the divider this lighting, right of it the other.
                let d = split.divider;
                let x = rect.left() + d * rect.width();
                let left = egui::Rect::from_min_max(rect.min, egui::pos2(x, rect.bottom()));
                let right = egui::Rect::from_min_max(egui::pos2(x, rect.top()), rect.max);
                ui.painter().image(
                    self.lanes.main.texture_id,
                    left,
                    egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(d, 1.0)),
                    egui::Color32::WHITE,
                );
                ui.painter().image(
                    other.texture_id,
                    right,
                    egui::Rect::from_min_max(egui::pos2(d, 0.0), egui::pos2(1.0, 1.0)),
                    egui::Color32::WHITE,
                );
                ui.painter().line_segment(
                    [egui::pos2(x, rect.top()), egui::pos2(x, rect.bottom())],
                    egui::Stroke::new(2.0, egui::Color32::WHITE),
                );
                let name = |m: Mode| match m {
                    Mode::Environment => "Environment",
                    Mode::MedianCut => "Median cut",
                    Mode::Stratified => "Stratified",
                    Mode::Engine => "Engine rig",
                };
                let font = egui::FontId::proportional(14.0);
                ui.painter().text(
                    left.left_top() + egui::vec2(6.0, 4.0),
                    egui::Align2::LEFT_TOP,
                    name(self.lighting.mode),
                    font.clone(),
                    egui::Color32::WHITE,
                );
                ui.painter().text(
                    right.right_top() + egui::vec2(-6.0, 4.0),
                    egui::Align2::RIGHT_TOP,
                    name(other_mode),
                    font,
                    egui::Color32::WHITE,
                );
                // Dragging near the divider moves it instead of the camera:
                // judged where the button went down, since by the time a
                // drag is recognised (a slow frame later) the pointer has moved.
                if response.drag_started()
                    && let Some(p) = ui
                        .input(|i| i.pointer.press_origin())
                        .or(response.interact_pointer_pos())
                {
                    self.lanes.dragging_divider = (p.x - x).abs() < 8.0;
                }
                if self.lanes.dragging_divider {
                    if let Some(p) = response.interact_pointer_pos() {
                        split.divider = ((p.x - rect.left()) / rect.width()).clamp(0.0, 1.0);
                    }
                    if response.drag_stopped() {
                        self.lanes.dragging_divider = false;
                    }
                    return;
                }
            }
        }
        // Orbit (left drag), pan (right or middle drag, or shift), zoom (scroll).
        let delta = response.drag_delta();
        let shift = ui.input(|i| i.modifiers.shift);
        if delta != egui::Vec2::ZERO {
            if response.dragged_by(egui::PointerButton::Primary) && !shift {
                self.view.orbit.yaw -= delta.x * 0.01;
                self.view.orbit.pitch = (self.view.orbit.pitch + delta.y * 0.01).clamp(-1.5, 1.5);
            } else {
                let camera = self.view.orbit.camera();
                let (right, up, _) = camera.basis();
                let scale = self.view.orbit.distance
                    * (0.5 * self.view.orbit.yfov_deg.to_radians()).tan()
                    * 2.0
                    / rect.height();
                self.view.orbit.target += (-right * delta.x + up * delta.y) * scale;
            }
            self.pace.restart = true;
        }
        if response.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            if scroll != 0.0 {
                self.view.orbit.distance *= (-scroll * 0.002).exp();
                self.pace.restart = true;
            }
        }
    }
}
