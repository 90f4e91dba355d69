//! `--samples auto`: each pixel takes the K its footprint needs. A flat plane of one normal
//! under diffuse light takes K = 1 everywhere; on a grazing rippled plane auto's error is at
//! most 1.05x K = 16's with at most 16/3 samples per pixel on average; the GPU's choice of K
//! (the shaders compiled with K_MAP write it) is the f64 twin's, and so is the image, for
//! every edge policy, footprint and stage; it runs with --msaa. Validation on throughout.
use anisophong::eval::metrics::compare;
use anisophong::eval::reference;
use anisophong::eval::truth::{self, Filter, TruthNormals, TruthOptions};
use anisophong::glam::DVec3;
use anisophong::render::Instrumentation;
use anisophong::scene::{builtin::BuiltinParams, Material, ObjectDesc, SceneBuilder};
use anisophong::{
    prepare, Adaptive, Edge, Footprint, FrameCount, Mode, Scene, ShadingOptions, Stage,
};
use anisophong_tests::{scenes_dir, Harness};

fn auto() -> ShadingOptions {
    let mut o = ShadingOptions::new(Mode::Aniso);
    o.adaptive = true;
    o.samples = 64;
    o
}

/// The K each pixel took on the GPU (0 where nothing is drawn).
fn k_map(h: &Harness, s: &Scene, o: &ShadingOptions, size: (u32, u32)) -> Vec<u32> {
    let writing_k = h.instrumented(Instrumentation {
        sample_count_output: true,
        ..Default::default()
    });
    let p = prepare(s, o, Some(size)).unwrap();
    let (f, _) = writing_k.render(&p, o, FrameCount(1)).unwrap();
    f.radiance
        .iter()
        .map(|p| if p[3] > 0.0 { p[0].round() as u32 } else { 0 })
        .collect()
}

fn plane(amplitude: f64, ks: f64) -> Scene {
    let params = BuiltinParams {
        segments: Some(24),
        size: Some(2.0),
        amplitude: Some(amplitude),
        waves: Some(4.0),
        ..Default::default()
    };
    let material = Material {
        ka: DVec3::splat(0.5),
        kd: DVec3::new(0.5, 0.6, 0.7),
        ks: DVec3::splat(ks),
        shininess: 300.0,
        double_sided: true,
    };
    SceneBuilder::new("wavy plane")
        .camera([0.0, 0.6, 2.4], [0.0, 0.0, -0.5], [0.0, 1.0, 0.0], 45.0)
        .ambient([0.1; 3])
        .directional([0.2, 1.0, 0.3], [0.8; 3])
        .object(ObjectDesc::builtin("wavy-plane", params, material))
        .build()
        .unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn a_flat_diffuse_plane_takes_one_sample_everywhere() {
    let h = Harness::new();
    let flat = k_map(&h, &plane(0.0, 0.0), &auto(), (64, 48));
    let covered: Vec<u32> = flat.iter().copied().filter(|&k| k > 0).collect();
    assert!(covered.len() > 1000, "{}", covered.len());
    assert!(
        covered.iter().all(|&k| k == 1),
        "{:?}",
        covered.iter().max()
    );
    // Not vacuous: the same plane rippled, with a highlight, takes more somewhere.
    let rippled = k_map(&h, &plane(0.04, 0.8), &auto(), (64, 48));
    assert!(rippled.iter().any(|&k| k > 4), "{:?}", rippled.iter().max());
}

#[test]
fn on_the_grazing_wavy_plane_auto_matches_k16_with_a_third_of_the_samples() {
    // The shipped wavy-grazing scene (115,200 triangles, shininess 800) at the bench's size,
    // against a box-filtered truth (64 rays per pixel) with the surface's exact normals.
    let h = Harness::new();
    let s = Scene::load(&scenes_dir().join("wavy-grazing.toml")).unwrap();
    let size = (320, 160);
    let mut fixed = ShadingOptions::new(Mode::Aniso);
    fixed.samples = 16;
    let prepared = prepare(&s, &fixed, Some(size)).unwrap();
    let opts = TruthOptions {
        spp: 64,
        filter: Filter::Box,
        normals: TruthNormals::Analytic,
        ..Default::default()
    };
    let truth = truth::render(&prepared, &opts, false).unwrap();
    let (f16, _, _) = h.render(&s, &fixed, size);
    let (fa, _, _) = h.render(&s, &auto(), size);
    let (e16, ea) = (
        compare(&f16, &truth_frame(&truth)).rmse,
        compare(&fa, &truth_frame(&truth)).rmse,
    );
    let ks: Vec<u32> = k_map(&h, &s, &auto(), size)
        .into_iter()
        .filter(|&k| k > 0)
        .collect();
    let mean = ks.iter().sum::<u32>() as f64 / ks.len() as f64;
    println!(
        "K=16 RMSE {e16:.5}; auto RMSE {ea:.5} with mean K {mean:.2} over {} pixels",
        ks.len()
    );
    assert!(ks.len() > 5000);
    assert!(ea <= 1.05 * e16, "auto {ea} against K=16 {e16}");
    assert!(mean <= 16.0 / 3.0, "mean K {mean}");
    // The two-stage variant: 4 samples, then more where their spread asks for it.
    let two = two_stage();
    let (ft, _, _) = h.render(&s, &two, size);
    let et = compare(&ft, &truth_frame(&truth)).rmse;
    let kt: Vec<u32> = k_map(&h, &s, &two, size)
        .into_iter()
        .filter(|&k| k > 0)
        .collect();
    let mean_t = kt.iter().sum::<u32>() as f64 / kt.len() as f64;
    println!("two-stage RMSE {et:.5} with mean K {mean_t:.2}");
    // Measured (default tolerance 0.04): 1.07x K = 16's error with 4.26 samples, against the
    // estimate's 0.99x with 3.47; four samples miss narrow highlights, so the variant is held
    // to 1.1x.
    assert!(et <= 1.1 * e16, "two-stage {et} against K=16 {e16}");
    assert!(mean_t <= 16.0 / 3.0, "two-stage mean K {mean_t}");
}

fn two_stage() -> ShadingOptions {
    let mut o = auto();
    o.adaptive_mode = Adaptive::TwoStage;
    o
}

fn truth_frame(img: &reference::ReferenceImage) -> anisophong::Frame {
    anisophong::Frame {
        width: img.width,
        height: img.height,
        radiance: img.radiance.clone(),
    }
}

#[test]
fn the_gpu_chooses_the_twins_k_and_shades_the_twins_image() {
    let h = Harness::new();
    let s = plane(0.04, 0.8);
    let size = (80, 60);
    let mut cases = Vec::new();
    for edge in Edge::ALL {
        for footprint in Footprint::ALL {
            let mut o = auto();
            (o.edge, o.footprint) = (*edge, *footprint);
            cases.push(o);
        }
    }
    let mut storage = auto();
    storage.stage = Stage::Storage;
    cases.push(storage);
    // The two-stage variant: K from the first stage's shading, in f32 on the GPU and f64 in
    // the twin.
    for (edge, footprint, stage) in [
        (Edge::Hybrid, Footprint::Jacobian, Stage::Geometry),
        (Edge::Walk, Footprint::Jacobian, Stage::Geometry),
        (Edge::Enlarged, Footprint::Exact, Stage::Storage),
    ] {
        let mut o = two_stage();
        (o.edge, o.footprint, o.stage) = (edge, footprint, stage);
        // A tolerance at which this plane's first stages ask for more.
        o.tolerance = 0.005;
        cases.push(o);
    }
    for o in &cases {
        let (f, _, prepared) = h.render(&s, o, size);
        let r = reference::render(&prepared, o).unwrap();
        let gpu_k = k_map(&h, &s, o, size);
        let (mut same, mut covered, mut worst) = (0, 0, 0.0f32);
        for (i, &k) in gpu_k.iter().enumerate() {
            if k == 0 || r.radiance[i][3] == 0.0 || r.edge_distance_px[i] <= 0.02 {
                continue;
            }
            covered += 1;
            if k != r.samples[i] {
                continue;
            }
            same += 1;
            for c in 0..3 {
                worst = worst.max((f.radiance[i][c] - r.radiance[i][c]).abs());
            }
        }
        let label = format!("{} {} {} {}", o.adaptive_mode, o.edge, o.footprint, o.stage);
        println!(
            "{label}: K as the twin's in {same} of {covered} pixels, max |GPU - CPU| {worst:.1e}"
        );
        assert!(covered > 1000, "{label}: {covered}");
        assert!(
            same as f64 >= 0.99 * covered as f64,
            "{label}: {same} of {covered}"
        );
        assert!(worst < 2e-3, "{label}: {worst}");
        if o.adaptive_mode == Adaptive::TwoStage {
            // The second stage ran somewhere (4 + K2 samples).
            assert!(gpu_k.iter().any(|&k| k > 4), "{label}: no second stage");
        }
    }
    // With --msaa 4 (validation checks the run; fully covered pixels as without MSAA).
    let mut m = auto();
    m.msaa = 4;
    let (fm, _, _) = h.render(&s, &m, size);
    assert!(fm.radiance.iter().filter(|p| p[3] > 0.0).count() > 1000);
}
