//! Reading input files (scenes, meshes) with bounds: only regular files are read (a FIFO
//! would block forever, a device such as /dev/zero never ends), opened without blocking and
//! checked on the open handle (so a file swapped for a FIFO after a check cannot hang the
//! read), and never more than a size cap (a huge or growing file cannot grow memory without
//! bound).
use std::io::Read;
use std::os::unix::fs::{FileTypeExt, OpenOptionsExt};
use std::path::Path;

use crate::error::{EngineError, Result};

/// The default cap of a scene file: 16 MiB (a scene is a page of TOML).
pub const DEFAULT_SCENE_BYTES: u64 = 16 << 20;
/// The default cap of a mesh file: 4 GiB.
pub const DEFAULT_MESH_BYTES: u64 = 4 << 30;

/// The largest input files read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct InputLimits {
    /// Bytes of a scene file.
    pub scene_bytes: u64,
    /// Bytes of one mesh file (`--max-mesh-mib` on the command line).
    pub mesh_bytes: u64,
}

impl Default for InputLimits {
    fn default() -> Self {
        InputLimits {
            scene_bytes: DEFAULT_SCENE_BYTES,
            mesh_bytes: DEFAULT_MESH_BYTES,
        }
    }
}

/// What kind of file that is not a regular one `t` is, for a sentence ("it is a FIFO").
pub(crate) fn file_kind(t: &std::fs::FileType) -> &'static str {
    if t.is_dir() {
        "a folder"
    } else if t.is_fifo() {
        "a FIFO"
    } else if t.is_char_device() || t.is_block_device() {
        "a device"
    } else if t.is_socket() {
        "a socket"
    } else if t.is_file() {
        "a regular file"
    } else {
        "not a regular file"
    }
}

/// A byte count for a sentence: MiB where that is exact, else bytes.
fn bytes(n: u64) -> String {
    if n >= 1 << 20 && n % (1 << 20) == 0 {
        format!("{} MiB", n >> 20)
    } else {
        format!("{n} bytes")
    }
}

/// The most characters of a file's own text (a name, a word, a key) that a message or a note
/// repeats, so that a huge line is not echoed whole to stderr and into the stats.
pub(crate) const MAX_ECHO: usize = 200;

/// `text` as a message repeats it: at most 200 characters (`MAX_ECHO`), the rest counted.
pub fn clip(text: &str) -> std::borrow::Cow<'_, str> {
    match text.char_indices().nth(MAX_ECHO) {
        None => text.into(),
        Some((end, _)) => format!(
            "{}... ({} more characters)",
            &text[..end],
            text[end..].chars().count()
        )
        .into(),
    }
}

thread_local! {
    /// Whether this thread is inside [`guard`]: the quiet panic hook's test.
    static GUARDED: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Run `read`, a dependency's parser on a file's bytes (`what` names the file and the reader),
/// turning a panic inside it into the file's sentence: the net under the checks made before
/// calling it (issue 38: no panic on any input). With [`quiet_panics`] installed, such a
/// panic prints nothing of its own.
pub fn guard<T>(what: &str, read: impl FnOnce() -> Result<T>) -> Result<T> {
    let was = GUARDED.with(|g| g.replace(true));
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(read));
    GUARDED.with(|g| g.set(was));
    result.unwrap_or_else(|panic| {
        let why = panic
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| panic.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "no message".into());
        Err(EngineError::Scene(format!(
            "{what} failed on this file ({}); it is malformed",
            clip(&why)
        )))
    })
}

/// Install a panic hook that prints nothing for a panic [`guard`] turns into a sentence, and
/// what the hook before it printed for any other (a program's `main` calls it once).
pub fn quiet_panics() {
    let previous = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        if !GUARDED.with(|g| g.get()) {
            previous(info);
        }
    }));
}

/// Read `path` (`what`: "scene file", "mesh") as UTF-8 text of at most `cap` bytes; `how`
/// says how to raise the cap. Every refusal is one sentence naming the file.
pub(crate) fn read_text(path: &Path, what: &str, cap: u64, how: &str) -> Result<String> {
    let fail = |msg: String| EngineError::Scene(format!("{}: {msg}", path.display()));
    let data = read_bytes(path, what, cap, how)?;
    String::from_utf8(data).map_err(|e| {
        fail(format!(
            "the {what} is not UTF-8 text (byte {} is not)",
            e.utf8_error().valid_up_to()
        ))
    })
}

/// Read `path` as bytes (a binary glTF, a buffer), with [`read_text`]'s checks.
pub(crate) fn read_bytes(path: &Path, what: &str, cap: u64, how: &str) -> Result<Vec<u8>> {
    let fail = |msg: String| EngineError::Scene(format!("{}: {msg}", path.display()));
    // O_NONBLOCK: opening a FIFO for reading would otherwise wait for a writer forever.
    let file = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NONBLOCK)
        .open(path)
        .map_err(|e| fail(format!("cannot read {what}: {e}")))?;
    let meta = file
        .metadata()
        .map_err(|e| fail(format!("cannot read {what}: {e}")))?;
    if !meta.is_file() {
        return Err(fail(format!(
            "cannot read {what}: it is {}, and only regular files are read",
            file_kind(&meta.file_type())
        )));
    }
    if meta.len() > cap {
        return Err(fail(format!(
            "the {what} is {}, more than the cap of {} for a {what}{how}",
            bytes(meta.len()),
            bytes(cap)
        )));
    }
    let mut data = Vec::with_capacity(meta.len() as usize);
    // At most one byte past the cap: a file that grew while being read is refused too.
    file.take(cap.saturating_add(1))
        .read_to_end(&mut data)
        .map_err(|e| fail(format!("cannot read {what}: {e}")))?;
    if data.len() as u64 > cap {
        return Err(fail(format!(
            "the {what} grew past the cap of {} for a {what} while it was read{how}",
            bytes(cap)
        )));
    }
    Ok(data)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn special_files_and_files_over_the_cap_are_refused_in_one_sentence() {
        let dir = tempfile::tempdir().unwrap();
        let ok = dir.path().join("s.toml");
        std::fs::write(&ok, "width = 4\n").unwrap();
        assert_eq!(
            read_text(&ok, "scene file", 100, "").unwrap(),
            "width = 4\n"
        );
        // Over the cap, with the way to raise it.
        let e = read_text(&ok, "mesh", 4, " (raise it with --max-mesh-mib)").unwrap_err();
        let e = e.to_string();
        assert!(
            e.contains("is 10 bytes, more than the cap of 4 bytes") && e.contains("--max-mesh-mib"),
            "{e}"
        );
        // A folder, a device, a FIFO (which must not block).
        let e = read_text(dir.path(), "scene file", 100, "")
            .unwrap_err()
            .to_string();
        assert!(e.contains("it is a folder"), "{e}");
        let e = read_text(Path::new("/dev/zero"), "scene file", 100, "")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("/dev/zero: cannot read scene file: it is a device"),
            "{e}"
        );
        let fifo = dir.path().join("fifo.obj");
        let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
        // SAFETY: a valid NUL-terminated path.
        assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o644) }, 0);
        let e = read_text(&fifo, "mesh", 100, "").unwrap_err().to_string();
        assert!(e.contains("it is a FIFO"), "{e}");
        // Not text.
        let bin = dir.path().join("b.obj");
        std::fs::write(&bin, [b'v', 0xff, 0xfe]).unwrap();
        let e = read_text(&bin, "mesh", 100, "").unwrap_err().to_string();
        assert!(e.contains("not UTF-8 text (byte 1"), "{e}");
        // A sparse file far over the cap is refused from its size, without reading it.
        let sparse = dir.path().join("sparse.obj");
        std::fs::File::create(&sparse)
            .unwrap()
            .set_len(8 << 30)
            .unwrap();
        let e = read_text(&sparse, "mesh", DEFAULT_MESH_BYTES, "")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("is 8192 MiB, more than the cap of 4096 MiB"),
            "{e}"
        );
    }
}
