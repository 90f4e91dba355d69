//! `anisophong render --orbit` records one upload and one pipeline build over the orbit, and
//! `anisophong profile` writes its table and plot with a row per configuration.
use std::process::Command;

mod common;

fn dir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("anisophong-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn an_orbit_uploads_once_and_builds_one_pipeline() {
    let d = dir("orbit");
    common::run_ok(
        "render --orbit",
        Command::new(env!("CARGO_BIN_EXE_anisophong"))
            .args([
                "render", "teapot", "--mode", "aniso", "--width", "64", "--height", "48",
            ])
            .args(["--frames", "30", "--orbit", "60", "--validation"])
            .arg("--stats")
            .arg(d.join("s.json"))
            .arg("--exr")
            .arg(d.join("last.exr")),
    );
    let stats = common::read_json(&d.join("s.json"));
    assert_eq!(stats["setup"]["scene_uploads"], 1, "{}", stats["setup"]);
    assert_eq!(stats["setup"]["pipelines_built"], 1, "{}", stats["setup"]);
    assert_eq!(stats["frames"].as_array().map(|f| f.len()), Some(31));
    assert!(stats["frames"][5]["cpu_ms"]
        .as_f64()
        .is_some_and(|ms| ms > 0.0));
    assert_eq!(stats["orbit_deg"], 60.0);
    assert_eq!(stats["validation"]["errors"], 0);
    assert!(d.join("last.exr").exists());
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn profile_writes_a_row_per_configuration() {
    let d = dir("profile");
    let out = Command::new(env!("CARGO_BIN_EXE_anisophong"))
        .args([
            "profile",
            "far-sphere",
            "--width",
            "32",
            "--height",
            "32",
            "--frames",
            "1",
        ])
        .arg("--out")
        .arg(d.join("p"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.contains("[68/68]"), "progress is shown: {stderr}");
    let csv = std::fs::read_to_string(d.join("p/profile.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 68, "{csv}");
    assert!(csv.lines().any(|l| l.starts_with("deferred walk K=16,")));
    assert!(csv.lines().any(|l| l.starts_with("aniso hybrid K=64,")));
    assert!(csv.lines().any(|l| l.starts_with("aniso walk K=16 drop,")));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("p/profile.json")).unwrap()).unwrap();
    assert!(json["device"].as_str().is_some_and(|s| !s.is_empty()));
    // Two uploads of one warm scene: the mesh as loaded, and the subdivision pre-pass's for
    // the techniques that read the enlarged field (it splits nothing of the far sphere, but
    // the renderer draws those techniques only on a scene prepared for them).
    assert_eq!(json["setup"]["scene_uploads"], 2, "{}", json["setup"]);
    for row in json["rows"].as_array().unwrap() {
        assert!(
            row["gpu_ms_median"].as_f64().is_some_and(|ms| ms > 0.0),
            "{row}"
        );
    }
    assert!(d.join("p/profile.png").exists());
    let _ = std::fs::remove_dir_all(&d);
}
