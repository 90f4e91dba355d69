//! `bench --quick` (what `make bench-quick` runs) writes a CSV with a row per method and the
//! motion sequences' CSV and strip, and `bench --replot` redraws its plots from its JSON.
use std::path::Path;
use std::process::Command;

mod common;

#[test]
fn quick_benchmark_has_a_row_per_method() {
    let dir = std::env::temp_dir().join(format!("anisophong-bench-quick-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    // With the validation layer on: the bench fails on any validation message.
    common::run_ok(
        "bench --quick",
        Command::new(env!("CARGO_BIN_EXE_bench"))
            .env("ANISOPHONG_VALIDATION", "1")
            .arg("--quick")
            .arg("--out-dir")
            .arg(dir.join("out"))
            .arg("--cache")
            .arg(dir.join("cache")),
    );
    let csv = std::fs::read_to_string(dir.join("out/tradeoff.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap_or("").split(',').collect();
    let column = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .unwrap_or_else(|| panic!("no column {name} in {header:?}"))
    };
    let rows: Vec<Vec<&str>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    let methods: Vec<&str> = rows.iter().map(|r| r[column("method")]).collect();
    for expected in [
        "gouraud",
        "phong linear",
        "phong quadratic",
        "ssaa 2x2 (quadratic)",
        "ssaa 8x8 (quadratic)",
        "sample shading 4x",
        "specaa tk21",
        "specaa filament",
        "specaa tk21 quadratic",
        "aniso hybrid K=1",
        "aniso hybrid K=64",
        "aniso clip K=16",
        "aniso enlarged K=64",
        "aniso hybrid K=16 storage",
        "aniso walk K=16 drop",
        "aniso walk K=64 enlarged",
        "aniso walk K=4 extrapolate",
        "msaa4 phong",
        "msaa4 aniso walk K=16",
        "msaa4 aniso walk K=16 whole footprint",
        "deferred phong",
        "deferred hybrid K=16",
        "deferred walk K=16",
        "deferred walk auto T=0.04 max 16",
    ] {
        assert!(
            methods.contains(&expected),
            "no row for {expected}: {methods:?}"
        );
    }
    assert_eq!(rows.len(), 68);
    for r in &rows {
        assert_eq!(r.len(), header.len(), "{r:?}");
        let rmse: f64 = r[column("rmse")].parse().unwrap();
        let ms: f64 = r[column("gpu_ms_median")].parse().unwrap();
        assert!(rmse.is_finite() && rmse >= 0.0 && ms > 0.0, "{r:?}");
        // Every row names the mesh its truth was rendered on.
        assert!(
            ["loaded", "subdivided"].contains(&r[column("truth_mesh")]),
            "{r:?}"
        );
    }
    for f in [
        "tradeoff.json",
        "tradeoff.png",
        "tradeoff-interior.png",
        "contact-far-sphere.png",
        "flicker-far-sphere.png",
        "motion-far-sphere.png",
        "motion.csv",
    ] {
        assert!(dir.join("out").join(f).exists(), "{f} missing");
    }
    // The motion sequences: each of their methods still and turning, with finite figures.
    let motion = std::fs::read_to_string(dir.join("out/motion.csv")).unwrap();
    let header: Vec<&str> = motion.lines().next().unwrap_or("").split(',').collect();
    let at = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let motion_rows: Vec<Vec<&str>> = motion
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    for speed in ["still", "turning"] {
        for method in [
            "phong linear",
            "specaa tk21",
            "ssaa 2x2 (quadratic)",
            "taa phong linear",
            "deferred walk K=16",
            "taa deferred walk K=16",
        ] {
            let r = motion_rows
                .iter()
                .find(|r| r[at("speed")] == speed && r[at("method")] == method)
                .unwrap_or_else(|| panic!("no motion row for {method} {speed}: {motion}"));
            for column in ["gpu_ms_median", "rmse", "interior_rmse", "excess_flicker"] {
                let v: f64 = r[at(column)].parse().unwrap();
                assert!(v.is_finite() && v >= 0.0, "{column} of {r:?}");
            }
        }
    }
    // --replot redraws the two plots from the JSON, measuring nothing, and touches no first
    // page unless one is named (it once wrote a BENCHMARKS.md into the working folder).
    let page = Path::new("BENCHMARKS.md");
    let page_before = std::fs::read(page).ok();
    let plot = dir.join("out/tradeoff.png");
    std::fs::remove_file(&plot).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_bench"))
        .args(["--replot", "--out-dir"])
        .arg(dir.join("out"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success() && stderr.contains("68 rows"),
        "{stderr}"
    );
    assert!(plot.exists(), "--replot wrote no tradeoff.png");
    assert_eq!(
        std::fs::read(page).ok(),
        page_before,
        "--replot wrote a first page"
    );
    // Without a run's JSON: one sentence naming the file, and a failure.
    let empty = dir.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_bench"))
        .args(["--replot", "--out-dir"])
        .arg(&empty)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{stderr}");
    assert!(stderr.contains("empty/tradeoff.json"), "{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}
