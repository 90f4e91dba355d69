//! Temporal antialiasing (`--taa`, render/taa.rs, shaders/taa.comp): a still image converges
//! below SSAA 2 x 2 against the truth and a turning camera's last frame stays better than
//! Phong's; a still camera without jitter reproduces its history; the history a frame blends
//! is the last frame reprojected into its view; every mode and pipeline accumulates.
//! Validation on (the harness fails on any message).
use std::sync::Arc;

use anisophong::eval::truth::{self, Filter, TruthNormals, TruthOptions};
use anisophong::options::Taa;
use anisophong::render::{FramePlan, Technique};
use anisophong::{prepare, Frame, Mode, RenderPath, Scene, ShadingOptions};
use anisophong_tests::{rmse, scenes_dir, Harness};

const SIZE: (u32, u32) = (160, 120);

fn teapot() -> Scene {
    Scene::load(&scenes_dir().join("teapot.toml")).unwrap_or_else(|e| panic!("{e}"))
}

fn with_taa(mut o: ShadingOptions, taa: Taa) -> ShadingOptions {
    o.taa = Some(taa);
    o
}

/// The frames of `plan` (the warm-up frame first), rendered from one upload.
fn sequence(h: &Harness, s: &Scene, o: &ShadingOptions, plan: FramePlan) -> Vec<Frame> {
    let r = h.renderer();
    let prepared = Arc::new(prepare(s, o, Some(SIZE)).unwrap_or_else(|e| panic!("{e}")));
    let up = r.upload(&prepared).unwrap_or_else(|e| panic!("{e}"));
    let t = Technique::new(o).unwrap_or_else(|e| panic!("{e}"));
    r.render_sequence(&up, &t, &plan)
        .unwrap_or_else(|e| panic!("{e}"))
        .0
}

/// The bench's truth (64 spp over the pixel square, field (2)) of `s`.
fn truth_of(s: &Scene) -> Frame {
    let plain = ShadingOptions::new(Mode::Phong);
    let p = prepare(s, &plain, Some(SIZE)).unwrap_or_else(|e| panic!("{e}"));
    // The teapot has no analytic surface: the truth shades with field (2), as the bench's.
    let t = TruthOptions {
        spp: 64,
        filter: Filter::Box,
        normals: TruthNormals::Quadratic,
        ..Default::default()
    };
    let img = truth::render(&p, &t, false).unwrap_or_else(|e| panic!("{e}"));
    Frame {
        width: img.width,
        height: img.height,
        radiance: img.radiance,
    }
}

fn whole_rmse(a: &Frame, b: &Frame) -> f64 {
    rmse(&a.radiance, &b.radiance, &vec![true; a.radiance.len()])
}

#[test]
fn a_still_image_converges_below_ssaa_2x2_and_a_turning_one_stays_below_phong() {
    let h = Harness::new();
    let s = teapot();
    let truth = truth_of(&s);
    let phong = ShadingOptions::new(Mode::Phong);
    let mut ssaa = ShadingOptions::new(Mode::Ssaa);
    ssaa.samples = 2;
    let taa = with_taa(phong.clone(), Taa::default());
    let plain = whole_rmse(&sequence(&h, &s, &phong, FramePlan::still(1))[1], &truth);
    let ss = whole_rmse(&sequence(&h, &s, &ssaa, FramePlan::still(1))[1], &truth);
    let frames = sequence(&h, &s, &taa, FramePlan::still(32));
    let accumulated: Vec<f64> = frames.iter().map(|f| whole_rmse(f, &truth)).collect();
    println!(
        "still, RMSE against 64 spp: phong {plain:.5}, ssaa 2x2 {ss:.5}, taa after 1 / 4 / 33 \
         frames {:.5} / {:.5} / {:.5}",
        accumulated[0], accumulated[3], accumulated[32]
    );
    assert!(accumulated[32] < ss, "{} against {ss}", accumulated[32]);
    assert!(ss < plain);
    // It converges: the 33rd frame is better than the 4th, which is better than the first.
    assert!(accumulated[32] < accumulated[3] && accumulated[3] < accumulated[0]);

    // Turning by 16 degrees over the 32 frames: the last frame against the truth of its view.
    let mut turned = s.clone();
    turned.camera = s.camera.orbited(16.0);
    let truth_turned = truth_of(&turned);
    let last = sequence(&h, &s, &taa, FramePlan::orbit(32, 16.0))
        .pop()
        .unwrap();
    let phong_turned = sequence(&h, &turned, &phong, FramePlan::still(1))
        .pop()
        .unwrap();
    let (t, p) = (
        whole_rmse(&last, &truth_turned),
        whole_rmse(&phong_turned, &truth_turned),
    );
    println!("turning 0.5 degrees a frame: taa's last frame {t:.5}, phong {p:.5}");
    assert!(t < p, "{t} against {p}");
}

#[test]
fn a_still_camera_without_jitter_reproduces_its_history() {
    let h = Harness::new();
    let s = teapot();
    let phong = ShadingOptions::new(Mode::Phong);
    let one = sequence(&h, &s, &phong, FramePlan::still(1)).pop().unwrap();
    let still = Taa {
        jitter: false,
        ..Taa::default()
    };
    let frames = sequence(&h, &s, &with_taa(phong, still), FramePlan::still(8));
    for f in &frames {
        let worst = anisophong_tests::max_abs_difference(&f.radiance, &one.radiance);
        // The reprojection of a still camera is the identity up to f32 rounding (the
        // bilinear weights of the pixel's own texel within 1e-4 of 1).
        assert!(worst < 1e-3, "{worst}");
    }
}

#[test]
fn the_history_a_frame_blends_is_the_last_frame_reprojected_into_its_view() {
    let h = Harness::new();
    // Diffuse only: a surface point's radiance does not change with the view, so the last
    // frame reprojected is the new view's image but for the bilinear fetch.
    let mut s = teapot();
    for o in &mut s.objects {
        o.material.ks = glam::DVec3::ZERO;
    }
    let phong = ShadingOptions::new(Mode::Phong);
    let plain = Taa {
        jitter: false,
        clip: false,
        ..Taa::default()
    };
    // Two frames: the history starts at the scene's camera; the second frame is 2 degrees on.
    let frames = sequence(
        &h,
        &s,
        &with_taa(phong.clone(), plain),
        FramePlan::orbit(1, 8.0),
    );
    let mut turned = s.clone();
    turned.camera = s.camera.orbited(8.0);
    let now = sequence(&h, &turned, &phong, FramePlan::still(1))
        .pop()
        .unwrap();
    // The second frame holds two (the history and itself, equal weights), so the history it
    // blended is 2 out - now.
    let (w, ht) = (SIZE.0 as i64, SIZE.1 as i64);
    let covered = |f: &Frame, x: i64, y: i64| {
        x >= 0 && y >= 0 && x < w && y < ht && f.radiance[(y * w + x) as usize][3] == 1.0
    };
    let (mut reprojected, mut unmoved, mut n) = (0.0f64, 0.0f64, 0usize);
    for y in 0..ht {
        for x in 0..w {
            // Inside the object in both views, two pixels from any silhouette.
            let inside = (-2..=2).all(|dy| {
                (-2..=2)
                    .all(|dx| covered(&now, x + dx, y + dy) && covered(&frames[0], x + dx, y + dy))
            });
            if !inside {
                continue;
            }
            let i = (y * w + x) as usize;
            for c in 0..3 {
                let history = 2.0 * frames[1].radiance[i][c] - now.radiance[i][c];
                reprojected += (history - now.radiance[i][c]).abs() as f64;
                unmoved += (frames[0].radiance[i][c] - now.radiance[i][c]).abs() as f64;
            }
            n += 1;
        }
    }
    let (reprojected, unmoved) = (reprojected / n as f64, unmoved / n as f64);
    println!(
        "{n} pixels: the history blended differs from the new view by {reprojected:.5} on \
         average; the last frame as it was by {unmoved:.5}"
    );
    assert!(n > 2000);
    // Reprojected, the last frame lands where the new view sees the same surface (what is
    // left is the highlight's own motion with the view and the bilinear fetch); unmoved, it
    // is off by the turn's several pixels.
    assert!(
        reprojected < 0.2 * unmoved,
        "{reprojected} against {unmoved}"
    );
}

#[test]
fn every_mode_and_pipeline_accumulates() {
    let h = Harness::new();
    let s = teapot();
    let mut modes = Vec::new();
    for &mode in Mode::ALL {
        let mut o = ShadingOptions::new(mode);
        if mode == Mode::Aniso {
            o.samples = 4;
        }
        if mode == Mode::Ssaa {
            o.samples = 2;
        }
        modes.push(o);
    }
    let mut msaa = ShadingOptions::new(Mode::Phong);
    msaa.msaa = 4;
    modes.push(msaa);
    let mut deferred = ShadingOptions::new(Mode::Aniso);
    deferred.pipeline = RenderPath::Deferred;
    deferred.edge = anisophong::Edge::Walk;
    deferred.samples = 4;
    modes.push(deferred);
    for o in modes {
        let plain = sequence(&h, &s, &o, FramePlan::orbit(3, 1.0));
        let frames = sequence(
            &h,
            &s,
            &with_taa(o.clone(), Taa::default()),
            FramePlan::orbit(3, 1.0),
        );
        let last = frames.last().unwrap();
        assert!(
            last.radiance.iter().flatten().all(|v| v.is_finite()),
            "{:?}",
            o.mode
        );
        // The accumulated frame is near the plain one of the same view (the same surfaces,
        // the edges softened) and not equal to it (it accumulated).
        let d = whole_rmse(last, plain.last().unwrap());
        println!("{} {}: taa against plain {d:.5}", o.mode, o.pipeline);
        assert!(d > 1e-5 && d < 0.05, "{} {}: {d}", o.mode, o.pipeline);
        // And with the object spinning: the motion pass in every mode and pipeline
        // (validation on), its last frame near the plain one of the same pose.
        let spinning = spinning_teapot();
        let plain = sequence(&h, &spinning, &o, FramePlan::still(3));
        let taa = with_taa(o.clone(), Taa::default());
        let frames = sequence(&h, &spinning, &taa, FramePlan::still(3));
        let last = frames.last().unwrap();
        assert!(last.radiance.iter().flatten().all(|v| v.is_finite()));
        let d = whole_rmse(last, plain.last().unwrap());
        println!(
            "{} {} spinning: taa against plain {d:.5}",
            o.mode, o.pipeline
        );
        assert!(
            d > 1e-5 && d < 0.05,
            "{} {} spinning: {d}",
            o.mode,
            o.pipeline
        );
    }
}

/// The teapot turning by 0.5 degrees a frame about its y axis (`spin_deg_per_frame`).
fn spinning_teapot() -> Scene {
    let text = std::fs::read_to_string(scenes_dir().join("teapot.toml")).unwrap();
    let text = text.replacen(
        "[[objects]]\n",
        "[[objects]]\nspin_deg_per_frame = 0.5\n",
        1,
    );
    Scene::parse(
        &text,
        &scenes_dir().join("spinning-teapot.toml"),
        &scenes_dir(),
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn a_spinning_objects_frames_are_fresh_renders_of_its_turned_transform() {
    let h = Harness::new();
    let s = spinning_teapot();
    assert!(s.objects.iter().all(|o| o.spin.is_some()));
    // Frame 32 of a sequence is the scene at frame 32, still, bit for bit (no TAA: no
    // history).
    for mode in [Mode::Phong, Mode::Aniso] {
        let o = ShadingOptions::new(mode);
        let last = sequence(&h, &s, &o, FramePlan::still(32)).pop().unwrap();
        let fresh = sequence(&h, &s.at_frame(32), &o, FramePlan::still(1))
            .pop()
            .unwrap();
        assert_eq!(last.radiance, fresh.radiance, "{mode}");
        let first = sequence(&h, &s.at_frame(0), &o, FramePlan::still(1))
            .pop()
            .unwrap();
        assert_ne!(last.radiance, first.radiance, "{mode}: it turned");
    }
    // The transform of frame f is rotate_deg's y plus f times the spin.
    let o = &s.objects[0];
    let spin = o.spin.unwrap();
    let want = anisophong::scene::placement(
        spin.translate,
        spin.rotate_deg + anisophong::glam::DVec3::new(0.0, 16.0, 0.0),
        spin.scale,
    );
    assert!((o.transform_at(32) - want).abs_diff_eq(anisophong::glam::DMat4::ZERO, 1e-12));
}

/// TAA on a moving object (issue 42's done-when): the spinning teapot's history is
/// reprojected by its own motion (the motion pass, render/motion.rs), so its last frame is
/// closer to the end pose's truth than Phong's; printed with TAA of the end pose held still
/// for docs/benchmarks/taa.md ("A moving object").
#[test]
fn a_spinning_object_under_taa_is_measured_against_phong() {
    let h = Harness::new();
    let s = spinning_teapot();
    let end = s.at_frame(32);
    let truth = truth_of(&end);
    let phong = ShadingOptions::new(Mode::Phong);
    let p = whole_rmse(
        &sequence(&h, &end, &phong, FramePlan::still(1))
            .pop()
            .unwrap(),
        &truth,
    );
    let taa = with_taa(phong, Taa::default());
    let t = whole_rmse(
        &sequence(&h, &s, &taa, FramePlan::still(32)).pop().unwrap(),
        &truth,
    );
    let still = whole_rmse(
        &sequence(&h, &end, &taa, FramePlan::still(32))
            .pop()
            .unwrap(),
        &truth,
    );
    println!(
        "teapot spinning 0.5 degrees a frame, 32 frames: TAA's last frame {t:.5}, Phong {p:.5}, \
         TAA of the still end pose {still:.5}"
    );
    assert!(t.is_finite() && p.is_finite() && still < p);
    assert!(t < p, "TAA's last frame {t} against Phong's {p}");
}

/// TAA's defaults re-chosen (issue 42, item 3): `--taa-alpha` and `--taa-gamma` over four
/// scenes (the teapot and bunny of the bench, suzanne and spot which it leaves out) and three
/// motions (still, the camera orbiting 0.5 degrees a frame, every object spinning 0.5 degrees a
/// frame), each the mean RMSE of frames 29-32 against their own truths (64 spp) over Phong's.
/// Prints the table of docs/benchmarks/taa.md ("TAA's defaults"); asserts only that every
/// figure is finite. `cargo test --release -p anisophong-tests --test taa
/// taa_defaults_over_scenes_and_motions -- --ignored --nocapture` (about 10 minutes here).
#[test]
#[ignore]
fn taa_defaults_over_scenes_and_motions() {
    let h = Harness::new();
    let alphas = [0.05, 0.1, 0.15, 0.2, 0.3];
    let gammas = [0.75, 1.0, 1.5];
    let last = 29..33;
    let mut table: Vec<(String, Vec<f64>)> = Vec::new();
    for name in ["teapot", "bunny", "suzanne", "spot"] {
        let path = scenes_dir().join(format!("{name}.toml"));
        let text = std::fs::read_to_string(&path).unwrap();
        let spinning_text =
            text.replace("[[objects]]\n", "[[objects]]\nspin_deg_per_frame = 0.5\n");
        let still = Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
        let spinning =
            Scene::parse(&spinning_text, &path, &scenes_dir()).unwrap_or_else(|e| panic!("{e}"));
        for motion in ["still", "turning", "spinning"] {
            // The scene, its frame plan, and the scene as frame i shows it (for its truth and
            // Phong's image).
            let (s, plan) = match motion {
                "spinning" => (&spinning, FramePlan::still(32)),
                "turning" => (&still, FramePlan::orbit(32, 16.0)),
                _ => (&still, FramePlan::still(32)),
            };
            let pose = |i: usize| -> Scene {
                let mut p = s.at_frame(i);
                p.camera = plan.camera(&s.camera, i);
                p
            };
            let truths: Vec<Frame> = last.clone().map(|i| truth_of(&pose(i))).collect();
            let phong = ShadingOptions::new(Mode::Phong);
            let p: f64 = last
                .clone()
                .zip(&truths)
                .map(|(i, t)| {
                    let f = sequence(&h, &pose(i), &phong, FramePlan::still(1));
                    whole_rmse(&f[1], t)
                })
                .sum::<f64>()
                / truths.len() as f64;
            let mut ratios = Vec::new();
            for &alpha in &alphas {
                for &gamma in &gammas {
                    let taa = Taa {
                        alpha,
                        gamma,
                        ..Taa::default()
                    };
                    let frames = sequence(&h, s, &with_taa(phong.clone(), taa), plan);
                    let t: f64 = frames[last.clone()]
                        .iter()
                        .zip(&truths)
                        .map(|(f, t)| whole_rmse(f, t))
                        .sum::<f64>()
                        / truths.len() as f64;
                    assert!(t.is_finite());
                    ratios.push(t / p);
                }
            }
            println!("{name} {motion}: phong {p:.5}");
            table.push((format!("{name} {motion}"), ratios));
        }
    }
    let mut header = String::from("| scene, motion |");
    for a in alphas {
        for g in gammas {
            header.push_str(&format!(" a {a}, g {g} |"));
        }
    }
    println!("{header}");
    println!("|---|{}", "---|".repeat(alphas.len() * gammas.len()));
    let n = table.len() as f64;
    let mut mean = vec![0.0; alphas.len() * gammas.len()];
    let mut worst = vec![0.0f64; alphas.len() * gammas.len()];
    for (label, ratios) in &table {
        let cells: Vec<String> = ratios.iter().map(|r| format!("{r:.2}")).collect();
        println!("| {label} | {} |", cells.join(" | "));
        for (k, r) in ratios.iter().enumerate() {
            mean[k] += r / n;
            worst[k] = worst[k].max(*r);
        }
    }
    let fmt = |v: &[f64]| {
        v.iter()
            .map(|r| format!("{r:.3}"))
            .collect::<Vec<_>>()
            .join(" | ")
    };
    println!("| mean | {} |", fmt(&mean));
    println!("| worst | {} |", fmt(&worst));
}
