//! Capture → "Record the whole run": frames at fixed steps of simulated
//! time, independent of the display's refresh, a few per displayed frame.

use std::path::{Path, PathBuf};

use super::scene::frame_state;
use super::App;
use crate::render::encode::{ApngWriter, FrameSink, GifWriter, SequenceWriter};
use crate::ui::capture::{read_texture_rgba, ColorTarget};
use crate::ui::model::Model;
use crate::ui::UiError;

/// A recording of the whole run in progress: frames at fixed steps of
/// simulated time, rendered offscreen and encoded on a thread of its own.
pub(super) struct Recording {
    pub(super) writer: SequenceWriter,
    pub(super) target: ColorTarget,
    pub(super) times: Vec<f64>,
    pub(super) next: usize,
    pub(super) path: PathBuf,
    pub(super) tmp: PathBuf,
}

/// Opens the animation file for a recording of the model's run at `fps`.
pub(super) fn start_recording(
    device: &wgpu::Device,
    format: wgpu::TextureFormat,
    model: &Model,
    path: &Path,
    fps: u32,
    size: [u32; 2],
) -> Result<Recording, String> {
    let fps = fps.clamp(1, 100);
    let t_end = model.scenario.options.t_end;
    let n = (t_end * f64::from(fps) + 1e-9).floor() as usize + 1;
    let times: Vec<f64> = (0..n).map(|i| i as f64 / f64::from(fps)).collect();
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase());
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .ok_or_else(|| format!("{}: not a file name", path.display()))?;
    let tmp = path.with_file_name(format!(".{name}.tmp-{}", std::process::id()));
    let sink: Box<dyn FrameSink> = match ext.as_deref() {
        Some("gif") => Box::new(
            GifWriter::create(&tmp, size[0], size[1], fps as u16).map_err(|e| e.to_string())?,
        ),
        Some("apng") | Some("png") => Box::new(
            ApngWriter::create(&tmp, size[0], size[1], n as u32, fps as u16)
                .map_err(|e| e.to_string())?,
        ),
        _ => return Err(format!("{}: use a .gif or .apng file", path.display())),
    };
    let target = ColorTarget::new(device, format, size, false).map_err(|e| e.to_string())?;
    Ok(Recording {
        writer: SequenceWriter::spawn(sink, 4),
        target,
        times,
        next: 0,
        path: path.to_path_buf(),
        tmp,
    })
}

impl App {
    /// Renders a few frames of a recording in progress (fixed sim-time steps,
    /// independent of the display's refresh).
    pub(super) fn step_recording(&mut self) -> Result<(), UiError> {
        let (Some(gpu), Some(rec)) = (self.gpu.as_mut(), self.recording.as_mut()) else {
            return Ok(());
        };
        let dt = self.model.scenario.options.sample_dt;
        let n = self.model.run.as_ref().map_or(0, |r| r.samples.len());
        let mut failed = None;
        // A few frames per displayed frame keeps the window responsive.
        for _ in 0..2 {
            let Some(&t) = rec.times.get(rec.next) else {
                break;
            };
            let mut frame = frame_state(
                &self.model,
                rec.target.size(),
                self.egui_ctx.pixels_per_point(),
            );
            frame.sample = ((t / dt).round().max(0.0) as usize).min(n.saturating_sub(1));
            gpu.scene_renderer.prepare(&gpu.device, &gpu.queue, &frame);
            gpu.scene_renderer
                .render(&gpu.device, &gpu.queue, &rec.target.view);
            match read_texture_rgba(&gpu.device, &gpu.queue, &rec.target)
                .map_err(|e| e.to_string())
                .and_then(|img| rec.writer.push(img).map_err(|e| e.to_string()))
            {
                Ok(()) => rec.next += 1,
                Err(e) => {
                    failed = Some(e);
                    break;
                }
            }
        }
        if let Some(status) = self.model.recording.as_mut() {
            status.done = rec.next;
        }
        let finished = rec.next >= rec.times.len();
        if failed.is_some() || finished {
            let mut rec = match self.recording.take() {
                Some(r) => r,
                None => return Ok(()),
            };
            let result = match failed {
                Some(e) => Err(e),
                None => rec
                    .writer
                    .finish()
                    .map_err(|e| e.to_string())
                    .and_then(|()| std::fs::rename(&rec.tmp, &rec.path).map_err(|e| e.to_string())),
            };
            self.model.recording = None;
            self.model.status = match result {
                Ok(()) => format!(
                    "recorded {} frames to {}",
                    rec.times.len(),
                    rec.path.display()
                ),
                Err(e) => {
                    let _ = std::fs::remove_file(&rec.tmp);
                    format!("error: recording: {e}")
                }
            };
        }
        Ok(())
    }

    /// Drops an unfinished recording (and its temporary file) when quitting.
    pub(super) fn abandon_recording(&mut self) {
        if let Some(rec) = self.recording.take() {
            drop(rec.writer);
            let _ = std::fs::remove_file(&rec.tmp);
            eprintln!(
                "intertrack gui: recording to {} abandoned at frame {}/{}",
                rec.path.display(),
                rec.next,
                rec.times.len()
            );
        }
    }
}
