//! The scene parser and the OBJ path driven by proptest, with arbitrary bytes and arbitrary
//! structured inputs, for a bounded number of cases: never a panic, and every rejection a
//! sentence that names the file.
use std::path::Path;

use anisophong::scene::mesh::Mesh;
use anisophong::Scene;
use proptest::prelude::*;

fn config() -> ProptestConfig {
    ProptestConfig {
        cases: std::env::var("FUZZ_CASES")
            .ok()
            .and_then(|c| c.parse().ok())
            .unwrap_or(400),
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

/// The glTF loader (issue 38): the shipped BoxTextured.gltf with some of its numbers (indices,
/// counts, offsets, lengths) replaced by values near and far out of range, keys dropped or
/// arrays emptied; and arbitrary bytes behind a GLB header. Never a panic, and never one that
/// the loader's net (`scene::input::guard`) had to catch: every refusal is one sentence of
/// the loader's own checks, naming the file. (It calls the loader directly: feature `internals`,
/// which `make test` turns on.)
#[cfg(feature = "internals")]
mod gltf_fuzz {
    use super::*;
    use anisophong::scene::gltf_file;
    use serde_json::Value;

    const BOX: &str = include_str!("../../samples/models/BoxTextured.gltf");

    /// Every place in `v` where a mutation may go: paths to numbers, arrays and objects.
    fn places(v: &Value, path: &mut Vec<PathStep>, out: &mut Vec<Vec<PathStep>>) {
        match v {
            Value::Number(_) => out.push(path.clone()),
            Value::Array(a) => {
                out.push(path.clone());
                // The long numeric arrays (matrices, min/max) are not walked into one by one.
                for (i, x) in a.iter().enumerate().take(4) {
                    path.push(PathStep::Index(i));
                    places(x, path, out);
                    path.pop();
                }
            }
            Value::Object(o) => {
                out.push(path.clone());
                for (k, x) in o {
                    // The data URIs are long strings: not mutated here (base64 has its test).
                    path.push(PathStep::Key(k.clone()));
                    places(x, path, out);
                    path.pop();
                }
            }
            _ => {}
        }
    }

    #[derive(Clone, Debug)]
    enum PathStep {
        Key(String),
        Index(usize),
    }

    fn at<'a>(v: &'a mut Value, path: &[PathStep]) -> Option<&'a mut Value> {
        path.iter().try_fold(v, |v, step| match step {
            PathStep::Key(k) => v.get_mut(k),
            PathStep::Index(i) => v.get_mut(*i),
        })
    }

    #[derive(Clone, Debug)]
    enum Mutation {
        /// A number replaced by this one.
        Number(i64),
        /// An array emptied, an object's first key removed.
        Empty,
        /// An array given a copy of its first element (a child listed twice).
        Duplicate,
    }

    fn mutation() -> impl Strategy<Value = Mutation> {
        prop_oneof![
            prop_oneof![
                -2i64..40,
                Just(255i64),
                Just(65_535),
                Just(u32::MAX as i64),
                Just(i64::MAX),
                Just(1 << 40),
            ]
            .prop_map(Mutation::Number),
            Just(Mutation::Empty),
            Just(Mutation::Duplicate),
        ]
    }

    fn mutate(v: &mut Value, m: &Mutation) {
        match (v, m) {
            (Value::Number(n), Mutation::Number(x)) => *n = (*x).into(),
            (Value::Array(a), Mutation::Empty) => a.clear(),
            (Value::Array(a), Mutation::Duplicate) => {
                if let Some(first) = a.first().cloned() {
                    a.push(first);
                }
            }
            (Value::Object(o), Mutation::Empty) => {
                if let Some(k) = o.keys().next().cloned() {
                    o.remove(&k);
                }
            }
            (v, Mutation::Number(x)) => *v = (*x).into(),
            _ => {}
        }
    }

    fn load(bytes: &[u8]) -> anisophong::Result<usize> {
        let no_file = |p: &Path| -> anisophong::Result<Vec<u8>> {
            Err(anisophong::EngineError::Scene(format!(
                "{}: not here",
                p.display()
            )))
        };
        let no_texture =
            |p: &Path| -> anisophong::Result<std::sync::Arc<anisophong::scene::texture::Texture>> {
                Err(anisophong::EngineError::Scene(format!(
                    "{}: not here",
                    p.display()
                )))
            };
        gltf_file::parse(bytes, Path::new("fuzz.gltf"), &no_file, &no_texture)
            .map(|f| f.parts.len())
    }

    fn check(result: anisophong::Result<usize>) {
        if let Err(e) = result {
            let msg = e.to_string();
            assert!(
                !msg.contains("failed on this file"),
                "a panic inside a dependency, caught by the net: {msg}"
            );
            check_message(&e, "fuzz.gltf");
        }
    }

    proptest! {
        #![proptest_config(config())]

        #[test]
        fn mutated_gltf_files_never_panic(
            picks in prop::collection::vec((any::<prop::sample::Index>(), mutation()), 1..4)
        ) {
            let mut doc: Value = serde_json::from_str(BOX).unwrap();
            let mut all = Vec::new();
            places(&doc, &mut Vec::new(), &mut all);
            for (pick, m) in &picks {
                let path = pick.get(&all).clone();
                if let Some(v) = at(&mut doc, &path) {
                    mutate(v, m);
                }
            }
            check(load(serde_json::to_string(&doc).unwrap().as_bytes()));
        }

        #[test]
        fn glb_bytes_never_panic(
            body in prop::collection::vec(any::<u8>(), 0..200),
            length in prop_oneof![0u32..300, Just(u32::MAX)],
            json_length in prop_oneof![0u32..200, Just(u32::MAX)],
        ) {
            let mut bytes = b"glTF".to_vec();
            bytes.extend(2u32.to_le_bytes());
            bytes.extend(length.to_le_bytes());
            bytes.extend(json_length.to_le_bytes());
            bytes.extend(b"JSON");
            bytes.extend(&body);
            check(load(&bytes));
        }
    }

    /// The cases of issue 38's audit, each its own sentence.
    #[test]
    fn the_audits_gltf_cases_are_sentences_of_their_own() {
        let with = |f: &dyn Fn(&mut Value)| {
            let mut doc: Value = serde_json::from_str(BOX).unwrap();
            f(&mut doc);
            load(serde_json::to_string(&doc).unwrap().as_bytes())
                .unwrap_err()
                .to_string()
        };
        let attributes = |d: &mut Value| d["meshes"][0]["primitives"][0]["attributes"].clone();
        // POSITION naming an accessor that does not exist: gltf-json's own check indexed it.
        let e = with(&|d| d["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = 99.into());
        assert!(
            e.contains("POSITION names accessor 99") && e.contains("4 accessor"),
            "{e}"
        );
        for key in ["NORMAL", "TEXCOORD_0"] {
            let e = with(&|d| {
                let mut a = attributes(d);
                a[key] = 99.into();
                d["meshes"][0]["primitives"][0]["attributes"] = a;
            });
            assert!(e.contains(&format!("{key} names accessor 99")), "{e}");
        }
        let e = with(&|d| d["meshes"][0]["primitives"][0]["indices"] = 7.into());
        assert!(e.contains("indices names accessor 7"), "{e}");
        let e = with(&|d| {
            d["meshes"][0]["primitives"][0]["targets"] = serde_json::json!([{"POSITION": 12}])
        });
        assert!(
            e.contains("morph target 0's POSITION names accessor 12"),
            "{e}"
        );
        // A node with two parents: said as such, not as a node that is its own ancestor.
        let e = with(&|d| d["nodes"][1]["children"] = serde_json::json!([2]));
        assert!(
            e.contains("node 2 is a child of both node 0 and node 1"),
            "{e}"
        );
        let e = with(&|d| d["nodes"][0]["children"] = serde_json::json!([2, 2]));
        assert!(
            e.contains("node 2 is listed twice among node 0's children"),
            "{e}"
        );
        let e = with(&|d| d["nodes"][2]["children"] = serde_json::json!([0]));
        assert!(e.contains("is its own ancestor"), "{e}");
        let e = with(&|d| d["scenes"][0]["nodes"] = serde_json::json!([0, 2]));
        assert!(
            e.contains("node 2 is a root of scene 0 and a child of node 0"),
            "{e}"
        );
        // An accessor count whose byte span wraps usize.
        let e = with(&|d| d["accessors"][2]["count"] = (u64::MAX / 8).into());
        assert!(e.contains("accessor 2"), "{e}");
        // A name of 30 MiB is not echoed whole.
        let long = "m".repeat(30 << 20);
        let mut doc: Value = serde_json::from_str(BOX).unwrap();
        doc["meshes"][0]["name"] = long.clone().into();
        doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = 2.into();
        doc["extensionsUsed"] = serde_json::json!([long]);
        let no_file = |_: &Path| -> anisophong::Result<Vec<u8>> { unreachable!() };
        let no_texture = |_: &Path| -> anisophong::Result<
            std::sync::Arc<anisophong::scene::texture::Texture>,
        > { unreachable!() };
        let f = gltf_file::parse(
            serde_json::to_string(&doc).unwrap().as_bytes(),
            Path::new("long.gltf"),
            &no_file,
            &no_texture,
        )
        .unwrap();
        assert!(
            f.notes.iter().all(|n| n.len() < 400),
            "{:?}",
            f.notes.iter().map(|n| n.len()).collect::<Vec<_>>()
        );
        assert!(f.parts.iter().all(|p| p.name.len() < 400));
    }
}
