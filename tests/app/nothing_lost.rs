//! The rule of issue 20, over every subcommand and every file option: no
//! command deletes, truncates or replaces anything it was not asked to
//! write, and a command that fails (exit ≠ 0) or is stopped (SIGINT,
//! SIGTERM) leaves every path exactly as it was.
//!
//! Each case runs in a folder holding a sentinel file and the outputs of an
//! earlier run (known bytes); afterwards the folder's whole tree, bytes
//! included, must be what it was: no file changed, none removed, no
//! temporary file left. The render cases need a GPU adapter (software is
//! fine: apt-get install mesa-vulkan-drivers); the MP4 cases need ffmpeg and
//! say so when they are skipped.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use crate::common::cli::{intertrack, intertrack_in, spawn_intertrack, stderr};

/// Every path under a folder, with the bytes of each regular file (`None`:
/// a folder).
type Tree = BTreeMap<PathBuf, Option<Vec<u8>>>;

fn tree(dir: &Path) -> Tree {
    fn walk(root: &Path, dir: &Path, into: &mut Tree) {
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            let rel = path.strip_prefix(root).unwrap().to_path_buf();
            if path.is_dir() {
                into.insert(rel, None);
                walk(root, &path, into);
            } else if path.is_file() {
                into.insert(rel, Some(std::fs::read(&path).unwrap()));
            } else {
                // A FIFO: present, not read (that would block).
                into.insert(rel, Some(b"(not a regular file)".to_vec()));
            }
        }
    }
    let mut t = Tree::new();
    walk(dir, dir, &mut t);
    t
}

/// A scratch folder with a sentinel file and earlier outputs.
struct Folder {
    dir: tempfile::TempDir,
}

impl Folder {
    /// The folder with `sentinel.txt` and each of `existing` (a path
    /// relative to it; folders are made) holding known bytes.
    fn new(existing: &[&str]) -> Folder {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("sentinel.txt"), "keep me\n").unwrap();
        let f = Folder { dir };
        for name in existing {
            let path = f.dir.path().join(name);
            std::fs::create_dir_all(path.parent().unwrap()).unwrap();
            std::fs::write(&path, format!("an earlier output: {name}\n")).unwrap();
        }
        f
    }

    /// A path in the folder, as an argument.
    fn p(&self, name: &str) -> String {
        self.dir.path().join(name).to_str().unwrap().to_string()
    }

    /// Copies a scenario of assets/scenarios in as `name`.
    fn scenario(&self, asset: &str, name: &str) -> String {
        let from = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("assets/scenarios")
            .join(asset);
        std::fs::copy(from, self.dir.path().join(name)).unwrap();
        self.p(name)
    }

    fn tree(&self) -> Tree {
        tree(self.dir.path())
    }
}

/// Runs `args` (in `cwd`, else the repository root) and checks: exit ≠ 0
/// (`code` when given), one line on stderr containing `needle`, and the
/// folder exactly as it was.
fn fails_and_keeps(f: &Folder, args: &[&str], code: Option<i32>, needle: &str) {
    let before = f.tree();
    let o = intertrack(args);
    let err = stderr(&o);
    assert!(!o.status.success(), "{args:?} succeeded: {err}");
    if let Some(code) = code {
        assert_eq!(o.status.code(), Some(code), "{args:?}: {err}");
    }
    assert_eq!(err.lines().count(), 1, "{args:?}: one line, got {err:?}");
    assert!(err.contains(needle), "{args:?}: {err:?} lacks {needle:?}");
    assert_eq!(f.tree(), before, "{args:?} changed the folder");
}

const MC: [&str; 6] = [
    "montecarlo",
    "--runs",
    "2",
    "--set",
    "digital.noise_position=0.005",
    "-q",
];

#[test]
fn failing_simulate_runs_leave_every_path_as_it_was() {
    let f = Folder::new(&["o.csv", "o.json"]);
    let (csv, json) = (f.p("o.csv"), f.p("o.json"));
    let dotted = format!("{}/./o.csv", f.dir.path().display());
    let s = f.scenario("paper.toml", "s.toml");
    let base = ["simulate", "--t-end", "1", "-q"];
    let cases: Vec<(Vec<&str>, Option<i32>, &str)> = vec![
        // Item 2: a destination that cannot be created is found before any work.
        (
            vec!["--out", &csv, "--json", "/proc/x.json"],
            Some(2),
            "cannot write /proc/x.json",
        ),
        (
            vec!["--out", "/proc/x.csv", "--json", &json],
            Some(2),
            "cannot write /proc/x.csv",
        ),
        (
            vec!["--out", &csv, "--json", "/no/such/x.json"],
            Some(2),
            "does not exist",
        ),
        (
            vec!["--out", &csv, "--json", f.dir.path().to_str().unwrap()],
            Some(2),
            "directory",
        ),
        // A device that fails when written: the files are not committed.
        (
            vec!["--out", &csv, "--json", "/dev/full"],
            None,
            "/dev/full",
        ),
        (
            vec!["--out", "/dev/full", "--json", &json],
            None,
            "/dev/full",
        ),
        // Item 3: one path twice; the scenario file as an output.
        (vec!["--out", &csv, "--json", &csv], Some(2), "same file"),
        (vec!["--out", &csv, "--json", &dotted], Some(2), "same file"),
        (
            vec!["--scenario", &s, "--out", &s],
            Some(2),
            "the scenario file",
        ),
        (
            vec!["--scenario", &s, "--out", &csv, "--json", &s],
            Some(2),
            "the scenario file",
        ),
        // Bad input.
        (
            vec!["--out", &csv, "--json", &json, "--set", "rho=0"],
            Some(2),
            "rho",
        ),
    ];
    for (args, code, needle) in cases {
        let full: Vec<&str> = base.iter().copied().chain(args).collect();
        fails_and_keeps(&f, &full, code, needle);
    }
}

#[test]
fn failing_montecarlo_runs_leave_every_path_as_it_was() {
    let f = Folder::new(&["o.csv", "o.json"]);
    let (csv, json) = (f.p("o.csv"), f.p("o.json"));
    let s = f.scenario("gritsbot.toml", "s.toml");
    let cases: Vec<(Vec<&str>, Option<i32>, &str)> = vec![
        (
            vec!["--out", &csv, "--json", "/proc/x.json"],
            Some(2),
            "cannot write /proc/x.json",
        ),
        (
            vec!["--out", &csv, "--json", "/dev/full"],
            None,
            "/dev/full",
        ),
        (
            vec!["--out", "/dev/full", "--json", &json],
            None,
            "/dev/full",
        ),
        (vec!["--out", &csv, "--json", &csv], Some(2), "same file"),
        (
            vec!["--out", &s, "--json", &json],
            Some(2),
            "the scenario file",
        ),
    ];
    for (args, code, needle) in cases {
        let full: Vec<&str> = MC
            .iter()
            .copied()
            .chain(["--scenario", &s])
            .chain(args)
            .collect();
        fails_and_keeps(&f, &full, code, needle);
    }
}

#[test]
fn failing_sweeps_and_merges_leave_every_path_as_it_was() {
    let f = Folder::new(&["o.csv", "o.png", "m.csv"]);
    let (csv, png, merged) = (f.p("o.csv"), f.p("o.png"), f.p("m.csv"));
    let s = f.scenario("paper.toml", "s.toml");
    let (p1, p2) = (f.p("p1.csv"), f.p("p2.csv"));
    for (i, part) in [(1, &p1), (2, &p2)] {
        let shard = format!("{i}/2");
        let o = intertrack(&[
            "sweep",
            "--t-end",
            "1",
            "--x",
            "k1=0.5:1:4",
            "--shard",
            &shard,
            "--out",
            part,
            "-q",
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let sweep = ["sweep", "--t-end", "1", "--x", "k1=0.5:1:2", "-q"];
    let cases: Vec<(Vec<&str>, Option<i32>, &str)> = vec![
        (
            vec!["--out", &csv, "--png", "/proc/x.png"],
            Some(2),
            "cannot write /proc/x.png",
        ),
        (vec!["--out", &csv, "--png", &csv], Some(2), "same file"),
        (vec!["--out", &png, "--png", &png], Some(2), "same file"),
        (
            vec!["--scenario", &s, "--out", &s],
            Some(2),
            "the scenario file",
        ),
        (vec!["--out", &csv, "--set", "rho=0"], Some(2), "rho"),
    ];
    for (args, code, needle) in cases {
        let full: Vec<&str> = sweep.iter().copied().chain(args).collect();
        fails_and_keeps(&f, &full, code, needle);
    }
    let merge = ["sweep", "merge", &p1, &p2];
    let cases: Vec<(Vec<&str>, Option<i32>, &str)> = vec![
        (vec!["--out", &p1], Some(2), "the input part"),
        (
            vec!["--out", &merged, "--png", &p2],
            Some(2),
            "the input part",
        ),
        (
            vec!["--out", &merged, "--png", &merged],
            Some(2),
            "same file",
        ),
        (
            vec!["--out", &merged, "--png", "/proc/x.png"],
            Some(2),
            "cannot write /proc/x.png",
        ),
        (
            vec!["--out", "/proc/x.csv"],
            Some(2),
            "cannot write /proc/x.csv",
        ),
    ];
    for (args, code, needle) in cases {
        let full: Vec<&str> = merge.iter().copied().chain(args).collect();
        fails_and_keeps(&f, &full, code, needle);
    }
}

/// `/dev/null` takes any number of outputs: nothing written there can be lost.
#[test]
fn dev_null_may_be_named_twice() {
    let o = intertrack(&[
        "simulate",
        "--t-end",
        "1",
        "--out",
        "/dev/null",
        "--json",
        "/dev/null",
        "-q",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn failing_renders_leave_every_path_as_it_was() {
    let f = Folder::new(&[
        "o.csv",
        "m.csv",
        "a.gif",
        "frames/frame_00000.png",
        "frames/notes.txt",
        "old/frame_00000.png",
    ]);
    let render = ["render", "--t-end", "1", "--size", "32x32", "-q"];
    let seq = ["--from", "0", "--to", "0.2", "--fps", "10"];
    let dir = f.p("");
    let frames = f.p("frames");
    let gif = f.p("a.gif");
    let cases: Vec<(Vec<&str>, Option<i32>, &str)> = vec![
        // Item 1: a folder holding anything but our frames is refused.
        (
            seq.iter().copied().chain(["--out", &dir]).collect(),
            Some(2),
            "\"a.gif\"",
        ),
        (
            seq.iter().copied().chain(["--out", &frames]).collect(),
            Some(2),
            "notes.txt",
        ),
        // Item 17: the destination is checked before rendering, and named once.
        (
            vec!["--out", "/proc/x.png"],
            Some(2),
            "cannot write /proc/x.png",
        ),
        (
            seq.iter()
                .copied()
                .chain(["--out", "/proc/x.gif"])
                .collect(),
            Some(2),
            "/proc/x.gif",
        ),
        (
            seq.iter()
                .copied()
                .chain(["--out", "/proc/frames"])
                .collect(),
            Some(2),
            "/proc",
        ),
        (
            vec!["--from", "0", "--to", "0.2", "--fps", "0", "--out", &gif],
            Some(2),
            "--fps",
        ),
    ];
    for (args, code, needle) in cases {
        let full: Vec<&str> = render.iter().copied().chain(args).collect();
        fails_and_keeps(&f, &full, code, needle);
    }
    // A FIFO named like an image is not replaced by the finished file.
    let fifo = f.p("pipe.png");
    assert!(std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    fails_and_keeps(
        &f,
        &["render", "--t-end", "1", "--out", &fifo, "-q"],
        Some(2),
        "not a regular file",
    );
    let o = intertrack(&["render", "--out", "/proc/x.png", "-q"]);
    assert_eq!(stderr(&o).matches("os error").count(), 1, "{}", stderr(&o));
    // `--out .` in a folder of the user's files.
    let before = f.tree();
    let o = intertrack_in(
        f.dir.path(),
        &[
            "render",
            "--scenario",
            &f.scenario("paper.toml", "s.toml"),
            "--from",
            "0",
            "--to",
            "0.1",
            "--out",
            ".",
        ],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--out .:"), "{}", stderr(&o));
    let mut after = f.tree();
    after.remove(Path::new("s.toml"));
    assert_eq!(after, before, "--out . changed the folder");
    // The heatmap renders, then its device fails: the CSV is not committed.
    let sweep = [
        "sweep",
        "--t-end",
        "1",
        "--x",
        "k1=0.5:1:2",
        "--size",
        "64x64",
        "-q",
    ];
    let csv = f.p("o.csv");
    let full: Vec<&str> = sweep
        .iter()
        .copied()
        .chain(["--out", &csv, "--png", "/dev/full"])
        .collect();
    fails_and_keeps(&f, &full, None, "/dev/full");
}

/// Item 1: a folder of our own frames from an earlier, longer render gets
/// the new frames, and the old ones beyond them are removed; the user's
/// other folders are untouched.
#[test]
fn a_frame_folder_of_ours_is_replaced_and_nothing_else_is_touched() {
    let f = Folder::new(&[]);
    let frames = f.p("frames");
    let render = |to: &str| {
        let o = intertrack(&[
            "render", "--t-end", "1", "--from", "0", "--to", to, "--fps", "10", "--size", "16x16",
            "--out", &frames, "-q",
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
    };
    render("0.5");
    let names = |dir: &str| {
        let mut n: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        n.sort();
        n
    };
    assert_eq!(names(&frames).len(), 6);
    render("0.2");
    assert_eq!(
        names(&frames),
        ["frame_00000.png", "frame_00001.png", "frame_00002.png"]
    );
    // An empty folder takes frames too.
    let empty = f.p("empty");
    std::fs::create_dir(&empty).unwrap();
    let o = intertrack(&[
        "render", "--t-end", "1", "--from", "0", "--to", "0.1", "--fps", "10", "--size", "16x16",
        "--out", &empty, "-q",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(names(&empty), ["frame_00000.png", "frame_00001.png"]);
    assert_eq!(
        std::fs::read_to_string(f.p("sentinel.txt")).unwrap(),
        "keep me\n"
    );
}

/// Item 17: the smallest sizes the help allows render.
#[test]
fn one_pixel_wide_and_one_pixel_images_render() {
    let f = Folder::new(&[]);
    for size in ["1x1", "1x100", "100x1", "2x1"] {
        let out = f.p(&format!("{size}.png"));
        let o = intertrack(&[
            "render", "--t-end", "1", "--size", size, "--out", &out, "-q",
        ]);
        assert!(o.status.success(), "--size {size}: {}", stderr(&o));
        let d = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&out).unwrap()));
        let info = d.read_info().unwrap();
        let (w, h) = size.split_once('x').unwrap();
        assert_eq!(
            (info.info().width, info.info().height),
            (w.parse().unwrap(), h.parse().unwrap())
        );
    }
}

/// Starts `args`, waits until a temporary path (`….tmp-PID…`) appears under
/// the folder (or `delay` passes, for commands that write only at the end),
/// sends `signal`, and checks: the process died of that signal (after our
/// handler's cleanup), and the folder is exactly as it was.
fn stopped_keeps(f: &Folder, args: &[&str], signal: &str, wait_for_temp: bool) {
    let before = f.tree();
    let mut child = spawn_intertrack(args);
    let start = Instant::now();
    let has_temp = |t: &Tree| t.keys().any(|p| p.to_string_lossy().contains(".tmp-"));
    if wait_for_temp {
        while !has_temp(&tree(f.dir.path())) {
            assert!(
                start.elapsed() < Duration::from_secs(60),
                "{args:?}: no temporary file appeared"
            );
            assert!(
                child.try_wait().unwrap().is_none(),
                "{args:?} ended before it was stopped"
            );
            std::thread::sleep(Duration::from_millis(5));
        }
    } else {
        std::thread::sleep(Duration::from_millis(700));
    }
    let kill = std::process::Command::new("kill")
        .args([&format!("-{signal}"), &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let out = child.wait_with_output().unwrap();
    // Our handler cleans up, then the process dies of the signal itself
    // (as a shell reports it: 130, 143), not of anything else.
    use std::os::unix::process::ExitStatusExt;
    let number = if signal == "INT" { 2 } else { 15 };
    assert_eq!(
        out.status.signal(),
        Some(number),
        "{args:?} after SIG{signal}: {:?} {}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        f.tree(),
        before,
        "{args:?} after SIG{signal} changed the folder"
    );
}

#[test]
fn stopped_runs_remove_their_temporaries_and_keep_every_file() {
    for signal in ["INT", "TERM"] {
        let f = Folder::new(&["o.csv", "o.json"]);
        let (csv, json) = (f.p("o.csv"), f.p("o.json"));
        // The CSV streams into its temporary file as the run goes.
        stopped_keeps(
            &f,
            &[
                "simulate",
                "--t-end",
                "5000",
                "--sample-dt",
                "0.001",
                "--out",
                &csv,
                "--json",
                &json,
                "-q",
            ],
            signal,
            true,
        );
        // Monte Carlo and sweeps write at the end: stopped mid-run.
        let mc = [
            "montecarlo",
            "--scenario",
            "assets/scenarios/gritsbot.toml",
            "--set",
            "digital.noise_position=0.005",
            "--runs",
            "20000",
            "--out",
            &csv,
            "--json",
            &json,
            "-q",
        ];
        stopped_keeps(&f, &mc, signal, false);
        stopped_keeps(
            &f,
            &["sweep", "--x", "k1=0.5:5:4000", "--out", &csv, "-q"],
            signal,
            false,
        );
    }
}

#[test]
fn stopped_renders_remove_their_temporaries_and_keep_every_file() {
    let ffmpeg = std::process::Command::new("ffmpeg")
        .arg("-version")
        .output()
        .is_ok_and(|o| o.status.success());
    let mut outs = vec!["a.gif", "a.apng", "frames", "new"];
    if ffmpeg {
        outs.push("a.mp4");
    } else {
        eprintln!("skipping the MP4 case: ffmpeg is not on the PATH");
    }
    for signal in ["INT", "TERM"] {
        let f = Folder::new(&["a.gif", "a.apng", "a.mp4", "frames/frame_00000.png"]);
        for out in &outs {
            let path = f.p(out);
            stopped_keeps(
                &f,
                &[
                    "render", "--from", "0", "--to", "20", "--fps", "30", "--size", "96x64",
                    "--out", &path, "-q",
                ],
                signal,
                true,
            );
        }
    }
}

/// `check --json` goes through the same output checks as `simulate`'s: a
/// destination that cannot be created, or the scenario file itself, is
/// refused before any work and nothing changes.
#[test]
fn failing_checks_leave_every_path_as_it_was() {
    let f = Folder::new(&["o.json"]);
    let s = f.scenario("paper.toml", "s.toml");
    let base = ["check", "--t-end", "1"];
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["--json", "/proc/x.json"], "cannot write /proc/x.json"),
        (vec!["--scenario", &s, "--json", &s], "the scenario file"),
    ];
    for (args, needle) in cases {
        let full: Vec<&str> = base.iter().copied().chain(args).collect();
        fails_and_keeps(&f, &full, Some(2), needle);
    }
}
