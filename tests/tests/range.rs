//! The range the GPU's f32 holds (issue 38; engine/src/scene/range.rs): a scene just beyond a
//! bound is refused before any GPU work, in one sentence naming the object or light and the
//! value; at the bound every mode renders finite pixels (the lengths' bounds: the
//! `coordinate range` sweep of tests/tests/stability.rs; the radiance's: here); a frame whose
//! camera leaves the range is refused; and no read-back image with a NaN leaves the renderer.
use std::sync::Arc;

use anisophong::render::FrameInputs;
use anisophong::render::{FramePlan, Technique};
use anisophong::scene::range::{MAX_LENGTH, MAX_RADIANCE, MAX_VIEW_DISTANCE, MIN_EXTENT};
use anisophong::scene::{Camera, Falloff, Light, Scene};
use anisophong::{prepare, Edge, Mode, ShadingOptions};
use anisophong_tests::sweeps::{self, camera, light, material, one_object_scene, ripple};
use anisophong_tests::Harness;
use glam::{DMat4, DVec3};

/// The rippled square with its positions times `k`, placed back at unit size.
fn scaled(k: f64, cam: Camera, lights: Vec<Light>) -> Scene {
    let mut m = ripple(0.5, 8);
    for p in &mut m.positions {
        *p *= k;
    }
    // The mesh only, not the analytic surface it tessellates (the subdivision pre-pass would
    // place new vertices on that surface, at its own size).
    m.surface = None;
    one_object_scene(
        m,
        cam,
        lights,
        material(200.0),
        DMat4::from_scale(DVec3::splat(1.0 / k)),
    )
}

fn near_camera() -> Camera {
    let mut c = camera(
        DVec3::new(0.0, 0.3, 0.35),
        DVec3::ZERO,
        DVec3::Y,
        0.01,
        10.0,
    );
    c.fov_y_deg = 90.0;
    c
}

#[track_caller]
fn refusal(s: &Scene) -> String {
    prepare(s, &ShadingOptions::new(Mode::Aniso), None)
        .expect_err("refused")
        .to_string()
}

/// Every mode of the sweeps, gouraud, sample shading, forward MSAA, `--samples auto` and TAA.
fn every_mode() -> Vec<(String, ShadingOptions)> {
    let mut v: Vec<(String, ShadingOptions)> = sweeps::modes()
        .into_iter()
        .map(|(label, o, _)| (label, o))
        .collect();
    v.push(("gouraud".into(), ShadingOptions::new(Mode::Gouraud)));
    v.push((
        "sample-shading".into(),
        ShadingOptions::new(Mode::SampleShading),
    ));
    let mut msaa = ShadingOptions::new(Mode::Aniso);
    msaa.msaa = 4;
    v.push(("aniso msaa4".into(), msaa));
    let mut auto = ShadingOptions::new(Mode::Aniso);
    (auto.adaptive, auto.samples, auto.edge) = (true, 16, Edge::Walk);
    v.push(("aniso walk auto".into(), auto));
    let mut taa = ShadingOptions::new(Mode::Phong);
    taa.taa = Some(Default::default());
    v.push(("phong taa".into(), taa));
    v
}

#[test]
fn lengths_just_beyond_their_bounds_are_refused_in_one_sentence() {
    let (_, r) = anisophong::scene::range::bounding_sphere(&ripple(0.5, 8).positions);
    let extent = 2.0 * r;
    let lights = || vec![light(DVec3::new(0.3, 1.0, 0.5))];
    // The audit's scene: coordinates of 1e22, placed at unit size (NaN pixels with exit 0).
    let e = refusal(&scaled(1e22, near_camera(), lights()));
    assert!(
        e.contains("object 'sweep' (objects[0])")
            && e.contains("extent")
            && e.contains("beyond 2^30")
            && e.lines().count() == 1,
        "{e}"
    );
    // Just outside each bound (the sweep renders just inside them).
    let big = scaled(MAX_LENGTH * (1.0 + 1e-9) / extent, near_camera(), lights());
    assert!(refusal(&big).contains("beyond 2^30"));
    let small = scaled(MIN_EXTENT * (1.0 - 1e-9) / extent, near_camera(), lights());
    let e = refusal(&small);
    assert!(e.contains("below 2^-20") && e.contains("extent"), "{e}");
    // The eye 2^30 of the object's own units away (its units small in the world: an extent of
    // 2^20 placed at unit size, seen from 1448 world units), and just beyond.
    let k = (1u64 << 20) as f64 / extent;
    let at = |d: f64| {
        let mut c = camera(
            DVec3::new(0.0, 0.6 * d, 0.8 * d),
            DVec3::ZERO,
            DVec3::Y,
            1.0,
            2.0 * d,
        );
        c.fov_y_deg = 0.1;
        scaled(k, c, lights())
    };
    let d = MAX_LENGTH / k - r;
    let phong = ShadingOptions::new(Mode::Phong);
    assert!(prepare(&at(d * (1.0 - 1e-6)), &phong, None).is_ok());
    let e = refusal(&at(d * (1.0 + 1e-6)));
    assert!(
        e.contains("from the eye in its own coordinates") && e.contains("beyond 2^30"),
        "{e}"
    );
    // In view space: a light 2^60 from the eye.
    let beyond = Light::point(
        DVec3::new(MAX_VIEW_DISTANCE * 1.01, 0.0, 0.0),
        DVec3::ONE,
        Falloff::None,
    );
    let e = refusal(&scaled(1.0, near_camera(), vec![beyond]));
    assert!(e.contains("lights[0]") && e.contains("beyond 2^60"), "{e}");
}

/// A scene of the rippled square lit by `lights`, with no ambient light (so that its radiance
/// is proportional to the lights').
fn lit(lights: Vec<Light>) -> Scene {
    let mut s = scaled(1.0, near_camera(), lights);
    s.ambient = DVec3::ZERO;
    // kd + ks = 1: a light of intensity 2^60 reaches the bound exactly, and scales the image
    // by a power of two (exactly, in f32 as in f64).
    let m = &mut s.objects[0].material;
    (m.kd, m.ks) = (DVec3::splat(0.5), DVec3::splat(0.5));
    s
}

#[test]
fn radiance_at_its_bound_is_finite_in_every_mode_and_beyond_it_is_refused() {
    let dir = DVec3::new(0.3, 1.0, 0.5).normalize();
    let at_bound = MAX_RADIANCE;
    // Two lights each within the bound and their sum beyond it: the audit's case (inf).
    let e = refusal(&lit(vec![
        Light::directional(dir, DVec3::splat(at_bound * 0.51)),
        Light::directional(dir, DVec3::splat(at_bound * 0.51)),
    ]));
    assert!(
        e.contains("object 'sweep'") && e.contains("radiance") && e.contains("beyond 2^60"),
        "{e}"
    );
    // A point light counts with its largest falloff (10^4 at 1 cm).
    let point = Light::point(
        DVec3::new(0.0, 1.0, 0.0),
        DVec3::splat(at_bound * 2e-4),
        Falloff::InverseSquare { range: None },
    );
    assert!(refusal(&lit(vec![point])).contains("radiance"));
    // At the bound: finite everywhere, and the unit-intensity image times the intensity.
    let h = Harness::new();
    let bright = lit(vec![Light::directional(dir, DVec3::splat(at_bound))]);
    let unit = lit(vec![Light::directional(dir, DVec3::ONE)]);
    for (label, o) in every_mode() {
        let frames = |s: &Scene| {
            let p = prepare(s, &o, Some((48, 48))).unwrap_or_else(|e| panic!("{label}: {e}"));
            let r = h.renderer();
            let t = Technique::new(&o).unwrap();
            let up = r.upload(&Arc::new((*p).clone())).unwrap();
            let plan = FramePlan::still(if o.taa.is_some() { 4 } else { 1 });
            r.render_frames(&up, &t, &plan)
                .unwrap_or_else(|e| panic!("{label}: {e}"))
                .0
        };
        let (b, u) = (frames(&bright), frames(&unit));
        let mut lit_pixels = 0;
        for (p, q) in b.radiance.iter().zip(&u.radiance) {
            assert!(p.iter().all(|c| c.is_finite()), "{label}: {p:?}");
            // `--samples auto` picks K by an error in absolute radiance units: brighter, it
            // takes more samples, so its image is not the dim one scaled.
            for c in 0..3 {
                if q[c] > 1e-3 && !o.adaptive {
                    lit_pixels += 1;
                    let rel = (p[c] as f64 / at_bound - q[c] as f64).abs() / q[c] as f64;
                    assert!(rel < 1e-6, "{label}: {} against {}", p[c], q[c]);
                }
            }
        }
        assert!(o.adaptive || lit_pixels > 1000, "{label}: {lit_pixels}");
    }
}

#[test]
fn a_frame_whose_camera_leaves_the_range_is_refused_before_it_is_recorded() {
    let lights = vec![light(DVec3::new(0.3, 1.0, 0.5))];
    let (_, r) = anisophong::scene::range::bounding_sphere(&ripple(0.5, 8).positions);
    // An extent of 2^20 at unit size: 2^30 of its units are 1448 world units.
    let k = (1u64 << 20) as f64 / (2.0 * r);
    let s = scaled(k, near_camera(), lights);
    let p = prepare(&s, &ShadingOptions::new(Mode::Phong), None).unwrap();
    // The scene's own camera is within range; one 2000 units away is 1.5e9 of the object's
    // units from it.
    assert!(FrameInputs::camera(&p.camera).check(&p).is_ok());
    let mut away = p.camera.clone();
    away.eye = DVec3::new(0.0, 0.0, 2000.0);
    let e = FrameInputs::camera(&away)
        .check(&p)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("this frame's camera") && e.contains("object 'sweep'"),
        "{e}"
    );
}
