//! Image encoders: PNG stills, animated PNG and GIF sequences (pure Rust), and a
//! background-thread sequence writer so GPU readback and encoding overlap.

use std::fs::File;
use std::io::{BufReader, BufWriter, Write};
use std::path::Path;
use std::sync::mpsc;
use std::thread::JoinHandle;

use super::offscreen::RgbaImage;
use super::RenderError;

fn png_err(e: png::EncodingError) -> RenderError {
    RenderError::Png(e.to_string())
}

/// Encodes `image` as an 8-bit RGBA PNG into `out`, with `png`'s fast
/// (fdeflate) compression: several times faster than the default and, for
/// these flat-coloured scenes, files only slightly larger.
pub fn encode_png<W: Write>(out: W, image: &RgbaImage) -> Result<(), RenderError> {
    let mut encoder = png::Encoder::new(out, image.width, image.height);
    encoder.set_color(png::ColorType::Rgba);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.set_compression(png::Compression::Fast);
    encoder.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
    let mut writer = encoder.write_header().map_err(png_err)?;
    writer.write_image_data(&image.pixels).map_err(png_err)?;
    writer.finish().map_err(png_err)
}

/// Writes `image` to a PNG file at `path`.
pub fn write_png(path: impl AsRef<Path>, image: &RgbaImage) -> Result<(), RenderError> {
    let file = BufWriter::new(File::create(path)?);
    encode_png(file, image)
}

/// Reads an 8-bit RGBA or RGB PNG file (used by snapshot tests).
pub fn read_png(path: impl AsRef<Path>) -> Result<RgbaImage, RenderError> {
    let file = BufReader::new(File::open(path)?);
    let decoder = png::Decoder::new(file);
    let mut reader = decoder
        .read_info()
        .map_err(|e| RenderError::Png(e.to_string()))?;
    let size = reader
        .output_buffer_size()
        .ok_or_else(|| RenderError::Png("image too large".into()))?;
    let mut buf = vec![0; size];
    let info = reader
        .next_frame(&mut buf)
        .map_err(|e| RenderError::Png(e.to_string()))?;
    buf.truncate(info.buffer_size());
    let pixels = match (info.color_type, info.bit_depth) {
        (png::ColorType::Rgba, png::BitDepth::Eight) => buf,
        (png::ColorType::Rgb, png::BitDepth::Eight) => buf
            .chunks_exact(3)
            .flat_map(|c| [c[0], c[1], c[2], 255])
            .collect(),
        other => {
            return Err(RenderError::Png(format!(
                "unsupported PNG layout {other:?}"
            )))
        }
    };
    Ok(RgbaImage {
        width: info.width,
        height: info.height,
        pixels,
    })
}

/// A sink for a sequence of equally sized frames.
pub trait FrameSink: Send {
    /// Adds one frame.
    fn push(&mut self, image: &RgbaImage) -> Result<(), RenderError>;
    /// Finishes the file.
    fn finish(self: Box<Self>) -> Result<(), RenderError>;
}

/// Animated PNG writer (lossless; the frame count must be known up front).
pub struct ApngWriter {
    writer: png::Writer<BufWriter<File>>,
}

impl ApngWriter {
    /// Creates `path` for `frames` frames of `width × height` shown at `fps`, looping forever.
    pub fn create(
        path: impl AsRef<Path>,
        width: u32,
        height: u32,
        frames: u32,
        fps: u16,
    ) -> Result<Self, RenderError> {
        let file = BufWriter::new(File::create(path)?);
        let mut encoder = png::Encoder::new(file, width, height);
        encoder.set_color(png::ColorType::Rgba);
        encoder.set_depth(png::BitDepth::Eight);
        encoder.set_animated(frames.max(1), 0).map_err(png_err)?;
        encoder.set_frame_delay(1, fps.max(1)).map_err(png_err)?;
        encoder.set_compression(png::Compression::Fast);
        let writer = encoder.write_header().map_err(png_err)?;
        Ok(ApngWriter { writer })
    }
}

impl FrameSink for ApngWriter {
    fn push(&mut self, image: &RgbaImage) -> Result<(), RenderError> {
        self.writer.write_image_data(&image.pixels).map_err(png_err)
    }

    fn finish(self: Box<Self>) -> Result<(), RenderError> {
        self.writer.finish().map_err(png_err)
    }
}

fn gif_err(e: impl std::fmt::Display) -> RenderError {
    RenderError::Gif(e.to_string())
}

/// GIF writer. With [`GifWriter::with_palette`] (what `render` uses) every
/// frame is mapped to one shared palette and only the changed rectangle is
/// stored. With [`GifWriter::create`], each frame is quantised exactly as a full-frame GIF would be
/// (its own colours when it has at most 256, else NeuQuant to 256), but only
/// the rectangle whose decoded pixels changed since the previous frame is
/// stored, unchanged pixels inside it transparent over the kept previous
/// frame. Frames whose changed colours are all in the first frame's colours
/// use that one global palette; the others carry a local one. The decoded
/// animation is pixel for pixel that of full frames, several times smaller.
pub struct GifWriter {
    inner: GifDeltaEncoder<BufWriter<File>>,
}

impl GifWriter {
    /// Creates `path` for frames of `width × height` at `fps`, looping forever.
    pub fn create(
        path: impl AsRef<Path>,
        width: u32,
        height: u32,
        fps: u16,
    ) -> Result<Self, RenderError> {
        let file = BufWriter::new(File::create(path)?);
        Ok(GifWriter {
            inner: GifDeltaEncoder::new(file, width, height, fps)?,
        })
    }

    /// Creates `path` like [`GifWriter::create`], every frame mapped to
    /// `palette` (the GIF's global colour table; see
    /// [`GifDeltaEncoder::with_palette`]).
    pub fn with_palette(
        path: impl AsRef<Path>,
        width: u32,
        height: u32,
        fps: u16,
        palette: GifPalette,
    ) -> Result<Self, RenderError> {
        let file = BufWriter::new(File::create(path)?);
        Ok(GifWriter {
            inner: GifDeltaEncoder::with_palette(file, width, height, fps, palette)?,
        })
    }
}

/// One palette of at most 255 colours shared by every frame of a GIF (its
/// global colour table; the 256th entry is the transparent one). Built from
/// a few sample frames, so colours do not drift from frame to frame and
/// only the pixels whose picture changed are stored.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct GifPalette {
    colours: Vec<[u8; 3]>,
}

impl GifPalette {
    /// The times of the frames an animation's palette is built from: its
    /// first, middle and last (fewer when it has fewer frames).
    pub fn sample_times(times: &[f64]) -> impl Iterator<Item = f64> + '_ {
        let n = times.len();
        [0, n / 2, n.saturating_sub(1)]
            .into_iter()
            .filter_map(move |k| times.get(k).copied())
    }

    /// The palette of the opaque pixels of `samples` (e.g. the first, middle
    /// and last frame): exactly their colours when they are at most 255,
    /// else 255 colours by NeuQuant (sampling factor 10). Deterministic.
    pub fn from_samples(samples: &[&RgbaImage]) -> Self {
        let opaque = || {
            samples
                .iter()
                .flat_map(|s| s.pixels.chunks_exact(4))
                .filter(|p| p[3] != 0)
        };
        let mut exact = std::collections::BTreeSet::new();
        for p in opaque() {
            exact.insert([p[0], p[1], p[2]]);
            if exact.len() > 255 {
                break;
            }
        }
        if exact.len() <= 255 {
            return GifPalette {
                colours: exact.into_iter().collect(),
            };
        }
        let rgba: Vec<u8> = opaque().flat_map(|p| [p[0], p[1], p[2], 255]).collect();
        let nq = color_quant::NeuQuant::new(10, 255, &rgba);
        let mut colours: Vec<[u8; 3]> = nq
            .color_map_rgb()
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect();
        colours.sort_unstable();
        colours.dedup();
        GifPalette { colours }
    }

    /// The colours (at most 255), in table order.
    pub fn colours(&self) -> &[[u8; 3]] {
        &self.colours
    }

    /// The index of the colour nearest `c` (squared RGB distance; the lowest
    /// index on a tie).
    pub fn nearest(&self, c: [u8; 3]) -> u8 {
        let d = |p: &[u8; 3]| -> i32 {
            (0..3)
                .map(|j| (i32::from(p[j]) - i32::from(c[j])).pow(2))
                .sum()
        };
        let mut best = (i32::MAX, 0usize);
        for (i, p) in self.colours.iter().enumerate() {
            let e = d(p);
            if e < best.0 {
                best = (e, i);
            }
        }
        best.1 as u8
    }
}

/// The state of a GIF whose frames all use one [`GifPalette`].
struct Shared {
    palette: GifPalette,
    /// Colour → palette index, for the colours met so far.
    cache: std::collections::HashMap<[u8; 3], u8>,
    /// The palette index shown at each pixel (the transparent index before
    /// the first frame).
    shown: Vec<u8>,
    /// The previous input frame (RGBA) and its indices (pixels equal to it
    /// are not looked up again).
    prev: Vec<u8>,
    prev_idx: Vec<u8>,
}

impl FrameSink for GifWriter {
    fn push(&mut self, image: &RgbaImage) -> Result<(), RenderError> {
        self.inner.push(image)
    }

    fn finish(self: Box<Self>) -> Result<(), RenderError> {
        self.inner.finish()?.flush()?;
        Ok(())
    }
}

/// The GIF encoder behind [`GifWriter`], on any [`Write`] (a file, or a
/// buffer in tests). The stream's header (and its global palette, the first
/// frame's colours) is written with the first frame.
pub struct GifDeltaEncoder<W: Write> {
    /// The output until the first frame opens the encoder.
    out: Option<W>,
    encoder: Option<gif::Encoder<W>>,
    width: u16,
    height: u16,
    delay_cs: u16,
    /// The decoded picture after the frames written so far (RGBA).
    canvas: Vec<u8>,
    /// The global palette's colours (index = position) and its transparent
    /// index, when the first frame had at most 255 colours.
    global: Option<(std::collections::HashMap<[u8; 3], u8>, u8)>,
    /// Set when every frame is mapped to one shared palette.
    shared: Option<Shared>,
}

impl<W: Write> GifDeltaEncoder<W> {
    /// An encoder of `width × height` frames at `fps` into `out`, looping forever.
    pub fn new(out: W, width: u32, height: u32, fps: u16) -> Result<Self, RenderError> {
        let (w, h) = (
            u16::try_from(width).map_err(|_| RenderError::Gif("width > 65535".into()))?,
            u16::try_from(height).map_err(|_| RenderError::Gif("height > 65535".into()))?,
        );
        Ok(GifDeltaEncoder {
            out: Some(out),
            encoder: None,
            width: w,
            height: h,
            delay_cs: (100 / fps.max(1)).max(2),
            canvas: Vec::new(),
            global: None,
            shared: None,
        })
    }

    /// An encoder like [`GifDeltaEncoder::new`] whose frames are all mapped
    /// to `palette` (written as the global colour table with the header):
    /// each pixel becomes its nearest palette colour, and each frame stores
    /// the rectangle of pixels whose index changed, the others transparent
    /// over the kept previous frame. Fully transparent input pixels keep the
    /// previous frame's pixel.
    pub fn with_palette(
        out: W,
        width: u32,
        height: u32,
        fps: u16,
        palette: GifPalette,
    ) -> Result<Self, RenderError> {
        let mut encoder = Self::new(out, width, height, fps)?;
        let mut table: Vec<u8> = palette.colours.iter().flatten().copied().collect();
        let clear = palette.colours.len() as u8;
        table.extend([0, 0, 0]); // the transparent entry
        let out = encoder
            .out
            .take()
            .ok_or_else(|| RenderError::Gif("encoder already open".into()))?;
        let mut gif =
            gif::Encoder::new(out, encoder.width, encoder.height, &table).map_err(gif_err)?;
        gif.set_repeat(gif::Repeat::Infinite).map_err(gif_err)?;
        encoder.encoder = Some(gif);
        let n = usize::from(encoder.width) * usize::from(encoder.height);
        encoder.shared = Some(Shared {
            palette,
            cache: std::collections::HashMap::new(),
            shown: vec![clear; n],
            prev: Vec::new(),
            prev_idx: Vec::new(),
        });
        Ok(encoder)
    }

    /// [`GifDeltaEncoder::push`] with the shared palette.
    fn push_shared(&mut self, image: &RgbaImage) -> Result<(), RenderError> {
        let w = usize::from(self.width);
        let (Some(shared), Some(encoder)) = (self.shared.as_mut(), self.encoder.as_mut()) else {
            return Err(RenderError::Gif("encoder not open".into()));
        };
        let clear = shared.palette.colours.len() as u8;
        let mut idx = Vec::with_capacity(image.pixels.len() / 4);
        for (p, px) in image.pixels.chunks_exact(4).enumerate() {
            let i = if px[3] == 0 {
                clear
            } else if shared.prev.get(p * 4..p * 4 + 4) == Some(px) {
                shared.prev_idx[p]
            } else {
                let c = [px[0], px[1], px[2]];
                let palette = &shared.palette;
                *shared.cache.entry(c).or_insert_with(|| palette.nearest(c))
            };
            idx.push(i);
        }
        let (mut x0, mut y0, mut x1, mut y1) = (w, usize::from(self.height), 0, 0);
        for (p, &i) in idx.iter().enumerate() {
            if i != clear && i != shared.shown[p] {
                let (x, y) = (p % w, p / w);
                (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x + 1), y1.max(y + 1));
            }
        }
        let only_clear = x1 <= x0;
        if only_clear {
            (x0, y0, x1, y1) = (0, 0, 1, 1); // one transparent pixel keeps the time
        }
        let mut buffer = Vec::with_capacity((x1 - x0) * (y1 - y0));
        for y in y0..y1 {
            for x in x0..x1 {
                let p = y * w + x;
                let i = idx[p];
                if only_clear || i == clear || i == shared.shown[p] {
                    buffer.push(clear);
                } else {
                    buffer.push(i);
                    shared.shown[p] = i;
                }
            }
        }
        let frame = gif::Frame {
            left: x0 as u16,
            top: y0 as u16,
            width: (x1 - x0) as u16,
            height: (y1 - y0) as u16,
            buffer: std::borrow::Cow::Owned(buffer),
            transparent: Some(clear),
            delay: self.delay_cs,
            dispose: gif::DisposalMethod::Keep,
            ..gif::Frame::default()
        };
        encoder.write_frame(&frame).map_err(gif_err)?;
        shared.prev.clear();
        shared.prev.extend_from_slice(&image.pixels);
        shared.prev_idx = idx;
        Ok(())
    }

    /// Adds one frame of `width × height`.
    pub fn push(&mut self, image: &RgbaImage) -> Result<(), RenderError> {
        let (w, h) = (usize::from(self.width), usize::from(self.height));
        if image.pixels.len() != w * h * 4 {
            return Err(RenderError::Gif(format!(
                "frame of {}×{} in a {w}×{h} GIF",
                image.width, image.height
            )));
        }
        if self.shared.is_some() {
            return self.push_shared(image);
        }
        // The frame as a full-frame GIF stores it: palette and indices.
        let mut pixels = image.pixels.clone();
        let full = gif::Frame::from_rgba_speed(self.width, self.height, &mut pixels, 10);
        let palette = full.palette.clone().unwrap_or_default();
        let colour = |i: u8| -> [u8; 3] {
            let k = usize::from(i) * 3;
            match palette.get(k..k + 3) {
                Some(c) => [c[0], c[1], c[2]],
                None => [0, 0, 0],
            }
        };
        let first = self.encoder.is_none();
        if first {
            self.canvas = vec![0; w * h * 4];
        }
        // The decoded picture after this frame, and the changed rectangle.
        let mut next = self.canvas.clone();
        let (mut x0, mut y0, mut x1, mut y1) = (w, h, 0, 0);
        for (p, &i) in full.buffer.iter().enumerate() {
            if full.transparent == Some(i) {
                continue; // shows the previous frame (kept)
            }
            let c = colour(i);
            let px = &mut next[p * 4..p * 4 + 4];
            if first || px[..3] != c || px[3] != 255 {
                px.copy_from_slice(&[c[0], c[1], c[2], 255]);
                let (x, y) = (p % w, p / w);
                (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x + 1), y1.max(y + 1));
            }
        }
        if first {
            self.open(&next)?;
        }
        let frame = if x1 <= x0 {
            // Nothing changed: one transparent pixel keeps the frame's time.
            self.sub_frame(&next, (0, 0, 1, 1), Some(&[]))
        } else {
            self.sub_frame(&next, (x0, y0, x1, y1), None)
        };
        let frame = match frame {
            Some(f) => f,
            // Too many colours for a rectangle with transparency: the full
            // frame exactly as quantised, over the kept previous one.
            None => gif::Frame {
                delay: self.delay_cs,
                dispose: gif::DisposalMethod::Keep,
                ..full
            },
        };
        let encoder = self
            .encoder
            .as_mut()
            .ok_or_else(|| RenderError::Gif("encoder not open".into()))?;
        encoder.write_frame(&frame).map_err(gif_err)?;
        self.canvas = next;
        Ok(())
    }

    /// Writes the header, with the first frame's colours as the global
    /// palette (plus a transparent entry) when they are at most 255.
    fn open(&mut self, first: &[u8]) -> Result<(), RenderError> {
        let mut colours: Vec<[u8; 3]> = Vec::new();
        let mut seen = std::collections::HashSet::new();
        for px in first.chunks_exact(4) {
            let c = [px[0], px[1], px[2]];
            if seen.insert(c) {
                colours.push(c);
                if colours.len() > 255 {
                    break;
                }
            }
        }
        let mut global_palette = Vec::new();
        if colours.len() <= 255 {
            colours.sort_unstable();
            let map = colours
                .iter()
                .enumerate()
                .map(|(i, &c)| (c, i as u8))
                .collect();
            global_palette = colours.iter().flatten().copied().collect();
            global_palette.extend([0, 0, 0]); // the transparent entry
            self.global = Some((map, colours.len() as u8));
        }
        let out = self
            .out
            .take()
            .ok_or_else(|| RenderError::Gif("encoder already open".into()))?;
        let mut encoder =
            gif::Encoder::new(out, self.width, self.height, &global_palette).map_err(gif_err)?;
        encoder.set_repeat(gif::Repeat::Infinite).map_err(gif_err)?;
        self.encoder = Some(encoder);
        Ok(())
    }

    /// The frame storing rectangle `(x0, y0, x1, y1)` of `next`: pixels that
    /// differ from the canvas in their colour, the others transparent; `None`
    /// when the changed colours and a transparent entry exceed 256. With
    /// `Some(&[])` as `only`, every pixel is transparent.
    fn sub_frame(
        &self,
        next: &[u8],
        (x0, y0, x1, y1): (usize, usize, usize, usize),
        only: Option<&[u8]>,
    ) -> Option<gif::Frame<'static>> {
        let w = usize::from(self.width);
        // Changed pixels' colours; unchanged ones `None` (transparent).
        let mut cells: Vec<Option<[u8; 3]>> = Vec::with_capacity((x1 - x0) * (y1 - y0));
        for y in y0..y1 {
            for x in x0..x1 {
                let p = (y * w + x) * 4;
                let (new, old) = (&next[p..p + 4], &self.canvas[p..p + 4]);
                cells.push(if only.is_some() || new == old {
                    None
                } else {
                    Some([new[0], new[1], new[2]])
                });
            }
        }
        // The global palette when it holds every changed colour.
        let in_global = self
            .global
            .as_ref()
            .filter(|(map, _)| cells.iter().flatten().all(|c| map.contains_key(c)));
        let (buffer, palette, transparent) = match in_global {
            Some((map, clear)) => {
                let buffer = cells
                    .iter()
                    .map(|c| c.map_or(*clear, |c| map[&c]))
                    .collect::<Vec<u8>>();
                (buffer, None, *clear)
            }
            None => {
                let mut colours: Vec<[u8; 3]> = cells.iter().flatten().copied().collect();
                colours.sort_unstable();
                colours.dedup();
                if colours.len() > 255 {
                    return None;
                }
                let clear = colours.len() as u8;
                let buffer = cells
                    .iter()
                    .map(|c| {
                        c.map_or(clear, |c| {
                            colours.binary_search(&c).map_or(clear, |i| i as u8)
                        })
                    })
                    .collect::<Vec<u8>>();
                let mut palette: Vec<u8> = colours.iter().flatten().copied().collect();
                palette.extend([0, 0, 0]);
                (buffer, Some(palette), clear)
            }
        };
        Some(gif::Frame {
            left: x0 as u16,
            top: y0 as u16,
            width: (x1 - x0) as u16,
            height: (y1 - y0) as u16,
            buffer: std::borrow::Cow::Owned(buffer),
            palette,
            transparent: Some(transparent),
            delay: self.delay_cs,
            dispose: gif::DisposalMethod::Keep,
            ..gif::Frame::default()
        })
    }

    /// Finishes the stream (a stream with no frame gets its header) and
    /// returns the output.
    pub fn finish(mut self) -> Result<W, RenderError> {
        if self.encoder.is_none() {
            let out = self
                .out
                .take()
                .ok_or_else(|| RenderError::Gif("encoder lost".into()))?;
            let mut encoder =
                gif::Encoder::new(out, self.width, self.height, &[]).map_err(gif_err)?;
            encoder.set_repeat(gif::Repeat::Infinite).map_err(gif_err)?;
            self.encoder = Some(encoder);
        }
        match self.encoder.take() {
            Some(e) => e.into_inner().map_err(gif_err),
            None => Err(RenderError::Gif("encoder lost".into())),
        }
    }
}

/// Runs a [`FrameSink`] on a background thread: [`SequenceWriter::push`] hands the
/// frame over and returns, so the next frame can be rendered and read back while
/// this one is encoded. A bounded queue keeps memory in check.
pub struct SequenceWriter {
    tx: Option<mpsc::SyncSender<RgbaImage>>,
    handle: Option<JoinHandle<Result<(), RenderError>>>,
}

impl SequenceWriter {
    /// Starts the encoder thread for `sink`, queueing at most `queue` frames.
    pub fn spawn(sink: Box<dyn FrameSink>, queue: usize) -> Self {
        let (tx, rx) = mpsc::sync_channel::<RgbaImage>(queue.max(1));
        let handle = std::thread::spawn(move || {
            let mut sink = sink;
            for image in rx {
                sink.push(&image)?;
            }
            sink.finish()
        });
        SequenceWriter {
            tx: Some(tx),
            handle: Some(handle),
        }
    }

    /// Queues one frame (blocks only while the queue is full).
    pub fn push(&mut self, image: RgbaImage) -> Result<(), RenderError> {
        let sent = self.tx.as_ref().map(|tx| tx.send(image));
        match sent {
            Some(Ok(())) => Ok(()),
            // The thread stopped early: report its error.
            _ => self.finish(),
        }
    }

    /// Flushes the queue, finishes the file and reports the thread's result.
    pub fn finish(&mut self) -> Result<(), RenderError> {
        self.tx = None;
        match self.handle.take() {
            Some(h) => h
                .join()
                .map_err(|_| RenderError::Thread("encoder thread panicked".into()))?,
            None => Err(RenderError::Thread("sequence already finished".into())),
        }
    }
}

/// Writes numbered frames on several worker threads: [`ParallelFrameWriter::push`]
/// hands frame `k` to the first free worker, which calls `write(k, &image)`.
/// For sinks whose frames are independent files (a PNG directory); the
/// bytes of each file are those of a serial writer. At most `queue` frames
/// wait; the first error of any worker is reported.
pub struct ParallelFrameWriter {
    tx: Option<mpsc::SyncSender<(usize, RgbaImage)>>,
    handles: Vec<JoinHandle<Result<(), RenderError>>>,
    next: usize,
}

impl ParallelFrameWriter {
    /// Starts `workers` threads (at least 1) that write with `write`.
    pub fn spawn<F>(workers: usize, queue: usize, write: F) -> Self
    where
        F: Fn(usize, &RgbaImage) -> Result<(), RenderError> + Send + Sync + 'static,
    {
        let (tx, rx) = mpsc::sync_channel::<(usize, RgbaImage)>(queue.max(1));
        let rx = std::sync::Arc::new(std::sync::Mutex::new(rx));
        let write = std::sync::Arc::new(write);
        let handles = (0..workers.max(1))
            .map(|_| {
                let (rx, write) = (rx.clone(), write.clone());
                std::thread::spawn(move || loop {
                    // Hold the lock only to take the next frame.
                    let next = match rx.lock() {
                        Ok(rx) => rx.recv(),
                        Err(_) => return Err(RenderError::Thread("a writer panicked".into())),
                    };
                    match next {
                        Ok((k, image)) => write(k, &image)?,
                        Err(_) => return Ok(()), // the queue is closed and empty
                    }
                })
            })
            .collect();
        ParallelFrameWriter {
            tx: Some(tx),
            handles,
            next: 0,
        }
    }

    /// Queues the next frame (blocks only while the queue is full).
    pub fn push(&mut self, image: RgbaImage) -> Result<(), RenderError> {
        let k = self.next;
        self.next += 1;
        match self.tx.as_ref().map(|tx| tx.send((k, image))) {
            Some(Ok(())) => Ok(()),
            // Every worker stopped early: report the error.
            _ => self.finish().and(Err(RenderError::Thread(
                "frame writers stopped early".into(),
            ))),
        }
    }

    /// Writes what is queued, stops the workers and reports the first error.
    pub fn finish(&mut self) -> Result<(), RenderError> {
        self.tx = None;
        let mut result = Ok(());
        for h in self.handles.drain(..) {
            let r = h
                .join()
                .map_err(|_| RenderError::Thread("frame writer panicked".into()))
                .and_then(|r| r);
            if result.is_ok() {
                result = r;
            }
        }
        result
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The GIF as it was written before frame deltas: every frame whole,
    /// quantised by `from_rgba_speed`, no global palette.
    fn full_frame_gif(frames: &[RgbaImage], fps: u16) -> Vec<u8> {
        let (w, h) = (frames[0].width as u16, frames[0].height as u16);
        let mut encoder = gif::Encoder::new(Vec::new(), w, h, &[]).expect("encoder");
        encoder.set_repeat(gif::Repeat::Infinite).expect("repeat");
        for image in frames {
            let mut pixels = image.pixels.clone();
            let mut frame = gif::Frame::from_rgba_speed(w, h, &mut pixels, 10);
            frame.delay = (100 / fps.max(1)).max(2);
            encoder.write_frame(&frame).expect("frame");
        }
        encoder.into_inner().expect("finish")
    }

    fn delta_gif(frames: &[RgbaImage], fps: u16) -> Vec<u8> {
        let mut encoder =
            GifDeltaEncoder::new(Vec::new(), frames[0].width, frames[0].height, fps).expect("new");
        for image in frames {
            encoder.push(image).expect("push");
        }
        encoder.finish().expect("finish")
    }

    /// Decodes `bytes` into the picture shown at each frame (RGBA, every
    /// frame's disposal is "keep") and each frame's delay.
    fn composites(bytes: &[u8]) -> (Vec<Vec<u8>>, Vec<u16>) {
        let mut options = gif::DecodeOptions::new();
        options.set_color_output(gif::ColorOutput::RGBA);
        let mut decoder = options.read_info(bytes).expect("header");
        let (w, h) = (decoder.width() as usize, decoder.height() as usize);
        let mut canvas = vec![0u8; w * h * 4];
        let (mut shown, mut delays) = (Vec::new(), Vec::new());
        while let Some(frame) = decoder.read_next_frame().expect("frame") {
            assert_eq!(frame.dispose, gif::DisposalMethod::Keep);
            let (fw, fh) = (frame.width as usize, frame.height as usize);
            for y in 0..fh {
                for x in 0..fw {
                    let s = (y * fw + x) * 4;
                    let px = &frame.buffer[s..s + 4];
                    if px[3] != 0 {
                        let d = ((frame.top as usize + y) * w + frame.left as usize + x) * 4;
                        canvas[d..d + 4].copy_from_slice(px);
                    }
                }
            }
            shown.push(canvas.clone());
            delays.push(frame.delay);
        }
        (shown, delays)
    }

    /// A moving square over a background, `colours` distinct background
    /// shades (more than 256 force NeuQuant), still frames included.
    fn sequence(colours: u32, n: u32) -> Vec<RgbaImage> {
        let (w, h) = (64u32, 40u32);
        (0..n)
            .map(|k| {
                // Frame 4 repeats frame 3's square (only its colour changes).
                let x0 = 5 + 3 * k.min(3);
                let mut pixels = Vec::with_capacity((w * h * 4) as usize);
                for y in 0..h {
                    for x in 0..w {
                        let shade = (x * h + y) % colours;
                        let rgba = if (x0..x0 + 8).contains(&x) && (10..20).contains(&y) {
                            [200, 30, 40 + (k as u8) * 5, 255]
                        } else {
                            [
                                (shade % 256) as u8,
                                ((shade / 256) * 40 % 256) as u8,
                                90,
                                255,
                            ]
                        };
                        pixels.extend(rgba);
                    }
                }
                RgbaImage {
                    width: w,
                    height: h,
                    pixels,
                }
            })
            .collect()
    }

    #[test]
    fn delta_gif_decodes_to_the_full_frame_gif_and_to_the_frames_when_exact() {
        let frames = sequence(12, 8);
        let (old, old_delays) = composites(&full_frame_gif(&frames, 25));
        let bytes = delta_gif(&frames, 25);
        let (new, new_delays) = composites(&bytes);
        assert_eq!(new.len(), frames.len());
        assert_eq!(new_delays, old_delays);
        for (k, frame) in frames.iter().enumerate() {
            assert_eq!(new[k], old[k], "frame {k} differs from the full-frame GIF");
            assert_eq!(
                new[k], frame.pixels,
                "frame {k} differs from the rendered one"
            );
        }
        assert!(bytes.len() * 2 < full_frame_gif(&frames, 25).len());
    }

    #[test]
    fn delta_gif_of_many_colour_frames_decodes_to_the_quantised_full_frames() {
        // 4000 shades: every frame goes through NeuQuant, as before.
        let frames = sequence(4000, 6);
        let (old, _) = composites(&full_frame_gif(&frames, 10));
        let (new, _) = composites(&delta_gif(&frames, 10));
        assert_eq!(new.len(), old.len());
        for k in 0..old.len() {
            assert_eq!(new[k], old[k], "frame {k} differs from the full-frame GIF");
        }
    }

    #[test]
    fn delta_gif_keeps_transparent_pixels_and_still_frames() {
        let mut frames = sequence(5, 5);
        for (k, f) in frames.iter_mut().enumerate() {
            for p in (k * 7..k * 7 + 30).map(|p| p * 4) {
                f.pixels[p..p + 4].copy_from_slice(&[9, 9, 9, 0]);
            }
        }
        frames.push(frames[4].clone());
        let (old, _) = composites(&full_frame_gif(&frames, 25));
        let (new, _) = composites(&delta_gif(&frames, 25));
        assert_eq!(new, old);
    }

    /// The GIF with one palette from the first, middle and last frame
    /// (`all`: from every frame).
    fn shared_gif(frames: &[RgbaImage], fps: u16, all: bool) -> Vec<u8> {
        let n = frames.len();
        let samples: Vec<&RgbaImage> = match all {
            true => frames.iter().collect(),
            false => vec![&frames[0], &frames[n / 2], &frames[n - 1]],
        };
        let palette = GifPalette::from_samples(&samples);
        let mut encoder = GifDeltaEncoder::with_palette(
            Vec::new(),
            frames[0].width,
            frames[0].height,
            fps,
            palette,
        )
        .expect("new");
        for image in frames {
            encoder.push(image).expect("push");
        }
        encoder.finish().expect("finish")
    }

    /// The largest channel difference between the decoded frames and the
    /// rendered ones, over every frame and pixel.
    fn max_error(shown: &[Vec<u8>], frames: &[RgbaImage]) -> u8 {
        assert_eq!(shown.len(), frames.len());
        shown
            .iter()
            .zip(frames)
            .flat_map(|(a, f)| a.iter().zip(&f.pixels).map(|(x, y)| x.abs_diff(*y)))
            .max()
            .unwrap_or(0)
    }

    /// A scene like a render: a smooth many-colour background (a gradient,
    /// more than 256 colours), a shaded disc moving across it and a trail
    /// that grows, 24 frames.
    fn render_like(n: u32) -> Vec<RgbaImage> {
        let (w, h) = (120u32, 80u32);
        (0..n)
            .map(|k| {
                let (cx, cy) = (15.0 + 3.5 * k as f32, 40.0 + 10.0 * (k as f32 * 0.3).sin());
                let mut pixels = Vec::with_capacity((w * h * 4) as usize);
                for y in 0..h {
                    for x in 0..w {
                        let (fx, fy) = (x as f32, y as f32);
                        let r = ((fx - cx).powi(2) + (fy - cy).powi(2)).sqrt();
                        let rgba = if r < 9.0 {
                            let shade = (255.0 - 12.0 * r) as u8;
                            [shade, 60, 255 - shade / 2, 255]
                        } else if (fy - 40.0).abs() < 1.5 && fx < cx {
                            [30, 140, 60, 255]
                        } else {
                            [
                                (200.0 + 40.0 * fx / w as f32) as u8,
                                (180.0 + 60.0 * fy / h as f32) as u8,
                                (230.0 - 30.0 * (fx + fy) / (w + h) as f32) as u8,
                                255,
                            ]
                        };
                        pixels.extend(rgba);
                    }
                }
                RgbaImage {
                    width: w,
                    height: h,
                    pixels,
                }
            })
            .collect()
    }

    #[test]
    fn shared_palette_gif_is_closer_to_the_frames_and_smaller_than_per_frame_palettes() {
        let frames = render_like(24);
        let per_frame = delta_gif(&frames, 25);
        let shared = shared_gif(&frames, 25, false);
        let (old, _) = composites(&per_frame);
        let (new, new_delays) = composites(&shared);
        assert_eq!(new_delays, vec![4; frames.len()]);
        let (e_old, e_new) = (max_error(&old, &frames), max_error(&new, &frames));
        eprintln!(
            "per-frame palettes: {} bytes, max error {e_old}; shared: {} bytes, max error {e_new}",
            per_frame.len(),
            shared.len()
        );
        assert!(e_new <= e_old, "shared {e_new} > per-frame {e_old}");
        assert!(e_new <= BOUND, "max channel error {e_new} > {BOUND}");
        assert!(
            shared.len() * 2 < per_frame.len(),
            "{} vs {}",
            shared.len(),
            per_frame.len()
        );
        // One global colour table, no frame with a palette of its own.
        let mut options = gif::DecodeOptions::new();
        options.set_color_output(gif::ColorOutput::Indexed);
        let mut decoder = options.read_info(&shared[..]).expect("header");
        assert!(decoder.global_palette().is_some_and(|p| p.len() == 256 * 3));
        while let Some(frame) = decoder.read_next_frame().expect("frame") {
            assert!(frame.palette.is_none());
        }
    }

    /// The largest channel error the shared palette may leave on
    /// [`render_like`] frames (measured: 38; per-frame palettes: 81).
    const BOUND: u8 = 38;

    #[test]
    fn shared_palette_gif_is_deterministic() {
        let frames = render_like(10);
        assert!(shared_gif(&frames, 25, false) == shared_gif(&frames, 25, false));
        let samples = [&frames[0], &frames[9]];
        assert_eq!(
            GifPalette::from_samples(&samples),
            GifPalette::from_samples(&samples)
        );
    }

    #[test]
    fn shared_palette_gif_is_exact_with_at_most_255_colours() {
        let frames = sequence(12, 8);
        let (old, _) = composites(&full_frame_gif(&frames, 25));
        // Every frame's colours are sampled: the decoded frames are exact.
        let (new, _) = composites(&shared_gif(&frames, 25, true));
        assert!(new == old);
        for (k, frame) in frames.iter().enumerate() {
            assert!(new[k] == frame.pixels, "frame {k}");
        }
    }

    #[test]
    fn shared_palette_gif_keeps_transparent_pixels_and_still_frames() {
        let mut frames = sequence(5, 5);
        for (k, f) in frames.iter_mut().enumerate() {
            for p in (k * 7..k * 7 + 30).map(|p| p * 4) {
                f.pixels[p..p + 4].copy_from_slice(&[9, 9, 9, 0]);
            }
        }
        frames.push(frames[4].clone());
        let (old, _) = composites(&full_frame_gif(&frames, 25));
        let (new, _) = composites(&shared_gif(&frames, 25, true));
        assert!(new == old);
    }

    #[test]
    fn nearest_is_the_nearest_colour() {
        let palette = GifPalette {
            colours: vec![[0, 0, 0], [10, 10, 10], [250, 0, 0]],
        };
        assert_eq!(palette.nearest([4, 4, 4]), 0);
        assert_eq!(palette.nearest([5, 5, 5]), 0); // a tie: the lowest index
        assert_eq!(palette.nearest([6, 6, 5]), 1);
        assert_eq!(palette.nearest([200, 30, 30]), 2);
    }
}
