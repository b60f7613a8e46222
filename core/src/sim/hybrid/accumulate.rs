//! Accumulators: the settling-time tracker and the output samples.

use super::{Sample, SampleSink};

/// Settling-time tracker: the last downward crossing of |ẽ| = tol after
/// which the error stays below.
pub(crate) struct Settle {
    pub(crate) tol: f64,
    pub(crate) above: bool,
    pub(crate) candidate: Option<f64>,
}

impl Settle {
    pub(crate) fn new(e0: f64, tol: f64) -> Self {
        let above = e0 >= tol;
        Settle {
            tol,
            above,
            candidate: (!above).then_some(0.0),
        }
    }
    pub(crate) fn observe(&mut self, e: f64) {
        if e >= self.tol {
            self.above = true;
            self.candidate = None;
        } else {
            self.above = false;
        }
    }
    pub(crate) fn observe_point(&mut self, t: f64, e: f64) {
        if e >= self.tol {
            self.observe(e);
        } else if self.above {
            self.candidate = Some(t);
            self.above = false;
        }
    }
    pub(crate) fn result(&self) -> Option<f64> {
        if self.above {
            None
        } else {
            self.candidate
        }
    }
}

/// Output samples at exact times i·dt, handed to a [`SampleSink`].
pub(crate) struct Output<'s> {
    pub(crate) sink: &'s mut dyn SampleSink,
    /// Samples emitted (or skipped, for a sink that wants none) so far.
    pub(crate) emitted: usize,
    pub(crate) n: usize,
    pub(crate) dt: f64,
}

impl<'s> Output<'s> {
    pub(crate) fn new(sink: &'s mut dyn SampleSink, n: usize, dt: f64) -> Self {
        sink.reserve(n);
        Output {
            sink,
            emitted: 0,
            n,
            dt,
        }
    }
    /// Emits the samples with t < t1 (or ≤ t1 when `inclusive`).
    pub(crate) fn emit_until(
        &mut self,
        t1: f64,
        inclusive: bool,
        mut make: impl FnMut(f64) -> Sample,
    ) {
        let wanted = self.sink.wants_samples();
        while self.emitted < self.n {
            let ts = self.emitted as f64 * self.dt;
            if ts < t1 || (inclusive && ts <= t1) {
                if wanted {
                    self.sink.accept(&make(ts));
                }
                self.emitted += 1;
            } else {
                break;
            }
        }
    }
}
