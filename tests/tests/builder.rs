//! The scene builder as a game builds its scenes (issue 42, item 6): a mesh file (OBJ or glTF)
//! keeps the file's materials and textures unless terms are given, an object takes a texture,
//! and a model whose file sits far off the origin is brought into view by the bounds and the
//! camera fit. Validation on throughout (the harness fails on any message).
use anisophong::glam::DVec3;
use anisophong::scene::{Material, ObjectDesc, SceneBuilder};
use anisophong::{Mode, ShadingOptions};
use anisophong_tests::{models_dir, Harness};

fn camera(b: SceneBuilder) -> SceneBuilder {
    b.size(96, 72)
        .camera([0.0, 2.5, 4.0], [0.0; 3], [0.0, 1.0, 0.0], 45.0)
        .directional([0.3, 1.0, 0.5], [1.0; 3])
}

#[test]
fn a_mesh_file_keeps_its_materials_unless_terms_are_given() {
    for file in ["checker-plane.obj", "checker-plane.gltf"] {
        let path = models_dir().join(file);
        // The file's own: the MTL's Kd 0.9 (glTF: base colour 0.9, metallic 0) and its
        // texture.
        let s = camera(SceneBuilder::new("own"))
            .object(ObjectDesc::file(&path))
            .build()
            .unwrap_or_else(|e| panic!("{file}: {e}"));
        let o = &s.objects[0];
        assert!(
            (o.material.kd - DVec3::splat(0.9)).length() < 1e-6,
            "{file}: {:?}",
            o.material
        );
        assert!(o.texture.is_some(), "{file}: the file's texture");
        // Terms given replace the file's; its texture stays.
        let given = Material::grey(0.3, 0.2, 20.0);
        let s = camera(SceneBuilder::new("given"))
            .object(ObjectDesc::file(&path).material(given))
            .build()
            .unwrap();
        let o = &s.objects[0];
        assert_eq!(
            (o.material.kd, o.material.shininess),
            (given.kd, 20.0),
            "{file}"
        );
        assert!(o.texture.is_some(), "{file}");
    }
    // An object's texture replaces the file's, and an OBJ without a material file gets the
    // refusal naming the key.
    let logo = std::env::temp_dir().join(format!("anisophong-builder-{}.png", std::process::id()));
    image::RgbImage::from_pixel(8, 8, image::Rgb([200, 40, 40]))
        .save(&logo)
        .unwrap();
    let s = camera(SceneBuilder::new("texture"))
        .object(ObjectDesc::file(models_dir().join("checker-plane.obj")).texture(&logo))
        .build()
        .unwrap();
    let t = s.objects[0].texture.as_ref().unwrap();
    assert_eq!(
        (t.width(), t.height()),
        (8, 8),
        "the object's texture, not the checker"
    );
    let _ = std::fs::remove_file(&logo);
    let e = camera(SceneBuilder::new("bare"))
        .object(ObjectDesc::file(models_dir().join("teapot.obj")))
        .build()
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("scene 'bare'") && e.contains("objects[0].material"),
        "{e}"
    );
}

#[test]
fn a_model_far_off_the_origin_is_framed_by_the_camera_fit() {
    let far = ObjectDesc::file(models_dir().join("teapot.obj"))
        .material(Material::grey(0.6, 0.4, 60.0))
        .translate([300.0, -40.0, 120.0]);
    let mut s = camera(SceneBuilder::new("far"))
        .object(far)
        .build()
        .unwrap();
    let (lo, hi) = s.bounds().expect("bounds");
    assert!(lo.x > 290.0 && hi.x < 310.0, "{lo:?} {hi:?}");
    let h = Harness::new();
    let phong = ShadingOptions::new(Mode::Phong);
    let (before, stats, _) = h.render(&s, &phong, (96, 72));
    let covered = |f: &anisophong::Frame| f.radiance.iter().filter(|p| p[3] > 0.0).count();
    assert_eq!(covered(&before), 0, "out of view: {stats:?}");
    s.fit_camera();
    assert!((s.camera.target - (lo + hi) * 0.5).length() < 1e-9);
    let (after, _, _) = h.render(&s, &phong, (96, 72));
    // The teapot fills a part of the frame (its box's sphere, conservatively, fits it) and is
    // not cut by the near or far plane or the image's edges: no covered pixel on the border.
    let n = covered(&after);
    assert!(n > 96 * 72 / 12, "{n} pixels covered");
    let border = (0..96u32)
        .flat_map(|x| [(x, 0u32), (x, 71)])
        .chain((0..72u32).flat_map(|y| [(0u32, y), (95, y)]))
        .filter(|&(x, y)| after.radiance[(y * 96 + x) as usize][3] > 0.0)
        .count();
    assert_eq!(border, 0, "{border} border pixels covered");
}

#[test]
fn a_box_of_one_point_is_framed_with_a_usable_frustum() {
    // FIT_POINT: radius 0 would put the eye on the target with near = far.
    let s = camera(SceneBuilder::new("point"))
        .object(ObjectDesc::builtin(
            "sphere",
            Default::default(),
            Material::grey(0.5, 0.5, 10.0),
        ))
        .build()
        .unwrap();
    let p = DVec3::new(1.0, 2.0, 3.0);
    let c = s.camera.fitted((p, p), 4.0 / 3.0);
    assert!(c.near > 0.0 && c.far > c.near && c.near.is_finite() && c.far.is_finite());
    assert!((c.eye - p).length() > 1e-4 && c.target == p, "{c:?}");
}
