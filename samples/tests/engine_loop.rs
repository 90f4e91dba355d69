//! The game-loop example (samples/examples/engine_loop.rs) under validation, in Phong and in
//! aniso with `--samples auto --edge walk`: two mesh uploads however many instances, no upload
//! after the first frame, and a last frame equal to a fresh render of the final state.
use std::path::PathBuf;
use std::process::Command;

mod common;

/// The example's binary, which `cargo test` builds beside this test's (target/*/examples).
fn example() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let dir = exe.parent().and_then(|d| d.parent()).unwrap();
    let path = dir.join("examples").join("engine_loop");
    assert!(
        path.exists(),
        "{} is missing: `cargo test` builds the examples (run `make test`)",
        path.display()
    );
    path
}

#[test]
fn the_loop_moves_every_instance_without_an_upload_and_ends_as_a_fresh_render() {
    let dir = std::env::temp_dir().join(format!("anisophong-loop-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (name, mode) in [
        ("phong", &["--mode", "phong"][..]),
        (
            "aniso",
            &["--mode", "aniso", "--samples", "auto", "--edge", "walk"],
        ),
    ] {
        let (png, json) = (
            dir.join(format!("{name}.png")),
            dir.join(format!("{name}.json")),
        );
        common::run_ok(
            name,
            Command::new(example())
                .args([
                    "--instances",
                    "24",
                    "--frames",
                    "8",
                    "--width",
                    "96",
                    "--height",
                    "72",
                ])
                .args(mode)
                .arg("--validation")
                .arg("--out")
                .arg(&png)
                .arg("--stats")
                .arg(&json),
        );
        let s = common::read_json(&json);
        assert_eq!(s["instances"], 24, "{s}");
        assert_eq!(s["frames"], 8, "{s}");
        assert_eq!(s["mesh_uploads"], 2, "{name}: {s}");
        assert_eq!(s["scene_uploads"], 0, "{name}: {s}");
        assert_eq!(s["validation"]["enabled"], true, "{s}");
        assert_eq!(s["validation"]["errors"], 0, "{s}");
        assert_eq!(s["validation"]["warnings"], 0, "{s}");
        let diff = s["last_frame_max_diff"].as_f64().unwrap();
        assert!(
            diff <= 1e-4,
            "{name}: the last frame differs from a fresh render by {diff}"
        );
        assert!(
            s["cpu_ms"]["median"].as_f64().is_some_and(|ms| ms > 0.0),
            "{s}"
        );
        // Not an empty frame: the instances cover a good part of it.
        let img = image::open(&png).unwrap().to_rgb8();
        let lit = img.pixels().filter(|p| p.0.iter().any(|&c| c > 20)).count();
        assert!(lit > 300, "{name}: {lit} lit pixels");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// `--live` (issue 42, item 2): the loop on a `LiveScene`, two frames in flight, a tenth of the
/// instances moved every fourth frame: under validation, the last frame is a fresh render of
/// the live scene's objects, a changed frame writes the moved records alone, and a frame
/// after the frames in flight have caught up writes none.
#[test]
fn the_live_loop_writes_only_what_moved_and_ends_as_a_fresh_render() {
    let dir = std::env::temp_dir().join(format!("anisophong-live-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let json = dir.join("live.json");
    common::run_ok(
        "live",
        Command::new(example())
            .args(["--instances", "24", "--frames", "14", "--width", "96"])
            .args([
                "--height",
                "72",
                "--mode",
                "phong",
                "--live",
                "--validation",
            ])
            .arg("--stats")
            .arg(&json),
    );
    let s = common::read_json(&json);
    assert_eq!(s["live"], true, "{s}");
    assert_eq!(s["validation"]["errors"], 0, "{s}");
    assert_eq!(s["validation"]["warnings"], 0, "{s}");
    assert_eq!(s["moved_per_changed_frame"], 3, "{s}");
    assert_eq!(s["records_written"]["changed"], 3, "{s}");
    assert_eq!(s["records_written"]["unchanged"], 0, "{s}");
    let diff = s["last_frame_max_diff"].as_f64().unwrap();
    assert!(
        diff <= 1e-4,
        "the last frame differs from a fresh render by {diff}"
    );
    for kind in ["cpu_ms_unchanged", "cpu_ms_changed"] {
        assert!(s[kind]["median"].as_f64().is_some_and(|ms| ms > 0.0), "{s}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
