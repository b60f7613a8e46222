//! The real-robot layer (issue 9): scenario keys and their rules, actuator
//! saturation in continuous time, the digital controller, and the presets.

use intertrack_core::scenario::{Scenario, ScenarioError};
use intertrack_core::sim::{Saturation, Wheels};

fn paper_with(sets: &[&str]) -> Result<Scenario, ScenarioError> {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    Scenario::from_toml_str(intertrack_core::scenario::PAPER_TOML, "paper", &sets)
}

const ROBOT_SECTIONS: &str = r#"
[actuators]
v_limit = 0.2
omega_limit = 3.64
wheel_radius = 0.016
track = 0.105
wheel_limit = 12.5
saturation = "scale"
v_gain = 0.95
omega_gain = 1.02

[disturbance]
vx = 0.01
vy = -0.005
omega = 0.02
vx_amp = 0.003
vy_amp = 0.004
frequency = 0.5

[digital]
sample_period = 0.033
delay = 0.01
noise_position = 0.002
noise_heading = 0.01
seed = 7
"#;

fn robot_scenario() -> Scenario {
    let text = format!("{}{ROBOT_SECTIONS}", intertrack_core::scenario::PAPER_TOML);
    Scenario::from_toml_str(&text, "robot", &[]).unwrap()
}

#[test]
fn robot_sections_parse_and_round_trip() {
    let s = robot_scenario();
    let p = &s.problem;
    let a = p.actuators.as_ref().unwrap();
    assert_eq!(a.v_limit, Some(0.2));
    assert_eq!(a.omega_limit, Some(3.64));
    assert_eq!(
        a.wheels,
        Some(Wheels {
            radius: 0.016,
            track: 0.105,
            limit: 12.5
        })
    );
    assert_eq!(a.saturation, Saturation::Scale);
    assert_eq!((a.v_gain, a.omega_gain), (0.95, 1.02));
    let d = p.disturbance.unwrap();
    assert_eq!(
        (d.vx, d.vy, d.omega, d.frequency),
        (0.01, -0.005, 0.02, 0.5)
    );
    let g = p.digital.unwrap();
    assert_eq!((g.sample_period, g.delay, g.seed), (0.033, 0.01, 7));
    let back = Scenario::from_toml_str(&s.to_toml(), "round-trip", &[]).unwrap();
    assert_eq!(back, s);
    // robot.width round-trips too; absent, the drawn width is |d|.
    assert_eq!(s.problem.robot.drawn_width(), 0.2);
    let w = paper_with(&["robot.width=0.11"]).unwrap();
    assert_eq!(w.problem.robot.drawn_width(), 0.11);
    assert_eq!(Scenario::from_toml_str(&w.to_toml(), "rt", &[]).unwrap(), w);
}

#[test]
fn without_robot_sections_nothing_changes() {
    let s = Scenario::paper();
    assert!(s.problem.actuators.is_none());
    assert!(s.problem.disturbance.is_none());
    assert!(s.problem.digital.is_none());
    assert!(!s.to_toml().contains("[actuators]"));
}

#[test]
fn short_aliases_reach_the_sections() {
    let s = paper_with(&[
        "v_limit=0.3",
        "omega_limit=2",
        "sample_period=0.02",
        "delay=0.005",
    ])
    .unwrap();
    let a = s.problem.actuators.unwrap();
    assert_eq!((a.v_limit, a.omega_limit), (Some(0.3), Some(2.0)));
    let g = s.problem.digital.unwrap();
    assert_eq!((g.sample_period, g.delay, g.seed), (0.02, 0.005, 1));
    let w = paper_with(&[
        "wheel_limit=12.5",
        "actuators.wheel_radius=0.016",
        "actuators.track=0.105",
    ])
    .unwrap();
    assert!(w.problem.actuators.unwrap().wheels.is_some());
}

#[test]
fn bad_robot_values_name_the_key_and_rule() {
    for (set, key) in [
        (&["v_limit=0"][..], "actuators.v_limit"),
        (&["omega_limit=-1"][..], "actuators.omega_limit"),
        (&["wheel_limit=12"][..], "actuators.wheel_radius"),
        (
            &["actuators.wheel_radius=0.016", "actuators.wheel_limit=12"][..],
            "actuators.track",
        ),
        (&["actuators.saturation=squash"][..], "actuators.saturation"),
        (&["actuators.v_gain=0"][..], "actuators.v_gain"),
        (&["sample_period=0"][..], "digital.sample_period"),
        (&["sample_period=-0.1"][..], "digital.sample_period"),
        (&["delay=0.01"][..], "digital.sample_period"),
        (&["sample_period=0.01", "delay=-0.001"][..], "digital.delay"),
        (&["sample_period=0.01", "delay=1.5"][..], "digital.delay"),
        (
            &["sample_period=0.01", "digital.noise_position=-1"][..],
            "digital.noise_position",
        ),
        (
            &["sample_period=0.01", "digital.noise_heading=-0.1"][..],
            "digital.noise_heading",
        ),
        (&["disturbance.frequency=-1"][..], "disturbance.frequency"),
        (&["disturbance.vx=nan"][..], "disturbance.vx"),
        (&["robot.width=0"][..], "robot.width"),
    ] {
        match paper_with(set) {
            Err(ScenarioError::Invalid { key: k, rule, .. }) => {
                assert_eq!(k, key, "{set:?}: {rule}");
                assert!(!rule.is_empty());
            }
            other => panic!("{set:?}: expected Invalid({key}), got {other:?}"),
        }
    }
    // A delay of exactly 100·Ts is allowed.
    assert!(paper_with(&["sample_period=0.01", "delay=1"]).is_ok());
}

// ---------------------------------------------------------------------------
// Continuous time: saturation, actuator gains, disturbance.

use intertrack_core::sim::{simulate, Run};

fn load(file: &str, sets: &[&str]) -> Scenario {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let path = crate::repo().join("assets/scenarios").join(file);
    Scenario::load(&path, &sets).unwrap()
}

fn run(s: &Scenario) -> Run {
    simulate(&s.problem, &s.options).unwrap()
}

#[test]
fn limits_that_never_bite_change_nothing_bit_for_bit() {
    let loose = [
        "v_limit=100",
        "omega_limit=100",
        "wheel_limit=1e6",
        "actuators.wheel_radius=0.016",
        "actuators.track=0.105",
        "actuators.v_gain=1",
        "actuators.omega_gain=1",
    ];
    for file in [
        "paper.toml",
        "sliding.toml",
        "intermittent.toml",
        "disc.toml",
    ] {
        for saturation in ["clip", "scale"] {
            let ideal = run(&load(file, &["t_end=8"]));
            let mut sets = vec!["t_end=8"];
            sets.extend(loose);
            let sat = format!("actuators.saturation={saturation}");
            sets.push(&sat);
            // A zero disturbance is no disturbance either.
            sets.push("disturbance.vx=0");
            let mut robot = run(&load(file, &sets));
            // The theorem check names the limits (Theorem 1 is about the
            // ideal robot, whether or not they bite); nothing else differs.
            let note = robot.theorem.warnings.pop().expect("the real-robot note");
            assert!(note.contains("adds actuator limits:"), "{note}");
            assert_eq!(robot, ideal, "{file} with {saturation}");
            assert_eq!(robot.metrics.time_saturated, 0.0);
        }
    }
}

/// An independent closed loop for the continuous law (3.1) with saturation,
/// actuator gains and a disturbance: the state is the error (ẽx, ẽy, θ) of
/// (2.4) with the disturbance derived by hand, fixed-step RK4 (h ≤ 1e-4)
/// and bisection (to 1e-14 s) wherever the set of biting limits changes.
mod saturated_reference {
    #[derive(Clone, Copy)]
    pub struct Params {
        pub d: f64,
        pub k1: f64,
        pub k2: f64,
        pub pose0: [f64; 3],
        pub v_limit: f64,
        pub omega_limit: f64,
        /// (radius, track, limit)
        pub wheels: (f64, f64, f64),
        pub scale: bool,
        pub gains: (f64, f64),
        /// (vx, vy, omega, vx_amp, vy_amp, frequency)
        pub dist: [f64; 6],
    }

    fn p_of(t: f64) -> ([f64; 2], [f64; 2]) {
        (
            [0.1 - 0.1 * t.cos(), 0.1 * t.sin()],
            [0.1 * t.sin(), 0.1 * t.cos()],
        )
    }

    /// Saturated input and a label of the binding limits.
    fn saturate(p: &Params, v: f64, w: f64) -> (f64, f64, [i8; 4]) {
        let (r, b, wl) = p.wheels;
        let sgn = |x: f64, l: f64| -> i8 { (x > l) as i8 - (x < -l) as i8 };
        if p.scale {
            let left = (v - 0.5 * b * w) / r;
            let right = (v + 0.5 * b * w) / r;
            let q = [
                v.abs() / p.v_limit,
                w.abs() / p.omega_limit,
                left.abs() / wl,
                right.abs() / wl,
            ];
            let (mut best, mut at) = (1.0, 4);
            for (i, &qi) in q.iter().enumerate() {
                if qi > best {
                    best = qi;
                    at = i;
                }
            }
            let mut label = [0; 4];
            if at < 4 {
                label[at] = 1;
            }
            (v / best, w / best, label)
        } else {
            let vc = v.clamp(-p.v_limit, p.v_limit);
            let wc = w.clamp(-p.omega_limit, p.omega_limit);
            let left = (vc - 0.5 * b * wc) / r;
            let right = (vc + 0.5 * b * wc) / r;
            let (lc, rc) = (left.clamp(-wl, wl), right.clamp(-wl, wl));
            let label = [
                sgn(v, p.v_limit),
                sgn(w, p.omega_limit),
                sgn(left, wl),
                sgn(right, wl),
            ];
            (0.5 * r * (lc + rc), r * (rc - lc) / b, label)
        }
    }

    fn law(p: &Params, t: f64, s: &[f64; 3]) -> (f64, f64, f64, f64, [i8; 4]) {
        let (_, pd) = p_of(t);
        let (sn, cs) = s[2].sin_cos();
        let h1 = cs * pd[0] + sn * pd[1];
        let h2 = -sn * pd[0] + cs * pd[1];
        let v = p.k1 * s[0] + h1;
        let w = p.k2 * s[1] * p.d.signum() + h2 / p.d;
        let (vs, ws, label) = saturate(p, v, w);
        (p.gains.0 * vs, p.gains.1 * ws, h1, h2, label)
    }

    fn rhs(p: &Params, t: f64, s: &[f64; 3]) -> [f64; 3] {
        let (v, w, h1, h2, _) = law(p, t, s);
        let [vx, vy, om, ax, ay, f] = p.dist;
        let sw = (std::f64::consts::TAU * f * t).sin();
        let (dx, dy) = (vx + ax * sw, vy + ay * sw);
        let (sn, cs) = s[2].sin_cos();
        // Ṅ gains the drift: ẽ loses its body-frame components.
        let (bx, by) = (cs * dx + sn * dy, -sn * dx + cs * dy);
        let turn = w + om;
        [
            -v + turn * s[1] + h1 - bx,
            -(p.d + s[0]) * turn + h2 - by,
            turn,
        ]
    }

    fn rk4(p: &Params, t: f64, s: &[f64; 3], h: f64) -> [f64; 3] {
        let add = |a: &[f64; 3], k: &[f64; 3], f: f64| {
            [a[0] + f * k[0], a[1] + f * k[1], a[2] + f * k[2]]
        };
        let k1 = rhs(p, t, s);
        let k2 = rhs(p, t + 0.5 * h, &add(s, &k1, 0.5 * h));
        let k3 = rhs(p, t + 0.5 * h, &add(s, &k2, 0.5 * h));
        let k4 = rhs(p, t + h, &add(s, &k3, h));
        let mut o = *s;
        for i in 0..3 {
            o[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        o
    }

    /// Poses (x_M, y_M, θ) at t = i·dt, and the total time saturated.
    pub fn run(p: &Params, t_end: f64, dt: f64, h: f64) -> (Vec<[f64; 3]>, f64) {
        let pose = |t: f64, s: &[f64; 3]| {
            let (pp, _) = p_of(t);
            let (sn, cs) = s[2].sin_cos();
            let xn = pp[0] - (cs * s[0] - sn * s[1]);
            let yn = pp[1] - (sn * s[0] + cs * s[1]);
            [xn - p.d * cs, yn - p.d * sn, s[2]]
        };
        let [x, y, th] = p.pose0;
        let (pp, _) = p_of(0.0);
        let (sn, cs) = th.sin_cos();
        let (ex, ey) = (pp[0] - x - p.d * cs, pp[1] - y - p.d * sn);
        let mut s = [cs * ex + sn * ey, -sn * ex + cs * ey, th];
        let mut t = 0.0;
        let mut out = vec![pose(0.0, &s)];
        let mut saturated = 0.0;
        let n = (t_end / dt + 1e-9).floor() as usize;
        for i in 1..=n {
            let target = i as f64 * dt;
            while t < target {
                let steps = ((target - t) / h).ceil().max(1.0);
                let hh = ((target - t) / steps).min(target - t);
                let label0 = law(p, t, &s).4;
                let mut next = rk4(p, t, &s, hh);
                let mut tn = if steps == 1.0 { target } else { t + hh };
                if law(p, tn, &next).4 != label0 {
                    let (mut lo, mut hi) = (0.0, tn - t);
                    while hi - lo > 1e-14 {
                        let mid = 0.5 * (lo + hi);
                        if mid <= lo || mid >= hi {
                            break;
                        }
                        if law(p, t + mid, &rk4(p, t, &s, mid)).4 != label0 {
                            hi = mid;
                        } else {
                            lo = mid;
                        }
                    }
                    if hi < tn - t {
                        next = rk4(p, t, &s, hi);
                        tn = t + hi;
                    }
                }
                if label0 != [0; 4] {
                    saturated += tn - t;
                }
                s = next;
                t = tn;
            }
            out.push(pose(t, &s));
        }
        (out, saturated)
    }
}

fn saturated_case(scale: bool) -> (Scenario, saturated_reference::Params) {
    let s = load(
        "paper.toml",
        &[
            "controller=continuous",
            "k1=3",
            "k2=6",
            "theta0=2",
            "t_end=20",
            "v_limit=0.16",
            "omega_limit=1.5",
            "wheel_limit=9",
            "actuators.wheel_radius=0.016",
            "actuators.track=0.105",
            if scale {
                "actuators.saturation=scale"
            } else {
                "actuators.saturation=clip"
            },
            "actuators.v_gain=0.95",
            "actuators.omega_gain=1.03",
            "disturbance.vx=0.01",
            "disturbance.vy=-0.004",
            "disturbance.omega=0.03",
            "disturbance.vx_amp=0.005",
            "disturbance.vy_amp=0.006",
            "disturbance.frequency=0.3",
        ],
    );
    let params = saturated_reference::Params {
        d: 0.2,
        k1: 3.0,
        k2: 6.0,
        pose0: [-0.1, 0.0, 2.0],
        v_limit: 0.16,
        omega_limit: 1.5,
        wheels: (0.016, 0.105, 9.0),
        scale,
        gains: (0.95, 1.03),
        dist: [0.01, -0.004, 0.03, 0.005, 0.006, 0.3],
    };
    (s, params)
}

#[test]
fn continuous_saturation_matches_an_independent_integration() {
    for scale in [false, true] {
        let (s, params) = saturated_case(scale);
        let run = run(&s);
        let (reference, ref_saturated) = saturated_reference::run(&params, 20.0, 0.01, 1e-4);
        assert_eq!(run.samples.len(), reference.len());
        let mut worst = 0.0f64;
        for (a, b) in run.samples.iter().zip(&reference) {
            worst = worst
                .max((a.m.x - b[0]).abs())
                .max((a.m.y - b[1]).abs())
                .max((a.theta - b[2]).abs());
        }
        let m = &run.metrics;
        eprintln!(
            "scale={scale}: worst {worst:.3e}, saturated {} s (reference {ref_saturated}), peak v {} (commanded {}), peak ω {} (commanded {}), events {}",
            m.time_saturated, m.peak_v, m.peak_v_commanded, m.peak_omega, m.peak_omega_commanded, run.stats.events
        );
        assert!(worst <= 1e-7, "scale={scale}: worst {worst:e}");
        assert!(m.time_saturated > 0.1);
        assert!((m.time_saturated - ref_saturated).abs() < 1e-6);
        assert!(m.peak_v <= 0.95 * 0.16 + 1e-12);
        assert!(m.peak_v_commanded > 0.16);
        assert!(m.peak_omega <= 1.03 * 1.5 + 1e-12);
    }
}

// ---------------------------------------------------------------------------
// The digital controller.

use intertrack_core::sim::{simulate_into, Actuators, Input, NoSamples};

/// The paper's example with θ0 = 2 (assets/scenarios/sliding.toml) and sets.
fn theta2(sets: &[&str]) -> Scenario {
    load("sliding.toml", sets)
}

fn max_pose_gap(a: &Run, b: &Run) -> f64 {
    assert_eq!(a.samples.len(), b.samples.len());
    a.samples
        .iter()
        .zip(&b.samples)
        .map(|(p, q)| {
            (p.m.x - q.m.x)
                .abs()
                .max((p.m.y - q.m.y).abs())
                .max((p.theta - q.theta).abs())
        })
        .fold(0.0, f64::max)
}

#[test]
fn digital_loop_converges_to_the_continuous_one_at_first_order() {
    // Ts divides T and Δ. The intermittent case runs through its on/off
    // phase and the (transversal) entry into Ωρ at 0.857 s; where the error
    // grazes the boundary or slides on it (sliding.toml after 0.3 s) the
    // sampled loop chatters and converges more slowly than first order.
    for (label, file, base) in [
        (
            "continuous law, θ0 = 2",
            "sliding.toml",
            vec!["controller=continuous", "t_end=10"],
        ),
        (
            "intermittent law, far start",
            "intermittent.toml",
            vec!["t_end=1.5"],
        ),
    ] {
        let continuous = run(&load(file, &base));
        let gaps: Vec<f64> = ["0.002", "0.001", "0.0005"]
            .iter()
            .map(|ts| {
                let mut sets = base.clone();
                let set = format!("sample_period={ts}");
                sets.push(&set);
                max_pose_gap(&run(&load(file, &sets)), &continuous)
            })
            .collect();
        let order1 = (gaps[0] / gaps[1]).log2();
        let order2 = (gaps[1] / gaps[2]).log2();
        eprintln!("{label}: gaps {gaps:?}, orders {order1:.3} {order2:.3}");
        for order in [order1, order2] {
            assert!((0.9..1.1).contains(&order), "{label}: order {order}");
        }
        assert!(gaps[2] < 0.01);
    }
}

#[test]
fn a_held_command_moves_the_robot_on_the_hand_computed_arc() {
    // A line reference P(t) = (0.5 + 0.1t, 0.2), a start at the origin with
    // θ0 = 0.3, the continuous law, one long sample period: command 0 is
    // held on [0, 0.5).
    let s = load(
        "paper.toml",
        &[
            "reference=line",
            "reference.start=[0.5, 0.2]",
            "reference.velocity=[0.1, 0.0]",
            "controller=continuous",
            "theta0=0.3",
            "x0=0",
            "y0=0",
            "t_end=0.4",
            "sample_dt=0.1",
            "sample_period=0.5",
        ],
    );
    let r = run(&s);
    // By hand: N = M + d(cos θ, sin θ), ẽ = R(θ)ᵀ(P − N), h = R(θ)ᵀṖ,
    // v = k1 ẽx + h1 = 0.2 ẽx + h1, ω = k2 ẽy + h2/d = ẽy + h2/0.2.
    let (th, d) = (0.3f64, 0.2);
    let (px, py) = (0.5 - d * th.cos(), 0.2 - d * th.sin());
    let ex = th.cos() * px + th.sin() * py;
    let ey = -th.sin() * px + th.cos() * py;
    let (h1, h2) = (0.1 * th.cos(), -0.1 * th.sin());
    let v = 0.2 * ex + h1;
    let w = ey + h2 / d;
    for sample in &r.samples {
        let t = sample.t;
        let x = v / w * ((th + w * t).sin() - th.sin());
        let y = -v / w * ((th + w * t).cos() - th.cos());
        assert!((sample.m.x - x).abs() < 1e-15, "t={t}");
        assert!((sample.m.y - y).abs() < 1e-15, "t={t}");
        assert!((sample.theta - (th + w * t)).abs() < 1e-15);
        assert_eq!(sample.input, Input { v, omega: w });
    }
}

#[test]
fn clip_and_scale_differ_on_a_command_beyond_a_wheel_limit() {
    let wheel = Wheels {
        radius: 0.016,
        track: 0.105,
        limit: 12.5,
    };
    let wheels = Some(wheel);
    let u = Input {
        v: 0.15,
        omega: 3.0,
    };
    // Wheel speeds (v ∓ ω·b/2)/r = −0.46875 and 19.21875 rad/s.
    let clip = Actuators {
        wheels,
        ..Actuators::default()
    };
    let scale = Actuators {
        saturation: Saturation::Scale,
        ..clip.clone()
    };
    // Clip: the right wheel to 12.5, the left one kept.
    let c = clip.saturate(u);
    assert!(
        (c.v - 0.016 * (12.5 - 0.46875) / 2.0).abs() < 1e-15,
        "{c:?}"
    );
    assert!(
        (c.omega - 0.016 * (12.5 + 0.46875) / 0.105).abs() < 1e-14,
        "{c:?}"
    );
    // Scale: both by 12.5/19.21875, the curvature kept.
    let s = scale.saturate(u);
    let f = 12.5 / 19.21875;
    assert!((s.v - 0.15 * f).abs() < 1e-15 && (s.omega - 3.0 * f).abs() < 1e-14);
    assert!((s.omega / s.v - 20.0).abs() < 1e-12);
    assert!(
        (c.omega / c.v - 20.0).abs() > 0.5,
        "clip turns the curvature"
    );
    // In a digital run the robot executes exactly that, from the first sample.
    for saturation in ["clip", "scale"] {
        let sat = format!("actuators.saturation={saturation}");
        let r = run(&load(
            "paper.toml",
            &[
                "controller=continuous",
                "k1=3",
                "theta0=0",
                "x0=-0.3",
                "t_end=0.1",
                "wheel_limit=12.5",
                "actuators.wheel_radius=0.016",
                "actuators.track=0.105",
                &sat,
                "sample_period=0.05",
            ],
        ));
        let first = r.samples[0];
        let a = Actuators {
            saturation: if saturation == "clip" {
                Saturation::Clip
            } else {
                Saturation::Scale
            },
            ..clip.clone()
        };
        assert_eq!(first.input, a.saturate(first.commanded));
        let (l, r_) = wheel.speeds(first.input);
        assert!(l.abs().max(r_.abs()) <= 12.5 + 1e-12);
        assert!(wheel.speeds(first.commanded).1 > 12.5);
    }
}

/// An independent digital loop: the same law read from the same noisy
/// samples, but the pose integrated by classical RK4 (h ≤ 2e-4) between
/// input changes and sample times, the schedule, set, saturation (clip)
/// and delay line written out here.
fn independent_digital(s: &Scenario) -> Vec<[f64; 3]> {
    let p = &s.problem;
    let g = p.digital.unwrap();
    let a = p.actuators.clone().unwrap_or_default();
    let w = p.disturbance.unwrap_or_default();
    let (d, k1, k2, rho) = (
        p.robot.d,
        p.controller.k1,
        p.controller.k2,
        p.controller.rho,
    );
    let period = p.schedule.period();
    let width = p.schedule.width(0);
    let pref = |t: f64| {
        (
            0.1 - 0.1 * t.cos(),
            0.1 * t.sin(),
            0.1 * t.sin(),
            0.1 * t.cos(),
        )
    };
    let law = |j: u64, pose: [f64; 3]| -> (f64, f64) {
        let t = j as f64 * g.sample_period;
        let (nx, ny, nt) = g.noise(j);
        let (x, y, th) = (pose[0] + nx, pose[1] + ny, pose[2] + nt);
        let (px, py, vx, vy) = pref(t);
        let (sn, cs) = th.sin_cos();
        let (dx, dy) = (px - x - d * cs, py - y - d * sn);
        let (ex, ey) = (cs * dx + sn * dy, -sn * dx + cs * dy);
        let (h1, h2) = (cs * vx + sn * vy, -sn * vx + cs * vy);
        let (gx, gy) = if rho * ex.abs().max(ey.abs()) <= 1.0 {
            (k1, k2)
        } else {
            let k = (t / period + 1e-9).floor();
            if t - k * period < width - 1e-9 * period {
                (k1 / width, k2 / width)
            } else {
                return (0.0, 0.0);
            }
        };
        let (mut v, mut om) = (gx * ex + h1, gy * ey * d.signum() + h2 / d);
        if let Some(l) = a.v_limit {
            v = v.clamp(-l, l);
        }
        if let Some(l) = a.omega_limit {
            om = om.clamp(-l, l);
        }
        if let Some(wh) = a.wheels {
            let left = ((v - 0.5 * wh.track * om) / wh.radius).clamp(-wh.limit, wh.limit);
            let right = ((v + 0.5 * wh.track * om) / wh.radius).clamp(-wh.limit, wh.limit);
            v = 0.5 * wh.radius * (left + right);
            om = wh.radius * (right - left) / wh.track;
        }
        (a.v_gain * v, a.omega_gain * om)
    };
    let rhs = |t: f64, q: [f64; 3], u: (f64, f64)| -> [f64; 3] {
        let sw = (std::f64::consts::TAU * w.frequency * t).sin();
        [
            u.0 * q[2].cos() + w.vx + w.vx_amp * sw,
            u.0 * q[2].sin() + w.vy + w.vy_amp * sw,
            u.1 + w.omega,
        ]
    };
    let rk4 = |t: f64, q: [f64; 3], h: f64, u: (f64, f64)| -> [f64; 3] {
        let add =
            |a: [f64; 3], k: [f64; 3], f: f64| [a[0] + f * k[0], a[1] + f * k[1], a[2] + f * k[2]];
        let k1 = rhs(t, q, u);
        let k2 = rhs(t + 0.5 * h, add(q, k1, 0.5 * h), u);
        let k3 = rhs(t + 0.5 * h, add(q, k2, 0.5 * h), u);
        let k4 = rhs(t + h, add(q, k3, h), u);
        let mut o = q;
        for i in 0..3 {
            o[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        o
    };
    let dt = s.options.sample_dt;
    let n = (s.options.t_end / dt + 1e-9).floor() as u64;
    // All the instants where something happens, in order.
    let mut times: Vec<(f64, u8, u64)> = Vec::new(); // (t, kind, index): 0 measure, 1 act, 2 sample
    let jmax = (s.options.t_end / g.sample_period).ceil() as u64 + 2;
    for j in 0..jmax {
        times.push((j as f64 * g.sample_period, 0, j));
        times.push((j as f64 * g.sample_period + g.delay, 1, j));
    }
    for i in 0..=n {
        times.push((i as f64 * dt, 2, i));
    }
    times.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
    let init = p.robot.initial;
    let mut q = [init.m.x, init.m.y, init.theta];
    let mut t = 0.0;
    let mut u = (0.0, 0.0);
    let mut queue = std::collections::VecDeque::new();
    let mut out = Vec::new();
    for (te, kind, idx) in times {
        if te > s.options.t_end + 1e-9 {
            break;
        }
        if te > t {
            let steps = ((te - t) / 2e-4).ceil();
            let h = (te - t) / steps;
            for _ in 0..steps as u64 {
                q = rk4(t, q, h, u);
                t += h;
            }
            t = te;
        }
        match kind {
            0 => queue.push_back(law(idx, q)),
            1 => {
                if let Some(next) = queue.pop_front() {
                    u = next;
                }
            }
            _ => out.push(q),
        }
    }
    out
}

#[test]
fn digital_loop_matches_an_independent_rk4_over_20_s() {
    for sets in [
        // GRITSbot-like: limits, 33 ms, no delay, no noise.
        vec![
            "v_limit=0.2",
            "wheel_limit=12.5",
            "actuators.wheel_radius=0.016",
            "actuators.track=0.105",
            "sample_period=0.033",
        ],
        // Delay, noise, gains, disturbance.
        vec![
            "v_limit=0.25",
            "omega_limit=2.5",
            "actuators.v_gain=0.95",
            "actuators.omega_gain=1.05",
            "sample_period=0.02",
            "delay=0.013",
            "digital.noise_position=0.002",
            "digital.noise_heading=0.01",
            "digital.seed=11",
            "disturbance.vx=0.01",
            "disturbance.omega=-0.02",
            "disturbance.vy_amp=0.01",
            "disturbance.frequency=0.4",
        ],
    ] {
        let s = theta2(&sets);
        let r = run(&s);
        let reference = independent_digital(&s);
        assert_eq!(r.samples.len(), reference.len());
        let worst = r
            .samples
            .iter()
            .zip(&reference)
            .map(|(a, b)| {
                (a.m.x - b[0])
                    .abs()
                    .max((a.m.y - b[1]).abs())
                    .max((a.theta - b[2]).abs())
            })
            .fold(0.0, f64::max);
        eprintln!("{sets:?}: worst {worst:.3e}");
        assert!(worst <= 1e-9, "{sets:?}: worst {worst:e}");
    }
}

#[test]
fn digital_runs_are_seeded_and_stream_like_simulate() {
    let noisy = [
        "sample_period=0.033",
        "delay=0.01",
        "digital.noise_position=0.003",
        "digital.noise_heading=0.02",
    ];
    let a = theta2(&noisy);
    let r1 = run(&a);
    let r2 = run(&a);
    assert_eq!(r1, r2);
    let other = a.problem.with_noise_seed(2);
    let r3 = simulate(&other, &a.options).unwrap();
    assert_ne!(r1.samples, r3.samples);
    // The noise is the only random input: σ = 0 is the noiseless loop.
    let quiet = run(&theta2(&["sample_period=0.033", "delay=0.01"]));
    assert!(max_pose_gap(&r1, &quiet) > 1e-4);
    // Streaming to no sink gives the same summary.
    let summary = simulate_into(&a.problem, &a.options, &mut NoSamples).unwrap();
    assert!(summary.samples.is_empty());
    assert_eq!(summary.metrics, r1.metrics);
    assert_eq!(summary.transitions, r1.transitions);
    // Before τ the input is zero and the mode `off`.
    assert_eq!(r1.samples[0].mode, intertrack_core::sim::Mode::Off);
    assert_eq!(r1.samples[0].input, Input::ZERO);
    assert_ne!(r1.samples[1].input, Input::ZERO);
}

// ---------------------------------------------------------------------------
// The presets.

#[test]
fn presets_carry_the_published_specs_and_run() {
    let g = load("gritsbot.toml", &[]);
    let a = g.problem.actuators.as_ref().unwrap();
    assert_eq!(
        a.wheels,
        Some(Wheels {
            radius: 0.016,
            track: 0.105,
            limit: 12.5
        })
    );
    assert_eq!(a.v_limit, Some(0.2));
    assert_eq!(g.problem.digital.unwrap().sample_period, 0.033);
    assert_eq!(g.problem.robot.initial.theta, 2.0);
    assert_eq!(g.problem.robot.drawn_width(), 0.11);
    // The paper's example otherwise.
    let paper = Scenario::paper().problem;
    assert_eq!(g.problem.controller, paper.controller);
    assert_eq!(g.problem.schedule, paper.schedule);
    let r = run(&g);
    assert!(r.metrics.first_entry.is_some());
    assert!(r.metrics.time_saturated > 0.0);
    assert!(r.metrics.peak_v <= 0.2 + 1e-12);

    let t = load("turtlebot3.toml", &[]);
    let a = t.problem.actuators.as_ref().unwrap();
    let w = a.wheels.unwrap();
    assert_eq!((w.radius, w.track), (0.033, 0.160));
    assert_eq!((a.v_limit, a.omega_limit), (Some(0.22), Some(2.84)));
    let r = run(&t);
    assert!(r.metrics.settling_time.is_some(), "{:?}", r.metrics);
    assert!(r.theorem.proof_holds);
}

#[test]
fn digital_first_entry_and_settling_agree_with_a_fine_scan() {
    for (file, sets) in [
        ("turtlebot3.toml", vec!["sample_dt=0.001"]),
        (
            "gritsbot.toml",
            vec!["sample_dt=0.001", "t_end=40", "sample_period=0.01"],
        ),
        (
            "gritsbot.toml",
            vec![
                "sample_dt=0.001",
                "delay=0.05",
                "digital.noise_position=0.001",
            ],
        ),
    ] {
        let s = load(file, &sets);
        let r = run(&s);
        let c = &s.problem.controller;
        let inside = |e: glam::DVec2| c.set.g(c.rho, e) <= 0.0;
        let entry = r.metrics.first_entry.expect("enters");
        let first_in = r.samples.iter().find(|x| inside(x.e)).unwrap().t;
        assert!(
            first_in >= entry && first_in - entry <= 1e-3,
            "{file}: {entry} vs {first_in}"
        );
        let tol = s.options.settle_tol;
        let last_above = r
            .samples
            .iter()
            .rev()
            .find(|x| x.e.length() >= tol)
            .map(|x| x.t);
        match (r.metrics.settling_time, last_above) {
            (Some(ts), Some(la)) => {
                assert!(
                    ts > la && ts - la <= 1e-3,
                    "{file}: settles {ts}, last above {la}"
                )
            }
            (None, Some(la)) => assert!(la > s.options.t_end - 1e-3, "{file}: {la}"),
            other => panic!("{file}: {other:?}"),
        }
    }
}
