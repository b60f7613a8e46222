//! Capture → "Record the whole run": frames at fixed steps of simulated
//! time, independent of the display's refresh, a few per displayed frame.

use std::path::{Path, PathBuf};

use super::gpu::Gpu;
use super::scene::frame_state;
use super::App;
use crate::headless::{self, OutputKind};
use crate::render::encode::{FrameSink, GifPalette, GifWriter, SequenceWriter};
use crate::render::RgbaImage;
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

/// What a recording writes: its frame times, the kind of file (`.gif`,
/// `.apng`, `.png` as APNG, or `.mp4` through ffmpeg when it is on the PATH)
/// and its temporary name, all as `intertrack render` decides them.
fn plan(t_end: f64, path: &Path, fps: f64) -> Result<(Vec<f64>, OutputKind, PathBuf), String> {
    let times = headless::frame_times(
        headless::FrameTimes::Range {
            from: 0.0,
            to: t_end,
            fps,
        },
        t_end,
    )
    .map_err(|e| e.to_string())?;
    if path.file_name().is_none() {
        return Err(format!("{}: not a file name", path.display()));
    }
    let kind = match OutputKind::of(path) {
        Ok(OutputKind::Png) => OutputKind::Apng,
        Ok(OutputKind::Directory) | Err(_) => {
            return Err(format!(
                "{}: use a .gif, .apng or .mp4 file",
                path.display()
            ))
        }
        Ok(kind) => kind,
    };
    if kind == OutputKind::Mp4 && !headless::ffmpeg_available() {
        return Err(format!(
            "{}: writing .mp4 needs ffmpeg on the PATH; use .gif or .apng",
            path.display()
        ));
    }
    Ok((times, kind, headless::temp_path(path, false)))
}

/// Renders the model's run at simulated time `t` into `target` (the
/// nearest sample) and reads it back.
fn frame_at(
    gpu: &mut Gpu,
    model: &Model,
    target: &ColorTarget,
    ppp: f32,
    t: f64,
) -> Result<RgbaImage, String> {
    let dt = model.scenario.options.sample_dt;
    let n = model.run.as_ref().map_or(0, |r| r.samples.len());
    let mut frame = frame_state(model, target.size(), ppp);
    frame.sample = ((t / dt).round().max(0.0) as usize).min(n.saturating_sub(1));
    gpu.scene_renderer.prepare(&gpu.device, &gpu.queue, &frame);
    gpu.scene_renderer
        .render(&gpu.device, &gpu.queue, &target.view);
    read_texture_rgba(&gpu.device, &gpu.queue, target).map_err(|e| e.to_string())
}

/// Opens the animation file for a recording of the model's run at `fps`
/// (see [`plan`]). A GIF gets one palette for the whole run, from its
/// first, middle and last frames, as `intertrack render` builds it.
pub(super) fn start_recording(
    gpu: &mut Gpu,
    model: &Model,
    path: &Path,
    (fps, ppp): (u32, f32),
    size: [u32; 2],
) -> Result<Recording, String> {
    let fps = f64::from(fps.clamp(1, 100));
    let (times, kind, tmp) = plan(model.scenario.options.t_end, path, fps)?;
    let format = gpu.scene_renderer.target_format();
    let target = ColorTarget::new(&gpu.device, format, size, false).map_err(|e| e.to_string())?;
    let sink: Box<dyn FrameSink> = if kind == OutputKind::Gif {
        let samples = GifPalette::sample_times(&times)
            .map(|t| frame_at(gpu, model, &target, ppp, t))
            .collect::<Result<Vec<_>, _>>()?;
        let palette = GifPalette::from_samples(&samples.iter().collect::<Vec<_>>());
        let gif = GifWriter::with_palette(&tmp, size[0], size[1], fps.round() as u16, palette);
        Box::new(gif.map_err(|e| e.to_string())?)
    } else {
        headless::sequence_sink(&kind, &tmp, size, times.len(), fps).map_err(|e| e.to_string())?
    };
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
        let ppp = self.egui_ctx.pixels_per_point();
        let mut failed = None;
        // A few frames per displayed frame keeps the window responsive.
        for _ in 0..2 {
            let Some(&t) = rec.times.get(rec.next) else {
                break;
            };
            match frame_at(gpu, &self.model, &rec.target, ppp, t)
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_recording_plans_its_frames_and_file_as_render_does() {
        let (times, kind, tmp) = plan(20.0, Path::new("/tmp/run.gif"), 25.0).expect("gif");
        assert_eq!(times.len(), 501);
        assert_eq!(times[1], 0.04);
        assert_eq!(times[500], 20.0);
        assert_eq!(kind, OutputKind::Gif);
        // render's temporary name: beside the file, the extension kept last.
        let pid = std::process::id();
        assert_eq!(tmp, PathBuf::from(format!("/tmp/.run.gif.tmp-{pid}.gif")));
        assert_eq!(
            plan(2.0, Path::new("a.png"), 10.0).expect("png").1,
            OutputKind::Apng
        );
        assert_eq!(
            plan(2.0, Path::new("a.APNG"), 10.0).expect("apng").1,
            OutputKind::Apng
        );
        assert!(plan(2.0, Path::new("a.txt"), 10.0).is_err());
        assert!(plan(2.0, Path::new("frames"), 10.0).is_err());
        match plan(2.0, Path::new("a.mp4"), 10.0) {
            Ok((_, kind, tmp)) => {
                assert!(headless::ffmpeg_available());
                assert_eq!(kind, OutputKind::Mp4);
                assert_eq!(tmp.extension().and_then(|e| e.to_str()), Some("mp4"));
            }
            Err(e) => {
                assert!(!headless::ffmpeg_available());
                assert!(e.contains("ffmpeg"), "{e}");
            }
        }
    }
}
