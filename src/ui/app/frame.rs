//! One frame of the window: the panels (egui), the actions they ask for,
//! the scene and atlas textures, then what changed painted into the canvas,
//! copied to the surface and presented (and the window screenshot read back).

use std::time::Instant;

use super::gpu::{egui_pass, Gpu};
use super::scene::{draw_atlas, draw_scene, frame_state};
use super::App;
use crate::render::encode;
use crate::ui::canvas::Canvas;
use crate::ui::capture::{read_texture_rgba, ColorTarget};
use crate::ui::damage::Damage;
use crate::ui::panels::{self, AtlasImage, SceneImage};
use crate::ui::UiError;

/// CPU time per stage of a frame, logged with `INTERTRACK_TIMING`.
pub(super) struct StageTimer {
    on: bool,
    last: Instant,
    stages: Vec<(&'static str, f64)>,
    /// What egui redrew: "full", or the damaged pixels.
    redrawn: String,
}

impl StageTimer {
    pub(super) fn new(on: bool) -> Self {
        StageTimer {
            on,
            last: Instant::now(),
            stages: Vec::new(),
            redrawn: String::new(),
        }
    }

    pub(super) fn mark(&mut self, name: &'static str) {
        if self.on {
            let now = Instant::now();
            self.stages
                .push((name, now.duration_since(self.last).as_secs_f64() * 1e3));
            self.last = now;
        }
    }

    pub(super) fn report(&self) {
        if self.on {
            let parts: Vec<String> = self
                .stages
                .iter()
                .map(|(n, ms)| format!("{n} {ms:.1}"))
                .collect();
            eprintln!(
                "frame ms: {}; egui redrew {}",
                parts.join(", "),
                self.redrawn
            );
        }
    }
}

/// What the panels produced this frame.
struct PanelsFrame {
    /// egui's shapes and platform output.
    full_output: egui::FullOutput,
    /// The panels' requests and the sizes they want the textures at.
    ui_out: panels::UiOutput,
    /// A texture egui manages changed (new glyphs): redraw everything.
    redraw_all: bool,
    /// Textures egui frees once this frame is painted.
    to_free: Vec<egui::TextureId>,
}

impl App {
    /// Draws one frame into `gpu`'s window: `None` when there is nothing to
    /// draw into (minimised), else the frame's stage times.
    pub(super) fn draw(
        &mut self,
        gpu: &mut Gpu,
        now: Instant,
    ) -> Result<Option<StageTimer>, UiError> {
        self.resize_drill(gpu, now);
        let inner = gpu.window.inner_size();
        if inner.width == 0 || inner.height == 0 {
            // Minimised: nothing to draw into.
            return Ok(None);
        }
        let mut stages = StageTimer::new(self.timing_log);
        gpu.configure_if_needed([inner.width, inner.height]);
        let mut panels = self.run_panels(gpu);
        self.apply_actions(gpu, std::mem::take(&mut panels.ui_out.actions));

        // The scene: (re)create the target, upload a new run, fit, draw.
        let want = panels.ui_out.scene_size_px.unwrap_or([1, 1]);
        // At least 16 px: the renderer's split layout needs ≥ 2 px of width
        // (a 1-px target puts the phase view outside it).
        let want = [want[0].clamp(16, 8192), want[1].clamp(16, 8192)];
        self.size_scene_target(gpu, want)?;
        self.upload_run(gpu);
        self.fit_cameras(gpu, want);
        self.model.apply_follow();
        let ppp = self.egui_ctx.pixels_per_point();
        let frame = frame_state(&self.model, want, ppp);
        let mut encoder = gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("intertrack gui frame"),
            });
        stages.mark("ui");
        // Textures whose content this frame changes (egui must show them again).
        let mut changed_textures = Vec::new();
        let (mut extra, scene_changed) = draw_scene(gpu, &frame, &mut encoder);
        changed_textures.extend(scene_changed);

        stages.mark("scene");
        if let Some(want) = panels.ui_out.atlas_size_px {
            let want = [want[0].clamp(16, 8192), want[1].clamp(16, 8192)];
            let (buffers, drawn) = draw_atlas(gpu, &self.model, want, ppp, &mut encoder)?;
            extra.extend(buffers);
            if let (true, Some(at)) = (drawn, &gpu.atlas_target) {
                changed_textures.push(at.egui_id);
            }
            stages.mark("atlas");
        }
        self.paint_and_present(gpu, panels, encoder, extra, &changed_textures, &mut stages)?;
        Ok(Some(stages))
    }

    /// Runs the panels on this frame's input, applies egui's texture uploads
    /// (so that no early return drops unapplied deltas) and its platform
    /// output.
    fn run_panels(&mut self, gpu: &mut Gpu) -> PanelsFrame {
        let raw_input = gpu.egui_state.take_egui_input(&gpu.window);
        self.egui_ctx.set_visuals(if self.model.view.dark {
            egui::Visuals::dark()
        } else {
            egui::Visuals::light()
        });
        let scene_image = SceneImage {
            texture: gpu.scene_target.as_ref().map(|t| t.egui_id),
            size_px: gpu
                .scene_target
                .as_ref()
                .map_or([1, 1], |t| t.target.size()),
        };
        let atlas_image = AtlasImage {
            texture: gpu.atlas_target.as_ref().map(|t| t.egui_id),
            size_px: gpu
                .atlas_target
                .as_ref()
                .map_or([1, 1], |t| t.target.size()),
        };
        let mut ui_out = panels::UiOutput::default();
        let model = &mut self.model;
        let mut full_output = self.egui_ctx.run_ui(raw_input, |ui| {
            ui_out = panels::show_with_atlas(ui, model, scene_image, atlas_image);
        });
        // Apply texture uploads now and remember what to free after painting,
        // so that no early return drops unapplied deltas.
        let mut deltas = std::mem::take(&mut full_output.textures_delta);
        // A texture egui manages changed (new glyphs): redraw everything.
        let redraw_all = !deltas.set.is_empty();
        for (id, list) in deltas.set.drain() {
            for delta in list {
                gpu.egui_renderer
                    .update_texture(&gpu.device, &gpu.queue, id, &delta);
            }
        }
        let to_free: Vec<egui::TextureId> = deltas.free.drain().collect();
        gpu.egui_state
            .handle_platform_output(&gpu.window, full_output.platform_output.clone());
        self.repaint_after = full_output
            .viewport_output
            .get(&egui::ViewportId::ROOT)
            .map(|v| v.repaint_delay);
        PanelsFrame {
            full_output,
            ui_out,
            redraw_all,
            to_free,
        }
    }

    /// Paints what changed into the canvas (or everything into the surface),
    /// submits the frame, presents it on the presenter's thread and saves a
    /// pending window screenshot.
    fn paint_and_present(
        &mut self,
        gpu: &mut Gpu,
        panels: PanelsFrame,
        mut encoder: wgpu::CommandEncoder,
        mut extra: Vec<wgpu::CommandBuffer>,
        changed_textures: &[egui::TextureId],
        stages: &mut StageTimer,
    ) -> Result<(), UiError> {
        // What changed in the window since the last frame it showed.
        let size_px = [gpu.config.width, gpu.config.height];
        let PanelsFrame {
            full_output,
            redraw_all,
            to_free,
            ..
        } = panels;
        let damage = gpu.canvas.as_mut().map(|canvas| {
            canvas.tracker.update(
                &full_output.shapes,
                size_px,
                full_output.pixels_per_point,
                |id| changed_textures.contains(&id),
                redraw_all,
            )
        });

        // egui.
        let mut paint_jobs = self
            .egui_ctx
            .tessellate(full_output.shapes, full_output.pixels_per_point);
        let screen = egui_wgpu::ScreenDescriptor {
            size_in_pixels: [gpu.config.width, gpu.config.height],
            pixels_per_point: full_output.pixels_per_point,
        };
        extra.extend(gpu.egui_renderer.update_buffers(
            &gpu.device,
            &gpu.queue,
            &mut encoder,
            &paint_jobs,
            &screen,
        ));
        stages.mark("tessellate");
        // The last frame's present ends before this frame takes a texture.
        gpu.presenter.wait();
        stages.mark("wait");
        let surface_texture = acquire(gpu);
        let surface_view = surface_texture.as_ref().map(|t| {
            t.texture
                .create_view(&wgpu::TextureViewDescriptor::default())
        });
        let shot_target = match self.pending_window_shot.is_some() {
            true => Some(ColorTarget::new(
                &gpu.device,
                gpu.config.format,
                [gpu.config.width, gpu.config.height],
                false,
            )?),
            false => None,
        };
        let clear = if self.model.view.dark {
            wgpu::Color {
                r: 0.01,
                g: 0.01,
                b: 0.012,
                a: 1.0,
            }
        } else {
            wgpu::Color {
                r: 0.9,
                g: 0.9,
                b: 0.9,
                a: 1.0,
            }
        };
        let canvas_fits = gpu
            .canvas
            .as_ref()
            .is_some_and(|c| c.fits(size_px, gpu.config.format, clear));
        match (&surface_texture, gpu.surface_copyable) {
            (Some(surface), true) if canvas_fits => {
                // egui into the canvas, only where something changed; the
                // canvas into the surface (and the screenshot).
                let canvas = gpu.canvas.as_mut().expect("fits");
                let damage = damage.unwrap_or(Damage::Full);
                stages.redrawn = match &damage {
                    Damage::Full => "the whole window".into(),
                    Damage::Rects(r) => {
                        let px: u32 = r.iter().map(|r| (r[2] - r[0]) * (r[3] - r[1])).sum();
                        format!("{px} px in {} rects", r.len())
                    }
                };
                canvas.paint(
                    &mut encoder,
                    &gpu.egui_renderer,
                    &mut paint_jobs,
                    &screen,
                    &damage,
                );
                canvas.copy_to(&mut encoder, &surface.texture);
                if let Some(shot) = &shot_target {
                    canvas.copy_to(&mut encoder, &shot.texture);
                }
            }
            _ => {
                for view in surface_view
                    .iter()
                    .chain(shot_target.as_ref().map(|t| &t.view))
                {
                    stages.redrawn = "the whole window (no canvas)".into();
                    let mut pass = egui_pass(&mut encoder, view, clear);
                    gpu.egui_renderer.render(&mut pass, &paint_jobs, &screen);
                }
                // The next frame draws the whole canvas (made now at this
                // size, when the surface can be copied into).
                gpu.canvas = gpu
                    .surface_copyable
                    .then(|| Canvas::new(&gpu.device, gpu.config.format, size_px, clear));
            }
        }
        stages.mark("acquire");
        gpu.queue
            .submit(extra.into_iter().chain(std::iter::once(encoder.finish())));
        stages.mark("submit");
        gpu.scene_renderer.finish_frame();
        if let Some(h) = gpu.heatmap_renderer.as_mut() {
            h.finish_frame();
        }
        for id in &to_free {
            gpu.egui_renderer.free_texture(id);
        }
        if let Some(t) = surface_texture {
            gpu.window.pre_present_notify();
            gpu.presenter.present(&gpu.queue, t);
        }
        stages.mark("present");
        if let (Some(target), Some(path)) = (shot_target, self.pending_window_shot.take()) {
            self.save_window_shot(gpu, &target, &path);
        }
        Ok(())
    }

    /// Reads the window's last frame back and saves it as PNG; a failure is
    /// fatal for `--screenshot` (the run was asked to leave that file).
    fn save_window_shot(&mut self, gpu: &Gpu, target: &ColorTarget, path: &std::path::Path) {
        let result = read_texture_rgba(&gpu.device, &gpu.queue, target)
            .map_err(|e| e.to_string())
            .and_then(|img| encode::write_png(path, &img).map_err(|e| e.to_string()));
        match result {
            Ok(()) => {
                self.model.status = format!("saved {}", path.display());
                if self.exit_after_shot {
                    eprintln!("intertrack gui: saved the window to {}", path.display());
                }
            }
            Err(e) => {
                let msg = format!("screenshot {}: {e}", path.display());
                self.model.status = format!("error: {msg}");
                if self.exit_after_shot {
                    self.fatal = Some(UiError::Capture(msg));
                }
            }
        }
    }
}

/// The surface's next texture, or `None` when this frame cannot be shown
/// (lost, outdated: configured again and another frame asked for).
fn acquire(gpu: &mut Gpu) -> Option<wgpu::SurfaceTexture> {
    match gpu.surface.get_current_texture() {
        wgpu::CurrentSurfaceTexture::Success(t) => Some(t),
        wgpu::CurrentSurfaceTexture::Suboptimal(t) => {
            // Draw this frame; reconfigure before the next one (never
            // while holding the texture).
            gpu.needs_configure = true;
            Some(t)
        }
        wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
            // (No present is in flight: the caller waited for it.)
            gpu.surface.configure(&gpu.device, &gpu.config);
            gpu.window.request_redraw();
            None
        }
        _ => {
            gpu.window.request_redraw();
            None
        }
    }
}
