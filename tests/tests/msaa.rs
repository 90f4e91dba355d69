//! `--msaa N`: coverage antialiasing with one shading per pixel per covering triangle. Fully
//! covered pixels equal the render without MSAA; a triangle's resolved coverage matches its
//! analytic area; the fragment shader runs at most 1.5x as often as without (counted by the
//! shaders themselves: lavapipe's pipeline statistic counts every covered sample); an
//! unsupported count gets one sentence. Validation is on throughout (the harness).
use anisophong::render::Instrumentation;
use anisophong::{prepare, Edge, FrameCount, Mode, Normals, ShadingOptions};
use anisophong_tests::sweeps;
use anisophong_tests::{scene, scenes_dir, Harness};
use glam::{DMat4, DVec2, DVec3};

const SPHERE: &str = include_str!("../scenes/msaa-sphere.toml");

fn modes() -> Vec<(String, ShadingOptions)> {
    let mut v = vec![
        ("gouraud".to_string(), ShadingOptions::new(Mode::Gouraud)),
        ("phong".to_string(), ShadingOptions::new(Mode::Phong)),
        ("specaa".to_string(), ShadingOptions::new(Mode::Specaa)),
    ];
    let mut q = ShadingOptions::new(Mode::Phong);
    q.normals = Normals::Quadratic;
    v.push(("phong quadratic".into(), q));
    for edge in Edge::ALL {
        for k in [1, 16] {
            let mut o = ShadingOptions::new(Mode::Aniso);
            (o.edge, o.samples) = (*edge, k);
            v.push((format!("aniso {edge} K={k}"), o.clone()));
            if k == 16 && *edge == Edge::Walk {
                // The whole footprint under MSAA (footprint_coverage applies with --msaa only:
                // `with_msaa` sets it).
                v.push((format!("aniso {edge} K={k} whole footprint"), o));
            }
        }
    }
    v
}

/// Mode `label`'s options `o` with `--msaa 4` (the whole footprint where its label says so).
fn with_msaa(label: &str, o: &ShadingOptions) -> ShadingOptions {
    let mut m = o.clone();
    m.msaa = 4;
    m.footprint_coverage = !label.ends_with("whole footprint");
    m
}

#[test]
fn fully_covered_pixels_equal_the_render_without_msaa() {
    let h = Harness::new();
    let s = scene(SPHERE);
    let size = (64, 64);
    for (label, o) in modes() {
        let p = prepare(&s, &o, Some(size)).unwrap();
        // Pixels whose square lies inside the one triangle its centre sees (the centre at
        // least 0.75 px, more than half the diagonal, from that triangle's edges): every
        // sample is covered by that triangle alone (a convex object: its front faces do not
        // overlap on the screen, its back faces are farther).
        let cpu =
            anisophong::eval::reference::render(&p, &ShadingOptions::new(Mode::Phong)).unwrap();
        let (single, _, _) = h.render(&s, &o, size);
        let m = with_msaa(&label, &o);
        let (multi, _, _) = h.render(&s, &m, size);
        let mut compared = 0;
        let mut worst = 0.0f32;
        for i in 0..single.radiance.len() {
            if cpu.radiance[i][3] == 0.0 || cpu.edge_distance_px[i] < 0.75 {
                continue;
            }
            compared += 1;
            for c in 0..4 {
                worst = worst.max((single.radiance[i][c] - multi.radiance[i][c]).abs());
            }
        }
        assert!(compared > 500, "{label}: only {compared} pixels compared");
        assert!(
            worst <= 1e-4,
            "{label}: fully covered pixels differ by {worst}"
        );
    }
}

/// Area of the part of the pixel square [x, x+1] x [y, y+1] inside the triangle `t`
/// (Sutherland-Hodgman clipping of the square by each edge, then the shoelace formula).
fn covered_area(t: &[DVec2; 3], x: f64, y: f64) -> f64 {
    let orient = (t[1] - t[0]).perp_dot(t[2] - t[0]).signum();
    let mut poly = vec![
        DVec2::new(x, y),
        DVec2::new(x + 1.0, y),
        DVec2::new(x + 1.0, y + 1.0),
        DVec2::new(x, y + 1.0),
    ];
    for i in 0..3 {
        let (a, b) = (t[i], t[(i + 1) % 3]);
        let side = |p: DVec2| orient * (b - a).perp_dot(p - a);
        let mut out = Vec::new();
        for j in 0..poly.len() {
            let (p, q) = (poly[j], poly[(j + 1) % poly.len()]);
            let (sp, sq) = (side(p), side(q));
            if sp >= 0.0 {
                out.push(p);
            }
            if (sp >= 0.0) != (sq >= 0.0) {
                out.push(p + (q - p) * (sp / (sp - sq)));
            }
        }
        poly = out;
        if poly.is_empty() {
            return 0.0;
        }
    }
    let n = poly.len();
    (0..n)
        .map(|j| poly[j].perp_dot(poly[(j + 1) % n]))
        .sum::<f64>()
        .abs()
        * 0.5
}

#[test]
fn a_triangles_resolved_coverage_matches_its_area() {
    let h = Harness::new();
    // One triangle facing the camera on z = 0, with edges at odd angles; the camera on the
    // z axis.
    let s = sweeps::one_object_scene(
        sweeps::triangle(
            [
                DVec3::new(-0.71, -0.52, 0.0),
                DVec3::new(0.83, -0.31, 0.0),
                DVec3::new(-0.05, 0.66, 0.0),
            ],
            [DVec3::Z; 3],
        ),
        sweeps::axis_camera(),
        vec![sweeps::light(DVec3::new(0.2, 0.3, 1.0))],
        sweeps::material(10.0),
        DMat4::IDENTITY,
    );
    let size = (48u32, 40u32);
    for mode in [Mode::Phong, Mode::Aniso] {
        let mut o = ShadingOptions::new(mode);
        o.msaa = 4;
        let p = prepare(&s, &o, Some(size)).unwrap();
        let (f, _, _) = h.render(&s, &o, size);
        // The triangle on the screen, from the f64 camera.
        let screen = anisophong::method::footprint::Screen::of(&p.camera, size.0, size.1);
        let o0 = &p.objects[0];
        let mv = p.view * o0.transform;
        let corner = |i: usize| {
            let v = mv.transform_point3(o0.mesh.positions[i]);
            DVec2::new(
                ((v.x / -v.z) / screen.sx + 1.0) * 0.5 * screen.width,
                (1.0 - (v.y / -v.z) / screen.sy) * 0.5 * screen.height,
            )
        };
        let t = [corner(0), corner(1), corner(2)];
        let (mut edge_pixels, mut sum, mut worst) = (0, 0.0, 0.0f64);
        for y in 0..size.1 {
            for x in 0..size.0 {
                let area = covered_area(&t, x as f64, y as f64);
                let alpha = f.radiance[(y * size.0 + x) as usize][3] as f64;
                let e = (alpha - area).abs();
                if area > 0.0 && area < 1.0 {
                    edge_pixels += 1;
                    sum += e;
                }
                worst = worst.max(e);
            }
        }
        let mean = sum / edge_pixels as f64;
        println!(
            "{mode}: {edge_pixels} edge pixels, mean |coverage - area| {mean:.4}, max {worst:.4}"
        );
        assert!(edge_pixels > 50, "{edge_pixels}");
        assert!(mean <= 1.0 / 8.0, "{mode}: mean coverage error {mean}");
        assert!(worst <= 3.0 / 8.0, "{mode}: coverage error {worst}");
    }
}

#[test]
fn msaa_shades_at_most_one_and_a_half_times_as_many_fragments() {
    let h = Harness::new();
    let counting = h.instrumented(Instrumentation {
        count_fragments: true,
        ..Default::default()
    });
    let teapot = anisophong::Scene::load(&scenes_dir().join("teapot.toml")).unwrap();
    let sphere = scene(SPHERE);
    for (name, s, size) in [
        ("teapot", &teapot, (512, 384)),
        ("sphere", &sphere, (96, 96)),
    ] {
        for (label, o) in modes() {
            let m = with_msaa(&label, &o);
            let p = prepare(s, &o, Some(size)).unwrap();
            let (_, one) = counting.render(&p, &o, FrameCount(1)).unwrap();
            let (_, four) = counting.render(&p, &m, FrameCount(1)).unwrap();
            let (a, b) = (
                one.counted_fragments.unwrap_or(0),
                four.counted_fragments.unwrap_or(0),
            );
            let ratio = b as f64 / a.max(1) as f64;
            let stat = |r: &anisophong::RenderStats| {
                r.pipeline.map_or(0, |p| p.fragment_shader_invocations)
            };
            println!(
                "{name} {label}: {a} -> {b} fragments counted ({ratio:.2}x); the pipeline \
                 statistic {} -> {}",
                stat(&one),
                stat(&four)
            );
            assert!(
                a > 1000,
                "{name} {label}: {a} fragments counted without MSAA"
            );
            assert!(
                ratio <= 1.5,
                "{name} {label}: {ratio:.2}x the fragments with --msaa 4"
            );
        }
    }
    drop(counting);
}

#[test]
fn an_unsupported_sample_count_names_the_device_and_its_counts() {
    let h = Harness::new();
    let s = scene(SPHERE);
    let limits = &h.renderer().gpu().properties.limits;
    let both = limits.framebuffer_color_sample_counts & limits.framebuffer_depth_sample_counts;
    for n in [2u32, 4, 8] {
        let mut o = ShadingOptions::new(Mode::Phong);
        o.msaa = n;
        let p = prepare(&s, &o, Some((16, 16))).unwrap();
        let r = h.renderer().render(&p, &o, FrameCount(1));
        if both.contains(anisophong::ash::vk::SampleCountFlags::from_raw(n)) {
            assert!(r.is_ok(), "--msaa {n}: {:?}", r.err());
        } else {
            let e = r.err().map(|e| e.to_string()).unwrap_or_default();
            assert!(
                e.contains(&format!("ShadingOptions::msaa {n}"))
                    && e.contains(&h.renderer().gpu().name)
                    && e.contains("supports 1"),
                "{e}"
            );
        }
    }
    let mut o = ShadingOptions::new(Mode::Phong);
    o.msaa = 3;
    assert!(o.validate().is_err());
    o.msaa = 4;
    o.mode = Mode::Ssaa;
    o.samples = 2;
    assert!(o.validate().is_err());
}
