//! The renderer: pipelines, scene buffers, per-frame draw list, egui overlay.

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

const DRAW_WGSL: &str = include_str!("../../shaders/draw.wgsl");
const LINE_WGSL: &str = include_str!("../../shaders/line.wgsl");
const LINE_PULLED_WGSL: &str = include_str!("../../shaders/line_pulled.wgsl");
const LINE_INSTANCED_WGSL: &str = include_str!("../../shaders/line_instanced.wgsl");
const FILL_WGSL: &str = include_str!("../../shaders/fill.wgsl");
const COMPOSITE_WGSL: &str = include_str!("../../shaders/composite.wgsl");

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
/// A world trail with at least this many simplified segments is drawn through
/// its [`TrailCache`]: below it, drawing directly is cheaper than compositing.
const CACHE_MIN_SEGMENTS: u32 = 1024;
/// Segments used for circles.
const CIRCLE_SEGMENTS: usize = 96;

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

/// Static meshes in unit sizes, placed by a model matrix.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum StaticMesh {
    /// Square `[-1, 1]²` (outline or fill).
    Square = 0,
    /// Unit circle / disc.
    Circle = 1,
    /// Robot chassis (robot width 1, body frame).
    Chassis = 2,
    /// Robot wheels (fill only).
    Wheels = 3,
    /// Heading arrow (fill only).
    Arrow = 4,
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
}

/// What a trail cache holds: the draw it was made with (uniform bytes,
/// source, view size, scene generation) — valid as long as none changes.
#[derive(Clone, Debug, PartialEq)]
struct CacheKey {
    uniform: Vec<u8>,
    source: Source,
    size: [u32; 2],
    generation: u64,
}

/// The simplified segments of one world trail, drawn into a texture the size
/// of the view (premultiplied alpha over transparent: `ALPHA_BLENDING` into a
/// cleared target gives exactly that). A frame composites the texture and
/// draws only the segments added since, plus the raw recent ones, so its
/// cost does not grow with the history while the camera stands still. Any
/// change of camera, size, colour, width, level or scene starts it afresh.
#[derive(Default)]
struct TrailCache {
    /// Texture, its view, the composite bind group, and the size.
    texture: Option<(wgpu::Texture, wgpu::TextureView, wgpu::BindGroup, [u32; 2])>,
    /// What the texture holds: its key and how many segments.
    holds: Option<(CacheKey, u32)>,
    /// What it will hold once this frame's cache draws are encoded.
    pending: Option<(CacheKey, u32)>,
    /// This frame's cache pass starts from transparent.
    clear: bool,
    /// Used by the prepared frame, at this size.
    used: Option<[u32; 2]>,
    /// The key of the last prepared frame that could have used this cache.
    /// A cache is (re)built only when a key repeats: a single frame, or a
    /// camera that moves every frame (follow, pan), is drawn directly.
    last_key: Option<CacheKey>,
}

struct GpuScene {
    input: SceneInput,
    /// World positions are uploaded relative to this point (f32 precision).
    origin: DVec2,
    /// Indexed by [`Trail`]; the predicted path may be absent.
    trails: Vec<Option<GpuTrail>>,
    /// Where N comes to rest (control switched off): two points per event.
    rests: RestMarkers,
}

/// Positions of N where a control-off interval starts, as zero-length segments
/// (`p`, `p` pen-up) so that one instance per event draws a dot.
struct RestMarkers {
    points: Vec<LinePoint>,
    /// Sample index of each event (increasing).
    samples: Vec<usize>,
    buffer: GrowBuffer,
}

impl RestMarkers {
    fn extend(
        &mut self,
        first_index: usize,
        samples: &[TrailSample],
        previous: Option<Mode>,
        rel: &impl Fn([f64; 2]) -> [f32; 2],
    ) {
        let mut previous = previous;
        for (j, s) in samples.iter().enumerate() {
            if s.mode == Mode::Off && previous != Some(Mode::Off) {
                let p = LinePoint::new(rel(s.n), Mode::Off.index());
                self.points.push(p);
                self.points.push(LinePoint {
                    style: p.style | PEN_UP,
                    ..p
                });
                self.samples.push(first_index + j);
            }
            previous = Some(s.mode);
        }
    }

    /// Instances drawing the events up to sample `upto`.
    fn instances(&self, upto: usize) -> u32 {
        let events = self.samples.partition_point(|&j| j <= upto) as u32;
        (2 * events).saturating_sub(1)
    }
}

struct StaticBuffers {
    lines: Vec<(wgpu::Buffer, u32)>,
    fills: Vec<(wgpu::Buffer, u32)>,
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
    /// Creates pipelines for `target_format` with `sample_count` MSAA samples
    /// (1 disables MSAA; lines are anti-aliased analytically either way), with
    /// the fastest [`LinePath`] the adapter supports.
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        target_format: wgpu::TextureFormat,
        sample_count: u32,
    ) -> Self {
        Self::with_line_path(device, queue, target_format, sample_count, LinePath::Pulled)
    }

    /// Like [`Renderer::new`], preferring `line_path`. `Pulled` falls back to
    /// `Instanced` where the adapter has no storage buffers in vertex shaders
    /// (some OpenGL ES drivers); [`Renderer::line_path`] tells which is used.
    pub fn with_line_path(
        device: &wgpu::Device,
        _queue: &wgpu::Queue,
        target_format: wgpu::TextureFormat,
        sample_count: u32,
        line_path: LinePath,
    ) -> Self {
        let sample_count = sample_count.max(1);
        let bind_group_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("intertrack draw uniforms"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: true,
                    min_binding_size: NonZeroU64::new(std::mem::size_of::<DrawUniform>() as u64),
                },
                count: None,
            }],
        });
        let uniform_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("intertrack draw uniforms"),
            size: UNIFORM_SLOT * MAX_DRAWS as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let uniform_bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("intertrack draw uniforms"),
            layout: &bind_group_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &uniform_buffer,
                    offset: 0,
                    size: NonZeroU64::new(std::mem::size_of::<DrawUniform>() as u64),
                }),
            }],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("intertrack"),
            bind_group_layouts: &[Some(&bind_group_layout)],
            immediate_size: 0,
        });
        let fill_module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("fill.wgsl"),
            source: wgpu::ShaderSource::Wgsl(format!("{DRAW_WGSL}\n{FILL_WGSL}").into()),
        });
        let point_stride = std::mem::size_of::<LinePoint>() as u64;
        let this_point = [
            wgpu::VertexAttribute {
                format: wgpu::VertexFormat::Float32x2,
                offset: 0,
                shader_location: 0,
            },
            wgpu::VertexAttribute {
                format: wgpu::VertexFormat::Uint32,
                offset: 8,
                shader_location: 1,
            },
            wgpu::VertexAttribute {
                format: wgpu::VertexFormat::Float32,
                offset: 12,
                shader_location: 3,
            },
        ];
        let next_point = [wgpu::VertexAttribute {
            format: wgpu::VertexFormat::Float32x2,
            offset: 0,
            shader_location: 2,
        }];
        let line_buffers = [
            Some(wgpu::VertexBufferLayout {
                array_stride: point_stride,
                step_mode: wgpu::VertexStepMode::Instance,
                attributes: &this_point,
            }),
            Some(wgpu::VertexBufferLayout {
                array_stride: point_stride,
                step_mode: wgpu::VertexStepMode::Instance,
                attributes: &next_point,
            }),
        ];
        let fill_attr = [wgpu::VertexAttribute {
            format: wgpu::VertexFormat::Float32x2,
            offset: 0,
            shader_location: 0,
        }];
        let fill_buffers = [Some(wgpu::VertexBufferLayout {
            array_stride: 8,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &fill_attr,
        })];
        let targets = [Some(wgpu::ColorTargetState {
            format: target_format,
            blend: Some(wgpu::BlendState::ALPHA_BLENDING),
            write_mask: wgpu::ColorWrites::ALL,
        })];
        let make_with = |label,
                         layout: &wgpu::PipelineLayout,
                         module: &wgpu::ShaderModule,
                         buffers: &[Option<wgpu::VertexBufferLayout>],
                         sample_count: u32,
                         targets: &[Option<wgpu::ColorTargetState>]| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(layout),
                vertex: wgpu::VertexState {
                    module,
                    entry_point: Some("vs_main"),
                    compilation_options: Default::default(),
                    buffers,
                },
                primitive: wgpu::PrimitiveState::default(),
                depth_stencil: None,
                multisample: wgpu::MultisampleState {
                    count: sample_count,
                    ..Default::default()
                },
                fragment: Some(wgpu::FragmentState {
                    module,
                    entry_point: Some("fs_main"),
                    compilation_options: Default::default(),
                    targets,
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let make_n = |label,
                      layout: &wgpu::PipelineLayout,
                      module: &wgpu::ShaderModule,
                      buffers: &[Option<wgpu::VertexBufferLayout>],
                      sample_count: u32| {
            make_with(label, layout, module, buffers, sample_count, &targets)
        };
        let make =
            |label, layout, module, buffers| make_n(label, layout, module, buffers, sample_count);
        let line_module = |entry: &str| {
            device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("line.wgsl"),
                source: wgpu::ShaderSource::Wgsl(
                    format!("{DRAW_WGSL}\n{LINE_WGSL}\n{entry}").into(),
                ),
            })
        };
        // The pulled path, where the device takes it: validation errors (no
        // storage buffers in vertex shaders) are caught and mean "fall back".
        let pulled = (line_path == LinePath::Pulled
            && device.limits().max_storage_buffers_per_shader_stage > 0)
            .then(|| {
                let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
                let points_layout =
                    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                        label: Some("intertrack line points"),
                        entries: &[wgpu::BindGroupLayoutEntry {
                            binding: 0,
                            visibility: wgpu::ShaderStages::VERTEX,
                            ty: wgpu::BindingType::Buffer {
                                ty: wgpu::BufferBindingType::Storage { read_only: true },
                                has_dynamic_offset: false,
                                min_binding_size: None,
                            },
                            count: None,
                        }],
                    });
                let pulled_layout =
                    device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                        label: Some("intertrack pulled lines"),
                        bind_group_layouts: &[Some(&bind_group_layout), Some(&points_layout)],
                        immediate_size: 0,
                    });
                let module = line_module(LINE_PULLED_WGSL);
                let make = |n| make_n("intertrack lines (pulled)", &pulled_layout, &module, &[], n);
                let pipelines = (make(sample_count), (sample_count > 1).then(|| make(1)));
                let failed = pollster::block_on(scope.pop()).is_some();
                (!failed).then_some((pipelines, points_layout))
            })
            .flatten();
        // The 1x copy (for trail caches) only when the main pipeline has MSAA.
        let ((line_pipeline, line_pipeline_1x), line_path, points_layout) = match pulled {
            Some((pipelines, points_layout)) => (pipelines, LinePath::Pulled, Some(points_layout)),
            None => {
                let module = line_module(LINE_INSTANCED_WGSL);
                let make = |n| make_n("intertrack lines", &layout, &module, &line_buffers, n);
                let pipelines = (make(sample_count), (sample_count > 1).then(|| make(1)));
                (pipelines, LinePath::Instanced, None)
            }
        };
        let composite_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("intertrack trail cache"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Texture {
                    sample_type: wgpu::TextureSampleType::Float { filterable: false },
                    view_dimension: wgpu::TextureViewDimension::D2,
                    multisampled: false,
                },
                count: None,
            }],
        });
        let composite_pipeline = {
            let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("composite.wgsl"),
                source: wgpu::ShaderSource::Wgsl(COMPOSITE_WGSL.into()),
            });
            let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("intertrack trail cache"),
                bind_group_layouts: &[Some(&composite_layout)],
                immediate_size: 0,
            });
            let premultiplied = [Some(wgpu::ColorTargetState {
                format: target_format,
                blend: Some(wgpu::BlendState::PREMULTIPLIED_ALPHA_BLENDING),
                write_mask: wgpu::ColorWrites::ALL,
            })];
            make_with(
                "intertrack trail cache composite",
                &layout,
                &module,
                &[],
                sample_count,
                &premultiplied,
            )
        };
        let fill_pipeline = make("intertrack fills", &layout, &fill_module, &fill_buffers);

        Renderer {
            target_format,
            sample_count,
            line_pipeline,
            line_path,
            points_layout,
            points_bind_groups: HashMap::new(),
            frames_encoded: 0,
            line_pipeline_1x,
            composite_pipeline,
            composite_layout,
            caches: (0..3).map(|_| TrailCache::default()).collect(),
            cache_enabled: true,
            generation: 0,
            fill_pipeline,
            uniform_buffer,
            uniform_bind_group,
            msaa: None,
            statics: StaticBuffers::new(device),
            scratch: GrowBuffer::new(device, "intertrack scratch lines", 64 * 1024),
            scene: None,
            draws: Vec::new(),
            uniforms: Vec::new(),
            rects: Vec::new(),
            clear: wgpu::Color::WHITE,
            size_px: [1, 1],
            overlay: Overlay::new(device, target_format, sample_count),
            last_instances: 0,
        }
    }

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

    /// Replaces the scene: uploads trails, reference and predicted paths once.
    pub fn set_scene(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, scene: &SceneInput) {
        let (min, max) = scene.world_bounds();
        let origin = DVec2::new(0.5 * (min[0] + max[0]), 0.5 * (min[1] + max[1]));
        let world_extent = (max[0] - min[0]).max(max[1] - min[1]).max(1e-6);
        let (pmin, pmax) = scene.phase_bounds();
        let phase_extent = (pmax[0] - pmin[0]).max(pmax[1] - pmin[1]).max(1e-9);
        let rel = |q: [f64; 2]| [(q[0] - origin.x) as f32, (q[1] - origin.y) as f32];
        let lod = |extent: f64| {
            LodTrail::new(
                (extent * 2f64.powi(-16)) as f32,
                LOD_LEVELS,
                LOD_CHUNK,
                LOD_RETRACE_FROM,
            )
        };
        let mut trails = Vec::with_capacity(6);
        for trail in [Trail::M, Trail::N, Trail::P, Trail::Error] {
            let extent = if trail == Trail::Error {
                phase_extent
            } else {
                world_extent
            };
            let mut lod = lod(extent);
            lod.extend(scene.samples.iter().map(|s| trail_point(trail, s, &rel)));
            trails.push(Some(GpuTrail::new(device, queue, lod)));
        }
        // Whole paths, with their arc length per point (dashes).
        let path = |pts: &[[f64; 2]]| {
            let mut arc = 0.0f64;
            let mut lod = lod(world_extent);
            lod.extend(pts.iter().enumerate().map(|(j, &q)| {
                if j > 0 {
                    let p = pts[j - 1];
                    arc += (q[0] - p[0]).hypot(q[1] - p[1]);
                }
                LinePoint {
                    arc_bits: (arc as f32).to_bits(),
                    ..LinePoint::new(rel(q), 0)
                }
            }));
            GpuTrail::new(device, queue, lod)
        };
        trails.push(Some(path(&scene.reference_path)));
        trails.push(scene.predicted.as_deref().map(path));
        let mut rests = RestMarkers {
            points: Vec::new(),
            samples: Vec::new(),
            buffer: GrowBuffer::new(device, "rest markers", 4096),
        };
        rests.extend(0, &scene.samples, None, &rel);
        rests
            .buffer
            .sync(device, queue, bytemuck::cast_slice(&rests.points), true);
        self.generation += 1;
        self.scene = Some(GpuScene {
            input: scene.clone(),
            origin,
            trails,
            rests,
        });
    }

    /// Appends samples to the current scene (live use). Only the new data is
    /// uploaded; simplified levels are extended chunk by chunk.
    pub fn append_samples(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        samples: &[TrailSample],
    ) {
        let Some(scene) = &mut self.scene else {
            return;
        };
        let origin = scene.origin;
        let rel = |q: [f64; 2]| [(q[0] - origin.x) as f32, (q[1] - origin.y) as f32];
        for (trail, gpu) in [Trail::M, Trail::N, Trail::P, Trail::Error]
            .into_iter()
            .zip(scene.trails.iter_mut().flatten())
        {
            gpu.extend(
                device,
                queue,
                samples.iter().map(|s| trail_point(trail, s, &rel)),
            );
        }
        let previous = scene.input.samples.last().map(|s| s.mode);
        let first = scene.input.samples.len();
        scene.rests.extend(first, samples, previous, &rel);
        scene.rests.buffer.sync(
            device,
            queue,
            bytemuck::cast_slice(&scene.rests.points),
            false,
        );
        scene.input.samples.extend_from_slice(samples);
    }

    /// The scene as last set (plus appended samples), if any.
    pub fn scene(&self) -> Option<&SceneInput> {
        self.scene.as_ref().map(|s| &s.input)
    }

    /// Builds the draw list and overlay for `frame` and uploads per-frame data.
    pub fn prepare(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, frame: &FrameState) {
        self.draws.clear();
        self.uniforms.clear();
        self.size_px = [frame.size_px[0].max(1), frame.size_px[1].max(1)];
        self.rects = view_rects(frame.layout, self.size_px);
        let srgb = self.target_format.is_srgb();
        let theme = &frame.theme;
        let bg = color_in(theme.background, srgb);
        self.clear = wgpu::Color {
            r: f64::from(bg[0]),
            g: f64::from(bg[1]),
            b: f64::from(bg[2]),
            a: 1.0,
        };
        self.ensure_msaa(device);

        let mut scratch: Vec<LinePoint> = Vec::new();
        let mut instances = 0;
        for cache in &mut self.caches {
            cache.used = None;
            cache.pending = None;
        }
        if let Some(scene) = &self.scene {
            let mut b = DrawBuilder {
                draws: &mut self.draws,
                uniforms: &mut self.uniforms,
                scratch: &mut scratch,
                caches: if self.cache_enabled {
                    &mut self.caches[..]
                } else {
                    &mut []
                },
                generation: self.generation,
                srgb,
                scale: frame.scale,
                theme,
                palette: theme.modes.map(|c| color_in(c, srgb)),
            };
            for (view, rect) in self.rects.iter().enumerate() {
                match rect.kind {
                    ViewKind::World => b.world_view(view, rect, scene, frame),
                    ViewKind::Phase => b.phase_view(view, rect, scene, frame),
                }
            }
            instances = self
                .draws
                .iter()
                .filter(|d| !d.fill && !matches!(d.source, Source::Cache(_)))
                .map(|d| d.count)
                .sum();
        }
        for cache in &mut self.caches {
            let Some(size) = cache.used else {
                continue;
            };
            if !matches!(&cache.texture, Some((.., held)) if *held == size) {
                cache.texture = Some(cache_texture(
                    device,
                    &self.composite_layout,
                    self.target_format,
                    size,
                ));
                // A new texture holds nothing (the key has changed with the
                // size, so this frame's cache draws start from 0 anyway).
                cache.holds = None;
            }
        }
        self.last_instances = instances;
        self.scratch
            .sync(device, queue, bytemuck::cast_slice(&scratch), true);
        if !self.uniforms.is_empty() {
            let mut bytes = vec![0u8; self.uniforms.len() * UNIFORM_SLOT as usize];
            for (j, u) in self.uniforms.iter().enumerate() {
                let at = j * UNIFORM_SLOT as usize;
                bytes[at..at + std::mem::size_of::<DrawUniform>()]
                    .copy_from_slice(bytemuck::bytes_of(u));
            }
            queue.write_buffer(&self.uniform_buffer, 0, &bytes);
        }
        let scene_input = self.scene.as_ref().map(|s| &s.input);
        self.overlay
            .prepare(device, queue, frame, &self.rects, scene_input);
    }

    fn ensure_msaa(&mut self, device: &wgpu::Device) {
        if self.sample_count <= 1 {
            self.msaa = None;
            return;
        }
        if matches!(&self.msaa, Some((_, _, size)) if *size == self.size_px) {
            return;
        }
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("intertrack msaa"),
            size: wgpu::Extent3d {
                width: self.size_px[0],
                height: self.size_px[1],
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: self.sample_count,
            dimension: wgpu::TextureDimension::D2,
            format: self.target_format,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            view_formats: &[],
        });
        let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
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
            let mut pass = encoder
                .begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some("intertrack trail cache"),
                    color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                        view: cache_view,
                        depth_slice: None,
                        resolve_target: None,
                        ops: wgpu::Operations {
                            load: if cache.clear {
                                wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT)
                            } else {
                                wgpu::LoadOp::Load
                            },
                            store: wgpu::StoreOp::Store,
                        },
                    })],
                    depth_stencil_attachment: None,
                    timestamp_writes: None,
                    occlusion_query_set: None,
                    multiview_mask: None,
                })
                .forget_lifetime();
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
        let (view, resolve_target) = match &self.msaa {
            Some((_, msaa_view, _)) => (msaa_view, Some(target)),
            None => (target, None),
        };
        let mut pass = encoder
            .begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("intertrack scene"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view,
                    depth_slice: None,
                    resolve_target,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(self.clear),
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
            .forget_lifetime();
        if let Some(scene) = &self.scene {
            pass.set_bind_group(0, &self.uniform_bind_group, &[0]);
            for cmd in &self.draws {
                if cmd.count == 0 || cmd.target.is_some() {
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
                    let Some((.., group, _)) =
                        self.caches.get(slot).and_then(|c| c.texture.as_ref())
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
                        &mut pass,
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

    /// Number of draw calls in the prepared frame (the scene pass, not egui).
    pub fn draw_calls(&self) -> usize {
        self.draws.iter().filter(|d| d.count > 0).count()
    }

    /// Frees egui textures released by the last frame. [`Renderer::render`] calls
    /// this; call it yourself after submitting when you use [`Renderer::encode`].
    pub fn finish_frame(&mut self) {
        self.overlay.free_textures();
    }
}

fn trail_point(trail: Trail, s: &TrailSample, rel: &impl Fn([f64; 2]) -> [f32; 2]) -> LinePoint {
    match trail {
        Trail::M => LinePoint::new(rel(s.m), 0),
        Trail::N => LinePoint::new(rel(s.n), s.mode.index()),
        // Whole paths are not built from samples; P is a harmless stand-in.
        Trail::P | Trail::Reference | Trail::Predicted => LinePoint::new(rel(s.p), 0),
        Trail::Error => LinePoint::new([s.e[0] as f32, s.e[1] as f32], s.mode.index()),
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

/// Records one line draw: pulled from a storage buffer (group 1, cached per
/// buffer window and marked used in `frame`) when `points_layout` is given,
/// otherwise one instance per segment.
///
/// A buffer larger than the device's largest storage binding (128 MiB, 8M
/// points, by default) is bound in aligned windows, one draw per window.
// `wgpu::Buffer` hashes and compares by its id, which never changes: the
// interior mutability clippy sees cannot move a key.
#[allow(clippy::too_many_arguments, clippy::mutable_key_type)]
fn draw_lines(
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
                pass.draw(vertices(first)..vertices(last), 0..1);
                first = last;
            }
        }
        None => {
            pass.set_vertex_buffer(0, buffer.slice(..));
            pass.set_vertex_buffer(1, buffer.slice(16..));
            pass.draw(0..6, cmd.first..cmd.first + cmd.count);
        }
    }
}

/// A trail cache texture of `size` in `format`, its view and composite bind group.
fn cache_texture(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    format: wgpu::TextureFormat,
    size: [u32; 2],
) -> (wgpu::Texture, wgpu::TextureView, wgpu::BindGroup, [u32; 2]) {
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("intertrack trail cache"),
        size: wgpu::Extent3d {
            width: size[0].max(1),
            height: size[1].max(1),
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
        view_formats: &[],
    });
    let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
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

fn source_buffer<'a>(
    scene: &'a GpuScene,
    statics: &'a StaticBuffers,
    scratch: &'a GrowBuffer,
    source: Source,
) -> Option<&'a wgpu::Buffer> {
    Some(match source {
        Source::ScratchLines => &scratch.buffer,
        Source::Rests => &scene.rests.buffer.buffer,
        Source::TrailRaw(t) => &scene.trails.get(t as usize)?.as_ref()?.raw.buffer,
        Source::TrailLevel(t, k) => {
            &scene
                .trails
                .get(t as usize)?
                .as_ref()?
                .levels
                .get(k)?
                .buffer
        }
        Source::StaticLines(m) => &statics.lines.get(m as usize)?.0,
        Source::StaticFill(m) => &statics.fills.get(m as usize)?.0,
        Source::Cache(_) => return None,
    })
}

impl StaticBuffers {
    fn new(device: &wgpu::Device) -> Self {
        use wgpu::util::DeviceExt;
        let circle: Vec<[f32; 2]> = (0..=CIRCLE_SEGMENTS)
            .map(|j| {
                let a = j as f32 / CIRCLE_SEGMENTS as f32 * std::f32::consts::TAU;
                [a.cos(), a.sin()]
            })
            .collect();
        let square = vec![
            [-1.0, -1.0],
            [1.0, -1.0],
            [1.0, 1.0],
            [-1.0, 1.0],
            [-1.0, -1.0],
        ];
        let polyline = |pts: &[[f32; 2]]| -> Vec<LinePoint> {
            pts.iter().map(|&p| LinePoint::new(p, 0)).collect()
        };
        // Outlines of the fills that have none of their own (wheels, arrow):
        // a thin line in the fill's colour anti-aliases their edges when
        // there is no MSAA.
        let mut wheel_outlines = polyline(&rect_outline(WHEEL_LEFT));
        if let Some(last) = wheel_outlines.last_mut() {
            last.style = PEN_UP;
        }
        wheel_outlines.extend(polyline(&rect_outline(WHEEL_RIGHT)));
        let arrow = [[0.78, 0.0], [0.48, 0.17], [0.48, -0.17]];
        let line_meshes: [Vec<LinePoint>; 5] = [
            polyline(&square),
            polyline(&circle),
            polyline(&rect_outline(CHASSIS)),
            wheel_outlines,
            polyline(&[arrow[0], arrow[1], arrow[2], arrow[0]]),
        ];
        let mut wheels = rect_fill(WHEEL_LEFT);
        wheels.extend(rect_fill(WHEEL_RIGHT));
        let disc: Vec<[f32; 2]> = (0..CIRCLE_SEGMENTS)
            .flat_map(|j| [[0.0, 0.0], circle[j], circle[j + 1]])
            .collect();
        let fill_meshes: [Vec<[f32; 2]>; 5] = [
            rect_fill([-1.0, -1.0, 1.0, 1.0]),
            disc,
            rect_fill(CHASSIS),
            wheels,
            arrow.to_vec(),
        ];
        let lines = line_meshes
            .iter()
            .map(|points| {
                let mut points = points.clone();
                let last = points[points.len() - 1];
                points.push(LinePoint::pen_up(last.pos)); // spare for offset binding
                let buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("intertrack static lines"),
                    contents: bytemuck::cast_slice(&points),
                    usage: line_buffer_usage(device),
                });
                (buffer, (points.len() - 2) as u32)
            })
            .collect();
        let fills = fill_meshes
            .iter()
            .map(|pts| {
                let buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("intertrack static fill"),
                    contents: bytemuck::cast_slice(pts),
                    usage: wgpu::BufferUsages::VERTEX,
                });
                (buffer, pts.len() as u32)
            })
            .collect();
        StaticBuffers { lines, fills }
    }
}

// Robot geometry in the body frame, in units of the robot (wheel-track) width.
// M (axle midpoint) is the origin, x forward.
/// Chassis `[x0, y0, x1, y1]`.
const CHASSIS: [f32; 4] = [-0.32, -0.38, 0.82, 0.38];
const WHEEL_LEFT: [f32; 4] = [-0.24, 0.41, 0.24, 0.56];
const WHEEL_RIGHT: [f32; 4] = [-0.24, -0.56, 0.24, -0.41];

fn rect_outline(r: [f32; 4]) -> Vec<[f32; 2]> {
    vec![
        [r[0], r[1]],
        [r[2], r[1]],
        [r[2], r[3]],
        [r[0], r[3]],
        [r[0], r[1]],
    ]
}

fn rect_fill(r: [f32; 4]) -> Vec<[f32; 2]> {
    vec![
        [r[0], r[1]],
        [r[2], r[1]],
        [r[2], r[3]],
        [r[0], r[1]],
        [r[2], r[3]],
        [r[0], r[3]],
    ]
}

/// Collects draws and their uniforms for one frame.
struct DrawBuilder<'a> {
    draws: &'a mut Vec<DrawCmd>,
    uniforms: &'a mut Vec<DrawUniform>,
    scratch: &'a mut Vec<LinePoint>,
    /// Trail caches by slot (empty: caching off).
    caches: &'a mut [TrailCache],
    generation: u64,
    srgb: bool,
    scale: f32,
    theme: &'a Theme,
    palette: [[f32; 4]; 4],
}

/// Line widths in points.
mod width {
    pub const GRID_MINOR: f32 = 1.0;
    pub const GRID_MAJOR: f32 = 1.0;
    pub const AXIS: f32 = 1.25;
    pub const REFERENCE: f32 = 4.0;
    pub const PREDICTED: f32 = 1.5;
    pub const P_TRAIL: f32 = 1.25;
    pub const M_TRAIL: f32 = 1.25;
    pub const N_TRAIL: f32 = 2.5;
    pub const SET: f32 = 1.5;
    pub const ROBOT: f32 = 1.5;
    pub const REST: f32 = 5.0;
    /// Edge of a fill with no outline of its own.
    pub const FILL_EDGE: f32 = 0.75;
}

impl DrawBuilder<'_> {
    fn push(
        &mut self,
        view: usize,
        source: Source,
        fill: bool,
        first: u32,
        count: u32,
        uniform: DrawUniform,
    ) -> bool {
        self.push_to(None, view, source, fill, first, count, uniform)
    }

    /// Like `push`, into trail cache `target` when `Some`. False when the
    /// draw list is full (nothing pushed).
    #[allow(clippy::too_many_arguments)]
    fn push_to(
        &mut self,
        target: Option<usize>,
        view: usize,
        source: Source,
        fill: bool,
        first: u32,
        count: u32,
        mut uniform: DrawUniform,
    ) -> bool {
        if count == 0 || self.uniforms.len() >= MAX_DRAWS {
            return false;
        }
        uniform.palette = self.palette;
        self.uniforms.push(uniform);
        self.draws.push(DrawCmd {
            view,
            uniform: (self.uniforms.len() - 1) as u32,
            source,
            fill,
            first,
            count,
            target,
        });
        true
    }

    /// A world trail (M, N or P) through its cache when it is long enough:
    /// the cached simplified segments, composited, then the ones added since
    /// the cache was last drawn (into the cache), then the recent raw ones.
    #[allow(clippy::too_many_arguments)]
    fn trail_cached(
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

    fn uniform(
        &self,
        clip_from_local: Mat4,
        color: Rgba,
        width_pt: f32,
        rect: &ViewRect,
    ) -> DrawUniform {
        DrawUniform::new(
            clip_from_local,
            color_in(color, self.srgb),
            [rect.w as f32, rect.h as f32],
            width_pt * self.scale,
        )
    }

    /// Adds scratch line points and a draw for them.
    fn scratch_lines(
        &mut self,
        view: usize,
        rect: &ViewRect,
        clip_from_local: Mat4,
        color: Rgba,
        width_pt: f32,
        points: impl IntoIterator<Item = LinePoint>,
    ) {
        let first = self.scratch.len() as u32;
        self.scratch.extend(points);
        let n = self.scratch.len() as u32 - first;
        if n < 2 {
            return;
        }
        let u = self.uniform(clip_from_local, color, width_pt, rect);
        self.push(view, Source::ScratchLines, false, first, n - 1, u);
    }

    /// A disc marker of diameter `size_pt` at `at` (local coordinates).
    fn marker(
        &mut self,
        view: usize,
        rect: &ViewRect,
        clip: Mat4,
        at: [f32; 2],
        color: Rgba,
        size_pt: f32,
    ) {
        // A zero-length segment is a disc of diameter `size_pt`.
        let p = LinePoint::new(at, 0);
        self.scratch_lines(view, rect, clip, color, size_pt, [p, p]);
    }

    fn grid(
        &mut self,
        view: usize,
        rect: &ViewRect,
        cam: &super::Camera2d,
        origin: DVec2,
        clip: Mat4,
    ) {
        let (min, max) = cam.visible(rect.size());
        let (major, minor) = grid_steps(cam.metres_per_px, 90.0 * f64::from(self.scale));
        let rel = |x: f64, y: f64| [(x - origin.x) as f32, (y - origin.y) as f32];
        let lines = |step: f64, skip_major: bool| {
            let mut pts = Vec::new();
            for k in multiples(min.x, max.x, step) {
                let x = k as f64 * step;
                if skip_major && is_multiple(x, major) {
                    continue;
                }
                pts.push(LinePoint::new(rel(x, min.y), 0));
                pts.push(LinePoint::pen_up(rel(x, max.y)));
            }
            for k in multiples(min.y, max.y, step) {
                let y = k as f64 * step;
                if skip_major && is_multiple(y, major) {
                    continue;
                }
                pts.push(LinePoint::new(rel(min.x, y), 0));
                pts.push(LinePoint::pen_up(rel(max.x, y)));
            }
            pts
        };
        if minor / cam.metres_per_px >= 8.0 * f64::from(self.scale) {
            let pts = lines(minor, true);
            self.scratch_lines(
                view,
                rect,
                clip,
                self.theme.grid_minor,
                width::GRID_MINOR,
                pts,
            );
        }
        let pts = lines(major, false);
        self.scratch_lines(
            view,
            rect,
            clip,
            self.theme.grid_major,
            width::GRID_MAJOR,
            pts,
        );
        // Axes through the origin when visible.
        let mut axes = Vec::new();
        if min.x <= 0.0 && max.x >= 0.0 {
            axes.push(LinePoint::new(rel(0.0, min.y), 0));
            axes.push(LinePoint::pen_up(rel(0.0, max.y)));
        }
        if min.y <= 0.0 && max.y >= 0.0 {
            axes.push(LinePoint::new(rel(min.x, 0.0), 0));
            axes.push(LinePoint::pen_up(rel(max.x, 0.0)));
        }
        self.scratch_lines(view, rect, clip, self.theme.axis, width::AXIS, axes);
    }

    /// Draws the prefix `0..=upto` of a trail with the coarsest adequate LOD.
    fn trail(
        &mut self,
        view: usize,
        scene: &GpuScene,
        trail: Trail,
        upto: usize,
        metres_per_px: f64,
        mut u: DrawUniform,
    ) {
        let Some(gpu) = scene.trails.get(trail as usize).and_then(Option::as_ref) else {
            return;
        };
        if matches!(trail, Trail::N | Trail::Error) {
            u.use_palette = 1;
        }
        let prefix = gpu
            .lod
            .prefix(upto, (LOD_TOLERANCE_PX * metres_per_px) as f32);
        if let Some(k) = prefix.level {
            let r = prefix.level_segments;
            self.push(
                view,
                Source::TrailLevel(trail, k),
                false,
                r.first,
                r.count,
                u,
            );
        }
        let r = prefix.raw_segments;
        self.push(view, Source::TrailRaw(trail), false, r.first, r.count, u);
    }

    fn world_view(&mut self, view: usize, rect: &ViewRect, scene: &GpuScene, frame: &FrameState) {
        let theme = self.theme;
        let cam = &frame.world_camera;
        let clip_from_world = cam.clip_from_world_relative(scene.origin, rect.size());
        if frame.show_grid {
            self.grid(view, rect, cam, scene.origin, clip_from_world);
        }
        let mpp = cam.metres_per_px;
        let u = self.uniform(clip_from_world, theme.reference, width::REFERENCE, rect);
        self.trail(view, scene, Trail::Reference, usize::MAX, mpp, u);
        if frame.show_predicted {
            let mut u = self.uniform(clip_from_world, theme.predicted, width::PREDICTED, rect);
            u.dash = [8.0 * self.scale, (1.0 / mpp) as f32, 0.6, 0.0];
            self.trail(view, scene, Trail::Predicted, usize::MAX, mpp, u);
        }
        let samples = &scene.input.samples;
        let Some(upto) = samples
            .len()
            .checked_sub(1)
            .map(|last| frame.sample.min(last))
        else {
            return;
        };
        let s = samples[upto];
        let rel = |q: [f64; 2]| {
            Vec3::new(
                (q[0] - scene.origin.x) as f32,
                (q[1] - scene.origin.y) as f32,
                0.0,
            )
        };
        let inside = scene.input.in_set(&s);
        let set_color = if inside {
            theme.set_inside
        } else {
            theme.set_outside
        };

        // Ωρ around P, axes of the body frame.
        let half_side = (1.0 / scene.input.rho.max(1e-12)) as f32;
        let world_from_set = Mat4::from_translation(rel(s.p))
            * Mat4::from_rotation_z(s.theta as f32)
            * Mat4::from_scale(Vec3::new(half_side, half_side, 1.0));
        let clip_from_set = clip_from_world * world_from_set;
        let mesh = match scene.input.set {
            SwitchSet::Box => StaticMesh::Square,
            SwitchSet::Disc => StaticMesh::Circle,
        };
        self.fill_mesh(
            view,
            rect,
            clip_from_set,
            mesh,
            set_color.with_alpha(theme.set_fill_alpha),
        );
        self.line_mesh(view, rect, clip_from_set, mesh, set_color, width::SET);

        // Trails up to now.
        let u = self.uniform(clip_from_world, theme.p_trail, width::P_TRAIL, rect);
        self.trail_cached(view, rect, scene, Trail::P, upto, mpp, u);
        let u = self.uniform(clip_from_world, theme.m_trail, width::M_TRAIL, rect);
        self.trail_cached(view, rect, scene, Trail::M, upto, mpp, u);
        let u = self.uniform(clip_from_world, theme.text, width::N_TRAIL, rect);
        self.trail_cached(view, rect, scene, Trail::N, upto, mpp, u);
        // N does not move while control is off: mark where it rests.
        let mut u = self.uniform(clip_from_world, theme.text, width::REST, rect);
        u.use_palette = 1;
        let n = scene.rests.instances(upto);
        self.push(view, Source::Rests, false, 0, n, u);

        // Robot, to scale, in the body frame.
        let w = scene.input.drawn_robot_width() as f32;
        let world_from_body = Mat4::from_translation(rel(s.m))
            * Mat4::from_rotation_z(s.theta as f32)
            * Mat4::from_scale(Vec3::new(w, w, 1.0));
        let clip_from_body = clip_from_world * world_from_body;
        self.fill_mesh(
            view,
            rect,
            clip_from_body,
            StaticMesh::Chassis,
            theme.chassis_fill,
        );
        self.line_mesh(
            view,
            rect,
            clip_from_body,
            StaticMesh::Chassis,
            theme.chassis_line,
            width::ROBOT,
        );
        for mesh in [StaticMesh::Wheels, StaticMesh::Arrow] {
            self.fill_mesh(view, rect, clip_from_body, mesh, theme.chassis_line);
            self.line_mesh(
                view,
                rect,
                clip_from_body,
                mesh,
                theme.chassis_line,
                width::FILL_EDGE,
            );
        }

        // Rigid link M → N, with M, N and P marked.
        let (m, n, p) = (rel(s.m), rel(s.n), rel(s.p));
        self.scratch_lines(
            view,
            rect,
            clip_from_world,
            theme.chassis_line,
            width::ROBOT,
            [LinePoint::new([m.x, m.y], 0), LinePoint::new([n.x, n.y], 0)],
        );
        self.marker(
            view,
            rect,
            clip_from_world,
            [m.x, m.y],
            theme.chassis_line,
            5.0,
        );
        self.marker(
            view,
            rect,
            clip_from_world,
            [n.x, n.y],
            theme.chassis_line,
            10.0,
        );
        self.marker(
            view,
            rect,
            clip_from_world,
            [n.x, n.y],
            theme.mode(s.mode),
            6.5,
        );
        self.marker(
            view,
            rect,
            clip_from_world,
            [p.x, p.y],
            theme.p_marker,
            10.0,
        );
        self.marker(
            view,
            rect,
            clip_from_world,
            [p.x, p.y],
            theme.background,
            6.0,
        );
        self.marker(view, rect, clip_from_world, [p.x, p.y], theme.p_marker, 2.5);
    }

    fn phase_view(&mut self, view: usize, rect: &ViewRect, scene: &GpuScene, frame: &FrameState) {
        let theme = self.theme;
        let cam = &frame.phase_camera;
        let clip_from_error = cam.clip_from_world_relative(DVec2::ZERO, rect.size());
        if frame.show_grid {
            self.grid(view, rect, cam, DVec2::ZERO, clip_from_error);
        }
        let samples = &scene.input.samples;
        let upto = samples
            .len()
            .checked_sub(1)
            .map(|last| frame.sample.min(last));
        let inside = upto.is_some_and(|j| scene.input.in_set(&samples[j]));
        let set_color = if inside {
            theme.set_inside
        } else {
            theme.set_outside
        };
        let r = (1.0 / scene.input.rho.max(1e-12)) as f32;
        let error_from_set = Mat4::from_scale(Vec3::new(r, r, 1.0));
        let clip_from_set = clip_from_error * error_from_set;
        let (filled, other) = match scene.input.set {
            SwitchSet::Box => (StaticMesh::Square, StaticMesh::Circle),
            SwitchSet::Disc => (StaticMesh::Circle, StaticMesh::Square),
        };
        self.fill_mesh(
            view,
            rect,
            clip_from_set,
            filled,
            set_color.with_alpha(theme.set_fill_alpha),
        );
        self.line_mesh(view, rect, clip_from_set, other, theme.axis, 1.0);
        self.line_mesh(view, rect, clip_from_set, filled, set_color, width::SET);
        let Some(upto) = upto else {
            return;
        };
        let u = self.uniform(clip_from_error, theme.text, 2.0, rect);
        self.trail(view, scene, Trail::Error, upto, cam.metres_per_px, u);
        let e = samples[upto].e;
        let at = [e[0] as f32, e[1] as f32];
        self.marker(view, rect, clip_from_error, at, theme.chassis_line, 10.0);
        self.marker(
            view,
            rect,
            clip_from_error,
            at,
            theme.mode(samples[upto].mode),
            6.5,
        );
    }

    fn fill_mesh(
        &mut self,
        view: usize,
        rect: &ViewRect,
        clip: Mat4,
        mesh: StaticMesh,
        color: Rgba,
    ) {
        // Vertex counts of the meshes built in `StaticBuffers::new`.
        let count = match mesh {
            StaticMesh::Square | StaticMesh::Chassis => 6,
            StaticMesh::Arrow => 3,
            StaticMesh::Wheels => 12,
            StaticMesh::Circle => (CIRCLE_SEGMENTS * 3) as u32,
        };
        let u = self.uniform(clip, color, 0.0, rect);
        self.push(view, Source::StaticFill(mesh), true, 0, count, u);
    }

    fn line_mesh(
        &mut self,
        view: usize,
        rect: &ViewRect,
        clip: Mat4,
        mesh: StaticMesh,
        color: Rgba,
        width_pt: f32,
    ) {
        let count = match mesh {
            StaticMesh::Square | StaticMesh::Chassis => 4,
            StaticMesh::Circle => CIRCLE_SEGMENTS as u32,
            StaticMesh::Wheels => 9,
            StaticMesh::Arrow => 3,
        };
        let u = self.uniform(clip, color, width_pt, rect);
        self.push(view, Source::StaticLines(mesh), false, 0, count, u);
    }
}

fn is_multiple(x: f64, step: f64) -> bool {
    let k = x / step;
    (k - k.round()).abs() < 1e-6
}

#[cfg(test)]
mod tests {
    use super::{
        COMPOSITE_WGSL, DRAW_WGSL, FILL_WGSL, LINE_INSTANCED_WGSL, LINE_PULLED_WGSL, LINE_WGSL,
    };

    /// lavapipe recompiles a shader whenever the value of a uniform that alone
    /// decides a branch changes (it inlines such uniforms), which made every
    /// frame cost a compilation (~18 ms with Mesa's disk cache, ~600 ms
    /// without). Branches on the per-draw uniform `draw` are therefore
    /// written with `select`; this keeps them out.
    #[test]
    fn no_branch_reads_the_draw_uniform() {
        for (name, source) in [
            ("draw.wgsl", DRAW_WGSL),
            ("line.wgsl", LINE_WGSL),
            ("line_pulled.wgsl", LINE_PULLED_WGSL),
            ("line_instanced.wgsl", LINE_INSTANCED_WGSL),
            ("fill.wgsl", FILL_WGSL),
            ("composite.wgsl", COMPOSITE_WGSL),
        ] {
            for (n, line) in source.lines().enumerate() {
                let code = line.split("//").next().unwrap_or("");
                let branches = ["if ", "if(", "while ", "for ", "for(", "switch "]
                    .iter()
                    .any(|k| {
                        code.trim_start().starts_with(k) || code.contains(&format!("else {k}"))
                    });
                assert!(
                    !(branches && code.contains("draw.")),
                    "{name}:{}: a branch reads the `draw` uniform; use select(): {line}",
                    n + 1
                );
            }
        }
    }

    /// The same for egui's shader, which the app and the overlay run
    /// through the patched egui-wgpu in `vendor/egui-wgpu` (see its
    /// PATCH.md): with stock egui-wgpu the app ran 3x slower on lavapipe.
    #[test]
    fn the_patched_egui_shader_branches_on_constants_only() {
        let egui = include_str!("../../vendor/egui-wgpu/src/egui.wgsl");
        for (n, line) in egui.lines().enumerate() {
            let code = line.split("//").next().unwrap_or("");
            assert!(
                !(code.contains("if ") && code.contains("r_locals.")),
                "vendor/egui-wgpu/src/egui.wgsl:{}: a branch on the uniform: {line}",
                n + 1
            );
        }
        assert!(egui.contains("override DITHERING: bool"));
    }
}
