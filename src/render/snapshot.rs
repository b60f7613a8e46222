//! Golden-image snapshots for tests.
//!
//! [`check`] compares an image with `DIR/NAME.png`: a pixel differs when any
//! channel differs by more than `threshold`; the check fails when more than
//! `max_diff_fraction` of the pixels differ. On failure `NAME.new.png` and
//! `NAME.diff.png` (differing pixels in magenta over a faded copy) are written
//! next to the golden file. With `UPDATE_SNAPSHOTS=1` the new image is accepted.

use std::path::{Path, PathBuf};

use super::encode::{read_png, write_png};
use super::offscreen::RgbaImage;
use super::RenderError;

/// Tolerances of a snapshot comparison.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tolerance {
    /// Largest per-channel difference (0..=255) still counted as equal.
    pub threshold: u8,
    /// Largest fraction of differing pixels that still passes.
    pub max_diff_fraction: f64,
}

impl Default for Tolerance {
    fn default() -> Self {
        Tolerance {
            threshold: 8,
            max_diff_fraction: 0.002,
        }
    }
}

/// Result of a comparison.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    /// Within tolerance.
    Match {
        /// Number of pixels above the threshold.
        differing: usize,
    },
    /// Golden file written (it was missing, or `UPDATE_SNAPSHOTS=1`).
    Written(PathBuf),
    /// Outside tolerance; the new and diff images were written.
    Mismatch {
        /// Explanation with the paths of `NAME.new.png` and `NAME.diff.png`.
        message: String,
    },
}

/// Number of pixels of `a` and `b` differing by more than `threshold`, and the diff image.
pub fn diff(a: &RgbaImage, b: &RgbaImage, threshold: u8) -> (usize, RgbaImage) {
    let mut out = RgbaImage {
        width: a.width,
        height: a.height,
        pixels: Vec::with_capacity(a.pixels.len()),
    };
    let mut differing = 0;
    for (pa, pb) in a.pixels.chunks_exact(4).zip(b.pixels.chunks_exact(4)) {
        let d = pa
            .iter()
            .zip(pb)
            .map(|(x, y)| x.abs_diff(*y))
            .max()
            .unwrap_or(0);
        if d > threshold {
            differing += 1;
            out.pixels.extend_from_slice(&[255, 0, 255, 255]);
        } else {
            let faded = |c: u8| 191 + c / 4;
            out.pixels
                .extend_from_slice(&[faded(pa[0]), faded(pa[1]), faded(pa[2]), 255]);
        }
    }
    (differing, out)
}

/// Compares `image` with the golden `dir/name.png` (see the module docs).
pub fn check(
    dir: impl AsRef<Path>,
    name: &str,
    image: &RgbaImage,
    tol: Tolerance,
) -> Result<Outcome, RenderError> {
    let dir = dir.as_ref();
    std::fs::create_dir_all(dir)?;
    let golden = dir.join(format!("{name}.png"));
    let update = std::env::var("UPDATE_SNAPSHOTS").is_ok_and(|v| v == "1");
    if update || !golden.exists() {
        write_png(&golden, image)?;
        return Ok(Outcome::Written(golden));
    }
    let expected = read_png(&golden)?;
    let new_path = dir.join(format!("{name}.new.png"));
    let diff_path = dir.join(format!("{name}.diff.png"));
    if expected.width != image.width || expected.height != image.height {
        write_png(&new_path, image)?;
        return Ok(Outcome::Mismatch {
            message: format!(
                "snapshot {name}: size {}x{} != golden {}x{}; wrote {}",
                image.width,
                image.height,
                expected.width,
                expected.height,
                new_path.display()
            ),
        });
    }
    let (differing, diff_image) = diff(&expected, image, tol.threshold);
    let total = (image.width as usize * image.height as usize).max(1);
    let fraction = differing as f64 / total as f64;
    if fraction <= tol.max_diff_fraction {
        // Stale artefacts of an earlier failure would mislead.
        let _ = std::fs::remove_file(&new_path);
        let _ = std::fs::remove_file(&diff_path);
        return Ok(Outcome::Match { differing });
    }
    write_png(&new_path, image)?;
    write_png(&diff_path, &diff_image)?;
    Ok(Outcome::Mismatch {
        message: format!(
            "snapshot {name}: {differing} pixels ({:.3}%) differ by more than {} (allowed {:.3}%); \
             wrote {} and {}; rerun with UPDATE_SNAPSHOTS=1 to accept",
            100.0 * fraction,
            tol.threshold,
            100.0 * tol.max_diff_fraction,
            new_path.display(),
            diff_path.display()
        ),
    })
}

/// Like [`check`] but panics with a clear message on mismatch (for tests).
pub fn assert_snapshot(dir: impl AsRef<Path>, name: &str, image: &RgbaImage, tol: Tolerance) {
    match check(dir, name, image, tol) {
        Ok(Outcome::Mismatch { message }) => panic!("{message}"),
        Ok(_) => {}
        Err(e) => panic!("snapshot {name}: {e}"),
    }
}
