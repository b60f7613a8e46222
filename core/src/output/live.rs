//! The temporary files and folders this process has alive, so that nothing
//! of them is left behind when it is stopped.
//!
//! Every output is written under a temporary name beside its destination
//! and renamed into place when complete (see [`super::Destination`]). A
//! [`Temp`] registers such a path here for as long as it lives and removes
//! it when dropped uncommitted. When the process is told to stop (SIGINT,
//! SIGTERM), the front end calls [`stop`]: it runs the registered stop hooks
//! (e.g. killing an `ffmpeg` child that writes a temporary file), removes
//! every registered path and exits, while no commit can run. Commits
//! ([`commit`]) hold the same lock: a stop waits for a commit under way to
//! finish, and a commit asked for after a stop never starts.
//!
//! Std only: the signal handler itself is installed by the front end.

use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard};

type Hook = Box<dyn FnMut() + Send>;

struct Live {
    /// Registered temporary paths, with their ids.
    temps: Vec<(u64, PathBuf)>,
    /// Stop hooks, with their ids.
    hooks: Vec<(u64, Hook)>,
    next_id: u64,
}

static LIVE: Mutex<Live> = Mutex::new(Live {
    temps: Vec::new(),
    hooks: Vec::new(),
    next_id: 0,
});

/// The registry; a thread that panicked while holding it left it consistent
/// (every change is one push or one removal).
fn lock() -> MutexGuard<'static, Live> {
    LIVE.lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// A temporary path (a file or a folder) registered for removal: on drop,
/// or by [`stop`]. [`Temp::disarm`] forgets it once it has been renamed.
#[derive(Debug)]
pub struct Temp {
    id: u64,
    path: PathBuf,
}

impl Temp {
    /// Registers `path` before anything is created there: what the caller
    /// (or a child process) then creates at `path` is removed on drop or stop.
    pub fn reserve(path: PathBuf) -> Temp {
        let mut live = lock();
        let id = live.next_id;
        live.next_id += 1;
        live.temps.push((id, path.clone()));
        Temp { id, path }
    }

    /// The temporary path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Forgets the path without removing it (it was renamed into place).
    pub fn disarm(self) {
        unregister(self.id);
        std::mem::forget(self);
    }
}

fn unregister(id: u64) {
    lock().temps.retain(|(i, _)| *i != id);
}

impl Drop for Temp {
    fn drop(&mut self) {
        remove_path(&self.path);
        unregister(self.id);
    }
}

/// Removes a file, or a folder with everything in it (only ever one of
/// our temporary paths). Missing is fine.
fn remove_path(path: &Path) {
    match std::fs::symlink_metadata(path) {
        Ok(m) if m.is_dir() => {
            // Writer threads may still be adding files: try a few times.
            for _ in 0..5 {
                if std::fs::remove_dir_all(path).is_ok() || !path.exists() {
                    break;
                }
            }
        }
        Ok(_) => {
            let _ = std::fs::remove_file(path);
        }
        Err(_) => {}
    }
}

/// A registered stop hook; unregistered on drop.
pub struct StopHook {
    id: u64,
}

impl Drop for StopHook {
    fn drop(&mut self) {
        lock().hooks.retain(|(i, _)| *i != self.id);
    }
}

/// Registers `hook` to run first when the process is stopped (e.g. kill a
/// child process that writes one of our temporary paths), until the
/// returned guard is dropped.
pub fn on_stop(hook: impl FnMut() + Send + 'static) -> StopHook {
    let mut live = lock();
    let id = live.next_id;
    live.next_id += 1;
    live.hooks.push((id, Box::new(hook)));
    StopHook { id }
}

/// Runs `rename` — the step that puts finished outputs into place — while
/// no stop can remove them half-way: a stop waits for it, and it never
/// starts after a stop (the process is exiting then).
pub fn commit<T>(rename: impl FnOnce() -> T) -> T {
    let _live = lock();
    rename()
}

/// Stops the process: runs the stop hooks, removes every registered
/// temporary path, then calls `die` (which should end the process, e.g. by
/// the signal's default action) or else exits with `code`, holding the
/// registry all the while so that no commit runs and no new temporary path
/// is registered meanwhile. Existing destinations are untouched: only
/// temporary paths are removed.
pub fn stop(code: i32, die: impl FnOnce()) -> ! {
    let mut live = lock();
    for (_, hook) in &mut live.hooks {
        hook();
    }
    for (_, path) in &live.temps {
        remove_path(path);
    }
    // A writer that had registered its path just before the stop may have
    // created it since: look once more.
    std::thread::sleep(std::time::Duration::from_millis(20));
    for (_, path) in &live.temps {
        remove_path(path);
    }
    die();
    std::process::exit(code)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_temp_is_removed_on_drop_and_kept_when_disarmed() {
        let dir = tempfile::tempdir().unwrap();
        let file = Temp::reserve(dir.path().join("a.tmp"));
        std::fs::write(file.path(), "x").unwrap();
        let folder = Temp::reserve(dir.path().join("d.tmp"));
        std::fs::create_dir(folder.path()).unwrap();
        std::fs::write(folder.path().join("f"), "x").unwrap();
        let kept = dir.path().join("kept.tmp");
        let k = Temp::reserve(kept.clone());
        std::fs::write(&kept, "y").unwrap();
        k.disarm();
        drop(file);
        drop(folder);
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, vec![std::ffi::OsString::from("kept.tmp")]);
    }
}
