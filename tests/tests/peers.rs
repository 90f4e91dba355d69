//! The peers and the truth check each other: GPU supersampling at 8 x 8 against the CPU truth
//! at the same sample positions; every method on a scene of constant normals against the
//! truth.
use anisophong::eval::truth::{self, Filter, TruthNormals, TruthOptions};
use anisophong::{Frame, Mode, Normals, ShadingOptions};
use anisophong_tests::{scene, Harness};

const SPHERES: &str = include_str!("../scenes/spheres.toml");

fn truth_frame(img: anisophong::eval::reference::ReferenceImage) -> Frame {
    Frame {
        width: img.width,
        height: img.height,
        radiance: img.radiance,
    }
}

#[test]
fn ssaa_8_and_the_cpu_truth_at_the_same_positions_agree() {
    let h = Harness::new();
    let s = scene(SPHERES);
    for normals in [Normals::Linear, Normals::Quadratic] {
        let mut o = ShadingOptions::new(Mode::Ssaa);
        o.samples = 8;
        o.normals = normals;
        // The mesh as loaded (the quadratic field's pre-pass off; the linear one has none).
        if normals == Normals::Quadratic {
            o.max_subdiv = 0;
        }
        let (gpu, _, prepared) = h.render(&s, &o, (48, 48));
        let t = TruthOptions {
            spp: 64,
            filter: Filter::Box,
            normals: if normals == Normals::Linear {
                TruthNormals::Linear
            } else {
                TruthNormals::Quadratic
            },
            jitter: false,
            ..Default::default()
        };
        let cpu = truth_frame(truth::render(&prepared, &t, false).unwrap());
        let (worst, n) = anisophong_tests::max_diff_covered(&gpu, &cpu);
        println!("ssaa 8x8 {normals} vs truth S=8 at the same positions: max |diff| = {worst:.2e} over {n} pixels");
        assert!(n > 800);
        assert!(worst < 2e-5, "{normals}: {worst}");
        // Partly covered pixels agree in coverage to a few sub-samples.
        for (a, b) in gpu.radiance.iter().zip(&cpu.radiance) {
            assert!(
                (a[3] - b[3]).abs() <= 3.0 / 64.0 + 1e-6,
                "coverage {} vs {}",
                a[3],
                b[3]
            );
        }
    }
}

#[test]
fn every_method_is_exact_where_the_normal_is_constant() {
    let h = Harness::new();
    let s = scene(include_str!("../scenes/constant-normal.toml"));
    let t = TruthOptions {
        spp: 64,
        normals: TruthNormals::Analytic,
        ..Default::default()
    };
    let plain = ShadingOptions::new(Mode::Phong);
    let truth = truth_frame(
        truth::render(
            &anisophong::prepare(&s, &plain, Some((64, 48))).unwrap(),
            &t,
            false,
        )
        .unwrap(),
    );
    let mut cases = Vec::new();
    for mode in [
        Mode::Gouraud,
        Mode::Phong,
        Mode::Ssaa,
        Mode::SampleShading,
        Mode::Specaa,
        Mode::Aniso,
    ] {
        cases.push(ShadingOptions::new(mode));
    }
    let mut q = ShadingOptions::new(Mode::Phong);
    q.normals = Normals::Quadratic;
    cases.push(q);
    for o in cases {
        let (f, _, _) = h.render(&s, &o, (64, 48));
        let m = anisophong::eval::metrics::compare(&f, &truth);
        println!(
            "{} ({}): interior RMSE {:.2e}, silhouette RMSE {:.2e}",
            o.mode, o.normals, m.interior_rmse, m.silhouette_rmse
        );
        assert!(m.covered_pixels > 1000);
        assert!(
            m.interior_rmse < 1e-5,
            "{}: interior RMSE {}",
            o.mode,
            m.interior_rmse
        );
    }
}

#[test]
fn truth_is_deterministic_and_the_analytic_normal_is_close_to_the_quadratic_field() {
    let s = scene(SPHERES);
    let plain = ShadingOptions::new(Mode::Phong);
    let p = anisophong::prepare(&s, &plain, Some((40, 40))).unwrap();
    let a = TruthOptions {
        spp: 16,
        normals: TruthNormals::Analytic,
        ..Default::default()
    };
    let i1 = truth_frame(truth::render(&p, &a, false).unwrap());
    let i2 = truth_frame(truth::render(&p, &a, false).unwrap());
    assert_eq!(i1.radiance, i2.radiance, "same seed, same image");
    let other = TruthOptions {
        seed: 7,
        ..a.clone()
    };
    assert_ne!(
        i1.radiance,
        truth_frame(truth::render(&p, &other, false).unwrap()).radiance
    );
    let q = TruthOptions {
        normals: TruthNormals::Quadratic,
        ..a.clone()
    };
    let iq = truth_frame(truth::render(&p, &q, false).unwrap());
    let m = anisophong::eval::metrics::compare(&iq, &i1);
    println!(
        "quadratic field vs analytic sphere normal: RMSE {:.2e}",
        m.rmse
    );
    assert!(m.rmse > 0.0 && m.rmse < 0.02);
    assert_ne!(truth::cache_key(&p, &a), truth::cache_key(&p, &q));
}
