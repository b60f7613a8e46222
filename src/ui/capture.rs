//! Offscreen colour targets the app renders into (the scene texture, window
//! screenshots, recordings) and their RGBA8 readback.

use super::UiError;
use crate::render::offscreen::read_texture_rgba8;
use crate::render::RgbaImage;

/// A colour texture with its view, readable back to the CPU.
pub struct ColorTarget {
    /// The texture.
    pub texture: wgpu::Texture,
    /// A view of it, to render into.
    pub view: wgpu::TextureView,
    /// A view for egui to sample: the same bytes without sRGB decoding
    /// (egui's shader takes texture values as gamma-encoded; through an
    /// sRGB view every colour of the scene came out darker, 158 → 87).
    pub egui_view: wgpu::TextureView,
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
        // COPY_DST: the scene renderer copies its views' backgrounds in.
        let mut usage = wgpu::TextureUsages::RENDER_ATTACHMENT
            | wgpu::TextureUsages::COPY_SRC
            | wgpu::TextureUsages::COPY_DST;
        if sampled {
            usage |= wgpu::TextureUsages::TEXTURE_BINDING;
        }
        let egui_format = [format.remove_srgb_suffix()];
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
            // Only a sampled sRGB texture needs a second view format (which
            // needs `DownlevelFlags::VIEW_FORMATS`; the app checks).
            view_formats: if sampled && format.is_srgb() {
                &egui_format
            } else {
                &[]
            },
        });
        let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
        let egui_view = if sampled && format.is_srgb() {
            texture.create_view(&wgpu::TextureViewDescriptor {
                format: Some(egui_format[0]),
                ..Default::default()
            })
        } else {
            view.clone()
        };
        Ok(ColorTarget {
            texture,
            view,
            egui_view,
            size,
        })
    }

    /// `[width, height]` in pixels.
    pub fn size(&self) -> [u32; 2] {
        self.size
    }
}

/// Reads `target` back as tightly packed RGBA8 (BGRA formats are swizzled),
/// through the renderer's own readback.
pub fn read_texture_rgba(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    target: &ColorTarget,
) -> Result<RgbaImage, UiError> {
    let mut image = read_texture_rgba8(device, queue, &target.texture, None)
        .map_err(|e| UiError::Capture(e.to_string()))?;
    // The window is opaque: drop any alpha the compositor would ignore.
    for px in image.pixels.chunks_exact_mut(4) {
        px[3] = 255;
    }
    Ok(image)
}
