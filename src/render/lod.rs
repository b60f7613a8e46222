//! Level-of-detail polylines for long, growing trails.
//!
//! A trail is stored raw (every sample) plus a stack of simplified copies
//! (Douglas–Peucker, each level within `tol_0·2^k` of the raw curve). Simplification works on
//! fixed-size chunks of raw samples, so appending samples only ever simplifies
//! the newest completed chunk. Points where the mode changes are always kept,
//! so colouring by mode survives simplification.
//!
//! To draw the prefix `raw[0..=i]` at level `k`, draw the level's points for the
//! chunks completed before `i`, then the raw samples from that chunk boundary to
//! `i`; see [`LodTrail::prefix`].

use std::collections::HashSet;
use std::hash::{BuildHasherDefault, Hasher};

use bytemuck::{Pod, Zeroable};

/// Flag in [`LinePoint::style`]: no segment starts at this point (pen up).
pub const PEN_UP: u32 = 1 << 8;

/// One polyline vertex as uploaded to the GPU (16 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct LinePoint {
    /// Position in the draw's local frame (f32, relative to the scene origin).
    pub pos: [f32; 2],
    /// Palette index (low 8 bits) and flags such as [`PEN_UP`].
    pub style: u32,
    /// Arc length from the polyline start as `f32` bits (for dashed lines; 0 otherwise).
    pub arc_bits: u32,
}

impl LinePoint {
    /// A point with palette index `mode`.
    pub fn new(pos: [f32; 2], mode: u32) -> Self {
        LinePoint {
            pos,
            style: mode,
            arc_bits: 0,
        }
    }

    /// A point from which no segment is drawn.
    pub fn pen_up(pos: [f32; 2]) -> Self {
        LinePoint {
            pos,
            style: PEN_UP,
            arc_bits: 0,
        }
    }

    fn mode(&self) -> u32 {
        self.style & 0xFF
    }
}

/// One simplified copy of the trail.
#[derive(Clone, Debug, Default)]
pub struct Level {
    /// Largest distance of this level's polyline from the raw one, in the units of the points.
    pub tolerance: f32,
    /// Simplified points of all completed chunks (chunk `c` ends at raw `(c+1)·chunk`).
    pub points: Vec<LinePoint>,
    /// `chunk_end[c]`: number of points in `points` once chunk `c` is included.
    pub chunk_end: Vec<u32>,
    /// Cells (of side `tolerance`, per mode) that kept segments pass through;
    /// `None` when retrace removal is off for this level.
    covered: Option<HashSet<u64, BuildHasherDefault<CellHasher>>>,
}

impl Level {
    /// Appends the simplified points `pts` of one chunk (`pts[0]` is the previous
    /// chunk's end when `continues`), dropping segments that retrace cells
    /// already drawn in the same mode (they would not change the picture by more
    /// than about one tolerance) and collapsing runs of dropped segments.
    fn append_chunk(&mut self, mut pts: Vec<LinePoint>, continues: bool) {
        if let Some(covered) = &mut self.covered {
            let cell = self.tolerance.max(f32::MIN_POSITIVE);
            for i in 0..pts.len().saturating_sub(1) {
                let (a, b) = (pts[i], pts[i + 1]);
                let cells = segment_cells(a.pos, b.pos, cell, a.mode());
                // A later segment counts as a retrace when each of its cells
                // lies within one cell (3x3 neighbourhood) of a cell of a kept
                // segment. Only kept cells are stored and the neighbourhood is
                // searched when testing: 9x fewer inserts than storing every
                // neighbourhood, and the same answer.
                let near = |&(x, y, m): &(i32, i32, u32)| {
                    covered.contains(&cell_key(x, y, m))
                        || (-1..=1).any(|dx| {
                            (-1..=1).any(|dy| covered.contains(&cell_key(x + dx, y + dy, m)))
                        })
                };
                if cells.iter().all(near) {
                    pts[i].style |= PEN_UP;
                } else {
                    for &(x, y, m) in &cells {
                        covered.insert(cell_key(x, y, m));
                    }
                }
            }
        }
        let mut it = pts.into_iter();
        if continues {
            if let (Some(first), Some(last)) = (it.next(), self.points.last_mut()) {
                last.style = first.style; // the pen state of the chunk's first segment
            }
        }
        let rest: Vec<LinePoint> = it.collect();
        let n = rest.len();
        for (j, p) in rest.into_iter().enumerate() {
            let prev_up = self.points.last().is_some_and(|q| q.style & PEN_UP != 0);
            // p ends a dropped segment; if it starts one too, it draws nothing.
            // The chunk's end point stays: the next chunk continues from it.
            if prev_up && p.style & PEN_UP != 0 && j + 1 < n {
                continue;
            }
            self.points.push(p);
        }
        self.chunk_end.push(self.points.len() as u32);
    }
}

/// Packs a cell and a mode into one key (28 + 28 + 8 bits; coordinates wrap
/// beyond ±2^27 cells, far outside any scene).
fn cell_key(x: i32, y: i32, mode: u32) -> u64 {
    let m28 = (1u64 << 28) - 1;
    (x as u64 & m28) | ((y as u64 & m28) << 28) | (u64::from(mode & 0xFF) << 56)
}

/// A small, fast hasher for [`cell_key`]s (splitmix64 finaliser).
#[derive(Default)]
struct CellHasher(u64);

impl Hasher for CellHasher {
    fn finish(&self) -> u64 {
        self.0
    }

    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(u64::from(b));
        }
    }

    fn write_u64(&mut self, v: u64) {
        let mut z = (self.0 ^ v).wrapping_add(0x9E37_79B9_7F4A_7C15);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        self.0 = z ^ (z >> 31);
    }
}

/// Cells (side `cell`) of points sampled along `a→b` every `cell`, tagged `mode`.
fn segment_cells(a: [f32; 2], b: [f32; 2], cell: f32, mode: u32) -> Vec<(i32, i32, u32)> {
    let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
    let n = ((len / cell).ceil() as usize).clamp(1, 1 << 16);
    let mut out = Vec::with_capacity(n + 1);
    for j in 0..=n {
        let s = j as f32 / n as f32;
        let x = a[0] + s * (b[0] - a[0]);
        let y = a[1] + s * (b[1] - a[1]);
        let key = ((x / cell).floor() as i32, (y / cell).floor() as i32, mode);
        if out.last() != Some(&key) {
            out.push(key);
        }
    }
    out
}

/// A range of segments to draw from one buffer: `first..first+count` instances,
/// instance `j` joins point `j` to point `j+1`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct SegmentRange {
    /// First segment (= first point index).
    pub first: u32,
    /// Number of segments.
    pub count: u32,
}

/// What to draw for a prefix: some segments of a level, then raw segments.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Prefix {
    /// Level used for the completed chunks (`None`: raw only).
    pub level: Option<usize>,
    /// Segments of that level.
    pub level_segments: SegmentRange,
    /// Raw segments after the last completed chunk.
    pub raw_segments: SegmentRange,
}

impl Prefix {
    /// Total number of segment instances.
    pub fn instances(&self) -> u32 {
        self.level_segments.count + self.raw_segments.count
    }
}

/// A growing trail with its simplified levels.
#[derive(Clone, Debug)]
pub struct LodTrail {
    /// The raw samples not yet simplified into every level: from `tail_start`
    /// on (the last point of the last completed chunk, and later ones).
    /// Earlier raw samples are kept by whoever draws them (the GPU buffer of
    /// [`super::gpu::GpuTrail`]), not here: a long trail costs its levels only.
    tail: Vec<LinePoint>,
    /// Index of `tail[0]` among all raw samples.
    tail_start: usize,
    /// Completed chunks.
    completed: usize,
    /// Levels below this one are computed (each level simplifies the one
    /// below) but not kept: no frame will need them ([`LodTrail::storing_from`]).
    stored_from: usize,
    /// Simplified copies, increasing tolerance.
    pub levels: Vec<Level>,
    /// Raw samples per chunk.
    pub chunk: usize,
}

impl LodTrail {
    /// Empty trail with `n_levels` levels of tolerance `base_tolerance·2^k`;
    /// levels `k >= retrace_from` also drop segments that retrace earlier ones
    /// (periodic steady states), so their size stops growing with time.
    pub fn new(base_tolerance: f32, n_levels: usize, chunk: usize, retrace_from: usize) -> Self {
        LodTrail {
            tail: Vec::new(),
            tail_start: 0,
            completed: 0,
            stored_from: 0,
            levels: (0..n_levels)
                .map(|k| Level {
                    tolerance: base_tolerance * (1u32 << k.min(31)) as f32,
                    covered: (k >= retrace_from).then(HashSet::default),
                    ..Level::default()
                })
                .collect(),
            chunk: chunk.max(2),
        }
    }

    /// Keeps only levels `k >= first` (to be set before the first
    /// [`LodTrail::extend`]): finer levels stay empty, and [`LodTrail::prefix`]
    /// draws raw samples where it would have picked one of them. For callers
    /// that know the finest scale they will draw at (headless rendering);
    /// the levels kept are exactly those of a trail that keeps all.
    pub fn storing_from(mut self, first: usize) -> Self {
        self.stored_from = first;
        self
    }

    /// Frees the cells that retrace removal looks segments up in (for a
    /// trail that never retraces, like M's rosette, they are most of its
    /// CPU memory: ~20 B a raw sample). Chunks simplified afterwards are kept
    /// whole at every level; for a trail that is complete, nothing changes.
    pub fn forget_retrace_cells(&mut self) {
        for level in &mut self.levels {
            level.covered = None;
        }
    }

    /// Index of the finest level [`LodTrail::prefix`] would pick for
    /// `max_tolerance` (`None`: raw samples).
    pub fn level_for(&self, max_tolerance: f32) -> Option<usize> {
        self.levels
            .iter()
            .rposition(|l| l.tolerance <= max_tolerance)
    }

    /// Number of completed (simplified) chunks.
    pub fn completed_chunks(&self) -> usize {
        self.completed
    }

    /// Number of raw samples appended so far.
    pub fn len(&self) -> usize {
        self.tail_start + self.tail.len()
    }

    /// Whether no sample was appended yet.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Appends raw points and simplifies every chunk completed by them; the
    /// raw points of completed chunks are then dropped (see `tail`).
    pub fn extend(&mut self, points: impl IntoIterator<Item = LinePoint>) {
        for point in points {
            self.tail.push(point);
            if self.len() > (self.completed_chunks() + 1) * self.chunk {
                self.simplify_next_chunk();
            }
        }
    }

    fn simplify_next_chunk(&mut self) {
        let c = self.completed;
        let lo = c * self.chunk;
        let hi = lo + self.chunk; // inclusive end point
                                  // Cascade: each level simplifies the previous level's points with half
                                  // its tolerance, so the deviation from the raw curve stays below
                                  // tol_0·(2^k − ½) < tol_k while the cost is about twice one level.
        let mut input: Vec<LinePoint> =
            self.tail[lo - self.tail_start..=hi - self.tail_start].to_vec();
        if self.levels.is_empty() {
            return; // no levels: nothing completes, keep every point
        }
        for (k, level) in self.levels.iter_mut().enumerate() {
            let kept = simplify_by_mode(&input, 0.5 * level.tolerance);
            input = kept.into_iter().map(|j| input[j]).collect();
            if k >= self.stored_from {
                // For c > 0 the chunk's first point ends the previous chunk.
                level.append_chunk(input.clone(), c > 0);
            }
        }
        self.completed += 1;
        // The next chunk starts at `hi`: nothing before it is needed again.
        self.tail.drain(..hi - self.tail_start);
        self.tail_start = hi;
    }

    /// Segments to draw for the prefix `raw[0..=upto]`, with the coarsest level
    /// whose tolerance is at most `max_tolerance`.
    pub fn prefix(&self, upto: usize, max_tolerance: f32) -> Prefix {
        let upto = upto.min(self.len().saturating_sub(1));
        let full = (upto / self.chunk).min(self.completed_chunks());
        let level = self
            .level_for(max_tolerance)
            .filter(|&k| full > 0 && k >= self.stored_from);
        match level {
            None => Prefix {
                level: None,
                level_segments: SegmentRange::default(),
                raw_segments: SegmentRange {
                    first: 0,
                    count: upto as u32,
                },
            },
            Some(k) => {
                let n_level_points = self.levels[k].chunk_end[full - 1];
                let start = full * self.chunk;
                Prefix {
                    level: Some(k),
                    level_segments: SegmentRange {
                        first: 0,
                        count: n_level_points.saturating_sub(1),
                    },
                    raw_segments: SegmentRange {
                        first: start as u32,
                        count: (upto - start) as u32,
                    },
                }
            }
        }
    }
}

/// Indices of `pts` to keep: both ends, every mode change, and a Douglas–Peucker
/// simplification of each constant-mode run at `tolerance`.
pub fn simplify_by_mode(pts: &[LinePoint], tolerance: f32) -> Vec<usize> {
    let mut keep = vec![false; pts.len()];
    if pts.is_empty() {
        return Vec::new();
    }
    let mut run_start = 0;
    for j in 1..=pts.len() {
        let boundary = j == pts.len() || pts[j].mode() != pts[j - 1].mode();
        if boundary {
            // run is run_start..j; the next run starts at j (kept too), so the
            // segment (j-1 → j) keeps the colour of j-1.
            let end = j - 1;
            douglas_peucker(pts, run_start, end, tolerance, &mut keep);
            if j < pts.len() {
                keep[j - 1] = true;
                keep[j] = true;
            }
            run_start = j;
        }
    }
    keep.iter()
        .enumerate()
        .filter_map(|(j, &k)| k.then_some(j))
        .collect()
}

/// Marks the points of `pts[first..=last]` kept by Douglas–Peucker (iterative).
fn douglas_peucker(pts: &[LinePoint], first: usize, last: usize, tol: f32, keep: &mut [bool]) {
    keep[first] = true;
    keep[last] = true;
    let tol2 = f64::from(tol) * f64::from(tol);
    let mut stack = vec![(first, last)];
    while let Some((a, b)) = stack.pop() {
        if b <= a + 1 {
            continue;
        }
        let pa = pts[a].pos.map(f64::from);
        let pb = pts[b].pos.map(f64::from);
        let (mut worst, mut worst_d2) = (a, -1.0);
        for (j, p) in pts.iter().enumerate().take(b).skip(a + 1) {
            let d2 = dist2_to_segment(p.pos.map(f64::from), pa, pb);
            if d2 > worst_d2 {
                worst_d2 = d2;
                worst = j;
            }
        }
        if worst_d2 > tol2 {
            keep[worst] = true;
            stack.push((a, worst));
            stack.push((worst, b));
        }
    }
}

fn dist2_to_segment(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let ab = [b[0] - a[0], b[1] - a[1]];
    let ap = [p[0] - a[0], p[1] - a[1]];
    let len2 = ab[0] * ab[0] + ab[1] * ab[1];
    let s = if len2 > 0.0 {
        ((ap[0] * ab[0] + ap[1] * ab[1]) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let d = [ap[0] - s * ab[0], ap[1] - s * ab[1]];
    d[0] * d[0] + d[1] * d[1]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn circle(n: usize) -> Vec<LinePoint> {
        (0..n)
            .map(|i| {
                let a = i as f32 * 0.01;
                LinePoint::new([a.cos(), a.sin()], ((i / 700) % 3) as u32)
            })
            .collect()
    }

    #[test]
    fn prefix_is_continuous_and_keeps_mode_changes() {
        let mut trail = LodTrail::new(1e-4, 8, 256, usize::MAX);
        let pts = circle(5000);
        trail.extend(pts[..1234].iter().copied());
        trail.extend(pts[1234..].iter().copied());
        assert_eq!(trail.completed_chunks(), (5000 - 1) / 256);
        for level in &trail.levels {
            // level ends exactly at the raw chunk boundary
            let c = trail.completed_chunks();
            assert_eq!(level.points.last(), Some(&pts[c * 256]));
            for j in (700..c * 256).step_by(700) {
                assert!(level.points.contains(&pts[j]), "mode change {j} kept");
            }
        }
        let pre = trail.prefix(4000, 1e-2);
        let k = pre.level.unwrap();
        assert!(trail.levels[k].tolerance <= 1e-2);
        assert_eq!(pre.raw_segments.first as usize, (4000 / 256) * 256);
        assert_eq!(
            pre.raw_segments.first + pre.raw_segments.count,
            4000,
            "raw tail reaches the current sample"
        );
        assert!(pre.instances() < 500, "simplified: {}", pre.instances());
        let raw_only = trail.prefix(4000, 1e-9);
        assert_eq!(raw_only.level, None);
        assert_eq!(raw_only.raw_segments.count, 4000);
    }

    /// A trail storing from level 3 has exactly the levels 3.. of one that
    /// stores all, nothing below, and draws raw where a finer level was asked.
    #[test]
    fn storing_from_a_level_keeps_the_same_coarse_levels() {
        let pts = circle(5000);
        let mut all = LodTrail::new(1e-4, 8, 256, 5);
        let mut coarse = LodTrail::new(1e-4, 8, 256, 5).storing_from(3);
        all.extend(pts.iter().copied());
        coarse.extend(pts.iter().copied());
        assert_eq!(coarse.completed_chunks(), all.completed_chunks());
        for k in 0..8 {
            if k < 3 {
                assert!(coarse.levels[k].points.is_empty(), "level {k} not kept");
            } else {
                assert_eq!(coarse.levels[k].points, all.levels[k].points, "level {k}");
                assert_eq!(coarse.levels[k].chunk_end, all.levels[k].chunk_end);
            }
        }
        let tol = all.levels[4].tolerance;
        assert_eq!(coarse.prefix(4000, tol), all.prefix(4000, tol));
        let fine = all.levels[1].tolerance;
        assert_eq!(all.prefix(4000, fine).level, Some(1));
        assert_eq!(coarse.prefix(4000, fine).level, None, "raw instead");
    }

    #[test]
    fn retraced_laps_do_not_grow_coarse_levels() {
        // 50 laps of the same circle, 628 samples per lap.
        let lap: Vec<LinePoint> = circle(628);
        let mut trail = LodTrail::new(1e-3, 6, 512, 3);
        let mut sizes = Vec::new();
        for _ in 0..50 {
            trail.extend(lap.iter().map(|p| LinePoint::new(p.pos, 0)));
            sizes.push(trail.levels[4].points.len());
        }
        // Level 4 (tolerance 1.6e-2) after lap 5 grows by a few points per chunk at most.
        let growth = sizes[49] - sizes[5];
        assert!(
            growth < 4 * (50 * 628 / 512),
            "growth {growth}, sizes {sizes:?}"
        );
        let pre = trail.prefix(trail.len() - 1, 2e-2);
        assert_eq!(pre.level, Some(4));
        assert!(pre.instances() < 1000, "{}", pre.instances());
        // Level 2 (no retrace removal) keeps growing.
        assert!(trail.levels[2].points.len() > 20 * trail.levels[4].points.len() / 10);
    }
}
