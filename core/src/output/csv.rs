//! CSV rows: the header, one row per sample in shortest round-trip form,
//! whole documents in memory ([`csv`]) and streamed ([`CsvWriter`]).

use std::io::{self, Write};

use crate::sim::{Run, Sample, SampleSink};

use super::BUFFER;

/// The CSV header, exactly.
pub const CSV_HEADER: &str = "t,x_m,y_m,theta,x_n,y_n,x_p,y_p,e_x,e_y,v,omega,lyapunov,mode";

/// Appends `v` in shortest round-trip form (`0` for zero), as the CSV writers do.
pub fn push_f64(buf: &mut Vec<u8>, v: f64, fmt: &mut ryu::Buffer) {
    if v == 0.0 {
        buf.push(b'0');
    } else {
        buf.extend_from_slice(fmt.format(v).as_bytes());
    }
}

/// Longest CSV row: 13 numbers of at most 24 bytes, their commas, a mode.
const ROW_MAX: usize = 13 * 25 + 8 + 1;

/// Rows assembled in a fixed block of bytes: each number is copied in with
/// fixed-size moves instead of a `memcpy` call (the profile's second cost
/// after the float formatting), and rows are written in place, not copied.
struct Rows {
    bytes: Box<[u8]>,
    len: usize,
    fmt: zmij::Buffer,
}

impl Rows {
    /// A block for at least `bytes` bytes of rows (plus one row's slack).
    fn with_capacity(bytes: usize) -> Self {
        Rows {
            bytes: vec![0; bytes + ROW_MAX + 32].into_boxed_slice(),
            len: 0,
            fmt: zmij::Buffer::new(),
        }
    }

    /// Whether one more row fits.
    #[inline(always)]
    fn fits_row(&self) -> bool {
        self.len + ROW_MAX + 32 <= self.bytes.len()
    }

    /// The rows written so far.
    fn filled(&self) -> &[u8] {
        &self.bytes[..self.len]
    }

    fn clear(&mut self) {
        self.len = 0;
    }

    /// Appends the header line (once, at the start).
    fn header(&mut self) {
        let line = CSV_HEADER.as_bytes();
        self.bytes[self.len..self.len + line.len()].copy_from_slice(line);
        self.len += line.len();
        self.byte(b'\n');
    }

    /// Appends the row of `s`: the bytes of [`csv_row`]. The caller checks
    /// [`fits_row`](Self::fits_row) first.
    #[inline(always)]
    fn row(&mut self, s: &Sample) {
        for v in row_values(s) {
            self.number(v);
            self.byte(b',');
        }
        Self::put(&mut self.bytes, &mut self.len, s.mode.as_str().as_bytes());
        self.byte(b'\n');
    }

    /// Appends `src` (at most 32 bytes) at `*len`.
    #[inline(always)]
    fn put(bytes: &mut [u8], len: &mut usize, src: &[u8]) {
        let n = src.len();
        let at = *len;
        let dst = &mut bytes[at..at + 32];
        // Two overlapping fixed-size moves cover any length in 1..=32.
        if n >= 16 {
            dst[..16].copy_from_slice(&src[..16]);
            dst[n - 16..n].copy_from_slice(&src[n - 16..]);
        } else if n >= 8 {
            dst[..8].copy_from_slice(&src[..8]);
            dst[n - 8..n].copy_from_slice(&src[n - 8..]);
        } else if n >= 4 {
            dst[..4].copy_from_slice(&src[..4]);
            dst[n - 4..n].copy_from_slice(&src[n - 4..]);
        } else {
            for (d, s) in dst.iter_mut().zip(src) {
                *d = *s;
            }
        }
        *len = at + n;
    }

    #[inline(always)]
    fn byte(&mut self, b: u8) {
        self.bytes[self.len] = b;
        self.len += 1;
    }

    /// The same bytes as [`push_f64`], through Żmij (about half of Ryū's
    /// instructions here). Both print the shortest representation that
    /// round-trips, identically, except that Żmij writes a positive exponent
    /// as `e+16` where Ryū writes `e16`: the `+` is dropped.
    #[inline(always)]
    fn number(&mut self, v: f64) {
        if v == 0.0 {
            self.byte(b'0');
            return;
        }
        let text = self.fmt.format(v).as_bytes();
        let n = text.len();
        // A positive exponent has two or three digits (|v| ≥ 1e16): e+NN, e+NNN.
        match [3, 4]
            .into_iter()
            .find(|&back| n > back && text[n - back] == b'+')
        {
            Some(back) => {
                Self::put(&mut self.bytes, &mut self.len, &text[..n - back]);
                Self::put(&mut self.bytes, &mut self.len, &text[n - back + 1..]);
            }
            None => Self::put(&mut self.bytes, &mut self.len, text),
        }
    }
}

/// The numeric values of a CSV row, in column order (the mode follows them).
pub fn row_values(s: &Sample) -> [f64; 13] {
    [
        s.t,
        s.m.x,
        s.m.y,
        s.theta,
        s.n.x,
        s.n.y,
        s.p.x,
        s.p.y,
        s.e.x,
        s.e.y,
        s.input.v,
        s.input.omega,
        s.lyapunov,
    ]
}

/// Appends one CSV row for a sample.
pub fn csv_row(buf: &mut Vec<u8>, s: &Sample, fmt: &mut ryu::Buffer) {
    for v in row_values(s) {
        push_f64(buf, v, fmt);
        buf.push(b',');
    }
    buf.extend_from_slice(s.mode.as_str().as_bytes());
    buf.push(b'\n');
}

/// The whole CSV document of a run.
pub fn csv(run: &Run) -> Vec<u8> {
    let mut buf = Vec::with_capacity(64 + run.samples.len() * 200);
    buf.extend_from_slice(CSV_HEADER.as_bytes());
    buf.push(b'\n');
    let mut fmt = ryu::Buffer::new();
    for s in &run.samples {
        csv_row(&mut buf, s, &mut fmt);
    }
    buf
}

/// Streams samples as CSV rows (header first) to a writer, in chunks of
/// 64 KiB: memory does not grow with the number of rows. The bytes are
/// exactly those of [`csv`] (which formats through Ryū, this through Żmij).
/// Use it as the [`SampleSink`] of
/// [`simulate_into`](crate::sim::simulate_into), then call
/// [`finish`](Self::finish). [`stream_csv`] does the same on several threads.
pub struct CsvWriter<W: Write> {
    out: W,
    rows: Rows,
    error: Option<io::Error>,
}

impl<W: Write> CsvWriter<W> {
    /// A writer that has the header ready.
    pub fn new(out: W) -> Self {
        let mut rows = Rows::with_capacity(BUFFER);
        rows.header();
        CsvWriter {
            out,
            rows,
            error: None,
        }
    }

    /// Writes what is buffered and returns the writer, or the first error.
    pub fn finish(mut self) -> io::Result<W> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        self.out.write_all(self.rows.filled())?;
        self.out.flush()?;
        Ok(self.out)
    }
}

impl<W: Write> SampleSink for CsvWriter<W> {
    fn accept(&mut self, sample: &Sample) {
        if self.error.is_some() {
            return;
        }
        if !self.rows.fits_row() {
            if let Err(e) = self.out.write_all(self.rows.filled()) {
                self.error = Some(e);
                return;
            }
            self.rows.clear();
        }
        self.rows.row(sample);
    }
}

/// Samples a formatter thread takes at a time.
const CHUNK: usize = 1024;

/// Runs `produce` (a simulation) on its own thread with a [`SampleSink`]
/// whose rows are formatted on `formatters` worker threads, and writes the
/// CSV (header first, rows in order) to `out` on the calling thread, as the
/// chunks come back. The bytes are exactly those of [`CsvWriter`]; memory
/// stays bounded (a few chunks of 1024 rows in flight), whatever the number
/// of rows. Returns what `produce` returned and the first write error, if
/// any (after an error the rest of the rows are dropped).
///
/// ```
/// use intertrack_core::output::{csv, stream_csv};
/// use intertrack_core::scenario::Scenario;
/// use intertrack_core::sim::{simulate, simulate_into};
///
/// let s = Scenario::paper();
/// let mut bytes = Vec::new();
/// let (run, written) = stream_csv(&mut bytes, 2, |sink| {
///     simulate_into(&s.problem, &s.options, sink)
/// });
/// written.unwrap();
/// run.unwrap();
/// assert_eq!(bytes, csv(&simulate(&s.problem, &s.options).unwrap()));
/// ```
pub fn stream_csv<W, R, F>(out: &mut W, formatters: usize, produce: F) -> (R, io::Result<()>)
where
    W: Write,
    R: Send,
    F: FnOnce(&mut dyn SampleSink) -> R + Send,
{
    use std::collections::BTreeMap;
    use std::sync::{mpsc, Mutex, PoisonError};

    let formatters = formatters.max(1);
    // Bounded queues keep memory flat: the producer waits when the
    // formatters fall behind, the formatters when the writer does.
    let (job_tx, job_rx) = mpsc::sync_channel::<(usize, Vec<Sample>)>(2 * formatters);
    let (done_tx, done_rx) = mpsc::sync_channel::<(usize, Rows)>(2 * formatters);
    let (spare_tx, spare_rx) = mpsc::channel::<Vec<Sample>>();
    let jobs = Mutex::new(job_rx);
    let blocks: Mutex<Vec<Rows>> = Mutex::new(Vec::new());
    std::thread::scope(|scope| {
        for _ in 0..formatters {
            let (done_tx, spare_tx) = (done_tx.clone(), spare_tx.clone());
            let (jobs, blocks) = (&jobs, &blocks);
            scope.spawn(move || loop {
                let job = jobs.lock().unwrap_or_else(PoisonError::into_inner).recv();
                let Ok((index, samples)) = job else { break };
                let block = blocks.lock().unwrap_or_else(PoisonError::into_inner).pop();
                let mut rows = block.unwrap_or_else(|| Rows::with_capacity(CHUNK * ROW_MAX));
                rows.clear();
                for s in &samples {
                    rows.row(s);
                }
                let _ = spare_tx.send(samples);
                if done_tx.send((index, rows)).is_err() {
                    break;
                }
            });
        }
        drop((done_tx, spare_tx));
        let producer = scope.spawn(move || {
            let mut sink = Chunks {
                chunk: Vec::with_capacity(CHUNK),
                index: 0,
                jobs: job_tx,
                spare: spare_rx,
            };
            let result = produce(&mut sink);
            sink.send();
            result
        });
        let mut written = out
            .write_all(CSV_HEADER.as_bytes())
            .and_then(|()| out.write_all(b"\n"));
        let mut next = 0;
        let mut waiting = BTreeMap::new();
        for (index, rows) in done_rx {
            waiting.insert(index, rows);
            while let Some(rows) = waiting.remove(&next) {
                if written.is_ok() {
                    written = out.write_all(rows.filled());
                }
                blocks
                    .lock()
                    .unwrap_or_else(PoisonError::into_inner)
                    .push(rows);
                next += 1;
            }
        }
        let result = match producer.join() {
            Ok(result) => result,
            Err(panic) => std::panic::resume_unwind(panic),
        };
        (result, written.and_then(|()| out.flush()))
    })
}

/// The producer's side of [`stream_csv`]: samples gathered into chunks.
struct Chunks {
    chunk: Vec<Sample>,
    index: usize,
    jobs: std::sync::mpsc::SyncSender<(usize, Vec<Sample>)>,
    spare: std::sync::mpsc::Receiver<Vec<Sample>>,
}

impl Chunks {
    /// Hands the current chunk (if not empty) to the formatters.
    fn send(&mut self) {
        if self.chunk.is_empty() {
            return;
        }
        let mut next = self
            .spare
            .try_recv()
            .unwrap_or_else(|_| Vec::with_capacity(CHUNK));
        next.clear();
        let full = std::mem::replace(&mut self.chunk, next);
        // Fails only if every formatter has stopped, which they do only
        // when the writer has: the rows are not wanted any more.
        let _ = self.jobs.send((self.index, full));
        self.index += 1;
    }
}

impl SampleSink for Chunks {
    fn accept(&mut self, sample: &Sample) {
        self.chunk.push(*sample);
        if self.chunk.len() == CHUNK {
            self.send();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_floats_are_ryu_floats() {
        let mut a = Vec::new();
        let mut ryu = ryu::Buffer::new();
        let mut row = Rows::with_capacity(0);
        let mut check = |v: f64| {
            a.clear();
            row.clear();
            push_f64(&mut a, v, &mut ryu);
            row.number(v);
            assert_eq!(a, row.filled(), "{v:e}");
        };
        for v in [
            1.0,
            -0.0,
            0.1,
            1e15,
            1e16,
            1.5e16,
            -2e17,
            1e99,
            1e100,
            1.7976931348623157e308,
            5e-324,
            1e-7,
            123456789.125,
            f64::NAN,
            f64::INFINITY,
            -f64::INFINITY,
        ] {
            check(v);
        }
        // Every binade, from bit patterns of a fixed generator.
        let mut x = 0x9E37_79B9_7F4A_7C15_u64;
        for _ in 0..200_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            check(f64::from_bits(x));
        }
    }

    #[test]
    fn streamed_rows_equal_in_memory_rows() {
        use crate::sim::{Input, Mode};
        use glam::DVec2;
        let mut run = crate::sim::simulate(
            &crate::scenario::Scenario::paper().problem,
            &crate::sim::SimOptions {
                t_end: 1.0,
                ..Default::default()
            },
        )
        .unwrap();
        // Values with every notation Ryū uses (and one row past a chunk).
        let odd = Sample {
            t: 1e300,
            m: DVec2::new(-1.5e16, 2e-310),
            theta: -0.0,
            n: DVec2::new(1e22, 1.0),
            p: DVec2::new(f64::MAX, f64::MIN_POSITIVE),
            e: DVec2::new(-7e-5, 3.25),
            input: Input {
                v: 1e21,
                omega: -123456.789,
            },
            commanded: Input {
                v: 2e21,
                omega: 0.5,
            },
            lyapunov: 4.5e17,
            mode: Mode::Sliding,
        };
        run.samples.extend(std::iter::repeat_n(odd, 2000));
        let mut csv = CsvWriter::new(Vec::new());
        for s in &run.samples {
            csv.accept(s);
        }
        let streamed = csv.finish().unwrap();
        assert!(streamed.len() > 2 * BUFFER);
        let whole = super::csv(&run);
        assert!(streamed == whole);
        // On worker threads: the same bytes, whatever the number of
        // formatters (chunks come back out of order with several).
        assert!(run.samples.len() > 2 * CHUNK);
        for formatters in [1, 2, 3, 8] {
            let mut bytes = Vec::new();
            let (count, written) = stream_csv(&mut bytes, formatters, |sink| {
                run.samples.iter().for_each(|s| sink.accept(s));
                run.samples.len()
            });
            written.unwrap();
            assert_eq!(count, run.samples.len());
            assert!(bytes == whole, "{formatters} formatters");
        }
        // No samples: the header alone.
        let mut bytes = Vec::new();
        stream_csv(&mut bytes, 2, |_| ()).1.unwrap();
        assert_eq!(bytes, format!("{CSV_HEADER}\n").as_bytes());
    }

    /// A writer that fails after `left` bytes.
    struct Fails {
        left: usize,
        seen: usize,
    }

    impl Write for Fails {
        fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
            if self.left == 0 {
                return Err(io::Error::other("disk full"));
            }
            let n = buf.len().min(self.left);
            self.left -= n;
            self.seen += n;
            Ok(n)
        }
        fn flush(&mut self) -> io::Result<()> {
            Ok(())
        }
    }

    /// A write error is returned once, the producer still finishes, and
    /// nothing after the error is written.
    #[test]
    fn a_failed_write_is_reported_and_the_run_completes() {
        let run = crate::sim::simulate(
            &crate::scenario::Scenario::paper().problem,
            &crate::sim::SimOptions {
                t_end: 20.0,
                ..Default::default()
            },
        )
        .unwrap();
        let mut out = Fails {
            left: 100_000,
            seen: 0,
        };
        let (count, written) = stream_csv(&mut out, 2, |sink| {
            run.samples.iter().for_each(|s| sink.accept(s));
            run.samples.len()
        });
        assert_eq!(count, run.samples.len());
        assert_eq!(written.unwrap_err().to_string(), "disk full");
        assert_eq!(out.seen, 100_000);
    }
}
