//! Small GPU helpers: growable vertex buffers and the per-draw uniform block.

use bytemuck::{Pod, Zeroable};
use glam::Mat4;

use super::lod::{LinePoint, LodTrail};

/// Alignment of one [`DrawUniform`] slot in the dynamic-offset uniform buffer.
pub const UNIFORM_SLOT: u64 = 256;

/// Per-draw uniform block, declared once for both shaders in `shaders/draw.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct DrawUniform {
    /// Clip space from the draw's local frame.
    pub clip_from_local: [[f32; 4]; 4],
    /// Colour (target colour space, unpremultiplied).
    pub color: [f32; 4],
    /// Viewport size in pixels.
    pub viewport_px: [f32; 2],
    /// Full line width in pixels.
    pub width_px: f32,
    /// 1: colour per point from `palette`, 0: `color`.
    pub use_palette: u32,
    /// Mode palette (target colour space).
    pub palette: [[f32; 4]; 4],
    /// Dashes: period in pixels (0: solid), pixels per local unit, drawn fraction, unused.
    pub dash: [f32; 4],
}

impl DrawUniform {
    /// A uniform-colour draw.
    pub fn new(
        clip_from_local: Mat4,
        color: [f32; 4],
        viewport_px: [f32; 2],
        width_px: f32,
    ) -> Self {
        DrawUniform {
            clip_from_local: clip_from_local.to_cols_array_2d(),
            color,
            viewport_px,
            width_px,
            use_palette: 0,
            palette: [[0.0; 4]; 4],
            dash: [0.0; 4],
        }
    }
}

/// A vertex buffer that grows by doubling and uploads only what was appended.
#[derive(Debug)]
pub struct GrowBuffer {
    /// The GPU buffer (capacity may exceed the uploaded length).
    pub buffer: wgpu::Buffer,
    capacity_bytes: u64,
    uploaded_bytes: u64,
    label: &'static str,
}

impl GrowBuffer {
    /// Empty buffer with room for `capacity_bytes` (exactly, rounded up to 16
    /// bytes: a trail of known length wastes nothing; growth doubles).
    pub fn new(device: &wgpu::Device, label: &'static str, capacity_bytes: u64) -> Self {
        let capacity_bytes = capacity_bytes.max(256).next_multiple_of(16);
        GrowBuffer {
            buffer: Self::create(device, label, capacity_bytes),
            capacity_bytes,
            uploaded_bytes: 0,
            label,
        }
    }

    fn create(device: &wgpu::Device, label: &'static str, size: u64) -> wgpu::Buffer {
        device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size,
            usage: line_buffer_usage(device)
                | wgpu::BufferUsages::COPY_DST
                | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        })
    }

    /// Makes the GPU copy equal to `data`, assuming previously synced data is a
    /// prefix of it (append-only, except for the last 16 bytes, which are sent
    /// again). Set `rewrite` to upload everything anyway.
    pub fn sync(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, data: &[u8], rewrite: bool) {
        let len = data.len() as u64;
        // One spare point after the end keeps the "next point" binding (offset 16) valid.
        let needed = len + 16;
        if needed > self.capacity_bytes {
            self.capacity_bytes = needed.next_power_of_two();
            self.buffer = Self::create(device, self.label, self.capacity_bytes);
            self.uploaded_bytes = 0;
        }
        let start = if rewrite || self.uploaded_bytes > len {
            0
        } else {
            // The last uploaded point is re-sent: appending a LOD chunk may change
            // its pen state (see `lod::Level`).
            self.uploaded_bytes.saturating_sub(16)
        };
        // write_buffer needs 4-byte multiples; our vertex types are 8 or 16 bytes.
        if len > start {
            queue.write_buffer(&self.buffer, start, &data[start as usize..]);
        }
        self.uploaded_bytes = len;
    }
}

impl GrowBuffer {
    /// Writes `data` at byte `offset` (the end of what was written so far:
    /// append-only), growing the buffer by doubling; a grown buffer gets the
    /// old contents by a GPU copy, so the caller need not keep them.
    pub fn append(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, offset: u64, data: &[u8]) {
        let end = offset + data.len() as u64;
        // One spare point after the end keeps the "next point" binding (offset 16) valid.
        if end + 16 > self.capacity_bytes {
            let capacity = (end + 16).next_power_of_two();
            let grown = Self::create(device, self.label, capacity);
            if self.uploaded_bytes > 0 {
                let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
                    label: Some("grow trail buffer"),
                });
                encoder.copy_buffer_to_buffer(&self.buffer, 0, &grown, 0, self.uploaded_bytes);
                queue.submit(Some(encoder.finish()));
            }
            self.buffer = grown;
            self.capacity_bytes = capacity;
        }
        if !data.is_empty() {
            queue.write_buffer(&self.buffer, offset, data);
        }
        self.uploaded_bytes = end;
    }
}

/// A 2-D texture of `size` pixels in `format` (one mip level, no extra
/// view formats) and its default view. The canvas, the trail cache, the
/// MSAA target and the offscreen target are made here.
pub fn texture_2d(
    device: &wgpu::Device,
    label: &str,
    size: [u32; 2],
    format: wgpu::TextureFormat,
    usage: wgpu::TextureUsages,
    sample_count: u32,
) -> (wgpu::Texture, wgpu::TextureView) {
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d {
            width: size[0],
            height: size[1],
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage,
        view_formats: &[],
    });
    let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
    (texture, view)
}

/// A render pass of one colour attachment (`resolve_target`: the MSAA
/// resolve), stored unless it is resolved. Every pass of the renderer, the
/// heatmap and the app's window begins here.
pub fn begin_pass(
    encoder: &mut wgpu::CommandEncoder,
    label: &str,
    view: &wgpu::TextureView,
    resolve_target: Option<&wgpu::TextureView>,
    load: wgpu::LoadOp<wgpu::Color>,
) -> wgpu::RenderPass<'static> {
    encoder
        .begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some(label),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view,
                depth_slice: None,
                resolve_target,
                ops: wgpu::Operations {
                    load,
                    store: if resolve_target.is_some() {
                        wgpu::StoreOp::Discard
                    } else {
                        wgpu::StoreOp::Store
                    },
                },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        })
        .forget_lifetime()
}

/// Usage of buffers of [`LinePoint`]s: vertex input, and storage (read by
/// the pulled line path) where the device has storage buffers at all.
pub fn line_buffer_usage(device: &wgpu::Device) -> wgpu::BufferUsages {
    if device.limits().max_storage_buffers_per_shader_stage > 0 {
        wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::STORAGE
    } else {
        wgpu::BufferUsages::VERTEX
    }
}

/// A [`LodTrail`] mirrored on the GPU: one buffer for raw samples, one per level.
#[derive(Debug)]
pub struct GpuTrail {
    /// CPU side (source of truth).
    pub lod: LodTrail,
    /// Raw samples.
    pub raw: GrowBuffer,
    /// Simplified levels, same order as `lod.levels`.
    pub levels: Vec<GrowBuffer>,
}

/// Raw points handed to the GPU and the LOD at a time while extending.
const EXTEND_BATCH: usize = 1 << 16;

impl GpuTrail {
    /// New buffers for the empty trail `lod`, with room for `capacity`
    /// raw points, filled with `points`.
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        lod: LodTrail,
        capacity: usize,
        points: impl IntoIterator<Item = LinePoint>,
    ) -> Self {
        let point = std::mem::size_of::<LinePoint>() as u64;
        let raw = GrowBuffer::new(device, "trail raw", (capacity as u64 + 1) * point);
        let levels = lod
            .levels
            .iter()
            .map(|_| GrowBuffer::new(device, "trail level", 256))
            .collect();
        let mut trail = GpuTrail { lod, raw, levels };
        trail.extend(device, queue, points);
        trail
    }

    /// Appends points and uploads what changed. Raw points go to the GPU in
    /// batches before the LOD simplifies (and forgets) them.
    pub fn extend(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        points: impl IntoIterator<Item = LinePoint>,
    ) {
        let point = std::mem::size_of::<LinePoint>() as u64;
        let mut batch = Vec::with_capacity(EXTEND_BATCH.min(4096));
        let mut points = points.into_iter().peekable();
        while points.peek().is_some() {
            batch.clear();
            batch.extend(points.by_ref().take(EXTEND_BATCH));
            let offset = self.lod.len() as u64 * point;
            self.raw
                .append(device, queue, offset, bytemuck::cast_slice(&batch));
            self.lod.extend(batch.iter().copied());
            if batch.len() == EXTEND_BATCH {
                // A long upload: let wgpu free this batch's staging copy
                // before the next (on a CPU adapter it is host memory, and
                // a whole trail's worth was ~12 B a sample of peak memory).
                queue.submit(std::iter::empty());
                // A failed wait only means the memory is freed later.
                let _ = device.poll(wgpu::PollType::wait_indefinitely());
            }
        }
        self.sync(device, queue);
    }

    fn sync(&mut self, device: &wgpu::Device, queue: &wgpu::Queue) {
        for (buf, level) in self.levels.iter_mut().zip(&self.lod.levels) {
            buf.sync(device, queue, bytemuck::cast_slice(&level.points), false);
        }
    }
}
