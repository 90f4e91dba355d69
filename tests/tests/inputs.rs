//! Issue 38's loader cases (the inputs users really bring): a texture on faces some of which
//! have no texture coordinates, a material file that is missing, MTL comments as the format
//! writes them, a 30 MiB line, and the documented 16384 x 16384 texture. No GPU.
use std::path::{Path, PathBuf};

use anisophong::scene::texture::{Texture, MAX_TEXTURE_SIDE};
use anisophong::Scene;
use anisophong_tests::TWO_QUADS_VERTICES;

fn folder(name: &str, files: &[(&str, &[u8])]) -> PathBuf {
    let d = std::env::temp_dir().join(format!("anisophong-inputs-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    for (f, bytes) in files {
        std::fs::write(d.join(f), bytes).unwrap();
    }
    d
}

const CHECKER: &[u8] = include_bytes!("../../samples/models/checker.png");

fn scene(mesh: &str, material: &str) -> String {
    anisophong_tests::one_mesh_scene((32, 32), mesh, material)
}

const MATERIAL: &str = "[objects.material]
ka = [0.1, 0.1, 0.1]
kd = [0.5, 0.5, 0.5]
ks = [0.2, 0.2, 0.2]
shininess = 20.0
";

fn parse(dir: &Path, text: &str) -> anisophong::Result<Scene> {
    Scene::parse(text, &dir.join("s.toml"), dir)
}

/// The refusal of a scene that must be refused (an accepted one is not printed: its Debug
/// holds every texel).
#[track_caller]
fn refused(r: anisophong::Result<Scene>) -> String {
    match r {
        Ok(_) => panic!("the scene was accepted"),
        Err(e) => e.to_string(),
    }
}

/// Two quads, the first with texture coordinates, the second's faces without (`f v//vn`), in
/// groups `GROUP_A` and `GROUP_B`, the second's material `MTL_B`.
fn two_quads(group_b: &str, mtl_b: &str) -> String {
    format!(
        "mtllib m.mtl
{TWO_QUADS_VERTICES}vt 0 0
vt 1 0
vt 1 1
vt 0 1
vn 0 0 1
g a
usemtl tex
f 1/1/1 2/2/1 3/3/1 4/4/1
{group_b}
usemtl {mtl_b}
f 5//1 6//1 7//1 8//1
"
    )
}

const MTL: &str = "newmtl tex
Ka 0.1 0.1 0.1
Kd 0.8 0.8 0.8
Ks 0 0 0
Ns 10
map_Kd checker.png
newmtl plain
Ka 0.1 0.1 0.1
Kd 0.8 0.1 0.1
Ks 0 0 0
Ns 10
";

/// A folder `name` with `two_quads(group_b, mtl_b)` as q.obj, MTL and the checker texture.
fn quads_folder(name: &str, group_b: &str, mtl_b: &str) -> PathBuf {
    let obj = two_quads(group_b, mtl_b);
    folder(
        name,
        &[
            ("q.obj", obj.as_bytes()),
            ("m.mtl", MTL.as_bytes()),
            ("checker.png", CHECKER),
        ],
    )
}

#[test]
fn a_texture_on_faces_without_texture_coordinates_is_refused_when_other_faces_have_them() {
    // The textured material on the second group too, whose faces have no vt: tobj would have
    // given them the first group's last coordinates (the file has vt lines), and the texture
    // was accepted.
    let d = quads_folder("vt", "g b", "tex");
    let e = refused(parse(&d, &scene("q.obj", "")));
    assert!(
        e.contains("q.obj") && e.contains("'b'") && e.contains("no texture coordinates"),
        "{e}"
    );
    // One group mixing faces with and without them: refused, counting them.
    let d2 = quads_folder("vt-mixed", "", "tex");
    let e = refused(parse(&d2, &scene("q.obj", "")));
    assert!(
        e.contains("2 of its 4 triangles have no texture coordinates"),
        "{e}"
    );
    // The untextured material there: accepted, each group as it is.
    let d3 = quads_folder("vt-plain", "g b", "plain");
    let s = parse(&d3, &scene("q.obj", "")).unwrap_or_else(|e| panic!("{e}"));
    assert!(s.objects[0].texture.is_some() && !s.objects[0].mesh.texcoords.is_empty());
    assert!(s.objects[1].texture.is_none() && s.objects[1].mesh.texcoords.is_empty());
    // A scene's texture over faces of which some lack coordinates: refused too.
    let plain = two_quads("", "plain").replace("mtllib m.mtl\n", "");
    let d4 = folder(
        "vt-scene",
        &[("q.obj", plain.as_bytes()), ("checker.png", CHECKER)],
    );
    let text = scene("q.obj", &format!("{MATERIAL}texture = \"checker.png\"\n"));
    let e = refused(parse(&d4, &text));
    assert!(
        e.contains("material.texture") && e.contains("no texture coordinates"),
        "{e}"
    );
    // Faces without vn in a file with vn: their normals are the faces' (computed), not the
    // previous corner's, which tobj would have repeated.
    let tilted = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvn 1 0 0\nf 1//1 2//1 3//1\nf 2 4 3\n";
    let m = anisophong::scene::mesh::Mesh::parse_obj(tilted, Path::new("n.obj")).unwrap();
    assert!(
        m.normals.iter().all(|n| (n.z - 1.0).abs() < 1e-12),
        "{:?}",
        m.normals
    );
    for d in [d, d2, d3, d4] {
        let _ = std::fs::remove_dir_all(&d);
    }
}

#[test]
fn a_missing_material_file_is_a_note_where_the_scene_gives_the_material() {
    let obj = "mtllib gone.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl red\nf 1 2 3\n";
    let d = folder("nomtl", &[("t.obj", obj.as_bytes())]);
    let s = parse(&d, &scene("t.obj", MATERIAL)).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.objects[0].material.shininess, 20.0);
    assert!(
        s.notes
            .iter()
            .any(|n| n.contains("t.obj") && n.contains("gone.mtl") && n.contains("missing")),
        "{:?}",
        s.notes
    );
    // Without the scene's material: refused, naming the key and the missing file.
    let e = refused(parse(&d, &scene("t.obj", "")));
    assert!(
        e.contains("objects[0].material.ka") && e.contains("gone.mtl") && e.contains("missing"),
        "{e}"
    );
    // A material file that is there but cannot be read is still refused in its own words.
    std::fs::create_dir(d.join("gone.mtl")).unwrap();
    let e = refused(parse(&d, &scene("t.obj", MATERIAL)));
    assert!(e.contains("gone.mtl") && e.contains("folder"), "{e}");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn mtl_comments_are_comments_and_no_line_is_echoed_whole() {
    let obj = "mtllib c.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl c\nf 1 2 3\n";
    let long = "x".repeat(30 << 20);
    let mtl = format!(
        "#a comment without a space\nnewmtl c\nKa 0 0 0\nKd 0.5 0.5 0.5\nKs 0 0 0\nNs 5\n\
         #another\n{long} 1\n"
    );
    let d = folder(
        "mtl-hash",
        &[("t.obj", obj.as_bytes()), ("c.mtl", mtl.as_bytes())],
    );
    let s = parse(&d, &scene("t.obj", "")).unwrap_or_else(|e| panic!("{e}"));
    let notes = s.notes.join("\n");
    assert!(
        !notes.contains("comment") && !notes.contains("#another"),
        "{}",
        notes.replace(&"x".repeat(100), "")
    );
    // The 30 MiB term is named, cut to 200 characters.
    assert!(
        notes.contains("more characters") && notes.len() < 600,
        "{} bytes",
        notes.len()
    );
    // A 30 MiB word in an OBJ line and a scene's key: the same.
    let bad_obj = format!("v 0 0 {long}\n");
    let e = anisophong::scene::mesh::Mesh::parse_obj(&bad_obj, Path::new("w.obj"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("w.obj:1:") && e.len() < 400, "{} bytes", e.len());
    let e = refused(parse(&d, &format!("{long} = 1\n")));
    assert!(e.contains("s.toml") && e.len() < 600, "{} bytes", e.len());
    let _ = std::fs::remove_dir_all(&d);
}

/// A `width` x `height` RGB PNG (8 bits a channel, quickly compressed).
fn rgb_png(width: u32, height: u32) -> Vec<u8> {
    use image::ImageEncoder;
    let pixels: Vec<u8> = (0..3 * width as usize * height as usize)
        .map(|i| (i / 3 % 251) as u8)
        .collect();
    let mut out = Vec::new();
    image::codecs::png::PngEncoder::new_with_quality(
        &mut out,
        image::codecs::png::CompressionType::Fast,
        image::codecs::png::FilterType::NoFilter,
    )
    .write_image(&pixels, width, height, image::ExtendedColorType::Rgb8)
    .unwrap();
    out
}

#[test]
fn the_documented_largest_texture_decodes_and_one_texel_more_is_refused_in_one_sentence() {
    // 16384 x 16384 RGB (768 MiB decoded): the image crate's default limit (512 MiB) refused it.
    let side = MAX_TEXTURE_SIDE;
    let t = Texture::decode(&rgb_png(side, side), "big.png").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!((t.width(), t.height(), t.levels.len()), (side, side, 15));
    assert_eq!(t.levels[0].texels[300], [49, 49, 49, 255]);
    drop(t);
    let e = Texture::decode(&rgb_png(side + 1, 1), "wide.png")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("wide.png") && e.contains("16385 x 1") && e.contains("1 to 16384"),
        "{e}"
    );
}
