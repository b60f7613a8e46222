//! Dormand–Prince 5(4) steps with Hairer's 4th-order dense output.
//!
//! One explicit Runge–Kutta pair (Dormand & Prince 1980; Hairer, Nørsett &
//! Wanner, *Solving ODEs I*, §II.5–6): 7 stages with FSAL, an embedded error
//! estimate for adaptive step-size control, and a continuous extension used
//! for exact sample times and for locating events inside a step.

/// Size of the integrated state: x_M, y_M, θ, ∫(v²+ω²), ∫(|v|+|ω|).
pub const DIM: usize = 5;
/// The first `ERR_DIM` components (the pose) enter the error norm; the
/// quadratures that follow only accumulate.
pub const ERR_DIM: usize = 3;

/// A state vector: the components at [`X_M`], [`Y_M`], [`THETA`],
/// [`EFFORT_L2`] and [`EFFORT_L1`].
pub type State = [f64; DIM];

/// Index of x_M, the world x of the robot's point M, in a [`State`].
pub const X_M: usize = 0;
/// Index of y_M, the world y of the robot's point M, in a [`State`].
pub const Y_M: usize = 1;
/// Index of the heading θ (unwrapped) in a [`State`].
pub const THETA: usize = 2;
/// Index of the quadrature ∫(v²+ω²) dt in a [`State`].
pub const EFFORT_L2: usize = 3;
/// Index of the quadrature ∫(|v|+|ω|) dt in a [`State`].
pub const EFFORT_L1: usize = 4;

const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// One computed step from `t0` to `t0 + h`, with its dense output.
#[derive(Clone, Debug)]
pub struct Step {
    /// Start time.
    pub t0: f64,
    /// Step length (> 0).
    pub h: f64,
    /// State at the end of the step (5th-order solution).
    pub y1: State,
    /// Derivative at the end of the step (FSAL: the next step's first stage).
    pub f1: State,
    /// Scaled RMS error estimate; the step is acceptable when ≤ 1.
    pub err: f64,
    rcont: [State; 5],
}

impl Step {
    /// The dense-output state at `t0 + s·h`, `s ∈ [0, 1]`.
    #[inline]
    pub fn dense(&self, s: f64) -> State {
        let s1 = 1.0 - s;
        let r = &self.rcont;
        std::array::from_fn(|i| {
            r[0][i] + s * (r[1][i] + s1 * (r[2][i] + s * (r[3][i] + s1 * r[4][i])))
        })
    }

    /// The dense-output state at time `t` (clamped into the step).
    pub fn dense_at(&self, t: f64) -> State {
        self.dense(((t - self.t0) / self.h).clamp(0.0, 1.0))
    }

    /// End time t0 + h.
    pub fn t1(&self) -> f64 {
        self.t0 + self.h
    }
}

#[inline]
fn axpy(y: &State, terms: &[(f64, &State)], h: f64) -> State {
    std::array::from_fn(|i| {
        let mut acc = 0.0;
        for (c, k) in terms {
            acc += c * k[i];
        }
        y[i] + h * acc
    })
}

/// Computes one Dormand–Prince step of length `h` from `(t0, y0)`, where
/// `f0 = f(t0, y0)` and tolerances scale the error estimate.
pub fn dopri5_step(
    f: &mut impl FnMut(f64, &State) -> State,
    t0: f64,
    y0: &State,
    f0: &State,
    h: f64,
    rtol: f64,
    atol: f64,
) -> Step {
    let k1 = f0;
    let k2 = f(t0 + C2 * h, &axpy(y0, &[(A21, k1)], h));
    let k3 = f(t0 + C3 * h, &axpy(y0, &[(A31, k1), (A32, &k2)], h));
    let k4 = f(
        t0 + C4 * h,
        &axpy(y0, &[(A41, k1), (A42, &k2), (A43, &k3)], h),
    );
    let k5 = f(
        t0 + C5 * h,
        &axpy(y0, &[(A51, k1), (A52, &k2), (A53, &k3), (A54, &k4)], h),
    );
    let k6 = f(
        t0 + h,
        &axpy(
            y0,
            &[(A61, k1), (A62, &k2), (A63, &k3), (A64, &k4), (A65, &k5)],
            h,
        ),
    );
    let y1 = axpy(
        y0,
        &[(A71, k1), (A73, &k3), (A74, &k4), (A75, &k5), (A76, &k6)],
        h,
    );
    let k7 = f(t0 + h, &y1);

    let mut sum = 0.0;
    for i in 0..ERR_DIM {
        let e = h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
        let sc = atol + rtol * y0[i].abs().max(y1[i].abs());
        sum += (e / sc) * (e / sc);
    }
    let err = (sum / ERR_DIM as f64).sqrt();

    let rcont = {
        let ydiff: State = std::array::from_fn(|i| y1[i] - y0[i]);
        let bspl: State = std::array::from_fn(|i| h * k1[i] - ydiff[i]);
        let r4: State = std::array::from_fn(|i| ydiff[i] - h * k7[i] - bspl[i]);
        let r5: State = std::array::from_fn(|i| {
            h * (D1 * k1[i] + D3 * k3[i] + D4 * k4[i] + D5 * k5[i] + D6 * k6[i] + D7 * k7[i])
        });
        [*y0, ydiff, bspl, r4, r5]
    };
    Step {
        t0,
        h,
        y1,
        f1: k7,
        err,
        rcont,
    }
}

/// The next step size from the error of the last one (elementary controller
/// with safety factor 0.9, growth limited to [0.2, 5]).
pub fn next_step_size(h: f64, err: f64) -> f64 {
    let factor = if err == 0.0 {
        5.0
    } else {
        (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
    };
    h * factor
}

/// Hairer's initial step-size guess for the 5th-order method.
pub fn initial_step(
    f: &mut impl FnMut(f64, &State) -> State,
    t0: f64,
    y0: &State,
    f0: &State,
    rtol: f64,
    atol: f64,
    h_max: f64,
) -> f64 {
    let norm = |v: &State| {
        let mut s = 0.0;
        for i in 0..ERR_DIM {
            let sc = atol + rtol * y0[i].abs();
            s += (v[i] / sc) * (v[i] / sc);
        }
        (s / ERR_DIM as f64).sqrt()
    };
    let d0 = norm(y0);
    let d1 = norm(f0);
    let h0 = if d0 < 1e-5 || d1 < 1e-5 {
        1e-6
    } else {
        0.01 * d0 / d1
    };
    let h0 = h0.min(h_max);
    let y1: State = std::array::from_fn(|i| y0[i] + h0 * f0[i]);
    let f1 = f(t0 + h0, &y1);
    let diff: State = std::array::from_fn(|i| (f1[i] - f0[i]) / h0);
    let d2 = norm(&diff);
    let h1 = if d1.max(d2) <= 1e-15 {
        (h0 * 1e-3).max(1e-6)
    } else {
        (0.01 / d1.max(d2)).powf(0.2)
    };
    (100.0 * h0).min(h1).min(h_max)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// y' = (y1, −y0, 1, 0, 0): a rotation, exact solution known.
    fn rot(_t: f64, y: &State) -> State {
        [y[1], -y[0], 1.0, 0.0, 0.0]
    }

    fn exact(t: f64) -> State {
        [t.sin(), t.cos(), t, 0.0, 0.0]
    }

    #[test]
    fn step_is_fifth_order_and_dense_output_fourth_order() {
        let mut f = rot;
        let errs: Vec<(f64, f64)> = [0.08, 0.04]
            .iter()
            .map(|&h| {
                let y0 = exact(0.3);
                let f0 = f(0.3, &y0);
                let step = dopri5_step(&mut f, 0.3, &y0, &f0, h, 1e-6, 1e-6);
                let end = (step.y1[0] - exact(0.3 + h)[0]).abs();
                let mid = (step.dense(0.37)[0] - exact(0.3 + 0.37 * h)[0]).abs();
                (end, mid)
            })
            .collect();
        // Local error O(h^6) for the step, O(h^5) for the interpolant.
        let order_end = (errs[0].0 / errs[1].0).log2();
        let order_mid = (errs[0].1 / errs[1].1).log2();
        assert!(order_end > 5.6, "step order {order_end}");
        assert!(order_mid > 4.6, "dense order {order_mid}");
    }

    #[test]
    fn dense_output_interpolates_the_endpoints() {
        let mut f = rot;
        let y0 = exact(1.0);
        let f0 = f(1.0, &y0);
        let step = dopri5_step(&mut f, 1.0, &y0, &f0, 0.05, 1e-9, 1e-9);
        assert_eq!(step.dense(0.0), y0);
        for i in 0..DIM {
            assert!((step.dense(1.0)[i] - step.y1[i]).abs() < 1e-15);
        }
    }

    /// The controller: h·clamp(0.9·err^(−1/5), 0.2, 5), and 5h for err = 0.
    #[test]
    fn next_step_size_follows_the_error_and_is_limited() {
        assert_eq!(next_step_size(0.1, 0.0), 0.5);
        assert!((next_step_size(0.1, 1.0) - 0.09).abs() < 1e-15);
        let grown = next_step_size(0.1, 0.5);
        assert!((grown - 0.1 * 0.9 * 0.5_f64.powf(-0.2)).abs() < 1e-15);
        assert!(grown > 0.1);
        assert!((next_step_size(0.1, 1e10) - 0.02).abs() < 1e-15);
        assert!((next_step_size(0.1, 1e-10) - 0.5).abs() < 1e-15);
    }

    /// Hairer's starting step (Hairer, Nørsett & Wanner, *Solving ODEs I*,
    /// II.4), with the exponent 1/5 used here, computed by hand for the
    /// rotation; a state near zero starts from h0 = 1e-6; h_max caps it.
    #[test]
    fn initial_step_is_hairers_guess() {
        let (rtol, atol) = (1e-6, 1e-8);
        let t0 = 0.3;
        let y0 = exact(t0);
        let f0 = rot(t0, &y0);
        let rms = |v: &[f64; 3]| {
            let sc = |i: usize| atol + rtol * y0[i].abs();
            ((0..3).map(|i| (v[i] / sc(i)).powi(2)).sum::<f64>() / 3.0).sqrt()
        };
        let (d0, d1) = (rms(&[y0[0], y0[1], y0[2]]), rms(&[f0[0], f0[1], f0[2]]));
        let h0 = 0.01 * d0 / d1;
        let y1: State = std::array::from_fn(|i| y0[i] + h0 * f0[i]);
        let f1 = rot(t0 + h0, &y1);
        let d2 = rms(&[
            (f1[0] - f0[0]) / h0,
            (f1[1] - f0[1]) / h0,
            (f1[2] - f0[2]) / h0,
        ]);
        let want = (100.0 * h0).min((0.01 / d1.max(d2)).powf(0.2));
        let mut f = rot;
        let got = initial_step(&mut f, t0, &y0, &f0, rtol, atol, 1.0);
        assert!((got - want).abs() <= 1e-12 * want, "{got} vs {want}");
        assert_eq!(initial_step(&mut f, t0, &y0, &f0, rtol, atol, 1e-4), 1e-4);
        // At rest at the origin (d0, d1 < 1e-5): from h0 = 1e-6, with
        // f' = 0 (d2 = 0): max(h0·1e-3, 1e-6) = 1e-6.
        let mut still = |_t: f64, _y: &State| [0.0; DIM];
        let zero = [0.0; DIM];
        assert_eq!(
            initial_step(&mut still, 0.0, &zero, &zero, rtol, atol, 1.0),
            1e-6
        );
    }
}
