//! Trail caches: long world trails kept in view-sized textures while the
//! camera stands still.

use super::*;

/// A world trail with at least this many simplified segments is drawn through
/// its [`TrailCache`]: below it, drawing directly is cheaper than compositing.
pub(super) const CACHE_MIN_SEGMENTS: u32 = 1024;

/// source, view size, scene generation) — valid as long as none changes.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct CacheKey {
    pub(super) uniform: Vec<u8>,
    pub(super) source: Source,
    pub(super) size: [u32; 2],
    pub(super) generation: u64,
}

/// The simplified segments of one world trail, drawn into a texture the size
/// of the view (premultiplied alpha over transparent: `ALPHA_BLENDING` into a
/// cleared target gives exactly that). A frame composites the texture and
/// draws only the segments added since, plus the raw recent ones, so its
/// cost does not grow with the history while the camera stands still. Any
/// change of camera, size, colour, width, level or scene starts it afresh.
#[derive(Default)]
pub(super) struct TrailCache {
    /// Texture, its view, the composite bind group, and the size.
    pub(super) texture: Option<(wgpu::Texture, wgpu::TextureView, wgpu::BindGroup, [u32; 2])>,
    /// What the texture holds: its key and how many segments.
    pub(super) holds: Option<(CacheKey, u32)>,
    /// What it will hold once this frame's cache draws are encoded.
    pub(super) pending: Option<(CacheKey, u32)>,
    /// This frame's cache pass starts from transparent.
    pub(super) clear: bool,
    /// Used by the prepared frame, at this size.
    pub(super) used: Option<[u32; 2]>,
    /// The key of the last prepared frame that could have used this cache.
    /// A cache is (re)built only when a key repeats: a single frame, or a
    /// camera that moves every frame (follow, pan), is drawn directly.
    pub(super) last_key: Option<CacheKey>,
}

/// A trail cache texture of `size` in `format`, its view and composite bind group.
pub(super) fn cache_texture(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    format: wgpu::TextureFormat,
    size: [u32; 2],
) -> (wgpu::Texture, wgpu::TextureView, wgpu::BindGroup, [u32; 2]) {
    let (texture, view) = crate::render::texture_2d(
        device,
        "intertrack trail cache",
        [size[0].max(1), size[1].max(1)],
        format,
        wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
        1,
    );
    let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("intertrack trail cache"),
        layout,
        entries: &[wgpu::BindGroupEntry {
            binding: 0,
            resource: wgpu::BindingResource::TextureView(&view),
        }],
    });
    (texture, view, group, size)
}

impl DrawBuilder<'_> {
    /// A world trail (M, N or P) through its cache when it is long enough:
    /// the cached simplified segments, composited, then the ones added since
    /// the cache was last drawn (into the cache), then the recent raw ones.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn trail_cached(
        &mut self,
        view: usize,
        rect: &ViewRect,
        scene: &GpuScene,
        trail: Trail,
        upto: usize,
        metres_per_px: f64,
        mut u: DrawUniform,
    ) {
        let slot = trail as usize;
        let Some(gpu) = scene.trails.get(slot).and_then(Option::as_ref) else {
            return;
        };
        let prefix = gpu
            .lod
            .prefix(upto, (LOD_TOLERANCE_PX * metres_per_px) as f32);
        let level = prefix
            .level
            .filter(|_| prefix.level_segments.count >= CACHE_MIN_SEGMENTS);
        let (Some(k), true) = (level, slot < self.caches.len()) else {
            return self.trail(view, scene, trail, upto, metres_per_px, u);
        };
        if trail == Trail::N {
            u.use_palette = 1;
        }
        u.palette = self.palette;
        let size = [rect.w, rect.h];
        let key = CacheKey {
            uniform: bytemuck::bytes_of(&u).to_vec(),
            source: Source::TrailLevel(trail, k),
            size,
            generation: self.generation,
        };
        let total = prefix.level_segments.count;
        let cache = &mut self.caches[slot];
        let holds = matches!(&cache.holds, Some((held, _)) if *held == key);
        let repeats = cache.last_key.as_ref() == Some(&key);
        cache.last_key = Some(key.clone());
        if !holds && !repeats {
            return self.trail(view, scene, trail, upto, metres_per_px, u);
        }
        let from = match &cache.holds {
            Some((held, n)) if *held == key && *n <= total => *n,
            _ => 0,
        };
        let drawn = total == from
            || self.push_to(
                Some(slot),
                view,
                Source::TrailLevel(trail, k),
                false,
                prefix.level_segments.first + from,
                total - from,
                u,
            );
        if !drawn || !self.push(view, Source::Cache(slot), false, 0, 3, u) {
            return; // the draw list is full
        }
        let cache = &mut self.caches[slot];
        cache.clear = from == 0;
        cache.used = Some(size);
        cache.pending = Some((key, total));
        let r = prefix.raw_segments;
        self.push(view, Source::TrailRaw(trail), false, r.first, r.count, u);
    }
}
