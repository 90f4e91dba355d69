//! The foundation: Gouraud and Phong on the GPU agree with the f64 CPU reference, flat
//! shading is exact, and every shipped scene and builtin renders, all with validation on.
use anisophong::eval::reference;
use anisophong::scene::{builtin::BuiltinParams, Material, ObjectDesc, SceneBuilder};
use anisophong::{prepare, Mode, Scene, ShadingOptions};
use anisophong_tests::{
    count, interior_mask, max_diff, scene, scenes_dir, Harness, SPHERE_AND_TEAPOT,
};

fn check_against_reference(mode: Mode) {
    let h = Harness::new();
    let s = scene(SPHERE_AND_TEAPOT);
    let opts = ShadingOptions::new(mode);
    let (frame, stats, prepared) = h.render(&s, &opts, (160, 120));
    let r = reference::render(&prepared, &opts).unwrap();
    // Coverage: every pixel whose coverage differs lies on a silhouette (within 1 px of a
    // pixel whose reference coverage differs from its own).
    let interior = interior_mask(&r, 1);
    let (w, hgt) = (r.width as i32, r.height as i32);
    let mut bad_coverage = 0;
    for y in 0..hgt {
        for x in 0..w {
            let i = (y * w + x) as usize;
            let g = frame.radiance[i][3] > 0.0;
            let c = r.radiance[i][3] > 0.0;
            if g != c {
                let on_edge = (-1..=1).any(|dy: i32| {
                    (-1..=1).any(|dx: i32| {
                        let (xx, yy) = (x + dx, y + dy);
                        xx >= 0
                            && yy >= 0
                            && xx < w
                            && yy < hgt
                            && (r.radiance[(yy * w + xx) as usize][3] > 0.0) != c
                    })
                });
                if !on_edge {
                    bad_coverage += 1;
                }
            }
        }
    }
    assert_eq!(bad_coverage, 0, "coverage differs away from silhouettes");
    assert!(
        count(&interior) > 3000,
        "too few interior pixels: {}",
        count(&interior)
    );
    let (d, at) = max_diff(&frame, &r, &interior);
    println!(
        "{mode}: max |GPU - CPU| = {d:.2e} at pixel {at}; {} triangles; {:?}",
        stats.triangles,
        stats.gpu_ms.map(|t| t.median_ms)
    );
    assert!(d < 1e-3, "{mode}: max difference {d} at pixel {at}");
}

#[test]
fn phong_matches_cpu_reference() {
    check_against_reference(Mode::Phong);
}

#[test]
fn gouraud_matches_cpu_reference() {
    check_against_reference(Mode::Gouraud);
}

#[test]
fn flat_triangle_shades_to_the_exact_constant_of_formula_1() {
    let text = include_str!("../scenes/flat-triangle.toml");
    let h = Harness::new();
    let s = scene(text);
    let ndl = 1.0f64 / 2f64.sqrt();
    let expect = [
        0.2 * 0.5 + 0.9 * 0.6 * ndl,
        0.3 * 0.5 + 0.8 * 0.5 * ndl,
        0.4 * 0.5 + 0.7 * 0.4 * ndl,
    ];
    for mode in [Mode::Gouraud, Mode::Phong, Mode::Aniso] {
        let (frame, _, _) = h.render(&s, &ShadingOptions::new(mode), (64, 64));
        let mut n = 0;
        for p in frame.radiance.iter().filter(|p| p[3] > 0.0) {
            for c in 0..3 {
                assert!(
                    (p[c] as f64 - expect[c]).abs() < 2e-6,
                    "{mode}: {p:?} vs {expect:?}"
                );
            }
            n += 1;
        }
        assert!(n > 1000, "{mode}: only {n} covered pixels");
    }
}

#[test]
fn shipped_scenes_render() {
    let h = Harness::new();
    let mut names = Vec::new();
    for entry in std::fs::read_dir(scenes_dir()).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            names.push(path);
        }
    }
    names.sort();
    assert!(names.len() >= 2);
    for path in names {
        let s = Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
        for mode in [Mode::Gouraud, Mode::Phong, Mode::Aniso] {
            let mut opts = ShadingOptions::new(mode);
            if mode == Mode::Aniso {
                opts.samples = 4;
            }
            let (frame, stats, _) = h.render(&s, &opts, (96, 72));
            let covered = frame.radiance.iter().filter(|p| p[3] > 0.0).count();
            assert!(
                covered > 50,
                "{}: {mode}: only {covered} pixels covered",
                path.display()
            );
            assert!(
                frame
                    .radiance
                    .iter()
                    .all(|p| p.iter().all(|c| c.is_finite())),
                "{}: non-finite pixel",
                path.display()
            );
            assert!(stats.triangles > 0);
        }
    }
}

#[test]
fn builtin_meshes_render() {
    let h = Harness::new();
    for name in anisophong::scene::builtin::NAMES {
        let s = SceneBuilder::new(name)
            .camera([0.5, 2.5, 3.5], [0.0; 3], [0.0, 1.0, 0.0], 45.0)
            .directional([0.3, 1.0, 0.5], [1.0; 3])
            .object(ObjectDesc::builtin(
                name,
                BuiltinParams::default(),
                Material::grey(0.6, 0.3, 50.0),
            ))
            .build()
            .unwrap_or_else(|e| panic!("{e}"));
        for mode in [Mode::Phong, Mode::Aniso] {
            let opts = ShadingOptions::new(mode);
            let (frame, _, prepared) = h.render(&s, &opts, (64, 48));
            let covered = frame.radiance.iter().filter(|p| p[3] > 0.0).count();
            assert!(covered > 100, "builtin:{name} {mode}: {covered} pixels");
            assert!(frame
                .radiance
                .iter()
                .all(|p| p.iter().all(|c| c.is_finite())));
            let r = reference::render(&prepared, &opts).unwrap();
            let rc = r.radiance.iter().filter(|p| p[3] > 0.0).count();
            assert!(
                (covered as i64 - rc as i64).abs() < (covered as i64 / 10).max(20),
                "builtin:{name}: {covered} vs {rc}"
            );
        }
    }
}

#[test]
fn stats_report_timings_and_counters() {
    let h = Harness::new();
    let s = scene(SPHERE_AND_TEAPOT);
    let opts = ShadingOptions::new(Mode::Phong);
    let prepared = prepare(&s, &opts, Some((64, 48))).unwrap();
    let (_, stats) = h
        .renderer()
        .render(&prepared, &opts, anisophong::FrameCount(5))
        .unwrap();
    let t = stats.gpu_ms.expect("lavapipe has timestamps");
    assert_eq!(t.frames, 5);
    assert!(t.min_ms > 0.0 && t.min_ms <= t.median_ms && t.median_ms <= t.max_ms);
    let p = stats.pipeline.expect("pipeline statistics");
    assert_eq!(p.input_assembly_primitives as usize, stats.triangles);
    assert!(p.fragment_shader_invocations > 500);
}

#[test]
fn a_scene_built_in_code_equals_the_same_scene_file() {
    let built = SceneBuilder::new("one sphere")
        .size(64, 48)
        .camera([0.0, 1.0, 3.0], [0.0; 3], [0.0, 1.0, 0.0], 45.0)
        .ambient([0.1; 3])
        .directional([0.3, 1.0, 0.5], [1.0; 3])
        .object(ObjectDesc::builtin(
            "sphere",
            BuiltinParams::default(),
            Material::grey(0.6, 0.3, 50.0),
        ))
        .build()
        .unwrap();
    let file = scene(include_str!("../scenes/one-sphere.toml"));
    assert_eq!((built.width, built.height), (file.width, file.height));
    assert_eq!(format!("{:?}", built.camera), format!("{:?}", file.camera));
    assert_eq!(format!("{:?}", built.lights), format!("{:?}", file.lights));
    assert_eq!(built.ambient, file.ambient);
    assert_eq!(built.objects.len(), 1);
    let (b, f) = (&built.objects[0], &file.objects[0]);
    assert_eq!(b.transform, f.transform);
    assert_eq!(format!("{:?}", b.material), format!("{:?}", f.material));
    assert_eq!(b.mesh.positions, f.mesh.positions);
    assert_eq!(b.mesh.indices, f.mesh.indices);
}

#[test]
fn a_validation_message_keeps_its_text_without_a_logger() {
    // A buffer of size 0 breaks VUID-VkBufferCreateInfo-size-00912: the layer reports an
    // error, and the counts keep its text (this test installs no logger).
    let gpu = anisophong::Gpu::new(&anisophong::GpuDesc {
        validation: true,
        device: None,
        display: None,
    })
    .unwrap_or_else(|e| panic!("{e}"));
    let counts = gpu.validation_counts();
    assert_eq!(counts.summary(), None);
    let info = anisophong::ash::vk::BufferCreateInfo::default()
        .size(0)
        .usage(anisophong::ash::vk::BufferUsageFlags::STORAGE_BUFFER);
    // SAFETY: a plain create on a live device; a buffer it makes is destroyed at once.
    if let Ok(b) = unsafe { gpu.device().create_buffer(&info, None) } {
        // SAFETY: the buffer was made above on this device and is used by nothing.
        unsafe { gpu.device().destroy_buffer(b, None) };
    }
    assert!(counts.errors() >= 1, "no error reported");
    let kept = counts.messages();
    assert!(
        kept.iter()
            .any(|m| m.error && m.text.contains("VUID-VkBufferCreateInfo-size")),
        "{kept:?}"
    );
    let summary = counts.summary().expect("a summary");
    assert!(
        summary.contains("error(s); the first error:")
            && summary.contains("VUID-VkBufferCreateInfo-size"),
        "{summary}"
    );
}
