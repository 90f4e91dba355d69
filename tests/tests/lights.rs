//! Spot lights (issue 42, item 4): KHR_lights_punctual's cone on a flat plane, written out here
//! from the specification's formulas (no engine code but the scene file's parsing), against
//! `--mode phong` at pixel centres and against the truth box-filtered; every technique renders
//! the shipped spot-lights scene. Validation on throughout (the harness fails on any message).
use anisophong::eval::truth::{self, TruthOptions};
use anisophong::render::{FrameCount, Instrumentation};
use anisophong::scene::{LightKind, Scene};
use anisophong::{prepare, Edge, Mode, RenderPath, ShadingOptions};
use anisophong_tests::{load_shipped, rmse, scene, Harness};
use glam::{DVec2, DVec3};

const SIZE: (u32, u32) = (160, 120);

/// The plane y = 0, |x|, |z| <= 2 (builtin:plane, size 2), seen from above at an angle, under
/// a soft spot (inner 12, outer 30 degrees, inverse-square with a range), a hard-edged one
/// (inner 20, outer 21, no falloff) and a spot wider than its inner cone's 0 default (outer
/// 60).
fn spot_plane() -> Scene {
    scene(&spot_plane_text())
}

/// [`spot_plane`]'s scene file.
fn spot_plane_text() -> String {
    r#"
width = 160
height = 120
[camera]
eye = [0.0, 2.2, 2.6]
target = [0.0, 0.0, -0.3]
up = [0.0, 1.0, 0.0]
fov_y_deg = 50.0
[ambient]
intensity = [0.05, 0.05, 0.05]
[[lights]]
type = "spot"
position = [-0.8, 1.5, 0.2]
direction = [0.2, -1.0, -0.1]
inner_cone_deg = 12.0
outer_cone_deg = 30.0
intensity = [2.0, 1.8, 1.5]
falloff = "inverse_square"
range = 5.0
[[lights]]
type = "spot"
position = [0.9, 1.3, -0.8]
direction = [-0.3, -1.0, 0.2]
inner_cone_deg = 20.0
outer_cone_deg = 21.0
intensity = [0.6, 0.8, 1.0]
[[lights]]
type = "spot"
position = [0.0, 3.0, -1.5]
direction = [0.0, -1.0, 0.3]
outer_cone_deg = 60.0
intensity = [0.3, 0.3, 0.3]
[[objects]]
mesh = "builtin:plane"
params = { size = 2.0 }
[objects.material]
ka = [0.6, 0.6, 0.6]
kd = [0.6, 0.6, 0.6]
ks = [0.4, 0.4, 0.4]
shininess = 30.0
"#
    .to_string()
}

/// KHR_lights_punctual's spot attenuation as its specification writes it, for a light at
/// `pos` pointing along `dir` with half-angles `inner`, `outer` (radians), at point `x`.
fn khr_spot(pos: DVec3, dir: DVec3, inner: f64, outer: f64, x: DVec3) -> f64 {
    let scale = 1.0 / (inner.cos() - outer.cos()).max(0.001);
    let offset = -outer.cos() * scale;
    let cd = dir.normalize().dot((x - pos).normalize());
    let a = (cd * scale + offset).clamp(0.0, 1.0);
    a * a
}

/// Formula (1) at plane point `x` (normal +y) seen from `eye`, each spot's intensity times its
/// inverse-square falloff (with KHR_lights_punctual's range window) and its cone.
fn radiance(s: &Scene, x: DVec3, cone: bool) -> DVec3 {
    let m = &s.objects[0].material;
    let n = DVec3::Y;
    let v = (s.camera.eye - x).normalize();
    let mut col = s.ambient * m.ka;
    for l in &s.lights {
        let LightKind::Spot(spot) = l.kind else {
            panic!("the test's lights are spots");
        };
        let to = spot.position - x;
        let d2 = to.length_squared();
        let falloff = match l.falloff {
            anisophong::scene::Falloff::None => 1.0,
            anisophong::scene::Falloff::InverseSquare { range } => {
                let w = range.map_or(1.0, |r| {
                    let q = (d2.sqrt() / r).powi(4);
                    (1.0 - q).clamp(0.0, 1.0).powi(2)
                });
                w / d2
            }
        };
        let a = if cone {
            khr_spot(
                spot.position,
                spot.direction,
                spot.inner_cone_deg.to_radians(),
                spot.outer_cone_deg.to_radians(),
                x,
            )
        } else {
            1.0
        };
        let ll = to.normalize();
        let ndl = n.dot(ll);
        if ndl <= 0.0 {
            continue;
        }
        let spec = n.dot((ll + v).normalize()).max(0.0).powf(m.shininess);
        col += l.intensity * falloff * a * (m.kd * ndl + m.ks * spec);
    }
    col
}

/// Where the ray through screen point `p` (pixels) meets the plane inside its square.
fn plane_point(s: &Scene, (w, h): (u32, u32), p: DVec2) -> Option<DVec3> {
    let c = &s.camera;
    let forward = (c.target - c.eye).normalize();
    let right = forward.cross(c.up).normalize();
    let up = right.cross(forward);
    let sy = (c.fov_y_deg.to_radians() * 0.5).tan();
    let sx = sy * w as f64 / h as f64;
    let ndc = DVec2::new(2.0 * p.x / w as f64 - 1.0, 1.0 - 2.0 * p.y / h as f64);
    let d = forward + right * (ndc.x * sx) + up * (ndc.y * sy);
    if d.y >= 0.0 {
        return None;
    }
    let x = c.eye + d * (-c.eye.y / d.y);
    (x.x.abs() <= 2.0 && x.z.abs() <= 2.0).then_some(x)
}

/// The image from the formulas above, `n` x `n` stratified samples per pixel (n = 1: the
/// pixel centre).
fn formula_image(s: &Scene, size: (u32, u32), n: u32, cone: bool) -> Vec<[f32; 4]> {
    let mut out = Vec::new();
    for py in 0..size.1 {
        for px in 0..size.0 {
            let (mut sum, mut hits) = (DVec3::ZERO, 0);
            for k in 0..n * n {
                let p = DVec2::new(
                    px as f64 + ((k % n) as f64 + 0.5) / n as f64,
                    py as f64 + ((k / n) as f64 + 0.5) / n as f64,
                );
                if let Some(x) = plane_point(s, size, p) {
                    sum += radiance(s, x, cone);
                    hits += 1;
                }
            }
            let c = sum / (n * n) as f64;
            let alpha = hits as f32 / (n * n) as f32;
            out.push([c.x as f32, c.y as f32, c.z as f32, alpha]);
        }
    }
    out
}

#[test]
fn a_spot_light_on_a_plane_is_formula_1_with_khr_lights_punctuals_cone_at_pixel_centres() {
    let s = spot_plane();
    let expected = formula_image(&s, SIZE, 1, true);
    let h = Harness::new();
    let (f, _, _) = h.render(&s, &ShadingOptions::new(Mode::Phong), SIZE);
    // The pixels both cover (the plane's edges may round either way at a centre).
    let both: Vec<bool> = f
        .radiance
        .iter()
        .zip(&expected)
        .map(|(a, b)| a[3] == 1.0 && b[3] == 1.0)
        .collect();
    let covered = both.iter().filter(|&&b| b).count();
    assert!(covered > 10_000, "{covered} pixels covered");
    let e = rmse(&f.radiance, &expected, &both);
    assert!(
        e <= 1e-4,
        "Phong against the formula at pixel centres: RMSE {e}"
    );
    // The cones matter: without them the same lights give another image.
    let uncut = formula_image(&s, SIZE, 1, false);
    let cut = rmse(&uncut, &expected, &both);
    assert!(cut > 0.05, "the cones change the image by RMSE {cut} only");
    // And the hard-edged cone has its edge in view: lit and unlit pixels within 2 degrees of
    // its 21-degree outer angle.
    let LightKind::Spot(hard) = s.lights[1].kind else {
        unreachable!()
    };
    let mut edge = (0, 0);
    for py in 0..SIZE.1 {
        for px in 0..SIZE.0 {
            let centre = DVec2::new(px as f64 + 0.5, py as f64 + 0.5);
            let Some(x) = plane_point(&s, SIZE, centre) else {
                continue;
            };
            let angle = hard.direction.angle_between(x - hard.position).to_degrees();
            match angle {
                a if (19.0..20.0).contains(&a) => edge.0 += 1,
                a if (21.0..23.0).contains(&a) => edge.1 += 1,
                _ => {}
            }
        }
    }
    assert!(
        edge.0 > 50 && edge.1 > 50,
        "pixels inside and outside the edge: {edge:?}"
    );
    eprintln!("Phong vs formula RMSE {e:.2e} over {covered} pixels; without cones {cut:.4}");
}

#[test]
fn the_truth_agrees_with_the_formula_box_filtered_and_the_footprint_beats_phong_on_it() {
    let s = spot_plane();
    let independent = formula_image(&s, SIZE, 16, true);
    let all = vec![true; independent.len()];
    let prepared = truth::prepare_mesh(&s, 0, SIZE).unwrap_or_else(|e| panic!("{e}"));
    let t = truth::render(&prepared, &TruthOptions::default(), false).unwrap();
    let agreement = rmse(&t.radiance, &independent, &all);
    assert!(
        agreement <= 3e-3,
        "truth against the formula: RMSE {agreement}"
    );
    let h = Harness::new();
    let (p, _, _) = h.render(&s, &ShadingOptions::new(Mode::Phong), SIZE);
    let mut walk = ShadingOptions::new(Mode::Aniso);
    walk.samples = 16;
    walk.edge = Edge::Walk;
    let (a, _, _) = h.render(&s, &walk, SIZE);
    let (ep, ea) = (
        rmse(&p.radiance, &independent, &all),
        rmse(&a.radiance, &independent, &all),
    );
    assert!(ea < ep, "aniso walk K = 16 {ea} against Phong {ep}");
    eprintln!("truth RMSE {agreement:.5}; Phong {ep:.5}, aniso walk K=16 {ea:.5}");
}

#[test]
fn every_technique_renders_the_shipped_spot_scene_finite_and_near_phong() {
    let s = load_shipped("spot-lights");
    assert_eq!(
        s.lights
            .iter()
            .filter(|l| matches!(l.kind, LightKind::Spot(_)))
            .count(),
        2
    );
    let h = Harness::new();
    let phong = ShadingOptions::new(Mode::Phong);
    let (reference, _, _) = h.render(&s, &phong, SIZE);
    let mut cases: Vec<ShadingOptions> =
        Mode::ALL.iter().map(|&m| ShadingOptions::new(m)).collect();
    let mut auto = ShadingOptions::new(Mode::Aniso);
    auto.samples = 16;
    auto.adaptive = true;
    cases.push(auto.clone());
    for (edge, adaptive) in [(Edge::Walk, false), (Edge::Walk, true)] {
        let mut d = ShadingOptions::new(Mode::Aniso);
        d.samples = 16;
        d.edge = edge;
        d.adaptive = adaptive;
        d.pipeline = RenderPath::Deferred;
        cases.push(d);
    }
    for o in &cases {
        let (f, _, _) = h.render(&s, o, SIZE);
        assert!(f.radiance.iter().all(|p| p.iter().all(|c| c.is_finite())));
        if o.mode == Mode::Gouraud {
            continue; // vertex shading: the plane's four corners miss the cones' pools
        }
        let d = rmse(
            &f.radiance,
            &reference.radiance,
            &vec![true; f.radiance.len()],
        );
        assert!(
            d < 0.05,
            "{:?} {:?} {:?}: RMSE {d} from Phong",
            o.mode,
            o.edge,
            o.pipeline
        );
    }
}

#[test]
fn a_scene_files_bad_spot_light_is_one_sentence_naming_the_file_and_key() {
    let base = spot_plane_text();
    let cases = [
        (
            "direction = [0.2, -1.0, -0.1]\n",
            "",
            "'lights[0].direction' is missing",
        ),
        (
            "outer_cone_deg = 30.0",
            "outer_cone_deg = 95.0",
            "'lights[0].outer_cone_deg' must be in (0, 90]",
        ),
        (
            "inner_cone_deg = 12.0",
            "inner_cone_deg = 30.0",
            "'lights[0].inner_cone_deg' must be at least 0 and below outer_cone_deg (30",
        ),
        (
            "type = \"spot\"\nposition = [-0.8",
            "type = \"point\"\nposition = [-0.8",
            "'lights[0].direction' is not used by a point light",
        ),
        // The cone keys on a point light name themselves.
        (
            "type = \"spot\"\nposition = [-0.8, 1.5, 0.2]\ndirection = [0.2, -1.0, -0.1]",
            "type = \"point\"\nposition = [-0.8, 1.5, 0.2]",
            "'lights[0].inner_cone_deg' is for spot lights",
        ),
    ];
    for (from, to, expected) in cases {
        assert!(base.contains(from), "{from}");
        let text = base.replacen(from, to, 1);
        let e = Scene::parse(
            &text,
            std::path::Path::new("bad-spot.toml"),
            &anisophong_tests::models_dir(),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("bad-spot.toml") && e.contains(expected), "{e}");
        assert_eq!(e.lines().count(), 1, "{e}");
    }
}

/// The checker plane's glTF file (samples/models/checker-plane.gltf, the plane scaled by 2 in
/// its node) with a KHR_lights_punctual `light` (JSON) on a node at (0.3, 0.75, 0) turned
/// -90 degrees about x, so that its -z points down; written to a folder of its own.
fn gltf_with_light(name: &str, light: &str) -> std::path::PathBuf {
    let text =
        std::fs::read_to_string(anisophong_tests::models_dir().join("checker-plane.gltf")).unwrap();
    let roots = "\"nodes\": [\n    0\n   ]";
    let nodes = "\"nodes\": [\n  {";
    assert!(text.contains(roots) && text.contains(nodes));
    let h = std::f64::consts::FRAC_1_SQRT_2;
    let text = text
        .replacen(roots, "\"nodes\": [0, 1]", 1)
        .replacen(
            nodes,
            &format!(
                "\"nodes\": [\n  {{\"translation\": [0.3, 0.75, 0.0], \"rotation\": [{}, 0, 0, {h}], \
                 \"extensions\": {{\"KHR_lights_punctual\": {{\"light\": 0}}}}}},\n  {{",
                -h
            ),
            1,
        )
        .replacen(
            "{\n \"asset\"",
            &format!(
                "{{\n \"extensionsUsed\": [\"KHR_lights_punctual\"],\n \"extensions\": \
                 {{\"KHR_lights_punctual\": {{\"lights\": [{light}]}}}},\n \"asset\""
            ),
            1,
        );
    let dir = std::env::temp_dir().join(format!("anisophong-lights-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// A scene of the glTF plane at `mesh`, seen from above, scaled by `scale`, with `lights`
/// (scene-file TOML) besides the file's own.
fn gltf_scene(mesh: &std::path::Path, scale: f64, lights: &str) -> Result<Scene, String> {
    let text = format!(
        "width = 160\nheight = 120\n[camera]\neye = [0.0, 3.0, 3.0]\ntarget = [0.0, 0.0, 0.0]\n\
         up = [0.0, 1.0, 0.0]\nfov_y_deg = 50.0\n{lights}\n[[objects]]\nmesh = \"{}\"\n\
         scale = {scale:?}\n",
        mesh.display()
    );
    Scene::parse(
        &text,
        std::path::Path::new("gltf-lights.toml"),
        mesh.parent().unwrap(),
    )
    .map_err(|e| e.to_string())
}

#[test]
fn a_gltf_files_khr_lights_punctual_lights_are_read_and_placed_by_their_object() {
    let spot = r#"{"type": "spot", "color": [1.0, 0.9, 0.8], "intensity": 2.0, "range": 3.0,
                   "spot": {"innerConeAngle": 0.2, "outerConeAngle": 0.5}}"#;
    let file = gltf_with_light("lamp.gltf", spot);
    let s = gltf_scene(&file, 1.5, "").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.lights.len(), 1);
    assert!(
        !s.notes.iter().any(|n| n.contains("KHR_lights_punctual")),
        "{:?}",
        s.notes
    );
    let LightKind::Spot(c) = s.lights[0].kind else {
        panic!("{:?}", s.lights[0].kind)
    };
    // The node's place and -z, times the object's scale 1.5; the range scaled with it.
    assert!(
        (c.position - DVec3::new(0.45, 1.125, 0.0)).length() < 1e-6,
        "{:?}",
        c.position
    );
    assert!(
        (c.direction - DVec3::NEG_Y).length() < 1e-6,
        "{:?}",
        c.direction
    );
    assert!((c.inner_cone_deg - 0.2f64.to_degrees()).abs() < 1e-4);
    assert!((c.outer_cone_deg - 0.5f64.to_degrees()).abs() < 1e-4);
    assert!((s.lights[0].intensity - DVec3::new(2.0, 1.8, 1.6)).length() < 1e-6);
    assert_eq!(
        s.lights[0].falloff,
        anisophong::scene::Falloff::InverseSquare { range: Some(4.5) }
    );
    // The same light written in the scene file renders the same image.
    let written = format!(
        "[[lights]]\ntype = \"spot\"\nposition = {:?}\ndirection = {:?}\ninner_cone_deg = {:?}\n\
         outer_cone_deg = {:?}\nintensity = {:?}\nfalloff = \"inverse_square\"\nrange = 4.5\n",
        c.position.to_array(),
        c.direction.to_array(),
        c.inner_cone_deg,
        c.outer_cone_deg,
        s.lights[0].intensity.to_array()
    );
    let none = r#"{"type": "point", "intensity": 0.0}"#;
    let by_hand = gltf_scene(&gltf_with_light("dark.gltf", none), 1.5, &written).unwrap();
    let h = Harness::new();
    let phong = ShadingOptions::new(Mode::Phong);
    let (a, _, _) = h.render(&s, &phong, SIZE);
    let (b, _, _) = h.render(&by_hand, &phong, SIZE);
    let all = vec![true; a.radiance.len()];
    let lit = a.radiance.iter().filter(|p| p[0] > 0.05).count();
    assert!(lit > 300, "{lit} pixels lit");
    assert!(rmse(&a.radiance, &b.radiance, &all) < 1e-6);
    // Bad lights are one sentence naming the file and the light.
    for (light, why) in [
        (
            r#"{"type": "spot", "spot": {"innerConeAngle": 0.5, "outerConeAngle": 0.5}}"#,
            "light 0: its cone, in degrees: inner_cone_deg must be at least 0 and below \
             outer_cone_deg",
        ),
        (
            r#"{"type": "point", "range": -1.0}"#,
            "light 0: its range must be positive, got -1",
        ),
        (
            r#"{"type": "spot"}"#,
            "light 0 is a spot light without its 'spot' member",
        ),
    ] {
        let e = gltf_scene(&gltf_with_light("bad.gltf", light), 1.0, "").unwrap_err();
        assert!(e.contains("bad.gltf") && e.contains(why), "{e}");
        assert_eq!(e.lines().count(), 1, "{e}");
    }
}

#[test]
fn samples_auto_sees_a_spot_lights_edge_cross_the_footprint() {
    // The shipped scene's hard-edged cone (20 to 21 degrees) on a flat plane: the normal does
    // not turn, so only the estimate's cone term gives the edge's pixels their samples
    // (docs/benchmarks/game-loop.md, "Spot lights").
    let s = load_shipped("spot-lights");
    let prepared = truth::prepare_mesh(&s, 0, SIZE).unwrap_or_else(|e| panic!("{e}"));
    let opts = TruthOptions {
        spp: 64,
        ..TruthOptions::default()
    };
    let t = truth::render(&prepared, &opts, false).unwrap();
    let all = vec![true; t.radiance.len()];
    let h = Harness::new();
    let (p, _, _) = h.render(&s, &ShadingOptions::new(Mode::Phong), SIZE);
    let phong = rmse(&p.radiance, &t.radiance, &all);
    for pipeline in [RenderPath::Forward, RenderPath::Deferred] {
        let mut o = ShadingOptions::new(Mode::Aniso);
        o.samples = 16;
        o.edge = Edge::Walk;
        o.pipeline = pipeline;
        let (k16, _, _) = h.render(&s, &o, SIZE);
        o.adaptive = true;
        let (auto, _, _) = h.render(&s, &o, SIZE);
        let (e16, ea) = (
            rmse(&k16.radiance, &t.radiance, &all),
            rmse(&auto.radiance, &t.radiance, &all),
        );
        // The K each covered pixel took on the GPU.
        let writing_k = h.instrumented(Instrumentation {
            sample_count_output: true,
            ..Default::default()
        });
        let prepared = prepare(&s, &o, Some(SIZE)).unwrap();
        let (kmap, _) = writing_k.render(&prepared, &o, FrameCount(1)).unwrap();
        let ks: Vec<f32> = kmap
            .radiance
            .iter()
            .filter(|p| p[3] > 0.0)
            .map(|p| p[0])
            .collect();
        let mean = ks.iter().sum::<f32>() / ks.len() as f32;
        eprintln!(
            "{pipeline:?}: Phong {phong:.5}, K = 16 {e16:.5}, auto {ea:.5} (mean K {mean:.2})"
        );
        assert!(
            ea <= 1.1 * e16 && ea < 0.8 * phong,
            "{pipeline:?}: auto {ea}, K = 16 {e16}, Phong {phong}"
        );
        // And it still models only what the scene needs: most pixels take one sample.
        assert!(mean < 6.0, "{pipeline:?}: mean K {mean}");
    }
}

#[test]
fn the_cpu_twin_shades_spot_lights_and_picks_auto_k_as_the_gpu_does() {
    // The twin (engine/src/eval/reference.rs: ViewLight's cone, adaptive.rs's spot_range)
    // against the GPU on the shipped spot scene, forward aniso walk with `--samples auto`.
    let s = load_shipped("spot-lights");
    let h = Harness::new();
    let mut o = ShadingOptions::new(Mode::Aniso);
    o.samples = 16;
    o.edge = Edge::Walk;
    o.adaptive = true;
    let (f, _, prepared) = h.render(&s, &o, SIZE);
    let r = anisophong::eval::reference::render(&prepared, &o).unwrap();
    let writing_k = h.instrumented(Instrumentation {
        sample_count_output: true,
        ..Default::default()
    });
    let (kmap, _) = writing_k.render(&prepared, &o, FrameCount(1)).unwrap();
    let (mut same, mut covered, mut worst, mut more) = (0, 0, 0.0f32, 0);
    for (i, p) in kmap.radiance.iter().enumerate() {
        if p[3] == 0.0 || r.radiance[i][3] == 0.0 || r.edge_distance_px[i] <= 0.02 {
            continue;
        }
        covered += 1;
        more += (r.samples[i] > 1) as usize;
        if p[0].round() as u32 != r.samples[i] {
            continue;
        }
        same += 1;
        for c in 0..3 {
            worst = worst.max((f.radiance[i][c] - r.radiance[i][c]).abs());
        }
    }
    eprintln!("K as the twin's in {same} of {covered} pixels ({more} take more than one); max |GPU - CPU| {worst:.1e}");
    assert!(
        covered > 8000 && more > 300,
        "{covered} covered, {more} with K > 1"
    );
    assert!(same as f64 >= 0.99 * covered as f64, "{same} of {covered}");
    assert!(worst < 2e-3, "{worst}");
}
