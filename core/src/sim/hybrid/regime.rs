//! Regimes (which smooth vector field is active), the faces of ∂Ωρ that the
//! error can slide on, and the [`Simulator`] that evaluates laws, fields and
//! event functions.

use glam::DVec2;

use crate::sim::model::{
    error_rate, ControllerKind, Input, InsideLaw, Kinematics, Mode, Problem, SwitchingSet,
};
use crate::sim::robot::{Actuators, Disturbance, SatPattern, SAT_EVENT_FNS};
use crate::sim::solver::{State, EFFORT_L1, EFFORT_L2, THETA, X_M, Y_M};

/// A smooth piece of ∂Ωρ that the error can slide on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Face {
    /// A face of the box: ẽy = sign/ρ (`y_axis`) or ẽx = sign/ρ; `sign` ±1.
    Side { y_axis: bool, sign: f64 },
    /// The disc's circle |ẽ| = 1/ρ. With the ideal robot (3.1) keeps the
    /// disc invariant, but a disturbance or a saturated input can push the
    /// error out while (3.2) pushes it back in.
    Circle,
}

impl Face {
    /// The rate of ẽ along the face's outward unit normal at ẽ = `e`.
    pub(super) fn normal_rate(self, e: DVec2, e_dot: DVec2) -> f64 {
        match self {
            Face::Side { y_axis, sign } => sign * if y_axis { e_dot.y } else { e_dot.x },
            Face::Circle => e.normalize_or_zero().dot(e_dot),
        }
    }

    /// The event function of leaving the face past a corner of the box,
    /// ρ|other coordinate| − 1 (the circle has no corners: always −1).
    pub(super) fn corner(self, rho: f64, e: DVec2) -> f64 {
        match self {
            Face::Side { y_axis: true, .. } => rho * e.x.abs() - 1.0,
            Face::Side { y_axis: false, .. } => rho * e.y.abs() - 1.0,
            Face::Circle => -1.0,
        }
    }
}

/// Which smooth vector field is active.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Regime {
    /// In the set: (3.1).
    Inside,
    /// Outside the set, period k, on or off; `inv_width` = 1/Δ_k.
    Outside { k: u64, on: bool, inv_width: f64 },
    /// Sliding on a face of the box or on the disc's circle, with the
    /// outside law of period k.
    Sliding {
        face: Face,
        k: u64,
        on: bool,
        inv_width: f64,
    },
    /// Continuous baseline; `inside` only labels the mode.
    Continuous { inside: bool },
    /// `controller.inside = "intermittent"`: (3.2) of period k, on or off,
    /// wherever the error is; `inside` (the error is in the set) only labels
    /// the mode and the set's events. Both sides use the same law, so the
    /// boundary has nothing to slide on.
    Windows {
        k: u64,
        on: bool,
        inv_width: f64,
        inside: bool,
    },
}

impl Regime {
    /// The error is in the (closed) switching set.
    pub(super) fn in_set(self) -> bool {
        matches!(
            self,
            Regime::Inside
                | Regime::Sliding { .. }
                | Regime::Continuous { inside: true }
                | Regime::Windows { inside: true, .. }
        )
    }

    /// (on, 1/Δ_k) of the outside law this regime uses ((false, 0) if none).
    pub(super) fn outside_law(self) -> (bool, f64) {
        match self {
            Regime::Outside { on, inv_width, .. }
            | Regime::Sliding { on, inv_width, .. }
            | Regime::Windows { on, inv_width, .. } => (on, inv_width),
            Regime::Inside | Regime::Continuous { .. } => (false, 0.0),
        }
    }

    pub(super) fn mode(self) -> Mode {
        match self {
            Regime::Inside | Regime::Continuous { inside: true } => Mode::Inside,
            Regime::Continuous { inside: false } => Mode::On,
            Regime::Outside { on: true, .. } => Mode::On,
            Regime::Outside { on: false, .. } => Mode::Off,
            Regime::Sliding { .. } => Mode::Sliding,
            // In the set: `inside` while the gains act, `off` in the rests
            // (so that active_fraction counts them as inactive).
            Regime::Windows { on: false, .. } => Mode::Off,
            Regime::Windows { inside: true, .. } => Mode::Inside,
            Regime::Windows { inside: false, .. } => Mode::On,
        }
    }
}

/// A point evaluated in a regime.
pub(super) struct Point {
    pub(super) t: f64,
    pub(super) kin: Kinematics,
    /// The input the robot executes.
    pub(super) u: Input,
    /// What the law commanded before saturation and actuator gains.
    pub(super) cmd: Input,
}

/// Which limits bite for the inside law (3.1) and for the outside law (3.2)
/// of the current regime: constant between located events.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub(super) struct SatState {
    pub(super) inner: SatPattern,
    pub(super) outer: SatPattern,
}

/// Event functions: the event fires when `value > threshold`; the root is
/// sought at `value = 0` (or at the threshold if the step starts above 0).
/// Slots 0..3 belong to the set's boundary; with actuator limits, slots
/// `SAT_BASE..SAT_BASE + 4` to the inside law's saturation and the next four
/// to the outside law's.
pub(super) const MAX_EVENT_FNS: usize = SAT_BASE + 2 * SAT_EVENT_FNS;
/// First saturation slot.
pub(super) const SAT_BASE: usize = 3;
/// Hysteresis of the saturation event functions (dimensionless margins).
const SAT_EPS: f64 = 1e-13;
/// Hysteresis on the membership function g (dimensionless).
pub(super) const G_EPS: f64 = 1e-13;
/// A box face counts as reached within this distance of it (ρ|c| within
/// FACE_TOL of 1, dimensionless): at a corner both faces are judged.
pub(super) const FACE_TOL: f64 = 1e-9;
/// Sub-intervals of a step probed for sign changes.
pub(super) const PROBES: usize = 4;

pub(super) struct Simulator<'a> {
    pub(super) problem: &'a Problem,
    pub(super) d: f64,
    pub(super) rho: f64,
    pub(super) set: SwitchingSet,
    pub(super) evaluations: u64,
    /// Actuator limits and gains, if any.
    pub(super) actuators: Option<&'a Actuators>,
    /// Whether `actuators` has limits (saturation events are located).
    pub(super) limited: bool,
    /// A non-zero disturbance, if any.
    pub(super) disturbance: Option<Disturbance>,
    /// The saturation patterns in effect.
    pub(super) sat: SatState,
}

/// What [`Simulator::decide_on_boundary`] chose at a point on the boundary.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Decision {
    /// The regime from that point on.
    pub(super) regime: Regime,
    /// The outside was chosen for an error in the (closed) box, because a
    /// face within [`FACE_TOL`] has the verdict "outside": (3.2) does not
    /// take the error in across it (it points out, or it is tangent or
    /// points away while (3.1) points out). At a corner, that is the face
    /// other than the one the error came in through.
    pub(super) held_outside: bool,
}

impl From<Regime> for Decision {
    fn from(regime: Regime) -> Self {
        Decision {
            regime,
            held_outside: false,
        }
    }
}

impl<'a> Simulator<'a> {
    pub(super) fn new(problem: &'a Problem) -> Self {
        let actuators = problem.actuators.as_ref();
        Simulator {
            problem,
            d: problem.robot.d,
            rho: problem.controller.rho,
            set: problem.controller.set,
            evaluations: 0,
            actuators,
            limited: actuators.is_some_and(Actuators::has_limits),
            disturbance: problem.disturbance.filter(|w| !w.is_zero()),
            sat: SatState::default(),
        }
    }

    /// What the robot executes for command `cmd` under `pattern`.
    fn execute(&self, pattern: SatPattern, cmd: Input) -> Input {
        match self.actuators {
            None => cmd,
            Some(a) => a.apply_gains(a.saturate_with(pattern, cmd)),
        }
    }

    /// The executed inside law under the current pattern, and the command.
    fn applied_in(&self, kin: &Kinematics) -> (Input, Input) {
        let cmd = self.inside_law(kin);
        (self.execute(self.sat.inner, cmd), cmd)
    }

    /// The executed outside law under the current pattern, and the command.
    fn applied_out(&self, kin: &Kinematics, on: bool, inv_width: f64) -> (Input, Input) {
        let cmd = self.outside_law(kin, on, inv_width);
        if on {
            (self.execute(self.sat.outer, cmd), cmd)
        } else {
            (cmd, cmd)
        }
    }

    /// The patterns that the laws' actual values give at a point, for a
    /// regime with outside law (on, inv_width).
    pub(super) fn fresh_sat(&self, kin: &Kinematics, on: bool, inv_width: f64) -> SatState {
        match self.actuators {
            Some(a) if self.limited => SatState {
                inner: a.pattern_of(self.inside_law(kin)),
                outer: if on {
                    a.pattern_of(self.outside_law(kin, on, inv_width))
                } else {
                    SatPattern::FREE
                },
            },
            _ => SatState::default(),
        }
    }

    /// Sets the patterns from the state at (t, y) for `regime`.
    pub(super) fn refresh_sat(&mut self, t: f64, y: &State, regime: Regime) {
        if !self.limited {
            return;
        }
        let kin = self.kinematics(t, y);
        let (on, inv_width) = regime.outside_law();
        self.sat = self.fresh_sat(&kin, on, inv_width);
    }

    /// Whether a limit bites for the input of `regime` now.
    pub(super) fn saturated(&self, regime: Regime) -> bool {
        match regime {
            Regime::Inside | Regime::Continuous { .. } => self.sat.inner.biting(),
            Regime::Outside { on, .. } | Regime::Windows { on, .. } => {
                on && self.sat.outer.biting()
            }
            Regime::Sliding { on, .. } => {
                self.sat.inner.biting() || (on && self.sat.outer.biting())
            }
        }
    }

    /// Saturation event `slot` (≥ SAT_BASE) fired at (t, y): the pattern
    /// of its law changes there.
    pub(super) fn flip_sat(&mut self, t: f64, y: &State, regime: Regime, slot: usize) {
        let Some(a) = self.actuators else {
            return;
        };
        let kin = self.kinematics(t, y);
        let i = slot - SAT_BASE;
        if i < SAT_EVENT_FNS {
            self.sat.inner = a.flip(self.sat.inner, i, self.inside_law(&kin));
        } else {
            let (on, inv_width) = regime.outside_law();
            let cmd = self.outside_law(&kin, on, inv_width);
            self.sat.outer = a.flip(self.sat.outer, i - SAT_EVENT_FNS, cmd);
        }
    }

    /// The error rate ė of (2.4) for executed input u, with the disturbance
    /// (unknown to the controller) added.
    pub(super) fn rate(&self, t: f64, kin: &Kinematics, u: Input) -> DVec2 {
        match self.disturbance {
            None => error_rate(self.d, kin, u),
            Some(w) => {
                let turned = Input {
                    v: u.v,
                    omega: u.omega + w.omega,
                };
                let drift = w.drift_in_world(t);
                let (cos, sin) = (kin.heading.x, kin.heading.y);
                let drift_in_body = DVec2::new(
                    cos * drift.x + sin * drift.y,
                    -sin * drift.x + cos * drift.y,
                );
                error_rate(self.d, kin, turned) - drift_in_body
            }
        }
    }

    pub(super) fn kinematics(&self, t: f64, y: &State) -> Kinematics {
        Kinematics::new(
            &self.problem.reference,
            self.d,
            t,
            DVec2::new(y[X_M], y[Y_M]),
            y[THETA],
        )
    }

    pub(super) fn inside_law(&self, kin: &Kinematics) -> Input {
        let c = &self.problem.controller;
        Input::gain_law(c.k1, c.k2, self.d, kin)
    }

    pub(super) fn outside_law(&self, kin: &Kinematics, on: bool, inv_width: f64) -> Input {
        if on {
            let c = &self.problem.controller;
            Input::gain_law(c.k1 * inv_width, c.k2 * inv_width, self.d, kin)
        } else {
            Input::ZERO
        }
    }

    /// Normal rates (a_in, a_out) of the two laws on a face.
    pub(super) fn face_rates(
        &self,
        t: f64,
        kin: &Kinematics,
        face: Face,
        on: bool,
        inv_width: f64,
    ) -> (f64, f64) {
        let (u_in, _) = self.applied_in(kin);
        let (u_out, _) = self.applied_out(kin, on, inv_width);
        (
            face.normal_rate(kin.e, self.rate(t, kin, u_in)),
            face.normal_rate(kin.e, self.rate(t, kin, u_out)),
        )
    }

    /// The executed input and the command of `regime` at t. Sliding blends
    /// the two *executed* (saturated) inputs, and the commands alike.
    pub(super) fn input(&self, t: f64, kin: &Kinematics, regime: Regime) -> (Input, Input) {
        match regime {
            Regime::Inside | Regime::Continuous { .. } => self.applied_in(kin),
            Regime::Outside { on, inv_width, .. } | Regime::Windows { on, inv_width, .. } => {
                self.applied_out(kin, on, inv_width)
            }
            Regime::Sliding {
                face,
                on,
                inv_width,
                ..
            } => {
                let (u_in, c_in) = self.applied_in(kin);
                let (u_out, c_out) = self.applied_out(kin, on, inv_width);
                let a_in = face.normal_rate(kin.e, self.rate(t, kin, u_in));
                let a_out = face.normal_rate(kin.e, self.rate(t, kin, u_out));
                let denom = a_out - a_in;
                let alpha = if denom < 0.0 {
                    (a_out / denom).clamp(0.0, 1.0)
                } else {
                    // Not attractive any more: the exit event is about to fire.
                    if a_in <= 0.0 {
                        1.0
                    } else {
                        0.0
                    }
                };
                (u_in.blend(u_out, alpha), c_in.blend(c_out, alpha))
            }
        }
    }

    pub(super) fn point(&self, t: f64, y: &State, regime: Regime) -> Point {
        let kin = self.kinematics(t, y);
        let (u, cmd) = self.input(t, &kin, regime);
        Point { t, kin, u, cmd }
    }

    pub(super) fn field(&mut self, t: f64, y: &State, regime: Regime) -> State {
        self.evaluations += 1;
        let Point { kin, u, .. } = self.point(t, y, regime);
        let mut f = [
            u.v * kin.heading.x,
            u.v * kin.heading.y,
            u.omega,
            u.v * u.v + u.omega * u.omega,
            u.v.abs() + u.omega.abs(),
        ];
        if let Some(w) = self.disturbance {
            let drift = w.drift_in_world(t);
            f[X_M] += drift.x;
            f[Y_M] += drift.y;
            f[THETA] += w.omega;
        }
        f
    }

    pub(super) fn g(&self, e: DVec2) -> f64 {
        self.set.g(self.rho, e)
    }

    /// Event function values and thresholds at a point.
    pub(super) fn event_values(
        &self,
        p: &Point,
        regime: Regime,
    ) -> ([f64; MAX_EVENT_FNS], [f64; MAX_EVENT_FNS], usize) {
        let (mut v, mut thr, n) = self.region_event_values(p, regime);
        let Some(a) = self.actuators.filter(|_| self.limited) else {
            return (v, thr, n);
        };
        // Unused boundary slots never fire; nor do saturation slots of a
        // law not in use.
        v[n..].fill(-1.0);
        thr[SAT_BASE..].fill(SAT_EPS);
        let (on, inv_width) = regime.outside_law();
        if !matches!(regime, Regime::Outside { .. } | Regime::Windows { .. }) {
            let e = a.pattern_events(self.sat.inner, self.inside_law(&p.kin));
            v[SAT_BASE..SAT_BASE + SAT_EVENT_FNS].copy_from_slice(&e);
        }
        if on {
            let e = a.pattern_events(self.sat.outer, self.outside_law(&p.kin, on, inv_width));
            v[SAT_BASE + SAT_EVENT_FNS..].copy_from_slice(&e);
        }
        (v, thr, MAX_EVENT_FNS)
    }

    /// The boundary's event functions alone.
    fn region_event_values(
        &self,
        p: &Point,
        regime: Regime,
    ) -> ([f64; MAX_EVENT_FNS], [f64; MAX_EVENT_FNS], usize) {
        let mut v = [0.0; MAX_EVENT_FNS];
        let mut thr = [0.0; MAX_EVENT_FNS];
        match regime {
            Regime::Inside
            | Regime::Continuous { inside: true }
            | Regime::Windows { inside: true, .. } => {
                v[0] = self.g(p.kin.e);
                thr[0] = G_EPS;
                (v, thr, 1)
            }
            Regime::Outside { .. }
            | Regime::Continuous { inside: false }
            | Regime::Windows { inside: false, .. } => {
                v[0] = -self.g(p.kin.e);
                thr[0] = G_EPS;
                (v, thr, 1)
            }
            Regime::Sliding {
                face,
                on,
                inv_width,
                ..
            } => {
                let (a_in, a_out) = self.face_rates(p.t, &p.kin, face, on, inv_width);
                v[0] = -a_in;
                v[1] = a_out;
                v[2] = face.corner(self.rho, p.kin.e);
                thr[2] = G_EPS;
                (v, thr, 3)
            }
        }
    }

    /// Decides the regime at a point on (or numerically at) the boundary.
    pub(super) fn decide_on_boundary(&mut self, t: f64, y: &State, from_inside: bool) -> Decision {
        let (k, on) = self.problem.schedule.phase_at(t);
        let inv_width = self.inv_width(k);
        let outside = Regime::Outside { k, on, inv_width };
        let kin = self.kinematics(t, y);
        self.sat = self.fresh_sat(&kin, on, inv_width);
        let (u_in, _) = self.applied_in(&kin);
        let (u_out, _) = self.applied_out(&kin, on, inv_width);
        let rate_in = self.rate(t, &kin, u_in);
        let rate_out = self.rate(t, &kin, u_out);
        let verdict = |a_in: f64, a_out: f64| -> Option<bool> {
            // Some(true): inside, Some(false): outside, None: sliding.
            match (a_in > 0.0, a_out < 0.0) {
                (true, true) => None,
                (false, true) => Some(true),
                (true, false) => Some(false),
                (false, false) => {
                    if a_out == 0.0 {
                        Some(true)
                    } else {
                        Some(from_inside) // both laws point away: stay on our side
                    }
                }
            }
        };
        match self.set {
            SwitchingSet::Disc => {
                let circle = Face::Circle;
                let (a_in, a_out) = (
                    circle.normal_rate(kin.e, rate_in),
                    circle.normal_rate(kin.e, rate_out),
                );
                match verdict(a_in, a_out) {
                    Some(true) => Regime::Inside,
                    Some(false) => outside,
                    // (3.1) points out (a disturbance, a limit) and (3.2) in.
                    None => Regime::Sliding {
                        face: circle,
                        k,
                        on,
                        inv_width,
                    },
                }
                .into()
            }
            SwitchingSet::Box => {
                let r = self.rho;
                let faces: Vec<Face> = [(false, kin.e.x), (true, kin.e.y)]
                    .into_iter()
                    .filter(|&(_, c)| (r * c.abs() - 1.0).abs() <= FACE_TOL)
                    .map(|(y_axis, c)| Face::Side {
                        y_axis,
                        sign: c.signum(),
                    })
                    .collect();
                if faces.is_empty() {
                    return if self.g(kin.e) <= 0.0 {
                        Regime::Inside
                    } else {
                        outside
                    }
                    .into();
                }
                let verdicts: Vec<Option<bool>> = faces
                    .iter()
                    .map(|f| {
                        verdict(
                            f.normal_rate(kin.e, rate_in),
                            f.normal_rate(kin.e, rate_out),
                        )
                    })
                    .collect();
                if verdicts.contains(&Some(false)) {
                    return Decision {
                        regime: outside,
                        held_outside: self.g(kin.e) <= 0.0,
                    };
                }
                for (face, v) in faces.iter().zip(&verdicts) {
                    if v.is_none() {
                        let sliding = Regime::Sliding {
                            face: *face,
                            k,
                            on,
                            inv_width,
                        };
                        // At a corner, slide only if the other face is not crossed.
                        let other_ok = faces.iter().all(|f| {
                            f == face || {
                                let (u, _) = self.input(t, &kin, sliding);
                                f.normal_rate(kin.e, self.rate(t, &kin, u)) <= 0.0
                            }
                        });
                        if other_ok {
                            return sliding.into();
                        }
                    }
                }
                if verdicts.iter().all(|v| *v == Some(true)) {
                    Regime::Inside
                } else {
                    outside
                }
                .into()
            }
        }
    }

    pub(super) fn initial_regime(&mut self, y: &State) -> Regime {
        let kin = self.kinematics(0.0, y);
        let g = self.g(kin.e);
        if self.problem.controller.kind == ControllerKind::Continuous {
            return Regime::Continuous { inside: g <= 0.0 };
        }
        if self.problem.controller.inside == InsideLaw::Intermittent {
            return Regime::Windows {
                k: 0,
                on: true,
                inv_width: 1.0 / self.problem.schedule.width(0),
                inside: g <= 0.0,
            };
        }
        if g < -G_EPS {
            Regime::Inside
        } else if g > G_EPS {
            // The impulsive limit's on-windows are empty: off between
            // impulses (the impulse at t = 0 is the driver's).
            Regime::Outside {
                k: 0,
                on: !self.problem.schedule.is_impulsive(),
                inv_width: self.inv_width(0),
            }
        } else {
            self.decide_on_boundary(0.0, y, true).regime
        }
    }

    /// 1/Δ_k, or 0 for the impulsive limit (its Δ_k = 0 has no on-window
    /// whose gain it would scale).
    pub(super) fn inv_width(&self, k: u64) -> f64 {
        let width = self.problem.schedule.width(k);
        if width > 0.0 {
            1.0 / width
        } else {
            0.0
        }
    }

    /// The next instant where the vector field changes by the schedule.
    pub(super) fn breakpoint(&self, regime: Regime) -> f64 {
        let s = &self.problem.schedule;
        match regime {
            Regime::Outside { k, on, .. }
            | Regime::Sliding { k, on, .. }
            | Regime::Windows { k, on, .. } => {
                if on {
                    s.on_end(k)
                } else {
                    s.period_start(k + 1)
                }
            }
            Regime::Inside | Regime::Continuous { .. } => f64::INFINITY,
        }
    }

    /// Moves M so that the error lies on `face`: the face coordinate is
    /// exactly ±1/ρ, or |ẽ| = 1/ρ on the circle, in the closed set.
    pub(super) fn project_onto_face(&self, t: f64, y: &mut State, face: Face) {
        // The largest |ẽ| with ρ|ẽ| ≤ 1 in floating point, so that a sliding
        // state is in the closed set exactly.
        let mut half_side = 1.0 / self.rho;
        while self.rho * half_side > 1.0 {
            half_side = f64::from_bits(half_side.to_bits() - 1);
        }
        let (sin, cos) = y[THETA].sin_cos();
        // Shifting M by δ (world) shifts N by δ and so ẽ by −δ in the body
        // frame: along i_M it lowers ẽx by δ, along j_M ẽy.
        let (i_m, j_m) = (DVec2::new(cos, sin), DVec2::new(-sin, cos));
        let m = DVec2::new(y[X_M], y[Y_M]);
        let moved = |shift_in_body: DVec2| m + shift_in_body.x * i_m + shift_in_body.y * j_m;
        let e_in_body = self.kinematics(t, y).e;
        let shift_in_body = match face {
            Face::Side { y_axis: true, sign } => DVec2::new(0.0, e_in_body.y - sign * half_side),
            Face::Side {
                y_axis: false,
                sign,
            } => DVec2::new(e_in_body.x - sign * half_side, 0.0),
            Face::Circle => {
                let len = e_in_body.length();
                if len == 0.0 {
                    return;
                }
                // ẽ is recomputed from the shifted pose with rounding: aim a
                // little inside until ρ|ẽ| ≤ 1 holds for the recomputed ẽ
                // (in practice at most one retry, 4 ulps further in).
                let mut radius = half_side;
                let mut shift = DVec2::ZERO;
                for _ in 0..8 {
                    shift = e_in_body * (1.0 - radius / len);
                    let m_trial = moved(shift);
                    let trial = [m_trial.x, m_trial.y, y[THETA], y[EFFORT_L2], y[EFFORT_L1]];
                    if self.g(self.kinematics(t, &trial).e) <= 0.0 {
                        break;
                    }
                    radius *= 1.0 - 4.0 * f64::EPSILON;
                }
                shift
            }
        };
        let m_on_face = moved(shift_in_body);
        y[X_M] = m_on_face.x;
        y[Y_M] = m_on_face.y;
    }
}
