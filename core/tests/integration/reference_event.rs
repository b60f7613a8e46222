//! Event-triggered runs against an independent integration (issue 21 §2:
//! every new mode ≤ 1e-9 m): the unicycle integrated here by classical RK4
//! (steps ≤ 1e-3 s, cut at every instant where the input changes), with the
//! law, the trigger rule and the window boundaries implemented here from
//! their definitions, the trigger instants located by bisection on RK4
//! sub-steps. Nothing of the digital loop (its arcs, its root finding) is
//! used: only the problem's reference P(t), Ṗ(t) and schedule widths.

use glam::DVec2;
use intertrack_core::scenario::Scenario;
use intertrack_core::sim::{simulate, ControllerKind, Problem, Trigger};

/// (x, y, θ) of M.
type State = [f64; 3];

/// One RK4 step of the unicycle with the held input (v, ω).
fn rk4(s: State, (v, w): (f64, f64), h: f64) -> State {
    let f = |s: State| [v * s[2].cos(), v * s[2].sin(), w];
    let add = |s: State, k: [f64; 3], c: f64| [s[0] + c * k[0], s[1] + c * k[1], s[2] + c * k[2]];
    let k1 = f(s);
    let k2 = f(add(s, k1, 0.5 * h));
    let k3 = f(add(s, k2, 0.5 * h));
    let k4 = f(add(s, k3, h));
    let mut out = s;
    for i in 0..3 {
        out[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    out
}

/// Moves `s` by `h` in RK4 steps of at most 1e-3 s.
fn flow(s: State, u: (f64, f64), h: f64) -> State {
    let n = (h / 1e-3).ceil().max(1.0);
    (0..n as usize).fold(s, |s, _| rk4(s, u, h / n))
}

/// The error ẽ and the reference's body-frame velocity h at t.
fn error(p: &Problem, t: f64, s: State) -> (DVec2, DVec2) {
    let d = p.robot.d;
    let (pos, vel) = p.reference.position_velocity(t);
    let (sin, cos) = s[2].sin_cos();
    let w = pos - DVec2::new(s[0], s[1]) - d * DVec2::new(cos, sin);
    let body = |w: DVec2| DVec2::new(cos * w.x + sin * w.y, -sin * w.x + cos * w.y);
    (body(w), body(vel))
}

/// (k, on): the window at t (1e-9·T on the rest side, as documented).
fn window(p: &Problem, t: f64) -> (u64, bool) {
    let period = p.schedule.period();
    let k = (t / period + 1e-9).floor() as u64;
    (
        k,
        t - k as f64 * period < p.schedule.width(k) - 1e-9 * period,
    )
}

/// The law at t: the input and whether it is the rest (zero) command and
/// whether the error is inside the box.
fn law(p: &Problem, t: f64, s: State) -> ((f64, f64), bool, bool) {
    let c = &p.controller;
    let d = p.robot.d;
    let (e, h) = error(p, t, s);
    let inside = c.rho * e.x.abs().max(e.y.abs()) <= 1.0;
    let gains = |g: f64| (g * c.k1 * e.x + h.x, g * c.k2 * e.y * d.signum() + h.y / d);
    if inside || c.kind == ControllerKind::Continuous {
        return (gains(1.0), false, inside);
    }
    let (k, on) = window(p, t);
    if on {
        (gains(1.0 / p.schedule.width(k)), false, false)
    } else {
        ((0.0, 0.0), true, false)
    }
}

/// The reference run: the update instants and the state at each sample.
fn reference(p: &Problem, t_end: f64, dt: f64) -> (Vec<f64>, Vec<State>) {
    let Some(Trigger::Event {
        sigma,
        epsilon,
        min_interval,
    }) = p.digital.map(|d| d.trigger)
    else {
        panic!("not event-triggered");
    };
    assert_eq!(min_interval, 0.0, "the reference has no min_interval");
    let ts = p.digital.map_or(0.0, |d| d.sample_period);
    let intermittent = p.controller.kind == ControllerKind::Intermittent;
    let i0 = p.robot.initial;
    let mut s: State = [i0.m.x, i0.m.y, i0.theta];
    let mut t = 0.0;
    let mut updates = vec![0.0];
    let (mut u, mut rest, mut inside) = law(p, 0.0, s);
    let mut e_k = error(p, 0.0, s).0;
    let fires = |t: f64, s: State, e_k: DVec2| {
        let e = error(p, t, s).0;
        (e - e_k).length() - sigma * e.length() - epsilon
    };
    let mut samples = Vec::new();
    let mut next_sample = 0usize;
    let mut j = 1u64;
    while t < t_end {
        // The next instant that must be hit: a sample of the output, a
        // check of the rule (PETC), a window boundary, or 1e-3 s on.
        let mut t1 = (t + 1e-3).min(t_end);
        let out_t = next_sample as f64 * dt;
        t1 = t1.min(out_t.max(t));
        let petc = ts > 0.0;
        if petc {
            t1 = t1.min(j as f64 * ts);
        }
        let boundary = if intermittent && !inside {
            let (k, on) = window(p, *updates.last().unwrap());
            let b = if on {
                k as f64 * p.schedule.period() + p.schedule.width(k)
            } else {
                (k + 1) as f64 * p.schedule.period()
            };
            t1 = t1.min(b);
            b
        } else {
            f64::INFINITY
        };
        if t1 == out_t && t1 == t {
            samples.push(s);
            next_sample += 1;
            continue;
        }
        let mut s1 = flow(s, u, t1 - t);
        let mut update = false;
        if !rest && !petc && fires(t1, s1, e_k) >= 0.0 {
            // Bisection on [t, t1] for the first instant the rule holds.
            let (mut lo, mut hi) = (t, t1);
            while hi - lo > 1e-14 {
                let mid = 0.5 * (lo + hi);
                if fires(mid, flow(s, u, mid - t), e_k) >= 0.0 {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            t1 = hi;
            s1 = flow(s, u, t1 - t);
            update = true;
        }
        if petc && t1 == j as f64 * ts {
            j += 1;
            update |= !rest && fires(t1, s1, e_k) >= 0.0;
            update |=
                intermittent && !inside && window(p, t1) != window(p, *updates.last().unwrap());
        }
        if !petc && t1 == boundary {
            update = true;
        }
        s = s1;
        t = t1;
        if update {
            updates.push(t);
            (u, rest, inside) = law(p, t, s);
            e_k = error(p, t, s).0;
        }
    }
    while next_sample as f64 * dt <= t_end {
        samples.push(s);
        next_sample += 1;
    }
    (updates, samples)
}

#[test]
fn event_triggered_runs_match_an_independent_integration() {
    for sets in [
        &["controller.kind=continuous"][..],
        &[
            "controller.kind=continuous",
            "digital.trigger_sigma=0.02",
            "digital.trigger_epsilon=0.0002",
        ],
        &[],
        &["digital.sample_period=0.01"],
        &["controller.kind=continuous", "digital.sample_period=0.01"],
    ] {
        let mut all = vec!["digital.trigger=event", "t_end=6", "sample_dt=0.01"];
        all.extend(sets);
        let s = Scenario::shipped("intermittent", &all).unwrap();
        let p = &s.problem;
        let run = simulate(p, &s.options).unwrap();
        let (updates, states) = reference(p, s.options.t_end, s.options.sample_dt);
        assert_eq!(
            run.update_times.len(),
            updates.len(),
            "{sets:?}: update count"
        );
        assert!(updates.len() >= 15, "{sets:?}: {} updates", updates.len());
        let worst_t = run
            .update_times
            .iter()
            .zip(&updates)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(
            worst_t <= 1e-9,
            "{sets:?}: update instants differ by {worst_t:e} s"
        );
        assert_eq!(run.samples.len(), states.len(), "{sets:?}");
        let mut worst = 0.0_f64;
        for (x, r) in run.samples.iter().zip(&states) {
            let d = (x.m - DVec2::new(r[0], r[1])).length();
            worst = worst.max(d);
            assert!(d <= 1e-9, "{sets:?}: M at t = {} is {d:e} m off", x.t);
        }
        eprintln!(
            "{sets:?}: {} updates, worst {worst:e} m, {worst_t:e} s",
            updates.len()
        );
    }
}
