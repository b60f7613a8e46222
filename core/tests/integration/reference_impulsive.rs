//! An independent reference for the impulsive limit (schedule.kind =
//! "impulsive"): the paper's reference P(t) = (0.1 − 0.1 cos t, 0.1 sin t),
//! the ideal robot, the disc or the box, no sliding (the tests pick starts
//! that never slide and check it). It shares no code with the core.
//!
//! - The jump at kT: the fast system (ẋ, ẏ, θ̇) = (k1 ẽx cos θ, k1 ẽx sin θ,
//!   k2 ẽy sign d) with P frozen at P(kT), classical RK4 at a fixed fast step
//!   `H_FAST` over s ∈ [0, 1]; where g(ẽ) = ρ‖ẽ‖ − 1 changes sign inside a
//!   step, the step length is bisected (RK4 from the step's start) to a
//!   bracket below 1e-15 and the state lands at the first point with g ≤ 0.
//! - Between impulses outside: v = ω = 0, the pose is constant and ẽ(t) =
//!   R(θ)ᵀ(P(t) − N) in closed form; an entry (g = 0) is bisected in t.
//! - Inside: (3.1) by RK4 at fixed steps ≤ `H_IN` that land on the samples;
//!   an exit is not supported (it panics: the tests' starts do not leave).
//! - [`ImpParams::run_digital`]: the noise-free sampled-data loop at Ts: at
//!   each t_j the error decides: in the closed set (3.1) is held over
//!   [t_j, t_{j+1}) (RK4 at fixed steps on the held input), outside at a
//!   period start the jump above and then zero input, or (3.1) from the
//!   pose after it where it reached ∂Ω, else zero input.

/// Fast-time RK4 step of the jump.
const H_FAST: f64 = 2e-4;
/// Time step of (3.1) inside.
const H_IN: f64 = 2.5e-4;

/// The problem (paper reference, ideal robot).
#[derive(Clone, Copy, Debug)]
pub struct ImpParams {
    pub d: f64,
    pub k1: f64,
    pub k2: f64,
    pub rho: f64,
    /// true: the disc ρ|ẽ| ≤ 1; false: the box ρ max(|ẽx|, |ẽy|) ≤ 1.
    pub disc: bool,
    pub period: f64,
    pub pose: [f64; 3],
    pub t_end: f64,
    pub dt: f64,
}

/// Samples at i·dt (right limits at impulses), the impulse instants and the
/// entry time.
pub struct ImpRun {
    pub poses: Vec<[f64; 3]>,
    pub impulses: Vec<f64>,
    pub entry: Option<f64>,
}

fn p_of(t: f64) -> (f64, f64) {
    (0.1 - 0.1 * t.cos(), 0.1 * t.sin())
}

fn p_dot(t: f64) -> (f64, f64) {
    (0.1 * t.sin(), 0.1 * t.cos())
}

impl ImpParams {
    fn err(&self, t: f64, y: &[f64; 3]) -> (f64, f64) {
        let (c, s) = (y[2].cos(), y[2].sin());
        let (px, py) = p_of(t);
        let (wx, wy) = (px - y[0] - self.d * c, py - y[1] - self.d * s);
        (c * wx + s * wy, -s * wx + c * wy)
    }

    fn g(&self, e: (f64, f64)) -> f64 {
        if self.disc {
            self.rho * (e.0 * e.0 + e.1 * e.1).sqrt() - 1.0
        } else {
            self.rho * e.0.abs().max(e.1.abs()) - 1.0
        }
    }

    fn fast(&self, t: f64, y: &[f64; 3]) -> [f64; 3] {
        let e = self.err(t, y);
        let v = self.k1 * e.0;
        let w = self.k2 * e.1 * self.d.signum();
        [v * y[2].cos(), v * y[2].sin(), w]
    }

    fn inside(&self, t: f64, y: &[f64; 3]) -> [f64; 3] {
        let e = self.err(t, y);
        let (c, s) = (y[2].cos(), y[2].sin());
        let (vx, vy) = p_dot(t);
        let h = (c * vx + s * vy, -s * vx + c * vy);
        let v = self.k1 * e.0 + h.0;
        let w = self.k2 * e.1 * self.d.signum() + h.1 / self.d;
        [v * c, v * s, w]
    }

    /// The jump at t: (pose, reached ∂Ω).
    pub fn jump(&self, t: f64, y0: [f64; 3]) -> ([f64; 3], bool) {
        let f = |_s: f64, y: &[f64; 3]| self.fast(t, y);
        let gy = |y: &[f64; 3]| self.g(self.err(t, y));
        let mut y = y0;
        let n = (1.0 / H_FAST).round() as usize;
        for _ in 0..n {
            let y1 = rk4(&f, 0.0, &y, H_FAST);
            if gy(&y1) <= 0.0 {
                let (mut lo, mut hi) = (0.0, H_FAST);
                while hi - lo > 1e-15 {
                    let mid = 0.5 * (lo + hi);
                    if gy(&rk4(&f, 0.0, &y, mid)) <= 0.0 {
                        hi = mid;
                    } else {
                        lo = mid;
                    }
                }
                return (rk4(&f, 0.0, &y, hi), true);
            }
            y = y1;
        }
        (y, false)
    }

    /// Integrates the closed loop.
    pub fn run(&self) -> ImpRun {
        let n_samples = (self.t_end / self.dt + 1e-9).floor() as usize + 1;
        let mut poses = Vec::with_capacity(n_samples);
        let mut impulses = Vec::new();
        let mut y = self.pose;
        let mut t = 0.0;
        let mut inside = self.g(self.err(0.0, &y)) <= 0.0;
        let mut entry = inside.then_some(0.0);
        let mut k = 0u64;
        for i in 0..n_samples {
            let ts = i as f64 * self.dt;
            // Advance from t to ts, taking the impulses at kT ≤ ts.
            loop {
                if inside {
                    let pieces = ((ts - t) / H_IN).ceil().max(1.0) as usize;
                    let h = (ts - t) / pieces as f64;
                    if h > 0.0 {
                        for j in 0..pieces {
                            let tj = t + j as f64 * h;
                            y = rk4(&|tt, yy| self.inside(tt, yy), tj, &y, h);
                            let tn = if j + 1 == pieces { ts } else { tj + h };
                            assert!(
                                self.g(self.err(tn, &y)) <= 1e-9,
                                "the reference does not handle exits (t = {tn})"
                            );
                        }
                    }
                    t = ts;
                    break;
                }
                let kt = k as f64 * self.period;
                // Outside: the pose stands until kT or an entry, whichever first.
                let until = kt.min(ts);
                let gt = |tt: f64| self.g(self.err(tt, &y));
                // Scan for an entry by drift on [t, until] (fine grid, then
                // bisection).
                let scan = ((until - t) / 1e-3).ceil().max(1.0) as usize;
                let mut found = None;
                let mut a = t;
                for j in 1..=scan {
                    let b = if j == scan {
                        until
                    } else {
                        t + j as f64 * (until - t) / scan as f64
                    };
                    if b > a && gt(b) <= 0.0 {
                        let (mut lo, mut hi) = (a, b);
                        while hi - lo > 1e-15 {
                            let mid = 0.5 * (lo + hi);
                            if gt(mid) <= 0.0 {
                                hi = mid;
                            } else {
                                lo = mid;
                            }
                        }
                        found = Some(hi);
                        break;
                    }
                    a = b;
                }
                if let Some(te) = found {
                    t = te;
                    inside = true;
                    entry.get_or_insert(te);
                    continue;
                }
                if kt <= ts {
                    t = kt;
                    k += 1;
                    impulses.push(kt);
                    let (y1, reached) = self.jump(kt, y);
                    y = y1;
                    if reached {
                        inside = true;
                        entry.get_or_insert(kt);
                    }
                    continue;
                }
                t = ts;
                break;
            }
            poses.push(y);
        }
        ImpRun {
            poses,
            impulses,
            entry,
        }
    }
}

impl ImpParams {
    /// The noise-free digital loop at sample period `ts` (samples at every
    /// t_j = j·ts, so `dt` must equal `ts`), impulses where j is a multiple
    /// of `every`. Returns the run and the number of commands that sent
    /// something (impulses and (3.1)).
    pub fn run_digital(&self, ts: f64, every: u64) -> (ImpRun, u64) {
        assert_eq!(self.dt, ts);
        let n = (self.t_end / self.dt + 1e-9).floor() as u64 + 1;
        let t_stop = self.t_end.max((n - 1) as f64 * self.dt);
        let mut y = self.pose;
        let mut poses = Vec::new();
        let mut impulses = Vec::new();
        let mut sent = 0;
        for j in 0..n {
            let tj = j as f64 * ts;
            if tj >= t_stop {
                poses.push(y);
                break;
            }
            let law = |y: &[f64; 3]| {
                let e = self.err(tj, y);
                let (c, s) = (y[2].cos(), y[2].sin());
                let (vx, vy) = p_dot(tj);
                let h = (c * vx + s * vy, -s * vx + c * vy);
                (
                    self.k1 * e.0 + h.0,
                    self.k2 * e.1 * self.d.signum() + h.1 / self.d,
                )
            };
            let mut u = (0.0, 0.0);
            if self.g(self.err(tj, &y)) <= 0.0 {
                u = law(&y);
                sent += 1;
            } else if j % every == 0 {
                let (y1, reached) = self.jump(tj, y);
                y = y1;
                impulses.push(tj);
                sent += 1;
                // Handed over to (3.1) on ∂Ω: held from the pose after it.
                if reached {
                    u = law(&y);
                }
            }
            poses.push(y);
            let t_next = ((j + 1) as f64 * ts).min(t_stop);
            let pieces = ((t_next - tj) / H_IN).ceil().max(1.0) as usize;
            let h = (t_next - tj) / pieces as f64;
            let held = |_t: f64, yy: &[f64; 3]| [u.0 * yy[2].cos(), u.0 * yy[2].sin(), u.1];
            for _ in 0..pieces {
                y = rk4(&held, 0.0, &y, h);
            }
        }
        (
            ImpRun {
                poses,
                impulses,
                entry: None,
            },
            sent,
        )
    }
}

/// One classical RK4 step of ẏ = f(t, y) from (t, y).
fn rk4(f: &dyn Fn(f64, &[f64; 3]) -> [f64; 3], t: f64, y: &[f64; 3], h: f64) -> [f64; 3] {
    let add =
        |a: &[f64; 3], b: &[f64; 3], c: f64| [a[0] + c * b[0], a[1] + c * b[1], a[2] + c * b[2]];
    let k1 = f(t, y);
    let k2 = f(t + 0.5 * h, &add(y, &k1, 0.5 * h));
    let k3 = f(t + 0.5 * h, &add(y, &k2, 0.5 * h));
    let k4 = f(t + h, &add(y, &k3, h));
    std::array::from_fn(|i| y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
}
