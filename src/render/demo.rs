//! A synthetic scene for tests, examples and benchmarks of the renderer.
//!
//! It integrates the paper's closed loop (kinematics (2.1), error (2.4), control
//! (3.1)/(3.2)) with explicit Euler, independently of the simulation module, so
//! the renderer can be exercised on its own: a circular reference and a robot
//! that starts off the circle and spirals onto it through all control modes.

use super::scene::{Mode, PredictedPath, SceneInput, SwitchSet, TrailSample};

/// Parameters of [`demo_scene`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DemoParams {
    /// Duration, seconds.
    pub duration: f64,
    /// Sample step, seconds.
    pub dt: f64,
    /// Offset of N (negative: behind the axle).
    pub d: f64,
    /// Switching set parameter.
    pub rho: f64,
    /// Switching set shape.
    pub set: SwitchSet,
    /// Radius of the reference circle, metres.
    pub radius: f64,
    /// Angular rate of the reference, rad/s. Half-way through, the robot is pushed
    /// towards the centre and spun for 1.5 s, to show the re-acquisition.
    pub omega_ref: f64,
}

impl Default for DemoParams {
    fn default() -> Self {
        DemoParams {
            duration: 30.0,
            dt: 0.01,
            d: 0.3,
            rho: 2.5,
            set: SwitchSet::Box,
            radius: 2.0,
            omega_ref: 0.3,
        }
    }
}

/// Builds the synthetic scene (see the module docs). Its `predicted` path is N's
/// path under continuous control (3.1) everywhere, for comparison.
pub fn demo_scene(params: &DemoParams) -> SceneInput {
    let mut scene = simulate(params, false);
    let continuous = simulate(params, true);
    scene.predicted = Some(PredictedPath::Points(
        continuous.samples.iter().map(|s| s.n).collect(),
    ));
    scene
}

fn simulate(params: &DemoParams, continuous: bool) -> SceneInput {
    let DemoParams {
        duration,
        dt,
        d,
        rho,
        set,
        radius,
        omega_ref,
    } = *params;
    let (k1, k2) = (0.6, 0.6);
    let (period, on_width) = (1.0, 0.5);
    let reference = |t: f64| {
        let a = omega_ref * t;
        (
            [radius * a.cos(), radius * a.sin()],
            [-radius * omega_ref * a.sin(), radius * omega_ref * a.cos()],
        )
    };
    let (mut m, mut theta) = ([-0.6, -1.2], 0.6f64);
    let steps = (duration / dt).round() as usize;
    let mut samples = Vec::with_capacity(steps + 1);
    let mut last_switch = f64::NEG_INFINITY;
    let mut was_inside = None;
    for j in 0..=steps {
        let t = j as f64 * dt;
        let (p, p_dot) = reference(t);
        let n = [m[0] + d * theta.cos(), m[1] + d * theta.sin()];
        let (c, s) = (theta.cos(), theta.sin());
        let (dx, dy) = (p[0] - n[0], p[1] - n[1]);
        let e = [c * dx + s * dy, -s * dx + c * dy];
        let h1 = p_dot[0] * c + p_dot[1] * s;
        let h2 = -p_dot[0] * s + p_dot[1] * c;
        let inside = set.contains(e, rho);
        if was_inside.is_some_and(|w| w != inside) {
            last_switch = t;
        }
        was_inside = Some(inside);
        let phase = t.rem_euclid(period);
        let (v, w, mode) = if inside || continuous {
            (
                k1 * e[0] + h1,
                k2 * e[1] * d.signum() + h2 / d,
                Mode::Inside,
            )
        } else if phase < on_width {
            let (k1p, k2p) = (k1 / on_width, k2 / on_width);
            (k1p * e[0] + h1, k2p * e[1] * d.signum() + h2 / d, Mode::On)
        } else {
            (0.0, 0.0, Mode::Off)
        };
        let mode = if t - last_switch < 0.25 && t > 0.25 {
            Mode::Sliding
        } else {
            mode
        };
        samples.push(TrailSample {
            t,
            m,
            theta,
            n,
            p,
            e,
            mode,
        });
        // A push half-way through (1.5 s of drift towards the centre, plus a
        // spin): the robot must re-acquire the reference.
        let push = (0.5 * duration..0.5 * duration + 1.5).contains(&t);
        let drift = if push {
            [-0.5 * m[0], -0.5 * m[1]]
        } else {
            [0.0, 0.0]
        };
        m = [
            m[0] + dt * (v * c + drift[0]),
            m[1] + dt * (v * s + drift[1]),
        ];
        theta += dt * (w + if push { 0.8 } else { 0.0 });
    }
    let reference_path = (0..=256)
        .map(|j| {
            let a = j as f64 / 256.0 * std::f64::consts::TAU;
            [radius * a.cos(), radius * a.sin()]
        })
        .collect();
    SceneInput {
        samples,
        reference_path,
        predicted: None,
        predicted_label: None,
        d,
        rho,
        set,
        robot_width: None,
        extra_paths: Vec::new(),
        title: Some("synthetic demo: circle, intermittent control".into()),
        update_markers: Vec::new(),
    }
}
