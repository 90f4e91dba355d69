//! The pipeline cache file (issue 39, item 1; engine/src/vk/pipeline_cache.rs): a second run
//! with the file compiles no shader, a damaged file is a note and is written anew, `none`
//! writes nothing, the default lives in the user's cache folder, and a file that cannot be
//! written is refused before any GPU work.
use std::path::Path;
use std::process::Command;

/// `render teapot` (deferred walking, 48 x 32) with `args`, `XDG_CACHE_HOME` at `cache_home`;
/// its stats' `pipeline_cache.shaders_compiled`, and its stderr.
fn render(dir: &Path, cache_home: &Path, args: &[&str]) -> (u64, String) {
    let stats = dir.join("s.json");
    let r = Command::new(env!("CARGO_BIN_EXE_anisophong"))
        .args([
            "render", "teapot", "--width", "48", "--height", "32", "--mode", "aniso",
        ])
        .args(["--pipeline", "deferred", "--edge", "walk"])
        .arg("--stats")
        .arg(&stats)
        .args(args)
        .env("XDG_CACHE_HOME", cache_home)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&r.stderr).into_owned();
    assert!(r.status.success(), "{stderr}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    let compiled = json["pipeline_cache"]["shaders_compiled"].as_u64().unwrap();
    (compiled, stderr)
}

#[test]
fn a_second_run_with_the_file_compiles_no_shader() {
    let dir = tempfile::tempdir().unwrap();
    let home = dir.path().join("home");
    let file = dir.path().join("p.bin");
    let flag = ["--pipeline-cache", file.to_str().unwrap()];
    let (first, _) = render(dir.path(), &home, &flag);
    assert!(first > 0, "the first run compiled {first} shaders");
    assert!(file.is_file());
    let (second, _) = render(dir.path(), &home, &flag);
    assert_eq!(second, 0);
    // A damaged file: a note, the run compiles again and writes the file anew.
    let mut bytes = std::fs::read(&file).unwrap();
    bytes.truncate(bytes.len() / 2);
    std::fs::write(&file, &bytes).unwrap();
    let (third, stderr) = render(dir.path(), &home, &flag);
    assert!(third > 0 && stderr.contains("is not used"), "{stderr}");
    assert_eq!(render(dir.path(), &home, &flag).0, 0);
    // The default: the user's cache folder; `none`: no file anywhere.
    let (_, _) = render(dir.path(), &home, &[]);
    assert!(home.join("anisophong/pipelines.bin").is_file());
    let elsewhere = dir.path().join("elsewhere");
    let (compiled, _) = render(dir.path(), &elsewhere, &["--pipeline-cache", "none"]);
    assert!(compiled > 0);
    // (Mesa keeps its own shader cache there too.)
    assert!(!elsewhere.join("anisophong").exists());
}

#[test]
fn a_cache_file_that_cannot_be_written_is_refused_before_any_gpu_work() {
    let dir = tempfile::tempdir().unwrap();
    let r = Command::new(env!("CARGO_BIN_EXE_anisophong"))
        .args(["render", "teapot", "--width", "16", "--height", "16"])
        .arg("--pipeline-cache")
        .arg(dir.path().join("no-such-folder/p.bin"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("no-such-folder/p.bin") && stderr.contains("folder does not exist"),
        "{stderr}"
    );
}
