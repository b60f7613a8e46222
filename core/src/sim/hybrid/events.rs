//! Event location: probing a step for sign changes, Illinois root finding
//! on the dense output, and Newton refinement on recomputed steps.

use super::regime::{Point, Regime, Simulator, FACE_TOL, PROBES};
use super::{Finite, SimError, SimOptions};
use crate::sim::model::Input;
use crate::sim::solver::{dopri5_step, State, Step, EFFORT_L1, EFFORT_L2, THETA, X_M, Y_M};

/// Finds s in [lo, hi] with f(s) = 0, given f(lo) ≤ 0 < f(hi) (Illinois;
/// where f(hi) = 0 exactly, it returns hi).
pub(crate) fn illinois(mut f: impl FnMut(f64) -> f64, mut lo: f64, mut hi: f64, s_tol: f64) -> f64 {
    let mut f_lo = f(lo);
    let mut f_hi = f(hi);
    let mut side = 0i8;
    for _ in 0..200 {
        if hi - lo <= s_tol {
            break;
        }
        // The secant root. f_lo ≤ 0 < f_hi keeps the denominator positive; a
        // secant that is not strictly inside the bracket, or not finite
        // (f_hi = f_lo, an overflow, a NaN from f), gives way to the midpoint.
        let mut s = (lo * f_hi - hi * f_lo) / (f_hi - f_lo);
        if !(s > lo && s < hi) {
            s = 0.5 * (lo + hi);
        }
        let fs = f(s);
        if fs > 0.0 {
            hi = s;
            f_hi = fs;
            if side == 1 {
                f_lo *= 0.5;
            }
            side = 1;
        } else {
            lo = s;
            f_lo = fs;
            if side == -1 {
                f_hi *= 0.5;
            }
            side = -1;
        }
        if fs == 0.0 {
            return s;
        }
    }
    // The first point past the crossing: the event is at or just before it.
    hi
}

/// States and points evaluated at the probe positions s_j = j/PROBES.
pub(super) struct Probes {
    pub(super) s: [f64; PROBES + 1],
    pub(super) y: [State; PROBES + 1],
    pub(super) points: Vec<Point>,
    /// Whether index 0 was evaluated (first step of a piece).
    pub(super) has_start: bool,
}

pub(super) fn probe(
    sim: &Simulator<'_>,
    step: &Step,
    t1: f64,
    regime: Regime,
    start: Option<&State>,
) -> Probes {
    let mut s = [0.0; PROBES + 1];
    let mut y = [[0.0; 5]; PROBES + 1];
    let mut points = Vec::with_capacity(PROBES + 1);
    for j in 0..=PROBES {
        s[j] = j as f64 / PROBES as f64;
        y[j] = if j == PROBES {
            step.y1
        } else {
            step.dense(s[j])
        };
        let tj = if j == PROBES {
            t1
        } else {
            step.t0 + s[j] * step.h
        };
        if j == 0 && start.is_none() {
            points.push(Point {
                t: tj,
                kin: sim.kinematics(tj, &y[j]),
                u: Input::ZERO,
                cmd: Input::ZERO,
            });
            continue;
        }
        points.push(sim.point(tj, &y[j], regime));
    }
    Probes {
        s,
        y,
        points,
        has_start: start.is_some(),
    }
}

impl Probes {
    /// Every probed point finite (pose, error, V, inputs, efforts), else
    /// [`SimError::NonFinite`]: at the step's end, the state the step
    /// computed, if that is not finite (the dense output of such a step is
    /// NaN even at its start, where it stands for the finite start state),
    /// else at the first probe that is not.
    pub(super) fn check_finite(&self) -> Result<(), SimError> {
        let at = |j: usize| {
            let (y, p) = (&self.y[j], &self.points[j]);
            Finite {
                pose: [y[X_M], y[Y_M], y[THETA]],
                e: p.kin.e,
                input: p.u,
                commanded: p.cmd,
                efforts: [y[EFFORT_L2], y[EFFORT_L1]],
            }
            .check(p.t)
        };
        at(PROBES)?;
        (0..PROBES).try_for_each(at)
    }
}

/// Every bit of [`find_event`]'s `floors_from_start`: every function's
/// floor from its start value.
pub(super) const EVERY_FN: u32 = u32::MAX;
const _: () = assert!(super::regime::MAX_EVENT_FNS <= 32, "a bit a function");

/// The earliest event in the step, if any (located to ~1e-13 s), the index
/// of the event function that fired and the level of its root.
///
/// An event function fires where it rises past its floor (its threshold):
/// its root is where it rises through 0, or through the floor where it
/// starts between the two. A function whose bit is set in
/// `floors_from_start` (bit i for function i: all of them in the step after
/// an event at a step's start that changed nothing, the flipped one after a
/// limit's event there, all after too many such flips at one instant) and
/// that starts past its threshold has its start value as its floor: the
/// same event does not fire again at the same instant, and a crossing later
/// in the step is still found. With `hold_outside` (the outside regime, after the error
/// entered the box at a corner whose other face has the verdict "outside",
/// see [`Decision::held_outside`](super::regime::Decision::held_outside)),
/// the region function −g has floor [`FACE_TOL`]: the error re-enters only
/// where it is that deep, out of the reach of the corner rule, and not
/// again at every rise of −g.
pub(super) fn find_event(
    sim: &Simulator<'_>,
    step: &Step,
    t1: f64,
    regime: Regime,
    probes: &Probes,
    floors_from_start: u32,
    hold_outside: bool,
) -> Option<(f64, usize, f64)> {
    let (v0, thr0, _) = sim.event_values(&probes.points[0], regime);
    let mut floor = thr0;
    for (i, (f, v)) in floor.iter_mut().zip(v0).enumerate() {
        if floors_from_start & (1 << i) != 0 {
            *f = f.max(v);
        }
    }
    if hold_outside {
        floor[0] = floor[0].max(FACE_TOL);
    }
    let mut prev = v0;
    let values_at = |s: f64| {
        let ys = step.dense(s);
        sim.event_values(&sim.point(step.t0 + s * step.h, &ys, regime), regime)
            .0
    };
    let s_tol = (1e-13 / step.h).max(4.0 * f64::EPSILON);
    for j in 1..=PROBES {
        let (vj, _, n) = sim.event_values(&probes.points[j], regime);
        let lo = probes.s[j - 1];
        // A function at or below 0 at `lo` fires where it rises through 0,
        // one between 0 and its floor where it rises through the floor (the
        // floor is at least 0).
        let level = |i: usize| if prev[i] <= 0.0 { 0.0 } else { floor[i] };
        let locate = |i: usize, hi: f64| illinois(|s| values_at(s)[i] - level(i), lo, hi, s_tol);
        let past = |v: &[f64], i: usize| v[i] > floor[i];
        // Already past its floor at the step's start (in a later
        // sub-interval it would have fired in the one before) and still past
        // at the probe: the event is immediate.
        if let Some(i) = (0..n).find(|&i| past(&vj, i) && past(&prev, i)) {
            return Some((step.t0, i, level(i)));
        }
        let Some(mut i) = (0..n).find(|&i| past(&vj, i)) else {
            prev = vj;
            continue;
        };
        let mut s = locate(i, probes.s[j]);
        // The root cuts the step there. Any other function past its floor at
        // the cut (and not at `lo`) crossed before it, and may have come back
        // by the probe: the earliest such root is the event, until no other
        // function is past at the cut.
        while s > lo {
            let vs = values_at(s);
            let earlier = (0..n)
                .filter(|&k| k != i && past(&vs, k) && !past(&prev, k))
                .map(|k| (locate(k, s), k))
                .filter(|&(root, _)| root < s)
                .min_by(|a, b| a.0.total_cmp(&b.0));
            let Some((root, k)) = earlier else {
                break;
            };
            (s, i) = (root, k);
        }
        let t_ev = if s >= 1.0 { t1 } else { step.t0 + s * step.h };
        return Some((t_ev.min(t1), i, level(i)));
    }
    None
}

/// Newton iterations on the event function evaluated on *recomputed* steps
/// from the step start, so that the state handed to the next regime is the
/// integrator's own state at the crossing (not the interpolant's). Returns
/// the refined time and the step that ends there.
#[allow(
    clippy::too_many_arguments,
    reason = "each is an input of the Newton iteration; a struct for its two callers would only rename them"
)]
pub(super) fn refine_event(
    sim: &mut Simulator<'_>,
    step: &Step,
    y0: &State,
    f0: &State,
    t_dense: f64,
    regime: Regime,
    (index, level): (usize, f64),
    opts: &SimOptions,
) -> (f64, Step) {
    let t0 = step.t0;
    let t1 = step.t1();
    let value = |sim: &Simulator<'_>, t: f64, y: &State| {
        sim.event_values(&sim.point(t, y, regime), regime).0[index] - level
    };
    let restep = |sim: &mut Simulator<'_>, t: f64| {
        dopri5_step(
            &mut |tt, yy| sim.field(tt, yy, regime),
            t0,
            y0,
            f0,
            t - t0,
            opts.rtol,
            opts.atol,
        )
    };
    // Slope of the event function from the dense output near the root.
    let delta = 1e-6 * step.h;
    let (ta, tb) = ((t_dense - delta).max(t0), (t_dense + delta).min(t1));
    let slope =
        (value(sim, tb, &step.dense_at(tb)) - value(sim, ta, &step.dense_at(ta))) / (tb - ta);
    let mut t_ev = t_dense;
    let mut s = restep(sim, t_ev);
    if !(slope.is_finite() && slope != 0.0) {
        return (t_ev, s);
    }
    for _ in 0..4 {
        let phi = value(sim, t_ev, &s.y1);
        let dt = -phi / slope;
        let t_new = (t_ev + dt).clamp(t0 + 0.5 * (t_ev - t0), t1);
        if t_new <= t0 || t_new == t_ev || t_new.is_nan() {
            break;
        }
        t_ev = t_new;
        s = restep(sim, t_ev);
        if dt.abs() < 1e-14 * t_ev.abs().max(1.0) {
            break;
        }
    }
    (t_ev, s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::model::Problem;
    use crate::sim::Reference;
    use glam::DVec2;

    use super::super::fixtures::{D, RHO};

    /// The paper's example (box set), its robot placed for [`re_entry`].
    fn paper_with(m: DVec2, theta: f64) -> Problem {
        super::super::fixtures::paper_box(Reference::PaperCircle, m, theta)
    }

    /// What [`re_entry`] found.
    struct ReEntry {
        /// The located event: time, event function index, level.
        found: (f64, usize, f64),
        /// The Newton-refined time, and the event function's value there.
        refined: (f64, f64),
        /// Where the drift takes −g to G_EPS, by hand.
        crossing: f64,
    }

    /// A step of the off law from t = 0 (the regime is set by hand: the
    /// schedule itself is on then) whose error starts `inside` (m) within
    /// the face ẽx = −1/ρ and drifts in at ρ·ẽx' = ρ·0.1·sin θ = 9.8e-4 /s
    /// (the robot stands still, P moves at (0, 0.1) m/s, θ = 1e-3): the
    /// outside regime's re-entry function −g starts at ρ·inside and crosses
    /// its threshold G_EPS = 1e-13 at (1e-13 − ρ·inside)/9.8e-4 s.
    fn re_entry(inside: f64) -> ReEntry {
        let theta = 1e-3_f64;
        let (sin, cos) = theta.sin_cos();
        // ẽ = R(θ)ᵀ(P − N) = (−(1/ρ − inside), 0) at t = 0, where P = 0.
        let e_in_body = DVec2::new(-(1.0 / RHO - inside), 0.0);
        let world_from_body = |v: DVec2| DVec2::new(cos * v.x - sin * v.y, sin * v.x + cos * v.y);
        let n = -world_from_body(e_in_body);
        let m = n - D * DVec2::new(cos, sin);
        let problem = paper_with(m, theta);
        let mut sim = Simulator::new(&problem);
        let regime = Regime::Outside {
            k: 0,
            on: false,
            inv_width: 1.0 / problem.schedule.width(0),
        };
        let opts = SimOptions::default();
        let y0 = [m.x, m.y, theta, 0.0, 0.0];
        let f0 = sim.field(0.0, &y0, regime);
        let h = 1e-4;
        let step = dopri5_step(
            &mut |t, y| sim.field(t, y, regime),
            0.0,
            &y0,
            &f0,
            h,
            opts.rtol,
            opts.atol,
        );
        let value = |sim: &Simulator<'_>, t: f64, y: &State| {
            sim.event_values(&sim.point(t, y, regime), regime).0[0]
        };
        let v0 = value(&sim, 0.0, &y0);
        let rate = RHO * 0.1 * theta.sin();
        let crossing = (1e-13 - v0) / rate;
        let probes = probe(&sim, &step, h, regime, Some(&y0));
        let found = find_event(&sim, &step, h, regime, &probes, 0, false).expect("it re-enters");
        // (For an event at the step start the integrator takes no step;
        // refining one there is a zero-length step, unused below.)
        let (t_ev, s) = refine_event(
            &mut sim,
            &step,
            &y0,
            &f0,
            found.0,
            regime,
            (found.1, found.2),
            &opts,
        );
        ReEntry {
            found,
            refined: (t_ev, value(&sim, t_ev, &s.y1)),
            crossing,
        }
    }

    /// A step that starts between the boundary and the threshold (just
    /// inside, in the outside regime: where a crossing was handed on by
    /// rounding) looks for the threshold, not for the boundary it is
    /// already past: the Illinois root and the Newton-refined time are
    /// where −g = 1e-13, 5.1e-11 s in.
    #[test]
    fn a_step_that_starts_within_the_threshold_finds_the_threshold() {
        let ReEntry {
            found: (t_found, index, level),
            refined: (t_ev, value),
            crossing,
        } = re_entry(5e-14 / RHO);
        assert_eq!((index, level), (0, 1e-13));
        assert!((crossing - 5.1e-11).abs() < 0.1e-11, "{crossing}");
        // The event function is ρ|ẽx| − 1 with |ẽx| ≈ 0.1 m, so it carries
        // rounding of ~1e-16, which is 1e-13 s at this slow rate: the root is
        // known to that, and Illinois ends within its tolerance of 1e-13 s.
        assert!(
            (t_found - crossing).abs() < 3e-13,
            "{t_found} vs {crossing}"
        );
        // Newton puts the event function on the threshold to rounding.
        assert!((value - 1e-13).abs() < 1e-15, "{value:e} at {t_ev}");
        assert!((t_ev - crossing).abs() < 3e-13, "{t_ev} vs {crossing}");
    }

    /// A step that starts past the threshold (2e-13 inside) fires at once,
    /// at its start.
    #[test]
    fn a_step_that_starts_past_the_threshold_fires_at_its_start() {
        let ReEntry {
            found, crossing, ..
        } = re_entry(2e-13 / RHO);
        assert!(crossing < 0.0, "{crossing}");
        assert_eq!(found, (0.0, 0, 1e-13));
    }

    /// `f`, with an exact zero moved just below it: the search must end by
    /// the width of its bracket, not by landing on a zero.
    fn no_zero(f: impl Fn(f64) -> f64) -> impl Fn(f64) -> f64 {
        move |s| match f(s) {
            0.0 => -f64::MIN_POSITIVE,
            v => v,
        }
    }

    /// Solves with `illinois`, returning the root and the evaluations used.
    fn solve(f: impl Fn(f64) -> f64, s_tol: f64) -> (f64, usize) {
        let mut evals = 0;
        let root = illinois(
            |s| {
                evals += 1;
                f(s)
            },
            0.0,
            1.0,
            s_tol,
        );
        (root, evals)
    }

    /// Illinois converges superlinearly on a convex function (plain regula
    /// falsi or bisection would need far more evaluations) and returns an
    /// exact zero when it hits one.
    #[test]
    fn illinois_finds_the_root_in_few_evaluations() {
        let exact = 0.3_f64.cbrt();
        let (root, evals) = solve(|s| s * s * s - 0.3, 1e-13);
        assert!((root - exact).abs() < 1e-12, "{root} vs {exact}");
        assert!(evals <= 20, "{evals} evaluations");
        // And on a concave one (the other end stalls).
        let (root, evals) = solve(|s| 0.3 - (1.0 - s).powi(3), 1e-13);
        assert!((root - (1.0 - exact)).abs() < 1e-12, "{root}");
        assert!(evals <= 20, "{evals} evaluations");
        // A secant that lands on the zero returns it.
        assert_eq!(illinois(|s| s - 0.5, 0.0, 1.0, 1e-13), 0.5);
    }

    /// On a strongly convex and a strongly concave function (where regula
    /// falsi keeps one end fixed and crawls), Illinois halves the stuck
    /// end's value and converges in a few evaluations, to the first point
    /// past the crossing within the tolerance.
    #[test]
    fn illinois_unsticks_the_fixed_end() {
        let exact = 20f64.ln() / 8.0;
        let convex = no_zero(|s: f64| (8.0 * s).exp() - 20.0);
        let concave = no_zero(|s: f64| 20.0 - (8.0 * (1.0 - s)).exp());
        for (f, root) in [
            (&convex as &dyn Fn(f64) -> f64, exact),
            (&concave, 1.0 - exact),
        ] {
            let (s, evals) = solve(f, 1e-13);
            assert!(f(s) > 0.0, "{s} is not past the crossing");
            assert!(s >= root - 1e-15 && s - root <= 1e-13, "{s} vs {root}");
            assert!(evals <= 20, "{evals} evaluations");
        }
    }

    /// Where the secant falls on an end of the bracket (a jump from −1 to
    /// 1e-300), the midpoint is taken instead: bisection, still inside the
    /// bracket, to the jump.
    #[test]
    fn illinois_bisects_where_the_secant_leaves_the_bracket() {
        let jump = |s: f64| if s < 0.3 { -1.0 } else { 1e-300 };
        let (s, evals) = solve(jump, 1e-13);
        assert!((0.3..=0.3 + 1e-13).contains(&s), "{s}");
        assert!(evals <= 60, "{evals} evaluations");
    }
}
