//! Renders the synthetic demo scene headless: a still figure (PNG) and an animation (GIF).
//!
//! `cargo run --example render_demo -- [OUT_DIR] [--dark] [--disc] [--follow]`
use std::path::PathBuf;

use intertrack::render::demo::{demo_scene, DemoParams};
use intertrack::render::encode::{write_png, GifWriter, SequenceWriter};
use intertrack::render::{
    FrameState, OffscreenRenderer, RenderError, SwitchSet, Theme, ViewLayout,
};

fn main() -> Result<(), RenderError> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let flag = |f: &str| args.iter().any(|a| a == f);
    let out = args
        .iter()
        .find(|a| !a.starts_with("--"))
        .map_or_else(|| PathBuf::from("target/render_demo"), PathBuf::from);
    std::fs::create_dir_all(&out)?;
    let params = DemoParams {
        set: if flag("--disc") {
            SwitchSet::Disc
        } else {
            SwitchSet::Box
        },
        ..DemoParams::default()
    };
    let scene = demo_scene(&params);
    let (w, h) = (1280, 720);
    let mut off = OffscreenRenderer::new(&scene, w, h)?;
    eprintln!("adapter: {}", off.gpu.describe());
    let mut frame = FrameState::fit(&scene, [w, h], ViewLayout::Both, scene.samples.len() - 1);
    if flag("--dark") {
        frame.theme = Theme::dark();
    }
    let still = off.render(&frame)?;
    write_png(out.join("figure.png"), &still)?;

    // Animation at half size, 10 fps, one frame per 0.3 s of simulated time.
    let (aw, ah) = (640, 360);
    let mut anim = OffscreenRenderer::new(&scene, aw, ah)?;
    let mut gif = SequenceWriter::spawn(
        Box::new(GifWriter::create(out.join("run.gif"), aw, ah, 10)?),
        4,
    );
    let mut af = FrameState::fit(&scene, [aw, ah], ViewLayout::Both, 0);
    af.theme = frame.theme.clone();
    if flag("--follow") {
        af.follow_robot = true;
        af.world_camera.metres_per_px *= 0.5;
    }
    for sample in (0..scene.samples.len()).step_by(30) {
        af.sample = sample;
        af.follow(&scene);
        gif.push(anim.render(&af)?)?;
    }
    gif.finish()?;
    eprintln!(
        "wrote {}/figure.png and {}/run.gif",
        out.display(),
        out.display()
    );
    Ok(())
}
