use intertrack::scenario::{Scenario, PAPER_TOML};
use intertrack::sim::simulate;
fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let s = Scenario::from_toml_str(PAPER_TOML, "p", &args).unwrap();
    let run = simulate(&s.problem, &s.options).unwrap();
    for t in &run.transitions {
        println!(
            "{:.15} {:?}->{:?} e=({:.17},{:.17}) rho*e=({:.15},{:.15})",
            t.t,
            t.from,
            t.to,
            t.e.x,
            t.e.y,
            9.8 * t.e.x,
            9.8 * t.e.y
        );
    }
}
