//! Which parts of the window changed since the last frame.
//!
//! egui rebuilds every shape every frame, and egui-wgpu draws them all: on a
//! CPU rasterizer (lavapipe) that is the frame's cost, about 1.4 windows of
//! textured fragments at 1280×800. Most of them are the same as last frame.
//! [`DamageTracker`] compares this frame's shapes with the last frame's, one
//! by one in paint order, and returns the pixel rectangles where they differ
//! (the old and the new shape's extent, each clipped to its clip rectangle),
//! plus the extent of shapes showing a texture whose content changed (the
//! scene, the atlas). A pixel outside them is covered by the same shapes in
//! the same order as last frame, so it would be drawn to the same value: the
//! app redraws only the rectangles (`ui::canvas`).

use egui::epaint::{ClippedShape, Shape};
use egui::{Pos2, Rect, TextureId};

/// A rectangle of whole physical pixels, `[x0, y0, x1, y1)`.
pub type PxRect = [u32; 4];

/// At most this many rectangles are returned; more are merged.
const MAX_RECTS: usize = 8;
/// Pixels added around each shape's extent (egui feathers edges by one
/// pixel; the rest is margin for rounding).
const MARGIN_PX: f32 = 2.0;
/// Above this fraction of the window, everything is redrawn.
const FULL_FRACTION: f64 = 0.75;

/// What to redraw this frame.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Damage {
    /// The whole window (first frame, new size or scale, font texture
    /// changed, or most of the window changed).
    Full,
    /// Only these rectangles (none: nothing changed). Disjoint.
    Rects(Vec<PxRect>),
}

/// Remembers the last frame's shapes. See the module documentation.
#[derive(Default)]
pub struct DamageTracker {
    last: Vec<ClippedShape>,
    /// Size in pixels and pixels per point of the last frame.
    last_screen: Option<([u32; 2], u32)>,
}

impl DamageTracker {
    /// Compares `shapes` (this frame's, in paint order) with the last
    /// frame's and remembers them. `size_px` and `pixels_per_point` describe
    /// the window; `changed(id)` says whether texture `id`'s content changed
    /// since the last frame; `invalidate` forces [`Damage::Full`].
    pub fn update(
        &mut self,
        shapes: &[ClippedShape],
        size_px: [u32; 2],
        pixels_per_point: f32,
        changed: impl Fn(TextureId) -> bool,
        invalidate: bool,
    ) -> Damage {
        let screen = (size_px, pixels_per_point.to_bits());
        let same_screen = self.last_screen == Some(screen);
        let damage = if invalidate || !same_screen {
            Damage::Full
        } else {
            diff(&self.last, shapes, size_px, pixels_per_point, &changed)
        };
        self.last_screen = Some(screen);
        self.last.clear();
        self.last.extend_from_slice(shapes);
        damage
    }

    /// Forgets the last frame: the next one is [`Damage::Full`].
    pub fn invalidate(&mut self) {
        self.last_screen = None;
    }
}

fn diff(
    last: &[ClippedShape],
    shapes: &[ClippedShape],
    size_px: [u32; 2],
    ppp: f32,
    changed: &impl Fn(TextureId) -> bool,
) -> Damage {
    let mut rects: Vec<PxRect> = Vec::new();
    let mut add = |s: &ClippedShape| {
        if let Some(r) = extent_px(s, size_px, ppp) {
            rects.push(r);
        }
    };
    for i in 0..last.len().max(shapes.len()) {
        let (old, new) = (last.get(i), shapes.get(i));
        if [old, new]
            .into_iter()
            .flatten()
            .any(|s| has_callback(&s.shape))
        {
            return Damage::Full;
        }
        match (old, new) {
            (Some(a), Some(b)) if a == b => {
                if shows_changed_texture(&b.shape, changed) {
                    add(b);
                }
            }
            _ => {
                old.into_iter().chain(new).for_each(&mut add);
            }
        }
    }
    let rects = merge(rects, MAX_RECTS);
    let area: u64 = rects.iter().map(|r| area(*r)).sum();
    let window = u64::from(size_px[0]) * u64::from(size_px[1]);
    if area as f64 > FULL_FRACTION * window as f64 {
        Damage::Full
    } else {
        Damage::Rects(rects)
    }
}

fn has_callback(shape: &Shape) -> bool {
    match shape {
        Shape::Callback(_) => true,
        Shape::Vec(shapes) => shapes.iter().any(has_callback),
        _ => false,
    }
}

fn shows_changed_texture(shape: &Shape, changed: &impl Fn(TextureId) -> bool) -> bool {
    match shape {
        Shape::Vec(shapes) => shapes.iter().any(|s| shows_changed_texture(s, changed)),
        _ => changed(shape.texture_id()),
    }
}

/// The pixels a clipped shape can touch (`None`: none).
fn extent_px(s: &ClippedShape, size_px: [u32; 2], ppp: f32) -> Option<PxRect> {
    let ordered = |r: Rect| r.min.x <= r.max.x && r.min.y <= r.max.y;
    let bounds = s.shape.visual_bounding_rect();
    if !ordered(bounds) {
        return None; // Rect::NOTHING: nothing visible
    }
    let r = s
        .transform_after_tessellation
        .mul_rect(bounds)
        .intersect(s.clip_rect);
    if !ordered(r) || !r.is_finite() {
        return None;
    }
    let clamp = |v: f32, hi: u32| v.clamp(0.0, hi as f32) as u32;
    let (min, max) = (r.min.to_vec2() * ppp, r.max.to_vec2() * ppp);
    let px = [
        clamp((min.x - MARGIN_PX).floor(), size_px[0]),
        clamp((min.y - MARGIN_PX).floor(), size_px[1]),
        clamp((max.x + MARGIN_PX).ceil(), size_px[0]),
        clamp((max.y + MARGIN_PX).ceil(), size_px[1]),
    ];
    (px[0] < px[2] && px[1] < px[3]).then_some(px)
}

fn area(r: PxRect) -> u64 {
    u64::from(r[2] - r[0]) * u64::from(r[3] - r[1])
}

fn union(a: PxRect, b: PxRect) -> PxRect {
    [
        a[0].min(b[0]),
        a[1].min(b[1]),
        a[2].max(b[2]),
        a[3].max(b[3]),
    ]
}

fn overlap(a: PxRect, b: PxRect) -> bool {
    a[0] < b[2] && b[0] < a[2] && a[1] < b[3] && b[1] < a[3]
}

/// Merges overlapping rectangles until none overlap, then the pair whose
/// union adds the least area until at most `max` are left.
fn merge(mut rects: Vec<PxRect>, max: usize) -> Vec<PxRect> {
    loop {
        let mut merged = false;
        let mut i = 0;
        while i < rects.len() {
            let mut j = i + 1;
            while j < rects.len() {
                if overlap(rects[i], rects[j]) {
                    rects[i] = union(rects[i], rects.swap_remove(j));
                    merged = true;
                    j = i + 1;
                } else {
                    j += 1;
                }
            }
            i += 1;
        }
        if rects.len() <= max && !merged {
            return rects;
        }
        if rects.len() > max {
            let mut best = (u64::MAX, 0, 1);
            for i in 0..rects.len() {
                for j in i + 1..rects.len() {
                    let (a, b) = (rects[i], rects[j]);
                    let cost = area(union(a, b)).saturating_sub(area(a) + area(b));
                    if cost < best.0 {
                        best = (cost, i, j);
                    }
                }
            }
            let (_, i, j) = best;
            rects[i] = union(rects[i], rects.swap_remove(j));
        }
    }
}

/// `r` (pixels) as an egui rectangle in points.
pub fn points_from_px(r: PxRect, pixels_per_point: f32) -> Rect {
    let p = |x: u32, y: u32| Pos2::new(x as f32, y as f32) / pixels_per_point;
    Rect::from_min_max(p(r[0], r[1]), p(r[2], r[3]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use egui::epaint::{RectShape, TextureId};
    use egui::{Color32, CornerRadius, Vec2};

    fn rect_shape(x: f32, y: f32, w: f32, h: f32, color: Color32) -> ClippedShape {
        let r = Rect::from_min_size(Pos2::new(x, y), Vec2::new(w, h));
        ClippedShape {
            clip_rect: Rect::from_min_size(Pos2::ZERO, Vec2::new(1000.0, 1000.0)),
            shape: Shape::Rect(RectShape::filled(r, CornerRadius::ZERO, color)),
            transform_after_tessellation: Default::default(),
        }
    }

    fn update(t: &mut DamageTracker, shapes: &[ClippedShape]) -> Damage {
        t.update(shapes, [800, 600], 1.0, |_| false, false)
    }

    #[test]
    fn the_first_frame_and_a_new_size_are_full() {
        let mut t = DamageTracker::default();
        let shapes = [rect_shape(0.0, 0.0, 10.0, 10.0, Color32::RED)];
        assert_eq!(update(&mut t, &shapes), Damage::Full);
        assert_eq!(update(&mut t, &shapes), Damage::Rects(vec![]));
        assert_eq!(
            t.update(&shapes, [801, 600], 1.0, |_| false, false),
            Damage::Full
        );
        assert_eq!(
            t.update(&shapes, [801, 600], 2.0, |_| false, false),
            Damage::Full
        );
        assert_eq!(
            t.update(&shapes, [801, 600], 2.0, |_| false, true),
            Damage::Full
        );
        t.invalidate();
        assert_eq!(
            t.update(&shapes, [801, 600], 2.0, |_| false, false),
            Damage::Full
        );
    }

    #[test]
    fn a_changed_shape_damages_its_old_and_new_extent_with_a_margin() {
        let mut t = DamageTracker::default();
        let bg = rect_shape(0.0, 0.0, 800.0, 600.0, Color32::GRAY);
        update(
            &mut t,
            &[bg.clone(), rect_shape(10.0, 10.0, 5.0, 5.0, Color32::RED)],
        );
        let moved = [bg.clone(), rect_shape(100.0, 10.0, 5.0, 5.0, Color32::RED)];
        let mut rects = match update(&mut t, &moved) {
            Damage::Rects(r) => r,
            Damage::Full => panic!("full"),
        };
        rects.sort();
        assert_eq!(rects, vec![[8, 8, 17, 17], [98, 8, 107, 17]]);
        // Same shapes, same frame: nothing to redraw.
        assert_eq!(update(&mut t, &moved), Damage::Rects(vec![]));
        // The clip rectangle bounds the damage.
        let mut clipped = moved.clone();
        clipped[1].clip_rect = Rect::from_min_size(Pos2::new(0.0, 0.0), Vec2::new(102.0, 600.0));
        clipped[1].shape = rect_shape(90.0, 10.0, 40.0, 5.0, Color32::BLUE).shape;
        assert_eq!(
            update(&mut t, &clipped),
            Damage::Rects(vec![[88, 8, 107, 17]])
        );
        // A shape added or removed at the end damages its own extent.
        let fewer = [bg.clone()];
        assert_eq!(
            update(&mut t, &fewer),
            Damage::Rects(vec![[88, 8, 104, 17]])
        );
        // Most of the window changed: full.
        let recoloured = [rect_shape(0.0, 0.0, 800.0, 600.0, Color32::WHITE)];
        assert_eq!(update(&mut t, &recoloured), Damage::Full);
    }

    #[test]
    fn an_unchanged_image_of_a_changed_texture_is_damaged() {
        let mut t = DamageTracker::default();
        let scene = TextureId::User(7);
        let mut image = rect_shape(20.0, 30.0, 100.0, 50.0, Color32::WHITE);
        if let Shape::Rect(r) = &mut image.shape {
            *r = r
                .clone()
                .with_texture(scene, Rect::from_min_max(Pos2::ZERO, Pos2::new(1.0, 1.0)));
        }
        let shapes = [image];
        update(&mut t, &shapes);
        assert_eq!(update(&mut t, &shapes), Damage::Rects(vec![]));
        assert_eq!(
            t.update(&shapes, [800, 600], 1.0, |id| id == scene, false),
            Damage::Rects(vec![[18, 28, 122, 82]])
        );
    }

    #[test]
    fn overlapping_rects_merge_and_at_most_max_remain() {
        let merged = merge(vec![[0, 0, 10, 10], [5, 5, 20, 20], [30, 0, 40, 10]], 8);
        assert_eq!(merged.len(), 2);
        assert!(merged.contains(&[0, 0, 20, 20]));
        let many: Vec<PxRect> = (0..20).map(|i| [i * 20, 0, i * 20 + 10, 10]).collect();
        let few = merge(many.clone(), 4);
        assert_eq!(few.len(), 4);
        for r in &many {
            assert!(
                few.iter().any(|f| f[0] <= r[0] && f[2] >= r[2]),
                "{r:?} lost"
            );
        }
        for (i, a) in few.iter().enumerate() {
            for b in &few[i + 1..] {
                assert!(!overlap(*a, *b));
            }
        }
    }
}
