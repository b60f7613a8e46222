//! Interactive window on the synthetic demo scene: the same `Renderer` as the
//! headless path, drawing into a winit surface.
//!
//! `cargo run --example render_window`
//!
//! Mouse: drag to pan the view under the cursor, wheel to zoom.
//! Keys: space play/pause, ←/→ step, f follow robot, v cycle views,
//! t light/dark, 0 fit, Esc quit.
use std::sync::Arc;
use std::time::Instant;

use intertrack::render::demo::{demo_scene, DemoParams};
use intertrack::render::interact::{Input, ViewController};
use intertrack::render::{FrameState, Renderer, SceneInput, ViewLayout};
use winit::application::ApplicationHandler;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, EventLoop};
use winit::keyboard::{Key, NamedKey};
use winit::window::{Window, WindowId};

struct Gpu {
    window: Arc<Window>,
    surface: wgpu::Surface<'static>,
    device: wgpu::Device,
    queue: wgpu::Queue,
    config: wgpu::SurfaceConfiguration,
    renderer: Renderer,
}

struct App {
    scene: SceneInput,
    frame: FrameState,
    controller: ViewController,
    gpu: Option<Gpu>,
    cursor: Option<[f64; 2]>,
    dragging: bool,
    last_redraw: Instant,
    frames: u64,
    error: Option<String>,
}

impl App {
    fn init(&mut self, event_loop: &ActiveEventLoop) -> Result<Gpu, String> {
        let window = Arc::new(
            event_loop
                .create_window(Window::default_attributes().with_title("intertrack render"))
                .map_err(|e| e.to_string())?,
        );
        let size = window.inner_size();
        let instance =
            wgpu::Instance::new(wgpu::InstanceDescriptor::new_with_display_handle_from_env(
                Box::new(event_loop.owned_display_handle()),
            ));
        let surface = instance
            .create_surface(window.clone())
            .map_err(|e| e.to_string())?;
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            compatible_surface: Some(&surface),
            ..Default::default()
        }))
        .map_err(|e| format!("no GPU adapter found ({e})"))?;
        let (device, queue) =
            pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor::default()))
                .map_err(|e| e.to_string())?;
        let mut config = surface
            .get_default_config(&adapter, size.width.max(1), size.height.max(1))
            .ok_or("surface not supported by the adapter")?;
        // Prefer an sRGB format: the renderer blends in linear light.
        let caps = surface.get_capabilities(&adapter);
        if let Some(&srgb) = caps.formats.iter().find(|f| f.is_srgb()) {
            config.format = srgb;
        }
        surface.configure(&device, &config);
        let flags = adapter.get_texture_format_features(config.format).flags;
        let samples = if flags.sample_count_supported(4) {
            4
        } else {
            1
        };
        let mut renderer = Renderer::new(&device, &queue, config.format, samples);
        renderer.set_scene(&device, &queue, &self.scene);
        self.frame.size_px = [config.width, config.height];
        self.frame.refit(&self.scene);
        Ok(Gpu {
            window,
            surface,
            device,
            queue,
            config,
            renderer,
        })
    }

    fn input(&mut self, input: Input) {
        self.controller.handle(&mut self.frame, &self.scene, input);
        if let Some(gpu) = &self.gpu {
            gpu.window.request_redraw();
        }
    }

    fn redraw(&mut self) {
        let now = Instant::now();
        let dt = (now - self.last_redraw).as_secs_f64();
        self.last_redraw = now;
        self.controller.advance(&mut self.frame, &self.scene, dt);
        let Some(gpu) = &mut self.gpu else {
            return;
        };
        self.frame.size_px = [gpu.config.width, gpu.config.height];
        let texture = match gpu.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(t)
            | wgpu::CurrentSurfaceTexture::Suboptimal(t) => t,
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                gpu.surface.configure(&gpu.device, &gpu.config);
                gpu.window.request_redraw();
                return;
            }
            _ => {
                gpu.window.request_redraw();
                return;
            }
        };
        let view = texture
            .texture
            .create_view(&wgpu::TextureViewDescriptor::default());
        gpu.renderer.prepare(&gpu.device, &gpu.queue, &self.frame);
        gpu.renderer.render(&gpu.device, &gpu.queue, &view);
        gpu.window.pre_present_notify();
        gpu.queue.present(texture);
        self.frames += 1;
        if self.frames == 1 {
            eprintln!(
                "first frame: {}x{} {:?}, {} MSAA samples",
                gpu.config.width,
                gpu.config.height,
                gpu.config.format,
                gpu.renderer.sample_count()
            );
        }
        if self.controller.playing {
            gpu.window.request_redraw();
        }
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.gpu.is_some() {
            return;
        }
        match self.init(event_loop) {
            Ok(gpu) => {
                gpu.window.request_redraw();
                self.gpu = Some(gpu);
            }
            Err(e) => {
                self.error = Some(e);
                event_loop.exit();
            }
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Resized(size) => {
                if let Some(gpu) = &mut self.gpu {
                    gpu.config.width = size.width.max(1);
                    gpu.config.height = size.height.max(1);
                    gpu.surface.configure(&gpu.device, &gpu.config);
                }
                self.input(Input::Resize([size.width, size.height]));
            }
            WindowEvent::CursorMoved { position, .. } => {
                let at = [position.x, position.y];
                if let (true, Some(prev)) = (self.dragging, self.cursor) {
                    self.input(Input::Drag {
                        at_px: prev,
                        delta_px: [at[0] - prev[0], at[1] - prev[1]],
                    });
                }
                self.cursor = Some(at);
            }
            WindowEvent::MouseInput {
                state,
                button: MouseButton::Left,
                ..
            } => self.dragging = state == ElementState::Pressed,
            WindowEvent::MouseWheel { delta, .. } => {
                let lines = match delta {
                    MouseScrollDelta::LineDelta(_, y) => f64::from(y),
                    MouseScrollDelta::PixelDelta(p) => p.y / 40.0,
                };
                if let Some(at) = self.cursor {
                    self.input(Input::Scroll { at_px: at, lines });
                }
            }
            WindowEvent::KeyboardInput { event, .. } if event.state == ElementState::Pressed => {
                let input = match event.logical_key.as_ref() {
                    Key::Named(NamedKey::Escape) => {
                        event_loop.exit();
                        return;
                    }
                    Key::Named(NamedKey::Space) => Input::PlayPause,
                    Key::Named(NamedKey::ArrowRight) => Input::Step(10),
                    Key::Named(NamedKey::ArrowLeft) => Input::Step(-10),
                    Key::Character("f") => Input::ToggleFollow,
                    Key::Character("v") => Input::CycleLayout,
                    Key::Character("t") => Input::ToggleTheme,
                    Key::Character("0") => Input::Fit,
                    _ => return,
                };
                self.input(input);
            }
            WindowEvent::RedrawRequested => self.redraw(),
            _ => {}
        }
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let scene = demo_scene(&DemoParams::default());
    let frame = FrameState::fit(&scene, [1280, 720], ViewLayout::Both, 0);
    let mut app = App {
        scene,
        frame,
        controller: ViewController::default(),
        gpu: None,
        cursor: None,
        dragging: false,
        last_redraw: Instant::now(),
        frames: 0,
        error: None,
    };
    let event_loop = EventLoop::new()?;
    event_loop.run_app(&mut app)?;
    match app.error {
        Some(e) => Err(e.into()),
        None => Ok(()),
    }
}
