//! `intertrack render` as a user runs it: files, formats, determinism, errors.
//! Needs a GPU adapter (software is fine: apt-get install mesa-vulkan-drivers).

use std::process::{Command, Output};

fn intertrack(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_intertrack"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("the binary runs")
}

fn ok(o: &Output) {
    assert!(
        o.status.success(),
        "exit {:?}: {}",
        o.status.code(),
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn png_frame_is_written_and_deterministic() {
    let dir = tempfile::tempdir().unwrap();
    let a = dir.path().join("a.png");
    let b = dir.path().join("b.png");
    for out in [&a, &b] {
        ok(&intertrack(&[
            "render",
            "--scenario",
            "assets/scenarios/sliding.toml",
            "--time",
            "1.25",
            "--size",
            "481x271",
            "--out",
            out.to_str().unwrap(),
            "-q",
        ]));
    }
    let (a, b) = (std::fs::read(a).unwrap(), std::fs::read(b).unwrap());
    assert_eq!(&a[1..4], b"PNG");
    assert!(a == b, "same command, same bytes");
    let decoder = png::Decoder::new(std::io::Cursor::new(&a));
    let info = decoder.read_info().unwrap();
    assert_eq!((info.info().width, info.info().height), (481, 271));
}

#[test]
fn sequences_to_gif_apng_and_directory() {
    let dir = tempfile::tempdir().unwrap();
    let gif = dir.path().join("s.gif");
    let apng = dir.path().join("s.apng");
    let frames = dir.path().join("frames");
    for out in [&gif, &apng, &frames] {
        ok(&intertrack(&[
            "render",
            "--scenario",
            "assets/scenarios/sliding.toml",
            "--from",
            "1",
            "--to",
            "1.5",
            "--fps",
            "10",
            "--size",
            "320x180",
            "--out",
            out.to_str().unwrap(),
            "-q",
        ]));
    }
    assert_eq!(&std::fs::read(&gif).unwrap()[..6], b"GIF89a");
    let names: Vec<String> = std::fs::read_dir(&frames)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names.len(), 6, "{names:?}");
    assert!(frames.join("frame_00000.png").exists() && frames.join("frame_00005.png").exists());
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&apng).unwrap()));
    let reader = decoder.read_info().unwrap();
    assert_eq!(
        reader.info().animation_control().map(|a| a.num_frames),
        Some(6)
    );
    // Only the outputs: no temporary files left.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 3);
}

#[test]
fn bad_render_requests_exit_2_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.png");
    let o = out.to_str().unwrap();
    let gif = dir.path().join("x.gif");
    let g = gif.to_str().unwrap();
    for (args, needle) in [
        (vec!["--time", "99"], "--time 99"),
        (vec!["--time", "-1"], "--time -1"),
        (vec!["--from", "0", "--to", "2"], "holds one frame"),
        (vec!["--size", "0x10"], "1..=8192"),
        (vec!["--size", "big"], "WxH"),
        (vec!["--view", "side"], "side"),
        (vec!["--set", "rho=0"], "controller.rho"),
        (vec!["--msaa", "2"], "must be auto, 1 or 4"),
    ] {
        let mut full = vec!["render"];
        full.extend(args.iter());
        full.extend(["--out", o]);
        let r = intertrack(&full);
        assert_eq!(
            r.status.code(),
            Some(2),
            "{args:?}: {}",
            String::from_utf8_lossy(&r.stderr)
        );
        assert!(
            String::from_utf8_lossy(&r.stderr).contains(needle),
            "{args:?}"
        );
        assert!(!out.exists());
    }
    let r = intertrack(&[
        "render", "--from", "0", "--to", "1", "--fps", "0", "--out", g,
    ]);
    assert_eq!(r.status.code(), Some(2));
    assert!(!gif.exists());
    let r = intertrack(&[
        "render",
        "--out",
        dir.path().join("x.bmp").to_str().unwrap(),
    ]);
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains(".bmp"));
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

/// `--out -` writes the same PNG to standard output; a sequence there is bad input.
#[test]
fn png_frame_to_stdout() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("a.png");
    let args = |out: &str| {
        [
            "render",
            "--scenario",
            "assets/scenarios/sliding.toml",
            "--time",
            "1.25",
            "--size",
            "160x90",
            "-q",
            "--out",
        ]
        .iter()
        .map(|s| s.to_string())
        .chain([out.to_string()])
        .collect::<Vec<String>>()
    };
    let to_file = args(file.to_str().unwrap());
    ok(&intertrack(
        &to_file.iter().map(String::as_str).collect::<Vec<_>>(),
    ));
    let to_stdout = args("-");
    let o = intertrack(&to_stdout.iter().map(String::as_str).collect::<Vec<_>>());
    ok(&o);
    assert_eq!(&o.stdout[1..4], b"PNG");
    assert!(
        o.stdout == std::fs::read(&file).unwrap(),
        "same bytes as the file"
    );
    assert!(!std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("-")
        .exists());

    let o = intertrack(&["render", "--from", "0", "--to", "1", "--out", "-", "-q"]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("--out -") && err.contains("one PNG frame"),
        "{err}"
    );
    assert!(o.stdout.is_empty());
}

#[test]
fn gif_has_one_shared_palette_and_is_deterministic() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.gif"), dir.path().join("b.gif"));
    for out in [&a, &b] {
        ok(&intertrack(&[
            "render",
            "--scenario",
            "assets/scenarios/sliding.toml",
            "--from",
            "1",
            "--to",
            "2",
            "--fps",
            "10",
            "--size",
            "320x180",
            "--out",
            out.to_str().unwrap(),
            "-q",
        ]));
    }
    let (a, b) = (std::fs::read(a).unwrap(), std::fs::read(b).unwrap());
    assert!(a == b, "same command, same bytes");
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::Indexed);
    let mut decoder = options.read_info(&a[..]).unwrap();
    assert!(decoder.global_palette().is_some_and(|p| p.len() == 256 * 3));
    let mut n = 0;
    while let Some(frame) = decoder.read_next_frame().unwrap() {
        assert!(frame.palette.is_none(), "frame {n} has a local palette");
        n += 1;
    }
    assert_eq!(n, 11);
}
