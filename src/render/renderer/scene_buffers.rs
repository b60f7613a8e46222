//! Scene upload: trails as LOD levels, whole paths with arc length, rest markers.

use super::*;

pub(super) struct GpuScene {
    pub(super) input: SceneInput,
    /// World positions are uploaded relative to this point (f32 precision).
    pub(super) origin: DVec2,
    /// Indexed by [`Trail`]; the predicted path may be absent.
    pub(super) trails: Vec<Option<GpuTrail>>,
    /// Where N comes to rest (control switched off): two points per event.
    pub(super) rests: RestMarkers,
}

/// Positions of N where a control-off interval starts, as zero-length segments
/// (`p`, `p` pen-up) so that one instance per event draws a dot.
pub(super) struct RestMarkers {
    pub(super) points: Vec<LinePoint>,
    /// Sample index of each event (increasing).
    pub(super) samples: Vec<usize>,
    pub(super) buffer: GrowBuffer,
}

impl RestMarkers {
    pub(super) fn extend(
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
    pub(super) fn instances(&self, upto: usize) -> u32 {
        let events = self.samples.partition_point(|&j| j <= upto) as u32;
        (2 * events).saturating_sub(1)
    }
}

impl Renderer {
    /// Replaces the scene: uploads trails, reference and predicted paths once.
    pub fn set_scene(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, scene: &SceneInput) {
        self.set_scene_owned(device, queue, scene.clone());
    }

    /// Like [`Renderer::set_scene`], taking the scene over instead of copying it.
    pub fn set_scene_owned(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        owned: SceneInput,
    ) {
        let scene = &owned;
        let (min, max) = scene.world_bounds();
        let origin = DVec2::new(0.5 * (min[0] + max[0]), 0.5 * (min[1] + max[1]));
        let world_extent = (max[0] - min[0]).max(max[1] - min[1]).max(1e-6);
        let (pmin, pmax) = scene.phase_bounds();
        let phase_extent = (pmax[0] - pmin[0]).max(pmax[1] - pmin[1]).max(1e-9);
        let rel = |q: [f64; 2]| [(q[0] - origin.x) as f32, (q[1] - origin.y) as f32];
        let finest = self.finest_scale;
        // `view`: 0 world, 1 phase (which finest scale applies).
        let lod = |extent: f64, view: usize| {
            let lod = LodTrail::new(
                (extent * 2f64.powi(-16)) as f32,
                LOD_LEVELS,
                LOD_CHUNK,
                LOD_RETRACE_FROM,
            );
            // The level a frame at the finest scale picks, and all coarser.
            let first = finest
                .and_then(|f| lod.level_for((LOD_TOLERANCE_PX * f[view]) as f32))
                .unwrap_or(0);
            lod.storing_from(first)
        };
        let mut trails = Vec::with_capacity(6);
        for trail in [Trail::M, Trail::N, Trail::P, Trail::Error] {
            let extent = if trail == Trail::Error {
                phase_extent
            } else {
                world_extent
            };
            let points = scene.samples.iter().map(|s| trail_point(trail, s, &rel));
            let view = usize::from(trail == Trail::Error);
            let gpu = GpuTrail::new(
                device,
                queue,
                lod(extent, view),
                scene.samples.len(),
                points,
            );
            trails.push(Some(gpu));
            release_staging(device, queue, scene.samples.len());
        }
        // Whole paths, with their arc length per point (dashes).
        let path = |pts: &mut dyn ExactSizeIterator<Item = [f64; 2]>| {
            let len = pts.len();
            let mut arc = 0.0f64;
            let mut previous: Option<[f64; 2]> = None;
            let points = pts.map(|q| {
                if let Some(p) = previous {
                    arc += (q[0] - p[0]).hypot(q[1] - p[1]);
                }
                previous = Some(q);
                LinePoint {
                    arc_bits: (arc as f32).to_bits(),
                    ..LinePoint::new(rel(q), 0)
                }
            });
            GpuTrail::new(device, queue, lod(world_extent, 0), len, points)
        };
        trails.push(Some(path(&mut scene.reference_path.iter().copied())));
        trails.push(scene.predicted_points().map(|mut p| path(&mut p)));
        if finest.is_some() {
            // A fixed camera's scene is complete: retrace lookups are done.
            for gpu in trails.iter_mut().flatten() {
                gpu.lod.forget_retrace_cells();
            }
        }
        release_staging(device, queue, scene.samples.len());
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
            input: owned,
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
}

/// Samples above which an upload waits for its staging memory to be freed.
const STAGING_RELEASE_SAMPLES: usize = 1 << 18;

/// After uploading a long trail, submits and waits so that wgpu frees the
/// staging copy of it (on a CPU adapter that is host memory: without this
/// every trail's staging copy was alive at once, ~80 B a sample). Short
/// scenes (the app while dragging) skip the wait.
fn release_staging(device: &wgpu::Device, queue: &wgpu::Queue, samples: usize) {
    if samples >= STAGING_RELEASE_SAMPLES {
        queue.submit(std::iter::empty());
        // A failed wait only means the memory is freed later.
        let _ = device.poll(wgpu::PollType::wait_indefinitely());
    }
}

pub(super) fn trail_point(
    trail: Trail,
    s: &TrailSample,
    rel: &impl Fn([f64; 2]) -> [f32; 2],
) -> LinePoint {
    match trail {
        Trail::M => LinePoint::new(rel(s.m), 0),
        Trail::N => LinePoint::new(rel(s.n), s.mode.index()),
        // Whole paths are not built from samples; P is a harmless stand-in.
        Trail::P | Trail::Reference | Trail::Predicted => LinePoint::new(rel(s.p), 0),
        Trail::Error => LinePoint::new([s.e[0] as f32, s.e[1] as f32], s.mode.index()),
    }
}

pub(super) fn source_buffer<'a>(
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
