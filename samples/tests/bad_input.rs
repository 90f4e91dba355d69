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
    /// failure with every needle in the one-line message, and an empty out/.
    fn expect_error(&self, scene: &Path, extra: &[&str], env: &[(&str, &str)], needles: &[&str]) {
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
        assert!(
            !result.status.success(),
            "expected failure; stderr: {stderr}"
        );
        assert_eq!(lines.len(), 1, "expected one error line, got: {stderr}");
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
        &["a.toml", "lights[0].falloff", "point lights"],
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
    c.expect_error(
        &p,
        &["--mode", "aniso", "--samples", "65"],
        &[],
        &["--samples 65", "1 to 64"],
    );
    c.expect_error(&p, &["--mode", "fancy"], &[], &["unknown mode 'fancy'"]);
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
        c.expect_error(&p, args, &[], needles);
    }
    c.expect_error(&p, &["--width", "0"], &[], &["--width 0"]);
    // --adaptive chooses how --samples auto picks K: without auto, or unknown, refused.
    c.expect_error(
        &p,
        &["--mode", "aniso", "--adaptive", "two-stage"],
        &[],
        &["--adaptive two-stage", "--samples auto"],
    );
    c.expect_error(
        &p,
        &[
            "--mode",
            "aniso",
            "--samples",
            "auto",
            "--adaptive",
            "bogus",
        ],
        &[],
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
