//! The window's canvas: egui drawn into a texture that keeps last frame's
//! pixels, so that a frame redraws only what changed.
//!
//! A swap chain's images do not keep their content from one frame to the
//! next, so egui is drawn into this texture instead and the texture is
//! copied to the surface (a memcpy on a CPU adapter, not rasterization).
//! Each frame redraws only the rectangles [`crate::ui::damage`] found:
//! each is reset to the clear colour (copied from a texture cleared once,
//! so the bytes are exactly those of a clear), then every egui mesh that
//! reaches it is drawn again, clipped to it, in paint order. The pixels are
//! those of redrawing the whole window.

use egui::epaint::{ClippedPrimitive, Primitive};
use egui::{Pos2, Rect};

use super::damage::{points_from_px, Damage, DamageTracker};

/// The canvas texture, a texture of the clear colour, and the damage tracker.
pub struct Canvas {
    texture: wgpu::Texture,
    view: wgpu::TextureView,
    blank: wgpu::Texture,
    blank_view: wgpu::TextureView,
    /// The blank texture has not been cleared yet.
    blank_pending: bool,
    size: [u32; 2],
    format: wgpu::TextureFormat,
    clear: wgpu::Color,
    /// Compares each frame's shapes with the last frame's.
    pub tracker: DamageTracker,
}

impl Canvas {
    /// A canvas of `size` pixels in `format` (the surface's), cleared to `clear`.
    pub fn new(
        device: &wgpu::Device,
        format: wgpu::TextureFormat,
        size: [u32; 2],
        clear: wgpu::Color,
    ) -> Self {
        let make = |label, usage| {
            crate::render::texture_2d(
                device,
                label,
                [size[0].max(1), size[1].max(1)],
                format,
                wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC | usage,
                1,
            )
        };
        let (texture, view) = make("intertrack window canvas", wgpu::TextureUsages::COPY_DST);
        let (blank, blank_view) = make("intertrack window blank", wgpu::TextureUsages::empty());
        Canvas {
            texture,
            view,
            blank,
            blank_view,
            blank_pending: true,
            size,
            format,
            clear,
            tracker: DamageTracker::default(),
        }
    }

    /// Whether this canvas serves a window of `size` in `format` cleared to `clear`.
    pub fn fits(&self, size: [u32; 2], format: wgpu::TextureFormat, clear: wgpu::Color) -> bool {
        self.size == size && self.format == format && self.clear == clear
    }

    /// Records the redraw of `damage` into the canvas: egui's `jobs` (already
    /// uploaded with `update_buffers`) drawn by `renderer`, clipped to each
    /// damaged rectangle. The clip rectangles of `jobs` are restored after.
    pub fn paint(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        renderer: &egui_wgpu::Renderer,
        jobs: &mut [ClippedPrimitive],
        screen: &egui_wgpu::ScreenDescriptor,
        damage: &Damage,
    ) {
        if self.blank_pending {
            drop(self.pass(encoder, true, Which::Blank));
            self.blank_pending = false;
        }
        let rects = match damage {
            Damage::Full => {
                let mut pass = self.pass(encoder, true, Which::Main);
                renderer.render(&mut pass, jobs, screen);
                return;
            }
            Damage::Rects(rects) if rects.is_empty() => return,
            Damage::Rects(rects) => rects,
        };
        for r in rects {
            let origin = wgpu::Origin3d {
                x: r[0],
                y: r[1],
                z: 0,
            };
            let at = |texture| wgpu::TexelCopyTextureInfo {
                texture,
                mip_level: 0,
                origin,
                aspect: wgpu::TextureAspect::All,
            };
            encoder.copy_texture_to_texture(
                at(&self.blank),
                at(&self.texture),
                wgpu::Extent3d {
                    width: r[2] - r[0],
                    height: r[3] - r[1],
                    depth_or_array_layers: 1,
                },
            );
        }
        let clips: Vec<Rect> = jobs.iter().map(|j| j.clip_rect).collect();
        // Where each mesh can draw: its vertices' bounds within its clip.
        let reach: Vec<Rect> = jobs
            .iter()
            .map(|j| match &j.primitive {
                Primitive::Mesh(mesh) => mesh.calc_bounds().intersect(j.clip_rect),
                Primitive::Callback(_) => j.clip_rect,
            })
            .collect();
        let mut pass = self.pass(encoder, false, Which::Main);
        let ppp = screen.pixels_per_point;
        for r in rects {
            let damaged = points_from_px(*r, ppp);
            for ((job, clip), reach) in jobs.iter_mut().zip(&clips).zip(&reach) {
                // Zero-sized clips are skipped by the renderer (it keeps the
                // job's place in its buffers).
                job.clip_rect = if reach.intersects(damaged) {
                    clip.intersect(damaged)
                } else {
                    Rect::from_min_max(Pos2::ZERO, Pos2::ZERO)
                };
            }
            renderer.render(&mut pass, jobs, screen);
        }
        for (job, clip) in jobs.iter_mut().zip(clips) {
            job.clip_rect = clip;
        }
    }

    fn pass(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        clear: bool,
        which: Which,
    ) -> wgpu::RenderPass<'static> {
        let view = match which {
            Which::Main => &self.view,
            Which::Blank => &self.blank_view,
        };
        let load = if clear {
            wgpu::LoadOp::Clear(self.clear)
        } else {
            wgpu::LoadOp::Load
        };
        crate::render::begin_pass(encoder, "egui", view, None, load)
    }

    /// Records a copy of the canvas into `target` (the surface texture, or a
    /// screenshot target: same size and format, with `COPY_DST`).
    pub fn copy_to(&self, encoder: &mut wgpu::CommandEncoder, target: &wgpu::Texture) {
        encoder.copy_texture_to_texture(
            self.texture.as_image_copy(),
            target.as_image_copy(),
            wgpu::Extent3d {
                width: self.size[0].max(1),
                height: self.size[1].max(1),
                depth_or_array_layers: 1,
            },
        );
    }
}

/// Which of the canvas's textures a pass draws into.
#[derive(Clone, Copy)]
enum Which {
    Main,
    Blank,
}
