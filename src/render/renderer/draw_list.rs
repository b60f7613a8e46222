//! The per-frame draw list (CPU only): what each view draws, in order.

use super::background::BackgroundKey;
use super::*;

impl Renderer {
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
                background: false,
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
        self.background.prepare(BackgroundKey::new(
            &self.draws,
            &self.uniforms,
            &scratch,
            &self.rects,
            self.clear,
            self.size_px,
            self.generation,
        ));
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
}

/// Collects draws and their uniforms for one frame.
pub(super) struct DrawBuilder<'a> {
    pub(super) draws: &'a mut Vec<DrawCmd>,
    pub(super) uniforms: &'a mut Vec<DrawUniform>,
    pub(super) scratch: &'a mut Vec<LinePoint>,
    /// Trail caches by slot (empty: caching off).
    pub(super) caches: &'a mut [TrailCache],
    pub(super) generation: u64,
    pub(super) srgb: bool,
    pub(super) scale: f32,
    pub(super) theme: &'a Theme,
    pub(super) palette: [[f32; 4]; 4],
    /// Draws pushed now belong to their view's background.
    pub(super) background: bool,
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
    /// Diameter of an update instant's dot on N's trail.
    pub const UPDATE: f32 = 4.0;
    /// Edge of a fill with no outline of its own.
    pub const FILL_EDGE: f32 = 0.75;
}

impl DrawBuilder<'_> {
    pub(super) fn push(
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
    pub(super) fn push_to(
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
            background: self.background,
        });
        true
    }

    pub(super) fn uniform(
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
    pub(super) fn scratch_lines(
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
    pub(super) fn marker(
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

    pub(super) fn grid(
        &mut self,
        view: usize,
        rect: &ViewRect,
        cam: &super::super::Camera2d,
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
    pub(super) fn trail(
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

    pub(super) fn world_view(
        &mut self,
        view: usize,
        rect: &ViewRect,
        scene: &GpuScene,
        frame: &FrameState,
    ) {
        let theme = self.theme;
        let cam = &frame.world_camera;
        let clip_from_world = cam.clip_from_world_relative(scene.origin, rect.size());
        // Background: nothing up to the predicted path depends on the sample.
        self.background = true;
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
        self.background = false;
        let samples = &scene.input.samples;
        let Some(upto) = samples
            .len()
            .checked_sub(1)
            .map(|last| frame.sample.min(last))
        else {
            return;
        };
        // Faint extra runs of N (Monte Carlo), up to the current sample.
        let faint = theme.predicted.with_alpha(0.55);
        let origin = scene.origin;
        for path in &scene.input.extra_paths {
            let points = path
                .iter()
                .take(upto + 1)
                .map(|q| LinePoint::new([(q[0] - origin.x) as f32, (q[1] - origin.y) as f32], 0));
            self.scratch_lines(view, rect, clip_from_world, faint, width::PREDICTED, points);
        }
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

        // Robot, to scale, in the body frame, below the trails and rest
        // markers so that they stay visible where they pass under the body.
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
        self.update_markers(view, rect, scene, s.t, clip_from_world);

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

    /// The update instants up to time `t_now` as dots on N's trail, in one
    /// draw: each dot a zero-length segment, the pen lifted between dots.
    /// No markers, no draw.
    fn update_markers(
        &mut self,
        view: usize,
        rect: &ViewRect,
        scene: &GpuScene,
        t_now: f64,
        clip_from_world: Mat4,
    ) {
        let markers = &scene.input.update_markers;
        let shown = markers.partition_point(|m| m.t <= t_now);
        let origin = scene.origin;
        let points = markers[..shown].iter().flat_map(|m| {
            let q = [(m.n[0] - origin.x) as f32, (m.n[1] - origin.y) as f32];
            [LinePoint::new(q, 0), LinePoint::pen_up(q)]
        });
        self.scratch_lines(
            view,
            rect,
            clip_from_world,
            self.theme.text,
            width::UPDATE,
            points,
        );
    }

    pub(super) fn phase_view(
        &mut self,
        view: usize,
        rect: &ViewRect,
        scene: &GpuScene,
        frame: &FrameState,
    ) {
        let theme = self.theme;
        let cam = &frame.phase_camera;
        let clip_from_error = cam.clip_from_world_relative(DVec2::ZERO, rect.size());
        // Background: the grid and Ωρ, which depends on the sample only
        // through its colour (inside or not), so the layer is kept between
        // crossings.
        self.background = true;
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
        self.background = false;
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

    pub(super) fn fill_mesh(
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

    pub(super) fn line_mesh(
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

pub(super) fn is_multiple(x: f64, step: f64) -> bool {
    let k = x / step;
    (k - k.round()).abs() < 1e-6
}
