//! Every bad input exits non-zero with one sentence naming the file and the line or key, and
//! writes no output file.
use std::path::{Path, PathBuf};
use std::process::Command;

const GOOD: &str = r#"
[camera]
eye = [0.0, 1.0, 3.0]
target = [0.0, 0.0, 0.0]
up = [0.0, 1.0, 0.0]
fov_y_deg = 45.0
[ambient]
intensity = [0.1, 0.1, 0.1]
[[lights]]
type = "directional"
direction = [0.3, 1.0, 0.5]
intensity = [1.0, 1.0, 1.0]
[[objects]]
mesh = "MESH"
[objects.material]
ka = [0.1, 0.1, 0.1]
kd = [0.6, 0.6, 0.6]
ks = [0.5, 0.5, 0.5]
shininess = 200.0
"#;

const TRI_OBJ: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";

struct Case {
    dir: PathBuf,
}

impl Case {
    fn new(name: &str) -> Case {
        let dir =
            std::env::temp_dir().join(format!("anisophong-bad-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("out")).unwrap();
        Case { dir }
    }

    fn write(&self, name: &str, text: &str) -> PathBuf {
        let p = self.dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    /// Run `anisophong render SCENE --out out/x.png --exr out/x.exr` plus `extra`; expect
    /// exit status 1 (bad input other than the command line's) with every needle in the
    /// one-line message, and an empty out/.
    fn expect_error(&self, scene: &Path, extra: &[&str], env: &[(&str, &str)], needles: &[&str]) {
        self.expect_exit(scene, extra, env, needles, 1)
    }

    /// [`Case::expect_error`] for a usage error (the command line is wrong): exit status 2.
    fn expect_usage_error(&self, scene: &Path, extra: &[&str], needles: &[&str]) {
        self.expect_exit(scene, extra, &[], needles, 2)
    }

    fn expect_exit(
        &self,
        scene: &Path,
        extra: &[&str],
        env: &[(&str, &str)],
        needles: &[&str],
        code: i32,
    ) {
        let out = self.dir.join("out");
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_anisophong"));
        cmd.arg("render").arg(scene);
        if !extra.contains(&"--width") {
            cmd.args(["--width", "32", "--height", "32"]);
        }
        cmd.arg("--out")
            .arg(out.join("x.png"))
            .arg("--exr")
            .arg(out.join("x.exr"));
        cmd.args(extra);
        for (k, v) in env {
            cmd.env(k, v);
        }
        let result = cmd.output().unwrap();
        let stderr = String::from_utf8_lossy(&result.stderr);
        let lines: Vec<&str> = stderr.lines().filter(|l| l.starts_with("error")).collect();
        assert_eq!(
            result.status.code(),
            Some(code),
            "expected exit status {code}; stderr: {stderr}"
        );
        assert_eq!(lines.len(), 1, "expected one error line, got: {stderr}");
        assert!(
            !stderr.contains("Usage:") && !stderr.contains("panicked"),
            "{stderr}"
        );
        for n in needles {
            assert!(
                lines[0].contains(n),
                "'{}' does not mention '{n}'",
                lines[0]
            );
        }
        let left: Vec<_> = std::fs::read_dir(&out).unwrap().collect();
        assert!(left.is_empty(), "output left behind: {left:?}");
    }

    fn scene_with(&self, name: &str, from: &str, to: &str) -> PathBuf {
        self.write("tri.obj", TRI_OBJ);
        let text = GOOD.replace("MESH", "tri.obj");
        assert!(text.contains(from), "{from}");
        self.write(name, &text.replacen(from, to, 1))
    }
}

impl Drop for Case {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

#[test]
fn missing_scene() {
    let c = Case::new("missing");
    c.expect_error(
        &c.dir.join("nope.toml"),
        &[],
        &[],
        &["nope.toml", "no such scene"],
    );
}

#[test]
fn toml_syntax_error_names_the_line() {
    let c = Case::new("syntax");
    let p = c.scene_with("s.toml", "fov_y_deg = 45.0", "fov_y_deg = = 45.0");
    c.expect_error(&p, &[], &[], &["s.toml:6:"]);
}

#[test]
fn unknown_key() {
    let c = Case::new("unknown");
    let p = c.scene_with("s.toml", "fov_y_deg = 45.0", "fov_y_deg = 45.0\nzoom = 2.0");
    c.expect_error(&p, &[], &[], &["s.toml:7:", "zoom"]);
}

#[test]
fn wrong_type() {
    let c = Case::new("type");
    let p = c.scene_with("s.toml", "shininess = 200.0", "shininess = \"shiny\"");
    c.expect_error(&p, &[], &[], &["s.toml:19:", "invalid type"]);
}

#[test]
fn non_finite_numbers() {
    let c = Case::new("nan");
    let p = c.scene_with("s.toml", "eye = [0.0, 1.0, 3.0]", "eye = [0.0, nan, 3.0]");
    c.expect_error(&p, &[], &[], &["s.toml", "camera.eye", "non-finite"]);
    let p = c.scene_with(
        "t.toml",
        "intensity = [1.0, 1.0, 1.0]",
        "intensity = [inf, 1.0, 1.0]",
    );
    c.expect_error(&p, &[], &[], &["t.toml", "lights[0].intensity"]);
}

#[test]
fn fov_out_of_range() {
    let c = Case::new("fov");
    for (i, v) in ["0.0", "180.0", "-5.0"].iter().enumerate() {
        let p = c.scene_with(
            &format!("s{i}.toml"),
            "fov_y_deg = 45.0",
            &format!("fov_y_deg = {v}"),
        );
        c.expect_error(&p, &[], &[], &["camera.fov_y_deg", "(0, 180)"]);
    }
}

#[test]
fn degenerate_directions() {
    let c = Case::new("dirs");
    let p = c.scene_with("a.toml", "up = [0.0, 1.0, 0.0]", "up = [0.0, 0.0, 0.0]");
    c.expect_error(&p, &[], &[], &["a.toml", "camera.up", "zero-length"]);
    let p = c.scene_with("b.toml", "up = [0.0, 1.0, 0.0]", "up = [0.0, -1.0, -3.0]");
    c.expect_error(&p, &[], &[], &["b.toml", "camera.up", "parallel"]);
    let p = c.scene_with(
        "c.toml",
        "direction = [0.3, 1.0, 0.5]",
        "direction = [0.0, 0.0, 0.0]",
    );
    c.expect_error(
        &p,
        &[],
        &[],
        &["c.toml", "lights[0].direction", "zero-length"],
    );
}

#[test]
fn light_falloffs_out_of_place() {
    let c = Case::new("falloff");
    // The base scene's light is directional: a falloff, or a range, is refused there.
    let dir = "direction = [0.3, 1.0, 0.5]";
    let p = c.scene_with(
        "a.toml",
        dir,
        &format!("{dir}\nfalloff = \"inverse_square\""),
    );
    c.expect_error(
        &p,
        &[],
        &[],
        &["a.toml", "lights[0].falloff", "point and spot lights"],
    );
    let p = c.scene_with("b.toml", dir, &format!("{dir}\nrange = 3.0"));
    c.expect_error(
        &p,
        &[],
        &[],
        &["b.toml", "lights[0].range", "inverse_square"],
    );
}

#[test]
fn negative_material() {
    let c = Case::new("neg");
    let p = c.scene_with("a.toml", "shininess = 200.0", "shininess = -1.0");
    c.expect_error(
        &p,
        &[],
        &[],
        &["a.toml", "objects[0].material.shininess", "negative"],
    );
    let p = c.scene_with("b.toml", "kd = [0.6, 0.6, 0.6]", "kd = [0.6, -0.1, 0.6]");
    c.expect_error(
        &p,
        &[],
        &[],
        &["b.toml", "objects[0].material.kd", "negative"],
    );
}

#[test]
fn bad_meshes() {
    let c = Case::new("mesh");
    let scene = |c: &Case, name: &str, obj: &str| {
        c.write(&format!("{name}.obj"), obj);
        c.write(
            &format!("{name}.toml"),
            &GOOD.replace("MESH", &format!("{name}.obj")),
        )
    };
    let p = c.write("missing.toml", &GOOD.replace("MESH", "missing.obj"));
    c.expect_error(&p, &[], &[], &["missing.obj", "cannot read mesh"]);
    let p = scene(&c, "empty", "# nothing\nv 0 0 0\n");
    c.expect_error(&p, &[], &[], &["empty.obj", "no faces"]);
    let p = scene(&c, "range", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n");
    c.expect_error(&p, &[], &[], &["range.obj:4:", "out of range"]);
    let p = scene(&c, "nan", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n");
    c.expect_error(&p, &[], &[], &["nan.obj:2:", "non-finite"]);
}

/// Textures (issue 27): a missing or unreadable image, texture coordinates that are NaN or out
/// of range, a texture on faces without coordinates, a glTF image that is not base64.
#[test]
fn bad_textures() {
    let c = Case::new("texture");
    let plane =
        "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nVT\nusemtl m\nf 1/1 2/2 3/3\n";
    let scene = |c: &Case, name: &str, map: &str, vt: &str| {
        c.write("m.mtl", &format!("newmtl m\nKd 1 1 1\n{map}\n"));
        c.write(&format!("{name}.obj"), &plane.replace("VT", vt));
        c.write(
            &format!("{name}.toml"),
            &GOOD.replace("MESH", &format!("{name}.obj")),
        )
    };
    let p = scene(&c, "missing", "map_Kd missing.png", "vt 0 1");
    c.expect_error(&p, &[], &[], &["missing.png", "cannot read texture"]);
    c.write("garbage.png", "not an image");
    let p = scene(&c, "garbage", "map_Kd garbage.png", "vt 0 1");
    c.expect_error(&p, &[], &[], &["garbage.png", "not a PNG or JPEG"]);
    // A real PNG for the coordinate cases.
    let png = c.dir.join("ok.png");
    image::RgbImage::from_pixel(2, 2, image::Rgb([200, 100, 50]))
        .save(&png)
        .unwrap();
    let p = scene(&c, "nan", "map_Kd ok.png", "vt nan 1");
    c.expect_error(&p, &[], &[], &["nan.obj:7:", "non-finite"]);
    let p = scene(&c, "far", "map_Kd ok.png", "vt 1e9 1");
    c.expect_error(&p, &[], &[], &["far.obj:7:", "'vt' is beyond"]);
    c.write("m.mtl", "newmtl m\nKd 1 1 1\nmap_Kd ok.png\n");
    c.write(
        "novt.obj",
        "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl m\nf 1 2 3\n",
    );
    let p = c.write("novt.toml", &GOOD.replace("MESH", "novt.obj"));
    c.expect_error(&p, &[], &[], &["novt.obj", "no texture coordinates"]);
    // A scene's own texture that is not there.
    c.write(
        "plain.obj",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n",
    );
    let p = c.write(
        "key.toml",
        &GOOD.replace("MESH", "plain.obj").replace(
            "shininess = 200.0",
            "shininess = 200.0\ntexture = \"gone.png\"",
        ),
    );
    c.expect_error(&p, &[], &[], &["gone.png", "cannot read texture"]);
    // A glTF image whose data URI is not base64.
    let gltf = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("models/checker-plane.gltf"),
    )
    .unwrap()
    .replace("data:image/png;base64,", "data:image/png;base64,%%%");
    c.write("bad.gltf", &gltf);
    let p = c.write("gltf.toml", &GOOD.replace("MESH", "bad.gltf"));
    c.expect_error(&p, &[], &[], &["bad.gltf", "image 0", "base64"]);
}

#[test]
fn unwritable_output() {
    let c = Case::new("unwritable");
    let p = c.scene_with("s.toml", "shininess = 200.0", "shininess = 200.0");
    let out = c.dir.join("out");
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_anisophong"));
    let r = cmd
        .args(["render"])
        .arg(&p)
        .arg("--out")
        .arg(c.dir.join("no-such-dir/x.png"))
        .arg("--exr")
        .arg(out.join("x.exr"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert!(!r.status.success());
    assert!(
        stderr.contains("no-such-dir/x.png") && stderr.contains("cannot write"),
        "{stderr}"
    );
    assert_eq!(
        std::fs::read_dir(&out).unwrap().count(),
        0,
        "the EXR must not be written either"
    );
}

#[test]
fn bad_options() {
    let c = Case::new("opts");
    let p = c.scene_with("s.toml", "shininess = 200.0", "shininess = 200.0");
    c.expect_usage_error(
        &p,
        &["--mode", "aniso", "--samples", "65"],
        &["--samples 65", "1 to 64"],
    );
    c.expect_usage_error(&p, &["--mode", "fancy"], &["unknown mode 'fancy'"]);
    // A flag that does not apply to the mode is refused, naming both (issue 24).
    for (args, needles) in [
        (
            &["--mode", "phong", "--samples", "16"][..],
            &["--samples", "--mode phong"][..],
        ),
        (
            &["--mode", "gouraud", "--edge", "walk"],
            &["--edge", "--mode gouraud"],
        ),
        (
            &["--mode", "ssaa", "--samples", "2", "--tolerance", "0.01"],
            &["--tolerance", "--mode ssaa", "--samples auto"],
        ),
        (
            &["--mode", "specaa", "--max-walk", "8"],
            &["--max-walk", "--mode specaa"],
        ),
        (
            &["--mode", "aniso", "--max-walk", "8"],
            &["--max-walk", "--edge hybrid"],
        ),
        (
            &["--mode", "aniso", "--tolerance", "0.1"],
            &["--tolerance", "a fixed K"],
        ),
        (
            &["--mode", "phong", "--footprint-coverage", "false"],
            &["--footprint-coverage"],
        ),
        // TAA's knobs without --taa, and out of range.
        (&["--taa-alpha", "0.5"], &["--taa-alpha", "give --taa"]),
        (&["--taa", "--taa-alpha", "0"], &["--taa-alpha 0", "(0, 1]"]),
        (&["--taa", "--taa-gamma=-1"], &["--taa-gamma -1", ">= 0"]),
    ] {
        c.expect_usage_error(&p, args, needles);
    }
    c.expect_usage_error(&p, &["--width", "0"], &["--width 0"]);
    // --adaptive chooses how --samples auto picks K: without auto, or unknown, refused.
    c.expect_usage_error(
        &p,
        &["--mode", "aniso", "--adaptive", "two-stage"],
        &["--adaptive two-stage", "--samples auto"],
    );
    c.expect_usage_error(
        &p,
        &[
            "--mode",
            "aniso",
            "--samples",
            "auto",
            "--adaptive",
            "bogus",
        ],
        &["unknown adaptive 'bogus'", "estimate, two-stage"],
    );
}

#[test]
fn no_vulkan_device() {
    let c = Case::new("nodevice");
    let p = c.scene_with("s.toml", "shininess = 200.0", "shininess = 200.0");
    let env = [
        ("VK_ICD_FILENAMES", "/nonexistent.json"),
        ("VK_DRIVER_FILES", "/nonexistent.json"),
        ("ANISOPHONG_VALIDATION", "0"),
    ];
    c.expect_error(&p, &[], &env, &["mesa-vulkan-drivers"]);
}

/// Issue 38: the audit's cases on the command line. Each was a panic (exit 101), NaN pixels
/// written with exit 0, a silent acceptance, a surprise refusal, clap's page or a wrong word.
#[test]
fn the_audits_cases_are_one_sentence_each() {
    let c = Case::new("audit");
    // A glTF whose POSITION names an accessor that does not exist (a panic in gltf-json).
    let boxed = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("models/BoxTextured.gltf"),
    )
    .unwrap();
    let bad = boxed.replacen("\"POSITION\": 2", "\"POSITION\": 99", 1);
    assert_ne!(bad, boxed);
    c.write("p.gltf", &bad);
    let p = c.write("g.toml", &GOOD.replace("MESH", "p.gltf"));
    c.expect_error(&p, &[], &[], &["p.gltf", "POSITION names accessor 99"]);
    // Coordinates of 1e22 placed at unit size: NaN pixels with exit 0; now refused naming the
    // object and its extent, with no output.
    c.write(
        "big.obj",
        "v -1e22 -1e22 0\nv 1e22 -1e22 0\nv 0 1e22 0\nf 1 2 3\n",
    );
    let big = GOOD
        .replace("MESH", "big.obj")
        .replace("[objects.material]", "scale = 1e-22\n[objects.material]");
    let p = c.write("big.toml", &big);
    for mode in ["aniso", "phong"] {
        c.expect_error(
            &p,
            &["--mode", mode],
            &[],
            &["big.toml", "object 'big.obj'", "extent", "beyond 2^30"],
        );
    }
    // Lights whose intensities are each finite but whose sum overflows (inf pixels).
    let bright = GOOD.replace(
        "intensity = [1.0, 1.0, 1.0]",
        "intensity = [3e38, 3e38, 3e38]\n[[lights]]\ntype = \"directional\"\n\
         direction = [0.0, 1.0, 0.0]\nintensity = [3e38, 3e38, 3e38]",
    );
    c.write("tri.obj", TRI_OBJ);
    let p = c.write("bright.toml", &bright.replace("MESH", "tri.obj"));
    c.expect_error(&p, &[], &[], &["bright.toml", "radiance", "beyond 2^60"]);
    // A texture on faces without vt, in a file with vt elsewhere: refused.
    c.write(
        "half.obj",
        "mtllib half.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n\
         usemtl t\nf 1/1 2/2 3/3\nf 2 4 3\n",
    );
    c.write(
        "half.mtl",
        "newmtl t\nKa 0 0 0\nKd 1 1 1\nKs 0 0 0\nNs 1\nmap_Kd c.png\n",
    );
    std::fs::copy(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("models/checker.png"),
        c.dir.join("c.png"),
    )
    .unwrap();
    let p = c.write("half.toml", &GOOD.replace("MESH", "half.obj"));
    c.expect_error(&p, &[], &[], &["half.obj", "no texture coordinates (vt)"]);
    // Usage errors: one sentence, exit 2, not clap's page.
    let p = c.scene_with("u.toml", "shininess = 200.0", "shininess = 200.0");
    c.expect_usage_error(
        &p,
        &["--frobnicate"],
        &["unexpected argument '--frobnicate'"],
    );
    c.expect_usage_error(
        &p,
        &["--width", "abc"],
        &["--width abc is not a whole number"],
    );
    // Negative numbers are values, refused by their range checks in the project's words.
    c.expect_usage_error(
        &p,
        &["--width", "-5"],
        &["--width -5 is out of range", "1 to 16384"],
    );
    c.expect_usage_error(
        &p,
        &["--mode", "aniso", "--samples", "-1"],
        &["--samples -1 is out of range"],
    );
    c.expect_usage_error(
        &p,
        &["--mode", "aniso", "--edge", "walk", "--max-walk", "-3"],
        &["--max-walk -3 is out of range", "1 to 64"],
    );
}

#[test]
fn a_negative_orbit_renders_and_a_missing_material_file_is_a_note() {
    let c = Case::new("orbit");
    // The material file the OBJ names is not there; the scene gives the material.
    c.write("m.obj", &format!("mtllib gone.mtl\nusemtl x\n{TRI_OBJ}"));
    let p = c.write("o.toml", &GOOD.replace("MESH", "m.obj"));
    let stats = c.dir.join("out/s.json");
    let r = Command::new(env!("CARGO_BIN_EXE_anisophong"))
        .args(["render"])
        .arg(&p)
        .args([
            "--width", "16", "--height", "16", "--orbit", "-30", "--frames", "2",
        ])
        .arg("--stats")
        .arg(&stats)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert!(r.status.success(), "{stderr}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    assert_eq!(json["orbit_deg"], -30.0);
    let notes = json["notes"].to_string();
    assert!(
        notes.contains("gone.mtl") && notes.contains("missing"),
        "{notes}"
    );
    assert!(
        stderr.contains("note:") && stderr.contains("gone.mtl"),
        "{stderr}"
    );
    // Without the scene's material: refused, naming the key and the missing file.
    let bare = GOOD.replace("MESH", "m.obj");
    let bare = &bare[..bare.find("[objects.material]").unwrap()];
    let p = c.write("bare.toml", bare);
    std::fs::remove_file(&stats).unwrap();
    c.expect_error(&p, &[], &[], &["material.ka", "gone.mtl", "missing"]);
}

#[test]
fn usage_errors_of_every_command_are_one_sentence_and_exit_2() {
    for args in [
        &[][..],
        &["frobnicate"],
        &["render"],
        &["render", "teapot", "--sample", "3"],
        &["view", "teapot", "--frames", "-2"],
        &["reference", "teapot", "--spp", "-4"],
        &["profile", "teapot", "--frames", "0"],
        &["cpu", "teapot", "--mode", "phong", "--samples", "4"],
        &["--max-mesh-mib", "-1", "render", "teapot"],
    ] {
        let r = Command::new(env!("CARGO_BIN_EXE_anisophong"))
            .args(args)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{args:?}: {stderr}");
        assert_eq!(stderr.lines().count(), 1, "{args:?}: {stderr}");
        assert!(stderr.starts_with("error: "), "{args:?}: {stderr}");
    }
    // Help and the version are not errors.
    for args in [&["--help"][..], &["render", "--help"], &["--version"]] {
        let r = Command::new(env!("CARGO_BIN_EXE_anisophong"))
            .args(args)
            .output()
            .unwrap();
        assert_eq!(r.status.code(), Some(0), "{args:?}");
        assert!(!r.stdout.is_empty());
    }
}

/// Issue 38's classes on cases written anew: every shipped kind of input file (scene, OBJ, MTL,
/// glTF, GLB, PNG, JPEG) cut short at several lengths and with bytes overwritten at several
/// places, rendered with the footprint method: never exit 101 (a panic) and never a message of
/// more than one line; where a damaged file still loads and renders (exit 0), its image has no
/// NaN (the EXR is read back).
#[test]
fn damaged_files_of_every_kind_never_panic_nor_render_a_non_finite_pixel() {
    let models = Path::new(env!("CARGO_MANIFEST_DIR")).join("models");
    let read = |f: &str| std::fs::read(models.join(f)).unwrap();
    let checker = read("checker.png");
    let jpeg = {
        let img = image::load_from_memory(&checker).unwrap();
        let mut out = std::io::Cursor::new(Vec::new());
        img.to_rgb8()
            .write_to(&mut out, image::ImageFormat::Jpeg)
            .unwrap();
        out.into_inner()
    };
    let gltf = read("BoxTextured.gltf");
    let glb = {
        let mut json = gltf.clone();
        while json.len() % 4 != 0 {
            json.push(b' ');
        }
        let mut b = b"glTF".to_vec();
        b.extend(2u32.to_le_bytes());
        b.extend((12 + 8 + json.len() as u32).to_le_bytes());
        b.extend((json.len() as u32).to_le_bytes());
        b.extend(b"JSON");
        b.extend(&json);
        b
    };
    let obj = read("checker-plane.obj");
    let mtl = read("checker-plane.mtl");
    // Each kind: the file's name, its intact bytes, and the scene's mesh.
    let kinds: [(&str, &[u8], &str); 7] = [
        ("plane.obj", &obj, "plane.obj"),
        ("checker-plane.mtl", &mtl, "plane.obj"),
        ("checker.png", &checker, "plane.obj"),
        ("box.gltf", &gltf, "box.gltf"),
        ("box.glb", &glb, "box.glb"),
        ("logo.jpg", &jpeg, "jpeg.obj"),
        ("s.toml", b"", "plane.obj"),
    ];
    let c = Case::new("damaged");
    let scene = GOOD.replace(
        "[objects.material]",
        "[objects.material]\ntexture = \"TEXTURE\"",
    );
    let (mut runs, mut rendered) = (0, 0);
    for (file, intact, mesh) in kinds {
        let texture = if mesh == "jpeg.obj" {
            "logo.jpg"
        } else {
            "checker.png"
        };
        let scene_text = scene.replace("MESH", mesh).replace("TEXTURE", texture);
        let intact: Vec<u8> = if file == "s.toml" {
            scene_text.clone().into_bytes()
        } else {
            intact.to_vec()
        };
        let n = intact.len();
        let mut damaged: Vec<Vec<u8>> = [n / 7, n / 3, n / 2, n - n / 5, n - 1]
            .iter()
            .map(|&cut| intact[..cut].to_vec())
            .collect();
        for (at, byte) in [
            (n / 9, 0xffu8),
            (n / 4, b'9'),
            (n / 2, 0),
            (n - n / 3, b'-'),
        ] {
            let mut d = intact.clone();
            d[at] = byte;
            d[at + 1..(at + 3).min(n)].fill(byte);
            damaged.push(d);
        }
        for d in damaged {
            // The intact files, then the damaged one over its own.
            c.write("plane.obj", std::str::from_utf8(&obj).unwrap());
            c.write(
                "jpeg.obj",
                &String::from_utf8_lossy(&obj).replace("checker-plane.mtl", "jpeg.mtl"),
            );
            c.write("checker-plane.mtl", std::str::from_utf8(&mtl).unwrap());
            c.write(
                "jpeg.mtl",
                &String::from_utf8_lossy(&mtl).replace("checker.png", "logo.jpg"),
            );
            std::fs::write(c.dir.join("checker.png"), &checker).unwrap();
            std::fs::write(c.dir.join("logo.jpg"), &jpeg).unwrap();
            std::fs::write(c.dir.join("box.gltf"), &gltf).unwrap();
            std::fs::write(c.dir.join("box.glb"), &glb).unwrap();
            std::fs::write(c.dir.join("s.toml"), &scene_text).unwrap();
            std::fs::write(c.dir.join(file), &d).unwrap();
            let exr = c.dir.join("out/x.exr");
            let _ = std::fs::remove_file(&exr);
            let r = Command::new(env!("CARGO_BIN_EXE_anisophong"))
                .arg("render")
                .arg(c.dir.join("s.toml"))
                .args([
                    "--width",
                    "24",
                    "--height",
                    "16",
                    "--mode",
                    "aniso",
                    "--samples",
                    "4",
                ])
                .arg("--exr")
                .arg(&exr)
                .output()
                .unwrap();
            let stderr = String::from_utf8_lossy(&r.stderr);
            let errors = stderr.lines().filter(|l| l.starts_with("error")).count();
            runs += 1;
            match r.status.code() {
                Some(0) => {
                    rendered += 1;
                    let img = image::open(&exr).unwrap().into_rgba32f();
                    assert!(
                        img.pixels().all(|p| p.0.iter().all(|c| c.is_finite())),
                        "{file} damaged: a non-finite pixel with exit 0"
                    );
                }
                Some(1) => assert_eq!(errors, 1, "{file} damaged: {stderr}"),
                other => panic!("{file} damaged: exit {other:?}: {stderr}"),
            }
            assert!(!stderr.contains("panicked"), "{file}: {stderr}");
        }
    }
    assert_eq!(runs, 63);
    println!("{rendered} of {runs} damaged files rendered, the others refused in one sentence");
}

#[test]
fn bad_output_transforms_are_usage_errors() {
    let c = Case::new("tonemap");
    let scene = c.scene_with("s.toml", "shininess = 200.0", "shininess = 200.0");
    c.expect_usage_error(
        &scene,
        &["--tonemap", "filmic"],
        &["unknown tonemap 'filmic'", "pbr-neutral"],
    );
    c.expect_usage_error(&scene, &["--exposure", "100"], &["--exposure", "+-64"]);
    c.expect_usage_error(&scene, &["--exposure", "NaN"], &["--exposure"]);
}

#[test]
fn the_output_transform_changes_the_png_and_not_the_exr() {
    let c = Case::new("tonemap-good");
    let scene = c.scene_with("s.toml", "shininess = 200.0", "shininess = 200.0");
    let run = |name: &str, extra: &[&str]| {
        let out = c.dir.join("out");
        let status = Command::new(env!("CARGO_BIN_EXE_anisophong"))
            .arg("render")
            .arg(&scene)
            .args(["--width", "48", "--height", "48", "--mode", "phong"])
            .arg("--out")
            .arg(out.join(format!("{name}.png")))
            .arg("--exr")
            .arg(out.join(format!("{name}.exr")))
            .args(extra)
            .status()
            .unwrap();
        assert!(status.success());
        let png = image::open(out.join(format!("{name}.png")))
            .unwrap()
            .to_rgb8();
        let exr = std::fs::read(out.join(format!("{name}.exr"))).unwrap();
        (png, exr)
    };
    let (plain, plain_exr) = run("plain", &[]);
    let (zero, _) = run("zero", &["--tonemap", "none", "--exposure", "0"]);
    assert_eq!(plain, zero, "EV 0 without a curve is the PNG as before");
    for (name, extra) in [
        ("aces", &["--tonemap", "aces"][..]),
        ("agx", &["--tonemap", "agx", "--exposure", "-1.5"][..]),
        (
            "neutral",
            &["--tonemap", "pbr-neutral", "--exposure", "2"][..],
        ),
    ] {
        let (png, exr) = run(name, extra);
        assert_eq!(
            exr, plain_exr,
            "{name}: the EXR is linear radiance, untouched"
        );
        let differ = png
            .pixels()
            .zip(plain.pixels())
            .filter(|(a, b)| a != b)
            .count();
        assert!(differ > 100, "{name}: {differ} pixels differ");
    }
}
