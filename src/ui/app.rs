//! The winit glue: window, wgpu surface, egui-winit input, egui-wgpu for the
//! panels, and our [`Renderer`] drawing the scene into an offscreen texture
//! that egui shows in the central area (the same renderer as headless).

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use winit::application::ApplicationHandler;
use winit::dpi::LogicalSize;
use winit::event::WindowEvent;
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::window::{Window, WindowId};

use super::canvas::Canvas;
use super::capture::{read_texture_rgba, ColorTarget};
use super::damage::Damage;
use super::model::{Model, RecordingStatus};
use super::panels::{self, Action, AtlasImage, SceneImage};
use super::present::Presenter;
use super::settings::Settings;
use super::UiError;
use crate::headless::scene_input;
use crate::render::encode::{self, ApngWriter, FrameSink, GifWriter, SequenceWriter};
use crate::render::{
    FrameState, HeatmapRenderer, PredictedPath, Renderer, SceneInput, Theme, ViewLayout,
};
use crate::scenario::Scenario;

/// Colour format of the scene texture egui samples.
/// The scene texture's format: sRGB, so that blending happens in linear light
/// exactly as in headless frames; egui samples it through an `Rgba8Unorm`
/// view. Adapters that cannot view a texture in another format (some GL
/// drivers) get `Rgba8Unorm` instead, blended in gamma space.
const SCENE_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;

/// How the app is started (from `intertrack gui`).
#[derive(Clone, Debug)]
pub struct GuiOptions {
    /// The scenario to open; `None` restores the last one (or the paper's).
    pub scenario: Option<Scenario>,
    /// Where it came from.
    pub scenario_path: Option<PathBuf>,
    /// Inner window size in logical points; `None` uses the remembered one.
    pub size: Option<[u32; 2]>,
    /// Start playing at once.
    pub play: bool,
    /// Quit after this many wall seconds.
    pub exit_after: Option<f64>,
    /// Save the whole window's last frame here before quitting.
    pub screenshot: Option<PathBuf>,
    /// Settings file; `None` disables remembering.
    pub settings_path: Option<PathBuf>,
    /// Open the Atlas panel at start (around the scenario's values).
    pub atlas: bool,
}

/// Opens the window and runs until it is closed.
pub fn run(options: GuiOptions) -> Result<(), UiError> {
    let event_loop = EventLoop::<RepaintRequest>::with_user_event()
        .build()
        .map_err(|e| UiError::NoDisplay(os_message(&e.to_string())))?;
    event_loop.set_control_flow(ControlFlow::Wait);
    let settings = options
        .settings_path
        .as_deref()
        .map(Settings::load)
        .unwrap_or_default();
    let mut app = App::new(options, settings);
    // `ctx.request_repaint()` from any thread (a background job reporting
    // progress) wakes the event loop; nothing else repaints an idle window.
    let proxy = event_loop.create_proxy();
    app.egui_ctx.set_request_repaint_callback(move |info| {
        // Fails only once the loop has exited: nothing left to repaint.
        let _ = proxy.send_event(RepaintRequest { delay: info.delay });
    });
    event_loop
        .run_app(&mut app)
        .map_err(|e| UiError::EventLoop(e.to_string()))?;
    match app.fatal.take() {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

/// CPU time per stage of a frame, logged with `INTERTRACK_TIMING`.
struct StageTimer {
    on: bool,
    last: Instant,
    stages: Vec<(&'static str, f64)>,
    /// What egui redrew: "full", or the damaged pixels.
    redrawn: String,
}

impl StageTimer {
    fn new(on: bool) -> Self {
        StageTimer {
            on,
            last: Instant::now(),
            stages: Vec::new(),
            redrawn: String::new(),
        }
    }

    fn mark(&mut self, name: &'static str) {
        if self.on {
            let now = Instant::now();
            self.stages
                .push((name, now.duration_since(self.last).as_secs_f64() * 1e3));
            self.last = now;
        }
    }

    fn report(&self) {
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

/// winit's OS errors start with the source location; keep the message.
fn os_message(text: &str) -> String {
    text.rsplit_once(".rs:")
        .and_then(|(_, rest)| rest.split_once(": "))
        .map_or(text, |(_, message)| message)
        .trim_end_matches('.')
        .to_string()
}

struct Gpu {
    /// First, so that it is dropped (its frame presented) before the surface.
    presenter: Presenter,
    window: Arc<Window>,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    device: wgpu::Device,
    queue: wgpu::Queue,
    egui_renderer: egui_wgpu::Renderer,
    egui_state: egui_winit::State,
    scene_renderer: Renderer,
    scene_target: Option<SceneTarget>,
    /// The atlas heatmap: its renderer (made when first needed), texture,
    /// and what the texture shows (atlas revision, size, dark theme).
    heatmap_renderer: Option<HeatmapRenderer>,
    atlas_target: Option<SceneTarget>,
    atlas_drawn: Option<(u64, [u32; 2], bool)>,
    /// The surface must be configured again before the next frame.
    needs_configure: bool,
    /// The frame the scene target shows (`None`: it must be drawn again).
    scene_drawn: Option<FrameState>,
    /// egui is drawn into this and copied to the surface, redrawing only
    /// what changed (`None` until the first frame, and always where the
    /// surface cannot be copied into: then egui draws the whole surface).
    canvas: Option<Canvas>,
    /// The surface allows copies into it (`COPY_DST`).
    surface_copyable: bool,
}

struct SceneTarget {
    target: ColorTarget,
    egui_id: egui::TextureId,
}

struct Recording {
    writer: SequenceWriter,
    target: ColorTarget,
    times: Vec<f64>,
    next: usize,
    path: PathBuf,
    tmp: PathBuf,
}

/// A repaint asked for through `egui::Context::request_repaint*`, possibly
/// from another thread, sent to the event loop.
#[derive(Clone, Copy, Debug)]
struct RepaintRequest {
    delay: std::time::Duration,
}

/// Whether a window event needs a new frame. egui-winit answers "repaint"
/// for `RedrawRequested` itself; honouring that made an idle window redraw
/// every frame (0.8–1.35 of a core), so that event never asks for another.
fn event_wants_redraw(event: &WindowEvent, egui_wants_repaint: bool) -> bool {
    egui_wants_repaint && !matches!(event, WindowEvent::RedrawRequested)
}

struct App {
    options: GuiOptions,
    settings: Settings,
    model: Model,
    egui_ctx: egui::Context,
    gpu: Option<Gpu>,
    fatal: Option<UiError>,
    started: Instant,
    last_frame: Instant,
    uploaded_revision: u64,
    /// The Monte Carlo band generation whose faint trails the scene has.
    uploaded_band: u64,
    fitted_size: [u32; 2],
    pending_window_shot: Option<PathBuf>,
    exit_after_shot: bool,
    recording: Option<Recording>,
    timing_log: bool,
    autodrag: bool,
    frames: u64,
    fps_window: (Instant, u64),
    repaint_after: Option<std::time::Duration>,
    resize_drill: bool,
    drill_step: usize,
}

impl App {
    fn new(options: GuiOptions, settings: Settings) -> Self {
        let (scenario, path) = match (&options.scenario, &settings.last_scenario_toml) {
            (Some(s), _) => (s.clone(), options.scenario_path.clone()),
            (None, Some(text)) => {
                match Scenario::from_toml_str(text, "<remembered scenario>", &[]) {
                    Ok(s) => (s, settings.last_scenario_path.clone()),
                    Err(_) => (Scenario::paper(), None),
                }
            }
            (None, None) => (Scenario::paper(), None),
        };
        let mut model = Model::new(scenario);
        model.path = path.clone();
        model.path_text = path.map(|p| p.display().to_string()).unwrap_or_default();
        model.view.layout = match settings.layout.as_str() {
            "world" => ViewLayout::World,
            "phase" => ViewLayout::Phase,
            _ => ViewLayout::Both,
        };
        model.view.dark = settings.dark;
        model.set_ghost(settings.ghost);
        if options.play {
            model.clock.playing = true;
        }
        if options.atlas {
            let scenario = model.scenario.clone();
            model.atlas.open_around(&scenario);
        }
        let now = Instant::now();
        App {
            options,
            settings,
            model,
            egui_ctx: egui::Context::default(),
            gpu: None,
            fatal: None,
            started: now,
            last_frame: now,
            uploaded_revision: 0,
            uploaded_band: 0,
            fitted_size: [0, 0],
            pending_window_shot: None,
            exit_after_shot: false,
            recording: None,
            timing_log: std::env::var_os("INTERTRACK_TIMING").is_some(),
            autodrag: std::env::var_os("INTERTRACK_AUTODRAG").is_some(),
            frames: 0,
            fps_window: (now, 0),
            repaint_after: None,
            resize_drill: std::env::var_os("INTERTRACK_RESIZE_DRILL").is_some(),
            drill_step: 0,
        }
    }

    fn init_gpu(&mut self, event_loop: &ActiveEventLoop) -> Result<Gpu, UiError> {
        let size = self.options.size.unwrap_or(self.settings.window_size);
        let attributes = Window::default_attributes()
            .with_title("intertrack — intermittent tracking control")
            .with_inner_size(LogicalSize::new(size[0].max(320), size[1].max(240)))
            .with_min_inner_size(LogicalSize::new(320, 240));
        let window = Arc::new(
            event_loop
                .create_window(attributes)
                .map_err(|e| UiError::NoDisplay(os_message(&e.to_string())))?,
        );
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_with_display_handle(
            Box::new(event_loop.owned_display_handle()),
        ));
        let surface = instance
            .create_surface(window.clone())
            .map_err(|e| UiError::Gpu(format!("cannot create a surface: {e}")))?;
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            force_fallback_adapter: false,
            compatible_surface: Some(&surface),
            apply_limit_buckets: false,
        }))
        .map_err(|e| {
            UiError::Gpu(format!(
                "no GPU adapter for the window ({e}); on Debian: apt-get install mesa-vulkan-drivers"
            ))
        })?;
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("intertrack gui"),
            required_features: wgpu::Features::empty(),
            required_limits: wgpu::Limits::downlevel_defaults().using_resolution(adapter.limits()),
            ..Default::default()
        }))
        .map_err(|e| UiError::Gpu(format!("cannot create a GPU device: {e}")))?;
        let caps = surface.get_capabilities(&adapter);
        let format = egui_wgpu::preferred_framebuffer_format(&caps.formats)
            .map_err(|e| UiError::Gpu(format!("no usable surface format: {e}")))?;
        let inner = window.inner_size();
        // COPY_DST: egui's canvas is copied in (see `ui::canvas`).
        let surface_copyable = caps.usages.contains(wgpu::TextureUsages::COPY_DST);
        let config = wgpu::SurfaceConfiguration {
            usage: if surface_copyable {
                wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_DST
            } else {
                wgpu::TextureUsages::RENDER_ATTACHMENT
            },
            format,
            width: inner.width.max(1),
            height: inner.height.max(1),
            present_mode: wgpu::PresentMode::AutoVsync,
            desired_maximum_frame_latency: 2,
            alpha_mode: caps
                .alpha_modes
                .first()
                .copied()
                .unwrap_or(wgpu::CompositeAlphaMode::Auto),
            view_formats: vec![],
            color_space: wgpu::SurfaceColorSpace::Auto,
        };
        if inner.width > 0 && inner.height > 0 {
            surface.configure(&device, &config);
        }
        let egui_renderer =
            egui_wgpu::Renderer::new(&device, format, egui_wgpu::RendererOptions::default());
        let scene_format = if adapter
            .get_downlevel_capabilities()
            .flags
            .contains(wgpu::DownlevelFlags::VIEW_FORMATS)
        {
            SCENE_FORMAT
        } else {
            SCENE_FORMAT.remove_srgb_suffix()
        };
        let flags = adapter.get_texture_format_features(scene_format).flags;
        // 4× where it is cheap; on a CPU rasterizer it triples the frame time
        // and adds nothing visible (lines and fill edges have analytic coverage).
        let cpu = adapter.get_info().device_type == wgpu::DeviceType::Cpu;
        let msaa = if flags.sample_count_supported(4) && !cpu {
            4
        } else {
            1
        };
        let scene_renderer = Renderer::new(&device, &queue, scene_format, msaa);
        let max_side = device.limits().max_texture_dimension_2d as usize;
        let egui_state = egui_winit::State::new(
            self.egui_ctx.clone(),
            egui::ViewportId::ROOT,
            &window,
            Some(window.scale_factor() as f32),
            None,
            Some(max_side),
        );
        let info = adapter.get_info();
        if self.timing_log {
            eprintln!(
                "intertrack gui: adapter {} ({:?}), surface {:?}, msaa {msaa}",
                info.name, info.backend, format
            );
        }
        Ok(Gpu {
            presenter: Presenter::new(&queue),
            window,
            surface,
            config,
            device,
            queue,
            egui_renderer,
            egui_state,
            scene_renderer,
            scene_target: None,
            heatmap_renderer: None,
            atlas_target: None,
            atlas_drawn: None,
            needs_configure: false,
            scene_drawn: None,
            canvas: None,
            surface_copyable,
        })
    }

    fn redraw(&mut self, event_loop: &ActiveEventLoop) -> Result<(), UiError> {
        let now = Instant::now();
        let wall_dt = now.duration_since(self.last_frame).as_secs_f64();
        self.last_frame = now;
        if self.recording.is_none() {
            self.model.clock.advance(wall_dt.min(0.25));
        }
        if self.autodrag {
            // Benchmark: move Δ every frame, as a slider drag would.
            let phase = (self.frames as f64 * 0.05).sin();
            self.model.edit(|q| {
                if let crate::sim::Schedule::Periodic { period, width } = &mut q.schedule {
                    *width = *period * (0.5 + 0.4 * phase);
                }
            });
        }
        if let Some(limit) = self.options.exit_after {
            if now.duration_since(self.started).as_secs_f64() >= limit && !self.exit_after_shot {
                self.exit_after_shot = true;
                if let Some(path) = self.options.screenshot.clone() {
                    self.pending_window_shot = Some(path);
                }
            }
        }
        let Some(gpu) = self.gpu.as_mut() else {
            return Ok(());
        };
        if self.resize_drill {
            // Test drill (INTERTRACK_RESIZE_DRILL): shrink to almost nothing
            // and back while playing, then end at the size asked for.
            let t = now.duration_since(self.started).as_secs_f64();
            let step = (t / 0.4) as usize;
            if step != self.drill_step {
                self.drill_step = step;
                let size = self.options.size.unwrap_or(self.settings.window_size);
                let sizes = [[900, 640], [24, 16], [640, 900], [1, 1]];
                let s = sizes.get(step.wrapping_sub(1)).copied().unwrap_or(size);
                let _ = gpu.window.request_inner_size(LogicalSize::new(s[0], s[1]));
            }
        }
        let inner = gpu.window.inner_size();
        if inner.width == 0 || inner.height == 0 {
            // Minimised: nothing to draw into.
            return Ok(());
        }
        let mut stages = StageTimer::new(self.timing_log);
        if gpu.needs_configure
            || [gpu.config.width, gpu.config.height] != [inner.width, inner.height]
        {
            gpu.config.width = inner.width;
            gpu.config.height = inner.height;
            gpu.presenter.wait();
            gpu.surface.configure(&gpu.device, &gpu.config);
            gpu.needs_configure = false;
        }
        let raw_input = gpu.egui_state.take_egui_input(&gpu.window);
        self.egui_ctx.set_visuals(if self.model.view.dark {
            egui::Visuals::dark()
        } else {
            egui::Visuals::light()
        });
        let ppp = self.egui_ctx.pixels_per_point();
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
        let mut redraw_all = !deltas.set.is_empty();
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

        for action in std::mem::take(&mut ui_out.actions) {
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
                                &gpu.device,
                                gpu.scene_renderer.target_format(),
                                &self.model,
                                &path,
                                fps,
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

        // The scene: (re)create the target, upload a new run, fit, draw.
        let want = ui_out.scene_size_px.unwrap_or([1, 1]);
        // At least 16 px: the renderer's split layout needs ≥ 2 px of width
        // (a 1-px target puts the phase view outside it).
        let want = [want[0].clamp(16, 8192), want[1].clamp(16, 8192)];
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
        if self.model.cameras.fit_requested || self.fitted_size != want {
            if let Some(scene) = gpu.scene_renderer.scene() {
                let fit = FrameState::fit(scene, want, self.model.view.layout, 0);
                self.model.cameras.world = fit.world_camera;
                self.model.cameras.phase = fit.phase_camera;
                self.model.cameras.fit_requested = false;
                self.fitted_size = want;
            }
        }
        self.model.apply_follow();
        let frame = frame_state(&self.model, want, ppp);
        let mut encoder = gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("intertrack gui frame"),
            });
        let mut extra = Vec::new();
        stages.mark("ui");
        // Textures whose content this frame changes (egui must show them again).
        let mut changed_textures = Vec::new();
        // The scene is drawn again only when its frame or its run changed:
        // the same inputs draw the same pixels.
        if let Some(st) = gpu.scene_target.as_ref() {
            if gpu.scene_drawn.as_ref() != Some(&frame) {
                gpu.scene_renderer.prepare(&gpu.device, &gpu.queue, &frame);
                extra = gpu.scene_renderer.encode(
                    &gpu.device,
                    &gpu.queue,
                    &mut encoder,
                    &st.target.view,
                );
                gpu.scene_drawn = Some(frame.clone());
                changed_textures.push(st.egui_id);
            }
        }

        stages.mark("scene");
        if let Some(want) = ui_out.atlas_size_px {
            let want = [want[0].clamp(16, 8192), want[1].clamp(16, 8192)];
            let (buffers, drawn) = draw_atlas(gpu, &self.model, want, ppp, &mut encoder)?;
            extra.extend(buffers);
            if let (true, Some(at)) = (drawn, &gpu.atlas_target) {
                changed_textures.push(at.egui_id);
            }
            stages.mark("atlas");
        }

        // What changed in the window since the last frame it showed.
        let size_px = [gpu.config.width, gpu.config.height];
        let damage = gpu.canvas.as_mut().map(|canvas| {
            canvas.tracker.update(
                &full_output.shapes,
                size_px,
                full_output.pixels_per_point,
                |id| changed_textures.contains(&id),
                std::mem::take(&mut redraw_all),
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
        let surface_texture = match gpu.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(t) => Some(t),
            wgpu::CurrentSurfaceTexture::Suboptimal(t) => {
                // Draw this frame; reconfigure before the next one (never
                // while holding the texture).
                gpu.needs_configure = true;
                Some(t)
            }
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                // (No present is in flight: waited for above.)
                gpu.surface.configure(&gpu.device, &gpu.config);
                gpu.window.request_redraw();
                None
            }
            _ => {
                gpu.window.request_redraw();
                None
            }
        };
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
            let result = read_texture_rgba(&gpu.device, &gpu.queue, &target)
                .map_err(|e| e.to_string())
                .and_then(|img| encode::write_png(&path, &img).map_err(|e| e.to_string()));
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
        self.step_recording()?;
        if self.frames % 30 == 0 {
            stages.report();
        }
        self.frames += 1;
        self.count_fps(now);
        if self.exit_after_shot && self.pending_window_shot.is_none() {
            self.abandon_recording();
            self.save_settings();
            event_loop.exit();
        }
        Ok(())
    }

    fn count_fps(&mut self, now: Instant) {
        let (since, frames) = self.fps_window;
        let elapsed = now.duration_since(since).as_secs_f64();
        if elapsed >= 1.0 {
            if self.timing_log {
                eprintln!(
                    "fps: {:.1} ({} frames in {:.2} s)",
                    (self.frames - frames) as f64 / elapsed,
                    self.frames - frames,
                    elapsed
                );
            }
            self.fps_window = (now, self.frames);
        }
    }

    /// Renders a few frames of a recording in progress (fixed sim-time steps,
    /// independent of the display's refresh).
    fn step_recording(&mut self) -> Result<(), UiError> {
        let (Some(gpu), Some(rec)) = (self.gpu.as_mut(), self.recording.as_mut()) else {
            return Ok(());
        };
        let dt = self.model.scenario.options.sample_dt;
        let n = self.model.run.as_ref().map_or(0, |r| r.samples.len());
        let mut failed = None;
        // A few frames per displayed frame keeps the window responsive.
        for _ in 0..2 {
            let Some(&t) = rec.times.get(rec.next) else {
                break;
            };
            let mut frame = frame_state(
                &self.model,
                rec.target.size(),
                self.egui_ctx.pixels_per_point(),
            );
            frame.sample = ((t / dt).round().max(0.0) as usize).min(n.saturating_sub(1));
            gpu.scene_renderer.prepare(&gpu.device, &gpu.queue, &frame);
            gpu.scene_renderer
                .render(&gpu.device, &gpu.queue, &rec.target.view);
            match read_texture_rgba(&gpu.device, &gpu.queue, &rec.target)
                .map_err(|e| e.to_string())
                .and_then(|img| rec.writer.push(img).map_err(|e| e.to_string()))
            {
                Ok(()) => rec.next += 1,
                Err(e) => {
                    failed = Some(e);
                    break;
                }
            }
        }
        if let Some(status) = self.model.recording.as_mut() {
            status.done = rec.next;
        }
        let finished = rec.next >= rec.times.len();
        if failed.is_some() || finished {
            let mut rec = match self.recording.take() {
                Some(r) => r,
                None => return Ok(()),
            };
            let result = match failed {
                Some(e) => Err(e),
                None => rec
                    .writer
                    .finish()
                    .map_err(|e| e.to_string())
                    .and_then(|()| std::fs::rename(&rec.tmp, &rec.path).map_err(|e| e.to_string())),
            };
            self.model.recording = None;
            self.model.status = match result {
                Ok(()) => format!(
                    "recorded {} frames to {}",
                    rec.times.len(),
                    rec.path.display()
                ),
                Err(e) => {
                    let _ = std::fs::remove_file(&rec.tmp);
                    format!("error: recording: {e}")
                }
            };
        }
        Ok(())
    }

    /// Drops an unfinished recording (and its temporary file) when quitting.
    fn abandon_recording(&mut self) {
        if let Some(rec) = self.recording.take() {
            drop(rec.writer);
            let _ = std::fs::remove_file(&rec.tmp);
            eprintln!(
                "intertrack gui: recording to {} abandoned at frame {}/{}",
                rec.path.display(),
                rec.next,
                rec.times.len()
            );
        }
    }

    fn save_settings(&mut self) {
        let Some(path) = self.options.settings_path.clone() else {
            return;
        };
        if let Some(gpu) = &self.gpu {
            let size = gpu
                .window
                .inner_size()
                .to_logical::<f64>(gpu.window.scale_factor());
            if size.width >= 1.0 && size.height >= 1.0 {
                self.settings.window_size = [size.width as u32, size.height as u32];
            }
        }
        self.settings.layout = match self.model.view.layout {
            ViewLayout::World => "world",
            ViewLayout::Phase => "phase",
            ViewLayout::Both => "both",
        }
        .into();
        self.settings.dark = self.model.view.dark;
        self.settings.ghost = self.model.view.ghost;
        self.settings.last_scenario_toml = Some(self.model.scenario.to_toml());
        self.settings.last_scenario_path = self.model.path.clone();
        if let Err(e) = self.settings.save(&path) {
            eprintln!("intertrack gui: could not remember settings: {e}");
        }
    }
}

/// The renderer's input for the model's run, with the baseline as the ghost path.
fn scene_for_upload(model: &Model) -> Option<SceneInput> {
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
fn frame_state(model: &Model, size_px: [u32; 2], scale: f32) -> FrameState {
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

fn start_recording(
    device: &wgpu::Device,
    format: wgpu::TextureFormat,
    model: &Model,
    path: &Path,
    fps: u32,
    size: [u32; 2],
) -> Result<Recording, String> {
    let fps = fps.clamp(1, 100);
    let t_end = model.scenario.options.t_end;
    let n = (t_end * f64::from(fps) + 1e-9).floor() as usize + 1;
    let times: Vec<f64> = (0..n).map(|i| i as f64 / f64::from(fps)).collect();
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase());
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .ok_or_else(|| format!("{}: not a file name", path.display()))?;
    let tmp = path.with_file_name(format!(".{name}.tmp-{}", std::process::id()));
    let sink: Box<dyn FrameSink> = match ext.as_deref() {
        Some("gif") => Box::new(
            GifWriter::create(&tmp, size[0], size[1], fps as u16).map_err(|e| e.to_string())?,
        ),
        Some("apng") | Some("png") => Box::new(
            ApngWriter::create(&tmp, size[0], size[1], n as u32, fps as u16)
                .map_err(|e| e.to_string())?,
        ),
        _ => return Err(format!("{}: use a .gif or .apng file", path.display())),
    };
    let target = ColorTarget::new(device, format, size, false).map_err(|e| e.to_string())?;
    Ok(Recording {
        writer: SequenceWriter::spawn(sink, 4),
        target,
        times,
        next: 0,
        path: path.to_path_buf(),
        tmp,
    })
}

impl ApplicationHandler<RepaintRequest> for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.gpu.is_some() {
            return;
        }
        match self.init_gpu(event_loop) {
            Ok(gpu) => {
                gpu.window.request_redraw();
                self.gpu = Some(gpu);
                self.started = Instant::now();
                self.last_frame = self.started;
            }
            Err(e) => {
                self.fatal = Some(e);
                event_loop.exit();
            }
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        let Some(gpu) = self.gpu.as_mut() else {
            return;
        };
        let response = gpu.egui_state.on_window_event(&gpu.window, &event);
        if event_wants_redraw(&event, response.repaint) {
            gpu.window.request_redraw();
        }
        match event {
            WindowEvent::CloseRequested => {
                match self.options.screenshot.clone() {
                    // Capture one last frame, then quit (see `redraw`).
                    Some(path) if !self.exit_after_shot => {
                        self.exit_after_shot = true;
                        self.pending_window_shot = Some(path);
                        gpu.window.request_redraw();
                    }
                    _ => {
                        self.abandon_recording();
                        self.save_settings();
                        event_loop.exit();
                    }
                }
            }
            WindowEvent::Resized(_) => {
                // `redraw` reconfigures the surface to the new size (a zero
                // size, when minimised, skips drawing).
                gpu.window.request_redraw();
            }
            WindowEvent::ScaleFactorChanged { .. } => gpu.window.request_redraw(),
            WindowEvent::RedrawRequested => {
                if let Err(e) = self.redraw(event_loop) {
                    self.fatal = Some(e);
                    event_loop.exit();
                }
            }
            _ => {}
        }
    }

    fn new_events(&mut self, _event_loop: &ActiveEventLoop, cause: winit::event::StartCause) {
        if let (winit::event::StartCause::ResumeTimeReached { .. }, Some(gpu)) = (cause, &self.gpu)
        {
            gpu.window.request_redraw();
        }
    }

    fn user_event(&mut self, _event_loop: &ActiveEventLoop, request: RepaintRequest) {
        let Some(gpu) = self.gpu.as_ref() else {
            return;
        };
        if request.delay.is_zero() {
            gpu.window.request_redraw();
        } else {
            // `about_to_wait` turns this into a wake-up time.
            self.repaint_after = Some(match self.repaint_after {
                Some(d) => d.min(request.delay),
                None => request.delay,
            });
        }
    }

    fn about_to_wait(&mut self, event_loop: &ActiveEventLoop) {
        let Some(gpu) = self.gpu.as_ref() else {
            return;
        };
        let busy = self.model.clock.playing
            || self.resize_drill
            || self.recording.is_some()
            || self.autodrag
            || self.options.exit_after.is_some()
            || self.pending_window_shot.is_some();
        if busy {
            gpu.window.request_redraw();
            event_loop.set_control_flow(ControlFlow::Poll);
        } else {
            match self.repaint_after {
                Some(d) if d.is_zero() => {
                    gpu.window.request_redraw();
                    event_loop.set_control_flow(ControlFlow::Wait);
                }
                Some(d) if d < std::time::Duration::from_secs(3600) => {
                    event_loop.set_control_flow(ControlFlow::WaitUntil(Instant::now() + d));
                }
                _ => event_loop.set_control_flow(ControlFlow::Wait),
            }
        }
    }
}

/// Redraws the atlas heatmap into its texture (created or resized to
/// `size`) when the atlas, the size or the theme changed since last time.
fn draw_atlas(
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

/// egui's render pass into `view`, cleared to `clear`.
fn egui_pass(
    encoder: &mut wgpu::CommandEncoder,
    view: &wgpu::TextureView,
    clear: wgpu::Color,
) -> wgpu::RenderPass<'static> {
    crate::render::begin_pass(encoder, "egui", view, None, wgpu::LoadOp::Clear(clear))
}

#[cfg(test)]
mod tests {
    use super::event_wants_redraw;
    use winit::event::WindowEvent;

    /// egui-winit asks for a repaint on `RedrawRequested`; answering it
    /// redrew an idle window forever.
    #[test]
    fn a_redraw_does_not_ask_for_another() {
        assert!(!event_wants_redraw(&WindowEvent::RedrawRequested, true));
        assert!(event_wants_redraw(&WindowEvent::Focused(true), true));
        assert!(!event_wants_redraw(&WindowEvent::Focused(true), false));
    }
}
