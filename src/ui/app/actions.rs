//! The panels' requests (`Action`s): screenshots, recording, resetting the
//! settings, carried out with the window's GPU.

use super::gpu::Gpu;
use super::recording::start_recording;
use super::App;
use crate::render::encode;
use crate::ui::capture::read_texture_rgba;
use crate::ui::model::RecordingStatus;
use crate::ui::panels::Action;
use crate::ui::settings::Settings;

impl App {
    /// Carries out this frame's actions, in order; each reports on the
    /// model's status line.
    pub(super) fn apply_actions(&mut self, gpu: &mut Gpu, actions: Vec<Action>) {
        for action in actions {
            match action {
                Action::ScreenshotWindow(path) => self.pending_window_shot = Some(path),
                Action::ScreenshotScene(path) => {
                    self.model.status = match gpu.scene_target.as_ref() {
                        Some(t) => match read_texture_rgba(&gpu.device, &gpu.queue, &t.target)
                            .map_err(|e| e.to_string())
                            .and_then(|img| {
                                encode::write_png(&path, &img).map_err(|e| e.to_string())
                            }) {
                            Ok(()) => format!("saved {}", path.display()),
                            Err(e) => format!("error: screenshot: {e}"),
                        },
                        None => "error: no scene rendered yet".into(),
                    };
                }
                Action::Record { path, fps } => {
                    let size = gpu.scene_target.as_ref().map(|t| t.target.size());
                    match size
                        .ok_or_else(|| "no scene rendered yet".to_string())
                        .and_then(|size| {
                            start_recording(
                                gpu,
                                &self.model,
                                &path,
                                (fps, self.egui_ctx.pixels_per_point()),
                                size,
                            )
                        }) {
                        Ok(rec) => {
                            self.model.recording = Some(RecordingStatus {
                                path: rec.path.clone(),
                                done: 0,
                                total: rec.times.len(),
                            });
                            self.recording = Some(rec);
                        }
                        Err(e) => self.model.status = format!("error: record: {e}"),
                    }
                }
                Action::ResetSettings => {
                    self.settings = Settings::default();
                    self.model.view = Default::default();
                    self.model.set_ghost(true);
                    self.model.cameras.fit_requested = true;
                    if let Some(path) = &self.options.settings_path {
                        let _ = std::fs::remove_file(path);
                    }
                    self.model.status = "settings reset to defaults".into();
                }
            }
        }
    }
}
