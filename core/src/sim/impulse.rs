//! The jump of the impulsive limit (the paper's Remark 1), shared by the
//! hybrid integrator and the digital loop.
//!
//! On an on-window [kT, kT + Δ) the law (3.2) is
//! v = (k1/Δ) ẽx + h1, ω = (k2/Δ) ẽy sign d + h2/d. On the fast time
//! s = (t − kT)/Δ ∈ [0, 1] the pose moves by dM/ds = Δ v (cos θ, sin θ),
//! dθ/ds = Δ ω: the gain terms give k1 ẽx (cos θ, sin θ) and k2 ẽy sign d,
//! the feed-forward terms Δ h1, Δ h2/d vanish as Δ → 0, and so does the
//! motion of P over the window (P(kT + sΔ) − P(kT) = O(Δ)). The limit is
//! the fast system of [`jump`], with P frozen at P(kT) and ẽ recomputed
//! from the pose, integrated over unit fast time, or until the error
//! reaches ∂Ωρ, where the periodic law hands over to (3.1).

use glam::DVec2;

use super::hybrid::events::illinois;
use super::hybrid::SimError;
use super::model::{Kinematics, Problem};
use super::solver::{dopri5_step, initial_step, next_step_size, State, EFFORT_L1, THETA, X_M, Y_M};

/// Relative tolerance of the fast system's step-size control.
pub(crate) const JUMP_RTOL: f64 = 1e-12;
/// Absolute tolerance of the fast system's step-size control (m, rad).
pub(crate) const JUMP_ATOL: f64 = 1e-14;
/// Steps (accepted and rejected) a jump may take.
const JUMP_MAX_STEPS: u64 = 1_000_000;
/// Sub-intervals of a fast step probed for the boundary.
const JUMP_PROBES: usize = 4;

/// The outcome of one impulse.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Jump {
    /// The axle centre after the jump.
    pub(crate) m: DVec2,
    /// The heading after the jump.
    pub(crate) theta: f64,
    /// ∫(|v| + |ω|) dt of the jump: the Δ → 0 limit of the on-window's,
    /// ∫ (k1|ẽx| + k2|ẽy|) ds (with the actuator gains), finite.
    pub(crate) effort_l1: f64,
    /// The jump stopped on ∂Ωρ (the error is in the closed set, g ≤ 0 within
    /// a few ulps) rather than at the end of unit fast time.
    pub(crate) reached: bool,
    /// The fast time at which it stopped, in [0, 1].
    pub(crate) s_end: f64,
}

/// The jump at time `t` from pose (`m`, `theta`): the fast system
/// (ẋ, ẏ, θ̇) = (k1 ẽx cos θ, k1 ẽx sin θ, k2 ẽy sign d) (times the actuator
/// gains, if any) with P frozen at P(t), integrated by Dormand–Prince 5(4)
/// over s ∈ [0, 1], stopped where g(ẽ) reaches 0 (located by root finding
/// on the dense output; the state there is the dense output's). An error
/// already in the closed set (g ≤ 0) does not move.
pub(crate) fn jump(problem: &Problem, t: f64, m: DVec2, theta: f64) -> Result<Jump, SimError> {
    let c = &problem.controller;
    let d = problem.robot.d;
    let (v_gain, omega_gain) = problem
        .actuators
        .as_ref()
        .map_or((1.0, 1.0), |a| (a.v_gain, a.omega_gain));
    let (a, b) = (v_gain * c.k1, omega_gain * c.k2 * d.signum());
    let error = |y: &State| {
        Kinematics::new(
            &problem.reference,
            d,
            t,
            DVec2::new(y[X_M], y[Y_M]),
            y[THETA],
        )
        .e
    };
    let g = |y: &State| c.set.g(c.rho, error(y));
    let mut field = |_s: f64, y: &State| -> State {
        let e = error(y);
        let (sin, cos) = y[THETA].sin_cos();
        let (v, omega) = (a * e.x, b * e.y);
        [v * cos, v * sin, omega, 0.0, v.abs() + omega.abs()]
    };
    let mut y: State = [m.x, m.y, theta, 0.0, 0.0];
    let done = |y: &State, reached: bool, s_end: f64| Jump {
        m: DVec2::new(y[X_M], y[Y_M]),
        theta: y[THETA],
        effort_l1: y[EFFORT_L1],
        reached,
        s_end,
    };
    if g(&y) <= 0.0 {
        return Ok(done(&y, true, 0.0));
    }
    let mut f0 = field(0.0, &y);
    let mut h = initial_step(&mut field, 0.0, &y, &f0, JUMP_RTOL, JUMP_ATOL, 1.0);
    let mut s = 0.0;
    for _ in 0..JUMP_MAX_STEPS {
        let remaining = 1.0 - s;
        let last = h >= remaining || remaining - h < 0.01 * h;
        let h_try = if last { remaining } else { h };
        let step = dopri5_step(&mut field, s, &y, &f0, h_try, JUMP_RTOL, JUMP_ATOL);
        if !step.err.is_finite() || step.err > 1.0 {
            h = if step.err.is_finite() {
                next_step_size(h_try, step.err).min(0.9 * h_try)
            } else {
                0.1 * h_try
            };
            if h < 1e-15 {
                return Err(SimError::StepSizeUnderflow { t });
            }
            continue;
        }
        // The first probe at which the error is back in the closed set.
        let mut lo = 0.0;
        for j in 1..=JUMP_PROBES {
            let sj = j as f64 / JUMP_PROBES as f64;
            let yj = if j == JUMP_PROBES {
                step.y1
            } else {
                step.dense(sj)
            };
            if g(&yj) <= 0.0 {
                let root = illinois(|u| -g(&step.dense(u)), lo, sj, 4.0 * f64::EPSILON);
                let y_root = if root == 1.0 {
                    step.y1
                } else {
                    step.dense(root)
                };
                return Ok(done(&y_root, true, s + root * h_try));
            }
            lo = sj;
        }
        y = step.y1;
        f0 = step.f1;
        if last {
            return Ok(done(&y, false, 1.0));
        }
        s += h_try;
        h = next_step_size(h_try, step.err);
    }
    Err(SimError::TooManySteps {
        max: JUMP_MAX_STEPS,
        t,
    })
}

#[cfg(test)]
mod tests {
    use glam::DVec2;

    use super::*;
    use crate::scenario::Scenario;

    fn problem(sets: &[&str]) -> Problem {
        let mut all = vec!["schedule.kind=impulsive"];
        all.extend_from_slice(sets);
        match Scenario::shipped("paper", &all) {
            Ok(s) => s.problem,
            Err(e) => panic!("{e}"),
        }
    }

    fn g_after(p: &Problem, t: f64, j: &Jump) -> f64 {
        let e = Kinematics::new(&p.reference, p.robot.d, t, j.m, j.theta).e;
        p.controller.set.g(p.controller.rho, e)
    }

    /// From the paper's start with θ0 = 2, standing between impulses (as
    /// outside Ωρ), the jumps at kT = 0, 0.1, … until one reaches ∂Ωρ before
    /// unit fast time: it stops on it, g = 0 to 1e-12, for the box and the
    /// disc.
    #[test]
    fn a_jump_that_reaches_the_boundary_stops_on_it() {
        for set in ["set=box", "set=disc"] {
            let p = problem(&["theta0=2", set]);
            let (mut m, mut theta) = (DVec2::new(-0.1, 0.0), 2.0);
            let mut reached = None;
            for k in 0..20 {
                let t = k as f64 * 0.1;
                let j = match jump(&p, t, m, theta) {
                    Ok(j) => j,
                    Err(e) => panic!("{e}"),
                };
                assert!(j.effort_l1 > 0.0);
                if j.reached {
                    reached = Some((t, j));
                    break;
                }
                assert_eq!(j.s_end, 1.0);
                (m, theta) = (j.m, j.theta);
            }
            let Some((t, j)) = reached else {
                panic!("{set}: no jump reached the boundary")
            };
            assert!(j.s_end > 0.0 && j.s_end < 1.0, "{set}: {j:?}");
            let g = g_after(&p, t, &j);
            assert!(g.abs() <= 1e-12 && g <= 0.0, "{set}: g = {g:e}");
        }
    }

    /// Far from Ωρ the jump runs its unit fast time and ends outside, with V
    /// smaller (the fast system's V̇ = −k1 ẽx² − k2|d| ẽy² ≤ 0); an error
    /// already in the closed set does not move.
    #[test]
    fn a_far_jump_runs_unit_time_and_an_error_inside_does_not_move() {
        let p = problem(&["set=disc"]);
        let (t, m, theta) = (0.0, DVec2::new(-1.5, 1.0), 2.5);
        let j = match jump(&p, t, m, theta) {
            Ok(j) => j,
            Err(e) => panic!("{e}"),
        };
        assert!(!j.reached && j.s_end == 1.0, "{j:?}");
        assert!(g_after(&p, t, &j) > 0.0);
        let v = |m, th| Kinematics::new(&p.reference, p.robot.d, t, m, th).lyapunov();
        assert!(v(j.m, j.theta) < v(m, theta));
        let inside = jump(&p, 0.0, DVec2::new(-0.1, 0.0), 0.0);
        assert_eq!(
            inside.map(|j| (j.m, j.theta, j.s_end)),
            Ok((DVec2::new(-0.1, 0.0), 0.0, 0.0))
        );
    }
}
