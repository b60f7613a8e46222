//! Wall time of the test-side reference integrator
//! (core/tests/integration/reference.rs) on the paper's 20 s run at
//! h = 1e-4, the run the accuracy bar compares against:
//! `cargo bench -p intertrack-core --bench reference`. (It was a "test"
//! that only printed this time.)

#[allow(dead_code)]
#[path = "../tests/integration/reference.rs"]
mod reference;

use reference::{reference_run, RefParams};

fn main() {
    let p = RefParams::paper(2.0);
    let runs = 3;
    let mut best = f64::INFINITY;
    let mut samples = 0;
    for _ in 0..runs {
        let start = std::time::Instant::now();
        samples = std::hint::black_box(reference_run(&p, 20.0, 0.01, 1e-4)).len();
        best = best.min(start.elapsed().as_secs_f64());
    }
    println!("reference integrator, one 20 s paper run at h = 1e-4: {best:.3} s wall (best of {runs}, {samples} samples)");
}
