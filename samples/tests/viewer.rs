//! The viewer under Xvfb on lavapipe (`make deps` installs xvfb): a 30-frame scripted run's
//! screenshot equals the headless render of the same view, a resize during a run causes no
//! validation message, and a scene that fails to load gives `render`'s sentence. Every run
//! has the validation layer on, and the viewer exits non-zero on any validation message.
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("anisophong-viewer-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Run the viewer with `args` under its own virtual X server.
fn view(args: &[&str]) -> Output {
    let found = Command::new("sh")
        .args(["-c", "command -v xvfb-run"])
        .output()
        .is_ok_and(|o| o.status.success());
    assert!(
        found,
        "xvfb-run is missing: run `make deps` (it installs xvfb)"
    );
    Command::new("xvfb-run")
        .args(["-a", "-s", "-screen 0 1024x768x24"])
        .arg(env!("CARGO_BIN_EXE_anisophong"))
        .arg("view")
        .args(args)
        .arg("--validation")
        .output()
        .unwrap()
}

/// Render `render_args` headless into `headless` and compare it with the screenshot `shot`:
/// the mean and the largest channel difference, in 8-bit steps.
/// `view` with `args`, which must succeed.
fn view_ok(args: &[&str]) {
    let out = view(args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn mean_and_worst_difference(shot: &Path, render_args: &[&[&str]], headless: &Path) -> (f64, f64) {
    let r = Command::new(env!("CARGO_BIN_EXE_anisophong"))
        .arg("render")
        .args(render_args.concat())
        .arg("--out")
        .arg(headless)
        .output()
        .unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let a = image::open(shot).unwrap().to_rgb8();
    let b = image::open(headless).unwrap().to_rgb8();
    assert_eq!(a.dimensions(), b.dimensions());
    let diffs: Vec<f64> = a
        .as_raw()
        .iter()
        .zip(b.as_raw())
        .map(|(x, y)| (*x as f64 - *y as f64).abs())
        .collect();
    let mean = diffs.iter().sum::<f64>() / diffs.len() as f64;
    (mean, diffs.iter().copied().fold(0.0, f64::max))
}

/// `view COMMON --frames 3 --screenshot` against `render COMMON --out` (in `d`, files named
/// after `name`): the mean and worst difference ([`mean_and_worst_difference`]) and the
/// screenshot's path.
fn presented_against_render(d: &Path, name: &str, common: &[&str]) -> (f64, f64, PathBuf) {
    let (shot, headless) = (
        d.join(format!("{name}.png")),
        d.join(format!("h{name}.png")),
    );
    let mut args = common.to_vec();
    args.extend(["--frames", "3", "--screenshot", shot.to_str().unwrap()]);
    view_ok(&args);
    let (mean, worst) = mean_and_worst_difference(&shot, &[common], &headless);
    (mean, worst, shot)
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn a_scripted_runs_screenshot_equals_the_headless_render() {
    let d = dir("screenshot");
    let (shot, stats, headless) = (d.join("shot.png"), d.join("stats.json"), d.join("h.png"));
    let size = ["--width", "160", "--height", "120"];
    let render = [
        "teapot",
        "--mode",
        "aniso",
        "--samples",
        "4",
        "--frames",
        "30",
    ];
    let mut args = [&render[..], &["--orbit", "40"], &size].concat();
    args.extend([
        "--screenshot",
        shot.to_str().unwrap(),
        "--stats",
        stats.to_str().unwrap(),
    ]);
    let out = view(&args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let s = json(&stats);
    assert_eq!(s["frames"], 30, "{s}");
    assert_eq!(s["validation"]["enabled"], true);
    assert_eq!(s["validation"]["errors"], 0);
    assert_eq!(s["validation"]["warnings"], 0);
    assert!(s["gpu_ms"].as_array().is_some_and(|t| !t.is_empty()), "{s}");
    // The same view headless: render's last frame of a 30-frame orbit of 40 degrees.
    let orbit = ["--orbit", "40", "--validation"];
    let (mean, _) = mean_and_worst_difference(&shot, &[&render[..], &orbit, &size], &headless);
    println!("screenshot against headless: mean |difference| {mean:.3} / 255");
    assert!(mean <= 2.0, "mean difference {mean} / 255");
    // Not a blank image: the teapot covers a good part of it.
    let a = image::open(&shot).unwrap().to_rgb8();
    let lit = a.pixels().filter(|p| p.0.iter().any(|&c| c > 20)).count();
    assert!(lit > 2000, "{lit} lit pixels");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_resize_during_a_run_causes_no_validation_message() {
    let d = dir("resize");
    let stats = d.join("stats.json");
    let out = view(&[
        "far-sphere",
        "--mode",
        "aniso",
        "--msaa",
        "4",
        "--width",
        "96",
        "--height",
        "80",
        "--frames",
        "24",
        "--resize-at",
        "8:140x100",
        "--stats",
        stats.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let s = json(&stats);
    assert_eq!(s["validation"]["errors"], 0, "{s}");
    assert_eq!(s["validation"]["warnings"], 0, "{s}");
    assert!(
        s["swapchains"].as_u64().unwrap_or(0) >= 2,
        "no new swapchain: {s}"
    );
    assert_eq!(s["final_size"], serde_json::json!([140, 100]), "{s}");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_scene_that_fails_to_load_gives_renders_sentence() {
    let d = dir("bad");
    let bad = d.join("bad.toml");
    std::fs::write(&bad, "[camera]\neye = [0.0, 1.0]\n").unwrap();
    let viewer = view(&[bad.to_str().unwrap()]);
    let render = Command::new(env!("CARGO_BIN_EXE_anisophong"))
        .arg("render")
        .arg(&bad)
        .output()
        .unwrap();
    assert!(!viewer.status.success() && !render.status.success());
    let (v, r) = (
        String::from_utf8_lossy(&viewer.stderr).trim().to_string(),
        String::from_utf8_lossy(&render.stderr).trim().to_string(),
    );
    assert_eq!(v, r);
    assert_eq!(v.lines().count(), 1, "{v}");
    assert!(v.contains("bad.toml"), "{v}");
    let _ = std::fs::remove_dir_all(&d);
}

/// `--taa` in the viewer (`Renderer::record` keeps the history): a still camera's eighth frame
/// is `render --taa --frames 7`'s last (its warm-up frame and seven timed: the same eight
/// jittered frames), forward (with SSAA and MSAA) and deferred.
#[test]
fn the_viewers_taa_accumulates_as_render_does() {
    let d = dir("taa");
    let (shot, headless) = (d.join("shot.png"), d.join("h.png"));
    let size = ["--width", "160", "--height", "120"];
    for common in [
        &["teapot", "--mode", "phong", "--taa"][..],
        &["teapot", "--mode", "ssaa", "--samples", "2", "--taa"],
        &["teapot", "--mode", "phong", "--msaa", "4", "--taa"],
        &[
            "teapot",
            "--mode",
            "aniso",
            "--samples",
            "4",
            "--edge",
            "walk",
            "--pipeline",
            "deferred",
            "--taa",
        ],
    ] {
        let mut args = [common, &size].concat();
        args.extend(["--frames", "8", "--screenshot", shot.to_str().unwrap()]);
        view_ok(&args);
        let frames = ["--frames", "7"];
        let (mean, worst) = mean_and_worst_difference(&shot, &[common, &size, &frames], &headless);
        println!("{common:?}: the viewer against render: mean {mean:.4} / 255, worst {worst}");
        assert!(mean <= 0.05 && worst <= 1.0, "mean {mean}, worst {worst}");
        // Not the first frame alone: one jittered frame differs from the accumulated eight.
        let one = d.join("one.png");
        let (mean1, _) =
            mean_and_worst_difference(&shot, &[common, &size, &["--frames", "1"]], &one);
        assert!(mean1 > 0.05, "eight frames against two: {mean1}");
    }
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn every_key_switches_without_a_validation_message() {
    let d = dir("keys");
    let stats = d.join("stats.json");
    // Through every mode (M) with --msaa toggled (A), K up and down, every edge policy (E)
    // and both stages (G), and TAA on through a mode change and off (T), one key per frame.
    let keys = "mammmmmmaakkjeeeeggtmt";
    let out = view(&[
        "far-sphere",
        "--width",
        "64",
        "--height",
        "64",
        "--frames",
        "25",
        "--keys",
        keys,
        "--stats",
        stats.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let s = json(&stats);
    assert_eq!(s["frames"], 25, "{s}");
    let titles: Vec<&str> = s["titles"]
        .as_array()
        .map(|t| t.iter().filter_map(|x| x.as_str()).collect())
        .unwrap_or_default();
    assert_eq!(titles.len(), keys.len(), "{s}");
    for shown in [
        "gouraud",
        "phong",
        "aniso",
        "ssaa",
        "sample-shading",
        "specaa",
        "msaa 4",
        "walk",
        "storage",
        "K=32",
        "taa",
    ] {
        assert!(
            titles.iter().any(|t| t.contains(shown)),
            "{shown} never shown: {titles:?}"
        );
    }
    assert_eq!(s["validation"]["errors"], 0, "{s}");
    assert_eq!(s["validation"]["warnings"], 0, "{s}");
    let _ = std::fs::remove_dir_all(&d);
}

/// SSAA in the viewer (the renderer's own supersampled draw and box average, blitted into the
/// swapchain image, which encodes it as sRGB) presents the image `render --mode ssaa` writes,
/// at s = 2 and at s = 3 (where a linear blit down would not be the box), and so does the
/// deferred pipeline (walking): the difference is at most the rounding of the one sRGB
/// encoding to 8 bits.
#[test]
fn the_viewers_ssaa_and_deferred_present_the_image_render_writes() {
    let d = dir("ssaa");
    let deferred = ["--edge", "walk", "--pipeline", "deferred"];
    for s in ["2", "3", "deferred"] {
        let (shot, headless) = (d.join(format!("shot{s}.png")), d.join(format!("h{s}.png")));
        // And the deferred pipeline, which `record` also draws into images of its own.
        let common = match s {
            "deferred" => [&["teapot", "--mode", "aniso"][..], &deferred].concat(),
            _ => vec!["teapot", "--mode", "ssaa", "--samples", s],
        };
        let size = ["--width", "160", "--height", "120"];
        let mut args = [&common[..], &size].concat();
        args.extend(["--frames", "3", "--screenshot", shot.to_str().unwrap()]);
        view_ok(&args);
        let (mean, worst) = mean_and_worst_difference(&shot, &[&common[..], &size], &headless);
        println!("{s}: the viewer against render: mean {mean:.4} / 255, worst {worst} / 255");
        assert!(
            mean <= 0.05 && worst <= 1.0,
            "{s}: mean {mean}, worst {worst}"
        );
    }
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn the_viewer_presents_a_textured_scene_as_render_writes_it() {
    let d = dir("textured");
    // The texture reaches the viewer's frames (Renderer::record) in an interpolated pipeline,
    // the footprint pipeline and the deferred pass.
    for (name, mode) in [
        ("phong", &["--mode", "phong"][..]),
        ("walk", &["--mode", "aniso", "--edge", "walk"][..]),
        (
            "deferred",
            &[
                "--mode",
                "aniso",
                "--edge",
                "walk",
                "--pipeline",
                "deferred",
            ][..],
        ),
    ] {
        let common = [
            &["box-textured"][..],
            mode,
            &["--width", "160", "--height", "120"],
        ]
        .concat();
        let (mean, worst, _) = presented_against_render(&d, name, &common);
        println!("{name}: the viewer against render: mean {mean:.4} / 255, worst {worst} / 255");
        assert!(
            mean <= 0.05 && worst <= 1.0,
            "{name}: mean {mean}, worst {worst}"
        );
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// The output transform (`--exposure`, `--tonemap`) in a presented frame, applied on the GPU
/// (shaders/output_transform.comp, f32) to the linear frame before the blit into the sRGB
/// swapchain, against render's PNG, transformed on the CPU (engine/src/tonemap.rs, f64): the
/// same image up to the rounding of the 8-bit encoding, with a single-sampled draw, an MSAA
/// resolve, SSAA's downsample and the deferred pass landing in the presenter's linear image.
#[test]
fn the_viewers_tone_mapped_frames_are_the_pngs_render_writes() {
    let d = dir("tonemap");
    for (name, mode, tone) in [
        (
            "aces",
            &["--mode", "phong"][..],
            &["--tonemap", "aces", "--exposure", "1"][..],
        ),
        (
            "agx-msaa",
            &["--mode", "phong", "--msaa", "4"][..],
            &["--tonemap", "agx"][..],
        ),
        (
            "neutral-ssaa",
            &["--mode", "ssaa", "--samples", "2"][..],
            &["--tonemap", "pbr-neutral", "--exposure", "0.5"][..],
        ),
        (
            "ev",
            &["--mode", "aniso", "--samples", "4"][..],
            &["--exposure", "-1"][..],
        ),
        (
            "agx-deferred",
            &[
                "--mode",
                "aniso",
                "--edge",
                "walk",
                "--pipeline",
                "deferred",
            ][..],
            &["--tonemap", "agx", "--exposure", "0.5"][..],
        ),
    ] {
        let common = [
            &["spot-lights"][..],
            mode,
            tone,
            &["--width", "160", "--height", "120"],
        ]
        .concat();
        let (mean, worst, shot) = presented_against_render(&d, name, &common);
        println!("{name}: the viewer against render: mean {mean:.4} / 255, worst {worst} / 255");
        assert!(
            mean <= 0.1 && worst <= 1.0,
            "{name}: mean {mean}, worst {worst}"
        );
        // And the transform is applied: the plain render differs.
        let plain = d.join(format!("plain-{name}.png"));
        let untoned = [
            &["spot-lights"][..],
            mode,
            &["--width", "160", "--height", "120"],
        ]
        .concat();
        let (mean_plain, _) = mean_and_worst_difference(&shot, &[&untoned[..]], &plain);
        assert!(
            mean_plain > 2.0,
            "{name}: {mean_plain} from the untransformed image"
        );
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// A spinning object (`spin_deg_per_frame`) in a presented run: the viewer presents each
/// frame's `FrameInputs` (`Presenter::present_inputs`, the object's transform of that frame),
/// and its 8th frame is `render --frames 8`'s last (frame 8), not `render`'s one timed frame
/// (frame 1, 28 degrees back).
#[test]
fn the_viewer_presents_a_spinning_objects_frames_as_render_draws_them() {
    let d = dir("spin");
    let scenes = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let text = std::fs::read_to_string(scenes.join("teapot.toml")).unwrap();
    let model = scenes.join("../models/teapot.obj");
    let text = text.replacen(
        "mesh = \"../models/teapot.obj\"",
        &format!(
            "mesh = {:?}\nspin_deg_per_frame = 4.0",
            model.display().to_string()
        ),
        1,
    );
    assert!(text.contains("spin_deg_per_frame"));
    let scene = d.join("spinning.toml");
    std::fs::write(&scene, text).unwrap();
    let common = [
        scene.to_str().unwrap(),
        "--mode",
        "phong",
        "--width",
        "160",
        "--height",
        "120",
    ];
    let shot = d.join("shot.png");
    let mut args = common.to_vec();
    args.extend(["--frames", "8", "--screenshot", shot.to_str().unwrap()]);
    view_ok(&args);
    let frames = ["--frames", "8"];
    let (mean, worst) = mean_and_worst_difference(&shot, &[&common[..], &frames], &d.join("h.png"));
    println!("spinning: the viewer's frame 8 against render's: mean {mean:.4} / 255, worst {worst} / 255");
    assert!(mean <= 0.05 && worst <= 1.0, "mean {mean}, worst {worst}");
    let (mean_first, _) = mean_and_worst_difference(&shot, &[&common[..]], &d.join("h0.png"));
    assert!(
        mean_first > 0.5,
        "{mean_first}: the frame-8 pose is not the first frame's"
    );
    let _ = std::fs::remove_dir_all(&d);
}
