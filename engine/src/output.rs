//! Image and report output. Every file is written to a temporary file beside its target,
//! created with `O_CREAT | O_EXCL` under an unpredictable name (the `tempfile` crate), and
//! renamed into place, so a failure never leaves a half-written file; [`Outputs`] stages
//! several and renames them only when all are written, so a run that fails leaves every
//! existing output as it was. A symlinked output is resolved and its target replaced (the link
//! stays); a FIFO, device node, socket, folder or read-only file is refused.
use std::fs::Permissions;
use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};

use crate::error::{EngineError, Result};
use crate::render::Frame;
use crate::tonemap::OutputTransform;

/// Symlinks followed at most, resolving an output (a loop ends here).
const MAX_LINKS: usize = 40;

/// The file an output at `path` replaces: `path`, or where its chain of symlinks ends (which
/// need not exist yet).
pub(crate) fn resolve_output(path: &Path) -> Result<PathBuf> {
    let mut p = path.to_path_buf();
    for _ in 0..MAX_LINKS {
        match std::fs::symlink_metadata(&p) {
            Ok(m) if m.file_type().is_symlink() => {
                let link = std::fs::read_link(&p).map_err(|e| EngineError::io(path, e))?;
                p = match p.parent() {
                    Some(dir) if link.is_relative() => dir.join(link),
                    _ => link,
                };
            }
            _ => return Ok(p),
        }
    }
    Err(EngineError::io(
        path,
        format!("cannot write output: more than {MAX_LINKS} symlinks (a loop?)"),
    ))
}

/// What kind of non-regular file `m` is, for a sentence.
fn kind(m: &std::fs::Metadata) -> &'static str {
    crate::scene::input::file_kind(&m.file_type())
}

/// The resolved target of an output and its folder, refused where the folder is missing or
/// the target exists and is not a writable regular file; with the permissions the written
/// file gets (the replaced file's, else 0644).
fn target(path: &Path) -> Result<(PathBuf, PathBuf, Permissions)> {
    let target = resolve_output(path)?;
    let dir = match target.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if !dir.is_dir() {
        return Err(EngineError::io(
            path,
            "cannot write output: its folder does not exist",
        ));
    }
    let mode = match std::fs::metadata(&target) {
        Ok(m) if m.is_file() => {
            if m.permissions().readonly() {
                return Err(EngineError::io(
                    path,
                    "cannot write output: the file exists and is read-only",
                ));
            }
            m.permissions()
        }
        Ok(m) => {
            return Err(EngineError::io(
                path,
                format!(
                    "cannot write output: it is {}, not a regular file",
                    kind(&m)
                ),
            ));
        }
        Err(_) => Permissions::from_mode(0o644),
    };
    Ok((target, dir, mode))
}

/// The temporary files staged and not yet renamed or removed, for the signal thread
/// ([`remove_staged_outputs_on_signals`]): it removes them all, holding the lock, and ends the
/// process, so that no file is added or renamed while it cleans up.
static STAGED: std::sync::Mutex<Vec<PathBuf>> = std::sync::Mutex::new(Vec::new());

/// The staged list, whatever a panic elsewhere left it as (a path list has no invariant).
fn staged() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    STAGED
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// A temporary file beside its target, listed in [`STAGED`] from its creation until it is
/// renamed into place or removed (on drop).
struct Staged {
    path: Option<tempfile::TempPath>,
}

impl Staged {
    fn path(&self) -> &Path {
        self.path.as_deref().unwrap_or(Path::new(""))
    }

    /// Rename it to `target`, unlisted under the same lock.
    fn persist(mut self, target: &Path) -> std::result::Result<(), std::io::Error> {
        let mut list = staged();
        let Some(tmp) = self.path.take() else {
            return Ok(());
        };
        let listed = tmp.to_path_buf();
        list.retain(|p| *p != listed);
        tmp.persist(target).map_err(|e| {
            // Not renamed: listed again, so that a signal still removes it.
            list.push(listed);
            self.path = Some(e.path);
            e.error
        })
    }
}

impl Drop for Staged {
    fn drop(&mut self) {
        if let Some(tmp) = self.path.take() {
            let mut list = staged();
            let listed = tmp.to_path_buf();
            // Removed (by TempPath's drop) before it is unlisted: a signal in between finds
            // it listed and removes it (a no-op by then), never a file left unlisted.
            drop(tmp);
            list.retain(|p| *p != listed);
        }
    }
}

/// A new empty temporary file beside the target, `O_EXCL` under an unpredictable name, listed
/// for the signal thread before anything is written to it.
fn temp_in(dir: &Path, path: &Path) -> Result<Staged> {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    // Created and listed under one lock: a signal cannot come between the two.
    let mut list = staged();
    let tmp = tempfile::Builder::new()
        .prefix(&format!(".{name}."))
        .suffix(".tmp")
        .tempfile_in(dir)
        .map_err(|e| EngineError::io(path, format!("cannot write output: {e}")))?
        .into_temp_path();
    list.push(tmp.to_path_buf());
    Ok(Staged { path: Some(tmp) })
}

/// Make SIGINT, SIGTERM and SIGHUP remove every staged output's temporary file before they end
/// the process, so that a render interrupted while writing leaves no `.tmp` file beside its
/// outputs. The signals are blocked in the calling thread, and so in every thread it starts
/// afterwards, and a thread of their own waits for them: it removes the files, holding the
/// staged list's lock so that none is added or renamed meanwhile, and then ends the process
/// by the same signal (its default action). Call it first in `main`, before any thread is
/// started: a thread started before it would take the signal in the default way. Child
/// processes (`std::process::Command`) start with an empty signal mask.
pub fn remove_staged_outputs_on_signals() -> Result<()> {
    let signals = [libc::SIGINT, libc::SIGTERM, libc::SIGHUP];
    // SAFETY: sigset_t is plain data, initialised by sigemptyset before use; the calls take
    // valid pointers to it and change only this thread's signal mask.
    let set = unsafe {
        let mut set: libc::sigset_t = std::mem::zeroed();
        libc::sigemptyset(&mut set);
        for s in signals {
            libc::sigaddset(&mut set, s);
        }
        let r = libc::pthread_sigmask(libc::SIG_BLOCK, &set, std::ptr::null_mut());
        if r != 0 {
            return Err(EngineError::Internal(format!(
                "pthread_sigmask failed ({})",
                std::io::Error::from_raw_os_error(r)
            )));
        }
        set
    };
    std::thread::Builder::new()
        .name("signals".into())
        .spawn(move || loop {
            let mut sig: libc::c_int = 0;
            // SAFETY: `set` is a valid signal set and `sig` a valid place for the result.
            if unsafe { libc::sigwait(&set, &mut sig) } != 0 {
                continue;
            }
            let list = staged();
            for p in list.iter() {
                let _ = std::fs::remove_file(p);
            }
            // SAFETY: restoring the default action and raising the signal in this thread,
            // where it is unblocked, ends the process as the signal would have; the lock is
            // held to the end, so no output is staged or renamed after the clean-up.
            unsafe {
                libc::signal(sig, libc::SIG_DFL);
                let mut one: libc::sigset_t = std::mem::zeroed();
                libc::sigemptyset(&mut one);
                libc::sigaddset(&mut one, sig);
                libc::pthread_sigmask(libc::SIG_UNBLOCK, &one, std::ptr::null_mut());
                libc::raise(sig);
                // Not reached with a default action that terminates; the shell's convention.
                libc::_exit(128 + sig);
            }
        })
        .map(drop)
        .map_err(|e| EngineError::Internal(format!("cannot start the signal thread: {e}")))
}

/// Check, before any GPU work, that `path` can be written: its folder exists and takes a new
/// file, and it is not (nor links to) a folder, FIFO, device node, socket or read-only file.
pub fn check_writable(path: &Path) -> Result<()> {
    let (_, dir, _) = target(path)?;
    // Dropped at once: the probe file is removed.
    temp_in(&dir, path).map(drop)
}

/// Refuse one file named by two outputs (`(flag, path)` pairs, e.g. `("--out", p)`), links
/// resolved: one would silently overwrite the other.
pub fn check_distinct(outputs: &[(&str, &Path)]) -> Result<()> {
    let mut seen: Vec<(&str, PathBuf)> = Vec::new();
    for &(flag, path) in outputs {
        let resolved = resolve_output(path)?;
        let key = match (resolved.parent(), resolved.file_name()) {
            (Some(d), Some(n)) => std::fs::canonicalize(if d.as_os_str().is_empty() {
                Path::new(".")
            } else {
                d
            })
            .map(|d| d.join(n))
            .unwrap_or(resolved.clone()),
            _ => resolved.clone(),
        };
        if let Some((other, _)) = seen.iter().find(|(_, k)| *k == key) {
            return Err(EngineError::options(format!(
                "{other} and {flag} name the same file '{}'; give each output its own",
                path.display()
            )));
        }
        seen.push((flag, key));
    }
    Ok(())
}

/// Outputs written to temporary files and renamed into place together by
/// [`Outputs::commit`]; dropped without it, the temporaries are removed and no target changes.
#[derive(Default)]
pub struct Outputs {
    staged: Vec<(Staged, PathBuf, PathBuf)>,
}

impl Outputs {
    /// No outputs yet.
    pub fn new() -> Outputs {
        Outputs::default()
    }

    /// Write the output for `path` with `write`, which fills the temporary file it is given.
    pub fn stage<E: std::fmt::Display>(
        &mut self,
        path: &Path,
        write: impl FnOnce(&Path) -> std::result::Result<(), E>,
    ) -> Result<()> {
        let (target, dir, mode) = target(path)?;
        let tmp = temp_in(&dir, path)?;
        write(tmp.path()).map_err(|e| EngineError::io(path, e))?;
        std::fs::set_permissions(tmp.path(), mode).map_err(|e| EngineError::io(path, e))?;
        self.staged.push((tmp, target, path.to_path_buf()));
        Ok(())
    }

    /// Stage `frame` as an sRGB PNG at `path`.
    pub fn png(&mut self, frame: &Frame, path: &Path) -> Result<()> {
        self.rgb_png(&to_rgb8(frame), path)
    }

    /// Stage `frame` as an sRGB PNG at `path` through the output transform `t` (exposure and
    /// tone curve).
    pub fn png_with(&mut self, frame: &Frame, t: &OutputTransform, path: &Path) -> Result<()> {
        self.rgb_png(&to_rgb8_with(frame, t), path)
    }

    /// Stage an RGB8 image as a PNG at `path`.
    pub fn rgb_png(&mut self, img: &image::RgbImage, path: &Path) -> Result<()> {
        self.stage(path, |tmp| {
            img.save_with_format(tmp, image::ImageFormat::Png)
        })
    }

    /// OpenEXR, 32-bit float RGBA: exactly the rendered radiance (alpha = coverage).
    pub fn exr(&mut self, frame: &Frame, path: &Path) -> Result<()> {
        let data: Vec<f32> = frame.radiance.iter().flatten().copied().collect();
        let img = image::Rgba32FImage::from_raw(frame.width, frame.height, data)
            .ok_or_else(|| EngineError::io(path, "frame size does not match its pixels"))?;
        self.stage(path, |tmp| {
            img.save_with_format(tmp, image::ImageFormat::OpenExr)
        })
    }

    /// Stage `value` as pretty JSON at `path`.
    pub fn json(&mut self, value: &impl serde::Serialize, path: &Path) -> Result<()> {
        let text = serde_json::to_string_pretty(value).map_err(|e| EngineError::io(path, e))?;
        self.stage(path, |tmp| std::fs::write(tmp, text + "\n"))
    }

    /// Rename every staged file into place.
    pub fn commit(self) -> Result<()> {
        for (tmp, target, path) in self.staged {
            // The target may have become something else since it was checked.
            target_kind_unchanged(&target, &path)?;
            tmp.persist(&target)
                .map_err(|e| EngineError::io(&path, e))?;
        }
        Ok(())
    }
}

/// Refuse to rename over a target that became a non-regular file after the check.
fn target_kind_unchanged(target: &Path, path: &Path) -> Result<()> {
    match std::fs::symlink_metadata(target) {
        Ok(m) if !m.is_file() => Err(EngineError::io(
            path,
            format!(
                "cannot write output: it is {}, not a regular file",
                kind(&m)
            ),
        )),
        _ => Ok(()),
    }
}

/// Write one output via a temporary file and a rename; the temporary is removed on failure.
pub fn write_atomic(path: &Path, write: impl FnOnce(&Path) -> Result<()>) -> Result<()> {
    let mut o = Outputs::new();
    o.stage(path, write)?;
    o.commit()
}

/// The sRGB transfer function of a linear value, clamped to [0, 1].
pub(crate) fn srgb_encode(x: f32) -> u8 {
    let x = if x.is_nan() { 0.0 } else { x.clamp(0.0, 1.0) };
    let y = if x <= 0.003_130_8 {
        12.92 * x
    } else {
        1.055 * x.powf(1.0 / 2.4) - 0.055
    };
    (y * 255.0 + 0.5) as u8
}

/// 8-bit sRGB RGB image of a frame (background black).
pub fn to_rgb8(frame: &Frame) -> image::RgbImage {
    image::RgbImage::from_fn(frame.width, frame.height, |x, y| {
        let p = frame.radiance[(y * frame.width + x) as usize];
        image::Rgb([srgb_encode(p[0]), srgb_encode(p[1]), srgb_encode(p[2])])
    })
}

/// 8-bit sRGB RGB image of a frame through the output transform `t` (the same as
/// [`to_rgb8`] for the identity).
pub fn to_rgb8_with(frame: &Frame, t: &OutputTransform) -> image::RgbImage {
    if t.is_identity() {
        return to_rgb8(frame);
    }
    image::RgbImage::from_fn(frame.width, frame.height, |x, y| {
        let p = frame.radiance[(y * frame.width + x) as usize];
        image::Rgb(t.apply([p[0], p[1], p[2]]).map(srgb_encode))
    })
}

/// Write an RGB8 image as a PNG, atomically.
pub fn write_rgb_png(img: &image::RgbImage, path: &Path) -> Result<()> {
    let mut o = Outputs::new();
    o.rgb_png(img, path)?;
    o.commit()
}

/// OpenEXR, 32-bit float RGBA: exactly the rendered radiance (alpha = coverage). The truth's
/// cache writes it (a caller writes EXRs with [`Outputs::exr`]).
#[cfg(feature = "eval")]
pub(crate) fn write_exr(frame: &Frame, path: &Path) -> Result<()> {
    let mut o = Outputs::new();
    o.exr(frame, path)?;
    o.commit()
}

/// Read an OpenEXR written by [`Outputs::exr`].
pub fn read_exr(path: &Path) -> Result<Frame> {
    let img = image::open(path)
        .map_err(|e| EngineError::io(path, e))?
        .into_rgba32f();
    let (width, height) = img.dimensions();
    let radiance = img.pixels().map(|p| p.0).collect();
    Ok(Frame {
        width,
        height,
        radiance,
    })
}

/// Write `value` as pretty JSON, atomically.
pub fn write_json(value: &impl serde::Serialize, path: &Path) -> Result<()> {
    let mut o = Outputs::new();
    o.json(value, path)?;
    o.commit()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn staged_outputs_change_nothing_until_all_are_committed() {
        let dir = tempfile::tempdir().unwrap();
        let (a, b) = (dir.path().join("a.json"), dir.path().join("b.json"));
        std::fs::write(&a, "old a").unwrap();
        std::fs::write(&b, "old b").unwrap();
        // A run that fails after staging (validation, a later output): dropped, not committed.
        let mut o = Outputs::new();
        o.json(&1, &a).unwrap();
        o.json(&2, &b).unwrap();
        drop(o);
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "old a");
        assert_eq!(std::fs::read_to_string(&b).unwrap(), "old b");
        // A second output that cannot be written: the first stays as it was too.
        let mut o = Outputs::new();
        o.json(&1, &a).unwrap();
        let e = o.stage(&b, |_| Err("disk full")).unwrap_err().to_string();
        assert!(e.contains("b.json") && e.contains("disk full"), "{e}");
        drop(o);
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "old a");
        // Committed: both replaced, no temporary left, the files' permissions kept.
        let mut o = Outputs::new();
        o.json(&1, &a).unwrap();
        o.json(&2, &b).unwrap();
        o.commit().unwrap();
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "1\n");
        assert_eq!(std::fs::read_to_string(&b).unwrap(), "2\n");
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 2, "{names:?}");
        let mode = std::fs::metadata(&a).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o644);
    }

    #[test]
    fn a_planted_symlink_at_a_temporary_name_is_never_followed() {
        // The old probe wrote `.NAME.PID.tmp` with O_TRUNC; a link planted there truncated
        // its target. The temporaries are now O_EXCL under random names.
        let dir = tempfile::tempdir().unwrap();
        let victim = dir.path().join("victim");
        std::fs::write(&victim, "precious").unwrap();
        let out = dir.path().join("out.png");
        let planted = dir
            .path()
            .join(format!(".out.png.{}.tmp", std::process::id()));
        std::os::unix::fs::symlink(&victim, planted).unwrap();
        check_writable(&out).unwrap();
        write_json(&3, &out).unwrap();
        assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious");
        assert_eq!(std::fs::read_to_string(&out).unwrap(), "3\n");
    }
}
