#!/usr/bin/env python3
"""The peer a user would otherwise pick: matplotlib (Agg) drawing the scene of
`intertrack render --from 0 --to 4 --fps 30 --size 1280x720 --out dir/`
(world view and error phase plane, trails coloured by mode, the robot, Ωρ,
the reference and predicted paths, grid, legend, HUD text) into 121 PNGs.

Usage:
    intertrack simulate --sample-dt 0.01 --out run.csv -q   # the whole 20 s run
    scripts/matplotlib_frames.py run.csv out_dir/

It updates the artists of one figure per frame (the fast way to animate with
matplotlib), so only drawing and PNG encoding are timed, as in intertrack.
Needs `pip install matplotlib`; used for the README's comparison only.
"""
import csv
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402
from matplotlib.patches import Polygon, Rectangle  # noqa: E402

D, RHO = 0.2, 9.8
MODE_COLOUR = {"inside": "#009e73", "on": "#0072b2", "off": "#d55e00", "sliding": "#cc79a7"}


def main():
    src, out = sys.argv[1], sys.argv[2]
    os.makedirs(out, exist_ok=True)
    with open(src) as f:
        rows = list(csv.DictReader(f))
    col = lambda k: [float(r[k]) for r in rows]
    t, xm, ym, th = col("t"), col("x_m"), col("y_m"), col("theta")
    xn, yn, xp, yp, ex, ey = col("x_n"), col("y_n"), col("x_p"), col("y_p"), col("e_x"), col("e_y")
    modes = [r["mode"] for r in rows]
    dt = t[1] - t[0]

    fig = plt.figure(figsize=(12.8, 7.2), dpi=100)
    world = fig.add_axes([0.03, 0.05, 0.46, 0.9])
    phase = fig.add_axes([0.53, 0.05, 0.46, 0.9])
    for ax in (world, phase):
        ax.grid(True, color="#dddddd", linewidth=0.8)
        ax.set_aspect("equal")
    world.set_xlim(-0.3, 0.5)
    world.set_ylim(-0.3, 0.5)
    world.set_xlabel("x [m]")
    world.set_ylabel("y [m]")
    world.set_title("paper")
    r = 1.0 / RHO
    phase.set_xlim(-1.3 * r, 1.3 * r)
    phase.set_ylim(-1.3 * r, 1.3 * r)
    phase.set_xlabel("e_x [m]")
    phase.set_ylabel("e_y [m]")
    phase.set_title("error phase plane (e_x, e_y): r_NP in the body frame")
    phase.add_patch(Rectangle((-r, -r), 2 * r, 2 * r, facecolor="#009e7315", edgecolor="#009e73"))
    circle = [(r * math.cos(a / 100 * 2 * math.pi), r * math.sin(a / 100 * 2 * math.pi)) for a in range(101)]
    phase.plot(*zip(*circle), color="#aaaaaa", linewidth=1)

    t_end = t[-1]
    ref = [(0.1 - 0.1 * math.cos(s / 1024 * t_end), 0.1 * math.sin(s / 1024 * t_end)) for s in range(1025)]
    world.plot(*zip(*ref), color="#bbbbbb", linewidth=1)
    world.plot(xn, yn, "--", color="#777777", linewidth=1, label="predicted path")
    m_line, = world.plot([], [], color="#555555", linewidth=1, label="M")
    p_line, = world.plot([], [], color="#999999", linewidth=1.5, label="P")
    n_trail = LineCollection([], linewidths=2)
    world.add_collection(n_trail)
    e_trail = LineCollection([], linewidths=2)
    phase.add_collection(e_trail)
    e_dot, = phase.plot([], [], "o", color="#009e73", markeredgecolor="k")
    n_dot, = world.plot([], [], "o", color="#009e73", markeredgecolor="k")
    body = Polygon([[0, 0]], closed=True, facecolor="#dddddd", edgecolor="k")
    box = Polygon([[0, 0]], closed=True, facecolor="#009e7312", edgecolor="#009e73")
    world.add_patch(box)
    world.add_patch(body)
    for mode, colour in MODE_COLOUR.items():
        world.plot([], [], color=colour, linewidth=2, label=f"N: {mode}")
    world.legend(loc="upper left", fontsize=8, ncol=3)
    hud = world.text(0.98, 0.98, "", transform=world.transAxes, ha="right", va="top",
                     bbox=dict(facecolor="white", edgecolor="#cccccc"))
    ehud = phase.text(0.98, 0.98, "", transform=phase.transAxes, ha="right", va="top",
                      bbox=dict(facecolor="white", edgecolor="#cccccc"))

    def segments(xs, ys, upto):
        segs = [[(xs[i], ys[i]), (xs[i + 1], ys[i + 1])] for i in range(upto)]
        return segs, [MODE_COLOUR[modes[i]] for i in range(upto)]

    frames = int(4.0 * 30) + 1
    for k in range(frames):
        i = min(int(round(k / 30 / dt)), len(rows) - 1)
        m_line.set_data(xm[: i + 1], ym[: i + 1])
        p_line.set_data(xp[: i + 1], yp[: i + 1])
        segs, colours = segments(xn, yn, i)
        n_trail.set_segments(segs)
        n_trail.set_color(colours)
        segs, colours = segments(ex, ey, i)
        e_trail.set_segments(segs)
        e_trail.set_color(colours)
        e_dot.set_data([ex[i]], [ey[i]])
        n_dot.set_data([xn[i]], [yn[i]])
        c, s = math.cos(th[i]), math.sin(th[i])
        corners = [(-0.07, -0.06), (0.1, -0.06), (0.1, 0.06), (-0.07, 0.06)]
        body.set_xy([(xm[i] + c * a - s * b, ym[i] + s * a + c * b) for a, b in corners])
        box.set_xy([(xn[i] + c * a - s * b, yn[i] + s * a + c * b)
                    for a, b in [(-r, -r), (r, -r), (r, r), (-r, r)]])
        hud.set_text(f"t = {t[i]:.2f} s\n|NP| = {math.hypot(xp[i] - xn[i], yp[i] - yn[i]):.3f} m")
        ehud.set_text(f"e = ({ex[i]:+.3f}, {ey[i]:+.3f})")
        fig.savefig(os.path.join(out, f"frame_{k:05}.png"))


if __name__ == "__main__":
    main()
