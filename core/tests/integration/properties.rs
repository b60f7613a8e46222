//! Properties over many random settings (a fixed-seed sweep): every run
//! finishes without panic or error, samples are finite and on the exact grid,
//! the mode labels agree with the state, and the corrected contraction bound
//! of Theorem 1 holds for every whole period spent outside the set.

use intertrack_core::scenario::{Scenario, PAPER_TOML};
use intertrack_core::sim::{simulate, Mode, SwitchingSet};

/// A small deterministic generator (SplitMix64) for the sweep.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
    fn log_range(&mut self, lo: f64, hi: f64) -> f64 {
        (lo.ln() + (hi.ln() - lo.ln()) * self.next()).exp()
    }
}

#[test]
fn random_settings_run_cleanly_and_respect_the_corrected_theorem() {
    let mut rng = Rng(2024);
    let mut sliding_runs = 0;
    let mut periods = 0;
    for case in 0..160 {
        let period = rng.log_range(0.01, 1.0);
        let width = period * rng.range(0.02, 0.98);
        let d = rng.range(0.05, 0.8) * if rng.next() < 0.5 { -1.0 } else { 1.0 };
        let mut sets = vec![
            format!("k1={}", rng.log_range(0.02, 5.0)),
            format!("k2={}", rng.log_range(0.02, 5.0)),
            format!("rho={}", rng.log_range(0.5, 40.0)),
            format!("period={period}"),
            format!("d={d}"),
            format!("x0={}", rng.range(-1.0, 1.0)),
            format!("y0={}", rng.range(-1.0, 1.0)),
            format!("theta0={}", rng.range(-7.0, 7.0)),
            format!("set={}", if rng.next() < 0.7 { "box" } else { "disc" }),
            "t_end=5".to_string(),
            "sample_dt=0.05".to_string(),
        ];
        match (rng.next() * 3.0) as u32 {
            0 => sets.push(format!("width={width}")),
            1 => {
                sets.push("schedule=list".into());
                sets.push(format!(
                    "schedule.widths=[{width},{}]",
                    period * rng.range(0.05, 0.95)
                ));
            }
            _ => {
                sets.push("schedule=random".into());
                sets.push(format!("schedule.width_min={}", width * 0.5));
                sets.push(format!("schedule.width_max={width}"));
                sets.push(format!("seed={case}"));
            }
        }
        match (rng.next() * 4.0) as u32 {
            0 => {}
            1 => sets.extend([
                "reference=circle".to_string(),
                format!("reference.radius={}", rng.range(0.05, 1.0)),
                format!("reference.rate={}", rng.range(-1.5, 1.5)),
            ]),
            2 => sets.extend([
                "reference=line".to_string(),
                format!(
                    "reference.velocity=[{},{}]",
                    rng.range(-0.3, 0.3),
                    rng.range(-0.3, 0.3)
                ),
            ]),
            _ => sets.extend([
                "reference=figure-eight".to_string(),
                format!("reference.half_width={}", rng.range(0.1, 1.0)),
                format!("reference.height={}", rng.range(0.1, 1.0)),
                format!("reference.rate={}", rng.range(-1.0, 1.0)),
            ]),
        }
        let s = Scenario::from_toml_str(PAPER_TOML, "sweep", &sets)
            .unwrap_or_else(|e| panic!("case {case} {sets:?}: {e}"));
        let run = simulate(&s.problem, &s.options)
            .unwrap_or_else(|e| panic!("case {case} {sets:?}: {e}"));
        assert_eq!(run.samples.len(), 101, "case {case}");
        let rho = s.problem.controller.rho;
        let set = s.problem.controller.set;
        for (i, smp) in run.samples.iter().enumerate() {
            assert_eq!(smp.t, i as f64 * 0.05);
            assert!(smp.m.x.is_finite() && smp.m.y.is_finite() && smp.theta.is_finite());
            let g = set.g(rho, smp.e);
            match smp.mode {
                Mode::Inside => assert!(
                    g <= 1e-9,
                    "case {case} {sets:?} t={}: inside with g = {g}",
                    smp.t
                ),
                Mode::On | Mode::Off => assert!(
                    g >= -1e-9,
                    "case {case} {sets:?} t={}: outside with g = {g}",
                    smp.t
                ),
                Mode::Sliding => {
                    assert_eq!(set, SwitchingSet::Box);
                    assert!(g.abs() < 1e-9, "case {case}: sliding off the face, g = {g}");
                }
            }
        }
        for c in &run.contractions {
            assert!(
                !c.breaks_proof(),
                "case {case} {sets:?}: period {} ratio {} > bound {}",
                c.k,
                c.ratio,
                c.bound_proof
            );
        }
        periods += run.contractions.len();
        if run.metrics.sliding_time() > 0.0 {
            sliding_runs += 1;
        }
        // No chattering: mode changes are few compared with the schedule's.
        let schedule_switches = 2.0 * s.options.t_end / period + 10.0;
        assert!(
            (run.metrics.switches as f64) < schedule_switches + 50.0,
            "case {case}: {} switches",
            run.metrics.switches
        );
    }
    assert!(
        periods > 200,
        "the sweep must exercise the intermittent law: {periods} periods"
    );
    assert!(
        sliding_runs > 3,
        "the sweep must exercise sliding: {sliding_runs} runs"
    );
}

/// The digital loop's first entry and settling time against a fine scan of
/// its own samples (every 0.5 ms, from the closed form), over random loops
/// with long held commands (Ts up to 1 s), small sets (ρ up to 500), moving
/// and turning references, drift and a turn disturbance: no sample before
/// the reported entry is inside Ωρ and none after it is missed; no sample
/// after the reported settling time is at or above settle_tol. A crossing
/// search that ruled out an arc where the error does reach the boundary
/// (a bound on |ė| too small) fails here.
#[test]
fn digital_crossings_agree_with_a_fine_scan_over_random_loops() {
    let mut rng = Rng(77);
    let (mut entered, mut settled, mut mid_arc) = (0, 0, 0);
    for case in 0..300 {
        let period = rng.log_range(0.02, 1.0);
        let d = rng.range(0.05, 1.0) * if rng.next() < 0.5 { -1.0 } else { 1.0 };
        let mut sets = vec![
            format!("k1={}", rng.log_range(0.2, 3.0)),
            format!("k2={}", rng.log_range(0.2, 3.0)),
            format!("rho={}", rng.log_range(5.0, 500.0)),
            format!("d={d}"),
            format!("x0={}", rng.range(-0.5, 0.5)),
            format!("y0={}", rng.range(-0.5, 0.5)),
            format!("theta0={}", rng.range(-3.0, 3.0)),
            format!("sample_period={period}"),
            format!("delay={}", period * rng.range(0.0, 2.0)),
            format!("simulation.settle_tol={}", rng.log_range(0.005, 0.3)),
            "t_end=4".into(),
            "sample_dt=0.0005".into(),
        ];
        if rng.next() < 0.5 {
            sets.push("set=disc".into());
        }
        match (rng.next() * 4.0) as u32 {
            0 => {}
            1 => sets.extend([
                "reference=line".to_string(),
                format!(
                    "reference.start=[{}, {}]",
                    rng.range(-0.5, 0.5),
                    rng.range(-0.5, 0.5)
                ),
                format!(
                    "reference.velocity=[{}, {}]",
                    rng.range(-1.0, 1.0),
                    rng.range(-1.0, 1.0)
                ),
            ]),
            2 => sets.extend([
                "reference=circle".to_string(),
                "reference.center=[0, 0]".to_string(),
                format!("reference.radius={}", rng.range(0.1, 1.0)),
                format!("reference.rate={}", rng.range(-3.0, 3.0)),
            ]),
            _ => sets.extend([
                "reference=figure-eight".to_string(),
                "reference.center=[0, 0]".to_string(),
                format!("reference.half_width={}", rng.range(0.1, 1.0)),
                format!("reference.height={}", rng.range(0.1, 1.0)),
                format!("reference.rate={}", rng.range(-2.0, 2.0)),
            ]),
        }
        if rng.next() < 0.5 {
            sets.extend([
                format!("disturbance.omega={}", rng.range(-1.0, 1.0)),
                format!("disturbance.vx={}", rng.range(-0.2, 0.2)),
                format!("disturbance.vy_amp={}", rng.range(0.0, 0.2)),
                format!("disturbance.frequency={}", rng.range(0.0, 2.0)),
            ]);
        }
        let s = Scenario::from_toml_str(PAPER_TOML, "paper", &sets)
            .unwrap_or_else(|e| panic!("case {case} {sets:?}: {e}"));
        let run = simulate(&s.problem, &s.options).unwrap();
        let c = &s.problem.controller;
        let inside = |x: &intertrack_core::sim::Sample| c.set.g(c.rho, x.e) <= 0.0;
        let first_in = run.samples.iter().find(|x| inside(x)).map(|x| x.t);
        match (run.metrics.first_entry, first_in) {
            (Some(te), Some(ti)) => {
                assert!(
                    te <= ti + 1e-12,
                    "case {case} {sets:?}: entry {te} after {ti}"
                );
                entered += 1;
                // Commands act at j·Ts + τ: count entries between them.
                let tau = s.problem.digital.unwrap().delay;
                let phase = ((te - tau) / period).fract();
                if te > tau && phase > 0.01 && phase < 0.99 {
                    mid_arc += 1;
                }
            }
            (None, None) => {}
            (None, Some(ti)) => panic!("case {case} {sets:?}: inside at {ti}, no entry"),
            (Some(_), None) => {}
        }
        if let Some(te) = run.metrics.first_entry {
            let early = run.samples.iter().find(|x| x.t < te - 1e-12 && inside(x));
            assert!(
                early.is_none(),
                "case {case} {sets:?}: inside at {early:?} before {te}"
            );
        }
        let tol = s.options.settle_tol;
        let last_above = run
            .samples
            .iter()
            .rev()
            .find(|x| x.e.length() >= tol)
            .map(|x| x.t);
        match (run.metrics.settling_time, last_above) {
            (Some(ts), Some(la)) => {
                assert!(ts > la, "case {case} {sets:?}: settles {ts}, above at {la}");
                settled += 1;
            }
            (Some(_), None) => settled += 1,
            (None, Some(la)) => {
                assert_eq!(la, run.samples.last().unwrap().t, "case {case} {sets:?}")
            }
            (None, None) => panic!("case {case} {sets:?}: below tol throughout, not settled"),
        }
    }
    assert!(
        entered >= 40 && mid_arc >= 20 && settled >= 10,
        "the sweep must exercise the crossings: {entered} entries ({mid_arc} inside an arc), {settled} settled"
    );
}
