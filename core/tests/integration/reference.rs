//! Independent reference integrator for wheeled-robot tracking by intermittent
//! control (He, Han, Wei & Li 2024, sections 2–3). Used only by tests, to check
//! the production simulator; it deliberately shares no code with `src/`.
//!
//! Formulation: the state is the *error* `(e_x, e_y, θ)` of (2.4) (production
//! integrates the pose). The pose is reconstructed at the samples:
//! `N = P − R(θ)(e_x, e_y)`, `M = N − d(cos θ, sin θ)`.
//!
//! Numerics: classical fixed-step RK4. Every piece between breakpoints (switching
//! instants `kT`, `kT + Δ_k`, sample times `i·dt`, located crossings of the
//! switching set S) is split into equal steps of length ≤ `h`, so steps land
//! exactly on all of them. A crossing of ∂S (or the end of a sliding motion) is
//! detected at the end of a step and located by bisection on the RK4 step length
//! to a bracket below 1e-14 s; the state lands on the crossing and the new mode
//! is decided there. Sliding on a face of the box is Filippov's convex
//! combination of the inside law and the current outside law.

/// Reference point trajectory `P(t)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RefTrajectory {
    /// The paper's example: `P = (0.1 − 0.1 cos t, 0.1 sin t)`.
    Paper,
    /// `P = c + r(cos(wt + phase), sin(wt + phase))`.
    Circle {
        cx: f64,
        cy: f64,
        r: f64,
        w: f64,
        phase: f64,
    },
    /// `P = (x0 + vx t, y0 + vy t)`.
    Line { x0: f64, y0: f64, vx: f64, vy: f64 },
    /// With `s = wt + phase`: `P = (cx + a sin s, cy + (b/2) sin 2s)`.
    Eight {
        cx: f64,
        cy: f64,
        a: f64,
        b: f64,
        w: f64,
        phase: f64,
    },
}

impl RefTrajectory {
    /// Angle `s = wt + phase` of `Circle`/`Eight` (`t` otherwise).
    fn angle(&self, t: f64) -> f64 {
        match *self {
            Self::Circle { w, phase, .. } | Self::Eight { w, phase, .. } => w * t + phase,
            _ => t,
        }
    }

    /// Position `P(t)`.
    pub fn pos(&self, t: f64) -> (f64, f64) {
        let s = self.angle(t);
        match *self {
            Self::Paper => (0.1 - 0.1 * t.cos(), 0.1 * t.sin()),
            Self::Circle { cx, cy, r, .. } => (cx + r * s.cos(), cy + r * s.sin()),
            Self::Line { x0, y0, vx, vy } => (x0 + vx * t, y0 + vy * t),
            Self::Eight { cx, cy, a, b, .. } => (cx + a * s.sin(), cy + 0.5 * b * (2.0 * s).sin()),
        }
    }

    /// Velocity `Ṗ(t)` (analytic derivative of [`RefTrajectory::pos`]).
    pub fn vel(&self, t: f64) -> (f64, f64) {
        let s = self.angle(t);
        match *self {
            Self::Paper => (0.1 * t.sin(), 0.1 * t.cos()),
            Self::Circle { r, w, .. } => (-r * w * s.sin(), r * w * s.cos()),
            Self::Line { vx, vy, .. } => (vx, vy),
            Self::Eight { a, b, w, .. } => (a * w * s.cos(), b * w * (2.0 * s).cos()),
        }
    }
}

/// Switching set S: `Box` = {ρ|e_x| ≤ 1 and ρ|e_y| ≤ 1}, `Disc` = {ρ|e| ≤ 1}.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RefSet {
    Box,
    Disc,
}

/// `Intermittent`: inside law in S, on/off laws by the schedule outside S.
/// `Continuous`: inside law everywhere (mode "inside" in S, "on" outside).
/// `IntermittentEverywhere`: the on/off laws by the schedule in S too
/// (`controller.inside = "intermittent"`; mode "inside" in S while on,
/// "off" in every rest, "on" outside while on).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RefController {
    Intermittent,
    Continuous,
    IntermittentEverywhere,
}

/// Everything that defines one closed-loop run.
#[derive(Clone, Debug, PartialEq)]
pub struct RefParams {
    /// Offset of the tracked point N along the body axis (nonzero).
    pub d: f64,
    /// Initial position of M.
    pub x0: f64,
    pub y0: f64,
    /// Initial heading (rad).
    pub theta0: f64,
    /// Inside-law gains; the on-law uses `k1/Δ_k`, `k2/Δ_k`.
    pub k1: f64,
    pub k2: f64,
    /// Size parameter of the switching set.
    pub rho: f64,
    /// Intermittent period T.
    pub period: f64,
    /// On-widths, `Δ_k = widths[k % widths.len()]`, each in (0, T).
    pub widths: Vec<f64>,
    pub set: RefSet,
    pub controller: RefController,
    pub traj: RefTrajectory,
}

impl RefParams {
    /// The paper's example (section 4) with initial heading `theta0`.
    pub fn paper(theta0: f64) -> Self {
        Self {
            d: 0.2,
            x0: -0.1,
            y0: 0.0,
            theta0,
            k1: 0.2,
            k2: 1.0,
            rho: 9.8,
            period: 0.1,
            widths: vec![0.07],
            set: RefSet::Box,
            controller: RefController::Intermittent,
            traj: RefTrajectory::Paper,
        }
    }
}

/// State at one sample time. `mode` is one of "inside", "on", "off", "sliding".
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RefSample {
    pub t: f64,
    pub x_m: f64,
    pub y_m: f64,
    pub theta: f64,
    pub x_n: f64,
    pub y_n: f64,
    pub e_x: f64,
    pub e_y: f64,
    pub mode: &'static str,
}

/// A change of the set-related mode (inside / outside / sliding) at time `t`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RefEvent {
    pub t: f64,
    pub from: &'static str,
    pub to: &'static str,
}

/// Mode labels, in the order used by [`RefRun::mode_time`].
pub const MODES: [&str; 4] = ["inside", "on", "off", "sliding"];

/// Full output of a run.
#[derive(Clone, Debug, PartialEq)]
pub struct RefRun {
    pub samples: Vec<RefSample>,
    /// Set-related mode changes (schedule-only on↔off changes are not listed).
    pub events: Vec<RefEvent>,
    /// Exact time spent in each mode of [`MODES`], summed over the steps.
    pub mode_time: [f64; 4],
}

impl RefRun {
    /// Time spent in mode `label` (one of [`MODES`]).
    pub fn time_in(&self, label: &str) -> f64 {
        MODES
            .iter()
            .position(|m| *m == label)
            .map_or(0.0, |i| self.mode_time[i])
    }
}

/// Errors `(e_x, e_y) = R(θ)ᵀ(P(t) − N)` of the pose `(x_m, y_m, θ)`.
pub fn errors_from_pose(p: &RefParams, t: f64, x_m: f64, y_m: f64, theta: f64) -> (f64, f64) {
    let (sn, cs) = theta.sin_cos();
    let (xp, yp) = p.traj.pos(t);
    let (dx, dy) = (xp - (x_m + p.d * cs), yp - (y_m + p.d * sn));
    (cs * dx + sn * dy, -sn * dx + cs * dy)
}

/// Samples at `t = i·sample_dt`, `i = 0..=floor(t_end/sample_dt + 1e-9)`, RK4 step ≤ `h`.
pub fn reference_run(p: &RefParams, t_end: f64, sample_dt: f64, h: f64) -> Vec<RefSample> {
    reference_run_full(p, t_end, sample_dt, h).samples
}

/// Time of the first entry into S (0 if the run starts in S), or `None` if S is
/// not reached by `t_max`. Located by bisection to below 1e-14 s.
pub fn first_entry_time(p: &RefParams, t_max: f64, h: f64) -> Option<f64> {
    let run = reference_run_full(p, t_max, t_max, h);
    if run.samples[0].mode == "inside" {
        return Some(0.0);
    }
    run.events
        .iter()
        .find(|e| e.from == "on" || e.from == "off")
        .map(|e| e.t)
}

/// As [`reference_run`], also returning the mode events and time per mode.
pub fn reference_run_full(p: &RefParams, t_end: f64, sample_dt: f64, h: f64) -> RefRun {
    assert!(p.d != 0.0 && p.rho > 0.0 && p.period > 0.0 && h > 0.0 && sample_dt > 0.0);
    assert!(!p.widths.is_empty() && p.widths.iter().all(|&w| w > 0.0 && w < p.period));
    let sys = Sys::new(p);
    let (ex, ey) = errors_from_pose(p, 0.0, p.x0, p.y0, p.theta0);
    let mut st = Integrator {
        sys,
        t: 0.0,
        s: [ex, ey, p.theta0],
        mode: if sys.in_set(&[ex, ey, 0.0]) {
            Mode::Inside
        } else {
            Mode::Outside
        },
        h,
        run: RefRun {
            samples: Vec::new(),
            events: Vec::new(),
            mode_time: [0.0; 4],
        },
        zeno_t: f64::NEG_INFINITY,
        zeno_count: 0,
        suppress: false,
    };
    let mut sched = Schedule {
        k: 0,
        on: true,
        next: p.widths[0],
        p,
    };
    st.push_sample(sched.phase());
    let n = (t_end / sample_dt + 1e-9).floor() as usize;
    for i in 1..=n {
        let target = i as f64 * sample_dt;
        while st.t < target {
            let b = target.min(sched.next);
            st.integrate(b, sched.phase());
            while sched.next <= st.t {
                sched.advance();
                // Right-continuity: the new phase applies at the instant; a_out jumps.
                let ph = sched.phase();
                if matches!(st.mode, Mode::Sliding { .. }) && sys.left(st.t, &st.s, st.mode, ph) {
                    let (m, q) = sys.decide(st.t, st.s, st.mode, ph);
                    st.s = q;
                    st.change_mode(m, ph);
                }
            }
        }
        st.push_sample(sched.phase());
    }
    st.run
}

type State = [f64; 3];

/// Set-related mode; "outside" is labelled "on"/"off" by the schedule.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Mode {
    Inside,
    Outside,
    /// On the box face `e[c] = sg/ρ`.
    Sliding {
        c: usize,
        sg: f64,
    },
}

/// Schedule data, constant between consecutive switching instants.
#[derive(Clone, Copy, Debug)]
struct Phase {
    on: bool,
    width: f64,
}

/// Cursor over the switching instants `kT` and `kT + Δ_k`.
struct Schedule<'a> {
    k: usize,
    on: bool,
    next: f64,
    p: &'a RefParams,
}

impl Schedule<'_> {
    fn width(&self) -> f64 {
        self.p.widths[self.k % self.p.widths.len()]
    }
    fn phase(&self) -> Phase {
        Phase {
            on: self.on,
            width: self.width(),
        }
    }
    fn advance(&mut self) {
        if self.on {
            self.on = false;
            self.next = (self.k + 1) as f64 * self.p.period;
        } else {
            self.k += 1;
            self.on = true;
            self.next = self.k as f64 * self.p.period + self.width();
        }
    }
}

/// The closed-loop vector field and the mode logic.
#[derive(Clone, Copy)]
struct Sys<'a> {
    p: &'a RefParams,
    sgn_d: f64,
    /// Largest float `f` with `ρ·f ≤ 1`: sliding states are held at `±f`, inside S.
    face: f64,
}

impl<'a> Sys<'a> {
    fn new(p: &'a RefParams) -> Self {
        let mut face = 1.0 / p.rho;
        while p.rho * face > 1.0 {
            face = f64::from_bits(face.to_bits() - 1);
        }
        Self {
            p,
            sgn_d: p.d.signum(),
            face,
        }
    }

    fn in_set(&self, s: &State) -> bool {
        let r = match self.p.set {
            RefSet::Box => s[0].abs().max(s[1].abs()),
            RefSet::Disc => s[0].hypot(s[1]),
        };
        self.p.rho * r <= 1.0
    }

    /// Error dynamics (2.4) under the gain law with gains `g` (`None`: v = ω = 0).
    fn field(&self, t: f64, s: &State, g: Option<(f64, f64)>) -> State {
        let (vx, vy) = self.p.traj.vel(t);
        let (sn, cs) = s[2].sin_cos();
        let (h1, h2) = (vx * cs + vy * sn, -vx * sn + vy * cs);
        let (v, w) = match g {
            Some((a, b)) => (a * s[0] + h1, b * s[1] * self.sgn_d + h2 / self.p.d),
            None => (0.0, 0.0),
        };
        [-v + w * s[1] + h1, -(self.p.d + s[0]) * w + h2, w]
    }

    fn gains_in(&self) -> Option<(f64, f64)> {
        Some((self.p.k1, self.p.k2))
    }

    /// The gains of the law used in S: (3.1)'s, or the schedule's.
    fn gains_inside(&self, ph: Phase) -> Option<(f64, f64)> {
        match self.p.controller {
            RefController::IntermittentEverywhere => self.gains_out(ph),
            _ => self.gains_in(),
        }
    }

    fn gains_out(&self, ph: Phase) -> Option<(f64, f64)> {
        match (self.p.controller, ph.on) {
            (RefController::Continuous, _) => self.gains_in(),
            (RefController::Intermittent | RefController::IntermittentEverywhere, true) => {
                Some((self.p.k1 / ph.width, self.p.k2 / ph.width))
            }
            (RefController::Intermittent | RefController::IntermittentEverywhere, false) => None,
        }
    }

    /// Outward normal components `(a_in, a_out) = (n·ė_in, n·ė_out)`.
    fn rates(&self, t: f64, s: &State, n: [f64; 2], ph: Phase) -> (f64, f64) {
        let fi = self.field(t, s, self.gains_inside(ph));
        let fo = self.field(t, s, self.gains_out(ph));
        (n[0] * fi[0] + n[1] * fi[1], n[0] * fo[0] + n[1] * fo[1])
    }

    fn rhs(&self, t: f64, s: &State, mode: Mode, ph: Phase) -> State {
        match mode {
            Mode::Inside => self.field(t, s, self.gains_inside(ph)),
            Mode::Outside => self.field(t, s, self.gains_out(ph)),
            Mode::Sliding { c, sg } => {
                // ė is affine in (v, ω): blending the controls = blending the fields.
                let fi = self.field(t, s, self.gains_inside(ph));
                let fo = self.field(t, s, self.gains_out(ph));
                let (ai, ao) = (sg * fi[c], sg * fo[c]);
                let al = if ao != ai { ao / (ao - ai) } else { 0.5 };
                let mut f = [0.0; 3];
                for i in 0..3 {
                    f[i] = al * fi[i] + (1.0 - al) * fo[i];
                }
                f[c] = 0.0; // held exactly on the face
                f
            }
        }
    }

    fn rk4(&self, t: f64, s: &State, h: f64, mode: Mode, ph: Phase) -> State {
        let add =
            |a: &State, k: &State, f: f64| [a[0] + f * k[0], a[1] + f * k[1], a[2] + f * k[2]];
        let k1 = self.rhs(t, s, mode, ph);
        let k2 = self.rhs(t + 0.5 * h, &add(s, &k1, 0.5 * h), mode, ph);
        let k3 = self.rhs(t + 0.5 * h, &add(s, &k2, 0.5 * h), mode, ph);
        let k4 = self.rhs(t + h, &add(s, &k3, h), mode, ph);
        let mut out = *s;
        for i in 0..3 {
            out[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        out
    }

    /// True once the state `s` at `t` is no longer consistent with `mode`.
    fn left(&self, t: f64, s: &State, mode: Mode, ph: Phase) -> bool {
        match mode {
            Mode::Inside => !self.in_set(s),
            Mode::Outside => self.in_set(s),
            Mode::Sliding { c, sg } => {
                if self.p.rho * s[1 - c].abs() > 1.0 {
                    return true; // passed a corner
                }
                let mut n = [0.0; 2];
                n[c] = sg;
                let (ai, ao) = self.rates(t, s, n, ph);
                !(ai > 0.0 && ao < 0.0)
            }
        }
    }

    /// New mode (and possibly snapped state) at a located event leaving `from`.
    fn decide(&self, t: f64, s: State, from: Mode, ph: Phase) -> (Mode, State) {
        if let Mode::Sliding { c, sg } = from {
            let mut n = [0.0; 2];
            n[c] = sg;
            let (ai, ao) = self.rates(t, &s, n, ph);
            let mode = if self.p.rho * s[1 - c].abs() > 1.0 || (ai > 0.0 && ao >= 0.0) {
                Mode::Outside
            } else if ai <= 0.0 {
                Mode::Inside
            } else {
                from // not reached after a located event
            };
            return (mode, s);
        }
        // Crossing of ∂S: slide iff the inside law points out and the outside law in.
        if self.p.set == RefSet::Box {
            let c = usize::from(s[1].abs() > s[0].abs());
            let sg = s[c].signum();
            let mut q = s;
            q[c] = sg * self.face;
            let mut n = [0.0; 2];
            n[c] = sg;
            let (ai, ao) = self.rates(t, &q, n, ph);
            if ai > 0.0 && ao < 0.0 && self.p.rho * q[1 - c].abs() <= 1.0 {
                return (Mode::Sliding { c, sg }, q);
            }
        }
        // Disc: the inside law always points inward (V̇ < 0), so it never slides.
        match from {
            Mode::Inside => (Mode::Outside, s),
            _ => (Mode::Inside, s),
        }
    }

    fn label(&self, mode: Mode, ph: Phase) -> &'static str {
        match mode {
            Mode::Inside
                if self.p.controller == RefController::IntermittentEverywhere && !ph.on =>
            {
                "off"
            }
            Mode::Inside => "inside",
            Mode::Sliding { .. } => "sliding",
            Mode::Outside if ph.on || self.p.controller == RefController::Continuous => "on",
            Mode::Outside => "off",
        }
    }
}

/// Mutable integration state of one run.
struct Integrator<'a> {
    sys: Sys<'a>,
    t: f64,
    s: State,
    mode: Mode,
    h: f64,
    run: RefRun,
    zeno_t: f64,
    zeno_count: u32,
    /// Skip event detection for one step (Zeno tie-break).
    suppress: bool,
}

impl Integrator<'_> {
    fn push_sample(&mut self, ph: Phase) {
        let (p, s) = (self.sys.p, self.s);
        let (xp, yp) = p.traj.pos(self.t);
        let (sn, cs) = s[2].sin_cos();
        let x_n = xp - (cs * s[0] - sn * s[1]);
        let y_n = yp - (sn * s[0] + cs * s[1]);
        self.run.samples.push(RefSample {
            t: self.t,
            x_m: x_n - p.d * cs,
            y_m: y_n - p.d * sn,
            theta: s[2],
            x_n,
            y_n,
            e_x: s[0],
            e_y: s[1],
            mode: self.sys.label(self.mode, ph),
        });
    }

    fn add_time(&mut self, ph: Phase, dt: f64) {
        let label = self.sys.label(self.mode, ph);
        let i = MODES.iter().position(|m| *m == label).unwrap_or(0);
        self.run.mode_time[i] += dt;
    }

    /// Switches to `to` at the current time, with the Zeno guard: more than 8
    /// changes within 1e-12 s disable event detection for the next step.
    fn change_mode(&mut self, to: Mode, ph: Phase) {
        if to != self.mode {
            let from = self.sys.label(self.mode, ph);
            let to_label = self.sys.label(to, ph);
            self.run.events.push(RefEvent {
                t: self.t,
                from,
                to: to_label,
            });
        }
        self.mode = to;
        if self.t - self.zeno_t < 1e-12 {
            self.zeno_count += 1;
        } else {
            self.zeno_count = 1;
        }
        self.zeno_t = self.t;
        if self.zeno_count > 8 {
            self.zeno_count = 0;
            self.suppress = true;
        }
    }

    /// Integrates from `self.t` to `t1` (no switching instant inside).
    fn integrate(&mut self, t1: f64, ph: Phase) {
        let sys = self.sys;
        'piece: while self.t < t1 {
            let t_start = self.t;
            let n = ((t1 - t_start) / self.h).ceil().max(1.0) as usize;
            let step = (t1 - t_start) / n as f64;
            for j in 1..=n {
                let ta = self.t;
                let tb = if j == n {
                    t1
                } else {
                    t_start + j as f64 * step
                };
                let dtau = tb - ta;
                let next = sys.rk4(ta, &self.s, dtau, self.mode, ph);
                if !self.suppress && sys.left(tb, &next, self.mode, ph) {
                    let (te, se) = self.locate(ta, dtau, tb, next, ph);
                    self.add_time(ph, te - ta);
                    let (m, q) = sys.decide(te, se, self.mode, ph);
                    self.t = te;
                    self.s = q;
                    self.change_mode(m, ph);
                    continue 'piece; // re-split the rest of the piece
                }
                self.suppress = false;
                self.add_time(ph, dtau);
                self.s = next;
                self.t = tb;
            }
        }
    }

    /// Bisection on the RK4 step length from `ta` for the first `left` point.
    fn locate(&self, ta: f64, dtau: f64, tb: f64, s_end: State, ph: Phase) -> (f64, State) {
        let (sys, mode) = (self.sys, self.mode);
        let (mut lo, mut hi) = (0.0, dtau);
        while hi - lo > 1e-14 {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            if sys.left(ta + mid, &sys.rk4(ta, &self.s, mid, mode, ph), mode, ph) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        if hi == dtau {
            (tb, s_end)
        } else {
            ((ta + hi).min(tb), sys.rk4(ta, &self.s, hi, mode, ph))
        }
    }
}
