//! Window-independent interaction: pan, zoom, follow, playback.
//!
//! A window front end translates its events (winit or egui) into [`Input`]s and
//! calls [`ViewController::handle`]; every frame it calls
//! [`ViewController::advance`] and renders the resulting [`FrameState`].

use super::frame::{view_rects, FrameState, ViewKind};
use super::scene::{SceneInput, ViewLayout};
use super::theme::Theme;

/// Zoom factor per scroll line.
pub const ZOOM_PER_LINE: f64 = 1.15;

/// An abstract user input, in target pixels (origin top-left, y down).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Input {
    /// Mouse drag from `at_px` by `delta_px`: pans the view under the cursor.
    Drag {
        /// Cursor position before the move.
        at_px: [f64; 2],
        /// Cursor motion.
        delta_px: [f64; 2],
    },
    /// Scroll by `lines` (positive: zoom in) at `at_px`.
    Scroll {
        /// Cursor position.
        at_px: [f64; 2],
        /// Scroll amount in lines.
        lines: f64,
    },
    /// Toggle following the robot with the world camera.
    ToggleFollow,
    /// World → phase → both → world.
    CycleLayout,
    /// Light ↔ dark.
    ToggleTheme,
    /// Re-fit both cameras to the whole scene.
    Fit,
    /// Play / pause.
    PlayPause,
    /// Move by this many samples (pauses playback).
    Step(i64),
    /// The target was resized.
    Resize([u32; 2]),
}

/// Playback and camera state driven by [`Input`]s.
#[derive(Clone, Debug, PartialEq)]
pub struct ViewController {
    /// Whether time advances in [`ViewController::advance`].
    pub playing: bool,
    /// Simulated seconds per real second.
    pub speed: f64,
    /// Fractional sample position (playback accumulates here).
    position: f64,
}

impl Default for ViewController {
    fn default() -> Self {
        ViewController {
            playing: true,
            speed: 1.0,
            position: 0.0,
        }
    }
}

impl ViewController {
    /// Applies one input to `frame`.
    pub fn handle(&mut self, frame: &mut FrameState, scene: &SceneInput, input: Input) {
        match input {
            Input::Drag { at_px, delta_px } => {
                if let Some((kind, _)) = view_at(frame, at_px) {
                    match kind {
                        ViewKind::World => {
                            frame.follow_robot = false;
                            frame.world_camera.pan_px(delta_px);
                        }
                        ViewKind::Phase => frame.phase_camera.pan_px(delta_px),
                    }
                }
            }
            Input::Scroll { at_px, lines } => {
                if let Some((kind, local)) = view_at(frame, at_px) {
                    let factor = ZOOM_PER_LINE.powf(lines);
                    let size = view_size(frame, kind);
                    let camera = match kind {
                        ViewKind::World => &mut frame.world_camera,
                        ViewKind::Phase => &mut frame.phase_camera,
                    };
                    if kind == ViewKind::World && frame.follow_robot {
                        // Following: zoom about the robot, which stays centred.
                        camera.metres_per_px /= factor;
                    } else {
                        camera.zoom_at(factor, local, size);
                    }
                }
            }
            Input::ToggleFollow => {
                frame.follow_robot = !frame.follow_robot;
                frame.follow(scene);
            }
            Input::CycleLayout => {
                frame.layout = match frame.layout {
                    ViewLayout::World => ViewLayout::Phase,
                    ViewLayout::Phase => ViewLayout::Both,
                    ViewLayout::Both => ViewLayout::World,
                };
                frame.refit(scene);
            }
            Input::ToggleTheme => {
                frame.theme = if frame.theme.dark {
                    Theme::light()
                } else {
                    Theme::dark()
                };
            }
            Input::Fit => frame.refit(scene),
            Input::PlayPause => self.playing = !self.playing,
            Input::Step(k) => {
                self.playing = false;
                let last = scene.samples.len().saturating_sub(1) as i64;
                let s = (frame.sample as i64 + k).clamp(0, last);
                frame.sample = s as usize;
                self.position = s as f64;
            }
            Input::Resize(size) => {
                frame.size_px = [size[0].max(1), size[1].max(1)];
                frame.refit(scene);
            }
        }
        frame.follow(scene);
    }

    /// Advances playback by `dt_real` seconds (samples are assumed uniform in time).
    pub fn advance(&mut self, frame: &mut FrameState, scene: &SceneInput, dt_real: f64) {
        let n = scene.samples.len();
        if n < 2 {
            return;
        }
        if (self.position.round() as usize) != frame.sample {
            self.position = frame.sample as f64; // moved elsewhere, e.g. by a slider
        }
        if self.playing {
            let dt_sample = (scene.samples[n - 1].t - scene.samples[0].t) / (n - 1) as f64;
            if dt_sample > 0.0 {
                self.position += self.speed * dt_real / dt_sample;
            }
            if self.position >= (n - 1) as f64 {
                self.position = (n - 1) as f64;
                self.playing = false;
            }
        }
        frame.sample = self.position.round() as usize;
        frame.follow(scene);
    }
}

/// The view under `px` and the position inside it.
fn view_at(frame: &FrameState, px: [f64; 2]) -> Option<(ViewKind, [f64; 2])> {
    view_rects(frame.layout, frame.size_px)
        .into_iter()
        .find(|r| {
            px[0] >= f64::from(r.x)
                && px[0] < f64::from(r.x + r.w)
                && px[1] >= f64::from(r.y)
                && px[1] < f64::from(r.y + r.h)
        })
        .map(|r| (r.kind, [px[0] - f64::from(r.x), px[1] - f64::from(r.y)]))
}

fn view_size(frame: &FrameState, kind: ViewKind) -> [u32; 2] {
    view_rects(frame.layout, frame.size_px)
        .into_iter()
        .find(|r| r.kind == kind)
        .map_or(frame.size_px, |r| r.size())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::demo::{demo_scene, DemoParams};

    #[test]
    fn pan_zoom_follow_and_playback() {
        let scene = demo_scene(&DemoParams {
            duration: 5.0,
            ..DemoParams::default()
        });
        let mut frame = FrameState::fit(&scene, [800, 400], ViewLayout::Both, 0);
        let mut ctl = ViewController::default();
        let before = frame.world_camera;
        ctl.handle(
            &mut frame,
            &scene,
            Input::Drag {
                at_px: [100.0, 100.0],
                delta_px: [10.0, 0.0],
            },
        );
        assert!(
            frame.world_camera.center.x < before.center.x,
            "dragging right moves the world right"
        );
        assert_eq!(
            frame.phase_camera,
            FrameState::fit(&scene, [800, 400], ViewLayout::Both, 0).phase_camera
        );
        let phase_before = frame.phase_camera.metres_per_px;
        ctl.handle(
            &mut frame,
            &scene,
            Input::Scroll {
                at_px: [600.0, 200.0],
                lines: 2.0,
            },
        );
        let zoom = phase_before / frame.phase_camera.metres_per_px;
        assert!(
            (zoom - ZOOM_PER_LINE * ZOOM_PER_LINE).abs() < 1e-9,
            "zoomed the phase view"
        );
        ctl.handle(&mut frame, &scene, Input::ToggleFollow);
        let m = scene.samples[0].m;
        assert!((frame.world_camera.center.x - m[0]).abs() < 1e-12);
        ctl.advance(&mut frame, &scene, 1.0);
        assert_eq!(frame.sample, 100, "1 s at dt = 0.01");
        let m = scene.samples[100].m;
        assert!(
            (frame.world_camera.center.y - m[1]).abs() < 1e-12,
            "camera follows"
        );
        ctl.advance(&mut frame, &scene, 100.0);
        assert_eq!(frame.sample, scene.samples.len() - 1);
        assert!(!ctl.playing, "stops at the end");
        ctl.handle(&mut frame, &scene, Input::Step(-10));
        assert_eq!(frame.sample, scene.samples.len() - 11);
        ctl.handle(&mut frame, &scene, Input::CycleLayout);
        assert_eq!(frame.layout, ViewLayout::World);
    }
}
