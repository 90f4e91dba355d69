//! Reliability at the edges (issue 23): special and huge input files, output paths that are
//! links, FIFOs, devices or one file named twice, numbers beyond f32, a copied binary, and a
//! device without geometry shaders, timestamps or pipeline statistics (masked on lavapipe).
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

struct Dir(PathBuf);

impl Dir {
    fn new(name: &str) -> Dir {
        let d =
            std::env::temp_dir().join(format!("anisophong-edges-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        Dir(d)
    }
    fn path(&self, name: &str) -> PathBuf {
        self.0.join(name)
    }
}

impl Drop for Dir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn anisophong(args: &[&str], dir: &Path, env: &[(&str, &str)]) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_anisophong"));
    cmd.args(args).current_dir(dir);
    for (k, v) in env {
        cmd.env(k, v);
    }
    cmd.output().unwrap()
}

/// The one `error:` line of a failed run.
fn error_line(out: &Output) -> String {
    assert!(!out.status.success(), "expected failure: {out:?}");
    let stderr = String::from_utf8_lossy(&out.stderr);
    let lines: Vec<&str> = stderr.lines().filter(|l| l.starts_with("error")).collect();
    assert_eq!(lines.len(), 1, "expected one error line: {stderr}");
    lines[0].to_string()
}

fn mkfifo(p: &Path) {
    let status = Command::new("mkfifo").arg(p).status().unwrap();
    assert!(status.success());
}

const SMALL: &[&str] = &["--width", "48", "--height", "36"];

fn render(dir: &Path, scene: &str, extra: &[&str]) -> Output {
    let mut args = vec!["render", scene];
    args.extend(SMALL);
    args.extend(extra);
    anisophong(&args, dir, &[])
}

#[test]
fn special_input_files_are_refused_within_a_second() {
    let d = Dir::new("inputs");
    let start = Instant::now();
    let e = error_line(&render(&d.0, "/dev/zero", &[]));
    assert!(
        e.contains("/dev/zero: cannot read scene file: it is a device"),
        "{e}"
    );
    let e = error_line(&render(&d.0, "/dev/urandom", &[]));
    assert!(e.contains("it is a device"), "{e}");
    // A FIFO as the mesh: no writer ever comes, and the read must not wait for one.
    mkfifo(&d.path("fifo.obj"));
    let teapot = include_str!("../scenes/teapot.toml").replace("../models/teapot.obj", "fifo.obj");
    std::fs::write(d.path("fifo.toml"), teapot).unwrap();
    let e = error_line(&render(&d.0, "fifo.toml", &[]));
    assert!(
        e.contains("fifo.obj: cannot read mesh: it is a FIFO"),
        "{e}"
    );
    // A folder as the scene.
    std::fs::create_dir(d.path("folder.toml")).unwrap();
    let e = error_line(&render(&d.0, "folder.toml", &[]));
    assert!(e.contains("it is a folder"), "{e}");
    assert!(
        start.elapsed() < Duration::from_secs(4),
        "{:?} for four runs",
        start.elapsed()
    );
    // A sparse scene file past the 16 MiB cap, and a mesh past --max-mesh-mib.
    std::fs::File::create(d.path("huge.toml"))
        .unwrap()
        .set_len(8 << 30)
        .unwrap();
    let e = error_line(&render(&d.0, "huge.toml", &[]));
    assert!(
        e.contains("is 8192 MiB, more than the cap of 16 MiB for a scene file"),
        "{e}"
    );
    std::fs::write(d.path("teapot.obj"), include_str!("../models/teapot.obj")).unwrap();
    let scene = include_str!("../scenes/teapot.toml").replace("../models/", "");
    std::fs::write(d.path("t.toml"), scene).unwrap();
    let e = error_line(&render(&d.0, "t.toml", &["--max-mesh-mib", "0"]));
    assert!(e.contains("--max-mesh-mib 0"), "{e}");
    assert!(render(&d.0, "t.toml", &["--max-mesh-mib", "1"])
        .status
        .success());
    // An OBJ line with the wrong count of numbers names its line.
    std::fs::write(d.path("teapot.obj"), "v 0 0 0\nv 1 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    let e = error_line(&render(&d.0, "t.toml", &[]));
    assert!(
        e.contains("teapot.obj:2: 'v' has 2 numbers; it takes 3 or 4 or 6 or 7"),
        "{e}"
    );
}

#[test]
fn numbers_beyond_f32_are_refused_naming_the_key() {
    let d = Dir::new("f32");
    std::fs::write(d.path("teapot.obj"), include_str!("../models/teapot.obj")).unwrap();
    let base = include_str!("../scenes/teapot.toml").replace("../models/", "");
    for (from, to, key) in [
        ("scale = 0.6", "scale = 1e300", "objects[0].scale"),
        (
            "intensity = [0.9, 0.9, 0.85]",
            "intensity = [1e300, 0.9, 0.85]",
            "lights[0].intensity",
        ),
        (
            "shininess = ",
            "shininess = 1e60 #",
            "objects[0].material.shininess",
        ),
        ("scale = 0.6", "scale = 3e38", "objects[0].scale"),
    ] {
        assert!(base.contains(from), "{from}");
        std::fs::write(d.path("s.toml"), base.replacen(from, to, 1)).unwrap();
        let e = error_line(&render(&d.0, "s.toml", &["--out", "x.png"]));
        assert!(e.contains(key) && e.contains("f32"), "{to}: {e}");
        assert!(!d.path("x.png").exists());
    }
    // An OBJ coordinate beyond f32 (tobj reads f32) names its line.
    std::fs::write(
        d.path("teapot.obj"),
        "v 0 0 0\nv 1e39 0 0\nv 0 1 0\nf 1 2 3\n",
    )
    .unwrap();
    std::fs::write(d.path("s.toml"), &base).unwrap();
    let e = error_line(&render(&d.0, "s.toml", &[]));
    assert!(e.contains("teapot.obj:2:") && e.contains("f32"), "{e}");
}

#[test]
fn outputs_through_links_fifos_devices_and_twice_named_paths() {
    let d = Dir::new("outputs");
    // A symlinked --out stays a symlink, with the image in its target.
    std::fs::create_dir(d.path("real")).unwrap();
    std::fs::write(d.path("real/img.png"), "old").unwrap();
    std::os::unix::fs::symlink("real/img.png", d.path("link.png")).unwrap();
    assert!(render(&d.0, "teapot", &["--out", "link.png"])
        .status
        .success());
    let meta = std::fs::symlink_metadata(d.path("link.png")).unwrap();
    assert!(meta.file_type().is_symlink());
    let img = image::open(d.path("real/img.png")).unwrap();
    assert_eq!((img.width(), img.height()), (48, 36));
    // A dangling link: its target is created.
    std::os::unix::fs::symlink("real/new.png", d.path("dangling.png")).unwrap();
    assert!(render(&d.0, "teapot", &["--out", "dangling.png"])
        .status
        .success());
    assert!(d.path("real/new.png").is_file());
    // A FIFO --stats stays a FIFO, and nothing else is written either.
    mkfifo(&d.path("stats.json"));
    let e = error_line(&render(
        &d.0,
        "teapot",
        &["--out", "f.png", "--stats", "stats.json"],
    ));
    assert!(
        e.contains("stats.json: cannot write output: it is a FIFO"),
        "{e}"
    );
    let meta = std::fs::symlink_metadata(d.path("stats.json")).unwrap();
    assert!(std::os::unix::fs::FileTypeExt::is_fifo(&meta.file_type()));
    assert!(!d.path("f.png").exists());
    // A device node (as root, renaming over /dev/null would replace it).
    let e = error_line(&render(&d.0, "teapot", &["--out", "/dev/null"]));
    assert!(
        e.contains("/dev/null: cannot write output: it is a device"),
        "{e}"
    );
    // A read-only file is left as it is.
    std::fs::write(d.path("ro.png"), "old").unwrap();
    let mut perm = std::fs::metadata(d.path("ro.png")).unwrap().permissions();
    perm.set_readonly(true);
    std::fs::set_permissions(d.path("ro.png"), perm).unwrap();
    let e = error_line(&render(&d.0, "teapot", &["--out", "ro.png"]));
    assert!(e.contains("read-only"), "{e}");
    assert_eq!(std::fs::read(d.path("ro.png")).unwrap(), b"old");
    // One file named by two outputs, directly or through a link.
    let e = error_line(&render(
        &d.0,
        "teapot",
        &["--out", "x.png", "--exr", "x.png"],
    ));
    assert!(
        e.contains("--out and --exr name the same file 'x.png'"),
        "{e}"
    );
    let e = error_line(&render(
        &d.0,
        "teapot",
        &["--out", "link.png", "--exr", "real/img.png"],
    ));
    assert!(e.contains("name the same file"), "{e}");
    // No temporary file is left beside the outputs, and none has a predictable name.
    let stray: Vec<_> = std::fs::read_dir(&d.0)
        .unwrap()
        .chain(std::fs::read_dir(d.path("real")).unwrap())
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(stray.is_empty(), "{stray:?}");
}

/// A binary copied out of the build tree renders a shipped scene by name (the scenes and
/// their models are embedded), and `ANISOPHONG_SCENES` names a folder of scenes.
#[test]
fn a_copied_binary_renders_shipped_scenes_from_another_folder() {
    let d = Dir::new("copied");
    std::fs::create_dir(d.path("bin")).unwrap();
    let exe = d.path("bin/anisophong");
    std::fs::copy(env!("CARGO_BIN_EXE_anisophong"), &exe).unwrap();
    let run = |args: &[&str], env: &[(&str, &str)]| {
        let mut cmd = Command::new(&exe);
        cmd.args(args).current_dir(&d.0);
        for (k, v) in env {
            cmd.env(k, v);
        }
        cmd.output().unwrap()
    };
    let mut args = vec!["render", "teapot", "--out", "t.png"];
    args.extend(SMALL);
    let out = run(&args, &[]);
    assert!(out.status.success(), "{out:?}");
    assert!(String::from_utf8_lossy(&out.stdout).contains("teapot (embedded)"));
    assert!(d.path("t.png").is_file());
    // ANISOPHONG_SCENES is looked in first.
    std::fs::create_dir(d.path("mine")).unwrap();
    let scene = include_str!("../scenes/far-sphere.toml");
    std::fs::write(d.path("mine/ball.toml"), scene).unwrap();
    let mut args = vec!["render", "ball"];
    args.extend(SMALL);
    let dir = d.path("mine");
    let out = run(&args, &[("ANISOPHONG_SCENES", dir.to_str().unwrap())]);
    assert!(out.status.success(), "{out:?}");
    assert!(String::from_utf8_lossy(&out.stdout).contains("mine/ball.toml"));
    let e = error_line(&run(&args, &[]));
    assert!(
        e.contains("ball: no such scene file, nor a shipped scene"),
        "{e}"
    );
}

/// Without a geometry stage the method runs on the storage stage and says so; `--stage
/// geometry` is refused; without timestamps and statistics the stats leave them out with a
/// note. `devices` lists what each mode needs.
#[test]
fn a_device_without_geometry_shaders_timestamps_or_statistics_still_renders() {
    let d = Dir::new("masked");
    let mask = [(
        "ANISOPHONG_MASK_FEATURES",
        "geometryShader,pipelineStatisticsQuery,timestamps",
    )];
    let aniso = |extra: &[&'static str]| {
        let mut a = vec!["render", "teapot", "--mode", "aniso", "--samples", "4"];
        a.extend(SMALL);
        a.extend(extra);
        a
    };
    let args = aniso(&["--stats", "s.json", "--exr", "m.exr", "--validation"]);
    let out = anisophong(&args, &d.0, &mask);
    assert!(out.status.success(), "{out:?}");
    let stats: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.path("s.json")).unwrap()).unwrap();
    assert_eq!(stats["stage"], "storage");
    assert!(stats.get("gpu_ms").is_none() && stats.get("pipeline_statistics").is_none());
    let notes = stats["notes"].to_string();
    assert!(
        notes.contains("storage stage") && notes.contains("no timestamps"),
        "{notes}"
    );
    assert!(notes.contains("no pipeline statistics"), "{notes}");
    assert_eq!(stats["validation"]["errors"], 0);
    // The same image as the geometry stage on the full device.
    let full = aniso(&["--exr", "g.exr"]);
    assert!(anisophong(&full, &d.0, &[]).status.success());
    let a = anisophong::output::read_exr(&d.path("m.exr")).unwrap();
    let b = anisophong::output::read_exr(&d.path("g.exr")).unwrap();
    let worst = a
        .radiance
        .iter()
        .flatten()
        .zip(b.radiance.iter().flatten())
        .map(|(x, y)| (x - y).abs())
        .fold(0.0f32, f32::max);
    assert!(worst < 1e-4, "storage against geometry stage: {worst}");
    // Asked for, the geometry stage is refused in one sentence.
    let mut geometry = args.to_vec();
    geometry.extend(["--stage", "geometry"]);
    let e = error_line(&anisophong(&geometry, &d.0, &mask));
    assert!(e.contains("--stage geometry needs geometry shaders"), "{e}");
    // A name the mask does not know.
    let e = error_line(&anisophong(
        &args,
        &d.0,
        &[("ANISOPHONG_MASK_FEATURES", "warpDrive")],
    ));
    assert!(
        e.contains("'warpDrive'") && e.contains("geometryShader"),
        "{e}"
    );
    // devices: every feature, and what each mode needs, masked or not.
    let out = anisophong(&["devices", "--json", "d.json"], &d.0, &mask);
    assert!(out.status.success(), "{out:?}");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("geometryShader no")
            && text.contains("--stage geometry: no: needs geometryShader"),
        "{text}"
    );
    assert!(
        text.contains("treated as absent (ANISOPHONG_MASK_FEATURES)"),
        "{text}"
    );
    let list: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.path("d.json")).unwrap()).unwrap();
    assert!(list[0]["max_storage_buffer_range"].as_u64().unwrap() >= 1 << 27);
}
