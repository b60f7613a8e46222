//! Where the integrator puts a crossing of the switching set's boundary,
//! and what the probes of a step see between crossings.

use intertrack_core::scenario::Scenario;
use intertrack_core::sim::{simulate, Mode, Run};

fn paper(sets: &[&str]) -> Scenario {
    Scenario::shipped("paper", sets).unwrap()
}

/// Asserts that every crossing of `run` lies within `tol` of the boundary
/// (|g(ẽ)| ≤ tol) and returns how many there are.
fn crossings_within(s: &Scenario, run: &Run, tol: f64) -> usize {
    let (rho, set) = (s.problem.controller.rho, s.problem.controller.set);
    let crossings: Vec<_> = run
        .transitions
        .iter()
        .filter(|tr| tr.crosses_boundary())
        .collect();
    for tr in &crossings {
        let g = set.g(rho, tr.e);
        assert!(
            g.abs() <= tol,
            "{:?} -> {:?} at t = {}: g = {g:e}",
            tr.from,
            tr.to,
            tr.t
        );
    }
    crossings.len()
}

/// Runs that cross the boundary of Ωρ (box and disc) several times.
const CROSSING: [&[&str]; 4] = [
    &["theta0=2"],
    &["theta0=2", "set=disc"],
    &["x0=-0.5", "theta0=1"],
    &["theta0=3", "rho=20"],
];

/// Every crossing between inside and outside hands on a state that lies
/// on the boundary to rounding: g(ẽ) = 0, or g(ẽ) = 1e-13 where a step
/// started between 0 and that threshold. The Illinois root on the dense
/// output alone leaves the recomputed state 1e-12–3e-11 away; the Newton
/// iterations on recomputed steps (`refine_event`) bring it to an ulp.
#[test]
fn each_crossing_lies_on_the_boundary_to_rounding() {
    let mut crossings = 0;
    for sets in CROSSING {
        let s = paper(sets);
        let run = simulate(&s.problem, &s.options).unwrap();
        let (rho, set) = (s.problem.controller.rho, s.problem.controller.set);
        for tr in run.transitions.iter().filter(|tr| tr.crosses_boundary()) {
            crossings += 1;
            let g = set.g(rho, tr.e);
            let off = g.abs().min((g - 1e-13).abs());
            assert!(
                off <= 4.0 * f64::EPSILON,
                "{sets:?}: {:?} -> {:?} at t = {}: g = {g:e}",
                tr.from,
                tr.to,
                tr.t
            );
        }
    }
    assert!(crossings >= 6, "only {crossings} crossings");
}

/// The peak inputs are the largest |v| and |ω| the run applied: every step's
/// probes count, not only those of a piece's first step. The peak is taken
/// over the probe points of the steps and the samples over their own grid
/// (every 10 ms): either may miss the true maximum between its points, by
/// 4e-6 of it here, so they agree to 1e-4.
#[test]
fn the_peak_inputs_are_those_of_the_whole_run() {
    for sets in [
        &[][..],
        &["theta0=2"],
        &["controller.kind=continuous", "theta0=2"],
        &["x0=-0.5", "theta0=1"],
    ] {
        let s = paper(sets);
        let run = simulate(&s.problem, &s.options).unwrap();
        let m = &run.metrics;
        let max_v = run
            .samples
            .iter()
            .map(|x| x.input.v.abs())
            .fold(0.0, f64::max);
        let max_w = run
            .samples
            .iter()
            .map(|x| x.input.omega.abs())
            .fold(0.0, f64::max);
        for (name, peak, seen) in [("v", m.peak_v, max_v), ("ω", m.peak_omega, max_w)] {
            assert!(seen > 0.0, "{sets:?}: no {name}");
            assert!(
                peak >= seen * (1.0 - 1e-4),
                "{sets:?}: peak {name} {peak} below a sample's {seen}"
            );
            assert!(
                peak <= seen * (1.0 + 1e-4),
                "{sets:?}: peak {name} {peak}, samples reach only {seen}"
            );
        }
    }
}

/// A schedule with a 1e-11 s period switches 200 times in 1e-9 s by itself:
/// the Zeno guard (more than 64 changes within its window) must not take
/// that for Zeno behaviour. Weak gains keep the error outside Ωρ throughout.
#[test]
fn a_fast_schedule_is_not_zeno_behaviour() {
    let s = paper(&[
        "period=1e-11",
        "width=7e-12",
        "t_end=1e-8",
        "sample_dt=1e-9",
        "x0=-2",
        "k1=1e-6",
        "k2=1e-6",
    ]);
    let run = simulate(&s.problem, &s.options).unwrap();
    // Two switching instants a period, 1000 periods; never inside.
    assert!(run.metrics.switches >= 1990, "{}", run.metrics.switches);
    assert_eq!(run.metrics.first_entry, None);
}

/// Modes are right-continuous (README, choice 5): at t = kT the control is
/// on, at kT + Δ off, for the last sample too when t_end is such an instant
/// (0.2 = 2·0.1 in binary; 0.3 is not 3·0.1 and would end just before it).
#[test]
fn the_last_sample_at_a_switching_instant_has_the_mode_after_it() {
    for (t_end, mode) in [("0.2", Mode::On), ("0.17", Mode::Off)] {
        let s = paper(&["theta0=2", &format!("t_end={t_end}")]);
        let run = simulate(&s.problem, &s.options).unwrap();
        // Mid-run, at t = T = 0.1, the sample is on already.
        let at = |t: f64| {
            run.samples
                .iter()
                .find(|x| (x.t - t).abs() < 1e-12)
                .unwrap()
        };
        assert_eq!(at(0.1).mode, Mode::On);
        let last = run.samples.last().unwrap();
        assert_eq!(
            (last.t, last.mode),
            (s.options.t_end, mode),
            "t_end = {t_end}"
        );
        if mode == Mode::On {
            assert!(last.input.v != 0.0, "t_end = {t_end}: {:?}", last.input);
        }
    }
}

/// Sliding on a face of the box ends where the state reaches a corner: past
/// it the face is no longer part of ∂Ωρ. Found by a random search (one run
/// in 16 000 that slides into a corner, here on ẽx = 1/ρ into ẽy = −1/ρ at
/// t ≈ 4.276 s, with the schedule on and a turn disturbance). Every sliding
/// sample stays in the box, and the exit is at the corner.
#[test]
fn sliding_into_a_corner_leaves_the_face_there() {
    let s = paper(&[
        "theta0=0.9115020358058932",
        "t_end=6",
        "sample_dt=0.001",
        "x0=-0.0869767102342971",
        "y0=0.45849452891322817",
        "k1=0.13700827012742672",
        "k2=0.560647120675724",
        "rho=17.449708275159644",
        "disturbance.omega=0.1",
    ]);
    let run = simulate(&s.problem, &s.options).unwrap();
    let rho = s.problem.controller.rho;
    let at_corner = |e: glam::DVec2| {
        (rho * e.x.abs() - 1.0).abs() < 1e-9 && (rho * e.y.abs() - 1.0).abs() < 1e-9
    };
    let exits: Vec<_> = run
        .transitions
        .iter()
        .filter(|tr| tr.from == Mode::Sliding && at_corner(tr.e))
        .collect();
    let last = run.transitions.last();
    assert_eq!(
        exits.len(),
        1,
        "exits at a corner: {exits:?}; last change {last:?}"
    );
    assert!((exits[0].t - 4.276415).abs() < 1e-5, "{:?}", exits[0]);
    let sliding = run.samples.iter().filter(|p| p.mode == Mode::Sliding);
    let mut count = 0;
    for p in sliding {
        count += 1;
        let g = rho * p.e.x.abs().max(p.e.y.abs()) - 1.0;
        assert!(g <= 1e-9, "t = {}: sliding outside the box, g = {g:e}", p.t);
    }
    assert!(count > 100, "{count} sliding samples");
}

/// Two event functions that fire within one probe sub-interval of a step
/// are handled in time order. With θ(0) = 3 and the continuous law, |v| and
/// |ω| both grow over the first 1.27 s, so an unlimited run gives limits
/// that v and ω first reach 1e-4 s apart (v first, then ω first): the
/// limited run is the unlimited one up to the earlier instant, where its
/// limit must start biting. Taking the later root first would let that
/// input run past its limit for 1e-4 s (by 5e-5 of it at t = 0.3 s).
#[test]
fn two_limits_reached_1e_4_s_apart_bite_in_time_order() {
    let free = paper(&[
        "controller=continuous",
        "theta0=3",
        "t_end=1.2",
        "sample_dt=1e-4",
    ]);
    let unlimited = simulate(&free.problem, &free.options).unwrap();
    let at = |t: f64| {
        let i = (t / 1e-4).round() as usize;
        let s = &unlimited.samples[i];
        assert!((s.t - t).abs() < 1e-12);
        s.input
    };
    let mut cases = 0;
    for t1 in [0.3, 0.5, 0.7, 0.9] {
        for (t_v, t_omega) in [(t1, t1 + 1e-4), (t1 + 1e-4, t1)] {
            let (v_limit, omega_limit) = (at(t_v).v.abs(), at(t_omega).omega.abs());
            let sets = [
                "controller=continuous".to_string(),
                "theta0=3".into(),
                "t_end=1.2".into(),
                format!("actuators.v_limit={v_limit:?}"),
                format!("actuators.omega_limit={omega_limit:?}"),
            ];
            let sets: Vec<&str> = sets.iter().map(String::as_str).collect();
            let s = paper(&sets);
            let run = simulate(&s.problem, &s.options).unwrap();
            let m = &run.metrics;
            // The step that ends where a limit starts biting ends on the
            // crossing to rounding (its last input may be an ulp over).
            let over = |peak: f64, limit: f64| peak > limit * (1.0 + 1e-12);
            assert!(
                !over(m.peak_v, v_limit) && !over(m.peak_omega, omega_limit),
                "limits reached at {t_v} and {t_omega} s: peak v {} (limit {v_limit}), peak ω {} (limit {omega_limit})",
                m.peak_v,
                m.peak_omega
            );
            // Saturated from the earlier instant on (both keep biting).
            let first = t_v.min(t_omega);
            assert!(
                (m.time_saturated - (1.2 - first)).abs() < 1e-9,
                "saturated for {} s, from {first} s",
                m.time_saturated
            );
            cases += 1;
        }
    }
    assert_eq!(cases, 8);
}

/// A located crossing costs two recomputed steps: one to the Illinois
/// root on the dense output, and one Newton correction, after which the
/// next correction is zero here (it would not move the time) and is not
/// taken. The cost is read off the solver's counters (`evaluations` counts
/// every evaluation of the field): a Dormand–Prince step evaluates the
/// field 6 times (its 7th stage is the next step's first), each mode change
/// once, and the start twice (the first derivative, and the trial step of
/// the initial step size); what is left is the event location's, 6 per
/// recomputed step. It pins a cost, so a cheaper locator would change it
/// on purpose; a dearer one fails it.
#[test]
fn a_crossing_is_located_with_one_newton_correction() {
    // Runs with one located crossing and no sliding.
    for sets in [&["theta0=2", "set=disc"][..], &["x0=-0.5", "theta0=1"]] {
        let s = paper(sets);
        let run = simulate(&s.problem, &s.options).unwrap();
        let st = run.stats;
        assert_eq!(st.events, 1, "{sets:?}");
        assert_eq!(run.metrics.time_in_mode[Mode::Sliding.index()], 0.0);
        let stepping = 6 * (st.accepted + st.rejected) + run.transitions.len() as u64 + 2;
        let locating = st.evaluations - stepping;
        assert_eq!(locating, 2 * 6, "{sets:?}: {st:?}");
    }
}

/// An event at the start of a step that changes nothing (the boundary's
/// verdict is the regime already in force) is stepped past: the next step
/// is taken without probing, or the same event would fire again at the
/// same instant for ever. The soak's case 6612 (seed 2: the disc, clipped
/// actuators, a disturbance, a random schedule with 3–6 s on phases) meets
/// 20 such events before t = 13.5 s (counted with a temporary print); a
/// loop that probes again stalls at t = 12.945 s.
#[test]
fn a_no_op_event_at_a_step_start_is_stepped_past() {
    let sets = [
        "k1=178.96482927768486",
        "k2=661.5567693315875",
        "rho=6.091472517209775",
        "d=5.78155402653292",
        "x0=3.0589176618256193",
        "y0=-9.322871661951202",
        "theta0=-7.857801147101691",
        "t_end=13.5",
        "sample_dt=0.017568129152555404",
        "set=disc",
        "controller=intermittent",
        "period=8.626017474395415",
        "schedule=random",
        "schedule.width_min=3.1053539162889754",
        "schedule.width_max=6.033014359735823",
        "seed=366",
        "reference=figure-eight",
        "reference.half_width=3.1109693034184436",
        "reference.height=0.9188200166496793",
        "reference.rate=9.0145900754577",
        "actuators.v_limit=1.9765808687116622",
        "actuators.omega_limit=16.166315591949417",
        "actuators.saturation=clip",
        "actuators.v_gain=1.1538390433382772",
        "actuators.omega_gain=1.4276059337679587",
        "disturbance.vx=0.11888360900512773",
        "disturbance.vy=0.23144112606522982",
        "disturbance.omega=-0.34809918396630457",
        "disturbance.vx_amp=0.2013606894891627",
        "disturbance.vy_amp=0.4875903308239331",
        "disturbance.frequency=4.803593216621973",
    ];
    let s = paper(&sets);
    let run = simulate(&s.problem, &s.options).unwrap_or_else(|e| panic!("{e}"));
    let last = run.samples.last().unwrap();
    assert!(s.options.t_end - last.t < s.options.sample_dt, "{}", last.t);
    assert!(run.stats.events > 200, "{:?}", run.stats);
}

/// The soak's case 6247 (seed 2: the disc, a drifting and turning
/// disturbance, a 1.3 ms period with 0.93 ms on phases, far from the
/// reference) enters Ωρ many times at a state just past the 1e-13
/// threshold of the inside regime's event, which then fires at once at the
/// next step's start and changes nothing. The step after that must still
/// be probed: when it was not, the error left the disc unseen within it
/// (a step in Ωρ is up to 9 ms long here) and the crossing was caught a
/// step late, 28 times, up to g = 1.2e-2 off the circle, with the inside
/// law applied outside Ωρ meanwhile. The rates are fast here (on phases
/// with gains k/Δ ≈ 1075·k): at a crossing |g| is t's own rounding times
/// a rate of up to a few hundred per second (up to 343 ulps of t before
/// 10 s, 119 past 30 s), so every crossing lies within 1e-12 of the circle
/// (worst 8.4e-13, past 32 s).
#[test]
fn a_no_op_at_a_step_start_leaves_the_next_step_probed() {
    let sets = [
        "k1=0.06477279103948201",
        "k2=0.3160708487812595",
        "rho=28.709446883557852",
        "d=0.2684405904310804",
        "x0=6.704231144875649",
        "y0=-3.9857724706897457",
        "theta0=-8.55808121286402",
        "t_end=48.671785714837974",
        "sample_dt=0.40705487228842013",
        "set=disc",
        "controller=intermittent",
        "period=0.0013120881030027564",
        "width=0.000930394565502009",
        "reference=circle",
        "reference.radius=6.330672285646257",
        "reference.rate=0.44514024365465243",
        "reference.center=[1.2952297407853628,3.4031110026147395]",
        "disturbance.vx=-0.24540094451575312",
        "disturbance.vy=-0.28478736756545997",
        "disturbance.omega=-0.30240846396334886",
        "disturbance.vx_amp=0.1797639484762275",
        "disturbance.vy_amp=0.14924642373657615",
        "disturbance.frequency=4.7685502604969185",
    ];
    let s = paper(&sets);
    let run = simulate(&s.problem, &s.options).unwrap_or_else(|e| panic!("{e}"));
    let crossings = crossings_within(&s, &run, 1e-12);
    assert!(crossings > 3000, "only {crossings} crossings");
}

/// A root inside a probe interval cuts the step there, and a crossing of
/// another event function before that root, in and back out between the
/// two probes, must still be found. The soak's case 2610 (seed 1: the disc,
/// d = 10.4 m with ω up to 43 rad/s, so N moves at up to 450 m/s, clipped
/// inputs and a disturbance) takes a 5.1 ms step over a whole on phase.
/// Its first two probes (0 and 1.3 ms in) see the error outside Ωρ, but
/// under the on law it dips inside from 56 µs. A limit's event 82 µs in cut
/// the step there, with the error inside (g = −2.2e-2), and the entry was
/// handed on at the next step's start, off the circle. Now the event
/// functions are checked at the cut and the earlier root is the event: the
/// entry is at 56 µs, and both crossings of the run lie on the circle
/// (worst |g| 3.6e-14).
#[test]
fn a_crossing_before_another_event_in_the_same_probe_interval_is_found() {
    let sets = [
        "k1=0.0077291171242525976",
        "k2=9.875444813699705",
        "rho=7.979692977678565",
        "d=10.406179875686128",
        "x0=8.623576427848135",
        "y0=0.17859810336942417",
        "theta0=-5.174402380229129",
        "t_end=8.101670325225887",
        "sample_dt=0.1263305271073717",
        "set=disc",
        "controller=intermittent",
        "period=0.012284194201503206",
        "width=0.00514828291153846",
        "reference=line",
        "reference.velocity=[-1.0447592983380094,0.9353086504470691]",
        "actuators.v_limit=0.09660924251060392",
        "actuators.omega_limit=43.31483070025488",
        "actuators.saturation=clip",
        "actuators.v_gain=1.0273302308035577",
        "actuators.omega_gain=1.0476072483314374",
        "disturbance.vx=0.18919541625108527",
        "disturbance.vy=-0.23567317182702074",
        "disturbance.omega=0.7219210067474875",
        "disturbance.vx_amp=0.4550370071195643",
        "disturbance.vy_amp=0.42174841909311594",
        "disturbance.frequency=0.011694684250331572",
    ];
    let s = paper(&sets);
    let run = simulate(&s.problem, &s.options).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(crossings_within(&s, &run, 1e-12), 2);
}

/// Where a limit's margin changes sign within an ulp of t, the event fires
/// at a step's start, and the limits must settle there and time move on.
/// The soak's case 395 (seed 1: clip, wheel limits, t = 1.798 s): the
/// outside law's ω limit stops biting at a step's start, and its margin,
/// free, is past its threshold again at once; each flip undid the last, 10⁶
/// times at that instant, when no floor was raised after a flip there. The
/// flipped function now waits until it rises past its start value. Case
/// 4395 (seed 2: scale, t = 22.128 s): v and the right wheel bind in turn,
/// each pattern's flow crossing over to the other's side within an ulp;
/// when only the flipped function waited, the two handed the instant to
/// each other for ever. After more flips at one instant than there are
/// functions, every function past there waits, and time moves on. Both
/// runs end with t_end shortly after those instants.
#[test]
fn limits_that_flip_within_an_ulp_settle_and_time_moves_on() {
    let case_395 = [
        "k1=0.06194638914062906",
        "k2=638.905004479298",
        "rho=16.57959207271216",
        "d=2.514117239540245",
        "x0=-8.348298627468072",
        "y0=-3.79693859956018",
        "theta0=-9.948420456679195",
        "t_end=2.0",
        "sample_dt=0.005330904825600852",
        "set=disc",
        "controller=intermittent",
        "period=1.79181247153286",
        "schedule=list",
        "schedule.widths=[1.3257944512539979,0.09416792481766646,0.8674437755070523]",
        "reference=circle",
        "reference.radius=0.03967440806680273",
        "reference.rate=-0.10504187207857452",
        "reference.center=[1.2459238039638967,3.1760298349882667]",
        "actuators.v_limit=0.1917543925081355",
        "actuators.omega_limit=90.74102801366202",
        "actuators.saturation=clip",
        "actuators.v_gain=1.4804641597243666",
        "actuators.omega_gain=0.8937313957508074",
        "actuators.wheel_radius=0.21832393127099453",
        "actuators.track=0.43246829499631184",
        "actuators.wheel_limit=17.926428262940185",
        "disturbance.vx=-0.4890770783252534",
        "disturbance.vy=-0.26449653862694333",
        "disturbance.omega=-0.21092479747049975",
        "disturbance.vx_amp=0.26523162728450855",
        "disturbance.vy_amp=0.4821912166409903",
        "disturbance.frequency=0.49267870905170125",
    ];
    let case_4395 = [
        "k1=721.4531752083311",
        "k2=6.956050622805543",
        "rho=0.2012710282567069",
        "d=-0.07400284247682072",
        "x0=6.208500387582035",
        "y0=8.789151446373545",
        "theta0=-7.104250333322124",
        "t_end=22.2",
        "sample_dt=0.033728675547912146",
        "set=box",
        "controller=intermittent",
        "period=0.0018637654709935374",
        "schedule=random",
        "schedule.width_min=0.0006842728121168914",
        "schedule.width_max=0.000725319021709278",
        "seed=841",
        "actuators.v_limit=0.018061945717740256",
        "actuators.omega_limit=94.39056439543766",
        "actuators.saturation=scale",
        "actuators.v_gain=1.1007182665230275",
        "actuators.omega_gain=1.0503184766877336",
        "actuators.wheel_radius=0.21756575438172787",
        "actuators.track=0.4619693049491189",
        "actuators.wheel_limit=86.24428710765163",
        "disturbance.vx=0.12745519148004048",
        "disturbance.vy=0.36132965847546994",
        "disturbance.omega=-0.3184122012968371",
        "disturbance.vx_amp=0.09778418975754716",
        "disturbance.vy_amp=0.13333872859829393",
        "disturbance.frequency=0.02233888035679728",
    ];
    for (case, sets) in [(395, &case_395[..]), (4395, &case_4395[..])] {
        let mut sets = sets.to_vec();
        // A budget of 10⁶ steps: a stall is reported after 10⁵ of them.
        sets.push("simulation.max_steps=1000000");
        let s = paper(&sets);
        // A stall is an error (`Stalled`); the run reaches t_end otherwise.
        let run = simulate(&s.problem, &s.options).unwrap_or_else(|e| panic!("case {case}: {e}"));
        assert!(run.stats.events < 100_000, "case {case}: {:?}", run.stats);
    }
}
