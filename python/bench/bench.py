"""Speed of the Python package (a benchmark, not a test).

    .venv/bin/pip install scipy            # for the comparison only
    INTERTRACK_BIN=target/release/intertrack .venv/bin/python python/bench/bench.py

1. ``intertrack.simulate`` on the 200-s sliding run (θ0 = 2, dt = 0.01:
   20 001 samples, every column) against the same closed loop through
   SciPy's ``solve_ivp(DOP853, rtol=1e-11, atol=1e-12)`` with events (the
   box ∂Ωρ and the schedule's switching times), in this interpreter; and
   against the core's own ``simulate`` timed in Rust (no arrays).
2. A 64 × 64 sweep (period × duty, θ0 = 2, t_end = 20) from Python and from
   the CLI, on every core.

Prints medians (and minima: on a shared machine the least disturbed run)
and ratios; the two sides of each comparison run interleaved.
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import time

import numpy as np

import intertrack as it

REPEATS = int(os.environ.get("BENCH_REPEATS", "15"))
SWEEPS = int(os.environ.get("BENCH_SWEEPS", "5"))


def median_time(fn, repeats):
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times), times


def scipy_sliding(t_end=200.0, dt=0.01, rtol=1e-11, atol=1e-12):
    """The paper's closed loop from θ0 = 2 with solve_ivp(DOP853) and events.

    Same model and laws as the core: unicycle, N = M + d(cos θ, sin θ),
    ẽ = R(θ)ᵀ(P − N), inside Ωρ (ρ max|ẽ| ≤ 1) v = k1 ẽx + h1,
    ω = k2 ẽy sign d + h2/d; outside, gains k/Δ on [kT, kT + Δ) and no input
    for the rest of the period. Integration restarts at every schedule
    switching time and at every crossing of ∂Ωρ (a terminal event). Sliding on
    ∂Ωρ (the field points into the face from both sides) is not resolved as a
    Filippov solution: when a crossing comes back at once, the rest of that
    segment is integrated with the law inside (a cheap stand-in: this is a
    speed comparison).
    """
    from scipy.integrate import solve_ivp

    d, k1, k2, rho, period, width = 0.2, 0.2, 1.0, 9.8, 0.1, 0.07
    sd = np.sign(d)

    def kin(t, y):
        xm, ym, th = y[0], y[1], y[2]
        c, s = np.cos(th), np.sin(th)
        xn, yn = xm + d * c, ym + d * s
        xp, yp = 0.1 - 0.1 * np.cos(t), 0.1 * np.sin(t)
        vxp, vyp = 0.1 * np.sin(t), 0.1 * np.cos(t)
        ex = c * (xp - xn) + s * (yp - yn)
        ey = -s * (xp - xn) + c * (yp - yn)
        h1 = c * vxp + s * vyp
        h2 = -s * vxp + c * vyp
        return c, s, ex, ey, h1, h2

    def field(a, b):
        def f(t, y):
            c, s, ex, ey, h1, h2 = kin(t, y)
            v = a * ex + h1
            w = b * ey * sd + h2 / d
            return [v * c, v * s, w]

        return f

    def zero(t, y):
        return [0.0, 0.0, 0.0]

    def g(t, y):
        _, _, ex, ey, _, _ = kin(t, y)
        return rho * max(abs(ex), abs(ey)) - 1.0

    g.terminal = True

    inside_f = field(k1, k2)
    on_f = field(k1 / width, k2 / width)
    samples = np.arange(int(t_end / dt + 1e-9) + 1) * dt
    states = np.empty((samples.size, 3))
    filled = 0
    t, y = 0.0, np.array([-0.1, 0.0, 2.0])
    forced = None  # the regime after a crossing: the other side of the face

    def emit(sol, upto):
        nonlocal filled
        k = filled
        while k < samples.size and samples[k] <= upto + 1e-15:
            k += 1
        if k > filled:
            states[filled:k] = sol(samples[filled:k]).T
            filled = k

    while t < t_end:
        k = np.floor(t / period + 1e-12)
        phase_on = t - k * period < width - 1e-12
        seg_end = min(k * period + (width if phase_on else period), t_end)
        if seg_end - t < 1e-13:
            seg_end = min(seg_end + (period - width if phase_on else width), t_end)
        inside = (g(t, y) < 0.0) if forced is None else forced
        forced = None
        f = inside_f if inside else (on_f if phase_on else zero)
        sol = solve_ivp(
            f, (t, seg_end), y, method="DOP853", rtol=rtol, atol=atol,
            events=g, dense_output=True,
        )
        if sol.t_events[0].size and sol.t_events[0][0] - t > 1e-9:
            te = sol.t_events[0][0]
            emit(sol.sol, te)
            t, y = te, sol.y_events[0][0]
            forced = not inside
            continue
        if sol.t_events[0].size:
            # Chattering at once: the stand-in for sliding (see the docstring).
            sol = solve_ivp(inside_f, (t, seg_end), y, method="DOP853", rtol=rtol, atol=atol, dense_output=True)
        emit(sol.sol, seg_end)
        t, y = seg_end, sol.y[:, -1]
    # Every column, as the CSV has them.
    th = states[:, 2]
    c, s = np.cos(th), np.sin(th)
    xn, yn = states[:, 0] + d * c, states[:, 1] + d * s
    xp, yp = 0.1 - 0.1 * np.cos(samples), 0.1 * np.sin(samples)
    ex = c * (xp - xn) + s * (yp - yn)
    ey = -s * (xp - xn) + c * (yp - yn)
    return {"t": samples, "x_m": states[:, 0], "y_m": states[:, 1], "theta": th, "x_n": xn, "y_n": yn,
            "x_p": xp, "y_p": yp, "e_x": ex, "e_y": ey, "lyapunov": 0.5 * (ex * ex + ey * ey)}


def main():
    sc = it.Scenario.shipped("sliding").set(t_end=200, sample_dt=0.01)
    run = it.simulate(sc)
    assert len(run) == 20001
    # Interleaved, so that both see the same load on a shared machine.
    py_times, native = [], []
    for _ in range(REPEATS):
        py_times.append(median_time(lambda: it.simulate(sc), 1)[0])
        native.extend(it._core._simulate_native_seconds(sc, 1))
    py_med, native_med = statistics.median(py_times), statistics.median(native)
    print(f"intertrack.simulate, sliding 200 s, 20 001 samples: median {py_med * 1e3:.2f} ms, "
          f"min {min(py_times) * 1e3:.2f} ms over {REPEATS}")
    print(f"core simulate in Rust (no arrays):                  median {native_med * 1e3:.2f} ms, "
          f"min {min(native) * 1e3:.2f} ms (Python/Rust: median {py_med / native_med:.3f}, "
          f"min {min(py_times) / min(native):.3f})")
    try:
        import scipy  # noqa: F401
    except ImportError:
        print("scipy is not installed: skipping the solve_ivp comparison (pip install scipy)")
    else:
        ref = scipy_sliding()
        sp_med, _ = median_time(scipy_sliding, 3)
        dev = max(np.max(np.abs(ref[k] - run[k])) for k in ("x_m", "y_m", "x_n", "y_n"))
        print(f"SciPy solve_ivp(DOP853, rtol=1e-11) with events:     median {sp_med:.3f} s over 3 "
              f"(SciPy/intertrack = {sp_med / py_med:.0f}x; largest |Δ position| vs intertrack {dev:.2e} m)")

    base = it.Scenario.paper().set(theta0=2)
    x, y = "period=0.02:0.5:64", "duty=0.1:0.9:64"
    it.sweep(base, x, y)
    binary = os.environ.get("INTERTRACK_BIN")
    cmd = [binary or "", "sweep", "--set", "theta0=2", "--x", x, "--y", y, "-q", "--out", os.devnull]
    sweeps, clis = [], []
    for _ in range(SWEEPS):
        sweeps.append(median_time(lambda: it.sweep(base, x, y), 1)[0])
        if binary:
            clis.append(median_time(lambda: subprocess.run(cmd, check=True), 1)[0])
    sw_med = statistics.median(sweeps)
    print(f"intertrack.sweep 64 x 64 (t_end 20) from Python:     median {sw_med:.3f} s, "
          f"min {min(sweeps):.3f} s over {SWEEPS}")
    if binary:
        cli_med = statistics.median(clis)
        print(f"intertrack sweep (CLI), same:                       median {cli_med:.3f} s, "
              f"min {min(clis):.3f} s (Python/CLI: median {sw_med / cli_med:.3f}, min {min(sweeps) / min(clis):.3f})")
    else:
        print("INTERTRACK_BIN is not set: skipping the CLI sweep", file=sys.stderr)


if __name__ == "__main__":
    main()
