//! The paper's model: the unicycle (2.1), the tracked point N, the body-frame
//! errors (2.4) and the control laws (3.1)–(3.2).

use glam::DVec2;

use super::reference::Reference;
use super::robot::{Actuators, Digital, Disturbance};
use super::schedule::Schedule;

/// Pose of the robot: the axle centre M and the heading θ (unwrapped, rad).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// Axle centre M in the world frame (m).
    pub m: DVec2,
    /// Heading θ (rad), continuous: never folded into (−π, π].
    pub theta: f64,
}

/// The robot: the offset `d` of N ahead of M and the initial pose.
#[derive(Clone, Debug, PartialEq)]
pub struct Robot {
    /// Distance d ≠ 0 of N ahead of M along the body x axis (negative: behind).
    pub d: f64,
    /// Initial pose M(0), θ(0).
    pub initial: Pose,
    /// Drawn chassis width (m); `None`: |d|, as the renderer always did.
    pub width: Option<f64>,
}

impl Robot {
    /// The chassis width to draw (m): `width`, or |d| when not given.
    pub fn drawn_width(&self) -> f64 {
        self.width.unwrap_or(self.d.abs())
    }
}

/// Which law is applied where.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ControllerKind {
    /// The paper's scheme: (3.1) inside the switching set, (3.2) outside.
    Intermittent,
    /// Baseline: (3.1) everywhere, for comparison.
    Continuous,
}

/// The law applied while the error is in the switching set.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum InsideLaw {
    /// (3.1), continuously: the paper's law (scenario value `continuous`).
    #[default]
    Continuous,
    /// (3.2)'s windows inside the set too: gains k/Δ_k on [kT, kT + Δ_k),
    /// zero input for the rest of each period (`intermittent`). The error
    /// then converges to a bound, not to 0; Theorem 1 does not cover it.
    Intermittent,
}

/// The set whose membership selects between (3.1) and (3.2).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SwitchingSet {
    /// The paper's Ω_ρ = {ρ|ẽx| ≤ 1, ρ|ẽy| ≤ 1}.
    Box,
    /// The disc |ẽ| ≤ 1/ρ inscribed in the box: the sublevel set
    /// V ≤ 1/(2ρ²) that the proof of Theorem 1 actually reaches, and which
    /// (3.1) keeps invariant for the ideal robot (a disturbance or a
    /// saturated input can push the error out through the circle, where it
    /// then slides while (3.2) pushes it back).
    Disc,
}

/// Controller gains, ρ and the structure of the law.
#[derive(Clone, Debug, PartialEq)]
pub struct Controller {
    /// Intermittent (paper) or continuous (baseline).
    pub kind: ControllerKind,
    /// k1 > 0, the gain on ẽx.
    pub k1: f64,
    /// k2 > 0, the gain on ẽy.
    pub k2: f64,
    /// ρ > 0: the switching set has half-side (or radius) 1/ρ.
    pub rho: f64,
    /// Box (paper) or disc.
    pub set: SwitchingSet,
    /// The law inside the set: (3.1) (the paper) or (3.2)'s windows.
    pub inside: InsideLaw,
}

/// A complete closed-loop problem: robot, reference, controller and schedule.
#[derive(Clone, Debug, PartialEq)]
pub struct Problem {
    /// The robot and its initial pose.
    pub robot: Robot,
    /// The reference trajectory of P.
    pub reference: Reference,
    /// The control law.
    pub controller: Controller,
    /// The intermittent schedule (ignored by the continuous baseline).
    pub schedule: Schedule,
    /// Actuator limits and gains; `None`: the ideal robot.
    pub actuators: Option<Actuators>,
    /// An unknown disturbance; `None`: none.
    pub disturbance: Option<Disturbance>,
    /// A sampled-data controller; `None`: continuous time.
    pub digital: Option<Digital>,
}

/// The control mode, as written to the `mode` column.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Mode {
    /// Error in the switching set: continuous law (3.1). For the continuous
    /// baseline, (3.1) with the error in the set.
    Inside,
    /// Outside the set, control interval [kT, kT+Δ_k): gains k/Δ_k. For the
    /// continuous baseline, (3.1) with the error outside the set.
    On,
    /// Outside the set, rest interval [kT+Δ_k, (k+1)T): v = ω = 0. Under
    /// [`InsideLaw::Intermittent`] every rest, inside the set too (where
    /// `Inside` then labels the control intervals).
    Off,
    /// On the boundary of the box, sliding along a face (Filippov solution).
    Sliding,
}

impl Mode {
    /// All modes, in display order.
    pub const ALL: [Mode; 4] = [Mode::Inside, Mode::On, Mode::Off, Mode::Sliding];

    /// The CSV name: `inside`, `on`, `off` or `sliding`.
    pub fn as_str(self) -> &'static str {
        match self {
            Mode::Inside => "inside",
            Mode::On => "on",
            Mode::Off => "off",
            Mode::Sliding => "sliding",
        }
    }

    /// Index into [`Mode::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }
}

impl std::fmt::Display for Mode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Kinematic quantities at one instant, derived from the pose and P(t).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Kinematics {
    /// Unit heading i_M = (cos θ, sin θ).
    pub heading: DVec2,
    /// The tracked point N = M + d·i_M.
    pub n: DVec2,
    /// The reference point P(t).
    pub p: DVec2,
    /// Body-frame error ẽ = R(θ)ᵀ (P − N): (ẽx, ẽy).
    pub e: DVec2,
    /// Feed-forward h = R(θ)ᵀ Ṗ: (h1, h2).
    pub h: DVec2,
}

impl Kinematics {
    /// Evaluates N, P, ẽ and h for pose (m, θ) at time t.
    pub fn new(reference: &Reference, d: f64, t: f64, m: DVec2, theta: f64) -> Self {
        let (sin, cos) = theta.sin_cos();
        Kinematics::with_heading(reference, d, t, m, DVec2::new(cos, sin))
    }

    /// As [`Kinematics::new`], with the unit heading (cos θ, sin θ) given
    /// instead of θ (a caller that has it saves a `sin_cos`).
    pub fn with_heading(reference: &Reference, d: f64, t: f64, m: DVec2, heading: DVec2) -> Self {
        let (cos, sin) = (heading.x, heading.y);
        let n = m + heading * d;
        let (p, p_dot) = reference.position_velocity(t);
        // body_from_world rotates by −θ.
        let body_from_world = |w: DVec2| DVec2::new(cos * w.x + sin * w.y, -sin * w.x + cos * w.y);
        Kinematics {
            heading,
            n,
            p,
            e: body_from_world(p - n),
            h: body_from_world(p_dot),
        }
    }

    /// V = ½ |ẽ|².
    pub fn lyapunov(&self) -> f64 {
        0.5 * self.e.length_squared()
    }
}

/// An input (v, ω).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Input {
    /// Forward speed v (m/s).
    pub v: f64,
    /// Angular rate ω (rad/s).
    pub omega: f64,
}

impl Input {
    /// The zero input of the rest intervals.
    pub const ZERO: Input = Input { v: 0.0, omega: 0.0 };

    /// The paper's law with gains (a, b): v = a ẽx + h1, ω = b ẽy sign(d) + h2/d.
    /// (3.1) is `gain_law(k1, k2, ..)`, the active part of (3.2) is
    /// `gain_law(k1/Δ_k, k2/Δ_k, ..)`.
    pub fn gain_law(a: f64, b: f64, d: f64, kin: &Kinematics) -> Input {
        Input {
            v: a * kin.e.x + kin.h.x,
            omega: b * kin.e.y * d.signum() + kin.h.y / d,
        }
    }

    /// Convex combination α·self + (1 − α)·other.
    pub fn blend(self, other: Input, alpha: f64) -> Input {
        Input {
            v: alpha * self.v + (1.0 - alpha) * other.v,
            omega: alpha * self.omega + (1.0 - alpha) * other.omega,
        }
    }
}

/// The error dynamics (2.4): ė for input u at the given kinematics.
pub fn error_rate(d: f64, kin: &Kinematics, u: Input) -> DVec2 {
    DVec2::new(
        -u.v + u.omega * kin.e.y + kin.h.x,
        -(d + kin.e.x) * u.omega + kin.h.y,
    )
}

impl SwitchingSet {
    /// The signed membership function g = ρ·‖ẽ‖ − 1 (∞-norm for the box,
    /// 2-norm for the disc): g ≤ 0 exactly when ẽ is in the set.
    pub fn g(self, rho: f64, e: DVec2) -> f64 {
        match self {
            SwitchingSet::Box => rho * e.x.abs().max(e.y.abs()) - 1.0,
            SwitchingSet::Disc => rho * e.length() - 1.0,
        }
    }

    /// The name used in scenario files: `box` or `disc`.
    pub fn as_str(self) -> &'static str {
        match self {
            SwitchingSet::Box => "box",
            SwitchingSet::Disc => "disc",
        }
    }
}

impl Problem {
    /// The same problem with the digital controller's noise seed replaced
    /// (a Monte Carlo run); unchanged when there is no digital controller.
    pub fn with_noise_seed(&self, seed: u64) -> Problem {
        let mut p = self.clone();
        if let Some(d) = &mut p.digital {
            d.seed = seed;
        }
        p
    }

    /// The initial body-frame error ẽ(0).
    pub fn initial_error(&self) -> DVec2 {
        let pose = self.robot.initial;
        Kinematics::new(&self.reference, self.robot.d, 0.0, pose.m, pose.theta).e
    }
}

#[cfg(test)]
mod tests {
    use super::Mode;

    /// A mode prints as its `mode` column name.
    #[test]
    fn a_mode_displays_as_its_column_name() {
        for (mode, name) in [
            (Mode::Inside, "inside"),
            (Mode::On, "on"),
            (Mode::Off, "off"),
            (Mode::Sliding, "sliding"),
        ] {
            assert_eq!(mode.as_str(), name);
            assert_eq!(mode.to_string(), name);
        }
    }
}
