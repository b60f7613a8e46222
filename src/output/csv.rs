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

/// One row being assembled, in a fixed buffer: the numbers are copied in
/// with fixed-size moves instead of a `memcpy` call each (the profile's
/// second cost after the float formatting), then the row is appended at once.
struct RowBuf {
    bytes: [u8; ROW_MAX + 32],
    len: usize,
}

impl RowBuf {
    /// Appends `src` (at most 24 bytes).
    #[inline(always)]
    fn put(&mut self, src: &[u8]) {
        let n = src.len();
        let at = self.len;
        let dst = &mut self.bytes[at..at + 32];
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
        self.len = at + n;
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
    fn number(&mut self, v: f64, fmt: &mut zmij::Buffer) {
        if v == 0.0 {
            self.byte(b'0');
            return;
        }
        let text = fmt.format(v).as_bytes();
        let n = text.len();
        // A positive exponent has two or three digits (|v| ≥ 1e16): e+NN, e+NNN.
        match [3, 4]
            .into_iter()
            .find(|&back| n > back && text[n - back] == b'+')
        {
            Some(back) => {
                self.put(&text[..n - back]);
                self.put(&text[n - back + 1..]);
            }
            None => self.put(text),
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

/// [`csv_row`] through Żmij and a row buffer: the same bytes.
fn csv_row_fast(buf: &mut Vec<u8>, s: &Sample, fmt: &mut zmij::Buffer, row: &mut RowBuf) {
    row.len = 0;
    for v in row_values(s) {
        row.number(v, fmt);
        row.byte(b',');
    }
    row.put(s.mode.as_str().as_bytes());
    row.byte(b'\n');
    buf.extend_from_slice(&row.bytes[..row.len]);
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
/// exactly those of [`csv`] (which formats through Ryū, this through Żmij). Use it as the [`SampleSink`] of
/// [`simulate_into`](crate::sim::simulate_into), then call [`finish`](Self::finish).
pub struct CsvWriter<W: Write> {
    out: W,
    buf: Vec<u8>,
    fmt: zmij::Buffer,
    row: Box<RowBuf>,
    error: Option<io::Error>,
}

impl<W: Write> CsvWriter<W> {
    /// A writer that has the header ready.
    pub fn new(out: W) -> Self {
        let mut buf = Vec::with_capacity(BUFFER + 512);
        buf.extend_from_slice(CSV_HEADER.as_bytes());
        buf.push(b'\n');
        CsvWriter {
            out,
            buf,
            fmt: zmij::Buffer::new(),
            row: Box::new(RowBuf {
                bytes: [0; ROW_MAX + 32],
                len: 0,
            }),
            error: None,
        }
    }

    /// Writes what is buffered and returns the writer, or the first error.
    pub fn finish(mut self) -> io::Result<W> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        self.out.write_all(&self.buf)?;
        self.out.flush()?;
        Ok(self.out)
    }
}

impl<W: Write> SampleSink for CsvWriter<W> {
    fn accept(&mut self, sample: &Sample) {
        if self.error.is_some() {
            return;
        }
        csv_row_fast(&mut self.buf, sample, &mut self.fmt, &mut self.row);
        if self.buf.len() >= BUFFER {
            if let Err(e) = self.out.write_all(&self.buf) {
                self.error = Some(e);
            }
            self.buf.clear();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_floats_are_ryu_floats() {
        let mut a = Vec::new();
        let (mut ryu, mut zmij) = (ryu::Buffer::new(), zmij::Buffer::new());
        let mut row = RowBuf {
            bytes: [0; ROW_MAX + 32],
            len: 0,
        };
        let mut check = |v: f64| {
            a.clear();
            row.len = 0;
            push_f64(&mut a, v, &mut ryu);
            row.number(v, &mut zmij);
            assert_eq!(a, &row.bytes[..row.len], "{v:e}");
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
        assert!(streamed == super::csv(&run));
    }
}
