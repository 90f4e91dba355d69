//! Issue 38: SIGINT or SIGTERM at any point of a render leaves no staged `.tmp` file beside
//! its outputs, and no output: a large render is signalled while its outputs are written, and
//! again before any is staged.
use std::os::unix::process::ExitStatusExt;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The files in `dir` (names).
fn files(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect()
}

/// Start a 4096 x 4096 render of the teapot writing a PNG, an EXR and the stats into `dir`.
fn start(dir: &Path) -> std::process::Child {
    Command::new(env!("CARGO_BIN_EXE_anisophong"))
        .args(["render", "teapot", "--width", "4096", "--height", "4096"])
        .arg("--out")
        .arg(dir.join("t.png"))
        .arg("--exr")
        .arg(dir.join("t.exr"))
        .arg("--stats")
        .arg(dir.join("t.json"))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap()
}

fn signal(child: &std::process::Child, name: &str) {
    let ok = Command::new("kill")
        .args([&format!("-{name}"), &child.id().to_string()])
        .status()
        .unwrap()
        .success();
    assert!(ok, "kill -{name}");
}

#[test]
fn a_signal_while_the_outputs_are_written_leaves_nothing_behind() {
    let dir = tempfile::tempdir().unwrap();
    let mut child = start(dir.path());
    // Wait for a staged output with bytes in it: the write phase (the probe files of the
    // output checks, made before any GPU work, are empty).
    let deadline = Instant::now() + Duration::from_secs(120);
    let staged = loop {
        let seen = std::fs::read_dir(dir.path()).unwrap().find_map(|e| {
            let e = e.ok()?;
            let name = e.file_name().to_string_lossy().into_owned();
            (name.ends_with(".tmp") && e.metadata().ok()?.len() > 0).then_some(name)
        });
        if let Some(name) = seen {
            break name;
        }
        assert!(Instant::now() < deadline, "no output was staged");
        assert!(
            child.try_wait().unwrap().is_none(),
            "the render ended first"
        );
        std::thread::sleep(Duration::from_millis(2));
    };
    signal(&child, "TERM");
    let status = child.wait().unwrap();
    assert_eq!(
        status.signal(),
        Some(15),
        "{status:?} (while {staged} was written)"
    );
    assert_eq!(files(dir.path()), Vec::<String>::new(), "after {staged}");
}

#[test]
fn a_signal_before_any_output_is_staged_leaves_nothing_behind() {
    let dir = tempfile::tempdir().unwrap();
    let mut child = start(dir.path());
    // During the scene's load or the GPU work.
    std::thread::sleep(Duration::from_millis(300));
    signal(&child, "INT");
    let status = child.wait().unwrap();
    assert_eq!(status.signal(), Some(2), "{status:?}");
    assert_eq!(files(dir.path()), Vec::<String>::new());
}
