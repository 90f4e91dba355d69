//! Image and report output. Every file is written to a temporary name beside its target and
//! renamed into place, so a failure never leaves a half-written file.
use std::path::{Path, PathBuf};

use crate::error::{EngineError, Result};
use crate::render::Frame;

/// Check, before any GPU work, that `path` can be created: its folder exists and is writable.
pub fn check_writable(path: &Path) -> Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if !dir.is_dir() {
        return Err(EngineError::io(
            path,
            "cannot write output: its folder does not exist",
        ));
    }
    if path.is_dir() {
        return Err(EngineError::io(path, "cannot write output: it is a folder"));
    }
    let probe = temp_name(path);
    std::fs::write(&probe, b"")
        .and_then(|_| std::fs::remove_file(&probe))
        .map_err(|e| EngineError::io(path, format!("cannot write output: {e}")))
}

fn temp_name(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.{}.tmp", std::process::id()))
}

/// Write via a temporary file and rename; the temporary is removed on failure.
pub fn write_atomic(path: &Path, write: impl FnOnce(&Path) -> Result<()>) -> Result<()> {
    let tmp = temp_name(path);
    let result =
        write(&tmp).and_then(|_| std::fs::rename(&tmp, path).map_err(|e| EngineError::io(path, e)));
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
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

pub fn write_png(frame: &Frame, path: &Path) -> Result<()> {
    write_rgb_png(&to_rgb8(frame), path)
}

pub fn write_rgb_png(img: &image::RgbImage, path: &Path) -> Result<()> {
    write_atomic(path, |tmp| {
        img.save_with_format(tmp, image::ImageFormat::Png)
            .map_err(|e| EngineError::io(path, e))
    })
}

/// OpenEXR, 32-bit float RGBA: exactly the rendered radiance (alpha = coverage).
pub fn write_exr(frame: &Frame, path: &Path) -> Result<()> {
    let data: Vec<f32> = frame.radiance.iter().flatten().copied().collect();
    let img = image::Rgba32FImage::from_raw(frame.width, frame.height, data)
        .ok_or_else(|| EngineError::io(path, "frame size does not match its pixels"))?;
    write_atomic(path, |tmp| {
        img.save_with_format(tmp, image::ImageFormat::OpenExr)
            .map_err(|e| EngineError::io(path, e))
    })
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

pub fn write_json(value: &impl serde::Serialize, path: &Path) -> Result<()> {
    let text = serde_json::to_string_pretty(value).map_err(|e| EngineError::io(path, e))?;
    write_atomic(path, |tmp| {
        std::fs::write(tmp, text + "\n").map_err(|e| EngineError::io(path, e))
    })
}
