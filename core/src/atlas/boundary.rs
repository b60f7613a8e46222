//! Where Theorem 1's condition (3.3) changes truth in the swept plane.
//!
//! (3.3) reads 2ρ·v_max·T < k1 ∨ |d|k2. Its two readings (printed: max;
//! the proof: min) are evaluated on a fine grid of the plane — every point
//! is a real scenario built with the same overrides as the cells, so any key
//! that enters the condition (k1, k2, ρ, T, d, the reference's v_max) is
//! covered — and the zero level of each margin is traced by marching
//! squares, interpolated linearly in the axes' own scales.

use rayon::prelude::*;

use super::Sweep;
use crate::sim::TheoremCheck;

/// Grid points per axis on which the heatmaps (CLI, app, Python) trace the
/// (3.3) boundary.
pub const BOUNDARY_RESOLUTION: usize = 129;

/// The boundary curves of one reading, in axis units: polylines.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Curves {
    /// Each polyline as (x, y) points in axis units. For a one-axis sweep,
    /// each is a vertical segment at the crossing, y from 0 to 1.
    pub lines: Vec<Vec<[f64; 2]>>,
    /// Whether the condition holds somewhere in the plane.
    pub holds_somewhere: bool,
    /// Whether it fails somewhere.
    pub fails_somewhere: bool,
}

/// Both readings of (3.3) over a sweep's plane.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Boundary {
    /// The proof's reading, 2ρ v_max T < min(k1, |d|k2) (drawn solid).
    pub proof: Curves,
    /// The printed reading, 2ρ v_max T < max(k1, |d|k2) (drawn dashed).
    pub printed: Curves,
}

/// Traces both boundaries on a grid of `resolution` points per axis
/// (at least 2; points whose scenario is invalid count as "no value").
pub fn boundary(sweep: &Sweep, resolution: usize) -> Boundary {
    let res = resolution.max(2);
    let (gx, gy) = (res, if sweep.y.is_some() { res } else { 1 });
    // The grid spans the drawn extent: from the first cell's outer edge to
    // the last one's (half a cell beyond the first and last values).
    let half = |a: Option<&crate::atlas::Axis>| a.map_or(0.0, |a| 0.5 / (a.n - 1) as f64);
    let (hx, hy) = (half(Some(&sweep.x)), half(sweep.y.as_ref()));
    let span = |i: usize, n: usize, h: f64| {
        if n == 1 {
            0.0
        } else {
            -h + (1.0 + 2.0 * h) * i as f64 / (n - 1) as f64
        }
    };
    let frac_x = |i: usize| span(i, gx, hx);
    let frac_y = |j: usize| span(j, gy, hy);
    let margins: Vec<Option<[f64; 2]>> = (0..gx * gy)
        .into_par_iter()
        .with_min_len(64)
        .map(|k| {
            let (i, j) = (k % gx, k / gx);
            let xv = sweep.x.at_fraction(frac_x(i));
            let yv = sweep.y.as_ref().map(|y| y.at_fraction(frac_y(j)));
            let scenario = sweep.template().instantiate(&sweep.sets_at(xv, yv)).ok()?;
            let th = TheoremCheck::evaluate(&scenario.problem);
            Some([th.margin_printed, th.margin_proof])
        })
        .collect();
    let curves = |which: usize| -> Curves {
        let field: Vec<Option<f64>> = margins.iter().map(|m| m.map(|m| m[which])).collect();
        let holds_somewhere = field.iter().flatten().any(|&m| m > 0.0);
        let fails_somewhere = field.iter().flatten().any(|&m| m <= 0.0);
        let lines_in_fractions = if gy == 1 {
            crossings_1d(&field)
                .into_iter()
                .map(|s| vec![[s, 0.0], [s, 1.0]])
                .collect()
        } else {
            march(&field, gx, gy)
        };
        let to_axes = |p: [f64; 2]| -> [f64; 2] {
            let x = sweep.x.at_fraction(-hx + (1.0 + 2.0 * hx) * p[0]);
            let y = match &sweep.y {
                Some(y) => y.at_fraction(-hy + (1.0 + 2.0 * hy) * p[1]),
                None => p[1],
            };
            [x, y]
        };
        Curves {
            lines: lines_in_fractions
                .into_iter()
                .map(|l| l.into_iter().map(to_axes).collect())
                .collect(),
            holds_somewhere,
            fails_somewhere,
        }
    };
    Boundary {
        printed: curves(0),
        proof: curves(1),
    }
}

/// Zero crossings of a sampled function on [0, 1], as fractions.
fn crossings_1d(f: &[Option<f64>]) -> Vec<f64> {
    let n = f.len();
    let mut out = Vec::new();
    for i in 0..n.saturating_sub(1) {
        if let (Some(a), Some(b)) = (f[i], f[i + 1]) {
            if (a > 0.0) != (b > 0.0) {
                let t = a / (a - b);
                out.push((i as f64 + t) / (n - 1) as f64);
            }
        }
    }
    out
}

/// An edge of the grid: horizontal from (i, j) to (i+1, j), or vertical
/// from (i, j) to (i, j+1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
struct Edge {
    vertical: bool,
    i: usize,
    j: usize,
}

/// Marching squares for the level 0 of `f` (gx × gy, x fastest), chained
/// into polylines; points in fractions of the axes.
fn march(f: &[Option<f64>], gx: usize, gy: usize) -> Vec<Vec<[f64; 2]>> {
    let at = |i: usize, j: usize| f[j * gx + i];
    let (sx, sy) = ((gx - 1) as f64, (gy - 1) as f64);
    let point = |e: Edge| -> [f64; 2] {
        let (a, b) = if e.vertical {
            (at(e.i, e.j), at(e.i, e.j + 1))
        } else {
            (at(e.i, e.j), at(e.i + 1, e.j))
        };
        let (a, b) = (a.unwrap_or(0.0), b.unwrap_or(0.0));
        let t = if a != b { a / (a - b) } else { 0.5 };
        if e.vertical {
            [e.i as f64 / sx, (e.j as f64 + t) / sy]
        } else {
            [(e.i as f64 + t) / sx, e.j as f64 / sy]
        }
    };
    let mut segments: Vec<(Edge, Edge)> = Vec::new();
    for j in 0..gy - 1 {
        for i in 0..gx - 1 {
            let (Some(v00), Some(v10), Some(v11), Some(v01)) =
                (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1))
            else {
                continue;
            };
            let pos = |v: f64| v > 0.0;
            // Edges of the square, counter-clockwise from the bottom.
            let bottom = Edge {
                vertical: false,
                i,
                j,
            };
            let right = Edge {
                vertical: true,
                i: i + 1,
                j,
            };
            let top = Edge {
                vertical: false,
                i,
                j: j + 1,
            };
            let left = Edge {
                vertical: true,
                i,
                j,
            };
            let mut crossed = Vec::with_capacity(4);
            for (edge, a, b) in [
                (bottom, v00, v10),
                (right, v10, v11),
                (top, v01, v11),
                (left, v00, v01),
            ] {
                if pos(a) != pos(b) {
                    crossed.push(edge);
                }
            }
            match crossed.len() {
                2 => segments.push((crossed[0], crossed[1])),
                4 => {
                    // Saddle: decide by the centre value.
                    let centre = 0.25 * (v00 + v10 + v11 + v01);
                    if pos(centre) == pos(v00) {
                        segments.push((bottom, right));
                        segments.push((top, left));
                    } else {
                        segments.push((bottom, left));
                        segments.push((right, top));
                    }
                }
                _ => {}
            }
        }
    }
    chain(&segments)
        .into_iter()
        .map(|l| l.into_iter().map(point).collect())
        .collect()
}

/// Joins segments that share an edge into polylines.
fn chain(segments: &[(Edge, Edge)]) -> Vec<Vec<Edge>> {
    use std::collections::BTreeMap;
    let mut at_edge: BTreeMap<Edge, Vec<usize>> = BTreeMap::new();
    for (k, (a, b)) in segments.iter().enumerate() {
        at_edge.entry(*a).or_default().push(k);
        at_edge.entry(*b).or_default().push(k);
    }
    let mut used = vec![false; segments.len()];
    let mut lines = Vec::new();
    let next_from = |edge: Edge, used: &[bool]| -> Option<usize> {
        at_edge.get(&edge)?.iter().copied().find(|&k| !used[k])
    };
    // Start at open ends first (edges with one segment), then closed loops.
    let mut starts: Vec<usize> = (0..segments.len()).collect();
    starts.sort_by_key(|&k| {
        let (a, b) = segments[k];
        let open = at_edge[&a].len() == 1 || at_edge[&b].len() == 1;
        (!open, k)
    });
    for k0 in starts {
        if used[k0] {
            continue;
        }
        used[k0] = true;
        let (a, b) = segments[k0];
        let (mut line, mut end) = if at_edge[&b].len() == 1 {
            (vec![b, a], a)
        } else {
            (vec![a, b], b)
        };
        while let Some(k) = next_from(end, &used) {
            used[k] = true;
            let (p, q) = segments[k];
            end = if p == end { q } else { p };
            line.push(end);
        }
        lines.push(line);
    }
    lines
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_straight_boundary_is_one_line_at_the_right_place() {
        // f = x − 0.3 on a 11 × 5 grid: the line x = 0.3 from bottom to top.
        let (gx, gy) = (11, 5);
        let f: Vec<Option<f64>> = (0..gx * gy)
            .map(|k| Some((k % gx) as f64 / 10.0 - 0.3))
            .collect();
        let lines = march(&f, gx, gy);
        assert_eq!(lines.len(), 1);
        assert_eq!(lines[0].len(), gy);
        for p in &lines[0] {
            assert!((p[0] - 0.3).abs() < 1e-12, "{p:?}");
        }
    }

    #[test]
    fn a_circle_closes_on_itself() {
        let (gx, gy) = (41, 41);
        let f: Vec<Option<f64>> = (0..gx * gy)
            .map(|k| {
                let (x, y) = ((k % gx) as f64 / 40.0 - 0.5, (k / gx) as f64 / 40.0 - 0.5);
                Some(0.3 - (x * x + y * y).sqrt())
            })
            .collect();
        let lines = march(&f, gx, gy);
        assert_eq!(lines.len(), 1);
        let l = &lines[0];
        assert_eq!(l.first(), l.last(), "a closed loop");
        for p in l {
            let r = ((p[0] - 0.5).powi(2) + (p[1] - 0.5).powi(2)).sqrt();
            assert!((r - 0.3).abs() < 2e-3, "{r}");
        }
    }

    #[test]
    fn one_axis_crossings_interpolate() {
        let f = [Some(1.0), Some(0.5), Some(-0.5), Some(-1.0)];
        let c = crossings_1d(&f);
        assert_eq!(c.len(), 1);
        assert!((c[0] - 0.5).abs() < 1e-15);
    }
}
