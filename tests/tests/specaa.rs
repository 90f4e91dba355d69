//! Geometric specular antialiasing, the cheapest peer: its lobe keeps its energy (a flat plane
//! renders exactly as Phong, a grazing rippled surface keeps the truth's mean radiance and
//! beats Phong's error), and the GPU agrees with its CPU f64 twin for both normal fields.
use anisophong::eval::metrics::compare;
use anisophong::eval::reference;
use anisophong::eval::truth::{self, Filter, TruthNormals, TruthOptions};
use anisophong::{Frame, Mode, Normals, ShadingOptions};
use anisophong_tests::{count, interior_mask, max_diff, scene, Harness};

/// A rippled grid of this test's own (not a shipped scene): 30 ripples across, 8 segments
/// each, shininess 600, seen at a grazing angle with the light ahead, so that far away the
/// highlight breaks up into ripples smaller than a pixel: the case specaa is made for. (Where
/// the ripples are resolved, amplitude 0.002 and 20 waves, specaa's widening blurs them and
/// its RMSE is 1.3x Phong's: BENCHMARKS.md reports where it wins and loses.)
const RIPPLED_GRID: &str = include_str!("../scenes/rippled-grid.toml");

fn specaa(normals: Normals) -> ShadingOptions {
    let mut o = ShadingOptions::new(Mode::Specaa);
    o.normals = normals;
    o
}

/// Mean radiance over the pixels both images cover fully.
fn mean_over_both(a: &Frame, b: &Frame) -> (f64, f64) {
    let (mut sa, mut sb, mut n) = (0.0, 0.0, 0usize);
    for (p, q) in a.radiance.iter().zip(&b.radiance) {
        if p[3] == 1.0 && q[3] == 1.0 {
            sa += (p[0] + p[1] + p[2]) as f64;
            sb += (q[0] + q[1] + q[2]) as f64;
            n += 3;
        }
    }
    (sa / n.max(1) as f64, sb / n.max(1) as f64)
}

#[test]
fn specaa_keeps_the_energy_of_a_grazing_rippled_surface() {
    let h = Harness::new();
    let s = scene(RIPPLED_GRID);
    let size = (192, 112);
    let t = TruthOptions {
        spp: 256,
        filter: Filter::Box,
        normals: TruthNormals::Analytic,
        ..Default::default()
    };
    let truth_scene = truth::prepare_mesh(&s, 0, size).unwrap();
    let img = truth::render(&truth_scene, &t, false).unwrap();
    let truth = Frame {
        width: img.width,
        height: img.height,
        radiance: img.radiance,
    };
    let (phong, _, _) = h.render(&s, &ShadingOptions::new(Mode::Phong), size);
    let phong_rmse = compare(&phong, &truth).rmse;
    let (phong_mean, truth_mean) = mean_over_both(&phong, &truth);
    println!(
        "phong: mean {phong_mean:.5} against the truth's {truth_mean:.5} ({:+.2}%), RMSE {phong_rmse:.5}",
        100.0 * (phong_mean / truth_mean - 1.0)
    );
    for (name, (sigma2, kappa)) in
        ["tk21", "filament", "godot"].map(|p| (p, anisophong::options::specaa_preset(p).unwrap()))
    {
        let mut o = specaa(Normals::Linear);
        (o.specaa_sigma2, o.specaa_kappa) = (sigma2, kappa);
        let (f, _, _) = h.render(&s, &o, size);
        let m = compare(&f, &truth);
        let (mean, truth_mean) = mean_over_both(&f, &truth);
        println!(
            "specaa {name}: mean {mean:.5} against the truth's {truth_mean:.5} ({:+.2}%), RMSE {:.5} against phong's {phong_rmse:.5} ({:.2}x)",
            100.0 * (mean / truth_mean - 1.0),
            m.rmse,
            m.rmse / phong_rmse
        );
        assert!(
            (mean / truth_mean - 1.0).abs() < 0.02,
            "{name}: mean radiance {mean} is more than 2% from the truth's {truth_mean}"
        );
        // The default preset must beat Phong here; the wider presets (filament's sigma2 is
        // 1.9x tk21's) over-blur this surface and are only held to the energy.
        if name == "tk21" {
            assert!(
                m.rmse < phong_rmse,
                "{name}: RMSE {} is not below Phong's {phong_rmse}",
                m.rmse
            );
        }
    }
}

#[test]
fn specaa_on_a_flat_plane_is_phong() {
    let h = Harness::new();
    // One normal everywhere (amplitude 0): the variance is 0, the lobe and its energy as in (1).
    let flat = RIPPLED_GRID.replace("amplitude = 0.004", "amplitude = 0.0");
    assert_ne!(flat, RIPPLED_GRID);
    let s = scene(&flat);
    for normals in [Normals::Linear, Normals::Quadratic] {
        let mut phong = ShadingOptions::new(Mode::Phong);
        phong.normals = normals;
        let (p, _, _) = h.render(&s, &phong, (96, 64));
        let (f, _, _) = h.render(&s, &specaa(normals), (96, 64));
        let worst = anisophong_tests::max_abs_difference(&p.radiance, &f.radiance);
        println!("flat plane, {normals}: max |specaa - phong| = {worst:.2e}");
        assert!(
            p.radiance.iter().any(|q| q[0] > 0.5),
            "the highlight is on the plane"
        );
        // Linear: the vertex normals are equal, so N is the same in every pixel and exactly
        // Phong's. Quadratic: the field's six weights sum to 1 only up to f32 rounding, so N
        // varies by an ulp and the lobe widens by ~1e-14: below one ulp of the radiance.
        let bound = if normals == Normals::Linear {
            0.0
        } else {
            1e-6
        };
        assert!(
            worst <= bound,
            "{normals}: specaa differs from phong by {worst}"
        );
    }
}

#[test]
fn specaa_matches_its_cpu_twin() {
    let h = Harness::new();
    let s = scene(include_str!("../scenes/specaa-twin.toml"));
    for normals in [Normals::Linear, Normals::Quadratic] {
        let o = specaa(normals);
        let (f, _, prepared) = h.render(&s, &o, (64, 64));
        let r = reference::render(&prepared, &o).unwrap();
        let interior = interior_mask(&r, 1);
        let (d, at) = max_diff(&f, &r, &interior);
        // The twin must see the widening: phong differs from it by much more.
        let mut phong = ShadingOptions::new(Mode::Phong);
        phong.normals = normals;
        let rp = reference::render(&prepared, &phong).unwrap();
        let widened = r
            .radiance
            .iter()
            .zip(&rp.radiance)
            .map(|(a, b)| (a[0] - b[0]).abs())
            .fold(0.0f32, f32::max);
        println!(
            "specaa {normals}: max |GPU - CPU| = {d:.2e} at {at} over {} pixels; max |specaa - phong| = {widened:.3}",
            count(&interior)
        );
        assert!(count(&interior) > 1000);
        assert!(widened > 0.01, "{normals}: the lobe was not widened");
        assert!(d < 2e-3, "{normals}: max difference {d} at pixel {at}");
    }
}
