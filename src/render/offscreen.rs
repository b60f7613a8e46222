//! Headless rendering: adapter/device without a surface, an offscreen target of
//! any size, and RGBA8 readback.

use std::sync::mpsc;

use super::frame::FrameState;
use super::renderer::Renderer;
use super::scene::SceneInput;
use super::RenderError;

/// Colour format of offscreen targets: 8-bit RGBA, sRGB-encoded.
pub const OFFSCREEN_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;

/// WebGPU requires `bytes_per_row` of texture→buffer copies to be a multiple of this.
pub const COPY_ROW_ALIGN: u32 = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;

/// A headless GPU: instance, adapter, device and queue.
pub struct Headless {
    /// The wgpu instance.
    pub instance: wgpu::Instance,
    /// The chosen adapter (on CI usually `llvmpipe`).
    pub adapter: wgpu::Adapter,
    /// The device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
}

impl Headless {
    /// Creates a device on any adapter (hardware or software; no surface needed).
    pub fn new() -> Result<Self, RenderError> {
        pollster::block_on(Self::new_async())
    }

    /// Async version of [`Headless::new`].
    pub async fn new_async() -> Result<Self, RenderError> {
        Self::create(|_| {}).await
    }

    /// Like [`Headless::new`], with the device's limits changed by `adjust`
    /// (tests use it to run code paths that only large scenes reach, e.g. a
    /// small `max_storage_buffer_binding_size`; limits can only be lowered).
    pub fn with_limits(adjust: impl FnOnce(&mut wgpu::Limits)) -> Result<Self, RenderError> {
        pollster::block_on(Self::create(adjust))
    }

    async fn create(adjust: impl FnOnce(&mut wgpu::Limits)) -> Result<Self, RenderError> {
        // WGPU_BACKEND=gl|vulkan, WGPU_ADAPTER_NAME=... are honoured. Without
        // WGPU_BACKEND, try the primary backends (Vulkan, Metal, DX12) first and
        // only then GL: probing EGL when Vulkan works only prints noise (e.g.
        // Wayland's "XDG_RUNTIME_DIR is invalid") on headless machines.
        let attempts: &[Option<wgpu::Backends>] = if std::env::var_os("WGPU_BACKEND").is_some() {
            &[None]
        } else {
            &[Some(wgpu::Backends::PRIMARY), Some(wgpu::Backends::GL)]
        };
        let mut last_error = String::from("no backend tried");
        let mut found = None;
        for backends in attempts {
            let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
            if let Some(b) = backends {
                desc.backends = *b;
            }
            let instance = wgpu::Instance::new(desc);
            match instance
                .request_adapter(&wgpu::RequestAdapterOptions {
                    power_preference: wgpu::PowerPreference::HighPerformance,
                    force_fallback_adapter: false,
                    compatible_surface: None,
                    apply_limit_buckets: false,
                })
                .await
            {
                Ok(adapter) => {
                    found = Some((instance, adapter));
                    break;
                }
                Err(e) => last_error = e.to_string(),
            }
        }
        let (instance, adapter) = found.ok_or(RenderError::NoAdapter(last_error))?;
        let mut limits = wgpu::Limits::downlevel_defaults().using_resolution(adapter.limits());
        adjust(&mut limits);
        let (device, queue) = adapter
            .request_device(&wgpu::DeviceDescriptor {
                label: Some("intertrack headless"),
                required_features: wgpu::Features::empty(),
                required_limits: limits,
                ..Default::default()
            })
            .await?;
        Ok(Headless {
            instance,
            adapter,
            device,
            queue,
        })
    }

    /// One line describing the adapter, e.g. `llvmpipe (Cpu, Vulkan)`.
    pub fn describe(&self) -> String {
        let info = self.adapter.get_info();
        format!("{} ({:?}, {:?})", info.name, info.device_type, info.backend)
    }

    /// MSAA samples when the user has not chosen: 4 on a GPU, 1 on a CPU
    /// rasterizer (lavapipe, llvmpipe). There 4× costs about three times the
    /// frame (50 ms against 16 ms at 1280×720), and nothing needs it: lines
    /// have analytic coverage, fills are edged with anti-aliased outlines and
    /// egui feathers its own shapes.
    pub fn default_samples(&self) -> u32 {
        if self.adapter.get_info().device_type == wgpu::DeviceType::Cpu {
            1
        } else {
            4
        }
    }

    /// Largest of `wanted` and smaller powers of two that `format` supports for MSAA.
    pub fn sample_count(&self, format: wgpu::TextureFormat, wanted: u32) -> u32 {
        let flags = self.adapter.get_texture_format_features(format).flags;
        let mut n = wanted.max(1).next_power_of_two();
        while n > 1 && !flags.sample_count_supported(n) {
            n /= 2;
        }
        n
    }
}

/// A tightly packed RGBA8 image (sRGB), rows top to bottom.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RgbaImage {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height * 4` bytes.
    pub pixels: Vec<u8>,
}

impl RgbaImage {
    /// RGBA of pixel `(x, y)`.
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 4] {
        let i = ((y * self.width + x) * 4) as usize;
        [
            self.pixels[i],
            self.pixels[i + 1],
            self.pixels[i + 2],
            self.pixels[i + 3],
        ]
    }
}

/// Row pitch of a readback buffer for `width` RGBA8 pixels: padded to 256 bytes.
pub fn padded_bytes_per_row(width: u32) -> u32 {
    let unpadded = width * 4;
    unpadded.div_ceil(COPY_ROW_ALIGN) * COPY_ROW_ALIGN
}

/// An offscreen colour texture of `width × height` plus its readback buffer.
pub struct OffscreenTarget {
    /// The texture rendered into.
    pub texture: wgpu::Texture,
    /// Its view (pass it to [`Renderer::render`]).
    pub view: wgpu::TextureView,
    readback: wgpu::Buffer,
    width: u32,
    height: u32,
}

impl OffscreenTarget {
    /// Creates a target; fails if the size exceeds the device limits or is zero.
    pub fn new(device: &wgpu::Device, width: u32, height: u32) -> Result<Self, RenderError> {
        let max = device.limits().max_texture_dimension_2d;
        if width == 0 || height == 0 || width > max || height > max {
            return Err(RenderError::BadSize { width, height, max });
        }
        // COPY_DST: the renderer copies the views' backgrounds in.
        let (texture, view) = super::texture_2d(
            device,
            "intertrack offscreen",
            [width, height],
            OFFSCREEN_FORMAT,
            wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::COPY_SRC
                | wgpu::TextureUsages::COPY_DST,
            1,
        );
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("intertrack readback"),
            size: u64::from(padded_bytes_per_row(width)) * u64::from(height),
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        Ok(OffscreenTarget {
            texture,
            view,
            readback,
            width,
            height,
        })
    }

    /// `[width, height]`.
    pub fn size(&self) -> [u32; 2] {
        [self.width, self.height]
    }

    /// Copies the texture to the readback buffer and returns tightly packed RGBA8.
    pub fn read_rgba8(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
    ) -> Result<RgbaImage, RenderError> {
        read_texture_rgba8(device, queue, &self.texture, Some(&self.readback))
    }
}

/// Copies a 2-D RGBA8 or BGRA8 `texture` (with `COPY_SRC` usage) into
/// `readback` — a `COPY_DST | MAP_READ` buffer of `padded_bytes_per_row(w) × h`
/// bytes, or a fresh one when `None` — and returns tightly packed RGBA8
/// (BGRA is swizzled). Rows are padded to 256 bytes for the copy and
/// unpadded here.
pub fn read_texture_rgba8(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    texture: &wgpu::Texture,
    readback: Option<&wgpu::Buffer>,
) -> Result<RgbaImage, RenderError> {
    use wgpu::TextureFormat as F;
    let (width, height) = (texture.width(), texture.height());
    let bgra = match texture.format() {
        F::Bgra8Unorm | F::Bgra8UnormSrgb => true,
        F::Rgba8Unorm | F::Rgba8UnormSrgb => false,
        other => {
            return Err(RenderError::Readback(format!(
                "cannot read back format {other:?}"
            )))
        }
    };
    let pitch = padded_bytes_per_row(width);
    let fresh;
    let buffer = match readback {
        Some(b) => b,
        None => {
            fresh = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("intertrack readback"),
                size: u64::from(pitch) * u64::from(height),
                usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                mapped_at_creation: false,
            });
            &fresh
        }
    };
    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
        label: Some("intertrack readback"),
    });
    copy_to_readback(&mut encoder, texture, buffer);
    let index = queue.submit(Some(encoder.finish()));
    let mapped = map_readback(buffer);
    read_mapped(device, index, buffer, mapped, [width, height], bgra)
}

/// Records the copy of `texture` into `buffer` (rows padded to 256 bytes).
fn copy_to_readback(
    encoder: &mut wgpu::CommandEncoder,
    texture: &wgpu::Texture,
    buffer: &wgpu::Buffer,
) {
    let (width, height) = (texture.width(), texture.height());
    encoder.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo {
            texture,
            mip_level: 0,
            origin: wgpu::Origin3d::ZERO,
            aspect: wgpu::TextureAspect::All,
        },
        wgpu::TexelCopyBufferInfo {
            buffer,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(padded_bytes_per_row(width)),
                rows_per_image: Some(height),
            },
        },
        wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        },
    );
}

/// The outcome of mapping a readback buffer, sent by its callback.
type MapResult = mpsc::Receiver<Result<(), wgpu::BufferAsyncError>>;

/// Asks for `buffer` to be mapped once the submissions that write it are done.
fn map_readback(buffer: &wgpu::Buffer) -> MapResult {
    let (tx, rx) = mpsc::channel();
    buffer.slice(..).map_async(wgpu::MapMode::Read, move |r| {
        // The receiver is kept until the mapping is read (`read_mapped`).
        let _ = tx.send(r);
    });
    rx
}

/// Waits for submission `index` (only: later ones keep running), then
/// returns the mapped `buffer` as tightly packed RGBA8 and unmaps it.
fn read_mapped(
    device: &wgpu::Device,
    index: wgpu::SubmissionIndex,
    buffer: &wgpu::Buffer,
    mapped: MapResult,
    [width, height]: [u32; 2],
    bgra: bool,
) -> Result<RgbaImage, RenderError> {
    device.poll(wgpu::PollType::Wait {
        submission_index: Some(index),
        timeout: None,
    })?;
    mapped
        .recv()
        .map_err(|_| RenderError::Readback("map callback dropped".into()))?
        .map_err(|e| RenderError::Readback(e.to_string()))?;
    let pitch = padded_bytes_per_row(width) as usize;
    let row = (width * 4) as usize;
    let mut pixels = Vec::with_capacity(row * height as usize);
    {
        let slice = buffer.slice(..);
        let view = slice
            .get_mapped_range()
            .map_err(|e| RenderError::Readback(e.to_string()))?;
        if pitch == row {
            pixels.extend_from_slice(&view[..row * height as usize]);
        } else {
            for y in 0..height as usize {
                let at = y * pitch;
                pixels.extend_from_slice(&view[at..at + row]);
            }
        }
    }
    buffer.unmap();
    if bgra {
        for px in pixels.chunks_exact_mut(4) {
            px.swap(0, 2);
        }
    }
    Ok(RgbaImage {
        width,
        height,
        pixels,
    })
}

/// Everything needed to render frames of one scene without a window.
pub struct OffscreenRenderer {
    /// The headless GPU.
    pub gpu: Headless,
    /// The renderer (scene already set).
    pub renderer: Renderer,
    /// The target frames are drawn into.
    pub target: OffscreenTarget,
}

impl OffscreenRenderer {
    /// Headless device, a `width × height` target, MSAA 4x where supported, and `scene` uploaded.
    pub fn new(scene: &SceneInput, width: u32, height: u32) -> Result<Self, RenderError> {
        Self::with_samples(scene, width, height, 4)
    }

    /// Like [`OffscreenRenderer::new`] with at most `samples` MSAA samples
    /// (1: off; 0: the adapter's default, [`Headless::default_samples`]).
    pub fn with_samples(
        scene: &SceneInput,
        width: u32,
        height: u32,
        samples: u32,
    ) -> Result<Self, RenderError> {
        Self::with_scene(scene.clone(), width, height, samples)
    }

    /// Like [`OffscreenRenderer::with_samples`], taking the scene over (no
    /// copy of its samples is made: long runs need half the memory).
    pub fn with_scene(
        scene: SceneInput,
        width: u32,
        height: u32,
        samples: u32,
    ) -> Result<Self, RenderError> {
        Self::with_scene_at(scene, width, height, samples, None)
    }

    /// Like [`OffscreenRenderer::with_scene`]; with `finest` (world, phase
    /// metres per pixel) set, frames are promised to be no finer than that
    /// ([`Renderer::set_finest_scale`]), so long trails need less memory.
    pub fn with_scene_at(
        scene: SceneInput,
        width: u32,
        height: u32,
        samples: u32,
        finest: Option<[f64; 2]>,
    ) -> Result<Self, RenderError> {
        let gpu = Headless::new()?;
        let samples = match samples {
            0 => gpu.default_samples(),
            n => n,
        };
        let samples = gpu.sample_count(OFFSCREEN_FORMAT, samples);
        let mut renderer = Renderer::new(&gpu.device, &gpu.queue, OFFSCREEN_FORMAT, samples);
        if let Some([world, phase]) = finest {
            renderer.set_finest_scale(world, phase);
        }
        renderer.set_scene_owned(&gpu.device, &gpu.queue, scene);
        let target = OffscreenTarget::new(&gpu.device, width, height)?;
        Ok(OffscreenRenderer {
            gpu,
            renderer,
            target,
        })
    }

    /// Renders `frame` (its `size_px` is forced to the target size) and reads it back.
    pub fn render(&mut self, frame: &FrameState) -> Result<RgbaImage, RenderError> {
        let mut frame = frame.clone();
        frame.size_px = self.target.size();
        let (device, queue) = (&self.gpu.device, &self.gpu.queue);
        // Report validation errors as values instead of the default panic.
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        self.renderer.prepare(device, queue, &frame);
        self.renderer.render(device, queue, &self.target.view);
        let image = self.target.read_rgba8(device, queue);
        if let Some(error) = pollster::block_on(scope.pop()) {
            return Err(RenderError::Gpu(error.to_string()));
        }
        image
    }

    /// Renders `frames` in order and hands each image to `sink`, pipelined:
    /// frame k + 1 is prepared and submitted before frame k is read back, into
    /// the other of two readback buffers, so the CPU work of one frame
    /// overlaps the rasterization and copy of the previous one. The images are
    /// exactly those of [`OffscreenRenderer::render`] (GPU work runs in
    /// submission order). Stops at the first error of either side.
    pub fn render_each<E: From<RenderError>>(
        &mut self,
        frames: impl IntoIterator<Item = FrameState>,
        mut sink: impl FnMut(RgbaImage) -> Result<(), E>,
    ) -> Result<(), E> {
        let (device, queue) = (&self.gpu.device, &self.gpu.queue);
        let size = self.target.size();
        let spare = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("intertrack readback (second)"),
            size: self.target.readback.size(),
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        let buffers = [&self.target.readback, &spare];
        let bgra = matches!(
            self.target.texture.format(),
            wgpu::TextureFormat::Bgra8Unorm | wgpu::TextureFormat::Bgra8UnormSrgb
        );
        let mut pending: Option<(usize, wgpu::SubmissionIndex, MapResult)> = None;
        for (k, frame) in frames.into_iter().enumerate() {
            let slot = k % 2;
            let mut frame = frame;
            frame.size_px = size;
            let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
            self.renderer.prepare(device, queue, &frame);
            let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("intertrack frame"),
            });
            let extra = self
                .renderer
                .encode(device, queue, &mut encoder, &self.target.view);
            copy_to_readback(&mut encoder, &self.target.texture, buffers[slot]);
            let index = queue.submit(extra.into_iter().chain(Some(encoder.finish())));
            self.renderer.finish_frame();
            let mapped = map_readback(buffers[slot]);
            if let Some(error) = pollster::block_on(scope.pop()) {
                return Err(RenderError::Gpu(error.to_string()).into());
            }
            if let Some((prev, prev_index, prev_mapped)) = pending.replace((slot, index, mapped)) {
                sink(read_mapped(
                    device,
                    prev_index,
                    buffers[prev],
                    prev_mapped,
                    size,
                    bgra,
                )?)?;
            }
        }
        if let Some((slot, index, mapped)) = pending {
            sink(read_mapped(
                device,
                index,
                buffers[slot],
                mapped,
                size,
                bgra,
            )?)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::padded_bytes_per_row;

    #[test]
    fn rows_are_padded_to_256_bytes() {
        assert_eq!(padded_bytes_per_row(1280), 5120);
        assert_eq!(padded_bytes_per_row(481), 2048);
        assert_eq!(padded_bytes_per_row(480), 2048);
        assert_eq!(padded_bytes_per_row(1), 256);
    }
}
