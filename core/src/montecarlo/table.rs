//! The results of a study as the CLI writes them: the bands' CSV and the
//! summary's JSON (one implementation for the CLI and the Python package).

use super::{Bands, MonteCarlo, Percentiles};
use crate::output::push_f64;

/// The CSV header, exactly.
pub const MONTECARLO_HEADER: &str = "t,err_p5,err_p50,err_p95,err_max,inside_fraction";

/// The bands as CSV: [`MONTECARLO_HEADER`], then one row per sample time.
pub fn bands_csv(b: &Bands) -> Vec<u8> {
    let mut buf = Vec::with_capacity(64 + b.t.len() * 120);
    buf.extend_from_slice(MONTECARLO_HEADER.as_bytes());
    buf.push(b'\n');
    let mut fmt = ryu::Buffer::new();
    for i in 0..b.t.len() {
        let row = [
            b.t[i],
            b.p5[i],
            b.p50[i],
            b.p95[i],
            b.max[i],
            b.inside_fraction[i],
        ];
        for (k, v) in row.into_iter().enumerate() {
            if k > 0 {
                buf.push(b',');
            }
            push_f64(&mut buf, v, &mut fmt);
        }
        buf.push(b'\n');
    }
    buf
}

fn percentiles_json(p: Option<Percentiles>) -> serde_json::Value {
    p.map_or(
        serde_json::Value::Null,
        |p| serde_json::json!({ "p5": p.p5, "p50": p.p50, "p95": p.p95 }),
    )
}

/// The summary as JSON (`failures_not_listed` only when the failures list
/// was cut at [`MAX_LISTED_FAILURES`](super::MAX_LISTED_FAILURES)).
pub fn summary_json(mc: &MonteCarlo) -> serde_json::Value {
    let s = &mc.summary;
    let mut json = serde_json::json!({
        "runs": s.runs,
        "base_seed": s.base_seed,
        "finished": s.finished,
        "entered": s.entered,
        "settled": s.settled,
        "first_entry_time": percentiles_json(s.first_entry),
        "settling_time": percentiles_json(s.settling_time),
        "saturated_fraction": percentiles_json(s.saturated_fraction),
        "failures": s.failures.iter().map(|f| serde_json::json!({
            "run": f.run,
            "seed": f.seed,
            "reason": f.reason,
        })).collect::<Vec<_>>(),
    });
    let not_listed = s.failed.saturating_sub(s.failures.len());
    if let (true, Some(map)) = (not_listed > 0, json.as_object_mut()) {
        map.insert("failures_not_listed".into(), not_listed.into());
    }
    json
}
