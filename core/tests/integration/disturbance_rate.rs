//! Sliding under a disturbance: the Filippov blend must use the error rate
//! of (2.4) with the world-frame drift rotated into the body frame.
//!
//! Checked independently of the simulator's own rate: at every sample on a
//! face of the box, the error rate computed here by hand from the sample's
//! pose, reference and executed input (plus the drift) has no normal
//! component, and its tangential component agrees with central differences
//! of the sampled error. Every sample's input is its mode's law (for
//! sliding, a point between the two laws), and no mode lasts zero time.
//!
//! The disc too: without a disturbance (3.1) keeps it invariant, but a drift
//! or a turn can push the error out through the circle while (3.2) pushes it
//! back, and then the error slides on the circle (the same checks, with the
//! circle's normal ẽ/|ẽ|, and both laws' rates by hand across it).

use intertrack_core::scenario::Scenario;
use intertrack_core::sim::{simulate, Mode, Run, SwitchingSet};

const D: f64 = 0.2;
const RHO: f64 = 9.8;
const DT: f64 = 0.001;
const PERIOD: f64 = 0.1;
const K1: f64 = 0.2;
const K2: f64 = 1.0;
const WIDTH: f64 = 0.07;

/// (vx, vy, omega, vx_amp, vy_amp, frequency)
type Drift = [f64; 6];

/// `sliding.toml` with the drift, over 6 s sampled every 1 ms, then the
/// `extra` settings (which override those two).
fn sliding_with(drift: Drift, extra: &[&str]) -> Run {
    let keys = ["vx", "vy", "omega", "vx_amp", "vy_amp", "frequency"];
    let sets: Vec<String> = keys
        .iter()
        .zip(drift)
        .map(|(k, v)| format!("disturbance.{k}={v}"))
        .chain(["t_end=6", "sample_dt=0.001"].map(String::from))
        .chain(extra.iter().map(|e| e.to_string()))
        .collect();
    let path = crate::repo().join("assets/scenarios/sliding.toml");
    let s = Scenario::load(&path, &sets).unwrap();
    assert_eq!(s.problem.robot.d, D);
    assert_eq!(s.problem.controller.rho, RHO);
    assert_eq!((s.problem.controller.k1, s.problem.controller.k2), (K1, K2));
    assert_eq!(s.problem.schedule.width(0), WIDTH);
    simulate(&s.problem, &s.options).unwrap()
}

/// ė of (2.4) at a sample, by hand: ẽ = R(θ)ᵀ(P − N) with ṗ of the paper's
/// reference p(t) = (0.1 − 0.1 cos t, 0.1 sin t), the executed (v, ω), the
/// drift's turn rate added to ω and its velocity rotated into the body frame.
fn error_rate_by_hand(t: f64, theta: f64, e: [f64; 2], v: f64, w: f64, drift: Drift) -> [f64; 2] {
    let [vx, vy, om, ax, ay, f] = drift;
    let s = if f == 0.0 {
        0.0
    } else {
        (std::f64::consts::TAU * f * t).sin()
    };
    let (dx, dy) = (vx + ax * s, vy + ay * s);
    let (pdx, pdy) = (0.1 * t.sin(), 0.1 * t.cos());
    let (sn, cs) = theta.sin_cos();
    let (h1, h2) = (cs * pdx + sn * pdy, -sn * pdx + cs * pdy);
    let (bx, by) = (cs * dx + sn * dy, -sn * dx + cs * dy);
    let turn = w + om;
    [-v + turn * e[1] + h1 - bx, -(D + e[0]) * turn + h2 - by]
}

/// The body-frame error from the sample's points, not its `e` field.
fn error_of(s: &intertrack_core::sim::Sample) -> [f64; 2] {
    let (sn, cs) = s.theta.sin_cos();
    let (ex, ey) = (s.p.x - s.n.x, s.p.y - s.n.y);
    [cs * ex + sn * ey, -sn * ex + cs * ey]
}

/// How far the executed (v, ω) of a sample not sliding lies from its mode's
/// law: (3.1) inside, gains k/Δ on, none off (0 within 1e-9 s of a switch).
fn off_the_law(s: &intertrack_core::sim::Sample) -> f64 {
    let phase = s.t - (s.t / PERIOD).floor() * PERIOD;
    if [0.0, WIDTH, PERIOD]
        .iter()
        .any(|&p| (phase - p).abs() < 1e-9)
    {
        return 0.0;
    }
    let e = error_of(s);
    let (pdx, pdy) = (0.1 * s.t.sin(), 0.1 * s.t.cos());
    let (sn, cs) = s.theta.sin_cos();
    let (h1, h2) = (cs * pdx + sn * pdy, -sn * pdx + cs * pdy);
    let law = |a: f64, b: f64| (a * e[0] + h1, b * e[1] + h2 / D);
    let (v, w) = match s.mode {
        Mode::Inside => law(K1, K2),
        Mode::On => {
            assert!(phase < WIDTH, "t={}: on in a rest interval", s.t);
            law(K1 / WIDTH, K2 / WIDTH)
        }
        Mode::Off => {
            assert!(phase > WIDTH, "t={}: off in a control interval", s.t);
            (0.0, 0.0)
        }
        Mode::Sliding => unreachable!(),
    };
    (s.input.v - v).abs().max((s.input.omega - w).abs())
}

/// The inside law (3.1) and the outside law of the phase at t (gains k/Δ on
/// [kT, kT + Δ), no input on [kT + Δ, (k+1)T)), as (v, ω) each; None where t
/// is within 1e-9 s of a switch.
fn laws_at(t: f64, theta: f64, e: [f64; 2]) -> Option<((f64, f64), (f64, f64))> {
    let phase = t - (t / PERIOD).floor() * PERIOD;
    if [0.0, WIDTH, PERIOD]
        .iter()
        .any(|&s| (phase - s).abs() < 1e-9)
    {
        return None;
    }
    let (pdx, pdy) = (0.1 * t.sin(), 0.1 * t.cos());
    let (sn, cs) = theta.sin_cos();
    let (h1, h2) = (cs * pdx + sn * pdy, -sn * pdx + cs * pdy);
    let law = |a: f64, b: f64| (a * e[0] + h1, b * e[1] + h2 / D);
    let u_out = if phase < WIDTH {
        law(K1 / WIDTH, K2 / WIDTH)
    } else {
        (0.0, 0.0)
    };
    Some((law(K1, K2), u_out))
}

/// How far the executed (v, ω) lies from the segment between the inside law
/// (3.1) and the outside law of the phase at t (0 where t is within 1e-9 s
/// of a switch).
fn off_the_blend(t: f64, theta: f64, e: [f64; 2], v: f64, w: f64) -> f64 {
    let Some((u_in, u_out)) = laws_at(t, theta, e) else {
        return 0.0;
    };
    // α from v, then ω must follow (the two laws differ in v here).
    let alpha = (v - u_in.0) / (u_out.0 - u_in.0);
    let w_blend = u_in.1 + alpha * (u_out.1 - u_in.1);
    (w - w_blend).abs().max((-alpha).max(alpha - 1.0).max(0.0))
}

/// Whether kT or kT + Δ (T = 0.1 s, Δ = 0.07 s in sliding.toml) lies within
/// one sample of t: the outside law jumps there, and ė with it.
fn near_a_switching_instant(t: f64) -> bool {
    let phase = t - (t / PERIOD).floor() * PERIOD;
    [0.0, WIDTH, PERIOD]
        .iter()
        .any(|&s| (phase - s).abs() <= DT * 1.001)
}

/// Largest |normal rate| and |tangential rate − central difference| over the
/// sliding samples, the largest distance of any sample's input from its
/// mode's law (for sliding, the segment of the two laws' inputs), and how
/// many samples slid on an x-face and a y-face.
fn check(drift: Drift) -> (f64, f64, f64, [usize; 2]) {
    let run = sliding_with(drift, &["set=box"]);
    no_mode_lasts_zero_time(&run, drift);
    let samples = &run.samples;
    let (mut normal, mut tangential, mut blend, mut law, mut count) =
        (0.0f64, 0.0f64, 0.0f64, 0.0f64, [0; 2]);
    for i in 1..samples.len() - 1 {
        let s = &samples[i];
        if s.mode != Mode::Sliding {
            law = law.max(off_the_law(s));
            continue;
        }
        assert!((s.t - i as f64 * DT).abs() < 1e-12);
        let e = error_of(s);
        let axis = if (RHO * e[0].abs() - 1.0).abs() < 1e-9 {
            0
        } else {
            assert!(
                (RHO * e[1].abs() - 1.0).abs() < 1e-9,
                "t={}: e={e:?} off the faces",
                s.t
            );
            1
        };
        count[axis] += 1;
        blend = blend.max(off_the_blend(s.t, s.theta, e, s.input.v, s.input.omega));
        let rate = error_rate_by_hand(s.t, s.theta, e, s.input.v, s.input.omega, drift);
        normal = normal.max(rate[axis].abs());
        let (a, b) = (error_of(&samples[i - 1]), error_of(&samples[i + 1]));
        let same_face = |e: [f64; 2]| (RHO * e[axis].abs() - 1.0).abs() < 1e-9;
        if samples[i - 1].mode == Mode::Sliding
            && samples[i + 1].mode == Mode::Sliding
            && same_face(a)
            && same_face(b)
            && !near_a_switching_instant(s.t)
        {
            let other = 1 - axis;
            let fd = (b[other] - a[other]) / (2.0 * DT);
            tangential = tangential.max((fd - rate[other]).abs());
        }
    }
    (normal, tangential, blend.max(law), count)
}

/// No mode is visited for zero time: at a switching instant met while
/// sliding, a face that stays attractive keeps the state sliding.
fn no_mode_lasts_zero_time(run: &Run, drift: Drift) {
    for w in run.transitions.windows(2) {
        assert!(
            w[1].t - w[0].t > 1e-9,
            "drift {drift:?}: {:?} → {:?} → {:?} at t = {}",
            w[0].from,
            w[0].to,
            w[1].to,
            w[0].t
        );
    }
}

fn assert_slides_with_the_rotated_drift(drift: Drift) {
    let (normal, tangential, blend, count) = check(drift);
    eprintln!("drift {drift:?}: {count:?} sliding samples (x-, y-face), |normal rate| ≤ {normal:.2e}, |tangential − FD| ≤ {tangential:.2e}, input off its law ≤ {blend:.2e}");
    // Both kinds of face: the normal rate of an x-face reads the body x
    // component of the drift, that of a y-face its body y component.
    assert!(
        count.iter().all(|&c| c >= 100),
        "drift {drift:?}: only {count:?} sliding samples (x-, y-face)"
    );
    assert!(
        blend < 1e-9,
        "drift {drift:?}: input {blend:e} off its mode's law"
    );
    assert!(
        normal < 1e-9,
        "drift {drift:?}: normal rate {normal:e} on the face"
    );
    assert!(
        tangential < 1e-5,
        "drift {drift:?}: tangential rate off by {tangential:e}"
    );
}

#[test]
fn sliding_under_a_constant_drift_stays_on_the_face_with_the_rotated_drift() {
    assert_slides_with_the_rotated_drift([-0.02, 0.01, 0.01, 0.0, 0.0, 0.0]);
}

#[test]
fn sliding_under_a_sinusoidal_drift_stays_on_the_face_with_the_rotated_drift() {
    assert_slides_with_the_rotated_drift([0.0, 0.0, 0.0, -0.03, 0.015, 0.1]);
}

/// ẽ·ė/|ẽ|: the rate along the circle's outward normal.
fn radial(e: [f64; 2], rate: [f64; 2]) -> f64 {
    (e[0] * rate[0] + e[1] * rate[1]) / e[0].hypot(e[1])
}

/// On the disc: every sliding sample lies on the circle ρ|ẽ| = 1, its input
/// on the segment between the two laws, its error rate (by hand) tangent to
/// the circle and equal to central differences of the sampled error; there
/// (3.1) points out of the disc and (3.2) into it, by hand (Filippov's
/// condition). Returns the number of sliding samples.
fn assert_slides_on_the_circle(drift: Drift) -> usize {
    let run = sliding_with(drift, &["set=disc"]);
    no_mode_lasts_zero_time(&run, drift);
    assert!(
        run.metrics.first_entry.is_some(),
        "drift {drift:?}: never in the disc"
    );
    let samples = &run.samples;
    let (mut on_circle, mut normal, mut tangential, mut blend, mut law) =
        (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let (mut push_in, mut push_out) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut count = 0;
    for i in 1..samples.len() - 1 {
        let s = &samples[i];
        if s.mode != Mode::Sliding {
            law = law.max(off_the_law(s));
            continue;
        }
        count += 1;
        let e = error_of(s);
        on_circle = on_circle.max((RHO * e[0].hypot(e[1]) - 1.0).abs());
        blend = blend.max(off_the_blend(s.t, s.theta, e, s.input.v, s.input.omega));
        let rate = error_rate_by_hand(s.t, s.theta, e, s.input.v, s.input.omega, drift);
        normal = normal.max(radial(e, rate).abs());
        if let Some((u_in, u_out)) = laws_at(s.t, s.theta, e) {
            let rate_in = error_rate_by_hand(s.t, s.theta, e, u_in.0, u_in.1, drift);
            let rate_out = error_rate_by_hand(s.t, s.theta, e, u_out.0, u_out.1, drift);
            push_in = push_in.min(radial(e, rate_in));
            push_out = push_out.max(radial(e, rate_out));
        }
        if samples[i - 1].mode == Mode::Sliding
            && samples[i + 1].mode == Mode::Sliding
            && !near_a_switching_instant(s.t)
        {
            let (a, b) = (error_of(&samples[i - 1]), error_of(&samples[i + 1]));
            for c in 0..2 {
                let fd = (b[c] - a[c]) / (2.0 * DT);
                tangential = tangential.max((fd - rate[c]).abs());
            }
        }
    }
    eprintln!("drift {drift:?} on the disc: {count} sliding samples, |ρ|ẽ| − 1| ≤ {on_circle:.2e}, |normal rate| ≤ {normal:.2e}, |rate − FD| ≤ {tangential:.2e}, input off its law ≤ {:.2e}, (3.1) outwards ≥ {push_in:.2e}, (3.2) inwards ≤ {push_out:.2e}", blend.max(law));
    assert!(
        count >= 100,
        "drift {drift:?}: only {count} sliding samples on the circle"
    );
    assert!(
        on_circle < 1e-9,
        "drift {drift:?}: {on_circle:e} off the circle"
    );
    assert!(
        blend.max(law) < 1e-9,
        "drift {drift:?}: input {:e} off its mode's law",
        blend.max(law)
    );
    assert!(
        normal < 1e-9,
        "drift {drift:?}: normal rate {normal:e} on the circle"
    );
    assert!(
        tangential < 1e-5,
        "drift {drift:?}: rate off by {tangential:e}"
    );
    assert!(
        push_in > -1e-9 && push_out < 1e-9,
        "drift {drift:?}: not a sliding point: (3.1) {push_in:e}, (3.2) {push_out:e}"
    );
    count
}

#[test]
fn a_drift_past_the_disc_slides_on_its_circle() {
    assert_slides_on_the_circle([0.05, 0.0, 0.0, 0.0, 0.0, 0.0]);
}

#[test]
fn a_turn_disturbance_slides_on_the_circle_of_the_disc() {
    assert_slides_on_the_circle([0.0, 0.0, 0.3, 0.0, 0.0, 0.0]);
}

/// Where the error is put on the circle (entering the sliding mode, and
/// after each step, whose Runge–Kutta error drifts it off by up to 2e-10),
/// it lies in the closed disc to a few ulps: −2e-15 ≤ ρ|ẽ| − 1 ≤ 0 (here
/// −1e-15 at worst: at most one retry 4 ulps further in; eight retries would
/// leave −7e-15). Seen at each transition into sliding (its ẽ is taken
/// after the projection) and at the last sample of runs that end while
/// sliding, one in the middle of each sliding interval (that sample is the
/// state after the last step's projection).
#[test]
fn the_error_is_put_on_the_circle_to_a_few_ulps() {
    let drift = [0.05, 0.0, 0.0, 0.0, 0.0, 0.0];
    let run = sliding_with(drift, &["set=disc"]);
    // The set's own membership function, as the simulator and the samples'
    // `mode` read it (ρ·sqrt(ẽx² + ẽy²) − 1; hypot may differ by an ulp).
    let g = |e: [f64; 2]| SwitchingSet::Disc.g(RHO, glam::DVec2::from(e));
    let in_closed_disc = |what: &str, t: f64, g: f64| {
        assert!(
            (-2e-15..=0.0).contains(&g),
            "{what} at t = {t}: ρ|ẽ| − 1 = {g:e}"
        );
    };
    let mut ends = Vec::new();
    for w in run.transitions.windows(2) {
        if w[0].to == Mode::Sliding {
            in_closed_disc("entering sliding", w[0].t, g(w[0].e.to_array()));
            ends.push(0.5 * (w[0].t + w[1].t));
        }
    }
    assert!(ends.len() >= 10, "{} sliding intervals", ends.len());
    for t_end in ends {
        let horizon = [format!("t_end={t_end:?}"), format!("sample_dt={t_end:?}")];
        let run = sliding_with(drift, &["set=disc", &horizon[0], &horizon[1]]);
        let last = run.samples.last().unwrap();
        assert_eq!((last.t, last.mode), (t_end, Mode::Sliding));
        in_closed_disc("the end of a run", t_end, g(error_of(last)));
    }
}
