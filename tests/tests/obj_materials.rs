//! OBJ materials and groups (issue 27, item 2): `o` / `g` groups become objects of their own,
//! each with the material its `usemtl` names in the file's `mtllib` (Ka, Kd, Ks, Ns; the
//! other terms named in the scene's notes); a scene's `[objects.material]` overrides the
//! file's terms and is needed only where the file gives none; a missing or bad MTL file is
//! one sentence naming it. A two-group file renders, validation on.
use std::path::{Path, PathBuf};

use anisophong::{Mode, Scene, ShadingOptions};
use anisophong_tests::{Harness, TWO_QUADS_VERTICES};
use glam::DVec3;

/// Two quads, each its own group with its own material.
fn two_groups() -> String {
    format!(
        "mtllib two.mtl
{TWO_QUADS_VERTICES}g left
usemtl red
f 1 2 3 4
g right
usemtl shiny
f 5 6 7 8
"
    )
}

const TWO_MTL: &str = "newmtl red
Ka 0.1 0 0
Kd 0.8 0.1 0.1
Ks 0 0 0
Ns 10
d 1.0
illum 2
newmtl shiny
Ka 0 0 0.1
Kd 0.1 0.1 0.7
Ks 0.5 0.5 0.5
Ns 200
map_Ks shine.png
";

fn scene_text(material: &str) -> String {
    anisophong_tests::one_mesh_scene((64, 48), "two.obj", material)
}

/// A folder `name` with the two-group OBJ and its MTL.
fn two_group_folder(name: &str) -> PathBuf {
    folder(name, &[("two.obj", &two_groups()), ("two.mtl", TWO_MTL)])
}

fn folder(name: &str, files: &[(&str, &str)]) -> PathBuf {
    let d = std::env::temp_dir().join(format!("anisophong-obj-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    for (f, text) in files {
        std::fs::write(d.join(f), text).unwrap();
    }
    d
}

fn parse(dir: &Path, text: &str) -> anisophong::Result<Scene> {
    Scene::parse(text, &dir.join("s.toml"), dir)
}

#[test]
fn groups_are_objects_with_their_files_materials() {
    let d = two_group_folder("groups");
    let s = parse(&d, &scene_text("")).unwrap_or_else(|e| panic!("{e}"));
    let names: Vec<&str> = s.objects.iter().map(|o| o.name.as_str()).collect();
    assert_eq!(names, ["two.obj:left", "two.obj:right"]);
    let (red, shiny) = (&s.objects[0].material, &s.objects[1].material);
    assert!((red.kd - DVec3::new(0.8, 0.1, 0.1)).length() < 1e-6);
    assert!((red.ka - DVec3::new(0.1, 0.0, 0.0)).length() < 1e-6);
    assert_eq!((red.ks, red.shininess), (DVec3::ZERO, 10.0));
    assert!((shiny.ks - DVec3::splat(0.5)).length() < 1e-6 && shiny.shininess == 200.0);
    assert_eq!(s.objects[0].mesh.triangle_count(), 2);
    assert_eq!(s.objects[1].mesh.triangle_count(), 2);
    // What the engine does not shade with is said, per material.
    assert_eq!(s.notes.len(), 2, "{:?}", s.notes);
    assert!(
        s.notes[0].contains("'red'") && s.notes[0].contains("d, illum"),
        "{:?}",
        s.notes
    );
    assert!(s.notes[1].contains("map_Ks"), "{:?}", s.notes);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn the_scenes_material_overrides_the_files_terms() {
    let d = two_group_folder("override");
    let text = scene_text("[objects.material]\nkd = [0.2, 0.3, 0.4]\ndouble_sided = false\n");
    let s = parse(&d, &text).unwrap_or_else(|e| panic!("{e}"));
    for o in &s.objects {
        assert_eq!(o.material.kd, DVec3::new(0.2, 0.3, 0.4));
        assert!(!o.material.double_sided);
    }
    // The other terms stay the file's.
    assert_eq!(s.objects[1].material.shininess, 200.0);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_material_is_needed_where_the_file_gives_none_and_a_bad_mtl_is_one_sentence() {
    let plain = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    let d = folder("missing", &[("two.obj", plain)]);
    let e = parse(&d, &scene_text("")).unwrap_err().to_string();
    assert!(
        e.contains("objects[0].material.ka") && e.contains("no material"),
        "{e}"
    );
    // A term the file's material lacks, and the scene does not give.
    let d2 = folder(
        "partial",
        &[
            ("two.obj", &*two_groups()),
            ("two.mtl", &TWO_MTL.replace("Ns 10\n", "")),
        ],
    );
    let e = parse(&d2, &scene_text("")).unwrap_err().to_string();
    assert!(
        e.contains("objects[0].material.shininess") && e.contains("'red'"),
        "{e}"
    );
    // The MTL file missing: its path, in one sentence.
    let d3 = folder("nomtl", &[("two.obj", &*two_groups())]);
    let e = parse(&d3, &scene_text("")).unwrap_err().to_string();
    assert!(e.contains("two.mtl") && e.lines().count() == 1, "{e}");
    // A term that is not a finite number.
    let d4 = folder(
        "nan",
        &[
            ("two.obj", &*two_groups()),
            (
                "two.mtl",
                &TWO_MTL.replace("Kd 0.8 0.1 0.1", "Kd nan 0.1 0.1"),
            ),
        ],
    );
    let e = parse(&d4, &scene_text("")).unwrap_err().to_string();
    assert!(e.contains("'red'") && e.contains("Kd"), "{e}");
    for d in [d, d2, d3, d4] {
        let _ = std::fs::remove_dir_all(&d);
    }
}

#[test]
fn a_two_group_file_renders_each_part_in_its_colour() {
    let d = two_group_folder("render");
    let s = parse(&d, &scene_text("")).unwrap_or_else(|e| panic!("{e}"));
    let h = Harness::new();
    let (frame, _, _) = h.render(&s, &ShadingOptions::new(Mode::Phong), (64, 48));
    // The left quad red, the right one blue: compare the two halves' mean colour.
    let (mut left, mut right) = ([0.0f64; 3], [0.0f64; 3]);
    for y in 0..48 {
        for x in 0..64 {
            let p = frame.radiance[y * 64 + x];
            let side = if x < 32 { &mut left } else { &mut right };
            for c in 0..3 {
                side[c] += p[c] as f64;
            }
        }
    }
    assert!(left[0] > 2.0 * left[2], "left {left:?}");
    assert!(right[2] > 2.0 * right[0], "right {right:?}");
    let _ = std::fs::remove_dir_all(&d);
}

/// glTF 2.0 (issue 27, item 3): the shipped BoxTextured.gltf (a node matrix, a data-URI buffer)
/// loads as one object, its node's transform baked in (the cube stays a unit cube: the matrix
/// is a rotation), its material mapped (glTF's defaults, base colour 1, metallic 1, roughness
/// 1: kd = ka = 0, ks = 1, n = 0), its texture named in the notes; it renders, validation on.
#[test]
fn the_shipped_gltf_box_loads_with_its_node_transform_and_renders() {
    let d = anisophong_tests::models_dir();
    let text = scene_text("").replace("two.obj", "BoxTextured.gltf");
    let s = parse(&d, &text).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.objects.len(), 1);
    let o = &s.objects[0];
    assert_eq!(o.mesh.triangle_count(), 12);
    for p in &o.mesh.positions {
        assert!(p.abs().max_element() <= 0.5 + 1e-6, "{p}");
    }
    // The node matrix turns +z into -y: the normals follow the positions (each face's normal
    // points away from the cube's centre).
    for t in &o.mesh.indices {
        let [a, b, c] = t.map(|i| o.mesh.positions[i as usize]);
        let centre = (a + b + c) / 3.0;
        let face = (b - a).cross(c - a);
        assert!(face.dot(centre) > 0.0, "a face wound inwards");
        assert!(o.mesh.normals[t[0] as usize].dot(centre) > 0.0);
    }
    // glTF's defaults: base colour 1, metallic 1, roughness 1: a rough white metal.
    let m = &o.material;
    assert_eq!((m.kd, m.ka, m.ks), (DVec3::ZERO, DVec3::ZERO, DVec3::ONE));
    assert!(m.shininess.abs() < 1e-9);
    // Its base colour texture (the data-URI PNG) on its TEXCOORD_0, which every vertex has.
    let t = o.texture.as_ref().expect("the base colour texture");
    assert_eq!((t.width(), t.height()), (211, 211));
    assert_eq!(o.mesh.texcoords.len(), o.mesh.positions.len());
    assert!(s.notes.is_empty(), "{:?}", s.notes);
    let h = Harness::new();
    let (frame, _, _) = h.render(&s, &ShadingOptions::new(Mode::Phong), (64, 48));
    assert!(frame.radiance.iter().filter(|p| p[3] > 0.0).count() > 200);
}

/// A glTF whose accessor reaches past its buffer, whose buffer is shorter than it says, or
/// whose node is its own ancestor: one sentence naming the file, no panic and no endless walk. A mirror-smooth material (roughness 0) keeps a
/// finite exponent (the alpha floor).
#[test]
fn a_bad_gltf_is_one_sentence_and_roughness_0_is_finite() {
    let shipped =
        std::fs::read_to_string(anisophong_tests::models_dir().join("BoxTextured.gltf")).unwrap();
    // The position accessor's count beyond its view (24 -> 240).
    let far = shipped.replacen(
        "\"count\": 24,\n   \"max\": [\n    0.5",
        "\"count\": 240,\n   \"max\": [\n    0.5",
        1,
    );
    assert_ne!(far, shipped);
    // The buffer's byteLength beyond its data.
    let short = shipped.replacen("\"byteLength\": 840", "\"byteLength\": 8400", 1);
    let smooth = shipped.replacen(
        "\"pbrMetallicRoughness\": {",
        "\"pbrMetallicRoughness\": {\n    \"roughnessFactor\": 0.0,",
        1,
    );
    // A node made its own child: a cycle, not a tree.
    let cycle = shipped.replacen(
        "\"mesh\": 0\n  }",
        "\"mesh\": 0,\n   \"children\": [0]\n  }",
        1,
    );
    assert_ne!(cycle, shipped);
    let d = folder(
        "gltf",
        &[
            ("far.gltf", &far),
            ("short.gltf", &short),
            ("smooth.gltf", &smooth),
            ("cycle.gltf", &cycle),
        ],
    );
    for (file, needle) in [
        ("far.gltf", "accessor 2"),
        ("short.gltf", "byteLength"),
        ("cycle.gltf", "not a tree"),
    ] {
        let text = scene_text("").replace("two.obj", file);
        let e = parse(&d, &text).unwrap_err().to_string();
        assert!(
            e.contains(file) && e.contains(needle) && e.lines().count() == 1,
            "{e}"
        );
    }
    let s = parse(&d, &scene_text("").replace("two.obj", "smooth.gltf")).unwrap();
    let n = s.objects[0].material.shininess;
    assert!(n.is_finite() && n > 1000.0, "{n}");
    let _ = std::fs::remove_dir_all(&d);
}
