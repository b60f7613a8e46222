//! Self-tests of the independent reference integrator (core/tests/integration/reference.rs)
//! against closed-form solutions and internal consistency checks.

use crate::reference::{
    errors_from_pose, first_entry_time, reference_run, reference_run_full, RefController,
    RefParams, RefRun, RefSet, RefTrajectory, MODES,
};

const H: f64 = 1e-4;

fn trajectories() -> [RefTrajectory; 4] {
    [
        RefTrajectory::Paper,
        RefTrajectory::Circle {
            cx: -0.3,
            cy: 0.1,
            r: 0.2,
            w: 0.8,
            phase: 0.5,
        },
        RefTrajectory::Line {
            x0: 0.1,
            y0: 0.1,
            vx: 0.1,
            vy: -0.05,
        },
        RefTrajectory::Eight {
            cx: 0.0,
            cy: 0.0,
            a: 0.3,
            b: 0.2,
            w: 0.5,
            phase: 0.0,
        },
    ]
}

fn norm(ex: f64, ey: f64) -> f64 {
    ex.hypot(ey)
}

/// 1. With k1 = |d| k2, V̇ = −k1|e|² exactly, so |e(t)| = |e(0)| e^{−k1 t} inside the disc.
#[test]
fn disc_exponential_decay_closed_form() {
    let mut worst: f64 = 0.0;
    for traj in trajectories() {
        for d in [0.2, -0.2] {
            for controller in [RefController::Continuous, RefController::Intermittent] {
                let k2 = 2.5;
                let p = RefParams {
                    d,
                    x0: -0.1,
                    y0: 0.05,
                    theta0: 0.3,
                    k1: d.abs() * k2,
                    k2,
                    rho: 2.0,
                    period: 0.1,
                    widths: vec![0.07, 0.04],
                    set: RefSet::Disc,
                    controller,
                    traj,
                };
                let s = reference_run(&p, 10.0, 0.05, H);
                assert_eq!(s.len(), 201);
                let e0 = norm(s[0].e_x, s[0].e_y);
                assert!(p.rho * e0 < 1.0, "{traj:?} d={d}: start must be inside");
                for q in &s {
                    let exact = e0 * (-p.k1 * q.t).exp();
                    let rel = (norm(q.e_x, q.e_y) - exact).abs() / exact;
                    worst = worst.max(rel);
                    assert!(rel < 1e-10, "{traj:?} d={d} t={}: rel err {rel:e}", q.t);
                    assert_eq!(q.mode, "inside");
                }
            }
        }
    }
    println!("decay closed form: worst relative error {worst:.3e}");
}

/// Weighted on-time τ_w(t) = Σ_k |[kT, kT+Δ_k) ∩ [0, t)| / Δ_k.
fn weighted_on_time(p: &RefParams, t: f64) -> f64 {
    let mut acc = 0.0;
    let mut k = 0usize;
    while (k as f64) * p.period < t {
        let w = p.widths[k % p.widths.len()];
        acc += (t - k as f64 * p.period).min(w) / w;
        k += 1;
    }
    acc
}

/// 2. Stationary reference: e frozen when off, decays at k1/Δ_k when on; closed-form entry.
#[test]
fn stationary_reference_intermittent_entry_time() {
    for d in [0.2, -0.2] {
        let k2 = 1.0;
        let p = RefParams {
            d,
            x0: -0.5,
            y0: 0.4,
            theta0: 1.0,
            k1: d.abs() * k2,
            k2,
            rho: 5.0,
            period: 0.1,
            widths: vec![0.07, 0.05, 0.09],
            set: RefSet::Disc,
            controller: RefController::Intermittent,
            traj: RefTrajectory::Line {
                x0: 0.3,
                y0: -0.2,
                vx: 0.0,
                vy: 0.0,
            },
        };
        let run = reference_run_full(&p, 3.0, 0.01, H);
        let e0 = norm(run.samples[0].e_x, run.samples[0].e_y);
        let ln_ratio = (p.rho * e0).ln() / p.k1; // required weighted on-time
        let kk = ln_ratio.floor();
        assert!(
            ln_ratio - kk > 0.05 && ln_ratio - kk < 0.95,
            "entry too close to a switch"
        );
        let kk_u = kk as usize;
        let t_entry = kk * p.period + p.widths[kk_u % p.widths.len()] * (ln_ratio - kk);
        let t_ref = first_entry_time(&p, 3.0, H).expect("must enter S");
        println!(
            "d={d}: entry {t_ref:.12} s, closed form {t_entry:.12} s, diff {:.2e}",
            t_ref - t_entry
        );
        assert!((t_ref - t_entry).abs() < 1e-9);
        assert_eq!(run.events.len(), 1);

        let mut worst: f64 = 0.0;
        for q in &run.samples {
            let e = norm(q.e_x, q.e_y);
            let exact = if q.t < t_entry {
                e0 * (-p.k1 * weighted_on_time(&p, q.t)).exp()
            } else {
                (-p.k1 * (q.t - t_entry)).exp() / p.rho
            };
            worst = worst.max((e - exact).abs() / exact);
            assert!(
                (e - exact).abs() < 1e-10 * exact,
                "t={}: {e} vs {exact}",
                q.t
            );
            // Mode labels, away from switching instants (floating ties).
            let k = (q.t / p.period).floor();
            let into = q.t - k * p.period;
            let w = p.widths[k as usize % p.widths.len()];
            if (into - w).abs() > 1e-9 && into > 1e-9 && (p.period - into) > 1e-9 {
                let want = if q.t >= t_entry {
                    "inside"
                } else if into < w {
                    "on"
                } else {
                    "off"
                };
                assert_eq!(q.mode, want, "t={}", q.t);
            }
        }
        println!("d={d}: |e| closed form worst relative error {worst:.3e}");
    }
}

/// 3. Reconstructed pose reproduces the errors; M moves along its heading only.
#[test]
fn pose_error_consistency() {
    let mut cases = vec![RefParams::paper(2.0), RefParams::paper(0.0)];
    let mut neg = RefParams::paper(2.0);
    neg.d = -0.2;
    cases.push(neg);
    let mut circ = RefParams::paper(-1.0);
    circ.traj = RefTrajectory::Circle {
        cx: 0.0,
        cy: 0.0,
        r: 0.5,
        w: 0.4,
        phase: 0.2,
    };
    circ.controller = RefController::Continuous;
    cases.push(circ);
    let mut eight = RefParams::paper(1.0);
    eight.traj = RefTrajectory::Eight {
        cx: 0.1,
        cy: 0.0,
        a: 0.4,
        b: 0.3,
        w: 0.3,
        phase: 0.0,
    };
    eight.set = RefSet::Disc;
    eight.widths = vec![0.07, 0.03];
    cases.push(eight);
    let (mut worst_id, mut worst_lat): (f64, f64) = (0.0, 0.0);
    for p in &cases {
        let s = reference_run(p, 4.0, 1e-3, H);
        for q in &s {
            let (ex, ey) = errors_from_pose(p, q.t, q.x_m, q.y_m, q.theta);
            let err = (ex - q.e_x).abs().max((ey - q.e_y).abs());
            let (sn, cs) = q.theta.sin_cos();
            let err_n = (q.x_n - q.x_m - p.d * cs)
                .abs()
                .max((q.y_n - q.y_m - p.d * sn).abs());
            worst_id = worst_id.max(err).max(err_n);
            assert!(err < 1e-12 && err_n < 1e-12, "t={}: {err:e} {err_n:e}", q.t);
        }
        // Nonholonomic constraint: lateral velocity of M is zero (central differences
        // over windows where the mode, hence the vector field, is smooth).
        for w in s.windows(3) {
            if w[0].mode != w[1].mode || w[1].mode != w[2].mode {
                continue;
            }
            let (vx, vy) = ((w[2].x_m - w[0].x_m) / 2e-3, (w[2].y_m - w[0].y_m) / 2e-3);
            let (sn, cs) = w[1].theta.sin_cos();
            let lat = (-sn * vx + cs * vy).abs();
            worst_lat = worst_lat.max(lat);
            assert!(lat < 1e-4, "t={}: lateral speed {lat:e}", w[1].t);
        }
    }
    println!("pose identity worst {worst_id:.3e}, lateral speed worst {worst_lat:.3e}");
}

fn summary(name: &str, p: &RefParams, run: &RefRun) {
    let entry = first_entry_time(p, 20.0, H);
    let times: Vec<String> = MODES
        .iter()
        .map(|m| format!("{m} {:.4} s", run.time_in(m)))
        .collect();
    let counts: Vec<String> = MODES
        .iter()
        .map(|m| {
            format!(
                "{m} {}",
                run.samples.iter().filter(|q| q.mode == *m).count()
            )
        })
        .collect();
    println!(
        "{name}: first entry {entry:?}; time: {}; samples: {}",
        times.join(", "),
        counts.join(", ")
    );
    println!(
        "{name}: {} mode events, first few: {:?}",
        run.events.len(),
        &run.events[..run.events.len().min(6)]
    );
    let last = run.samples.last().unwrap();
    println!("{name}: final e = ({:.3e}, {:.3e})", last.e_x, last.e_y);
}

/// 4. Paper example, θ0 = 2 rad: slides on a face of Ω_ρ; halving h changes nothing.
#[test]
fn paper_theta2_sliding_and_convergence() {
    for d in [0.2, -0.2] {
        let mut p = RefParams::paper(2.0);
        p.d = d;
        let run = reference_run_full(&p, 20.0, 0.01, H);
        summary(&format!("paper θ0=2 d={d}"), &p, &run);
        let total: f64 = run.mode_time.iter().sum();
        assert!((total - 20.0).abs() < 1e-9);
        if d > 0.0 {
            assert!(
                run.samples.iter().any(|q| q.mode == "sliding"),
                "expected sliding"
            );
        }
        let fine = reference_run_full(&p, 20.0, 0.01, H / 2.0);
        let mut worst: f64 = 0.0;
        let mut mode_mismatch = 0;
        for (a, b) in run.samples.iter().zip(&fine.samples) {
            assert_eq!(a.t, b.t);
            let diffs = [
                a.x_m - b.x_m,
                a.y_m - b.y_m,
                a.theta - b.theta,
                a.e_x - b.e_x,
                a.e_y - b.e_y,
            ];
            worst = diffs.iter().fold(worst, |m, x| m.max(x.abs()));
            if a.mode != b.mode {
                mode_mismatch += 1;
            }
        }
        let dt_ev: f64 = run
            .events
            .iter()
            .zip(&fine.events)
            .fold(0.0, |m, (a, b)| m.max((a.t - b.t).abs()));
        println!("d={d}: h vs h/2 max sample diff {worst:.3e}, max event-time diff {dt_ev:.3e}, mode mismatches {mode_mismatch}");
        assert_eq!(run.events.len(), fine.events.len());
        assert!(worst < 1e-9, "not converged: {worst:e}");
        assert_eq!(mode_mismatch, 0);
    }
}

/// The paper's 20 s run at h = 1e-4 (the accuracy bar's reference; its wall
/// time is `cargo bench -p intertrack-core --bench reference`): one sample
/// every 0.01 s up to 20 s, the pose's geometry (|N − M| = d) at every
/// sample, the mode times summing to 20 s, and the robot inside S at the end.
#[test]
fn paper_20s_run_covers_the_grid_and_keeps_the_geometry() {
    let p = RefParams::paper(2.0);
    let run = reference_run_full(&p, 20.0, 0.01, 1e-4);
    assert_eq!(run.samples.len(), 2001);
    for (i, q) in run.samples.iter().enumerate() {
        assert!(
            (q.t - i as f64 * 0.01).abs() < 1e-9,
            "sample {i} at {}",
            q.t
        );
        let nm = (q.x_n - q.x_m).hypot(q.y_n - q.y_m);
        assert!((nm - p.d.abs()).abs() < 1e-12, "sample {i}: |N - M| = {nm}");
    }
    assert!((run.mode_time.iter().sum::<f64>() - 20.0).abs() < 1e-9);
    let last = run.samples.last().expect("samples");
    assert_eq!(last.mode, "inside", "{last:?}");
}

/// 5. Sweep over headings, signs of d, trajectories and widths (Box set).
///
/// Every run terminates, mode labels agree with the state, sliding states sit on a face.
#[test]
fn sweep_mode_labels_consistent() {
    let mut sliding_runs = 0;
    for traj in trajectories() {
        for d in [0.2, -0.2] {
            for i in 0..8 {
                let mut p = RefParams::paper(-3.0 + 0.8 * i as f64);
                p.d = d;
                p.traj = traj;
                p.widths = vec![0.07, 0.03, 0.05];
                let run = reference_run_full(&p, 5.0, 0.01, H);
                assert!((run.mode_time.iter().sum::<f64>() - 5.0).abs() < 1e-9);
                let mut slid = false;
                for q in &run.samples {
                    let (ax, ay) = (p.rho * q.e_x.abs(), p.rho * q.e_y.abs());
                    match q.mode {
                        "inside" => assert!(ax <= 1.0 && ay <= 1.0, "{q:?}"),
                        "on" | "off" => assert!(ax.max(ay) > 1.0 - 1e-12, "{q:?}"),
                        "sliding" => {
                            slid = true;
                            let on_face = |a: f64, b: f64| (a - 1.0).abs() < 1e-15 && b <= 1.0;
                            assert!(on_face(ax, ay) || on_face(ay, ax), "{q:?}");
                        }
                        m => panic!("unknown mode {m}"),
                    }
                }
                sliding_runs += usize::from(slid);
                // No chattering: mode events are separated in time.
                for w in run.events.windows(2) {
                    assert!(w[1].t - w[0].t > 1e-9, "chattering at {:?}", w);
                }
            }
        }
    }
    println!("sweep: {sliding_runs} of 64 runs contain sliding samples");
    assert!(sliding_runs > 0);
}
