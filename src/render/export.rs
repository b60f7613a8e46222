//! One-call exports for command-line use: a still PNG or an animation
//! (GIF, or APNG for `.png`/`.apng`), rendered headless.

use std::path::Path;

use super::encode::{write_png, ApngWriter, FrameSink, GifWriter, SequenceWriter};
use super::frame::FrameState;
use super::offscreen::OffscreenRenderer;
use super::scene::{SceneInput, ViewLayout};
use super::theme::Theme;
use super::RenderError;

/// Options shared by [`export_still`] and [`export_animation`].
#[derive(Clone, Debug, PartialEq)]
pub struct ExportOptions {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Views to show.
    pub layout: ViewLayout,
    /// Colours.
    pub theme: Theme,
    /// Pixels per point (line widths, text).
    pub scale: f32,
    /// MSAA samples wanted, 0 for the adapter's default (see
    /// `Headless::default_samples`; lines are anti-aliased analytically regardless).
    pub msaa: u32,
    /// Follow the robot with the world camera, at this many metres per pixel
    /// (`None`: fit the whole scene).
    pub follow_metres_per_px: Option<f64>,
}

impl Default for ExportOptions {
    fn default() -> Self {
        ExportOptions {
            width: 1280,
            height: 720,
            layout: ViewLayout::Both,
            theme: Theme::light(),
            scale: 1.0,
            msaa: 4,
            follow_metres_per_px: None,
        }
    }
}

impl ExportOptions {
    fn frame(&self, scene: &SceneInput, sample: usize) -> FrameState {
        let mut frame = FrameState::fit(scene, [self.width, self.height], self.layout, sample);
        frame.theme = self.theme.clone();
        frame.scale = self.scale;
        frame.refit(scene);
        if let Some(mpp) = self.follow_metres_per_px {
            frame.follow_robot = true;
            frame.world_camera.metres_per_px = mpp;
        }
        frame.follow(scene);
        frame
    }
}

/// Renders the scene at sample `sample` (clamped) and writes a PNG to `path`.
pub fn export_still(
    scene: &SceneInput,
    options: &ExportOptions,
    sample: usize,
    path: impl AsRef<Path>,
) -> Result<(), RenderError> {
    let mut off =
        OffscreenRenderer::with_samples(scene, options.width, options.height, options.msaa)?;
    let image = off.render(&options.frame(scene, sample))?;
    write_png(path, &image)
}

/// Renders an animation of the whole run to `path` (`.gif`, or `.png`/`.apng` for
/// animated PNG) at `fps` frames per second, `speed` simulated seconds per real
/// second. Encoding runs on another thread while the next frame renders.
/// Returns the number of frames written.
pub fn export_animation(
    scene: &SceneInput,
    options: &ExportOptions,
    fps: u16,
    speed: f64,
    path: impl AsRef<Path>,
) -> Result<usize, RenderError> {
    let path = path.as_ref();
    let n = scene.samples.len();
    if n == 0 {
        return Ok(0);
    }
    let t0 = scene.samples[0].t;
    let t1 = scene.samples[n - 1].t;
    let dt_sample = if n > 1 {
        (t1 - t0) / (n - 1) as f64
    } else {
        1.0
    };
    let step_t = speed.max(1e-9) / f64::from(fps.max(1));
    let stride = ((step_t / dt_sample.max(1e-12)).round() as usize).max(1);
    let indices: Vec<usize> = (0..n)
        .step_by(stride)
        .chain(((n - 1) % stride != 0).then_some(n - 1))
        .collect();
    let (w, h) = (options.width, options.height);
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let sink: Box<dyn FrameSink> = match ext.as_deref() {
        Some("gif") => Box::new(GifWriter::create(path, w, h, fps)?),
        Some("png" | "apng") => {
            Box::new(ApngWriter::create(path, w, h, indices.len() as u32, fps)?)
        }
        other => {
            return Err(RenderError::Io(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                format!("unsupported animation format {other:?} (use .gif, .png or .apng)"),
            )))
        }
    };
    let mut off = OffscreenRenderer::with_samples(scene, w, h, options.msaa)?;
    let mut writer = SequenceWriter::spawn(sink, 3);
    for &sample in &indices {
        let image = off.render(&options.frame(scene, sample))?;
        writer.push(image)?;
    }
    writer.finish()?;
    Ok(indices.len())
}
