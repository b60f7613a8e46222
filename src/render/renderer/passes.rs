//! Render passes: trail caches first, then the scene and the overlay.

use super::background::BackgroundUse;
use super::*;
use crate::render::begin_pass;

impl Renderer {
    pub(super) fn ensure_msaa(&mut self, device: &wgpu::Device) {
        if self.sample_count <= 1 {
            self.msaa = None;
            return;
        }
        if matches!(&self.msaa, Some((_, _, size)) if *size == self.size_px) {
            return;
        }
        let (texture, view) = crate::render::texture_2d(
            device,
            "intertrack msaa",
            self.size_px,
            self.target_format,
            wgpu::TextureUsages::RENDER_ATTACHMENT,
            self.sample_count,
        );
        self.msaa = Some((texture, view, self.size_px));
    }

    /// Records the prepared frame into `encoder`, drawing into `target`
    /// (a view of a texture of the size given to [`Renderer::prepare`]).
    pub fn encode(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        target: &wgpu::TextureView,
    ) -> Vec<wgpu::CommandBuffer> {
        let extra = self.overlay.update_buffers(device, queue, encoder);
        self.frames_encoded += 1;
        let frame = self.frames_encoded;
        // Trail caches first: the segments added since they were last drawn.
        for (slot, cache) in self.caches.iter_mut().enumerate() {
            if cache.used.is_none() {
                continue;
            }
            let (Some(scene), Some((_, cache_view, _, size))) = (&self.scene, &cache.texture)
            else {
                continue;
            };
            let draws = self.draws.iter().filter(|d| d.target == Some(slot));
            let load = if cache.clear {
                wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT)
            } else {
                wgpu::LoadOp::Load
            };
            let mut pass = begin_pass(encoder, "intertrack trail cache", cache_view, None, load);
            pass.set_viewport(0.0, 0.0, size[0] as f32, size[1] as f32, 0.0, 1.0);
            pass.set_scissor_rect(0, 0, size[0], size[1]);
            let pipeline = self
                .line_pipeline_1x
                .as_ref()
                .unwrap_or(&self.line_pipeline);
            for cmd in draws {
                let offset = (u64::from(cmd.uniform) * UNIFORM_SLOT) as u32;
                pass.set_bind_group(0, &self.uniform_bind_group, &[offset]);
                let Some(buffer) = source_buffer(scene, &self.statics, &self.scratch, cmd.source)
                else {
                    continue;
                };
                draw_lines(
                    &mut pass,
                    pipeline,
                    cmd,
                    buffer,
                    self.points_layout.as_ref(),
                    &mut self.points_bind_groups,
                    device,
                    frame,
                );
            }
            drop(pass);
            cache.holds = cache.pending.take();
        }
        // The views' backgrounds: copied from the layer, (re)drawn into it
        // first when it is stale, or drawn in the scene pass below.
        let background = self.background.plan(
            device,
            target.texture(),
            self.target_format,
            self.sample_count,
        );
        if background == BackgroundUse::Build {
            if let Some(layer) = self.background.view().cloned() {
                let clear = wgpu::LoadOp::Clear(self.clear);
                let mut pass = begin_pass(encoder, "intertrack background", &layer, None, clear);
                self.record(&mut pass, device, frame, |cmd| cmd.background);
            }
        }
        if background != BackgroundUse::Direct {
            self.background.copy_to(encoder, target.texture());
        }
        let (view, resolve_target) = match &self.msaa {
            Some((_, msaa_view, _)) => (msaa_view, Some(target)),
            None => (target, None),
        };
        let load = match background {
            BackgroundUse::Direct => wgpu::LoadOp::Clear(self.clear),
            BackgroundUse::Build | BackgroundUse::Reuse => wgpu::LoadOp::Load,
        };
        let mut pass = begin_pass(encoder, "intertrack scene", view, resolve_target, load);
        let direct = background == BackgroundUse::Direct;
        self.record(&mut pass, device, frame, |cmd| direct || !cmd.background);
        // Buffers not drawn from this frame (e.g. replaced when they grew).
        self.points_bind_groups
            .retain(|_, (_, used)| *used == frame);
        pass.set_viewport(
            0.0,
            0.0,
            self.size_px[0] as f32,
            self.size_px[1] as f32,
            0.0,
            1.0,
        );
        pass.set_scissor_rect(0, 0, self.size_px[0], self.size_px[1]);
        self.overlay.render(&mut pass);
        drop(pass);
        extra
    }

    /// Records the scene pass's draws (not those into trail caches) that
    /// `pick` selects into `pass`, in order, each in its view.
    fn record(
        &mut self,
        pass: &mut wgpu::RenderPass<'static>,
        device: &wgpu::Device,
        frame: u64,
        pick: impl Fn(&DrawCmd) -> bool,
    ) {
        let Some(scene) = &self.scene else {
            return;
        };
        pass.set_bind_group(0, &self.uniform_bind_group, &[0]);
        for cmd in &self.draws {
            if cmd.count == 0 || cmd.target.is_some() || !pick(cmd) {
                continue;
            }
            let rect = self.rects[cmd.view];
            pass.set_viewport(
                rect.x as f32,
                rect.y as f32,
                rect.w as f32,
                rect.h as f32,
                0.0,
                1.0,
            );
            pass.set_scissor_rect(rect.x, rect.y, rect.w, rect.h);
            if let Source::Cache(slot) = cmd.source {
                let Some((.., group, _)) = self.caches.get(slot).and_then(|c| c.texture.as_ref())
                else {
                    continue;
                };
                pass.set_pipeline(&self.composite_pipeline);
                pass.set_bind_group(0, group, &[]);
                pass.draw(0..3, 0..1);
                continue;
            }
            let offset = (u64::from(cmd.uniform) * UNIFORM_SLOT) as u32;
            pass.set_bind_group(0, &self.uniform_bind_group, &[offset]);
            let Some(buffer) = source_buffer(scene, &self.statics, &self.scratch, cmd.source)
            else {
                continue;
            };
            if cmd.fill {
                pass.set_pipeline(&self.fill_pipeline);
                pass.set_vertex_buffer(0, buffer.slice(..));
                pass.draw(cmd.first..cmd.first + cmd.count, 0..1);
            } else {
                draw_lines(
                    pass,
                    &self.line_pipeline,
                    cmd,
                    buffer,
                    self.points_layout.as_ref(),
                    &mut self.points_bind_groups,
                    device,
                    frame,
                );
            }
        }
    }

    /// Records and submits the prepared frame, drawing into `target`.
    pub fn render(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        target: &wgpu::TextureView,
    ) {
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("intertrack frame"),
        });
        let extra = self.encode(device, queue, &mut encoder, target);
        queue.submit(extra.into_iter().chain(std::iter::once(encoder.finish())));
        self.finish_frame();
    }
}

/// Records one line draw: pulled from a storage buffer (group 1, cached per
/// buffer window and marked used in `frame`) when `points_layout` is given,
/// otherwise one instance per segment.
///
/// A buffer larger than the device's largest storage binding (128 MiB, 8M
/// points, by default) is bound in aligned windows, one draw per window.
// `wgpu::Buffer` hashes and compares by its id, which never changes: the
// interior mutability clippy sees cannot move a key.
#[allow(clippy::too_many_arguments, clippy::mutable_key_type)]
pub(super) fn draw_lines(
    pass: &mut wgpu::RenderPass<'static>,
    pipeline: &wgpu::RenderPipeline,
    cmd: &DrawCmd,
    buffer: &wgpu::Buffer,
    points_layout: Option<&wgpu::BindGroupLayout>,
    bind_groups: &mut HashMap<(wgpu::Buffer, u64), (wgpu::BindGroup, u64)>,
    device: &wgpu::Device,
    frame: u64,
) {
    pass.set_pipeline(pipeline);
    match points_layout {
        Some(layout) => {
            const POINT: u64 = std::mem::size_of::<LinePoint>() as u64;
            let limits = device.limits();
            let max_binding = limits.max_storage_buffer_binding_size.min(buffer.size());
            let align = u64::from(limits.min_storage_buffer_offset_alignment).max(POINT);
            let (mut first, end) = (u64::from(cmd.first), u64::from(cmd.first + cmd.count));
            while first < end {
                // Window [offset, offset + size) holds points base..base + n;
                // segment j needs points j and j + 1.
                let offset = if buffer.size() <= max_binding {
                    0
                } else {
                    first * POINT / align * align
                };
                let size = (buffer.size() - offset).min(max_binding) / POINT * POINT;
                let (base, n) = (offset / POINT, size / POINT);
                let last = end.min(base + n - 1);
                if last <= first {
                    return; // a window smaller than one segment: nothing sane to draw
                }
                let (group, used) =
                    bind_groups
                        .entry((buffer.clone(), offset))
                        .or_insert_with(|| {
                            let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                                label: Some("intertrack line points"),
                                layout,
                                entries: &[wgpu::BindGroupEntry {
                                    binding: 0,
                                    resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                                        buffer,
                                        offset,
                                        size: wgpu::BufferSize::new(size),
                                    }),
                                }],
                            });
                            (group, frame)
                        });
                *used = frame;
                pass.set_bind_group(1, &*group, &[]);
                let vertices = |j: u64| ((j - base) * 6) as u32;
                // In pieces: a CPU rasterizer keeps every vertex of a draw
                // (lavapipe: ~60 MB for the 600k vertices of a long trail)
                // and its cost per vertex grows with their number.
                for (from, to) in pieces(first, last) {
                    pass.draw(vertices(from)..vertices(to), 0..1);
                }
                first = last;
            }
        }
        None => {
            pass.set_vertex_buffer(0, buffer.slice(..));
            pass.set_vertex_buffer(1, buffer.slice(16..));
            for (from, to) in pieces(u64::from(cmd.first), u64::from(cmd.first + cmd.count)) {
                pass.draw(0..6, from as u32..to as u32);
            }
        }
    }
}

/// Segments drawn by one draw call at most.
///
/// Small, because a CPU rasterizer's cost per draw can grow with the square
/// of its vertex count: lavapipe (Mesa's draw module) hands a draw's
/// primitives to the rasterizer in small batches, and after each batch
/// resets a field of *every* vertex of the draw (`draw_reset_vertex_ids`),
/// so a draw of v vertices costs ~v² on top of its rasterization. A
/// `render` sequence draws each trail's open LOD chunk raw (up to 1024
/// segments, 6144 vertices, a draw), and that loop took a quarter of its
/// samples in `--view both` (issue 20, item 7; docs/performance.md). 128
/// segments keep it small while the draws stay few (a frame has a few
/// thousand segments): the same segments in the same order, the same bytes.
const SEGMENTS_PER_DRAW: u64 = 128;

/// `first..last` in consecutive pieces of at most [`SEGMENTS_PER_DRAW`]
/// segments (the same segments in the same order: the same pixels).
fn pieces(first: u64, last: u64) -> impl Iterator<Item = (u64, u64)> {
    (first..last)
        .step_by(SEGMENTS_PER_DRAW as usize)
        .map(move |from| (from, (from + SEGMENTS_PER_DRAW).min(last)))
}

#[cfg(test)]
mod tests {
    use super::{pieces, SEGMENTS_PER_DRAW};

    #[test]
    fn pieces_cover_the_range_in_order() {
        let n = SEGMENTS_PER_DRAW;
        assert_eq!(pieces(5, 5).count(), 0);
        assert_eq!(pieces(5, 9).collect::<Vec<_>>(), [(5, 9)]);
        assert_eq!(
            pieces(1, 2 * n + 3).collect::<Vec<_>>(),
            [(1, n + 1), (n + 1, 2 * n + 1), (2 * n + 1, 2 * n + 3)]
        );
        // A raw LOD chunk (1024 segments) is more than one draw: on lavapipe
        // a draw's cost per vertex grows with its vertex count (issue 20, 7).
        assert!(pieces(0, 1024).count() >= 4);
    }
}
