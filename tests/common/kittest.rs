//! The app's panels in an egui_kittest harness, and a pointer drag.

use egui::{Pos2, Vec2};
use egui_kittest::Harness;
use intertrack::ui::model::Model;
use intertrack::ui::panels::{self, SceneImage};

/// The panels of `model` in a `width × height` window; the scene area is a
/// placeholder (the scene has its own golden images).
pub fn panels_harness(model: Model, width: f32, height: f32) -> Harness<'static, Model> {
    Harness::builder()
        .with_size(Vec2::new(width, height))
        .build_ui_state(
            |ui, model: &mut Model| {
                let scene = SceneImage {
                    texture: None,
                    size_px: [1, 1],
                };
                let _ = panels::show(ui, model, scene);
            },
            model,
        )
}

/// Presses at `from`, moves to `to` in a few steps, releases.
pub fn drag(h: &mut Harness<'_, Model>, from: Pos2, to: Pos2) {
    h.hover_at(from);
    h.step();
    h.drag_at(from);
    h.step();
    for k in 1..=4 {
        h.hover_at(from + (to - from) * (k as f32 / 4.0));
        h.step();
    }
    h.drop_at(to);
    h.step();
    h.step();
}
