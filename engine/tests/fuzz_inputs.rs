//! The scene parser and the OBJ path driven by proptest, with arbitrary bytes and arbitrary
//! structured inputs, for a bounded number of cases: never a panic, and every rejection a
//! sentence that names the file.
use std::path::Path;

use anisophong::scene::mesh::Mesh;
use anisophong::Scene;
use proptest::prelude::*;

fn config() -> ProptestConfig {
    ProptestConfig {
        cases: 400,
        max_shrink_iters: 200,
        ..ProptestConfig::default()
    }
}

fn number() -> impl Strategy<Value = String> {
    prop_oneof![
        (-1e6f64..1e6).prop_map(|x| format!("{x:.4}")),
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("-inf".to_string()),
        Just("0.0".to_string()),
        Just("1e308".to_string()),
        Just("-1e-320".to_string()),
        Just("\"text\"".to_string()),
        Just("180.0".to_string()),
    ]
}

fn vec3() -> impl Strategy<Value = String> {
    prop_oneof![
        (number(), number(), number()).prop_map(|(a, b, c)| format!("[{a}, {b}, {c}]")),
        (number(), number()).prop_map(|(a, b)| format!("[{a}, {b}]")),
        Just("[]".to_string()),
    ]
}

fn mesh_name() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("builtin:sphere".to_string()),
        Just("builtin:torus".to_string()),
        Just("builtin:wavy-plane".to_string()),
        Just("builtin:cube".to_string()),
        Just("builtin:nothing".to_string()),
        Just("missing.obj".to_string()),
        Just("".to_string()),
    ]
}

fn structured_scene() -> impl Strategy<Value = String> {
    (
        (vec3(), vec3(), vec3(), number(), number(), number()),
        (vec3(), vec3(), vec3(), prop_oneof![Just("directional"), Just("point"), Just("spot")]),
        (mesh_name(), prop_oneof![Just(None), (0u32..5000).prop_map(Some)], number(), vec3()),
        (vec3(), vec3(), number(), prop_oneof![Just(""), Just("zoom = 1\n"), Just("[[objects]]\n")]),
    )
        .prop_map(|((eye, target, up, fov, near, far), (amb, dir, inten, kind), (mesh, seg, scale, ka), (kd, ks, n, extra))| {
            let params = seg.map_or(String::new(), |s| format!("params = {{ segments = {s} }}\n"));
            format!(
                "[camera]\neye = {eye}\ntarget = {target}\nup = {up}\nfov_y_deg = {fov}\nnear = {near}\nfar = {far}\n\
                 [ambient]\nintensity = {amb}\n[[lights]]\ntype = \"{kind}\"\ndirection = {dir}\nintensity = {inten}\n\
                 [[objects]]\nmesh = \"{mesh}\"\n{params}scale = {scale}\n[objects.material]\nka = {ka}\nkd = {kd}\nks = {ks}\nshininess = {n}\n{extra}"
            )
        })
}

fn obj_line() -> impl Strategy<Value = String> {
    prop_oneof![
        (number(), number(), number()).prop_map(|(a, b, c)| format!("v {a} {b} {c}")),
        (number(), number(), number()).prop_map(|(a, b, c)| format!("vn {a} {b} {c}")),
        prop::collection::vec(-12i64..12, 0..6).prop_map(|ix| format!(
            "f {}",
            ix.iter()
                .map(|i| i.to_string())
                .collect::<Vec<_>>()
                .join(" ")
        )),
        (-12i64..12, -12i64..12, -12i64..12)
            .prop_map(|(a, b, c)| format!("f {a}//{b} {b}//{c} {c}//{a}")),
        Just("f 1 2 99999999999999999999".to_string()),
        Just("o thing".to_string()),
        Just("# comment".to_string()),
        Just("mtllib nothing.mtl".to_string()),
    ]
}

fn check_message(e: &anisophong::EngineError, file: &str) {
    let msg = e.to_string();
    assert!(msg.contains(file), "message does not name {file}: {msg}");
    assert!(!msg.contains('\n'), "message is not one line: {msg}");
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn scene_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..600)) {
        let text = String::from_utf8_lossy(&bytes);
        if let Err(e) = Scene::parse(&text, Path::new("fuzz.toml"), Path::new("/nonexistent")) {
            check_message(&e, "fuzz.toml");
        }
    }

    #[test]
    fn structured_scenes_are_accepted_or_rejected_clearly(text in structured_scene()) {
        match Scene::parse(&text, Path::new("fuzz.toml"), Path::new("/nonexistent")) {
            Ok(s) => {
                prop_assert!(s.camera.fov_y_deg > 0.0 && s.camera.fov_y_deg < 180.0);
                prop_assert!(s.objects.iter().all(|o| o.material.shininess >= 0.0 && o.mesh.triangle_count() > 0));
            }
            Err(e) => {
                let msg = e.to_string();
                prop_assert!(msg.contains("fuzz.toml") || msg.contains("missing.obj"), "{}", msg);
            }
        }
    }

    #[test]
    fn obj_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..600)) {
        let text = String::from_utf8_lossy(&bytes);
        if let Err(e) = Mesh::parse_obj(&text, Path::new("fuzz.obj")) {
            check_message(&e, "fuzz.obj");
        }
    }

    #[test]
    fn structured_obj_is_accepted_or_rejected_clearly(lines in prop::collection::vec(obj_line(), 0..24)) {
        let text = lines.join("\n");
        match Mesh::parse_obj(&text, Path::new("fuzz.obj")) {
            Ok(m) => {
                prop_assert!(m.triangle_count() > 0);
                prop_assert!(m.positions.iter().all(|p| p.is_finite()));
                prop_assert!(m.normals.iter().all(|n| n.is_finite() && (n.length() - 1.0).abs() < 1e-6));
                let nv = m.positions.len() as u32;
                prop_assert!(m.indices.iter().flatten().all(|&i| i < nv));
            }
            Err(e) => check_message(&e, "fuzz.obj"),
        }
    }
}

/// Regression seeds: inputs that once broke, or that each guard exists for.
#[test]
fn regression_seeds() {
    for (text, needle) in [
        (
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99999999999999999999\n",
            "fuzz.obj:4:",
        ),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -4\n", "out of range"),
        ("v 0 0 0\nv 1 0 0\nf 1 2\n", "at least 3"),
        ("v 1e400 0 0\n", "non-finite"),
    ] {
        let e = Mesh::parse_obj(text, Path::new("fuzz.obj"))
            .unwrap_err()
            .to_string();
        assert!(e.contains(needle), "{e}");
    }
    let big = "[camera]\neye = [0.0, 1.0, 3.0]\ntarget = [0.0, 0.0, 0.0]\nup = [0.0, 1.0, 0.0]\nfov_y_deg = 45.0\n\
               [[objects]]\nmesh = \"builtin:wavy-plane\"\nparams = { segments = 100000 }\n\
               [objects.material]\nka = [0.1, 0.1, 0.1]\nkd = [0.1, 0.1, 0.1]\nks = [0.1, 0.1, 0.1]\nshininess = 1.0\n";
    let e = Scene::parse(big, Path::new("fuzz.toml"), Path::new("."))
        .unwrap_err()
        .to_string();
    assert!(e.contains("params.segments"), "{e}");
    // Zero-length normals in the file: a warning, and normals recomputed from the faces.
    let m = Mesh::parse_obj(
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 0\nf 1//1 2//1 3//1\n",
        Path::new("z.obj"),
    )
    .unwrap();
    assert!(m.normals.iter().all(|n| (n.z.abs() - 1.0).abs() < 1e-12));
}
