//! The footprint pipeline's two stages, a geometry stage that emits the enlarged triangle per
//! vertex (`--stage geometry`) and none at all, the fragment stage reading the per-triangle
//! record by the index its provoking vertex carries (`--stage storage`), give the same image to
//! 1e-5 in every mode and
//! option, with the validation layer on.
use anisophong::{
    Bary, Edge, Footprint, Mode, Normals, Pattern, ShadingOptions, Stage, WalkFallback,
};
use anisophong_tests::{scenes_dir, Harness};

fn both_stages_agree(
    h: &Harness,
    s: &anisophong::Scene,
    o: &ShadingOptions,
    size: (u32, u32),
) -> f32 {
    let mut g = o.clone();
    g.stage = Stage::Geometry;
    let mut st = o.clone();
    st.stage = Stage::Storage;
    let (a, sa, _) = h.render(s, &g, size);
    let (b, sb, _) = h.render(s, &st, size);
    assert_eq!(sa.triangles, sb.triangles);
    let covered = a.radiance.iter().filter(|p| p[3] > 0.0).count();
    assert!(covered > 200, "{covered} covered pixels");
    a.radiance
        .iter()
        .zip(&b.radiance)
        .flat_map(|(p, q)| (0..4).map(move |c| (p[c] - q[c]).abs()))
        .fold(
            0.0f32,
            |m, d| if d.is_nan() { f32::INFINITY } else { m.max(d) },
        )
}

#[test]
fn both_stages_give_the_same_image_in_every_mode_and_option() {
    let h = Harness::new();
    let teapot = anisophong::Scene::load(&scenes_dir().join("teapot.toml")).unwrap();
    let grazing = anisophong::Scene::load(&scenes_dir().join("wavy-grazing.toml")).unwrap();
    let mut cases: Vec<ShadingOptions> = Vec::new();
    for mode in [Mode::Phong, Mode::Ssaa, Mode::Specaa] {
        let mut o = ShadingOptions::new(mode);
        o.normals = Normals::Quadratic;
        if mode == Mode::Ssaa {
            o.samples = 2;
        }
        cases.push(o);
    }
    for edge in Edge::ALL {
        for footprint in Footprint::ALL {
            for (k, pattern, bary, normals) in [
                (1, Pattern::Spiral, Bary::Robust, Normals::Quadratic),
                (16, Pattern::Spiral, Bary::Robust, Normals::Quadratic),
                (16, Pattern::Rotated, Bary::Paper, Normals::Linear),
                (4, Pattern::Rotated, Bary::Robust, Normals::Linear),
            ] {
                // Walking needs the signed coordinates (robust).
                let bary = if *edge == Edge::Walk {
                    Bary::Robust
                } else {
                    bary
                };
                let mut o = ShadingOptions::new(Mode::Aniso);
                (o.edge, o.footprint, o.samples, o.pattern, o.bary, o.normals) =
                    (*edge, *footprint, k, pattern, bary, normals);
                cases.push(o);
            }
        }
    }
    for fallback in WalkFallback::ALL {
        let mut o = ShadingOptions::new(Mode::Aniso);
        (o.edge, o.walk_fallback, o.max_walk) = (Edge::Walk, *fallback, 3);
        cases.push(o.clone());
        o.walk_silhouette = anisophong::WalkSilhouette::Fallback;
        cases.push(o);
    }
    let mut worst = 0.0f32;
    for o in &cases {
        for (name, s, size) in [
            ("teapot", &teapot, (64, 48)),
            ("wavy-grazing", &grazing, (64, 32)),
        ] {
            let d = both_stages_agree(&h, s, o, size);
            worst = worst.max(d);
            assert!(
                d <= 1e-5,
                "{name}, {} {} K={} {} {} {} {}: the stages differ by {d}",
                o.mode,
                o.normals,
                o.samples,
                o.edge,
                o.footprint,
                o.pattern,
                o.bary
            );
        }
    }
    println!(
        "{} cases on two scenes: the stages differ by at most {worst:.2e}",
        cases.len()
    );
}

#[test]
fn storage_stage_is_refused_where_there_is_no_footprint_pipeline() {
    let mut o = ShadingOptions::new(Mode::Phong);
    o.stage = Stage::Storage;
    // In a library's words (the fields), and in the command line's (the flags).
    let err = o.validate().unwrap_err();
    let e = err.to_string();
    assert!(
        e.starts_with("ShadingOptions::stage storage applies to the footprint pipeline")
            && e.contains("not to ShadingOptions::mode phong"),
        "{e}"
    );
    let anisophong::EngineError::Option(words) = err else {
        panic!("not an option error: {e}");
    };
    let cli = words.with_flags();
    assert!(
        cli.starts_with("--stage storage applies") && cli.contains("not to --mode phong"),
        "{cli}"
    );
}

/// Three objects in one scene: the storage stage's vertices carry scene-wide triangle indices
/// (each object's records start at its own first triangle), so the second and third objects
/// read their own records, as the geometry stage's `first_triangle + gl_PrimitiveIDIn` does.
#[test]
fn both_stages_agree_on_a_scene_of_several_objects() {
    // A third object after the sphere and the teapot: a plane under them.
    let text = format!(
        "{}{}",
        anisophong_tests::SPHERE_AND_TEAPOT,
        include_str!("../scenes/extra-plane.toml")
    );
    let h = Harness::new();
    let s = anisophong_tests::scene(&text);
    for (k, edge) in [(1, Edge::Hybrid), (16, Edge::Hybrid), (16, Edge::Walk)] {
        let mut o = ShadingOptions::new(Mode::Aniso);
        (o.samples, o.edge) = (k, edge);
        let d = both_stages_agree(&h, &s, &o, (96, 64));
        assert!(d <= 1e-5, "K={k} {edge}: the stages differ by {d}");
    }
}
