//! The window's GPU side: surface, device, egui-wgpu and our renderers, set
//! up once when the window opens.

use std::sync::Arc;

use winit::dpi::LogicalSize;
use winit::event_loop::ActiveEventLoop;
use winit::window::Window;

use super::os_message;
use crate::render::{FrameState, HeatmapRenderer, Renderer};
use crate::ui::canvas::Canvas;
use crate::ui::capture::ColorTarget;
use crate::ui::present::Presenter;
use crate::ui::UiError;

/// Colour format of the scene texture egui samples.
/// The scene texture's format: sRGB, so that blending happens in linear light
/// exactly as in headless frames; egui samples it through an `Rgba8Unorm`
/// view. Adapters that cannot view a texture in another format (some GL
/// drivers) get `Rgba8Unorm` instead, blended in gamma space.
const SCENE_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;

/// The window, its surface and device, and what draws into them.
pub(super) struct Gpu {
    /// First, so that it is dropped (its frame presented) before the surface.
    pub(super) presenter: Presenter,
    pub(super) window: Arc<Window>,
    pub(super) surface: wgpu::Surface<'static>,
    pub(super) config: wgpu::SurfaceConfiguration,
    pub(super) device: wgpu::Device,
    pub(super) queue: wgpu::Queue,
    pub(super) egui_renderer: egui_wgpu::Renderer,
    pub(super) egui_state: egui_winit::State,
    pub(super) scene_renderer: Renderer,
    pub(super) scene_target: Option<SceneTarget>,
    /// The atlas heatmap: its renderer (made when first needed), texture,
    /// and what the texture shows (atlas revision, size, dark theme).
    pub(super) heatmap_renderer: Option<HeatmapRenderer>,
    pub(super) atlas_target: Option<SceneTarget>,
    pub(super) atlas_drawn: Option<(u64, [u32; 2], bool)>,
    /// The surface must be configured again before the next frame.
    pub(super) needs_configure: bool,
    /// The frame the scene target shows (`None`: it must be drawn again).
    pub(super) scene_drawn: Option<FrameState>,
    /// egui is drawn into this and copied to the surface, redrawing only
    /// what changed (`None` until the first frame, and always where the
    /// surface cannot be copied into: then egui draws the whole surface).
    pub(super) canvas: Option<Canvas>,
    /// The surface allows copies into it (`COPY_DST`).
    pub(super) surface_copyable: bool,
}

/// A colour target that egui shows as a texture.
pub(super) struct SceneTarget {
    pub(super) target: ColorTarget,
    pub(super) egui_id: egui::TextureId,
}

impl Gpu {
    /// Opens the window at `size` (logical points) and sets up the surface,
    /// the device and the renderers; `timing_log` reports the adapter.
    pub(super) fn new(
        event_loop: &ActiveEventLoop,
        egui_ctx: &egui::Context,
        size: [u32; 2],
        timing_log: bool,
    ) -> Result<Gpu, UiError> {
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
            egui_ctx.clone(),
            egui::ViewportId::ROOT,
            &window,
            Some(window.scale_factor() as f32),
            None,
            Some(max_side),
        );
        let info = adapter.get_info();
        if timing_log {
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

    /// Configures the surface again where it was lost or the window's size
    /// changed (after the present in flight).
    pub(super) fn configure_if_needed(&mut self, inner: [u32; 2]) {
        if self.needs_configure || [self.config.width, self.config.height] != inner {
            self.config.width = inner[0];
            self.config.height = inner[1];
            self.presenter.wait();
            self.surface.configure(&self.device, &self.config);
            self.needs_configure = false;
        }
    }
}

/// egui's render pass into `view`, cleared to `clear`.
pub(super) fn egui_pass(
    encoder: &mut wgpu::CommandEncoder,
    view: &wgpu::TextureView,
    clear: wgpu::Color,
) -> wgpu::RenderPass<'static> {
    crate::render::begin_pass(encoder, "egui", view, None, wgpu::LoadOp::Clear(clear))
}
