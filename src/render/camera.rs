//! A 2-D orthographic camera with 1:1 aspect: centre + metres per pixel.

use glam::{DVec2, Mat4};

/// Orthographic 2-D camera. The world is shown with the same scale on both axes.
///
/// The camera works in `f64`; only the final `clip_from_world` matrix is `f32`,
/// built around the camera centre so that precision does not degrade far from
/// the origin (the renderer subtracts [`Camera2d::center`] before the GPU sees it).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera2d {
    /// World point shown at the centre of the viewport, metres.
    pub center: DVec2,
    /// World metres covered by one pixel.
    pub metres_per_px: f64,
}

impl Default for Camera2d {
    fn default() -> Self {
        Camera2d {
            center: DVec2::ZERO,
            metres_per_px: 0.01,
        }
    }
}

impl Camera2d {
    /// Camera showing the box `min..max` entirely in a `viewport_px` viewport,
    /// with `margin_px` pixels of free space on every side.
    pub fn fit(min: [f64; 2], max: [f64; 2], viewport_px: [u32; 2], margin_px: f64) -> Self {
        let size = DVec2::new(max[0] - min[0], max[1] - min[1]).max(DVec2::splat(1e-9));
        let avail = DVec2::new(
            (f64::from(viewport_px[0]) - 2.0 * margin_px).max(1.0),
            (f64::from(viewport_px[1]) - 2.0 * margin_px).max(1.0),
        );
        let metres_per_px = (size.x / avail.x).max(size.y / avail.y);
        Camera2d {
            center: DVec2::new(0.5 * (min[0] + max[0]), 0.5 * (min[1] + max[1])),
            metres_per_px,
        }
    }

    /// Moves the camera by `delta_px` screen pixels (x right, y down, as mouse deltas).
    pub fn pan_px(&mut self, delta_px: [f64; 2]) {
        self.center.x -= delta_px[0] * self.metres_per_px;
        self.center.y += delta_px[1] * self.metres_per_px;
    }

    /// Zooms by `factor` (>1 zooms in) keeping the world point under `anchor_px`
    /// (pixel position inside a `viewport_px` viewport, y down) fixed.
    pub fn zoom_at(&mut self, factor: f64, anchor_px: [f64; 2], viewport_px: [u32; 2]) {
        if !(factor.is_finite() && factor > 0.0) {
            return;
        }
        let anchor_world = self.world_from_px(anchor_px, viewport_px);
        self.metres_per_px /= factor;
        let moved = self.world_from_px(anchor_px, viewport_px);
        self.center += anchor_world - moved;
    }

    /// Centres the camera on `target` (follow mode), keeping the zoom.
    pub fn follow(&mut self, target: [f64; 2]) {
        self.center = DVec2::new(target[0], target[1]);
    }

    /// World point under pixel `px` (y down, origin top-left of the viewport).
    pub fn world_from_px(&self, px: [f64; 2], viewport_px: [u32; 2]) -> DVec2 {
        let half = DVec2::new(f64::from(viewport_px[0]), f64::from(viewport_px[1])) * 0.5;
        DVec2::new(
            self.center.x + (px[0] - half.x) * self.metres_per_px,
            self.center.y - (px[1] - half.y) * self.metres_per_px,
        )
    }

    /// Pixel position (y down, origin top-left of the viewport) of world point `world`.
    pub fn px_from_world(&self, world: DVec2, viewport_px: [u32; 2]) -> DVec2 {
        let half = DVec2::new(f64::from(viewport_px[0]), f64::from(viewport_px[1])) * 0.5;
        DVec2::new(
            half.x + (world.x - self.center.x) / self.metres_per_px,
            half.y - (world.y - self.center.y) / self.metres_per_px,
        )
    }

    /// Visible world rectangle `(min, max)` of a `viewport_px` viewport.
    pub fn visible(&self, viewport_px: [u32; 2]) -> (DVec2, DVec2) {
        let half = DVec2::new(f64::from(viewport_px[0]), f64::from(viewport_px[1]))
            * 0.5
            * self.metres_per_px;
        (self.center - half, self.center + half)
    }

    /// Clip-space matrix for coordinates given *relative to* `origin` (world metres
    /// minus `origin`), WebGPU conventions (NDC y up, z in 0..1).
    pub fn clip_from_world_relative(&self, origin: DVec2, viewport_px: [u32; 2]) -> Mat4 {
        let half = DVec2::new(f64::from(viewport_px[0]), f64::from(viewport_px[1]))
            * 0.5
            * self.metres_per_px;
        let c = self.center - origin;
        glam::camera::rh::proj::directx::orthographic(
            (c.x - half.x) as f32,
            (c.x + half.x) as f32,
            (c.y - half.y) as f32,
            (c.y + half.y) as f32,
            -1.0,
            1.0,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn px_world_round_trip_and_zoom_anchor() {
        let vp = [481, 270];
        let mut cam = Camera2d::fit([-2.0, -1.0], [2.0, 1.0], vp, 10.0);
        let q = cam.world_from_px([100.0, 50.0], vp);
        let back = cam.px_from_world(q, vp);
        assert!((back - DVec2::new(100.0, 50.0)).length() < 1e-9);
        cam.zoom_at(2.0, [100.0, 50.0], vp);
        let q2 = cam.world_from_px([100.0, 50.0], vp);
        assert!((q2 - q).length() < 1e-9);
        let clip = cam.clip_from_world_relative(DVec2::ZERO, vp);
        let ndc = clip * glam::Vec4::new(cam.center.x as f32, cam.center.y as f32, 0.0, 1.0);
        assert!(ndc.x.abs() < 1e-5 && ndc.y.abs() < 1e-5);
    }
}
