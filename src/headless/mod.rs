//! Headless mode: simulate a scenario and render frames of it offscreen,
//! through the same [`Renderer`](crate::render::Renderer) the window uses.
//!
//! Outputs: one PNG, a directory of `frame_00000.png`…, an animated GIF or
//! APNG (pure Rust), or an MP4 piped to `ffmpeg` when it is on the PATH.
//! Every file is written under a temporary name and renamed when complete.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use crate::render::encode::{
    self, ApngWriter, FrameSink, GifPalette, GifWriter, ParallelFrameWriter, SequenceWriter,
};
use crate::render::{
    FrameState, Mode as RenderMode, OffscreenRenderer, PredictedPath, RenderError, RgbaImage,
    SceneInput, SwitchSet, Theme, TrailSample, UpdateMarker, ViewLayout,
};
pub mod atlas;
pub mod compare;

use crate::output::live::{self, Temp};
use crate::scenario::Scenario;
use crate::sim::{simulate_into, Mode, Run, Short, SimError, SwitchingSet};

/// Why a headless render failed.
#[derive(Debug, thiserror::Error)]
pub enum HeadlessError {
    /// The request itself is wrong (bad time, size, output kind…).
    #[error("{0}")]
    BadRequest(String),
    /// The simulation could not finish.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// The GPU or an encoder failed (including: no adapter at all).
    #[error(transparent)]
    Render(#[from] RenderError),
    /// `ffmpeg` is needed for MP4 and is missing or failed.
    #[error("{0}")]
    Ffmpeg(String),
    /// A destination cannot be written (checked before any work).
    #[error(transparent)]
    Output(#[from] crate::output::OutputError),
    /// Writing the output failed.
    #[error("cannot write {path}")]
    Io {
        /// The destination.
        path: String,
        /// The OS error.
        source: std::io::Error,
    },
}

impl HeadlessError {
    /// True when the user can fix it by changing the command or installing
    /// something (exit code 2), false for failures during the work.
    pub fn is_user_error(&self) -> bool {
        matches!(
            self,
            HeadlessError::BadRequest(_)
                | HeadlessError::Output(_)
                | HeadlessError::Ffmpeg(_)
                | HeadlessError::Render(RenderError::NoAdapter(_))
        )
    }
}

/// Which instants to draw.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FrameTimes {
    /// One frame at time t.
    At(f64),
    /// Frames at t0, t0 + 1/fps, … ≤ t1.
    Range {
        /// First frame time.
        from: f64,
        /// Last frame time (inclusive when on the grid).
        to: f64,
        /// Frames per second of simulated time.
        fps: f64,
    },
}

/// How much text and furniture to draw over the scene.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Overlay {
    /// The scene only.
    None,
    /// Grid, ticks, scale bar, time and mode.
    Hud,
    /// Everything: also the legend.
    Full,
}

/// A headless render request.
#[derive(Clone, Debug)]
pub struct RenderJob {
    /// Which frames.
    pub times: FrameTimes,
    /// Image size in pixels.
    pub size: [u32; 2],
    /// World view, phase plane, or both.
    pub view: ViewLayout,
    /// Text and furniture.
    pub overlay: Overlay,
    /// Dark theme instead of light.
    pub dark: bool,
    /// Destination: `.png`, a directory, `.gif`, `.apng` or `.mp4`.
    pub out: PathBuf,
    /// No progress bar.
    pub quiet: bool,
    /// MSAA samples: 1 or 4, or 0 for the adapter's default (4 on a GPU, 1
    /// on a software rasterizer, where 4× triples the frame time; lines and
    /// fill edges are anti-aliased analytically either way).
    pub msaa: u32,
}

/// What kind of file(s) an output path asks for.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum OutputKind {
    /// One PNG frame.
    Png,
    /// A directory of numbered PNG frames.
    Directory,
    /// An animated GIF.
    Gif,
    /// An animated PNG.
    Apng,
    /// An H.264 MP4 through ffmpeg.
    Mp4,
}

impl OutputKind {
    /// Classifies a destination path.
    pub fn of(path: &Path) -> Result<OutputKind, HeadlessError> {
        let text = path.to_string_lossy();
        if path.is_dir() || text.ends_with('/') {
            return Ok(OutputKind::Directory);
        }
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase());
        match ext.as_deref() {
            Some("png") => Ok(OutputKind::Png),
            Some("gif") => Ok(OutputKind::Gif),
            Some("apng") => Ok(OutputKind::Apng),
            Some("mp4") => Ok(OutputKind::Mp4),
            None => Ok(OutputKind::Directory),
            Some(other) => Err(HeadlessError::BadRequest(format!(
                "--out {text}: unknown extension .{other}; use .png, .gif, .apng, .mp4 or a directory"
            ))),
        }
    }
}

/// Converts a simulation run into the renderer's plain input.
pub fn scene_input(scenario: &Scenario, run: &Run) -> SceneInput {
    let samples = run.samples.iter().map(trail_sample).collect();
    scene_from(scenario, samples, &run.update_times)
}

/// What the renderer keeps of a simulation sample.
fn trail_sample(s: &crate::sim::Sample) -> TrailSample {
    TrailSample {
        t: s.t,
        m: s.m.to_array(),
        theta: s.theta,
        n: s.n.to_array(),
        p: s.p.to_array(),
        e: s.e.to_array(),
        mode: match s.mode {
            Mode::Inside => RenderMode::Inside,
            Mode::On => RenderMode::On,
            Mode::Off => RenderMode::Off,
            Mode::Sliding => RenderMode::Sliding,
        },
    }
}

/// Collects the renderer's samples straight from the simulation, so that a
/// long run never holds its full `Sample`s (128 B each) as well.
#[derive(Default)]
struct TrailSink {
    samples: Vec<TrailSample>,
}

impl crate::sim::SampleSink for TrailSink {
    fn accept(&mut self, sample: &crate::sim::Sample) {
        self.samples.push(trail_sample(sample));
    }
    fn reserve(&mut self, count: usize) {
        self.samples.reserve_exact(count);
    }
}

/// The scene of `scenario` with these samples, the run's update instants
/// marked on N's trail; the predicted path is their N.
fn scene_from(scenario: &Scenario, samples: Vec<TrailSample>, update_times: &[f64]) -> SceneInput {
    let p = &scenario.problem;
    let reference_path = p
        .reference
        .path(0.0, scenario.options.t_end, 1024)
        .into_iter()
        .map(|q| q.to_array())
        .collect();
    SceneInput {
        reference_path,
        predicted: Some(PredictedPath::SamplesN),
        predicted_label: None,
        d: p.robot.d,
        rho: p.controller.rho,
        set: match p.controller.set {
            SwitchingSet::Box => SwitchSet::Box,
            SwitchingSet::Disc => SwitchSet::Disc,
        },
        robot_width: p.robot.width,
        extra_paths: Vec::new(),
        title: Some(scenario.name.clone()),
        update_markers: UpdateMarker::on_trail(&samples, update_times),
        samples,
    }
}

/// The sample step for rendering: frame instants must fall on samples, and
/// the trails must be at least as fine as the scenario asks.
fn render_sample_dt(scenario_dt: f64, times: FrameTimes) -> f64 {
    match times {
        FrameTimes::At(_) => scenario_dt,
        FrameTimes::Range { fps, .. } => {
            let frame_dt = 1.0 / fps;
            let per_frame = (frame_dt / scenario_dt).ceil().max(1.0);
            frame_dt / per_frame
        }
    }
}

/// Frame instants of a request, validated against the horizon.
pub fn frame_times(times: FrameTimes, t_end: f64) -> Result<Vec<f64>, HeadlessError> {
    let bad = |m: String| Err(HeadlessError::BadRequest(m));
    match times {
        FrameTimes::At(t) => {
            if !(t.is_finite() && (0.0..=t_end).contains(&t)) {
                return bad(format!(
                    "--time {}: must lie in [0, t_end = {}]",
                    Short(t),
                    Short(t_end)
                ));
            }
            Ok(vec![t])
        }
        FrameTimes::Range { from, to, fps } => {
            if !(fps.is_finite() && fps > 0.0 && fps <= 1000.0) {
                return bad(format!("--fps {}: must be in (0, 1000]", Short(fps)));
            }
            if !(from.is_finite() && from >= 0.0) {
                return bad(format!("--from {}: must be ≥ 0", Short(from)));
            }
            if !(to.is_finite() && to > from && to <= t_end * (1.0 + 1e-12)) {
                return bad(format!(
                    "--to {}: must satisfy --from ({}) < to ≤ t_end ({})",
                    Short(to),
                    Short(from),
                    Short(t_end)
                ));
            }
            let n = ((to - from) * fps + 1e-9).floor() as u64 + 1;
            if n > 100_000 {
                return bad(format!("{n} frames requested: at most 100000"));
            }
            Ok((0..n).map(|i| from + i as f64 / fps).collect())
        }
    }
}

/// Summary of a finished render.
#[derive(Clone, Debug)]
pub struct RenderReport {
    /// Frames written.
    pub frames: usize,
    /// The adapter used.
    pub adapter: String,
    /// MSAA samples used (1: analytic anti-aliasing only).
    pub msaa: u32,
    /// Where.
    pub out: PathBuf,
}

/// Simulates `scenario` and renders the requested frames.
///
/// Nothing is lost: the destination is checked before any work (see
/// [`check_frame_dir`] for a folder of frames), everything is written under
/// temporary names (registered with [`crate::output::live`], so a stopped
/// process removes them) and renamed into place only once all frames are
/// written; a failure removes the temporary files and leaves the
/// destination as it was.
pub fn render(scenario: &Scenario, job: &RenderJob) -> Result<RenderReport, HeadlessError> {
    let kind = OutputKind::of(&job.out)?;
    let [w, h] = job.size;
    if w == 0 || h == 0 || w > 8192 || h > 8192 {
        return Err(HeadlessError::BadRequest(format!(
            "--size {w}x{h}: width and height must be in 1..=8192"
        )));
    }
    let times = frame_times(job.times, scenario.options.t_end)?;
    if kind == OutputKind::Png && times.len() > 1 {
        return Err(HeadlessError::BadRequest(format!(
            "--out {}: a .png holds one frame; for {} frames use a directory, .gif, .apng or .mp4",
            job.out.display(),
            times.len()
        )));
    }
    if kind == OutputKind::Mp4 {
        check_ffmpeg()?;
    }
    let directory = kind == OutputKind::Directory;
    check_parent(&job.out, directory)?;
    if directory {
        check_frame_dir(&job.out)?;
    } else {
        // A device or FIFO named like an image would be replaced by the
        // rename that puts the finished file in place.
        if std::fs::metadata(&job.out).is_ok_and(|m| !m.is_file()) {
            return Err(HeadlessError::BadRequest(format!(
                "--out {}: exists and is not a regular file (a device or FIFO), which the \
                 finished file would replace; use --out - for standard output",
                job.out.display()
            )));
        }
        crate::output::Destination::File(job.out.clone()).check()?;
    }

    let sample_dt = render_sample_dt(scenario.options.sample_dt, job.times);
    let mut frames = SceneFrames::new(scenario, sample_dt, job)?;
    let adapter = frames.adapter();
    let msaa = frames.msaa();

    let progress = crate::progress::progress_bar(times.len(), job.quiet, "rendering", "frames");
    let fps = match job.times {
        FrameTimes::Range { fps, .. } => fps,
        FrameTimes::At(_) => 1.0,
    };
    // A file named through a symbolic link replaces the link's target, not
    // the link (as `simulate --out` does).
    let real_out = match directory {
        true => job.out.clone(),
        false => crate::output::resolve_links(&job.out).map_err(|source| HeadlessError::Io {
            path: job.out.display().to_string(),
            source,
        })?,
    };
    let tmp = Temp::reserve(temp_path(&real_out, directory));
    let result = (|| -> Result<(), HeadlessError> {
        match kind {
            OutputKind::Png => {
                encode::write_png(tmp.path(), &frames.image_at(times[0])?)?;
            }
            OutputKind::Directory => {
                // Frames are independent files: encode them on worker threads
                // while the next frames render and are read back.
                std::fs::create_dir(tmp.path()).map_err(|source| HeadlessError::Io {
                    path: job.out.display().to_string(),
                    source,
                })?;
                let dir = tmp.path().to_path_buf();
                let workers =
                    std::thread::available_parallelism().map_or(2, |n| n.get().clamp(2, 8));
                let mut writer =
                    ParallelFrameWriter::spawn(workers, 2 * workers, move |k, image| {
                        encode::write_png(dir.join(frame_name(k)), image)
                    });
                let rendered = frames.each_image(&times, |image| {
                    writer.push(image)?;
                    progress.inc(1);
                    Ok::<(), HeadlessError>(())
                });
                let written = writer.finish();
                rendered?;
                written?;
            }
            _ => {
                let sink: Box<dyn FrameSink> = match kind {
                    // One palette for the whole GIF, from its first, middle
                    // and last frames (rendered before the stream starts).
                    OutputKind::Gif => {
                        let samples = GifPalette::sample_times(&times)
                            .map(|t| frames.image_at(t))
                            .collect::<Result<Vec<_>, _>>()?;
                        let palette = GifPalette::from_samples(&samples.iter().collect::<Vec<_>>());
                        Box::new(GifWriter::with_palette(
                            tmp.path(),
                            w,
                            h,
                            fps.round() as u16,
                            palette,
                        )?)
                    }
                    _ => sequence_sink(&kind, tmp.path(), [w, h], times.len(), fps)?,
                };
                let mut writer = SequenceWriter::spawn(sink, 4);
                let rendered = frames.each_image(&times, |image| {
                    writer.push(image)?;
                    progress.inc(1);
                    Ok::<(), HeadlessError>(())
                });
                let written = writer.finish();
                rendered?;
                written?;
            }
        }
        Ok(())
    })();
    progress.finish_and_clear();
    // (On an error the temporary file or folder goes with `tmp`.)
    result.map_err(|e| match e {
        // An encoder's I/O error is about the destination: name it.
        HeadlessError::Render(RenderError::Io(source)) => HeadlessError::Io {
            path: job.out.display().to_string(),
            source,
        },
        e => e,
    })?;
    let committed = if directory {
        commit_frames(tmp, &job.out, times.len())
    } else {
        let renamed = live::commit(|| std::fs::rename(tmp.path(), &real_out));
        if renamed.is_ok() {
            tmp.disarm();
        }
        renamed
    };
    committed.map_err(|source| HeadlessError::Io {
        path: job.out.display().to_string(),
        source,
    })?;
    Ok(RenderReport {
        frames: times.len(),
        adapter,
        msaa,
        out: job.out.clone(),
    })
}

/// Whether `name` is the name of one of our frames: `frame_`, five or more
/// digits, `.png` (as [`frame_name`] writes them).
fn is_frame_name(name: &str) -> bool {
    name.strip_prefix("frame_")
        .and_then(|rest| rest.strip_suffix(".png"))
        .is_some_and(|digits| digits.len() >= 5 && digits.bytes().all(|b| b.is_ascii_digit()))
}

/// The rule for `--out DIR`, checked before any work: the folder may be
///
/// - absent: it is created (its parent must exist);
/// - empty, or holding only regular files named like our frames
///   (`frame_00000.png`, `frame_00001.png`, …: `frame_`, five or more
///   digits, `.png`), taken for the frames of an earlier render: the new
///   frames replace them, and old frames beyond the new count are removed.
///
/// Anything else in it — another file, a hidden file, a subfolder, a link
/// — and it is refused (exit 2), naming the folder and the first such
/// entry (by name); nothing is touched. A frame render never removes a
/// file that is not one of its frames.
pub fn check_frame_dir(out: &Path) -> Result<(), HeadlessError> {
    let refuse = |why: String| {
        Err(HeadlessError::BadRequest(format!(
            "--out {}: {why}",
            out.display()
        )))
    };
    let io = |source| {
        HeadlessError::Output(crate::output::OutputError::Io {
            path: out.display().to_string(),
            source,
        })
    };
    // The folder (or, when there is none yet, its parent) takes new files:
    // a read-only folder or /proc would fail only at the end.
    let probe = || {
        let probe = Temp::reserve(temp_path(out, true));
        std::fs::create_dir(probe.path()).map_err(io)
    };
    let meta = match std::fs::metadata(out) {
        Ok(meta) => meta,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return probe(),
        Err(source) => return Err(io(source)),
    };
    if !meta.is_dir() {
        return refuse(
            "a file of that name exists; frames go into a folder: name a new or empty one"
                .to_string(),
        );
    }
    let mut foreign: Vec<String> = Vec::new();
    for entry in std::fs::read_dir(out).map_err(io)? {
        let entry = entry.map_err(io)?;
        let name = entry.file_name().to_string_lossy().into_owned();
        let file = entry.file_type().map_err(io)?.is_file();
        if !(file && is_frame_name(&name)) {
            foreign.push(name);
        }
    }
    match foreign.iter().min() {
        None => probe(),
        Some(first) => refuse(format!(
            "the folder holds {first:?}, which is not a frame of ours ({} such entr{}); \
             frames go into a new or empty folder, or one holding only frame_NNNNN.png files",
            foreign.len(),
            if foreign.len() == 1 { "y" } else { "ies" }
        )),
    }
}

/// Puts the frames of the temporary folder `tmp` (`n` of them) into `out`:
/// a new `out` is the folder renamed; in an existing one (checked by
/// [`check_frame_dir`]) each frame is renamed over its namesake, and frame
/// files not of this render (an earlier, longer one) are removed. No other
/// entry of `out` is touched.
fn commit_frames(tmp: Temp, out: &Path, n: usize) -> std::io::Result<()> {
    let mut moved_whole = false;
    let result = live::commit(|| {
        if std::fs::symlink_metadata(out).is_err() {
            std::fs::rename(tmp.path(), out)?;
            moved_whole = true;
            return Ok(());
        }
        for k in 0..n {
            let name = frame_name(k);
            std::fs::rename(tmp.path().join(&name), out.join(&name))?;
        }
        for entry in std::fs::read_dir(out)? {
            let entry = entry?;
            let name = entry.file_name().to_string_lossy().into_owned();
            let stale = is_frame_name(&name)
                && entry.file_type()?.is_file()
                && name
                    .strip_prefix("frame_")
                    .and_then(|r| r.strip_suffix(".png"))
                    .and_then(|d| d.parse::<usize>().ok())
                    .is_none_or(|k| k >= n || frame_name(k) != name);
            if stale {
                std::fs::remove_file(entry.path())?;
            }
        }
        Ok(())
    });
    // Outside the registry's lock, which these take: the folder renamed is
    // forgotten; the temporary one, now empty, is removed.
    if moved_whole {
        tmp.disarm();
    }
    result
}

/// A simulated scenario, uploaded once, from which frames at any instant
/// are rendered offscreen.
pub struct SceneFrames {
    off: OffscreenRenderer,
    frame: FrameState,
    sample_dt: f64,
    n_samples: usize,
}

impl SceneFrames {
    /// Simulates `scenario` with samples every `sample_dt` and prepares the
    /// renderer for the size, view, overlay and theme of `job`.
    pub fn new(
        scenario: &Scenario,
        sample_dt: f64,
        job: &RenderJob,
    ) -> Result<Self, HeadlessError> {
        let mut options = scenario.options.clone();
        options.sample_dt = sample_dt;
        let mut sink = TrailSink::default();
        let run = simulate_into(&scenario.problem, &options, &mut sink)?;
        let scene = scene_from(scenario, sink.samples, &run.update_times);
        let frame = FrameState::fit(&scene, job.size, job.view, 0);
        let n_samples = scene.samples.len();
        // The renderer takes the scene over: no second copy of the samples.
        // Its camera is fixed: LOD levels finer than this view needs are not kept.
        let finest = [
            frame.world_camera.metres_per_px,
            frame.phase_camera.metres_per_px,
        ];
        let off = OffscreenRenderer::with_scene_at(
            scene,
            job.size[0],
            job.size[1],
            job.msaa,
            Some(finest),
        )?;
        let mut frame = frame;
        frame.theme = if job.dark {
            Theme::dark()
        } else {
            Theme::light()
        };
        frame.show_grid = job.overlay != Overlay::None;
        frame.show_legend = job.overlay == Overlay::Full;
        Ok(SceneFrames {
            off,
            frame,
            sample_dt,
            n_samples,
        })
    }

    /// The adapter in use, e.g. `llvmpipe (…) (Cpu, Vulkan)`.
    pub fn adapter(&self) -> String {
        self.off.gpu.describe()
    }

    /// MSAA samples in use (after `RenderJob::msaa` auto and the adapter's limits).
    pub fn msaa(&self) -> u32 {
        self.off.renderer.sample_count()
    }

    /// The frame at time `t` (the nearest sample; exact when `t` is on the grid).
    pub fn image_at(&mut self, t: f64) -> Result<RgbaImage, HeadlessError> {
        self.frame.sample = self.sample_at(t);
        Ok(self.off.render(&self.frame)?)
    }

    /// The frames at `times`, in order, to `sink`: the same images as
    /// [`SceneFrames::image_at`], pipelined ([`OffscreenRenderer::render_each`]).
    pub fn each_image<E: From<RenderError>>(
        &mut self,
        times: &[f64],
        sink: impl FnMut(RgbaImage) -> Result<(), E>,
    ) -> Result<(), E> {
        let frames: Vec<FrameState> = times
            .iter()
            .map(|&t| FrameState {
                sample: self.sample_at(t),
                ..self.frame.clone()
            })
            .collect();
        self.off.render_each(frames, sink)
    }

    fn sample_at(&self, t: f64) -> usize {
        ((t / self.sample_dt).round().max(0.0) as usize).min(self.n_samples - 1)
    }
}

/// The encoder of an animation of `frames` frames of `size` at `fps` into
/// `path`: GIF, APNG, or (any other kind) MP4 through ffmpeg. Shared by
/// `render` and the app's recording.
pub fn sequence_sink(
    kind: &OutputKind,
    path: &Path,
    [w, h]: [u32; 2],
    frames: usize,
    fps: f64,
) -> Result<Box<dyn FrameSink>, HeadlessError> {
    Ok(match kind {
        OutputKind::Gif => Box::new(GifWriter::create(path, w, h, fps.round() as u16)?),
        OutputKind::Apng => Box::new(ApngWriter::create(
            path,
            w,
            h,
            frames as u32,
            fps.round() as u16,
        )?),
        _ => Box::new(FfmpegSink::spawn(path, w, h, fps)?),
    })
}

/// Whether `ffmpeg` runs from the PATH (what writing `.mp4` needs).
pub fn ffmpeg_available() -> bool {
    check_ffmpeg().is_ok()
}

/// The temporary path a render writes first: beside `out` (`.NAME.tmp-PID`,
/// keeping the extension last, since ffmpeg picks the container from it),
/// or, for a frame folder that exists already, inside it
/// (`.frames.tmp-PID`), on its file system whatever links lead there.
pub fn temp_path(out: &Path, directory: bool) -> PathBuf {
    let pid = std::process::id();
    if directory && out.is_dir() {
        return out.join(format!(".frames.tmp-{pid}"));
    }
    let name = out
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "frames".to_string());
    let dir = match out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let ext = out
        .extension()
        .map(|e| format!(".{}", e.to_string_lossy()))
        .unwrap_or_default();
    dir.join(format!(".{name}.tmp-{pid}{ext}"))
}

fn check_parent(out: &Path, is_dir: bool) -> Result<(), HeadlessError> {
    let parent = match out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if !parent.is_dir() {
        return Err(HeadlessError::BadRequest(format!(
            "--out {}: directory {} does not exist",
            out.display(),
            parent.display()
        )));
    }
    if !is_dir && out.is_dir() {
        return Err(HeadlessError::BadRequest(format!(
            "--out {}: is a directory",
            out.display()
        )));
    }
    Ok(())
}

/// The file name of frame `k` in a frame directory.
fn frame_name(k: usize) -> String {
    format!("frame_{k:05}.png")
}

fn check_ffmpeg() -> Result<(), HeadlessError> {
    let found = Command::new("ffmpeg")
        .arg("-version")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .map(|s| s.success())
        .unwrap_or(false);
    if found {
        Ok(())
    } else {
        Err(HeadlessError::Ffmpeg(
            "writing .mp4 needs ffmpeg on the PATH, and none was found; install it \
             (Debian: apt-get install ffmpeg) or write .gif or .apng instead"
                .into(),
        ))
    }
}

/// Pipes raw RGBA frames into `ffmpeg`, which encodes H.264.
///
/// The child writes our temporary file itself: if this process is stopped
/// (SIGINT, SIGTERM) the child is killed first (a stop hook), so that it
/// cannot write the file again after it has been removed.
struct FfmpegSink {
    child: std::sync::Arc<std::sync::Mutex<std::process::Child>>,
    stdin: Option<std::process::ChildStdin>,
    _hook: live::StopHook,
}

impl FfmpegSink {
    fn spawn(path: &Path, w: u32, h: u32, fps: f64) -> Result<Self, HeadlessError> {
        let mut child = Command::new("ffmpeg")
            .args(["-hide_banner", "-loglevel", "error", "-y", "-f", "rawvideo"])
            .args(["-pix_fmt", "rgba", "-s", &format!("{w}x{h}")])
            .args(["-framerate", &format!("{fps}"), "-i", "-"])
            // H.264 wants even sizes.
            .args(["-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2"])
            .args([
                "-c:v",
                "libx264",
                "-pix_fmt",
                "yuv420p",
                "-movflags",
                "+faststart",
            ])
            .arg(path)
            .stdin(Stdio::piped())
            .stdout(Stdio::null())
            .spawn()
            .map_err(|e| HeadlessError::Ffmpeg(format!("cannot start ffmpeg: {e}")))?;
        let stdin = child.stdin.take();
        let child = std::sync::Arc::new(std::sync::Mutex::new(child));
        let killed = child.clone();
        let hook = live::on_stop(move || {
            if let Ok(mut child) = killed.lock() {
                let _ = child.kill();
                let _ = child.wait();
            }
        });
        Ok(FfmpegSink {
            child,
            stdin,
            _hook: hook,
        })
    }
}

impl FrameSink for FfmpegSink {
    fn push(&mut self, image: &RgbaImage) -> Result<(), RenderError> {
        match self.stdin.as_mut() {
            Some(stdin) => Ok(stdin.write_all(&image.pixels)?),
            None => Err(RenderError::Thread("ffmpeg input closed".into())),
        }
    }
    fn finish(mut self: Box<Self>) -> Result<(), RenderError> {
        drop(self.stdin.take());
        // Poll, holding the lock only briefly: a stop hook may need it.
        let status = loop {
            let done = match self.child.lock() {
                Ok(mut child) => child.try_wait()?,
                Err(_) => return Err(RenderError::Thread("ffmpeg watcher panicked".into())),
            };
            match done {
                Some(status) => break status,
                None => std::thread::sleep(std::time::Duration::from_millis(5)),
            }
        };
        if status.success() {
            Ok(())
        } else {
            Err(RenderError::Thread(format!("ffmpeg failed: {status}")))
        }
    }
}

impl Drop for FfmpegSink {
    /// A sink dropped unfinished (an error elsewhere) stops its child, which
    /// would otherwise go on writing the temporary file being removed.
    fn drop(&mut self) {
        if let Ok(mut child) = self.child.lock() {
            if child.try_wait().ok().flatten().is_none() {
                let _ = child.kill();
                let _ = child.wait();
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(dir: &Path) -> Vec<String> {
        let mut n: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        n.sort();
        n
    }

    #[test]
    fn frame_names_are_ours_only_when_exactly_like_ours() {
        for ours in ["frame_00000.png", "frame_00123.png", "frame_100000.png"] {
            assert!(is_frame_name(ours), "{ours}");
        }
        for not in [
            "frame_0000.png",
            "frame_00000.PNG",
            "frame_0000a.png",
            "frame_00000.png~",
            ".frame_00000.png",
            "notes.txt",
            "frame_.png",
        ] {
            assert!(!is_frame_name(not), "{not}");
        }
    }

    /// Item 1: a folder with anything but our frames is refused, naming the
    /// first foreign entry, and left as it was.
    #[test]
    fn a_folder_with_anything_else_is_refused_untouched() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("frames");
        assert!(check_frame_dir(&out).is_ok(), "absent: created later");
        std::fs::create_dir(&out).unwrap();
        assert!(check_frame_dir(&out).is_ok(), "empty");
        std::fs::write(out.join("frame_00000.png"), "old").unwrap();
        assert!(check_frame_dir(&out).is_ok(), "our frames");
        for foreign in ["b.txt", "a-sub/", ".hidden"] {
            let path = out.join(foreign.trim_end_matches('/'));
            if foreign.ends_with('/') {
                std::fs::create_dir(&path).unwrap();
            } else {
                std::fs::write(&path, "mine").unwrap();
            }
            let e = check_frame_dir(&out).unwrap_err().to_string();
            assert!(e.starts_with(&format!("--out {}: ", out.display())), "{e}");
            assert!(
                e.contains(foreign.trim_end_matches('/')) || e.contains(".hidden"),
                "{e}"
            );
            assert!(!e.contains('\n'), "{e}");
        }
        let e = check_frame_dir(&out).unwrap_err().to_string();
        assert!(
            e.contains("\".hidden\"") && e.contains("3 such entries"),
            "{e}"
        );
        assert_eq!(
            names(&out),
            [".hidden", "a-sub", "b.txt", "frame_00000.png"],
            "nothing touched"
        );
        let file = dir.path().join("plain");
        std::fs::write(&file, "x").unwrap();
        assert!(check_frame_dir(&file).is_err(), "a file is not a folder");
    }

    fn staged(dir: &Path, n: usize) -> Temp {
        let tmp = Temp::reserve(temp_path(dir, true));
        std::fs::create_dir(tmp.path()).unwrap();
        for k in 0..n {
            std::fs::write(tmp.path().join(frame_name(k)), format!("new {k}")).unwrap();
        }
        tmp
    }

    #[test]
    fn committing_frames_replaces_ours_and_removes_only_stale_frames() {
        let dir = tempfile::tempdir().unwrap();
        // A new folder: the temporary one renamed.
        let fresh = dir.path().join("fresh");
        commit_frames(staged(&fresh, 2), &fresh, 2).unwrap();
        assert_eq!(names(&fresh), ["frame_00000.png", "frame_00001.png"]);
        // An earlier, longer render: replaced, the extra frames removed.
        let out = dir.path().join("frames");
        std::fs::create_dir(&out).unwrap();
        for k in 0..5 {
            std::fs::write(out.join(frame_name(k)), "old").unwrap();
        }
        std::fs::write(out.join("frame_000001.png"), "old, other width").unwrap();
        commit_frames(staged(&out, 3), &out, 3).unwrap();
        assert_eq!(
            names(&out),
            ["frame_00000.png", "frame_00001.png", "frame_00002.png"]
        );
        assert_eq!(
            std::fs::read_to_string(out.join("frame_00002.png")).unwrap(),
            "new 2"
        );
    }

    /// The temporary path of a frame folder that exists is inside it (so
    /// `--out .` and links work), else beside it.
    #[test]
    fn temporary_frame_folders_live_on_the_destinations_file_system() {
        let dir = tempfile::tempdir().unwrap();
        let pid = std::process::id();
        assert_eq!(
            temp_path(dir.path(), true),
            dir.path().join(format!(".frames.tmp-{pid}"))
        );
        assert_eq!(
            temp_path(&dir.path().join("new"), true),
            dir.path().join(format!(".new.tmp-{pid}"))
        );
        assert_eq!(
            temp_path(&dir.path().join("a.mp4"), false),
            dir.path().join(format!(".a.mp4.tmp-{pid}.mp4"))
        );
    }
}
