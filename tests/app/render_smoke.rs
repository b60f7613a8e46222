//! Renders the synthetic demo scene headless, checks the pixels (the robot
//! where it is, the background elsewhere) and writes PNGs to
//! `target/render_smoke/` to look at.

use std::path::PathBuf;

use intertrack::render::demo::{demo_scene, DemoParams};
use intertrack::render::encode::write_png;
use intertrack::render::{
    view_rects, FrameState, OffscreenRenderer, RenderError, Rgba, RgbaImage, SceneInput, Theme,
    ViewKind, ViewLayout,
};

fn out_dir() -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/render_smoke");
    std::fs::create_dir_all(&dir).expect("create target/render_smoke");
    dir
}

/// Headless renderer; without an adapter the test fails (it never skips).
fn offscreen(scene: &intertrack::render::SceneInput, w: u32, h: u32) -> OffscreenRenderer {
    match OffscreenRenderer::new(scene, w, h) {
        Ok(r) => r,
        Err(e @ RenderError::NoAdapter(_)) => {
            panic!("these tests need a GPU adapter, never skipped (CI installs one): {e}")
        }
        Err(e) => panic!("{e}"),
    }
}

/// Pixels of `image` within `tol` per channel of `colour`, in `rect`
/// (x0, y0, x1, y1; exclusive ends) and within `radius` px of `centre`.
fn pixels_near(
    image: &RgbaImage,
    (colour, tol): (Rgba, u8),
    rect: [u32; 4],
    centre: [f64; 2],
    radius: f64,
) -> usize {
    let c = colour.to_rgba8();
    let mut count = 0;
    for y in rect[1]..rect[3] {
        for x in rect[0]..rect[2] {
            let (dx, dy) = (
                f64::from(x) + 0.5 - centre[0],
                f64::from(y) + 0.5 - centre[1],
            );
            if dx.hypot(dy) > radius {
                continue;
            }
            let p = image.pixel(x, y);
            count += usize::from((0..3).all(|k| p[k].abs_diff(c[k]) <= tol));
        }
    }
    count
}

/// Like [`pixels_near`] with tolerance 2, counting only pixels whose 3×3
/// neighbourhood is all `colour`: a filled area such as the chassis, not
/// the anti-aliased edge of a line that passes through the same grey.
fn solid_pixels_near(
    image: &RgbaImage,
    colour: Rgba,
    rect: [u32; 4],
    centre: [f64; 2],
    radius: f64,
) -> usize {
    let c = colour.to_rgba8();
    let is = |x: u32, y: u32| {
        let p = image.pixel(x, y);
        (0..3).all(|k| p[k].abs_diff(c[k]) <= 2)
    };
    let mut count = 0;
    for y in rect[1] + 1..rect[3] - 1 {
        for x in rect[0] + 1..rect[2] - 1 {
            let (dx, dy) = (
                f64::from(x) + 0.5 - centre[0],
                f64::from(y) + 0.5 - centre[1],
            );
            if dx.hypot(dy) > radius {
                continue;
            }
            let solid = (y - 1..=y + 1).all(|v| (x - 1..=x + 1).all(|u| is(u, v)));
            count += usize::from(solid);
        }
    }
    count
}

/// What a rendered frame must show, not only that it was written: the
/// theme's background over most of the image, and in the world view (if the
/// layout has one) the robot's chassis around M at the frame's sample and
/// not far from it. Returns (chassis pixels near M, background share).
fn assert_robot_and_background(
    image: &RgbaImage,
    scene: &SceneInput,
    frame: &FrameState,
) -> (usize, f64) {
    let theme = &frame.theme;
    let all = [0, 0, image.width, image.height];
    let everywhere = f64::INFINITY;
    let bg = pixels_near(image, (theme.background, 2), all, [0.0, 0.0], everywhere);
    let share = bg as f64 / f64::from(image.width * image.height);
    assert!(
        share > 0.5,
        "background covers only {:.1}% of the image",
        100.0 * share
    );
    let mut near = 0;
    for rect in view_rects(frame.layout, frame.size_px) {
        if rect.kind != ViewKind::World {
            continue;
        }
        let m = scene.samples[frame.sample].m;
        let at = frame
            .world_camera
            .px_from_world(glam::DVec2::from(m), [rect.w, rect.h]);
        let centre = [f64::from(rect.x) + at.x, f64::from(rect.y) + at.y];
        let body = scene.robot_width.unwrap_or(0.0).max(scene.d.abs());
        let radius = 1.5 * body / frame.world_camera.metres_per_px;
        let r = [rect.x, rect.y, rect.x + rect.w, rect.y + rect.h];
        near = solid_pixels_near(image, theme.chassis_fill, r, centre, radius);
        let total = solid_pixels_near(image, theme.chassis_fill, r, centre, everywhere);
        eprintln!("chassis: {near} of {total} within {radius:.0} px of M");
        assert!(
            near >= 20,
            "only {near} chassis pixels within {radius:.0} px of M at {centre:?}"
        );
        assert!(
            near * 10 >= total * 9,
            "{} of {total} chassis-coloured pixels are far from the robot",
            total - near
        );
    }
    (near, share)
}

#[test]
fn smoke_480x270_and_odd_width() {
    let scene = demo_scene(&DemoParams::default());
    let t_index = scene.samples.len() * 2 / 3;
    for (w, h) in [(480, 270), (481, 271)] {
        let mut off = offscreen(&scene, w, h);
        eprintln!("adapter: {}", off.gpu.describe());
        for layout in [ViewLayout::World, ViewLayout::Both] {
            let frame = FrameState::fit(&scene, [w, h], layout, t_index);
            let image = off.render(&frame).expect("render");
            assert_eq!(image.pixels.len(), (w * h * 4) as usize);
            let path = out_dir().join(format!("smoke_{w}x{h}_{layout:?}.png"));
            write_png(&path, &image).expect("png");
            // Not blank: background plus several other colours.
            let bg = image.pixel(0, h - 1);
            let non_bg = image.pixels.chunks_exact(4).filter(|p| *p != bg).count();
            assert!(
                non_bg > (w * h / 50) as usize,
                "{non_bg} non-background pixels"
            );
        }
    }
}

#[test]
fn figure_1280x720_light_and_dark() {
    let scene = demo_scene(&DemoParams::default());
    let mut off = offscreen(&scene, 1280, 720);
    for (name, theme) in [("light", Theme::light()), ("dark", Theme::dark())] {
        let mut frame = FrameState::fit(
            &scene,
            [1280, 720],
            ViewLayout::Both,
            scene.samples.len() / 3,
        );
        frame.theme = theme;
        let image = off.render(&frame).expect("render");
        let (near, share) = assert_robot_and_background(&image, &scene, &frame);
        eprintln!("{name}: {near} chassis px near M, background {share:.2}");
        write_png(
            out_dir().join(format!("figure_1280x720_{name}.png")),
            &image,
        )
        .expect("png");
    }
    let frame = FrameState::fit(
        &scene,
        [1280, 720],
        ViewLayout::World,
        scene.samples.len() * 3 / 4,
    );
    let image = off.render(&frame).expect("render");
    let (near, share) = assert_robot_and_background(&image, &scene, &frame);
    eprintln!("world: {near} chassis px near M, background {share:.2}");
    write_png(out_dir().join("figure_1280x720_world.png"), &image).expect("png");
    // Without MSAA lines keep their analytic anti-aliasing.
    let mut no_msaa = OffscreenRenderer::with_samples(&scene, 1280, 720, 1).expect("renderer");
    assert_eq!(no_msaa.renderer.sample_count(), 1);
    let frame = FrameState::fit(
        &scene,
        [1280, 720],
        ViewLayout::Both,
        scene.samples.len() / 3,
    );
    let image = no_msaa.render(&frame).expect("render");
    let (near, share) = assert_robot_and_background(&image, &scene, &frame);
    eprintln!("no MSAA: {near} chassis px near M, background {share:.2}");
    write_png(out_dir().join("figure_1280x720_light_msaa1.png"), &image).expect("png");
}

#[test]
fn follow_camera_close_up_both_signs_of_d() {
    use intertrack::render::demo::DemoParams;
    use intertrack::render::SwitchSet;
    for (name, d, set) in [
        ("d_pos_box", 0.3, SwitchSet::Box),
        ("d_neg_disc", -0.3, SwitchSet::Disc),
    ] {
        let scene = demo_scene(&DemoParams {
            d,
            set,
            ..DemoParams::default()
        });
        let mut off = offscreen(&scene, 640, 360);
        let mut frame = FrameState::fit(&scene, [640, 360], ViewLayout::World, 250);
        frame.follow_robot = true;
        frame.world_camera.metres_per_px = 0.004;
        frame.follow(&scene);
        let image = off.render(&frame).expect("render");
        // Followed, the robot sits in the middle of the view.
        let (near, share) = assert_robot_and_background(&image, &scene, &frame);
        eprintln!("{name}: {near} chassis px near M, background {share:.2}");
        let m = frame
            .world_camera
            .px_from_world(glam::DVec2::from(scene.samples[250].m), [640, 360]);
        assert!(
            (m.x - 320.0).abs() < 200.0 && (m.y - 180.0).abs() < 120.0,
            "{name}: M at {m:?}"
        );
        write_png(out_dir().join(format!("closeup_{name}.png")), &image).expect("png");
    }
}

#[test]
fn line_width_is_constant_in_pixels_at_any_zoom() {
    let scene = SceneInput {
        reference_path: vec![[-10.0, 0.0], [10.0, 0.0]],
        d: 0.2,
        rho: 1.0,
        ..SceneInput::default()
    };
    let mut off = offscreen(&scene, 201, 101);
    let mut widths = Vec::new();
    for metres_per_px in [0.001, 0.01, 0.1, 1.0] {
        let mut frame = FrameState::fit(&scene, [201, 101], ViewLayout::World, 0);
        frame.show_grid = false;
        frame.show_legend = false;
        frame.world_camera.center = glam::DVec2::ZERO;
        frame.world_camera.metres_per_px = metres_per_px;
        let image = off.render(&frame).expect("render");
        let bg = image.pixel(0, 0);
        let ink = Theme::light().reference.to_rgba8()[0];
        // Coverage-weighted width of the line in the middle column.
        let width: f64 = (0..image.height)
            .map(|y| {
                let p = image.pixel(100, y);
                f64::from(bg[0].abs_diff(p[0])) / f64::from(bg[0].abs_diff(ink).max(1))
            })
            .sum();
        widths.push(width);
    }
    for w in &widths {
        assert!((w - widths[0]).abs() < 0.1, "widths {widths:?}");
        assert!(
            (3.5..4.5).contains(w),
            "reference line is 4 px wide: {widths:?}"
        );
    }
}

#[test]
fn phase_only_hidpi() {
    let scene = demo_scene(&DemoParams::default());
    let mut off = offscreen(&scene, 960, 960);
    let mut frame = FrameState::fit(&scene, [960, 960], ViewLayout::Phase, 1200);
    frame.scale = 2.0;
    frame.refit(&scene);
    let image = off.render(&frame).expect("render");
    // The phase plane alone: mostly background, the error's path drawn in
    // the mode colours, and no robot (no world view).
    let (_, share) = assert_robot_and_background(&image, &scene, &frame);
    let all = [0, 0, 960, 960];
    let path: usize = frame
        .theme
        .modes
        .iter()
        .map(|&c| pixels_near(&image, (c, 24), all, [0.0, 0.0], f64::INFINITY))
        .sum();
    let chassis = solid_pixels_near(
        &image,
        frame.theme.chassis_fill,
        all,
        [0.0, 0.0],
        f64::INFINITY,
    );
    eprintln!("phase: background {share:.2}, {path} path px, {chassis} chassis px");
    assert!(path > 2000, "only {path} pixels of the error path");
    assert!(
        chassis < 50,
        "{chassis} chassis-coloured pixels in the phase plane"
    );
    write_png(out_dir().join("phase_960_scale2.png"), &image).expect("png");
}

/// Readback strips the 256-byte row padding correctly: a vertical line stays
/// vertical at an odd width (a wrong pitch would shear it).
#[test]
fn odd_width_readback_is_not_sheared() {
    let scene = SceneInput {
        reference_path: vec![[0.0, -10.0], [0.0, 10.0]],
        d: 0.2,
        rho: 1.0,
        ..SceneInput::default()
    };
    let (w, h) = (481, 271);
    let mut off = offscreen(&scene, w, h);
    let mut frame = FrameState::fit(&scene, [w, h], ViewLayout::World, 0);
    frame.show_grid = false;
    frame.show_legend = false;
    frame.world_camera.center = glam::DVec2::new(0.3, 0.0);
    frame.world_camera.metres_per_px = 0.01;
    let image = off.render(&frame).expect("render");
    let bg = image.pixel(0, 0);
    let centroid = |y: u32| {
        let (mut sum, mut wsum) = (0.0, 0.0);
        for x in 0..w {
            let d = f64::from(bg[0].abs_diff(image.pixel(x, y)[0]));
            sum += d * f64::from(x);
            wsum += d;
        }
        sum / wsum
    };
    let (top, bottom) = (centroid(5), centroid(h - 6));
    // x = 0 is 30 px left of the centre column (240.5).
    assert!((top - 210.5).abs() < 0.6, "top {top}");
    assert!((top - bottom).abs() < 0.05, "top {top} bottom {bottom}");
}

/// The two ways of feeding line segments to the GPU (storage-buffer pulling,
/// the fast path, and one instance per segment, the fallback) draw the same
/// pixels, with and without MSAA; and on Vulkan the fast path is the one used.
#[test]
fn pulled_and_instanced_lines_draw_the_same_pixels() {
    use intertrack::render::{LinePath, Renderer};
    let scene = demo_scene(&DemoParams::default());
    let (w, h) = (481, 271);
    let frame = FrameState::fit(
        &scene,
        [w, h],
        ViewLayout::Both,
        scene.samples.len() * 2 / 3,
    );
    for samples in [1, 4] {
        let mut off = offscreen(&scene, w, h);
        if off.gpu.adapter.get_info().backend == wgpu::Backend::Vulkan {
            assert_eq!(off.renderer.line_path(), LinePath::Pulled);
        }
        let mut images = Vec::new();
        for path in [LinePath::Pulled, LinePath::Instanced] {
            let (device, queue) = (&off.gpu.device, &off.gpu.queue);
            let format = off.renderer.target_format();
            let samples = off.gpu.sample_count(format, samples);
            off.renderer = Renderer::with_line_path(device, queue, format, samples, path);
            off.renderer.set_scene(device, queue, &scene);
            images.push((
                off.renderer.line_path(),
                off.render(&frame).expect("render"),
            ));
        }
        let [(a_path, a), (b_path, b)] = &images[..] else {
            unreachable!("two paths rendered");
        };
        eprintln!("compared {a_path:?} with {b_path:?} (MSAA {samples})");
        assert_eq!(*b_path, LinePath::Instanced);
        let bg = a.pixel(0, h - 1);
        let drawn = a.pixels.chunks_exact(4).filter(|p| *p != bg).count();
        assert!(drawn > (w * h / 50) as usize, "only {drawn} pixels drawn");
        let differing = a
            .pixels
            .chunks_exact(4)
            .zip(b.pixels.chunks_exact(4))
            .filter(|(p, q)| p != q)
            .count();
        assert_eq!(
            differing, 0,
            "{a_path:?} and {b_path:?} lines differ in {differing} pixels (MSAA {samples})"
        );
    }
}

/// Long world trails go through view-sized caches (only new segments are
/// drawn each frame). Forward in time, backwards (scrubbing) and after a
/// resize, the picture must match drawing every segment, up to the 8-bit
/// rounding of the cached layer.
#[test]
fn trail_caches_match_drawing_everything() {
    use intertrack::headless::scene_input;
    use intertrack::scenario::{Scenario, PAPER_TOML};
    use intertrack::sim::simulate;
    let scenario = Scenario::from_toml_str(
        PAPER_TOML,
        "paper",
        &["t_end=800".to_string(), "sample_dt=0.01".to_string()],
    )
    .expect("scenario");
    let run = simulate(&scenario.problem, &scenario.options).expect("simulates");
    let scene = scene_input(&scenario, &run);
    let at = |t: f64| (t / 0.01).round() as usize;
    let mut cached = offscreen(&scene, 481, 271);
    let mut direct = offscreen(&scene, 481, 271);
    direct.renderer.set_trail_cache(false);
    // (time, size, caches the frame uses): a cache is built when the same
    // camera comes twice, extended going forward, rebuilt going back, and
    // bypassed for the first frame after a change (here, a resize).
    for (t, size, caches) in [
        (450.0, [481, 271], 0),
        (600.0, [481, 271], 1),
        (800.0, [481, 271], 1),
        (500.0, [481, 271], 1),
        (800.0, [481, 271], 1),
        (800.0, [360, 200], 0),
        (800.0, [360, 200], 1),
    ] {
        if cached.target.size() != size {
            for off in [&mut cached, &mut direct] {
                off.target =
                    intertrack::render::OffscreenTarget::new(&off.gpu.device, size[0], size[1])
                        .expect("target");
            }
        }
        let frame = FrameState::fit(&scene, size, ViewLayout::Both, at(t));
        let a = cached.render(&frame).expect("render");
        assert_eq!(
            cached.renderer.trail_caches_in_use(),
            caches,
            "t = {t}, {size:?}"
        );
        let b = direct.render(&frame).expect("render");
        assert_eq!(direct.renderer.trail_caches_in_use(), 0);
        let worst = a
            .pixels
            .iter()
            .zip(&b.pixels)
            .map(|(p, q)| p.abs_diff(*q))
            .max()
            .unwrap_or(0);
        assert!(
            worst <= 4,
            "t = {t}, {size:?}: cached and direct differ by {worst}/255"
        );
    }
}

/// A trail bigger than the largest storage-buffer binding is drawn through
/// aligned windows of it. With that limit lowered to 4 KiB (256 points), the
/// demo scene's trails take many windows each, and must look exactly as
/// when drawn one instance per segment.
#[test]
fn lines_longer_than_a_storage_binding_are_drawn_in_windows() {
    use intertrack::render::{Headless, LinePath, OffscreenTarget, Renderer};
    let scene = demo_scene(&DemoParams::default());
    let (w, h) = (481, 271);
    let frame = FrameState::fit(&scene, [w, h], ViewLayout::Both, scene.samples.len() - 1);
    let mut images = Vec::new();
    for path in [LinePath::Pulled, LinePath::Instanced] {
        let gpu = match Headless::with_limits(|l| l.max_storage_buffer_binding_size = 4096) {
            Ok(gpu) => gpu,
            Err(e) => panic!("these tests need a GPU adapter, never skipped: {e}"),
        };
        assert_eq!(gpu.device.limits().max_storage_buffer_binding_size, 4096);
        let format = wgpu::TextureFormat::Rgba8UnormSrgb;
        let mut renderer = Renderer::with_line_path(&gpu.device, &gpu.queue, format, 1, path);
        if gpu.adapter.get_info().backend == wgpu::Backend::Vulkan {
            assert_eq!(renderer.line_path(), path);
        }
        renderer.set_scene(&gpu.device, &gpu.queue, &scene);
        let target = OffscreenTarget::new(&gpu.device, w, h).expect("target");
        let mut off = OffscreenRenderer {
            gpu,
            renderer,
            target,
        };
        images.push(off.render(&frame).expect("render"));
    }
    assert!(
        scene.samples.len() > 256 * 4,
        "the trails must span several windows"
    );
    let differing = images[0]
        .pixels
        .chunks_exact(4)
        .zip(images[1].pixels.chunks_exact(4))
        .filter(|(p, q)| p != q)
        .count();
    assert_eq!(
        differing, 0,
        "windowed and instanced lines differ in {differing} pixels"
    );
}

/// Faint extra paths (the app's Monte Carlo runs) are drawn in the world
/// view, up to the current sample only.
#[test]
fn extra_paths_are_drawn_up_to_the_current_sample() {
    let mut scene = demo_scene(&DemoParams::default());
    let n = scene.samples.len();
    // A copy of N's path shifted 0.15 m up: ink where nothing else is.
    let shifted: Vec<[f64; 2]> = scene
        .samples
        .iter()
        .map(|s| [s.n[0], s.n[1] + 0.15])
        .collect();
    let (w, h) = (480, 270);
    let render = |scene: &intertrack::render::SceneInput, sample: usize| {
        let mut off = offscreen(scene, w, h);
        let mut frame = FrameState::fit(scene, [w, h], ViewLayout::World, sample);
        frame.show_legend = false;
        off.render(&frame).expect("render")
    };
    let without = render(&scene, n - 1);
    scene.extra_paths = vec![shifted];
    let with = render(&scene, n - 1);
    let early = render(&scene, n / 10);
    let differ = |a: &intertrack::render::RgbaImage, b: &intertrack::render::RgbaImage| {
        a.pixels
            .chunks(4)
            .zip(b.pixels.chunks(4))
            .filter(|(p, q)| p.iter().zip(q.iter()).any(|(x, y)| x.abs_diff(*y) > 24))
            .count()
    };
    let whole = differ(&without, &with);
    assert!(whole > 200, "the extra path drew {whole} pixels");
    let mut early_without = scene.clone();
    early_without.extra_paths.clear();
    let partial = differ(&render(&early_without, n / 10), &early);
    assert!(
        partial < whole / 2,
        "drawn up to the current sample: {partial} vs {whole}"
    );
}

/// Update instants are dots on N's trail in the world view, drawn up to
/// the current sample only; with none the frame is the same bytes.
#[test]
fn update_markers_are_dots_on_n_up_to_the_current_sample() {
    use intertrack::render::UpdateMarker;
    let mut scene = demo_scene(&DemoParams::default());
    let n = scene.samples.len();
    let (w, h) = (480, 270);
    let render = |scene: &SceneInput, sample: usize| {
        let mut off = offscreen(scene, w, h);
        let mut frame = FrameState::fit(scene, [w, h], ViewLayout::World, sample);
        frame.show_legend = false;
        off.render(&frame).expect("render")
    };
    let differ = |a: &RgbaImage, b: &RgbaImage| {
        a.pixels
            .chunks(4)
            .zip(b.pixels.chunks(4))
            .filter(|(p, q)| p.iter().zip(q.iter()).any(|(x, y)| x.abs_diff(*y) > 24))
            .count()
    };
    let (early, last) = (n / 4, n - 1);
    let without_last = render(&scene, last);
    let without_early = render(&scene, early);
    // Ten instants over the second half of the run.
    let times: Vec<f64> = (0..10)
        .map(|k| scene.samples[n / 2 + k * (n / 2 - 1) / 10].t + 1e-3)
        .collect();
    scene.update_markers = UpdateMarker::on_trail(&scene.samples, &times);
    assert_eq!(scene.update_markers.len(), 10);
    let dots = differ(&without_last, &render(&scene, last));
    assert!(dots > 30, "the dots drew {dots} pixels");
    let before_any = render(&scene, early);
    assert_eq!(
        before_any.pixels, without_early.pixels,
        "no dot before its instant"
    );
    scene.update_markers.clear();
    assert_eq!(render(&scene, last).pixels, without_last.pixels);
}

/// The views' backgrounds (clear, grid, reference, predicted path) are
/// copied from a layer while they repeat. Every frame must be the same
/// bytes as drawing everything, whether the frame draws directly (first
/// frame after a change), builds the layer (the change repeats) or reuses
/// it, through moving robots, a camera pan, a theme and a grid switch.
#[test]
fn background_layer_gives_the_same_bytes_as_drawing_everything() {
    let scene = demo_scene(&DemoParams::default());
    let n = scene.samples.len();
    // 1× MSAA: a multisampled target is resolved, never copied into, so
    // the layer is for single-sampled targets only (CPU rasterizers).
    let one_sample = |scene| OffscreenRenderer::with_samples(scene, 320, 180, 1).expect("renderer");
    let mut layered = one_sample(&scene);
    let mut direct = one_sample(&scene);
    direct.renderer.set_background_layer(false);
    let base = FrameState::fit(&scene, [320, 180], ViewLayout::Both, 0);
    let mut panned = base.clone();
    panned.world_camera.pan_px([17.0, -9.0]);
    let mut dark = base.clone();
    dark.theme = Theme::dark();
    let mut no_grid = base.clone();
    no_grid.show_grid = false;
    // (frame variant, sample). A background is the variant and, through
    // Ωρ's colour, whether the sample is inside: the layer is built on the
    // second frame in a row with the same background, reused while it holds
    // that one, and drawn directly otherwise.
    let steps = [
        (0, 0),
        (0, n / 4),
        (0, n / 2),
        (0, n - 1),
        (1, n - 1),
        (1, n / 3),
        (1, n / 2),
        (1, n / 2),
        (2, n / 2),
        (2, n / 2),
        (2, n / 2),
        (3, n / 2),
        (3, n / 2),
        (3, n / 5),
        (0, n / 5),
        (0, n / 5),
        (0, n / 5),
    ];
    let variants = [&base, &panned, &dark, &no_grid];
    let (mut held, mut last) = (None, None);
    let mut reuses = 0;
    for (i, (variant, sample)) in steps.into_iter().enumerate() {
        let mut frame = variants[variant].clone();
        frame.sample = sample;
        let key = Some((variant, scene.in_set(&scene.samples[sample])));
        let reused = held == key;
        if !reused && last == key {
            held = key;
        }
        last = key;
        reuses += usize::from(reused);
        let a = layered.render(&frame).expect("render");
        assert_eq!(layered.renderer.background_reused(), reused, "step {i}");
        let b = direct.render(&frame).expect("render");
        assert!(!direct.renderer.background_reused());
        assert!(
            a.pixels == b.pixels,
            "step {i}: the layer changed the picture"
        );
    }
    assert!(reuses >= 4, "only {reuses} frames reused the layer");
    let mut msaa = offscreen(&scene, 320, 180);
    assert!(
        msaa.renderer.sample_count() > 1,
        "the default renderer uses MSAA"
    );
    for _ in 0..3 {
        msaa.render(&base).expect("render");
        assert!(!msaa.renderer.background_reused());
    }
}
