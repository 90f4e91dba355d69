//! The paper's method on the GPU: anisotropic Phong against Phong, against the CPU f64 twin,
//! and converging to a 4096-sample disk truth; the subdivision pre-pass on a cube.
use anisophong::eval::reference;
use anisophong::eval::truth::{self, Filter, TruthNormals, TruthOptions};
use anisophong::glam::DVec3;
use anisophong::scene::{builtin::BuiltinParams, Material, ObjectDesc, SceneBuilder};
use anisophong::{Edge, Footprint, Mode, Normals, Pattern, Scene, ShadingOptions};
use anisophong_tests::{count, interior_mask, max_diff, rmse, scene, scenes_dir, Harness};

fn sphere_scene(shininess: f64, point_light: bool) -> Scene {
    let material = Material {
        ka: DVec3::splat(0.2),
        kd: DVec3::new(0.5, 0.4, 0.3),
        ks: DVec3::splat(0.6),
        shininess,
        double_sided: true,
    };
    let mut b = SceneBuilder::new("sphere")
        .camera([0.2, 0.6, 3.0], [0.0; 3], [0.0, 1.0, 0.0], 40.0)
        .ambient([0.1; 3])
        .directional([0.4, 0.8, 0.6], [0.9; 3]);
    if point_light {
        b = b.point([-2.0, 1.5, 2.5], [0.4, 0.3, 0.3]);
    }
    let params = BuiltinParams {
        segments: Some(16),
        size: Some(1.0),
        ..Default::default()
    };
    b.object(ObjectDesc::builtin("sphere", params, material))
        .build()
        .unwrap_or_else(|e| panic!("{e}"))
}

fn aniso(k: u32, edge: Edge, footprint: Footprint) -> ShadingOptions {
    let mut o = ShadingOptions::new(Mode::Aniso);
    o.samples = k;
    o.edge = edge;
    o.footprint = footprint;
    o
}

#[test]
fn one_centre_sample_equals_phong_with_the_same_normals() {
    let h = Harness::new();
    let s = sphere_scene(80.0, true);
    for normals in [Normals::Linear, Normals::Quadratic] {
        let mut phong = ShadingOptions::new(Mode::Phong);
        phong.normals = normals;
        let mut a = aniso(1, Edge::Clip, Footprint::Jacobian);
        a.normals = normals;
        let (fp, _, pp) = h.render(&s, &phong, (96, 96));
        let (fa, _, pa) = h.render(&s, &a, (96, 96));
        assert_eq!(
            pa.subdiv.split_triangles, 0,
            "the sphere must not need splitting here"
        );
        assert_eq!(pp.triangle_count(), pa.triangle_count());
        let mut worst = 0.0f32;
        let mut n = 0;
        for (p, q) in fp.radiance.iter().zip(&fa.radiance) {
            assert_eq!(p[3], q[3], "coverage differs");
            if p[3] > 0.0 {
                n += 1;
                for c in 0..3 {
                    worst = worst.max((p[c] - q[c]).abs());
                }
            }
        }
        println!("{normals}: max |aniso K=1 - phong| = {worst:.2e} over {n} pixels");
        assert!(n > 3000);
        assert!(worst < 1e-4, "{normals}: {worst}");
    }
}

#[test]
fn equal_vertex_normals_make_aniso_equal_phong() {
    let h = Harness::new();
    let s = scene(include_str!("../scenes/flat-wavy-plane.toml"));
    let (fp, _, _) = h.render(&s, &ShadingOptions::new(Mode::Phong), (64, 48));
    for edge in Edge::ALL {
        for k in [1, 2, 4, 8, 16, 32, 64] {
            let (fa, _, _) = h.render(&s, &aniso(k, *edge, Footprint::Exact), (64, 48));
            for (p, q) in fp.radiance.iter().zip(&fa.radiance) {
                for c in 0..4 {
                    assert!((p[c] - q[c]).abs() < 1e-5, "{edge} K={k}: {p:?} vs {q:?}");
                }
            }
        }
    }
}

#[test]
fn gpu_aniso_agrees_with_the_cpu_reference() {
    let h = Harness::new();
    let s = scene(include_str!("../scenes/twin-check.toml"));
    for footprint in Footprint::ALL {
        for edge in Edge::ALL {
            for pattern in [Pattern::Spiral, Pattern::Rotated] {
                if pattern == Pattern::Rotated && *edge != Edge::Clip {
                    continue;
                }
                let mut o = aniso(16, *edge, *footprint);
                o.pattern = pattern;
                let (f, _, prepared) = h.render(&s, &o, (96, 72));
                let r = reference::render(&prepared, &o).unwrap();
                let mut mask = interior_mask(&r, 1);
                // Pixel centres within 1/50 px of a triangle edge may be owned by either
                // triangle (the rasteriser snaps vertices to 1/256 px).
                for (m, e) in mask.iter_mut().zip(&r.edge_distance_px) {
                    *m &= *e > 0.02;
                }
                let (d, at) = max_diff(&f, &r, &mask);
                println!("{footprint} {edge} {pattern}: max |GPU - CPU| = {d:.2e} at {at} over {} pixels", count(&mask));
                assert!(count(&mask) > 2000);
                assert!(d < 2e-3, "{footprint} {edge} {pattern}: {d} at pixel {at}");
            }
        }
    }
}

#[test]
fn converges_to_the_disk_truth_at_a_grazing_view() {
    let h = Harness::new();
    let s = scene(include_str!("../scenes/grazing-convergence.toml"));
    let size = (80, 48);
    let base = aniso(1, Edge::Hybrid, Footprint::Exact);
    let prepared = anisophong::prepare(&s, &base, Some(size)).unwrap();
    let opts = TruthOptions {
        spp: 64 * 64,
        filter: Filter::Disk,
        normals: TruthNormals::Quadratic,
        jitter: false,
        seed: 1,
        radius: base.radius,
    };
    let truth = truth::render(&prepared, &opts, false).unwrap();
    // Pixels whose whole disk lies on the surface.
    let mask: Vec<bool> = truth.radiance.iter().map(|p| p[3] == 1.0).collect();
    assert!(count(&mask) > 1000, "{}", count(&mask));
    let mut limits = Vec::new();
    for edge in Edge::ALL {
        let mut errors = Vec::new();
        for k in [1, 2, 4, 8, 16, 32, 64] {
            let (f, _, _) = h.render(&s, &aniso(k, *edge, Footprint::Exact), size);
            errors.push((k, rmse(&f.radiance, &truth.radiance, &mask)));
        }
        let text: Vec<String> = errors
            .iter()
            .map(|(k, e)| format!("K={k}: {e:.5}"))
            .collect();
        println!(
            "convergence ({edge}, exact footprint, vs 4096-sample disk truth): {}",
            text.join(", ")
        );
        let first = errors[0].1;
        let last = errors[errors.len() - 1].1;
        limits.push((*edge, last));
        // Clip drops every sample outside the pixel's own triangle, so where footprints cross
        // edges it estimates the average over part of the disk and stalls (printed above,
        // reported in BENCHMARKS.md); the enlarged field is what makes the method converge.
        if *edge != Edge::Clip {
            for pair in errors.windows(2) {
                assert!(
                    pair[1].1 <= pair[0].1 * 1.02,
                    "{edge}: RMSE rose from K={} to K={}: {text:?}",
                    pair[0].0,
                    pair[1].0
                );
            }
            assert!(
                last <= 0.25 * first,
                "{edge}: K=64 RMSE {last} is more than a quarter of K=1's {first}"
            );
        }
    }
    // Walking shades every sample on the triangle its ray meets, as the truth does: at K = 64
    // its error is at most a fifth of hybrid's, whose extrapolated field is not the surface.
    let limit = |e: Edge| limits.iter().find(|l| l.0 == e).map_or(f64::NAN, |l| l.1);
    let (walk, hybrid) = (limit(Edge::Walk), limit(Edge::Hybrid));
    assert!(
        walk <= 0.2 * hybrid,
        "walk K=64 RMSE {walk} is more than 0.2x hybrid's {hybrid}"
    );
}

#[test]
fn subdivided_cube_is_split_and_renders_without_cracks() {
    let h = Harness::new();
    let s = scene(include_str!("../scenes/subdivided-cube.toml"));
    let plain = ShadingOptions::new(Mode::Phong);
    let (fp, _, pp) = h.render(&s, &plain, (128, 128));
    let (fa, _, pa) = h.render(&s, &aniso(8, Edge::Hybrid, Footprint::Jacobian), (128, 128));
    println!("cube: {:?}", pa.subdiv);
    assert_eq!(pp.subdiv.split_triangles, 0);
    assert!(pa.subdiv.split_triangles > 0 && pa.subdiv.output_triangles > 12);
    let counts = anisophong::render::subdivide::edge_use_counts(&pa.objects[0].mesh);
    assert!(counts.values().all(|&c| c == 2), "not watertight");
    // Every pixel inside the unsplit cube's silhouette (1 px margin) is covered when split.
    let w = 128i32;
    let covered = |f: &anisophong::Frame, x: i32, y: i32| f.radiance[(y * w + x) as usize][3] > 0.0;
    let mut inside = 0;
    for y in 1..w - 1 {
        for x in 1..w - 1 {
            if (-1..=1).all(|dy| (-1..=1).all(|dx| covered(&fp, x + dx, y + dy))) {
                inside += 1;
                assert!(covered(&fa, x, y), "crack at ({x}, {y})");
            }
        }
    }
    assert!(inside > 2000);
    assert!(fa.radiance.iter().all(|p| p.iter().all(|c| c.is_finite())));
    // The rule runs only where the enlarged field is evaluated: not for Phong with the
    // quadratic field, aniso at K = 1 (hybrid) or clip; always for the enlarged policy.
    let mut quadratic = ShadingOptions::new(Mode::Phong);
    quadratic.normals = Normals::Quadratic;
    for (o, splits) in [
        (quadratic, false),
        (aniso(1, Edge::Hybrid, Footprint::Jacobian), false),
        (aniso(16, Edge::Clip, Footprint::Jacobian), false),
        (aniso(1, Edge::Enlarged, Footprint::Jacobian), true),
        (aniso(4, Edge::Hybrid, Footprint::Exact), true),
    ] {
        let p = anisophong::prepare(&s, &o, Some((16, 16))).unwrap();
        assert_eq!(
            p.subdiv.split_triangles > 0,
            splits,
            "{} K={} {}: {:?}",
            o.mode,
            o.samples,
            o.edge,
            p.subdiv
        );
    }
}

#[test]
fn opposite_vertex_normals_render_without_nan() {
    let dir = std::env::temp_dir().join(format!("anisophong-opposite-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // N1.N2 = -1 exactly, and N1.N3 = -1 + ~1e-7.
    std::fs::write(
        dir.join("opposite.obj"),
        "v -1 -1 0\nv 1 -1 0\nv 0 1 0\nvn 0 0 1\nvn 0 0 -1\nvn 0.0004472 0 -0.9999999\nf 1//1 2//2 3//3\n",
    )
    .unwrap();
    let text = include_str!("../scenes/opposite-normals.toml");
    let s = Scene::parse(text, &dir.join("s.toml"), &dir).unwrap();
    let h = Harness::new();
    for max_subdiv in [0, 4] {
        for edge in Edge::ALL {
            let mut o = aniso(16, *edge, Footprint::Exact);
            o.max_subdiv = max_subdiv;
            let (f, _, prepared) = h.render(&s, &o, (64, 64));
            let covered = f.radiance.iter().filter(|p| p[3] > 0.0).count();
            assert!(covered > 500);
            assert!(
                f.radiance.iter().all(|p| p.iter().all(|c| c.is_finite())),
                "NaN with max_subdiv {max_subdiv}, {edge}"
            );
            let r = reference::render(&prepared, &o).unwrap();
            assert!(r.radiance.iter().all(|p| p.iter().all(|c| c.is_finite())));
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The wavy plane at its grazing view: many footprint samples pass over a crest and walk on
/// to the wave behind it (walk.rs, pass_over; walk.glsl, walk_pass_over). The GPU and its
/// f64 twin agree where the twin's walks passed over crests by the thousand.
#[test]
fn gpu_walks_past_crests_as_the_cpu_twin_does() {
    let h = Harness::new();
    let s = Scene::load(&scenes_dir().join("wavy-grazing.toml")).unwrap();
    let o = aniso(16, Edge::Walk, Footprint::Jacobian);
    let (f, _, prepared) = h.render(&s, &o, (160, 80));
    let r = reference::render(&prepared, &o).unwrap();
    assert!(
        r.walk.passed_over > 2000,
        "{} samples passed over a crest",
        r.walk.passed_over
    );
    let mut mask = interior_mask(&r, 1);
    for (m, e) in mask.iter_mut().zip(&r.edge_distance_px) {
        *m &= *e > 0.02;
    }
    let (d, at) = max_diff(&f, &r, &mask);
    println!(
        "wavy-grazing walk K=16: {} samples past a crest; max |GPU - CPU| = {d:.2e} at {at} over {} pixels",
        r.walk.passed_over,
        count(&mask)
    );
    assert!(count(&mask) > 5000);
    assert!(d < 2e-3, "{d} at pixel {at}");
}

/// A sample whose ray passes over a silhouette (`--walk-silhouette crest`, the default) is
/// shaded at the crest, the last triangle facing the eye at its point nearest the sample; with
/// `fallback` it gets `--walk-fallback`. On the teapot the two differ in silhouette pixels, and
/// there the GPU shades as its f64 twin does with each.
#[test]
fn a_ray_past_a_silhouette_is_shaded_at_the_crest_as_the_twin_does() {
    use anisophong::WalkSilhouette;
    let h = Harness::new();
    let s = Scene::load(&scenes_dir().join("teapot.toml")).unwrap();
    let mut renders = Vec::new();
    for silhouette in [WalkSilhouette::Crest, WalkSilhouette::Fallback] {
        let mut o = aniso(4, Edge::Walk, Footprint::Jacobian);
        o.walk_silhouette = silhouette;
        let (f, _, prepared) = h.render(&s, &o, (160, 120));
        let r = reference::render(&prepared, &o).unwrap();
        assert!(
            r.walk.facing > 50,
            "{} walks ended at a silhouette",
            r.walk.facing
        );
        renders.push((f, r));
    }
    let changed: Vec<bool> = (renders[0].1.radiance.iter().zip(&renders[1].1.radiance))
        .map(|(a, b)| (0..3).any(|c| (a[c] - b[c]).abs() > 1e-3))
        .collect();
    println!(
        "teapot walk K=4: crest and fallback differ in {} pixels",
        count(&changed)
    );
    assert!(
        count(&changed) > 20,
        "the crest changed {} pixels",
        count(&changed)
    );
    for (f, r) in &renders {
        let (d, at) = max_diff(f, r, &changed);
        assert!(d < 2e-3, "|GPU - CPU| = {d} at pixel {at}");
    }
}
