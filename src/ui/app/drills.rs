//! What moves the app without a person at the keyboard: the playback clock,
//! and the drills that tests and benchmarks switch on (`--exit-after`,
//! `INTERTRACK_AUTODRAG`, `INTERTRACK_RESIZE_DRILL`).

use std::time::Instant;

use winit::dpi::LogicalSize;

use super::gpu::Gpu;
use super::App;

impl App {
    /// Advances the playback clock by the wall time since the last frame
    /// (not while recording), moves Δ for the drag benchmark, and asks for
    /// the screenshot once `--exit-after` has passed.
    pub(super) fn advance(&mut self, now: Instant) {
        let wall_dt = now.duration_since(self.last_frame).as_secs_f64();
        self.last_frame = now;
        if self.recording.is_none() {
            self.model.clock.advance(wall_dt.min(0.25));
        }
        if self.autodrag {
            // Benchmark: move Δ every frame, as a slider drag would.
            let phase = (self.frames as f64 * 0.05).sin();
            self.model.edit(|q| {
                if let crate::sim::Schedule::Periodic { period, width } = &mut q.schedule {
                    *width = *period * (0.5 + 0.4 * phase);
                }
            });
        }
        if let Some(limit) = self.options.exit_after {
            if now.duration_since(self.started).as_secs_f64() >= limit && !self.exit_after_shot {
                self.exit_after_shot = true;
                if let Some(path) = self.options.screenshot.clone() {
                    self.pending_window_shot = Some(path);
                }
            }
        }
    }

    /// Test drill (INTERTRACK_RESIZE_DRILL): shrink to almost nothing and
    /// back while playing, then end at the size asked for.
    pub(super) fn resize_drill(&mut self, gpu: &Gpu, now: Instant) {
        if !self.resize_drill {
            return;
        }
        let t = now.duration_since(self.started).as_secs_f64();
        let step = (t / 0.4) as usize;
        if step != self.drill_step {
            self.drill_step = step;
            let size = self.options.size.unwrap_or(self.settings.window_size);
            let sizes = [[900, 640], [24, 16], [640, 900], [1, 1]];
            let s = sizes.get(step.wrapping_sub(1)).copied().unwrap_or(size);
            let _ = gpu.window.request_inner_size(LogicalSize::new(s[0], s[1]));
        }
    }
}
