//! Offscreen colour targets the app renders into (the scene texture, window
//! screenshots, recordings) and their RGBA8 readback.

use std::sync::mpsc;

use super::UiError;
use crate::render::offscreen::padded_bytes_per_row;
use crate::render::RgbaImage;

/// A colour texture with its view, readable back to the CPU.
pub struct ColorTarget {
    /// The texture.
    pub texture: wgpu::Texture,
    /// A view of it, to render into or sample.
    pub view: wgpu::TextureView,
    format: wgpu::TextureFormat,
    size: [u32; 2],
}

impl ColorTarget {
    /// A `size` texture of `format`; `sampled` also lets egui draw it.
    pub fn new(
        device: &wgpu::Device,
        format: wgpu::TextureFormat,
        size: [u32; 2],
        sampled: bool,
    ) -> Result<Self, UiError> {
        let max = device.limits().max_texture_dimension_2d;
        let [w, h] = size;
        if w == 0 || h == 0 || w > max || h > max {
            return Err(UiError::Gpu(format!(
                "texture size {w}x{h} outside 1..={max}"
            )));
        }
        let mut usage = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC;
        if sampled {
            usage |= wgpu::TextureUsages::TEXTURE_BINDING;
        }
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("intertrack gui target"),
            size: wgpu::Extent3d {
                width: w,
                height: h,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage,
            view_formats: &[],
        });
        let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
        Ok(ColorTarget {
            texture,
            view,
            format,
            size,
        })
    }

    /// `[width, height]` in pixels.
    pub fn size(&self) -> [u32; 2] {
        self.size
    }
}

/// Reads `target` back as tightly packed RGBA8 (BGRA formats are swizzled).
pub fn read_texture_rgba(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    target: &ColorTarget,
) -> Result<RgbaImage, UiError> {
    let [w, h] = target.size;
    let bgra = matches!(
        target.format,
        wgpu::TextureFormat::Bgra8Unorm | wgpu::TextureFormat::Bgra8UnormSrgb
    );
    let supported = bgra
        || matches!(
            target.format,
            wgpu::TextureFormat::Rgba8Unorm | wgpu::TextureFormat::Rgba8UnormSrgb
        );
    if !supported {
        return Err(UiError::Capture(format!(
            "cannot read back format {:?}",
            target.format
        )));
    }
    let pitch = padded_bytes_per_row(w);
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("intertrack gui readback"),
        size: u64::from(pitch) * u64::from(h),
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
        label: Some("intertrack gui readback"),
    });
    encoder.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo {
            texture: &target.texture,
            mip_level: 0,
            origin: wgpu::Origin3d::ZERO,
            aspect: wgpu::TextureAspect::All,
        },
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(pitch),
                rows_per_image: Some(h),
            },
        },
        wgpu::Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: 1,
        },
    );
    queue.submit(Some(encoder.finish()));
    let slice = buffer.slice(..);
    let (tx, rx) = mpsc::channel();
    slice.map_async(wgpu::MapMode::Read, move |r| {
        let _ = tx.send(r);
    });
    device
        .poll(wgpu::PollType::wait_indefinitely())
        .map_err(|e| UiError::Capture(e.to_string()))?;
    rx.recv()
        .map_err(|_| UiError::Capture("map callback dropped".into()))?
        .map_err(|e| UiError::Capture(e.to_string()))?;
    let row = (w * 4) as usize;
    let mut pixels = Vec::with_capacity(row * h as usize);
    {
        let mapped = slice
            .get_mapped_range()
            .map_err(|e| UiError::Capture(e.to_string()))?;
        for y in 0..h as usize {
            let at = y * pitch as usize;
            pixels.extend_from_slice(&mapped[at..at + row]);
        }
    }
    buffer.unmap();
    if bgra {
        for px in pixels.chunks_exact_mut(4) {
            px.swap(0, 2);
        }
    }
    // The window is opaque: drop any alpha the compositor would ignore.
    for px in pixels.chunks_exact_mut(4) {
        px[3] = 255;
    }
    Ok(RgbaImage {
        width: w,
        height: h,
        pixels,
    })
}
