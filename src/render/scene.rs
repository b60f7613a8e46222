//! Plain input types of the renderer.
//!
//! The renderer knows nothing of the simulation: whoever drives it converts
//! its own state into these types. All positions are in metres in the world
//! (inertial) frame `F`, y up; angles in radians, counter-clockwise from +x.

/// Control mode of the intermittent controller at one sample.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Mode {
    /// The error is inside the switching set Ωρ: continuous control (3.1).
    #[default]
    Inside,
    /// Outside Ωρ, in a control interval `[kT, kT + Δk)`: control on (3.2).
    On,
    /// Outside Ωρ, in a rest interval `[kT + Δk, (k+1)T)`: `v = ω = 0`.
    Off,
    /// Sliding along the boundary of Ωρ (chattering between inside and outside).
    Sliding,
}

impl Mode {
    /// All modes, in palette order.
    pub const ALL: [Mode; 4] = [Mode::Inside, Mode::On, Mode::Off, Mode::Sliding];

    /// Index into the mode palette (`0..4`).
    pub fn index(self) -> u32 {
        match self {
            Mode::Inside => 0,
            Mode::On => 1,
            Mode::Off => 2,
            Mode::Sliding => 3,
        }
    }

    /// Short human-readable name, as shown in the legend.
    pub fn label(self) -> &'static str {
        match self {
            Mode::Inside => "inside Ωρ",
            Mode::On => "outside, control on",
            Mode::Off => "outside, control off",
            Mode::Sliding => "sliding",
        }
    }
}

/// State of the robot and the reference at one instant.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct TrailSample {
    /// Time in seconds.
    pub t: f64,
    /// Midpoint M of the rear axle, world frame.
    pub m: [f64; 2],
    /// Heading θ of the body frame `F_M` w.r.t. the world frame.
    pub theta: f64,
    /// Tracked point N = M + d·i_M, world frame.
    pub n: [f64; 2],
    /// Reference point P, world frame.
    pub p: [f64; 2],
    /// Tracking error r_NP expressed in the body frame: (ẽx, ẽy).
    pub e: [f64; 2],
    /// Control mode at this sample.
    pub mode: Mode,
}

/// Shape of the switching set Ωρ.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum SwitchSet {
    /// The paper's box `ρ|ẽx| ≤ 1, ρ|ẽy| ≤ 1` (square of half-side 1/ρ).
    #[default]
    Box,
    /// The disc `ρ|ẽ| ≤ 1` (circle of radius 1/ρ).
    Disc,
}

impl SwitchSet {
    /// Whether the body-frame error `e` lies in the set of parameter `rho`.
    pub fn contains(self, e: [f64; 2], rho: f64) -> bool {
        let r = 1.0 / rho;
        match self {
            SwitchSet::Box => e[0].abs() <= r && e[1].abs() <= r,
            SwitchSet::Disc => e[0].hypot(e[1]) <= r,
        }
    }
}

/// The faint, dashed path of N drawn whole under the trails.
#[derive(Clone, Debug, PartialEq)]
pub enum PredictedPath {
    /// These points, world frame (the app: N of the continuous baseline).
    Points(Vec<[f64; 2]>),
    /// N of the scene's own samples, all of them (headless: the whole run,
    /// of which the trail shows the part up to now). No copy is kept.
    SamplesN,
}

/// The points of a [`PredictedPath`] ([`SceneInput::predicted_points`]).
#[derive(Clone, Debug)]
pub enum PredictedPoints<'a> {
    /// From [`PredictedPath::Points`].
    Points(std::slice::Iter<'a, [f64; 2]>),
    /// From [`PredictedPath::SamplesN`].
    SamplesN(std::slice::Iter<'a, TrailSample>),
}

impl Iterator for PredictedPoints<'_> {
    type Item = [f64; 2];

    fn next(&mut self) -> Option<[f64; 2]> {
        match self {
            PredictedPoints::Points(it) => it.next().copied(),
            PredictedPoints::SamplesN(it) => it.next().map(|s| s.n),
        }
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        match self {
            PredictedPoints::Points(it) => it.size_hint(),
            PredictedPoints::SamplesN(it) => it.size_hint(),
        }
    }
}

impl ExactSizeIterator for PredictedPoints<'_> {}

/// Everything the renderer needs to know about one run.
///
/// `samples` are expected uniform in time (the renderer indexes them, it never
/// interpolates). More samples can be appended later with
/// [`crate::render::Renderer::append_samples`].
#[derive(Clone, Debug, Default)]
pub struct SceneInput {
    /// Trajectory samples, increasing and uniform in `t`.
    pub samples: Vec<TrailSample>,
    /// The whole reference curve (drawn faint), world frame.
    pub reference_path: Vec<[f64; 2]>,
    /// Optional predicted path of N (drawn faint, dashed look), world frame.
    pub predicted: Option<PredictedPath>,
    /// What the legend calls that path (`None`: "predicted path"). The app
    /// draws the continuous baseline there and says so.
    pub predicted_label: Option<String>,
    /// Offset d of N along the body x axis (may be negative: N behind the axle).
    pub d: f64,
    /// Size parameter ρ of the switching set Ωρ (half-side 1/ρ).
    pub rho: f64,
    /// Shape of the switching set.
    pub set: SwitchSet,
    /// Distance between the wheels in metres; `None` draws the robot with width |d|.
    pub robot_width: Option<f64>,
    /// Faint extra paths of N on the same sample grid as `samples`, drawn up
    /// to the current sample below the main trails (the app: a few runs of
    /// the Monte Carlo study over the measurement noise), world frame.
    pub extra_paths: Vec<Vec<[f64; 2]>>,
    /// Optional title shown above the world view (e.g. the scenario name).
    pub title: Option<String>,
    /// Instants of discrete updates (event triggers, impulses) as dots on
    /// N's trail, in increasing time, drawn up to the current sample; empty:
    /// nothing is drawn.
    pub update_markers: Vec<UpdateMarker>,
}

/// A dot on N's trail where the controller made a discrete update.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct UpdateMarker {
    /// The update's instant (s).
    pub t: f64,
    /// Where N was then, world frame.
    pub n: [f64; 2],
}

impl UpdateMarker {
    /// Markers at `times` (increasing) on the N path of `samples` (increasing
    /// in `t`), N interpolated linearly between samples; instants outside
    /// the samples' span are left out.
    ///
    /// ```
    /// use intertrack::render::{TrailSample, UpdateMarker};
    /// let s = |t: f64, x: f64| TrailSample { t, n: [x, 0.0], ..Default::default() };
    /// let marks = UpdateMarker::on_trail(&[s(0.0, 0.0), s(1.0, 2.0)], &[0.25, 3.0]);
    /// assert_eq!(marks, [UpdateMarker { t: 0.25, n: [0.5, 0.0] }]);
    /// ```
    pub fn on_trail(samples: &[TrailSample], times: &[f64]) -> Vec<UpdateMarker> {
        let (Some(first), Some(last)) = (samples.first(), samples.last()) else {
            return Vec::new();
        };
        times
            .iter()
            .filter(|&&t| t >= first.t && t <= last.t)
            .map(|&t| {
                let i = samples
                    .partition_point(|s| s.t <= t)
                    .clamp(1, samples.len());
                let a = &samples[i - 1];
                let b = samples.get(i).unwrap_or(a);
                let span = b.t - a.t;
                let f = if span > 0.0 { (t - a.t) / span } else { 0.0 };
                let lerp = |k: usize| a.n[k] + f * (b.n[k] - a.n[k]);
                UpdateMarker {
                    t,
                    n: [lerp(0), lerp(1)],
                }
            })
            .collect()
    }
}

impl SceneInput {
    /// The predicted path's points, if there is one.
    ///
    /// ```
    /// use intertrack::render::{PredictedPath, SceneInput, TrailSample};
    /// let mut scene = SceneInput::default();
    /// scene.samples.push(TrailSample { n: [1.0, 2.0], ..Default::default() });
    /// scene.predicted = Some(PredictedPath::SamplesN);
    /// let points: Vec<[f64; 2]> = scene.predicted_points().unwrap().collect();
    /// assert_eq!(points, [[1.0, 2.0]]);
    /// ```
    pub fn predicted_points(&self) -> Option<PredictedPoints<'_>> {
        Some(match self.predicted.as_ref()? {
            PredictedPath::Points(p) => PredictedPoints::Points(p.iter()),
            PredictedPath::SamplesN => PredictedPoints::SamplesN(self.samples.iter()),
        })
    }

    /// Whether the error of `sample` is in the (closed) switching set. A
    /// sliding sample is on its boundary, hence in the set, even where
    /// rounding puts the sampled error a hair outside.
    pub fn in_set(&self, sample: &TrailSample) -> bool {
        sample.mode == Mode::Sliding || self.set.contains(sample.e, self.rho)
    }

    /// The width the robot is drawn with, in metres.
    pub fn drawn_robot_width(&self) -> f64 {
        match self.robot_width {
            Some(w) if w > 0.0 => w,
            _ if self.d != 0.0 => self.d.abs(),
            _ => 0.2,
        }
    }

    /// Axis-aligned bounds `(min, max)` of everything in the world view.
    pub fn world_bounds(&self) -> ([f64; 2], [f64; 2]) {
        let mut b = Bounds::default();
        for s in &self.samples {
            b.add(s.m);
            b.add(s.n);
            b.add(s.p);
        }
        self.reference_path.iter().for_each(|&q| b.add(q));
        if let Some(PredictedPath::Points(pred)) = &self.predicted {
            pred.iter().for_each(|&q| b.add(q));
        }
        b.finish(self.drawn_robot_width().max(1.0 / self.rho.max(1e-9)))
    }

    /// Bounds `(min, max)` of the error phase plane: the error trajectory and Ωρ.
    pub fn phase_bounds(&self) -> ([f64; 2], [f64; 2]) {
        let mut b = Bounds::default();
        let r = 1.0 / self.rho.max(1e-9);
        b.add([-r, -r]);
        b.add([r, r]);
        for s in &self.samples {
            b.add(s.e);
        }
        b.finish(0.1 * r)
    }
}

#[derive(Default)]
struct Bounds {
    min: Option<[f64; 2]>,
    max: [f64; 2],
}

impl Bounds {
    fn add(&mut self, q: [f64; 2]) {
        if !(q[0].is_finite() && q[1].is_finite()) {
            return;
        }
        match &mut self.min {
            None => {
                self.min = Some(q);
                self.max = q;
            }
            Some(min) => {
                min[0] = min[0].min(q[0]);
                min[1] = min[1].min(q[1]);
                self.max[0] = self.max[0].max(q[0]);
                self.max[1] = self.max[1].max(q[1]);
            }
        }
    }

    fn finish(self, margin: f64) -> ([f64; 2], [f64; 2]) {
        let min = self.min.unwrap_or([-1.0, -1.0]);
        let max = if self.min.is_some() {
            self.max
        } else {
            [1.0, 1.0]
        };
        (
            [min[0] - margin, min[1] - margin],
            [max[0] + margin, max[1] + margin],
        )
    }
}

/// Which views a frame shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ViewLayout {
    /// Only the world view.
    #[default]
    World,
    /// Only the error phase plane.
    Phase,
    /// World view on the left, phase plane on the right.
    Both,
}
