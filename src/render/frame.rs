//! Per-frame state: what to show, where, and with which cameras.

use super::camera::Camera2d;
use super::scene::{SceneInput, ViewLayout};
use super::theme::Theme;

/// Which of the two views a viewport shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ViewKind {
    /// The world (x, y) plane.
    World,
    /// The error phase plane (ẽx, ẽy).
    Phase,
}

/// A viewport rectangle in target pixels (origin top-left).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ViewRect {
    /// What is drawn there.
    pub kind: ViewKind,
    /// Left edge, pixels.
    pub x: u32,
    /// Top edge, pixels.
    pub y: u32,
    /// Width, pixels (≥ 1).
    pub w: u32,
    /// Height, pixels (≥ 1).
    pub h: u32,
}

impl ViewRect {
    /// `[w, h]`.
    pub fn size(&self) -> [u32; 2] {
        [self.w, self.h]
    }
}

/// The viewports of `layout` in a target of `size_px`.
pub fn view_rects(layout: ViewLayout, size_px: [u32; 2]) -> Vec<ViewRect> {
    let [w, h] = [size_px[0].max(1), size_px[1].max(1)];
    let full = |kind| ViewRect {
        kind,
        x: 0,
        y: 0,
        w,
        h,
    };
    match layout {
        ViewLayout::World => vec![full(ViewKind::World)],
        ViewLayout::Phase => vec![full(ViewKind::Phase)],
        ViewLayout::Both => {
            let left = (w / 2).max(1);
            vec![
                ViewRect {
                    kind: ViewKind::World,
                    x: 0,
                    y: 0,
                    w: left,
                    h,
                },
                // A 1-pixel-wide target: both views share the pixel (every
                // rect must lie inside the target, or the scissor is invalid).
                ViewRect {
                    kind: ViewKind::Phase,
                    x: left.min(w - 1),
                    y: 0,
                    w: (w - left).max(1),
                    h,
                },
            ]
        }
    }
}

/// Everything that may change from one frame to the next.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameState {
    /// Size of the render target in pixels.
    pub size_px: [u32; 2],
    /// Index of the current sample in [`SceneInput::samples`] (clamped).
    pub sample: usize,
    /// Which views are shown.
    pub layout: ViewLayout,
    /// Camera of the world view.
    pub world_camera: Camera2d,
    /// Camera of the phase-plane view.
    pub phase_camera: Camera2d,
    /// Colours.
    pub theme: Theme,
    /// Pixels per point: multiplies line widths and text size (HiDPI, print).
    pub scale: f32,
    /// Draw the metric grid, tick labels and scale bar.
    pub show_grid: bool,
    /// Draw the legend.
    pub show_legend: bool,
    /// Draw the predicted path if the scene has one.
    pub show_predicted: bool,
    /// Keep the world camera centred on the robot (applied by [`FrameState::follow`]).
    pub follow_robot: bool,
}

/// Margin kept free around fitted content, in points.
pub const FIT_MARGIN_PT: f64 = 28.0;

impl FrameState {
    /// A frame at sample `sample` with both cameras fitted to the whole scene.
    pub fn fit(scene: &SceneInput, size_px: [u32; 2], layout: ViewLayout, sample: usize) -> Self {
        let mut frame = FrameState {
            size_px,
            sample,
            layout,
            world_camera: Camera2d::default(),
            phase_camera: Camera2d::default(),
            theme: Theme::light(),
            scale: 1.0,
            show_grid: true,
            show_legend: true,
            show_predicted: true,
            follow_robot: false,
        };
        frame.refit(scene);
        frame
    }

    /// Re-fits both cameras to the whole scene for the current size and layout.
    pub fn refit(&mut self, scene: &SceneInput) {
        let margin = FIT_MARGIN_PT * f64::from(self.scale);
        for rect in view_rects(self.layout, self.size_px) {
            match rect.kind {
                ViewKind::World => {
                    let (min, max) = scene.world_bounds();
                    self.world_camera = Camera2d::fit(min, max, rect.size(), margin);
                }
                ViewKind::Phase => {
                    let (min, max) = scene.phase_bounds();
                    self.phase_camera = Camera2d::fit(min, max, rect.size(), margin);
                }
            }
        }
    }

    /// If `follow_robot` is set, centres the world camera on M at the current sample.
    pub fn follow(&mut self, scene: &SceneInput) {
        if self.follow_robot {
            if let Some(s) = scene
                .samples
                .get(self.sample.min(scene.samples.len().saturating_sub(1)))
            {
                self.world_camera.follow(s.m);
            }
        }
    }
}
