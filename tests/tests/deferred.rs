//! The deferred pipeline (`--pipeline deferred`: a visibility pass, then a compute pass that
//! shades every pixel once) shares the forward fragment stage's shading: with the pixel
//! centre's triangle as the only candidate it gives the forward image, and its Phong and
//! specaa (the footprint shading at K = 1 on the linear field) agree with the interpolated
//! pipeline's inside the silhouettes. Validation on (the harness fails on any message).
use anisophong::{Edge, Frame, Mode, RenderPath, ShadingOptions, Stage};
use anisophong_tests::{scene, Harness, SPHERE_AND_TEAPOT};

fn deferred(mut o: ShadingOptions) -> ShadingOptions {
    o.pipeline = RenderPath::Deferred;
    o
}

/// The largest channel difference over every pixel, and over pixels covered in both whose
/// 3 x 3 neighbourhood is covered in `a` (away from silhouettes).
fn differences(a: &Frame, b: &Frame) -> (f32, f32) {
    let (w, h) = (a.width as i64, a.height as i64);
    let covered = |x: i64, y: i64| {
        x >= 0 && y >= 0 && x < w && y < h && a.radiance[(y * w + x) as usize][3] > 0.0
    };
    let (mut all, mut inside) = (0.0f32, 0.0f32);
    for y in 0..h {
        for x in 0..w {
            let i = (y * w + x) as usize;
            let d = (0..4)
                .map(|c| (a.radiance[i][c] - b.radiance[i][c]).abs())
                .fold(0.0f32, f32::max);
            all = all.max(d);
            if (-1..=1).all(|dy| (-1..=1).all(|dx| covered(x + dx, y + dy))) {
                inside = inside.max(d);
            }
        }
    }
    (all, inside)
}

/// Every edge policy of the method but walking, at K = 1, 4 and 16, and walking at K = 1
/// (the centre's triangle), against the forward storage and geometry stages: the same image
/// bit for bit on two objects under two lights.
#[test]
fn deferred_footprint_shading_is_the_forward_image() {
    let h = Harness::new();
    let s = scene(SPHERE_AND_TEAPOT);
    let size = (96, 72);
    let policies = [
        (Edge::Clip, &[1, 4, 16][..]),
        (Edge::Enlarged, &[1, 4, 16][..]),
        (Edge::Hybrid, &[1, 4, 16][..]),
        (Edge::Walk, &[1][..]),
    ];
    for (edge, ks) in policies {
        for &k in ks {
            let mut o = ShadingOptions::new(Mode::Aniso);
            o.edge = edge;
            o.samples = k;
            let (mine, stats, _) = h.render(&s, &deferred(o.clone()), size);
            // Both passes timed: the visibility pass, then the shading pass.
            let (visibility, shading) = stats.gpu_passes_ms.expect("timestamps");
            assert!(visibility.median_ms > 0.0 && shading.median_ms > 0.0);
            for stage in [Stage::Storage, Stage::Geometry] {
                o.stage = stage;
                let (want, _, _) = h.render(&s, &o, size);
                assert!(
                    mine.radiance == want.radiance,
                    "edge {edge}, K = {k}, {stage} stage: deferred differs from forward \
                     (largest difference {:e})",
                    differences(&want, &mine).0
                );
            }
            let lit = mine.radiance.iter().filter(|p| p[3] > 0.0).count();
            assert!(lit > 1000, "{lit} pixels covered");
        }
    }
}

/// Deferred Phong and specaa (the footprint shading's centre sample on the linear field, the
/// centre placed by its ray) against the interpolated pipeline (the rasteriser's
/// interpolation): within 1e-4 inside, and the same coverage.
#[test]
fn deferred_phong_and_specaa_agree_with_the_interpolated_pipeline() {
    let h = Harness::new();
    let s = scene(SPHERE_AND_TEAPOT);
    let size = (96, 72);
    for mode in [Mode::Phong, Mode::Specaa] {
        let o = ShadingOptions::new(mode);
        let (want, _, _) = h.render(&s, &o, size);
        let (mine, _, _) = h.render(&s, &deferred(o), size);
        let (all, inside) = differences(&want, &mine);
        println!("{mode}: largest difference {all:e}, inside {inside:e}");
        assert!(
            inside <= 1e-4,
            "{mode}: inside, deferred differs by {inside:e}"
        );
        let coverage = |f: &Frame| f.radiance.iter().filter(|p| p[3] > 0.0).count();
        assert_eq!(coverage(&mine), coverage(&want), "{mode}");
    }
}

/// What deferred does not do refuses in one sentence: the modes it has no shading for, MSAA
/// outside the candidate walk, and recording into a caller's target.
#[test]
fn deferred_refuses_what_it_does_not_do() {
    for mode in [Mode::Gouraud, Mode::Ssaa, Mode::SampleShading] {
        let e = deferred(ShadingOptions::new(mode)).validate().unwrap_err();
        assert_eq!(
            e.to_string(),
            format!("ShadingOptions::pipeline deferred shades phong, specaa and aniso, not ShadingOptions::mode {mode}")
        );
    }
    // MSAA outside the candidate walk (the pixel centre's triangle is shaded there).
    let mut o = deferred(ShadingOptions::new(Mode::Aniso));
    o.msaa = 4;
    let e = o.validate().unwrap_err().to_string();
    assert!(
        e.contains("visibility samples for the candidate walk only"),
        "{e}"
    );
}

/// Deferred walking (each sample on the surface its ray meets among the 3 x 3 pixels'
/// candidates) on a convex object, where no surface hides another: inside the silhouette it
/// is forward walking with each sample on its own ray (`--footprint exact`) up to rounding
/// (a sample within the inside test's epsilon of an edge may take either triangle's field),
/// and it covers at least the pixels forward covers (a pixel whose centre misses the sphere
/// but whose footprint meets it is shaded too: alpha below 1).
#[test]
fn deferred_walking_without_occlusion_is_forward_walking_inside() {
    use anisophong::scene::{builtin::BuiltinParams, Material, ObjectDesc, SceneBuilder};
    let h = Harness::new();
    let s = SceneBuilder::new("convex")
        .camera([0.0, 0.6, 2.6], [0.0; 3], [0.0, 1.0, 0.0], 45.0)
        .directional([0.3, 1.0, 0.5], [1.0; 3])
        .point([-1.0, 1.5, 2.0], [0.4; 3])
        .object(ObjectDesc::builtin(
            "sphere",
            BuiltinParams {
                segments: Some(24),
                ..Default::default()
            },
            Material::grey(0.6, 0.5, 80.0),
        ))
        .build()
        .unwrap();
    let size = (96, 72);
    for k in [4, 16] {
        let mut o = ShadingOptions::new(Mode::Aniso);
        (o.samples, o.edge, o.footprint) = (k, Edge::Walk, anisophong::Footprint::Exact);
        let (want, _, _) = h.render(&s, &o, size);
        let (mine, _, _) = h.render(&s, &deferred(o), size);
        let (all, inside) = differences(&want, &mine);
        println!("walk K = {k}: largest difference {all:e}, inside {inside:e}");
        assert!(
            inside <= 1e-4,
            "K = {k}: inside, deferred walking differs by {inside:e}"
        );
        let coverage = |f: &Frame| f.radiance.iter().filter(|p| p[3] > 0.0).count();
        assert!(
            coverage(&mine) > coverage(&want),
            "K = {k}: deferred covers {} pixels, forward {}",
            coverage(&mine),
            coverage(&want)
        );
        let partial = mine
            .radiance
            .iter()
            .filter(|p| p[3] > 0.0 && p[3] < 1.0)
            .count();
        assert!(partial > 50, "K = {k}: {partial} partly covered pixels");
    }
}

/// Deferred `--samples auto` with walking takes fewer samples than its most where the
/// footprint meets one surface: its image is neither the fixed K = 64 one nor the K = 1 one,
/// it covers what K = 64 covers, and with a tolerance of 0 (every pixel at the most) it is the
/// K = 64 image wherever the shading varies at all.
#[test]
fn deferred_walking_with_samples_auto_adapts() {
    let h = Harness::new();
    let s = scene(SPHERE_AND_TEAPOT);
    let size = (96, 72);
    let walk = |k: u32, auto: Option<f64>| {
        let mut o = deferred(ShadingOptions::new(Mode::Aniso));
        (o.samples, o.edge) = (k, Edge::Walk);
        if let Some(t) = auto {
            (o.adaptive, o.tolerance) = (true, t);
        }
        h.render(&s, &o, size).0
    };
    let (most, auto) = (walk(64, None), walk(64, Some(0.04)));
    assert!(
        auto.radiance != most.radiance,
        "auto took K = 64 everywhere"
    );
    assert!(auto.radiance != walk(1, None).radiance);
    let coverage = |f: &Frame| f.radiance.iter().filter(|p| p[3] > 0.0).count();
    assert_eq!(coverage(&auto), coverage(&most));
    let (all, _) = differences(&most, &walk(64, Some(1e-30)));
    assert!(all <= 1e-6, "tolerance 0 differs from K = 64 by {all:e}");
}

/// The f64 twin (engine/src/eval/deferred.rs) against the GPU's deferred walking at K = 16 on
/// two objects (the sphere in front of the teapot: occlusion contours and silhouettes): the
/// same image where the 3 x 3 centres of a pixel are all clear of triangle edges (the
/// rasteriser and the twin's ray cast see the same candidates there), and close everywhere.
#[test]
fn the_deferred_twin_agrees_with_the_gpu() {
    twin_agrees_with_the_gpu(1);
}

/// The same with `--msaa 4`: the multisampled visibility pass's samples, at the standard
/// locations the twin casts its rays through, add the same candidates.
#[test]
fn the_deferred_twin_agrees_with_the_gpu_with_visibility_samples() {
    twin_agrees_with_the_gpu(4);
}

fn twin_agrees_with_the_gpu(msaa: u32) {
    use anisophong::eval::reference;
    let h = Harness::new();
    let s = scene(SPHERE_AND_TEAPOT);
    let size = (256, 192);
    let mut o = deferred(ShadingOptions::new(Mode::Aniso));
    (o.samples, o.edge, o.msaa) = (16, Edge::Walk, msaa);
    let (gpu, _, prepared) = h.render(&s, &o, size);
    let twin = reference::render(&prepared, &o).unwrap_or_else(|e| panic!("{e}"));
    let (w, hgt) = (size.0 as i64, size.1 as i64);
    // A centre is clear where it sees the background with every neighbour, or a triangle
    // 1/64 px or more from its edges.
    let clear = |x: i64, y: i64| {
        let i = (y * w + x) as usize;
        twin.edge_distance_px[i] >= 1.0 / 64.0 || twin.radiance[i][3] == 0.0
    };
    let (mut worst_clear, mut differing, mut shaded) = (0.0f32, 0usize, 0usize);
    let mut sq = 0.0f64;
    for y in 0..hgt {
        for x in 0..w {
            let i = (y * w + x) as usize;
            let d = (0..4)
                .map(|c| (gpu.radiance[i][c] - twin.radiance[i][c]).abs())
                .fold(0.0f32, f32::max);
            sq += (0..3)
                .map(|c| (gpu.radiance[i][c] as f64 - twin.radiance[i][c] as f64).powi(2))
                .sum::<f64>();
            shaded += (twin.radiance[i][3] > 0.0) as usize;
            differing += (d > 1e-3) as usize;
            let all_clear = (-1..=1).all(|dy| {
                (-1..=1).all(|dx| {
                    let (xx, yy) = (x + dx, y + dy);
                    xx < 0 || yy < 0 || xx >= w || yy >= hgt || clear(xx, yy)
                })
            });
            if all_clear {
                worst_clear = worst_clear.max(d);
            }
        }
    }
    let rmse = (sq / (3 * size.0 * size.1) as f64).sqrt();
    println!(
        "twin against GPU (msaa {msaa}): {shaded} pixels shaded, {differing} differ by more \
         than 1e-3, largest difference where the centres are clear {worst_clear:e}, RMSE \
         {rmse:e}"
    );
    assert!(shaded > 3000, "{shaded} pixels shaded");
    assert!(
        worst_clear <= 1e-4,
        "where every centre is clear the twin differs by {worst_clear:e}"
    );
    assert!(
        differing * 200 <= shaded,
        "{differing} of {shaded} pixels differ by more than 1e-3"
    );
    assert!(rmse <= 1e-3, "RMSE {rmse:e} between the twin and the GPU");
}

/// A far view (the shipped teapot at 80 x 60, its spout, handle and knob a pixel or less
/// across): parts that no pixel centre sees are separate meshes that no walk reaches, and the
/// pixel's own visibility samples (`--msaa 4`) find them. Against a box-filtered truth (64
/// rays per pixel) deferred walking at K = 16 has less than half the error with them
/// (docs/benchmarks/deferred.md, "Visibility samples"), and shades more pixels; the twin gives the GPU's
/// image (max difference 1e-3).
#[test]
fn visibility_samples_find_the_parts_no_pixel_centre_sees() {
    use anisophong::eval::metrics::compare;
    use anisophong::eval::{reference, truth};
    let h = Harness::new();
    let s = anisophong::Scene::load(&anisophong_tests::scenes_dir().join("teapot.toml"))
        .unwrap_or_else(|e| panic!("{e}"));
    let size = (80, 60);
    let mut o = deferred(ShadingOptions::new(Mode::Aniso));
    (o.samples, o.edge) = (16, Edge::Walk);
    let (one, _, prepared) = h.render(&s, &o, size);
    o.msaa = 4;
    let (four, _, _) = h.render(&s, &o, size);
    let opts = truth::TruthOptions {
        spp: 64,
        filter: truth::Filter::Box,
        normals: truth::TruthNormals::Quadratic,
        ..Default::default()
    };
    let t = truth::render(&prepared, &opts, false).unwrap_or_else(|e| panic!("{e}"));
    let t = Frame {
        width: t.width,
        height: t.height,
        radiance: t.radiance,
    };
    let (e1, e4) = (compare(&one, &t).rmse, compare(&four, &t).rmse);
    let covered = |f: &Frame| f.radiance.iter().filter(|p| p[3] > 0.0).count();
    println!(
        "far teapot: RMSE {e1:.5} with the centres, {e4:.5} with 4 visibility samples; \
         {} and {} pixels shaded",
        covered(&one),
        covered(&four)
    );
    assert!(e4 < 0.5 * e1, "{e4} against {e1}");
    assert!(covered(&four) > covered(&one));
    let twin = reference::render(&prepared, &o).unwrap_or_else(|e| panic!("{e}"));
    let worst = anisophong_tests::max_abs_difference(&four.radiance, &twin.radiance);
    assert!(worst <= 1e-3, "the twin differs by {worst}");
}

/// `--msaa` with the deferred pipeline adds visibility samples to the candidate walk only:
/// deferred Phong or hybrid with it is refused in one sentence naming both options.
#[test]
fn visibility_samples_are_for_the_candidate_walk_only() {
    for (mode, edge) in [(Mode::Phong, Edge::Hybrid), (Mode::Aniso, Edge::Hybrid)] {
        let mut o = deferred(ShadingOptions::new(mode));
        (o.edge, o.msaa) = (edge, 4);
        let e = o.validate().expect_err("refused").to_string();
        assert!(e.contains("msaa") && e.contains("walk"), "{e}");
    }
    let mut o = deferred(ShadingOptions::new(Mode::Aniso));
    (o.samples, o.edge, o.msaa) = (16, Edge::Walk, 4);
    o.validate().unwrap_or_else(|e| panic!("{e}"));
}

/// The candidate rules find the surface each footprint sample's ray really hits: on the
/// sphere in front of the teapot at K = 16, the twin's surface is the exact ray cast's
/// (the nearest triangle, found by a BVH) for at least 99.9% of the samples, and a sample
/// is given the background only where its ray hits nothing for all but 0.05%.
#[test]
fn deferred_samples_see_the_surfaces_their_rays_hit() {
    use anisophong::eval::deferred::{CandidateStats, DeferredInputs};
    use anisophong::glam::DVec3;
    let s = scene(SPHERE_AND_TEAPOT);
    let size = (256, 192);
    let mut o = deferred(ShadingOptions::new(Mode::Aniso));
    (o.samples, o.edge) = (16, Edge::Walk);
    let prepared = anisophong::prepare(&s, &o, Some(size)).unwrap_or_else(|e| panic!("{e}"));
    let inputs = DeferredInputs::new(&prepared, 1);
    let (near, far) = (prepared.camera.near, prepared.camera.far);
    let (mut samples, mut right, mut lost) = (0u64, 0u64, 0u64);
    let mut stats = CandidateStats::default();
    inputs.with(|ds| {
        for y in 0..size.1 {
            for x in 0..size.0 {
                ds.pixel(x, y, &o, &mut stats, |d, hit| {
                    let truth = inputs
                        .bvh
                        .intersect(&inputs.tris, DVec3::ZERO, d, near, far);
                    samples += 1;
                    right += (hit.map(|h| h.triangle) == truth.map(|t| t.0)) as u64;
                    lost += (hit.is_none() && truth.is_some()) as u64;
                });
            }
        }
    });
    println!("{right} of {samples} samples on their ray's surface, {lost} lost; {stats:?}");
    assert!(samples > 50_000, "{samples} samples");
    assert!(
        right as f64 >= 0.999 * samples as f64,
        "{} of {samples} samples on another surface than their ray's",
        samples - right
    );
    assert!(
        lost as f64 <= 5e-4 * samples as f64,
        "{lost} of {samples} samples given the background over a surface"
    );
    assert!(stats.walks > 0 && stats.walked_hits > 0 && stats.background > 0);
}

/// The GPU's own counts of the candidate walk (a renderer compiled with `COUNT_FRAGMENTS`)
/// against the twin's on the sphere in front of the teapot at K = 16: pixels, candidates,
/// samples, walks and the samples a walk found or that saw the background, each within 0.5%
/// (the rasteriser and the twin's ray cast disagree on a few pixel centres at edges).
#[test]
fn the_gpu_counts_the_candidate_walk_as_the_twin_does() {
    use anisophong::render::{Instrumentation, RendererDesc};
    let h = Harness::with_desc(RendererDesc {
        instrumentation: Instrumentation {
            count_fragments: true,
            ..Default::default()
        },
        ..Default::default()
    });
    let s = scene(SPHERE_AND_TEAPOT);
    let size = (256, 192);
    let mut o = deferred(ShadingOptions::new(Mode::Aniso));
    (o.samples, o.edge) = (16, Edge::Walk);
    let (_, stats, prepared) = h.render(&s, &o, size);
    let gpu = stats.counted_candidates.expect("the counters");
    let twin = anisophong::eval::reference::render(&prepared, &o)
        .unwrap_or_else(|e| panic!("{e}"))
        .candidates;
    println!("GPU  {gpu:?}\ntwin {twin:?}");
    let near = |what: &str, a: u64, b: u64| {
        assert!(
            (a as f64 - b as f64).abs() <= 0.005 * b.max(1) as f64,
            "{what}: GPU {a}, twin {b}"
        )
    };
    near("pixels", gpu.pixels, twin.pixels);
    near("candidates", gpu.candidates, twin.candidates);
    near("mixed pixels", gpu.mixed, twin.mixed);
    near("samples", gpu.samples, twin.samples);
    near("walks", gpu.walks, twin.walks);
    near("samples a walk found", gpu.walked_hits, twin.walked_hits);
    near("background samples", gpu.background, twin.background);
    assert_eq!(gpu.max_candidates, twin.max_candidates);
    assert_eq!(gpu.samples, gpu.direct + gpu.walked_hits + gpu.background);
    // Forward renders count no candidates.
    let mut f = o.clone();
    f.pipeline = anisophong::RenderPath::Forward;
    assert!(h.render(&s, &f, size).1.counted_candidates.is_none());
}

/// What the README says of the deferred image against the forward one (issue 38, item 8;
/// docs/deferred-vs-forward.md has every shipped scene): on the shipped teapot at its size,
/// the footprint shading on the quadratic field is the forward image bit for bit, and Phong on
/// the linear field is not, by at most 1.2e-4; on the textured box with the trilinear filter,
/// Phong on the quadratic field is bit for bit too.
#[test]
fn the_readmes_deferred_claims_hold_on_the_shipped_scenes() {
    let h = Harness::new();
    let teapot = anisophong_tests::load_shipped("teapot");
    let size = (teapot.width, teapot.height);
    let pair = |s: &anisophong::Scene, o: ShadingOptions| {
        let (f, _, _) = h.render(s, &o, size);
        let (d, _, _) = h.render(s, &deferred(o), size);
        anisophong_tests::max_abs_difference(&f.radiance, &d.radiance)
    };
    let mut hybrid = ShadingOptions::new(Mode::Aniso);
    hybrid.edge = Edge::Hybrid;
    assert_eq!(pair(&teapot, hybrid), 0.0);
    let phong = pair(&teapot, ShadingOptions::new(Mode::Phong));
    assert!(phong > 0.0 && phong <= 1.2e-4, "{phong:e}");
    let boxed = anisophong_tests::load_shipped("box-textured");
    let size = (boxed.width, boxed.height);
    let mut q = ShadingOptions::new(Mode::Phong);
    q.normals = anisophong::Normals::Quadratic;
    q.texture_filter = anisophong::TextureFilter::Trilinear;
    let (f, _, _) = h.render(&boxed, &q, size);
    let (d, _, _) = h.render(&boxed, &deferred(q), size);
    assert!(f.radiance == d.radiance);
}
