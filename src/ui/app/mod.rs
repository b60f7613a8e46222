//! The winit glue: window, wgpu surface, egui-winit input, egui-wgpu for the
//! panels, and our [`Renderer`] drawing the scene into an offscreen texture
//! that egui shows in the central area (the same renderer as headless).

mod actions;
mod drills;
mod frame;
mod gpu;
mod recording;
mod scene;

use std::path::PathBuf;
use std::time::Instant;

use winit::application::ApplicationHandler;
use winit::event::WindowEvent;
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::window::WindowId;

use super::model::Model;
use super::settings::Settings;
use super::UiError;
use crate::render::ViewLayout;
use crate::scenario::Scenario;
use gpu::Gpu;
use recording::Recording;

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
    /// Open the Compare window at start.
    pub compare: bool,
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

/// winit's OS errors start with the source location; keep the message.
fn os_message(text: &str) -> String {
    text.rsplit_once(".rs:")
        .and_then(|(_, rest)| rest.split_once(": "))
        .map_or(text, |(_, message)| message)
        .trim_end_matches('.')
        .to_string()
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
        if options.compare {
            let (scenario, revision) = (model.scenario.clone(), model.revision);
            model.compare.open_for(&scenario, revision);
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

    /// One frame: the clock and drills, the drawing (`frame.rs`), then a
    /// step of a recording in progress and the exit after a last screenshot.
    fn redraw(&mut self, event_loop: &ActiveEventLoop) -> Result<(), UiError> {
        let now = Instant::now();
        self.advance(now);
        let Some(mut gpu) = self.gpu.take() else {
            return Ok(());
        };
        let drawn = self.draw(&mut gpu, now);
        self.gpu = Some(gpu);
        let Some(stages) = drawn? else {
            return Ok(());
        };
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

impl ApplicationHandler<RepaintRequest> for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.gpu.is_some() {
            return;
        }
        let size = self.options.size.unwrap_or(self.settings.window_size);
        match Gpu::new(event_loop, &self.egui_ctx, size, self.timing_log) {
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
