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

/// Symlinks followed at most, resolving an output (a loop ends here).
const MAX_LINKS: usize = 40;

/// The file an output at `path` replaces: `path`, or where its chain of symlinks ends (which
/// need not exist yet).
pub fn resolve_output(path: &Path) -> Result<PathBuf> {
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

/// A new empty temporary file beside the target, `O_EXCL` under an unpredictable name.
fn temp_in(dir: &Path, path: &Path) -> Result<tempfile::NamedTempFile> {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    tempfile::Builder::new()
        .prefix(&format!(".{name}."))
        .suffix(".tmp")
        .tempfile_in(dir)
        .map_err(|e| EngineError::io(path, format!("cannot write output: {e}")))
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
            return Err(EngineError::Options(format!(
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
    staged: Vec<(tempfile::TempPath, PathBuf, PathBuf)>,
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
        let tmp = temp_in(&dir, path)?.into_temp_path();
        write(&tmp).map_err(|e| EngineError::io(path, e))?;
        std::fs::set_permissions(&tmp, mode).map_err(|e| EngineError::io(path, e))?;
        self.staged.push((tmp, target, path.to_path_buf()));
        Ok(())
    }

    /// Stage `frame` as an sRGB PNG at `path`.
    pub fn png(&mut self, frame: &Frame, path: &Path) -> Result<()> {
        self.rgb_png(&to_rgb8(frame), path)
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
                .map_err(|e| EngineError::io(&path, e.error))?;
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
pub fn srgb_encode(x: f32) -> u8 {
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

/// Write `frame` as an sRGB PNG, atomically.
pub fn write_png(frame: &Frame, path: &Path) -> Result<()> {
    write_rgb_png(&to_rgb8(frame), path)
}

/// Write an RGB8 image as a PNG, atomically.
pub fn write_rgb_png(img: &image::RgbImage, path: &Path) -> Result<()> {
    let mut o = Outputs::new();
    o.rgb_png(img, path)?;
    o.commit()
}

/// OpenEXR, 32-bit float RGBA: exactly the rendered radiance (alpha = coverage).
pub fn write_exr(frame: &Frame, path: &Path) -> Result<()> {
    let mut o = Outputs::new();
    o.exr(frame, path)?;
    o.commit()
}

/// Read an OpenEXR written by [`write_exr`].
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
