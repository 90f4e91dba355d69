//! Numerical stability at the extremes (the sweeps of tests/sweeps.rs): no NaN or infinity
//! anywhere, and the GPU within stated bounds of the f64 twin.
use anisophong_tests::sweeps::{self, Row};
use anisophong_tests::Harness;

fn check(rows: &[Row], bound: impl Fn(&Row) -> Option<f64>) {
    for r in rows {
        println!(
            "{:<16} {:<36} {:<24} finite {} cpu {:?} max err {:?} with silhouettes {:?} covered {}",
            r.sweep, r.case, r.mode, r.finite, r.cpu_finite, r.max_err, r.edge_err, r.covered
        );
    }
    for r in rows {
        assert!(
            r.finite,
            "{} {} {}: non-finite GPU pixel",
            r.sweep, r.case, r.mode
        );
        assert_ne!(
            r.cpu_finite,
            Some(false),
            "{} {} {}: non-finite CPU pixel",
            r.sweep,
            r.case,
            r.mode
        );
        if let (Some(b), Some(e)) = (bound(r), r.max_err) {
            assert!(
                e <= b,
                "{} {} {}: |GPU - f64| = {e} > {b}",
                r.sweep,
                r.case,
                r.mode
            );
        }
        if let (Some(b), Some(e)) = (bound(r), r.edge_err) {
            assert!(
                e <= b,
                "{} {} {}: |GPU - f64| = {e} > {b}, silhouette pixels included",
                r.sweep,
                r.case,
                r.mode
            );
        }
    }
}

#[test]
fn viewing_angle_sweep() {
    let h = Harness::new();
    let mut rows = Vec::new();
    sweeps::viewing_angle(h.renderer(), &mut rows);
    check(&rows, |r| {
        let deg: f64 = r
            .case
            .split(' ')
            .next()
            .and_then(|d| d.parse().ok())
            .unwrap_or(90.0);
        Some(if deg <= 85.0 { 2e-3 } else { 5e-3 })
    });
}

#[test]
fn triangle_size_and_sliver_sweep() {
    let h = Harness::new();
    let mut rows = Vec::new();
    sweeps::triangle_size(h.renderer(), &mut rows);
    check(&rows, |_| Some(2e-3));
    // Every triangle from 0.1 px up, and every sliver, covers pixels (1e-3 px is below the
    // rasteriser's sub-pixel grid and covers none). SSAA, and the deferred walk at 0.1 px,
    // cover a pixel by their samples' hits: a 0.1 px triangle falls between all 16 of the
    // walk's (as the twin's: coverage 0), with visibility samples too (a sample that sees it
    // adds a candidate, not a footprint sample that hits it).
    for r in &rows {
        let walk_tiny = r.mode.starts_with("deferred aniso walk") && r.case == "1e-1 px";
        if r.case != "1e-3 px" && !r.mode.starts_with("ssaa") && !walk_tiny {
            assert!(
                r.covered > 0,
                "{} {} {}: covers no pixel",
                r.sweep,
                r.case,
                r.mode
            );
        }
    }
}

#[test]
fn coordinate_range_sweep() {
    let h = Harness::new();
    let mut rows = Vec::new();
    sweeps::coordinate_range(h.renderer(), &mut rows);
    // At the bounds of scene/range.rs every mode is finite and agrees with its f64 twin as at
    // unit size.
    check(&rows, |_| Some(2e-3));
    assert!(rows.iter().all(|r| r.covered > 500), "{rows:?}");
}

#[test]
fn far_from_origin_sweep() {
    let h = Harness::new();
    let mut rows = Vec::new();
    sweeps::far_from_origin(h.renderer(), &mut rows);
    // The model-view matrix is composed in f64 and only the camera-relative result reaches
    // the GPU, so translation costs nothing.
    check(&rows, |_| Some(2e-3));
    assert!(rows.iter().all(|r| r.covered > 500));
}

#[test]
fn vertex_normal_sweep() {
    let h = Harness::new();
    let mut rows = Vec::new();
    sweeps::normals(h.renderer(), &mut rows);
    check(&rows, |_| Some(2e-3));
}

#[test]
fn shading_extremes_sweep() {
    let h = Harness::new();
    let mut rows = Vec::new();
    sweeps::shading(h.renderer(), &mut rows);
    // pow(N.H, n) amplifies the f32 rounding of N.H (2^-24 relative) by n: the bound grows
    // with the shininess as 2e-3 + n * 2^-23.
    check(&rows, |r| {
        let n: f64 = r
            .case
            .strip_prefix("n = ")
            .and_then(|n| n.parse().ok())
            .unwrap_or(0.0);
        Some(2e-3 + n * 2f64.powi(-23))
    });
}

#[test]
fn near_far_sweep() {
    let h = Harness::new();
    let mut rows = Vec::new();
    sweeps::clip_planes(h.renderer(), &mut rows);
    check(&rows, |_| Some(2e-3));
}

#[test]
fn barycentric_forms_in_f32() {
    let rows = sweeps::barycentric_forms();
    for r in &rows {
        println!("aspect {:e} delta {:e}: robust {:.3} paper {:.3} paper+eps {:.3} nan-without-clamp {:.3}", r.aspect, r.delta, r.robust, r.paper, r.paper_eps, r.paper_nan_without_clamp);
    }
    // On a well-shaped triangle both forms (the paper's with its epsilon) are right down to
    // 1e-3 heights from the edge; the signed form is right at a tenth of the height up to an
    // aspect ratio of 1e5 (at 1e6 that is 1e-7 of the triangle's size: f32's resolution).
    for r in rows.iter().filter(|r| r.delta >= 1e-3 && r.aspect == 1.0) {
        assert_eq!((r.robust, r.paper_eps), (0.0, 0.0), "{r:?}");
    }
    for r in rows.iter().filter(|r| r.delta >= 1e-1 && r.aspect <= 1e5) {
        assert_eq!(r.robust, 0.0, "{r:?}");
    }
    // The signed form is right wherever the point is at least 1e-6 of the triangle's size
    // (delta / aspect) from the edge, on every aspect ratio.
    for r in rows.iter().filter(|r| r.delta / r.aspect >= 1e-6) {
        assert!(r.robust == 0.0, "{r:?}");
    }
    // The paper's form fails near edges: somewhere it misclassifies more than the signed form.
    assert!(rows.iter().any(|r| r.paper_eps > r.robust + 0.1));
    // The clamp at 0 is needed: without it some coordinates come out NaN.
    assert!(rows.iter().any(|r| r.paper_nan_without_clamp > 0.0));
}

#[test]
fn anisotropy_clamp_cost() {
    let h = Harness::new();
    let rows = sweeps::anisotropy_clamp_cost(h.renderer());
    for r in &rows {
        println!(
            "max anisotropy {:e}: interior RMSE vs disk truth {:.5}",
            r.max_anisotropy, r.rmse
        );
        assert!(r.finite && r.rmse.is_finite());
    }
    // The clamp is active here (a tight one changes the image), and the default (64) costs at
    // most 10% over no clamp at all.
    let (tight, default, off) = (rows[0].rmse, rows[2].rmse, rows[3].rmse);
    assert!(tight != off, "clamp 4: {tight}, none: {off}");
    assert!(default <= off * 1.1, "clamp 64: {default}, none: {off}");
}

#[test]
fn walking_sweep() {
    let h = Harness::new();
    let mut rows = Vec::new();
    sweeps::walking(h.renderer(), &mut rows);
    check(&rows, |_| Some(2e-3));
    assert!(rows.iter().all(|r| r.covered > 500), "{rows:?}");
}

/// The deferred candidate walk's extremes: 9 different candidates, sub-pixel triangles at a
/// grazing view, a pixel with the background on every side; every mode finite and within
/// 2e-3 of its twin, and the twin saw what each case is for.
#[test]
fn candidate_sweep() {
    use anisophong::{Edge, Mode, RenderPath, ShadingOptions};
    let h = Harness::new();
    let mut rows = Vec::new();
    sweeps::candidates(h.renderer(), &mut rows);
    check(&rows, |_| Some(2e-3));
    let mut o = ShadingOptions::new(Mode::Aniso);
    (o.samples, o.edge, o.pipeline) = (16, Edge::Walk, RenderPath::Deferred);
    for (case, scene, size) in sweeps::candidate_scenes() {
        let p = anisophong::prepare(&scene, &o, Some(size)).unwrap_or_else(|e| panic!("{e}"));
        let c = anisophong::eval::reference::render(&p, &o)
            .unwrap_or_else(|e| panic!("{e}"))
            .candidates;
        println!("{case}: {c:?}");
        match case {
            "background on every side" => {
                assert!(
                    c.pixels >= 9 && c.max_candidates == 1 && c.background > 0,
                    "{c:?}"
                )
            }
            _ => assert!(c.max_candidates == 9 && c.walks > 0, "{case}: {c:?}"),
        }
    }
    let walk = |case: &str| {
        rows.iter()
            .find(|r| r.case == case && r.mode == "deferred aniso walk")
            .map(|r| r.covered)
    };
    // The lone triangle is footprint-shaded in the pixels around it too.
    assert!(
        walk("background on every side").is_some_and(|c| c > 1),
        "{rows:?}"
    );
}
