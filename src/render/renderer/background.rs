//! The views' backgrounds, kept in a texture and copied instead of drawn.
//!
//! Each view starts with draws that do not depend on the current sample: the
//! clear, the grid, in the world view the reference and the predicted path,
//! in the phase view Ωρ (whose colour says inside or not: it changes only
//! at crossings). The draw list marks them `background`. With a fixed
//! camera they are the same from frame to frame, and on a CPU rasterizer
//! they are the dearest part of it: a grid line 1 px wide and a view long is
//! shaded in 4×4 blocks along its whole length (lavapipe), so the grid alone
//! cost about a quarter of a headless frame, and Ωρ's fill covers most of
//! the phase view. While they repeat, the frame copies them
//! from a texture that holds them (a copy is a memcpy, not rasterization)
//! and draws only the rest over it. Views do not overlap and the overlay
//! comes last, so drawing every view's background first gives the same
//! pixels as drawing them view by view: the copy holds exactly the bytes
//! that drawing them into the target would have left there.
//!
//! Used only where a copy is possible: 1× MSAA (a multisampled target is
//! resolved, not copied into) and a target texture with `COPY_DST` of the
//! frame's size; elsewhere the backgrounds are drawn as before.

use super::*;

/// Everything the background draws depend on: equal keys, equal pixels.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct BackgroundKey {
    size: [u32; 2],
    clear: [u64; 4],
    generation: u64,
    /// (view rect, source, fill, first, count) of each background draw.
    draws: Vec<([u32; 4], Source, bool, u32, u32)>,
    /// Their uniforms and, for per-frame lines, their points.
    bytes: Vec<u8>,
}

impl BackgroundKey {
    /// The key of the background draws in `draws` (`None` when there are none).
    pub(super) fn new(
        draws: &[DrawCmd],
        uniforms: &[DrawUniform],
        scratch: &[LinePoint],
        rects: &[ViewRect],
        clear: wgpu::Color,
        size: [u32; 2],
        generation: u64,
    ) -> Option<Self> {
        let mut key = BackgroundKey {
            size,
            clear: [clear.r, clear.g, clear.b, clear.a].map(f64::to_bits),
            generation,
            draws: Vec::new(),
            bytes: Vec::new(),
        };
        for cmd in draws.iter().filter(|d| d.background && d.count > 0) {
            let r = rects.get(cmd.view)?;
            key.draws.push((
                [r.x, r.y, r.w, r.h],
                cmd.source,
                cmd.fill,
                cmd.first,
                cmd.count,
            ));
            key.bytes
                .extend_from_slice(bytemuck::bytes_of(uniforms.get(cmd.uniform as usize)?));
            if cmd.source == Source::ScratchLines {
                // Segments first..first + count join points first..=first + count.
                let (a, b) = (cmd.first as usize, (cmd.first + cmd.count) as usize + 1);
                key.bytes
                    .extend_from_slice(bytemuck::cast_slice(scratch.get(a..b)?));
            }
        }
        (!key.draws.is_empty()).then_some(key)
    }
}

/// How the encoded frame gets its backgrounds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum BackgroundUse {
    /// Drawn in the scene pass, view by view (no layer).
    Direct,
    /// Drawn into the layer, which is then copied to the target.
    Build,
    /// Copied from the layer, which already holds them.
    Reuse,
}

/// The background layer: a texture of the target's size and format.
#[derive(Default)]
pub(super) struct Background {
    /// The layer, a view of it in the renderer's format, its size and format.
    texture: Option<(
        wgpu::Texture,
        wgpu::TextureView,
        [u32; 2],
        wgpu::TextureFormat,
    )>,
    /// What the layer holds.
    holds: Option<BackgroundKey>,
    /// The key of the prepared frame.
    key: Option<BackgroundKey>,
    /// Whether it equals the key of the frame prepared before it. A layer is
    /// (re)built only when a key repeats: a single frame, or a camera that
    /// moves every frame, draws its background directly.
    repeats: bool,
    /// What the last encoded frame did.
    last_use: Option<BackgroundUse>,
    /// Turned off by [`Renderer::set_background_layer`].
    disabled: bool,
}

impl Background {
    /// Turns the layer on or off (off: frames draw their backgrounds).
    pub(super) fn set_enabled(&mut self, enabled: bool) {
        self.disabled = !enabled;
        if self.disabled {
            *self = Background {
                disabled: true,
                ..Background::default()
            };
        }
    }

    /// Takes the prepared frame's key.
    pub(super) fn prepare(&mut self, key: Option<BackgroundKey>) {
        let key = key.filter(|_| !self.disabled);
        self.repeats = key.is_some() && key == self.key;
        self.key = key;
    }

    /// Whether the last encoded frame copied a layer built by an earlier one.
    pub(super) fn reused(&self) -> bool {
        self.last_use == Some(BackgroundUse::Reuse)
    }

    /// Decides how the frame drawn into `target` gets its background,
    /// (re)creating the layer when it is to be built. `format` is the
    /// renderer's colour format, `sample_count` its MSAA count.
    pub(super) fn plan(
        &mut self,
        device: &wgpu::Device,
        target: &wgpu::Texture,
        format: wgpu::TextureFormat,
        sample_count: u32,
    ) -> BackgroundUse {
        let plan = self.plan_inner(device, target, format, sample_count);
        self.last_use = Some(plan);
        plan
    }

    fn plan_inner(
        &mut self,
        device: &wgpu::Device,
        target: &wgpu::Texture,
        format: wgpu::TextureFormat,
        sample_count: u32,
    ) -> BackgroundUse {
        let Some(key) = self.key.clone() else {
            return BackgroundUse::Direct;
        };
        let copyable = sample_count == 1
            && target.sample_count() == 1
            && target.mip_level_count() == 1
            && target.dimension() == wgpu::TextureDimension::D2
            && target.depth_or_array_layers() == 1
            && [target.width(), target.height()] == key.size
            && target.usage().contains(wgpu::TextureUsages::COPY_DST)
            && target.format().remove_srgb_suffix() == format.remove_srgb_suffix();
        if !copyable {
            return BackgroundUse::Direct;
        }
        let layer_fits = matches!(&self.texture, Some((.., size, f)) if *size == key.size && *f == target.format());
        if layer_fits && self.holds.as_ref() == Some(&key) {
            return BackgroundUse::Reuse;
        }
        if !self.repeats {
            return BackgroundUse::Direct;
        }
        if !layer_fits {
            self.texture = Some(layer_texture(device, target.format(), format, key.size));
        }
        self.holds = Some(key);
        BackgroundUse::Build
    }

    /// The layer's view to draw into (`None` without a layer).
    pub(super) fn view(&self) -> Option<&wgpu::TextureView> {
        self.texture.as_ref().map(|(_, view, ..)| view)
    }

    /// Records the copy of the layer into `target` (of the layer's size).
    pub(super) fn copy_to(&self, encoder: &mut wgpu::CommandEncoder, target: &wgpu::Texture) {
        if let Some((texture, _, size, _)) = &self.texture {
            encoder.copy_texture_to_texture(
                texture.as_image_copy(),
                target.as_image_copy(),
                wgpu::Extent3d {
                    width: size[0],
                    height: size[1],
                    depth_or_array_layers: 1,
                },
            );
        }
    }
}

/// A layer texture of `size` in the target's `texture_format`, with a view
/// in the renderer's `view_format` (they differ only in sRGB-ness).
fn layer_texture(
    device: &wgpu::Device,
    texture_format: wgpu::TextureFormat,
    view_format: wgpu::TextureFormat,
    size: [u32; 2],
) -> (
    wgpu::Texture,
    wgpu::TextureView,
    [u32; 2],
    wgpu::TextureFormat,
) {
    let view_formats = [view_format];
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("intertrack background"),
        size: wgpu::Extent3d {
            width: size[0],
            height: size[1],
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: texture_format,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        view_formats: if view_format == texture_format {
            &[]
        } else {
            &view_formats
        },
    });
    let view = texture.create_view(&wgpu::TextureViewDescriptor {
        format: Some(view_format),
        ..Default::default()
    });
    (texture, view, size, texture_format)
}
