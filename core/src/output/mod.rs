//! Writers for runs: CSV rows (streamed or in memory), a JSON summary, and
//! the destinations they go to.
//!
//! A [`Destination`] is what a file argument names: a path, or `-` for
//! standard output. The rule for every command: **a command that fails
//! leaves every path as it was, and writes nothing but its outputs.** So:
//!
//! - every destination is checked before any work ([`Destination::check`]:
//!   its folder exists and a file can be created there; [`distinct`]: no
//!   path given twice, no output naming an input);
//! - files are written under a temporary name beside the destination
//!   (`.NAME.tmp-PID`, registered in [`live`] so that a stopped process
//!   removes it) and renamed into place together, only once every output of
//!   the command is complete ([`Outputs`]): a failure removes the temporary
//!   files and renames nothing;
//! - an existing destination that is not a regular file (`/dev/null`, a
//!   FIFO, a terminal) is written in place, since renaming over it would
//!   replace the device; such writes happen before the files are renamed,
//!   so a device that fails (`/dev/full`) leaves the files untouched.
//!   Standard output is written the same way.

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::str::FromStr;

use crate::sim::Run;

mod csv;
pub mod live;
pub use csv::{csv, csv_row, push_f64, row_values, stream_csv, CsvWriter, CSV_HEADER};
use live::Temp;

/// Errors while writing output.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// Writing or renaming failed.
    #[error("cannot write {path}")]
    Io {
        /// Destination.
        path: String,
        /// The OS error.
        source: std::io::Error,
    },
    /// The destination's directory does not exist.
    #[error("cannot write {path}: directory {dir} does not exist")]
    NoDirectory {
        /// Destination.
        path: String,
        /// Its (missing) directory.
        dir: String,
    },
    /// What should be the destination's directory is a file (or another
    /// thing that is not a directory).
    #[error("cannot write {path}: {dir} is not a directory")]
    NotADirectory {
        /// Destination.
        path: String,
        /// What stands where its directory should be.
        dir: String,
    },
    /// The destination is a directory.
    #[error("cannot write {path}: it is a directory")]
    IsDirectory {
        /// Destination.
        path: String,
    },
    /// Two outputs of one command name the same file.
    #[error("{first} {first_path} and {second} {second_path} are the same file; give each output its own path")]
    SamePath {
        /// The first option, e.g. `--out`.
        first: String,
        /// Its path, as given.
        first_path: String,
        /// The second option, e.g. `--json`.
        second: String,
        /// Its path, as given.
        second_path: String,
    },
    /// An output names one of the command's inputs.
    #[error("{option} {path} is {input}; writing it would replace it: write the output elsewhere")]
    IsInput {
        /// The option, e.g. `--out`.
        option: String,
        /// The path, as given.
        path: String,
        /// What the input is, e.g. "the scenario file".
        input: String,
    },
    /// Two outputs of one command were both sent to standard output.
    #[error("{first} - and {second} - both ask for standard output; send one of them to a file")]
    BothStdout {
        /// The first option, e.g. `--out`.
        first: String,
        /// The second option, e.g. `--json`.
        second: String,
    },
}

/// Where one output of a command goes: a file, or standard output (`-`).
///
/// ```
/// use intertrack_core::output::Destination;
/// assert_eq!("-".parse::<Destination>(), Ok(Destination::Stdout));
/// assert_eq!("a.csv".parse::<Destination>(), Ok(Destination::File("a.csv".into())));
/// ```
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Destination {
    /// Standard output.
    Stdout,
    /// A file, written atomically (temporary file + rename).
    File(PathBuf),
}

impl FromStr for Destination {
    type Err = String;

    /// `-` is standard output; anything else but the empty string is a path.
    fn from_str(arg: &str) -> Result<Self, Self::Err> {
        match arg {
            "-" => Ok(Destination::Stdout),
            "" => Err("an empty path; give a file name or - for standard output".to_string()),
            path => Ok(Destination::File(PathBuf::from(path))),
        }
    }
}

impl std::fmt::Display for Destination {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Destination::Stdout => f.write_str("standard output"),
            Destination::File(path) => write!(f, "{}", path.display()),
        }
    }
}

/// Fails when more than one of a command's outputs (`(option, destination)`
/// pairs, e.g. `("--out", …)`) goes to standard output: their bytes would mix.
pub fn one_stdout(outputs: &[(&str, Option<&Destination>)]) -> Result<(), OutputError> {
    let mut stdout = outputs
        .iter()
        .filter(|(_, d)| matches!(d, Some(Destination::Stdout)))
        .map(|(name, _)| *name);
    match (stdout.next(), stdout.next()) {
        (Some(first), Some(second)) => Err(OutputError::BothStdout {
            first: first.to_string(),
            second: second.to_string(),
        }),
        _ => Ok(()),
    }
}

impl Destination {
    /// True for `-`.
    pub fn is_stdout(&self) -> bool {
        matches!(self, Destination::Stdout)
    }

    /// The path, for a file.
    pub fn path(&self) -> Option<&Path> {
        match self {
            Destination::Stdout => None,
            Destination::File(path) => Some(path),
        }
    }

    /// An I/O error of this destination, with its name.
    pub fn io_error(&self, source: io::Error) -> OutputError {
        OutputError::Io {
            path: match self {
                Destination::Stdout => "standard output".to_string(),
                Destination::File(path) => path.display().to_string(),
            },
            source,
        }
    }

    /// Fails early, before any work, when the file cannot be created: its
    /// directory is missing, it names a directory, or no file can be
    /// created beside it (a read-only folder, `/proc`): a temporary file is
    /// created there and removed again. An existing device or FIFO is not
    /// opened (a FIFO's reader would see the end of its input).
    pub fn check(&self) -> Result<(), OutputError> {
        let Destination::File(named) = self else {
            return Ok(());
        };
        let err = |source| OutputError::Io {
            path: named.display().to_string(),
            source,
        };
        let real = resolve_links(named).map_err(err)?;
        let path = &real;
        let dir = parent_dir(path);
        if dir.exists() && !dir.is_dir() {
            return Err(OutputError::NotADirectory {
                path: named.display().to_string(),
                dir: dir.display().to_string(),
            });
        }
        if !dir.is_dir() {
            return Err(OutputError::NoDirectory {
                path: named.display().to_string(),
                dir: dir.display().to_string(),
            });
        }
        match std::fs::metadata(path) {
            Ok(m) if m.is_dir() => {
                return Err(OutputError::IsDirectory {
                    path: named.display().to_string(),
                })
            }
            Ok(m) if !m.is_file() => return Ok(()),
            _ => {}
        }
        probe(path).map_err(err)
    }

    /// Opens the destination for writing. Bytes go to a temporary file that
    /// [`OutputFile::commit`] renames into place (dropped uncommitted, it is
    /// removed), or to standard output.
    pub fn create(&self) -> Result<OutputFile, OutputError> {
        let Destination::File(path) = self else {
            return Ok(OutputFile {
                target: Target::Stdout {
                    out: io::stdout().lock(),
                    closed: false,
                },
                path: PathBuf::from("-"),
                real: PathBuf::from("-"),
            });
        };
        let err = |source| OutputError::Io {
            path: path.display().to_string(),
            source,
        };
        // A symbolic link is written through: its target is what is replaced.
        let real = resolve_links(path).map_err(err)?;
        // A device or FIFO is written in place: a rename would replace it.
        let special = std::fs::metadata(&real).is_ok_and(|m| !m.is_file() && !m.is_dir());
        let target = if special {
            let file = File::options().write(true).open(&real).map_err(err)?;
            Target::Direct(BufWriter::with_capacity(BUFFER, file))
        } else {
            let tmp = Temp::reserve(temp_path(&real));
            let file = File::create(tmp.path()).map_err(err)?;
            Target::Temp {
                file: BufWriter::with_capacity(BUFFER, file),
                tmp,
            }
        };
        Ok(OutputFile {
            target,
            path: path.clone(),
            real,
        })
    }

    /// Writes `bytes` as the whole content (atomically for a file).
    pub fn write_all(&self, bytes: &[u8]) -> Result<(), OutputError> {
        let mut outputs = Outputs::default();
        outputs.write(self, bytes)?;
        outputs.commit()
    }
}

/// Creates the temporary file that writing `path` will create, and removes
/// it: the folder takes new files.
fn probe(path: &Path) -> io::Result<()> {
    let tmp = Temp::reserve(temp_path(path));
    File::options()
        .write(true)
        .create_new(true)
        .open(tmp.path())
        .map(drop)
}

/// What identifies a file: its device and inode when it exists (so that a
/// link or `./a` and `a` are the same), else its absolute path (through
/// the real folder).
#[derive(Debug, PartialEq, Eq)]
enum Identity {
    Inode(u64, u64),
    Path(PathBuf),
}

fn identity(path: &Path) -> Option<Identity> {
    if let Ok(m) = std::fs::metadata(path) {
        #[cfg(unix)]
        {
            use std::os::unix::fs::MetadataExt;
            return Some(Identity::Inode(m.dev(), m.ino()));
        }
        #[cfg(not(unix))]
        {
            let _ = m;
            return std::fs::canonicalize(path).ok().map(Identity::Path);
        }
    }
    let dir = std::fs::canonicalize(parent_dir(path)).ok()?;
    Some(Identity::Path(dir.join(path.file_name()?)))
}

/// `/dev/null` (by any name, standard output included) takes any number of
/// outputs: what is written there is dropped.
fn is_null(path: &Path) -> bool {
    std::fs::canonicalize(path).is_ok_and(|p| p == Path::new("/dev/null"))
}

/// The file behind a destination: standard output is `/dev/stdout`.
fn file_of(d: &Destination) -> &Path {
    match d {
        Destination::Stdout => Path::new("/dev/stdout"),
        Destination::File(p) => p,
    }
}

/// Fails when two of a command's outputs (`(option, destination)` pairs)
/// are one file — `a.csv` and `./a.csv`, a link and its target, `-` and
/// `/dev/stdout` — since the second would replace the first, or when an
/// output is one of its `inputs` (`(what, path)`, e.g. `("the scenario
/// file", …)`), which it would replace. `/dev/null` may be named any number
/// of times. Paths that do not exist yet are compared by their absolute
/// path.
pub fn distinct(
    outputs: &[(&str, Option<&Destination>)],
    inputs: &[(&str, &Path)],
) -> Result<(), OutputError> {
    let outputs: Vec<(&str, &Destination, Identity)> = outputs
        .iter()
        .filter_map(|(name, d)| {
            let d = (*d)?;
            let path = file_of(d);
            if is_null(path) {
                return None;
            }
            Some((*name, d, identity(path)?))
        })
        .collect();
    for (i, (first, d, id)) in outputs.iter().enumerate() {
        if let Some((second, other, _)) = outputs[i + 1..].iter().find(|(.., o)| o == id) {
            return Err(OutputError::SamePath {
                first: first.to_string(),
                first_path: d.to_string_arg(),
                second: second.to_string(),
                second_path: other.to_string_arg(),
            });
        }
        if let Some((what, input)) = inputs
            .iter()
            .find(|(_, input)| identity(input).as_ref() == Some(id))
        {
            return Err(OutputError::IsInput {
                option: first.to_string(),
                path: d.to_string_arg(),
                input: format!("{what} {}", input.display()),
            });
        }
    }
    Ok(())
}

impl Destination {
    /// The argument as the user wrote it (`-` for standard output).
    fn to_string_arg(&self) -> String {
        match self {
            Destination::Stdout => "-".to_string(),
            Destination::File(p) => p.display().to_string(),
        }
    }
}

/// An output whose bytes are all written: a temporary file waiting to be
/// renamed into place (removed if dropped first), or nothing more to do (a
/// device or standard output, already written and flushed).
pub struct Staged {
    rename: Option<(Temp, PathBuf)>,
}

/// The outputs of one command, committed together: each is written in full
/// (devices and standard output included) before any file is renamed into
/// place; if any of them fails, the temporary files are removed and no
/// destination changes. Dropped uncommitted, it removes its temporary files.
#[derive(Default)]
pub struct Outputs {
    staged: Vec<Staged>,
}

impl Outputs {
    /// Adds an open output whose bytes are all written: flushes it.
    pub fn add(&mut self, file: OutputFile) -> Result<(), OutputError> {
        self.staged.push(file.stage()?);
        Ok(())
    }

    /// Writes `bytes` as the whole content of `dest` and adds it.
    pub fn write(&mut self, dest: &Destination, bytes: &[u8]) -> Result<(), OutputError> {
        let mut out = dest.create()?;
        out.write_all(bytes).map_err(|e| out.error(e))?;
        self.add(out)
    }

    /// Renames every file into place, in order. Only a rename can fail
    /// here (the bytes are written): the files renamed before it stay, the
    /// rest are removed.
    pub fn commit(self) -> Result<(), OutputError> {
        let pending: Vec<(Temp, PathBuf)> =
            self.staged.into_iter().filter_map(|s| s.rename).collect();
        let mut renamed = 0;
        let result = live::commit(|| {
            for (tmp, path) in &pending {
                std::fs::rename(tmp.path(), path).map_err(|source| OutputError::Io {
                    path: path.display().to_string(),
                    source,
                })?;
                renamed += 1;
            }
            Ok(())
        });
        // Outside the registry's lock, which these take: the renamed are
        // forgotten, the rest removed.
        for (k, (tmp, _)) in pending.into_iter().enumerate() {
            if k < renamed {
                tmp.disarm();
            }
        }
        result
    }
}

/// Buffer size of output files (and the CSV writer's chunks).
const BUFFER: usize = 64 * 1024;

/// The file `path` names with its symbolic links followed (each relative to
/// the link's folder), so that writing through a link replaces its target and
/// keeps the link, as a shell's `>` does; a target that does not exist yet is
/// fine (it will be created). A loop, or more than 40 links, is an error.
pub fn resolve_links(path: &Path) -> io::Result<PathBuf> {
    let mut p = path.to_path_buf();
    for _ in 0..40 {
        match std::fs::symlink_metadata(&p) {
            Ok(m) if m.file_type().is_symlink() => {
                let target = std::fs::read_link(&p)?;
                p = if target.is_absolute() {
                    target
                } else {
                    parent_dir(&p).join(target)
                };
            }
            _ => return Ok(p),
        }
    }
    Err(io::Error::other(
        "too many levels of symbolic links (a loop?)",
    ))
}

fn parent_dir(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

fn temp_path(path: &Path) -> PathBuf {
    let file_name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".to_string());
    parent_dir(path).join(format!(".{file_name}.tmp-{}", std::process::id()))
}

enum Target {
    /// A temporary file beside the destination, renamed on commit.
    Temp { file: BufWriter<File>, tmp: Temp },
    /// An existing non-regular file (a device, a FIFO), written in place.
    Direct(BufWriter<File>),
    /// Standard output; `closed` once the reader has gone (a broken pipe).
    Stdout {
        out: io::StdoutLock<'static>,
        closed: bool,
    },
    /// Committed or failed.
    Done,
}

/// An open destination (see [`Destination::create`]); implements [`Write`].
///
/// On standard output a broken pipe (the reader left, as `head` does) is not
/// an error: the rest of the output is dropped.
pub struct OutputFile {
    target: Target,
    /// The destination as named (for messages).
    path: PathBuf,
    /// The file it names, symbolic links followed: what is replaced.
    real: PathBuf,
}

impl OutputFile {
    /// Wraps an I/O error of this destination with its name.
    pub fn error(&self, source: io::Error) -> OutputError {
        OutputError::Io {
            path: self.path.display().to_string(),
            source,
        }
    }

    /// Finishes: flushes, and for a file renames it into place. There is no
    /// `fsync`: a run that is killed or fails leaves the destination as it
    /// was, but durability across a power cut is left to the OS (the sync
    /// took 5–10 ms a file here, more than writing the rows). A command
    /// with several outputs commits them together with [`Outputs`].
    pub fn commit(self) -> Result<(), OutputError> {
        let mut outputs = Outputs::default();
        outputs.add(self)?;
        outputs.commit()
    }

    /// Flushes every byte (to the temporary file, the device or standard
    /// output); a file still waits to be renamed.
    fn stage(mut self) -> Result<Staged, OutputError> {
        let target = std::mem::replace(&mut self.target, Target::Done);
        let result = match target {
            Target::Temp { file, tmp } => match file.into_inner() {
                Ok(_) => Ok(Some((tmp, self.real.clone()))),
                Err(e) => Err(e.into_error()),
            },
            Target::Direct(mut file) => file.flush().map(|()| None),
            Target::Stdout { mut out, closed } => match out.flush() {
                Err(e) if !closed && e.kind() != io::ErrorKind::BrokenPipe => Err(e),
                _ => Ok(None),
            },
            Target::Done => Ok(None),
        };
        result
            .map(|rename| Staged { rename })
            .map_err(|e| self.error(e))
    }
}

impl Write for OutputFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        match &mut self.target {
            Target::Temp { file, .. } | Target::Direct(file) => file.write(buf),
            Target::Stdout { closed: true, .. } => Ok(buf.len()),
            Target::Stdout { out, closed } => match out.write(buf) {
                Err(e) if e.kind() == io::ErrorKind::BrokenPipe => {
                    *closed = true;
                    Ok(buf.len())
                }
                other => other,
            },
            Target::Done => Err(io::Error::other("output already finished")),
        }
    }

    fn flush(&mut self) -> io::Result<()> {
        match &mut self.target {
            Target::Temp { file, .. } | Target::Direct(file) => file.flush(),
            Target::Stdout { closed: true, .. } | Target::Done => Ok(()),
            Target::Stdout { out, closed } => match out.flush() {
                Err(e) if e.kind() == io::ErrorKind::BrokenPipe => {
                    *closed = true;
                    Ok(())
                }
                other => other,
            },
        }
    }
}

fn opt(v: Option<f64>) -> serde_json::Value {
    v.map_or(serde_json::Value::Null, serde_json::Value::from)
}

/// The `theorem` section of [`summary_json`]: condition (3.3) read both ways.
pub fn theorem_json(th: &crate::sim::TheoremCheck) -> serde_json::Value {
    serde_json::json!({
        "v_max": th.v_max,
        "lhs_2_rho_vmax_T": th.lhs,
        "printed": { "rhs_max": th.rhs_printed, "holds": th.printed_holds, "margin": th.margin_printed, "sigma": th.sigma_printed },
        "proof": { "rhs_min": th.rhs_proof, "holds": th.proof_holds, "margin": th.margin_proof, "sigma": th.sigma_proof },
        "disagree": th.disagree(),
        "warnings": th.warnings,
    })
}

/// The summary of a run over the horizon `t_end` (metrics, theorem check,
/// contractions) as JSON.
pub fn summary_json(run: &Run, t_end: f64) -> serde_json::Value {
    use serde_json::json;
    let m = &run.metrics;
    let th = &run.theorem;
    let broken_proof: Vec<u64> = run
        .contractions
        .iter()
        .filter(|c| c.breaks_proof())
        .map(|c| c.k)
        .collect();
    let broken_printed: Vec<u64> = run
        .contractions
        .iter()
        .filter(|c| c.breaks_printed())
        .map(|c| c.k)
        .collect();
    let worst = run
        .contractions
        .iter()
        .map(|c| c.ratio)
        .fold(None, |acc: Option<f64>, r| {
            Some(acc.map_or(r, |a| a.max(r)))
        });
    json!({
        "metrics": {
            "first_entry_time": opt(m.first_entry),
            "settling_time": opt(m.settling_time),
            "active_fraction": m.active_fraction,
            "effort_l2": m.effort_l2,
            "effort_l1": m.effort_l1,
            "peak_v": m.peak_v,
            "peak_omega": m.peak_omega,
            "switches": m.switches,
            "time_inside": m.time_in_mode[0],
            "time_on": m.time_in_mode[1],
            "time_off": m.time_in_mode[2],
            "time_sliding": m.time_in_mode[3],
            "time_saturated": m.time_saturated,
            "saturated_fraction": m.saturated_fraction,
            "peak_v_commanded": m.peak_v_commanded,
            "peak_omega_commanded": m.peak_omega_commanded,
            "updates": m.updates,
            "update_rate": opt(m.update_rate(t_end)),
            "iae": m.iae,
            "ise": m.ise,
            "final_error": m.final_error,
        },
        "theorem": theorem_json(th),
        "contraction": {
            "periods_checked": run.contractions.len(),
            "worst_ratio": opt(worst),
            "bound_proof": (-th.sigma_proof).exp(),
            "bound_printed": (-th.sigma_printed).exp(),
            "periods_breaking_proof_bound": broken_proof,
            "periods_breaking_printed_bound": broken_printed,
        },
        "solver": {
            "accepted_steps": run.stats.accepted,
            "rejected_steps": run.stats.rejected,
            "evaluations": run.stats.evaluations,
            "events": run.stats.events,
        },
    })
}

/// Writes `bytes` to `path` atomically (temporary file + rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    Destination::File(path.to_path_buf()).write_all(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Żmij with the `+` dropped prints exactly what Ryū prints.
    #[test]
    fn dash_is_stdout_and_empty_is_refused() {
        assert_eq!("-".parse::<Destination>(), Ok(Destination::Stdout));
        assert_eq!(
            "./-".parse::<Destination>(),
            Ok(Destination::File("./-".into()))
        );
        assert!("".parse::<Destination>().is_err());
    }

    #[test]
    fn one_stdout_names_both_options() {
        let out = Destination::Stdout;
        let file = Destination::File("a".into());
        assert!(one_stdout(&[("--out", Some(&out)), ("--json", Some(&file))]).is_ok());
        assert!(one_stdout(&[("--out", Some(&out)), ("--json", None)]).is_ok());
        let e = one_stdout(&[("--out", Some(&out)), ("--json", Some(&out))]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "--out - and --json - both ask for standard output; send one of them to a file"
        );
    }

    #[test]
    fn uncommitted_file_leaves_nothing_and_commit_replaces() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.txt");
        std::fs::write(&path, "old").unwrap();
        let dest = Destination::File(path.clone());
        let mut f = dest.create().unwrap();
        f.write_all(b"half").unwrap();
        drop(f);
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "old");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
        dest.write_all(b"new").unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "new");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn check_catches_missing_directories_and_directories() {
        let dir = tempfile::tempdir().unwrap();
        let missing = Destination::File(dir.path().join("no/such.csv"));
        assert!(matches!(
            missing.check(),
            Err(OutputError::NoDirectory { .. })
        ));
        // A file where the folder should be: said so, not "does not exist".
        std::fs::write(dir.path().join("file"), "x").unwrap();
        let under_file = Destination::File(dir.path().join("file/x.csv"));
        let e = under_file.check().unwrap_err();
        assert!(matches!(e, OutputError::NotADirectory { .. }), "{e:?}");
        assert!(e.to_string().ends_with("file is not a directory"), "{e}");
        let is_dir = Destination::File(dir.path().to_path_buf());
        assert!(matches!(
            is_dir.check(),
            Err(OutputError::IsDirectory { .. })
        ));
        assert!(Destination::File(dir.path().join("ok.csv")).check().is_ok());
        assert!(Destination::Stdout.check().is_ok());
    }

    /// A symbolic link is written through, as a shell's `>` does: its
    /// target gets the bytes and the link stays a link (it was replaced by a
    /// regular file); a link to a file not yet there creates it; a loop is
    /// refused and left as it was.
    #[test]
    fn links_are_written_through_and_loops_refused() {
        use std::os::unix::fs::symlink;
        let dir = tempfile::tempdir().unwrap();
        let (target, link) = (dir.path().join("t.csv"), dir.path().join("l.csv"));
        std::fs::write(&target, "old").unwrap();
        symlink("t.csv", &link).unwrap();
        Destination::File(link.clone()).write_all(b"new").unwrap();
        assert!(std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink());
        assert_eq!(std::fs::read(&target).unwrap(), b"new");
        // A link to a file that does not exist yet: the file is created.
        let (later, dangling) = (dir.path().join("later.csv"), dir.path().join("d.csv"));
        symlink(&later, &dangling).unwrap();
        Destination::File(dangling.clone()).write_all(b"x").unwrap();
        assert_eq!(std::fs::read(&later).unwrap(), b"x");
        assert!(std::fs::symlink_metadata(&dangling)
            .unwrap()
            .file_type()
            .is_symlink());
        // A loop: refused by the check and by the write; the link stays.
        let looped = dir.path().join("loop");
        symlink("loop", &looped).unwrap();
        let e = Destination::File(looped.clone()).check().unwrap_err();
        assert!(e.to_string().starts_with("cannot write"), "{e}");
        assert!(Destination::File(looped.clone()).write_all(b"y").is_err());
        assert_eq!(std::fs::read_link(&looped).unwrap(), Path::new("loop"));
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 5, "no temporary file left: {names:?}");
    }

    #[test]
    fn check_probes_that_a_file_can_be_created() {
        let e = Destination::File("/proc/x.json".into())
            .check()
            .unwrap_err();
        assert!(matches!(e, OutputError::Io { .. }), "{e:?}");
        // The chain as the CLI shows it (anyhow's `{:#}`: each cause after ": ").
        let mut shown = e.to_string();
        let mut cause = std::error::Error::source(&e);
        while let Some(c) = cause {
            shown.push_str(&format!(": {c}"));
            cause = c.source();
        }
        assert!(shown.starts_with("cannot write /proc/x.json: "), "{shown}");
        assert_eq!(shown.matches("os error").count(), 1, "{shown}");
        // A device is not opened by the check (a FIFO's reader would see an end).
        assert!(Destination::File("/dev/full".into()).check().is_ok());
        let dir = tempfile::tempdir().unwrap();
        Destination::File(dir.path().join("a")).check().unwrap();
        assert_eq!(
            std::fs::read_dir(dir.path()).unwrap().count(),
            0,
            "the probe is gone"
        );
    }

    #[test]
    fn distinct_finds_one_file_by_two_names_and_outputs_that_are_inputs() {
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("a.csv");
        let dotted = dir.path().join(".").join("a.csv");
        let (da, dd) = (Destination::File(a.clone()), Destination::File(dotted));
        let b = Destination::File(dir.path().join("b.csv"));
        // Not there yet: by the absolute path.
        let e = distinct(&[("--out", Some(&da)), ("--json", Some(&dd))], &[]).unwrap_err();
        assert!(matches!(e, OutputError::SamePath { .. }), "{e}");
        assert!(e.to_string().starts_with("--out "), "{e}");
        // There, and through a link: by the inode.
        std::fs::write(&a, "x").unwrap();
        #[cfg(unix)]
        {
            let link = dir.path().join("link.csv");
            std::os::unix::fs::symlink(&a, &link).unwrap();
            let dl = Destination::File(link);
            assert!(distinct(&[("--out", Some(&da)), ("--png", Some(&dl))], &[]).is_err());
        }
        assert!(distinct(
            &[("--out", Some(&da)), ("--json", Some(&b)), ("--png", None)],
            &[]
        )
        .is_ok());
        let e = distinct(
            &[("--out", Some(&b)), ("--json", Some(&da))],
            &[("the scenario file", &a)],
        )
        .unwrap_err();
        assert!(matches!(e, OutputError::IsInput { .. }), "{e}");
        assert!(e.to_string().contains("--json"), "{e}");
        // /dev/null takes any number of outputs.
        let null = Destination::File("/dev/null".into());
        assert!(distinct(&[("--out", Some(&null)), ("--json", Some(&null))], &[]).is_ok());
    }

    /// Item 2: one output that fails leaves every file as it was.
    #[test]
    fn outputs_are_committed_together_or_not_at_all() {
        let dir = tempfile::tempdir().unwrap();
        let (a, b) = (dir.path().join("a"), dir.path().join("b"));
        std::fs::write(&a, "old a").unwrap();
        let full = Destination::File("/dev/full".into());
        let mut outputs = Outputs::default();
        outputs
            .write(&Destination::File(a.clone()), b"new a")
            .unwrap();
        assert!(outputs.write(&full, b"lost").is_err());
        drop(outputs);
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "old a");
        assert_eq!(
            std::fs::read_dir(dir.path()).unwrap().count(),
            1,
            "no temporary file left"
        );
        let mut outputs = Outputs::default();
        outputs
            .write(&Destination::File(a.clone()), b"new a")
            .unwrap();
        outputs
            .write(&Destination::File(b.clone()), b"new b")
            .unwrap();
        assert_eq!(
            std::fs::read_to_string(&a).unwrap(),
            "old a",
            "not before the commit"
        );
        outputs.commit().unwrap();
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "new a");
        assert_eq!(std::fs::read_to_string(&b).unwrap(), "new b");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
    }
}
