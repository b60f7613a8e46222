//! The renderer: pipelines, scene buffers, per-frame draw list, egui overlay.
//!
//! One room per file (as re_renderer's `renderer/`): `pipelines` creates the
//! wgpu pipelines, `scene_buffers` uploads a scene (trails, LOD levels, rest
//! markers), `trail_cache` keeps long trails in view-sized textures,
//! `meshes` holds the static meshes (set, chassis, wheels, arrow),
//! `draw_list` builds the CPU-only list of draws for a frame and `passes`
//! records it into render passes.

mod background;
mod draw_list;
mod meshes;
mod passes;
mod pipelines;
mod scene_buffers;
mod trail_cache;

use std::collections::HashMap;
use std::num::NonZeroU64;

use glam::{DVec2, Mat4, Vec3};

use super::frame::{view_rects, FrameState, ViewKind, ViewRect};
use super::gpu::{line_buffer_usage, DrawUniform, GpuTrail, GrowBuffer, UNIFORM_SLOT};
use super::grid::{grid_steps, multiples};
use super::lod::{LinePoint, LodTrail, PEN_UP};
use super::overlay::Overlay;
use super::scene::{Mode, SceneInput, SwitchSet, TrailSample};
use super::theme::{Rgba, Theme};

use background::Background;
use draw_list::DrawBuilder;
use meshes::{StaticBuffers, StaticMesh, CIRCLE_SEGMENTS};
use scene_buffers::{source_buffer, GpuScene};
use trail_cache::{cache_texture, TrailCache};

/// Most draws in one frame (size of the uniform ring).
const MAX_DRAWS: usize = 128;
/// Raw samples per LOD chunk.
const LOD_CHUNK: usize = 1024;
/// Number of LOD levels.
const LOD_LEVELS: usize = 14;
/// First LOD level that drops retraced segments (tolerance extent·2^-12: about
/// 1/4 px when the whole scene spans 1000 px).
const LOD_RETRACE_FROM: usize = 4;
/// Simplification tolerance allowed when drawing, in pixels.
const LOD_TOLERANCE_PX: f64 = 0.25;

/// How the line shader's vertices get the two points of their segment.
///
/// Both give the same pixels; they differ in speed. `Pulled` is one plain
/// draw of 6·n vertices that read the points from a storage buffer. On a GPU
/// the two cost about the same, but CPU rasterizers such as lavapipe run a
/// draw's instances one at a time, so there `Instanced` costs several
/// microseconds per segment (about 25 ms for the paper scene's 5000 segments
/// even at 64×64 px) and `Pulled` a small fraction of that.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LinePath {
    /// Points from a storage buffer, indexed by `vertex_index / 6`.
    Pulled,
    /// One instance per segment; points as per-instance vertex attributes
    /// (for adapters without storage buffers in vertex shaders).
    Instanced,
}

/// Which trail of the scene.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Trail {
    M = 0,
    N = 1,
    P = 2,
    Error = 3,
    Reference = 4,
    Predicted = 5,
}

/// A vertex buffer a draw reads from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Source {
    /// Per-frame line points (grid, markers, link).
    ScratchLines,
    /// Rest markers of N.
    Rests,
    /// Raw samples of a trail.
    TrailRaw(Trail),
    /// A simplified level of a trail.
    TrailLevel(Trail, usize),
    /// A static line mesh.
    StaticLines(StaticMesh),
    /// A static fill mesh.
    StaticFill(StaticMesh),
    /// The trail cache in this slot, composited over the view.
    Cache(usize),
}

#[derive(Clone, Copy, Debug)]
struct DrawCmd {
    view: usize,
    uniform: u32,
    source: Source,
    fill: bool,
    first: u32,
    count: u32,
    /// `Some(slot)`: drawn into that trail cache before the frame's pass.
    target: Option<usize>,
    /// Part of its view's background (drawn before anything else that
    /// depends on the current sample): kept in [`Background`] while it repeats.
    background: bool,
}

/// Renders a [`SceneInput`] into any colour target (window surface or offscreen texture).
///
/// Usage per frame: [`Renderer::prepare`] then [`Renderer::render`]. Set the scene
/// once with [`Renderer::set_scene`]; grow it with [`Renderer::append_samples`].
pub struct Renderer {
    target_format: wgpu::TextureFormat,
    sample_count: u32,
    line_pipeline: wgpu::RenderPipeline,
    line_path: LinePath,
    /// Layout of group 1 (the points) for [`LinePath::Pulled`].
    points_layout: Option<wgpu::BindGroupLayout>,
    /// Group 1 for each buffer drawn from, and the frame it was last used in
    /// (a grown buffer is a new buffer; stale entries are dropped each frame).
    points_bind_groups: HashMap<(wgpu::Buffer, u64), (wgpu::BindGroup, u64)>,
    frames_encoded: u64,
    /// The line pipeline without MSAA, for drawing into trail caches (`None`
    /// when the main pipeline has no MSAA either).
    line_pipeline_1x: Option<wgpu::RenderPipeline>,
    composite_pipeline: wgpu::RenderPipeline,
    composite_layout: wgpu::BindGroupLayout,
    /// One per world trail (M, N, P).
    caches: Vec<TrailCache>,
    cache_enabled: bool,
    /// The views' backgrounds (clear, grid, reference, predicted path),
    /// copied instead of drawn while they stay the same.
    background: Background,
    /// The finest scales frames will be drawn at (world, phase; metres per
    /// px), when known: LOD levels finer than they need are not kept.
    finest_scale: Option<[f64; 2]>,
    /// Bumped by every `set_scene` (trail caches compare it).
    generation: u64,
    fill_pipeline: wgpu::RenderPipeline,
    uniform_buffer: wgpu::Buffer,
    uniform_bind_group: wgpu::BindGroup,
    msaa: Option<(wgpu::Texture, wgpu::TextureView, [u32; 2])>,
    statics: StaticBuffers,
    scratch: GrowBuffer,
    scene: Option<GpuScene>,
    // Per-frame state built by `prepare`.
    draws: Vec<DrawCmd>,
    uniforms: Vec<DrawUniform>,
    rects: Vec<ViewRect>,
    clear: wgpu::Color,
    size_px: [u32; 2],
    overlay: Overlay,
    /// Number of line segments drawn by the last prepared frame (for LOD
    /// checks; segments held in trail caches are not drawn again).
    pub last_instances: u32,
}

impl Renderer {
    /// Colour format this renderer draws into.
    pub fn target_format(&self) -> wgpu::TextureFormat {
        self.target_format
    }

    /// MSAA sample count.
    pub fn sample_count(&self) -> u32 {
        self.sample_count
    }

    /// How line segments are fed to the GPU.
    pub fn line_path(&self) -> LinePath {
        self.line_path
    }

    /// How many trails the prepared frame draws through a trail cache.
    pub fn trail_caches_in_use(&self) -> usize {
        self.caches.iter().filter(|c| c.used.is_some()).count()
    }

    /// Promises that frames of the next scenes are drawn at no finer scale
    /// than `world_mpp` and `phase_mpp` metres per pixel (a fixed camera, as
    /// in headless rendering): LOD levels finer than those scales need are
    /// then not kept, which for a long run is most of a trail's memory. The
    /// pictures are unchanged at these scales; finer ones draw raw samples.
    /// Scenes set then are taken as complete: the cells that retrace removal
    /// looks segments up in are freed after the upload (samples appended
    /// later are simplified without it). The app leaves it unset (it zooms).
    pub fn set_finest_scale(&mut self, world_mpp: f64, phase_mpp: f64) {
        self.finest_scale = Some([world_mpp, phase_mpp]);
    }

    /// Turns the trail caches on (the default) or off. With them, long world
    /// trails are kept in view-sized textures while the camera stands still,
    /// so a frame draws only what was added since the last one; off, every
    /// frame draws every (simplified) segment. The pictures agree to within
    /// 8-bit rounding of the cached layer.
    pub fn set_trail_cache(&mut self, enabled: bool) {
        self.cache_enabled = enabled;
        if !enabled {
            for cache in &mut self.caches {
                *cache = TrailCache::default();
            }
        }
    }

    /// Turns the background layer on (the default) or off. With it, each
    /// view's background (clear, grid, reference, predicted path; Ωρ in the
    /// phase view) is kept
    /// in a texture while it stays the same and copied into the target
    /// instead of drawn (where the target allows copies and MSAA is off);
    /// off, every frame draws it. The pictures are identical, byte for byte.
    pub fn set_background_layer(&mut self, enabled: bool) {
        self.background.set_enabled(enabled);
    }

    /// The scene as last set (plus appended samples), if any.
    pub fn scene(&self) -> Option<&SceneInput> {
        self.scene.as_ref().map(|s| &s.input)
    }

    /// Number of draw calls in the prepared frame (the scene pass, not egui).
    pub fn draw_calls(&self) -> usize {
        self.draws.iter().filter(|d| d.count > 0).count()
    }

    /// Whether the last encoded frame copied the views' backgrounds (clear,
    /// grid, reference, predicted path; Ωρ in the phase view) from the layer kept by an earlier
    /// frame instead of drawing them. False for a frame that (re)draws
    /// the layer, and always without a target that allows copies into it.
    pub fn background_reused(&self) -> bool {
        self.background.reused()
    }

    /// Frees egui textures released by the last frame. [`Renderer::render`] calls
    /// this; call it yourself after submitting when you use [`Renderer::encode`].
    pub fn finish_frame(&mut self) {
        self.overlay.free_textures();
    }
}

/// `c` in the target's colour space (linear for sRGB formats).
fn color_in(c: Rgba, srgb: bool) -> [f32; 4] {
    if srgb {
        c.to_linear()
    } else {
        c.0
    }
}
