//! Prints mode statistics of the synthetic demo scene (no GPU needed).
use intertrack::render::demo::{demo_scene, DemoParams};
use intertrack::render::Mode;

fn main() {
    let scene = demo_scene(&DemoParams::default());
    for m in Mode::ALL {
        let n = scene.samples.iter().filter(|s| s.mode == m).count();
        println!("{m:?}: {n}");
    }
    for s in scene.samples.iter().step_by(50).take(30) {
        println!(
            "t={:.2} e=({:.3},{:.3}) mode={:?} m=({:.2},{:.2})",
            s.t, s.e[0], s.e[1], s.mode, s.m[0], s.m[1]
        );
    }
}
