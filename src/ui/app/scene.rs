//! The scene and the atlas heatmap, each drawn by our renderer into a
//! texture that egui shows: the targets (re)made at the size the panels ask
//! for, a new run uploaded, the cameras fitted, and a frame drawn only when
//! its inputs changed.

use std::time::Instant;

use super::gpu::{Gpu, SceneTarget};
use super::App;
use crate::headless::scene_input;
use crate::render::{FrameState, HeatmapRenderer, PredictedPath, SceneInput, Theme};
use crate::ui::capture::ColorTarget;
use crate::ui::model::Model;
use crate::ui::UiError;

impl App {
    /// Makes the scene target `want` pixels large (at least 16 × 16: the
    /// renderer's split layout needs ≥ 2 px of width), re-registering it with
    /// egui; a new target must be drawn again.
    pub(super) fn size_scene_target(
        &mut self,
        gpu: &mut Gpu,
        want: [u32; 2],
    ) -> Result<(), UiError> {
        let recreate = gpu
            .scene_target
            .as_ref()
            .is_none_or(|t| t.target.size() != want);
        if recreate {
            let format = gpu.scene_renderer.target_format();
            let target = ColorTarget::new(&gpu.device, format, want, true)?;
            match gpu.scene_target.as_mut() {
                Some(st) => {
                    gpu.egui_renderer.update_egui_texture_from_wgpu_texture(
                        &gpu.device,
                        &target.egui_view,
                        wgpu::FilterMode::Linear,
                        st.egui_id,
                    );
                    st.target = target;
                }
                None => {
                    let egui_id = gpu.egui_renderer.register_native_texture(
                        &gpu.device,
                        &target.egui_view,
                        wgpu::FilterMode::Linear,
                    );
                    gpu.scene_target = Some(SceneTarget { target, egui_id });
                }
            }
            gpu.scene_drawn = None;
        }
        Ok(())
    }

    /// Uploads the model's run (and the Monte Carlo band's trails) when
    /// either changed since the last upload.
    pub(super) fn upload_run(&mut self, gpu: &mut Gpu) {
        let uploaded_now = (self.model.revision, self.model.robot.generation);
        if uploaded_now != (self.uploaded_revision, self.uploaded_band) {
            let started = Instant::now();
            let scene = scene_for_upload(&self.model);
            let convert_ms = started.elapsed().as_secs_f64() * 1e3;
            if let Some(scene) = scene {
                gpu.scene_renderer
                    .set_scene(&gpu.device, &gpu.queue, &scene);
            }
            gpu.scene_drawn = None;
            let upload_ms = started.elapsed().as_secs_f64() * 1e3;
            if self.timing_log {
                let t = self.model.timing;
                eprintln!(
                    "resim+upload: simulate {:.3} ms, baseline {:.3} ms, upload {:.3} ms (scene_input {:.3}), total {:.3} ms",
                    t.simulate_ms,
                    t.baseline_ms,
                    upload_ms,
                    convert_ms,
                    t.simulate_ms + t.baseline_ms + upload_ms
                );
            }
            (self.uploaded_revision, self.uploaded_band) = uploaded_now;
        }
    }

    /// Fits the cameras to the scene when asked to or when the target's
    /// size changed.
    pub(super) fn fit_cameras(&mut self, gpu: &Gpu, want: [u32; 2]) {
        if self.model.cameras.fit_requested || self.fitted_size != want {
            if let Some(scene) = gpu.scene_renderer.scene() {
                let fit = FrameState::fit(scene, want, self.model.view.layout, 0);
                self.model.cameras.world = fit.world_camera;
                self.model.cameras.phase = fit.phase_camera;
                self.model.cameras.fit_requested = false;
                self.fitted_size = want;
            }
        }
    }
}

/// Draws `frame` into the scene target when it differs from the frame the
/// target shows (the same inputs draw the same pixels): the command buffers
/// to submit before `encoder`'s, and whether the texture changed.
pub(super) fn draw_scene(
    gpu: &mut Gpu,
    frame: &FrameState,
    encoder: &mut wgpu::CommandEncoder,
) -> (Vec<wgpu::CommandBuffer>, Option<egui::TextureId>) {
    let Some(st) = gpu.scene_target.as_ref() else {
        return (Vec::new(), None);
    };
    if gpu.scene_drawn.as_ref() == Some(frame) {
        return (Vec::new(), None);
    }
    gpu.scene_renderer.prepare(&gpu.device, &gpu.queue, frame);
    let extra = gpu
        .scene_renderer
        .encode(&gpu.device, &gpu.queue, encoder, &st.target.view);
    gpu.scene_drawn = Some(frame.clone());
    (extra, Some(st.egui_id))
}

/// The renderer's input for the model's run, with the baseline as the ghost path.
pub(super) fn scene_for_upload(model: &Model) -> Option<SceneInput> {
    let run = model.run.as_ref()?;
    let mut scene = scene_input(&model.scenario, run);
    scene.predicted = model
        .baseline
        .as_ref()
        .map(|b| PredictedPath::Points(b.samples.iter().map(|s| s.n.to_array()).collect()));
    scene.predicted_label = Some("N, continuous baseline (ghost)".into());
    if let Some(band) = model
        .robot
        .band
        .as_ref()
        .filter(|_| model.robot.band_is_current(&model.scenario))
    {
        scene.extra_paths = band.trails.clone();
    }
    Some(scene)
}

/// The renderer's per-frame state for the model's view.
pub(super) fn frame_state(model: &Model, size_px: [u32; 2], scale: f32) -> FrameState {
    let view = &model.view;
    FrameState {
        size_px,
        sample: model.sample_index(),
        layout: view.layout,
        world_camera: model.cameras.world,
        phase_camera: model.cameras.phase,
        theme: if view.dark {
            Theme::dark()
        } else {
            Theme::light()
        },
        scale,
        show_grid: view.show_grid,
        show_legend: view.show_legend,
        show_predicted: view.ghost,
        follow_robot: false,
    }
}

/// Redraws the atlas heatmap into its texture (created or resized to
/// `size`) when the atlas, the size or the theme changed since last time.
pub(super) fn draw_atlas(
    gpu: &mut Gpu,
    model: &Model,
    size: [u32; 2],
    ppp: f32,
    encoder: &mut wgpu::CommandEncoder,
) -> Result<(Vec<wgpu::CommandBuffer>, bool), UiError> {
    let format = gpu.scene_renderer.target_format();
    if gpu
        .atlas_target
        .as_ref()
        .is_none_or(|t| t.target.size() != size)
    {
        let target = ColorTarget::new(&gpu.device, format, size, true)?;
        match gpu.atlas_target.as_mut() {
            Some(at) => {
                gpu.egui_renderer.update_egui_texture_from_wgpu_texture(
                    &gpu.device,
                    &target.egui_view,
                    wgpu::FilterMode::Linear,
                    at.egui_id,
                );
                at.target = target;
            }
            None => {
                let egui_id = gpu.egui_renderer.register_native_texture(
                    &gpu.device,
                    &target.egui_view,
                    wgpu::FilterMode::Linear,
                );
                gpu.atlas_target = Some(SceneTarget { target, egui_id });
            }
        }
        gpu.atlas_drawn = None;
    }
    let key = (model.atlas.revision, size, model.view.dark);
    let (Some(input), Some(target)) = (model.atlas.input(), gpu.atlas_target.as_ref()) else {
        // A new target shows nothing yet (egui must show it again).
        return Ok((Vec::new(), gpu.atlas_drawn.is_none()));
    };
    if gpu.atlas_drawn == Some(key) {
        return Ok((Vec::new(), false));
    }
    let renderer = gpu
        .heatmap_renderer
        .get_or_insert_with(|| HeatmapRenderer::new(&gpu.device, format));
    renderer
        .prepare(&gpu.device, &gpu.queue, input, size, ppp, model.view.dark)
        .map_err(|e| UiError::Gpu(format!("atlas heatmap: {e}")))?;
    gpu.atlas_drawn = Some(key);
    Ok((
        renderer.encode(&gpu.device, &gpu.queue, encoder, &target.target.view),
        true,
    ))
}
