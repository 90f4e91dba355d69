//! Numerical-stability sweeps: each case renders on the GPU (f32) and with the CPU f64 twin of
//! the same mode, and records whether every pixel is finite and how far the two are apart.
//! `tests/tests/stability.rs` asserts bounds on these rows; `stability-report` writes them to
//! docs/stability.md.
use std::sync::Arc;

use anisophong::eval::reference;
use anisophong::scene::mesh::Mesh;
use anisophong::scene::{Camera, Falloff, Light, Material, Object};
use anisophong::{
    prepare, Edge, Footprint, Frame, FrameCount, Mode, Normals, Renderer, Scene, ShadingOptions,
};
use glam::{DMat4, DVec3};

/// One case of one sweep, for one mode.
#[derive(Clone, Debug)]
pub struct Row {
    pub sweep: &'static str,
    pub case: String,
    pub mode: String,
    /// Every GPU pixel is finite.
    pub finite: bool,
    /// Every CPU-twin pixel is finite (None: the mode has no CPU twin).
    pub cpu_finite: Option<bool>,
    /// Max |GPU - CPU f64| over pixels away from silhouettes and triangle edges (None: no
    /// twin, or no such pixel).
    pub max_err: Option<f64>,
    /// For a one-triangle scene: the same, silhouette pixels included (every pixel both
    /// cover with its centre 1/50 px from the edges; a sliver has no other pixel).
    pub edge_err: Option<f64>,
    /// Covered pixels on the GPU.
    pub covered: usize,
}

pub fn material(shininess: f64) -> Material {
    Material {
        ka: DVec3::splat(0.1),
        kd: DVec3::new(0.5, 0.5, 0.6),
        ks: DVec3::splat(0.6),
        shininess,
        double_sided: true,
    }
}

pub fn light(dir: DVec3) -> Light {
    Light::directional(dir.normalize(), DVec3::ONE)
}

pub fn one_object_scene(
    mesh: Mesh,
    camera: Camera,
    lights: Vec<Light>,
    m: Material,
    transform: DMat4,
) -> Scene {
    Scene {
        path: "sweep".into(),
        width: 64,
        height: 64,
        camera,
        ambient: DVec3::splat(0.1),
        lights,
        objects: vec![Object {
            name: "sweep".into(),
            mesh: Arc::new(mesh),
            transform,
            material: m,
            texture: None,
            spin: None,
        }],
        notes: Vec::new(),
    }
}

/// The per-pixel modes the sweeps run: (label, options, has a CPU twin).
pub fn modes() -> Vec<(String, ShadingOptions, bool)> {
    let mut v = Vec::new();
    v.push(("phong".to_string(), ShadingOptions::new(Mode::Phong), true));
    let mut q = ShadingOptions::new(Mode::Phong);
    q.normals = Normals::Quadratic;
    v.push(("phong quadratic".to_string(), q, true));
    for edge in Edge::ALL {
        for fp in Footprint::ALL {
            let mut o = ShadingOptions::new(Mode::Aniso);
            o.samples = 16;
            o.edge = *edge;
            o.footprint = *fp;
            v.push((format!("aniso {edge} {fp}"), o, true));
        }
    }
    // Walking's other fallbacks (the default, enlarged, is above): drop, and extrapolate, which
    // shades the last triangle's coordinates and so depends on where a walk ended.
    for fallback in [
        anisophong::WalkFallback::Drop,
        anisophong::WalkFallback::Extrapolate,
    ] {
        let mut o = ShadingOptions::new(Mode::Aniso);
        o.samples = 16;
        (o.edge, o.walk_fallback) = (Edge::Walk, fallback);
        v.push((format!("aniso walk jacobian {fallback}"), o, true));
    }
    // Walking with a silhouette's rays given to the fallback rather than the crest.
    let mut o = ShadingOptions::new(Mode::Aniso);
    o.samples = 16;
    (o.edge, o.walk_silhouette) = (Edge::Walk, anisophong::WalkSilhouette::Fallback);
    v.push(("aniso walk jacobian silhouette fallback".into(), o, true));
    // The storage stage (no geometry stage) on the default policy, the enlarged one with the
    // exact footprint, and Phong with the quadratic field.
    for (edge, fp) in [
        (Edge::Hybrid, Footprint::Jacobian),
        (Edge::Enlarged, Footprint::Exact),
    ] {
        let mut o = ShadingOptions::new(Mode::Aniso);
        o.samples = 16;
        (o.edge, o.footprint, o.stage) = (edge, fp, anisophong::Stage::Storage);
        v.push((format!("aniso {edge} {fp} storage"), o, true));
    }
    let mut qs = ShadingOptions::new(Mode::Phong);
    qs.normals = Normals::Quadratic;
    qs.stage = anisophong::Stage::Storage;
    v.push(("phong quadratic storage".to_string(), qs, true));
    v.push((
        "specaa".to_string(),
        ShadingOptions::new(Mode::Specaa),
        true,
    ));
    let mut s = ShadingOptions::new(Mode::Ssaa);
    s.samples = 2;
    v.push(("ssaa 2x2".to_string(), s, false));
    // The deferred pipeline: Phong and hybrid (the forward twin: the same image where the
    // centre is covered), and the candidate walk (its own twin, eval/deferred.rs).
    for (label, edge, k) in [
        ("deferred phong quadratic", Edge::Hybrid, 1),
        ("deferred aniso hybrid", Edge::Hybrid, 16),
        ("deferred aniso walk", Edge::Walk, 16),
    ] {
        let mut o = ShadingOptions::new(if k == 1 { Mode::Phong } else { Mode::Aniso });
        (o.samples, o.edge, o.pipeline) = (k, edge, anisophong::RenderPath::Deferred);
        if k == 1 {
            o.normals = Normals::Quadratic;
        }
        v.push((label.to_string(), o, true));
    }
    // And the candidate walk with 4 visibility samples (`--msaa 4`: their triangles join the
    // candidates).
    let mut o = ShadingOptions::new(Mode::Aniso);
    (o.samples, o.edge, o.pipeline, o.msaa) = (16, Edge::Walk, anisophong::RenderPath::Deferred, 4);
    v.push(("deferred aniso walk msaa4".to_string(), o, true));
    // And as wavefront passes (render/wavefront.rs), which the twin follows as it follows the
    // fused pass.
    let mut o = ShadingOptions::new(Mode::Aniso);
    (o.samples, o.edge, o.pipeline) = (16, Edge::Walk, anisophong::RenderPath::Deferred);
    o.deferred_passes = anisophong::DeferredPasses::Wavefront;
    v.push(("deferred aniso walk wavefront".to_string(), o, true));
    v
}

fn finite(f: &[[f32; 4]]) -> bool {
    f.iter().all(|p| p.iter().all(|c| c.is_finite()))
}

thread_local! {
    static ONLY: std::cell::RefCell<Option<String>> = const { std::cell::RefCell::new(None) };
}

/// Run only the cases named `case` (None: all) in the sweeps called on this thread: a guard
/// check re-runs the one case that needs its guard.
pub fn only_case(case: Option<&str>) {
    ONLY.with(|o| *o.borrow_mut() = case.map(str::to_string));
}

/// Render one case in every mode.
pub fn run_case(
    r: &Renderer,
    sweep: &'static str,
    case: &str,
    scene: &Scene,
    size: (u32, u32),
    rows: &mut Vec<Row>,
) {
    if ONLY.with(|o| o.borrow().as_deref().is_some_and(|only| only != case)) {
        return;
    }
    for (label, o, twin) in modes() {
        let row = match render_pair(r, scene, &o, size, twin) {
            Ok((frame, cpu)) => {
                let covered = frame.radiance.iter().filter(|p| p[3] > 0.0).count();
                let one_triangle =
                    scene.objects.len() == 1 && scene.objects[0].mesh.indices.len() == 1;
                let (cpu_finite, max_err, edge_err) = match &cpu {
                    Some(c) => (
                        Some(finite(&c.radiance)),
                        max_err(&frame, c, true),
                        one_triangle.then(|| max_err(&frame, c, false)).flatten(),
                    ),
                    None => (None, None, None),
                };
                Row {
                    sweep,
                    case: case.to_string(),
                    mode: label,
                    finite: finite(&frame.radiance),
                    cpu_finite,
                    max_err,
                    edge_err,
                    covered,
                }
            }
            Err(e) => panic!("{sweep} {case} {label}: {e}"),
        };
        rows.push(row);
    }
}

fn render_pair(
    r: &Renderer,
    scene: &Scene,
    o: &ShadingOptions,
    size: (u32, u32),
    twin: bool,
) -> anisophong::Result<(Frame, Option<reference::ReferenceImage>)> {
    let p = prepare(scene, o, Some(size))?;
    let (frame, _) = r.render(&p, o, FrameCount(1))?;
    let cpu = if twin {
        Some(reference::render(&p, o)?)
    } else {
        None
    };
    Ok((frame, cpu))
}

/// Max difference over pixels both renderers cover, 1/50 px from triangle edges and, if
/// `interior`, 1 px from the CPU's silhouettes.
fn max_err(gpu: &Frame, cpu: &reference::ReferenceImage, interior: bool) -> Option<f64> {
    let (w, h) = (cpu.width as i32, cpu.height as i32);
    let cov = |x: i32, y: i32| {
        x >= 0 && y >= 0 && x < w && y < h && cpu.radiance[(y * w + x) as usize][3] > 0.0
    };
    let mut worst: Option<f64> = None;
    for y in 0..h {
        for x in 0..w {
            let i = (y * w + x) as usize;
            let inside = if interior {
                (-1..=1).all(|dy| (-1..=1).all(|dx| cov(x + dx, y + dy)))
            } else {
                cov(x, y)
            };
            if !inside || gpu.radiance[i][3] == 0.0 || cpu.edge_distance_px[i] <= 0.02 {
                continue;
            }
            let d = (0..3)
                .map(|c| (gpu.radiance[i][c] as f64 - cpu.radiance[i][c] as f64).abs())
                .fold(0.0, f64::max);
            let d = if d.is_nan() { f64::INFINITY } else { d };
            worst = Some(worst.map_or(d, |w: f64| w.max(d)));
        }
    }
    worst
}

/// The point `height` in front of (+z) where the centre of pixel `px` of a `size` image
/// from `cam` (on the z axis, looking down -z with y up) meets the plane z = 0.
fn above_pixel(cam: &Camera, px: (u32, u32), size: (u32, u32), height: f64) -> DVec3 {
    let (sx, sy) = cam.ray_scale(size.0, size.1);
    let ndc = |p: u32, side: u32| 2.0 * (p as f64 + 0.5) / side as f64 - 1.0;
    let eye = cam.eye;
    let t = eye.z;
    DVec3::new(
        eye.x + t * ndc(px.0, size.0) * sx,
        eye.y - t * ndc(px.1, size.1) * sy,
        height,
    )
}

/// A gently rippled square (normals vary a little) of half-width `size` in the XZ plane.
pub fn ripple(size: f64, segments: u32) -> Mesh {
    ripple_with(size, segments, 0.004 * size)
}

/// A rippled square with ripples of the given amplitude (3 waves across).
pub fn ripple_with(size: f64, segments: u32, amplitude: f64) -> Mesh {
    let p = anisophong::scene::builtin::BuiltinParams {
        segments: Some(segments),
        size: Some(size),
        amplitude: Some(amplitude),
        waves: Some(3.0),
        minor: None,
    };
    anisophong::scene::builtin::build("wavy-plane", &p, "sweep").expect("builtin")
}

/// A one-triangle mesh with the given vertex normals.
pub fn triangle(p: [DVec3; 3], n: [DVec3; 3]) -> Mesh {
    Mesh {
        positions: p.to_vec(),
        normals: n.to_vec(),
        position_ids: vec![0, 1, 2],
        indices: vec![[0, 1, 2]],
        ..Default::default()
    }
}

/// The camera of the one-triangle sweeps: on the z axis at 2.2, looking at the origin.
pub fn axis_camera() -> Camera {
    camera(
        DVec3::new(0.0, 0.0, 2.2),
        DVec3::ZERO,
        DVec3::Y,
        0.01,
        100.0,
    )
}

pub fn camera(eye: DVec3, target: DVec3, up: DVec3, near: f64, far: f64) -> Camera {
    Camera {
        eye,
        target,
        up,
        fov_y_deg: 40.0,
        near,
        far,
    }
}

/// Viewing angle from 0 to 89.999 degrees off the normal of a large plane that fills the view;
/// the case names the footprint's anisotropy (axis ratio) at the centre pixel.
pub fn viewing_angle(r: &Renderer, rows: &mut Vec<Row>) {
    use anisophong::method::footprint::{backproject, ellipse_axes, plane_jacobian, Screen};
    for deg in [0.0, 30.0, 60.0, 80.0, 85.0, 89.0, 89.9, 89.99, 89.999] {
        let t = f64::to_radians(deg);
        let eye = DVec3::new(0.0, 2.0 * t.cos(), 2.0 * t.sin());
        let cam = camera(eye, DVec3::ZERO, DVec3::new(0.0, 0.0, -1.0), 0.01, 1000.0);
        // Ripples of slope 1e-4: the surface's angle to the eye is the sweep's angle.
        let s = one_object_scene(
            ripple_with(100.0, 64, 1e-3),
            cam.clone(),
            vec![light(DVec3::new(0.3, 1.0, 0.5))],
            material(200.0),
            DMat4::IDENTITY,
        );
        // The centre pixel's footprint, from the f64 footprint code.
        let view = cam.view();
        // 65 x 65: the centre pixel's ray is the optical axis.
        let screen = Screen::of(&cam, 65, 65);
        let nh = view.transform_vector3(DVec3::Y).normalize();
        let a = view.transform_point3(DVec3::ZERO);
        let s0 = glam::DVec2::new(32.5, 32.5);
        let ratio = backproject(&screen, s0, a, nh).map_or(f64::INFINITY, |p0| {
            let (major, minor) = ellipse_axes(plane_jacobian(&screen, s0, p0, nh), 1.0);
            major / minor
        });
        run_case(
            r,
            "viewing angle",
            &format!("{deg} deg (anisotropy {ratio:.1e})"),
            &s,
            (65, 65),
            rows,
        );
    }
}

/// What the anisotropy clamp costs: aniso (exact footprint, K = 16) on a grazing rippled plane
/// against a 32 x 32-sample disk truth, for clamps of 4, 16, 64 and none.
#[derive(Clone, Debug)]
pub struct ClampRow {
    pub max_anisotropy: f64,
    pub rmse: f64,
    pub finite: bool,
}

pub fn anisotropy_clamp_cost(r: &Renderer) -> Vec<ClampRow> {
    use anisophong::eval::truth::{self, Filter, TruthNormals, TruthOptions};
    let p = anisophong::scene::builtin::BuiltinParams {
        segments: Some(16),
        size: Some(3.0),
        amplitude: Some(0.03),
        waves: Some(2.0),
        minor: None,
    };
    let mesh = anisophong::scene::builtin::build("wavy-plane", &p, "sweep").expect("builtin");
    let cam = camera(
        DVec3::new(0.0, 0.12, 2.0),
        DVec3::new(0.0, 0.0, -1.0),
        DVec3::Y,
        0.05,
        100.0,
    );
    let s = one_object_scene(
        mesh,
        cam,
        vec![light(DVec3::new(0.0, 0.35, -1.0))],
        material(800.0),
        DMat4::IDENTITY,
    );
    let mut base = ShadingOptions::new(Mode::Aniso);
    base.footprint = Footprint::Exact;
    let prepared = prepare(&s, &base, Some((80, 48))).expect("prepare");
    let t = TruthOptions {
        spp: 32 * 32,
        filter: Filter::Disk,
        normals: TruthNormals::Quadratic,
        jitter: false,
        seed: 1,
        radius: base.radius,
    };
    let truth = truth::render(&prepared, &t, false).expect("truth");
    let truth = Frame {
        width: truth.width,
        height: truth.height,
        radiance: truth.radiance,
    };
    let mut rows = Vec::new();
    for m in [4.0, 16.0, 64.0, f64::INFINITY] {
        let mut o = base.clone();
        o.max_anisotropy = m;
        let (f, _) = r.render(&prepared, &o, FrameCount(1)).expect("render");
        let metrics = anisophong::eval::metrics::compare(&f, &truth);
        rows.push(ClampRow {
            max_anisotropy: m,
            rmse: metrics.interior_rmse,
            finite: finite(&f.radiance),
        });
    }
    rows
}

/// Triangle sizes from 1e-3 to 1e4 pixels, and slivers of aspect ratio 1e1 to 1e7.
pub fn triangle_size(r: &Renderer, rows: &mut Vec<Row>) {
    // At distance 2 with fov 40 on 64 px, one pixel is 2 * 2 * tan(20 deg) / 64 world units.
    let px = 4.0 * 20f64.to_radians().tan() / 64.0;
    let cam = camera(
        DVec3::new(0.0, 0.0, 2.0),
        DVec3::ZERO,
        DVec3::Y,
        0.01,
        100.0,
    );
    let tri = |a: DVec3, b: DVec3, c: DVec3| {
        let n = [
            DVec3::new(0.2, 0.1, 1.0),
            DVec3::new(-0.1, 0.2, 1.0),
            DVec3::new(0.0, -0.2, 1.0),
        ];
        triangle([a, b, c], n.map(|v| v.normalize()))
    };
    // One triangle under the axis camera and one light, run as the sweep's case `label`.
    let flat = |rows: &mut Vec<Row>, sweep: &'static str, label: &str, m| {
        let lights = vec![light(DVec3::new(0.2, 0.3, 1.0))];
        let s = one_object_scene(m, cam.clone(), lights, material(100.0), DMat4::IDENTITY);
        run_case(r, sweep, label, &s, (64, 64), rows);
    };
    // The centre of pixel (32, 32): the image centre is a pixel corner; y is up in the world.
    let centre = DVec3::new(0.5 * px, -0.5 * px, 0.0);
    // Each triangle contains that pixel centre, so that even the smallest covers a pixel when
    // the rasteriser can resolve it at all (below its sub-pixel grid, 1/256 px on lavapipe, a
    // triangle snaps to a point and covers nothing).
    for size in [1e-3, 1e-1, 1.0, 10.0, 1e2, 1e3, 1e4] {
        let h = size * px;
        let m = tri(
            centre + DVec3::new(-h * 0.5, -h * 0.4, 0.0),
            centre + DVec3::new(h * 0.5, -h * 0.4, 0.0),
            centre + DVec3::new(0.1 * h, h * 0.6, 0.0),
        );
        flat(rows, "triangle size", &format!("{size:e} px"), m);
    }
    // Slivers 0.2 px high and 0.2 aspect px long, straddling the row of pixel centres through
    // `centre` (they cover it over the middle third of their length, clipped to the image).
    for aspect in [1e1, 1e3, 1e5, 1e7] {
        let h = 0.2 * px;
        let w = h * aspect;
        let m = tri(
            centre + DVec3::new(-w * 0.5, -h / 3.0, 0.0),
            centre + DVec3::new(w * 0.5, -h / 3.0, 0.0),
            centre + DVec3::new(0.0, 2.0 * h / 3.0, 0.0),
        );
        flat(rows, "sliver", &format!("aspect {aspect:e}"), m);
    }
}

/// The object and the camera translated together far from the origin.
pub fn far_from_origin(r: &Renderer, rows: &mut Vec<Row>) {
    for t in [0.0, 1e3, 1e4, 1e5, 1e6, 1e7] {
        let off = DVec3::new(t, 0.5 * t, -0.25 * t);
        let cam = camera(off + DVec3::new(0.0, 1.2, 1.6), off, DVec3::Y, 0.01, 100.0);
        let s = one_object_scene(
            ripple(1.0, 8),
            cam,
            vec![light(DVec3::new(0.3, 1.0, 0.5))],
            material(200.0),
            DMat4::from_translation(off),
        );
        run_case(
            r,
            "far from origin",
            &format!("translation {t:e}"),
            &s,
            (64, 64),
            rows,
        );
    }
}

/// The rippled square scaled so that its extent (its bounding sphere's diameter, in its own
/// coordinates) is `extent`, placed by the object's scale at its unit size in the world.
fn ripple_of_extent(extent: f64) -> (Mesh, DMat4) {
    let mut m = ripple(0.5, 8);
    let (_, r) = anisophong::scene::range::bounding_sphere(&m.positions);
    let k = extent / (2.0 * r);
    for p in &mut m.positions {
        *p *= k;
    }
    // The mesh only, not the analytic surface it tessellates (the subdivision pre-pass would
    // place new vertices on that surface, at its own size).
    m.surface = None;
    (m, DMat4::from_scale(DVec3::splat(1.0 / k)))
}

/// The range the GPU's f32 holds (scene/range.rs), at its bounds: an object whose extent in
/// its own coordinates is the largest (2^30) and the smallest (2^-20) accepted, each seen from
/// as near and as far as its bounds allow; and one whose farthest point is 2^30 of its own
/// units from the eye (the smallest extent seen from 1020 world units through a 0.08 degree
/// field of view). Each renders the same rippled square as at unit size, in every mode.
/// Just beyond each bound the scene is refused (tests/tests/range.rs).
pub fn coordinate_range(r_: &Renderer, rows: &mut Vec<Row>) {
    use anisophong::scene::range::{MAX_LENGTH, MIN_EXTENT};
    // 1e-9 inside each bound: the bounding sphere is recomputed from the scaled positions.
    let lights = || vec![light(DVec3::new(0.3, 1.0, 0.5))];
    for (case, extent) in [
        ("extent 2^30", MAX_LENGTH * (1.0 - 1e-9)),
        ("extent 1", 1.0),
        ("extent 2^-20", MIN_EXTENT * (1.0 + 1e-9)),
    ] {
        let (mesh, transform) = ripple_of_extent(extent);
        // Within half its extent of its centre, so that its farthest point is within 2^30 of
        // its units from the eye at the largest extent.
        let cam = camera(
            DVec3::new(0.0, 0.3, 0.35),
            DVec3::ZERO,
            DVec3::Y,
            0.01,
            10.0,
        );
        let mut cam = cam;
        cam.fov_y_deg = 90.0;
        let s = one_object_scene(mesh, cam, lights(), material(200.0), transform);
        run_case(r_, "coordinate range", case, &s, (64, 64), rows);
    }
    // Object units small in the world (an extent of 2^20 placed at unit size), seen from
    // 2^30 of them: 1448 world units, through a field of view the square fills.
    let (mesh, transform) = ripple_of_extent((1u64 << 20) as f64);
    let unit = 1.0 / transform.x_axis.x;
    let r = anisophong::scene::range::bounding_sphere(&mesh.positions).1 / unit;
    let d = (MAX_LENGTH / unit - r) * (1.0 - 1e-6);
    let mut cam = camera(
        DVec3::new(0.0, 0.6 * d, 0.8 * d),
        DVec3::ZERO,
        DVec3::Y,
        1.0,
        2.0 * d,
    );
    cam.fov_y_deg = 2.0 * (0.75 / d).atan().to_degrees();
    let s = one_object_scene(mesh, cam, lights(), material(200.0), transform);
    run_case(
        r_,
        "coordinate range",
        "2^30 of its units from the eye (extent 2^20 at 1448)",
        &s,
        (64, 64),
        rows,
    );
}

/// Vertex normals equal, opposite, nearly opposite, non-unit.
pub fn normals(r: &Renderer, rows: &mut Vec<Row>) {
    let cam = axis_camera();
    let cases: [(&str, [DVec3; 3]); 4] = [
        ("equal", [DVec3::Z; 3]),
        (
            "opposite (N1.N2 = -1)",
            [DVec3::Z, -DVec3::Z, DVec3::new(0.0, 0.6, 0.8)],
        ),
        (
            "nearly opposite (-1 + 1e-7)",
            [
                DVec3::Z,
                DVec3::new((2e-7f64).sqrt(), 0.0, -(1.0 - 1e-7)),
                DVec3::new(0.0, 0.6, 0.8),
            ],
        ),
        (
            "non-unit (x3, x0.01)",
            [
                DVec3::Z * 3.0,
                DVec3::new(0.1, 0.0, 1.0) * 0.01,
                DVec3::new(0.0, 0.1, 1.0),
            ],
        ),
    ];
    for (name, n) in cases {
        let m = triangle(
            [
                DVec3::new(-1.0, -0.8, 0.0),
                DVec3::new(1.0, -0.8, 0.0),
                DVec3::new(0.0, 1.0, 0.0),
            ],
            n,
        );
        let s = one_object_scene(
            m,
            cam.clone(),
            vec![light(DVec3::new(0.2, 0.3, 1.0))],
            material(50.0),
            DMat4::IDENTITY,
        );
        run_case(r, "vertex normals", name, &s, (64, 64), rows);
    }
}

/// Shininess at the extremes, N.H = 1 exactly, a light behind, the eye opposite the light.
pub fn shading(r: &Renderer, rows: &mut Vec<Row>) {
    let cam = axis_camera();
    let flat = || {
        let p = anisophong::scene::builtin::BuiltinParams {
            segments: Some(3),
            size: Some(1.0),
            ..Default::default()
        };
        let mut m = anisophong::scene::builtin::build("wavy-plane", &p, "sweep").expect("builtin");
        // Face the camera: the plane's normal +y becomes +z.
        for (p, n) in m.positions.iter_mut().zip(m.normals.iter_mut()) {
            *p = DVec3::new(p.x, -p.z, p.y);
            *n = DVec3::new(n.x, -n.z, n.y);
        }
        m
    };
    for n in [0.0, 1.0, 1e3, 1e5, 1e6] {
        let s = one_object_scene(
            flat(),
            cam.clone(),
            vec![light(DVec3::new(0.1, 0.2, 1.0))],
            material(n),
            DMat4::IDENTITY,
        );
        run_case(r, "shininess", &format!("n = {n:e}"), &s, (65, 65), rows);
    }
    // A point light whose intensity falls off as 1 / d^2 and ends at range 1 (the window
    // (1 - (d / r)^4)^2): the plane's corners lie beyond the range, its centre inside.
    let lamp = |position: DVec3, intensity: f64, range: Option<f64>| {
        Light::point(
            position,
            DVec3::splat(intensity),
            Falloff::InverseSquare { range },
        )
    };
    let s = one_object_scene(
        flat(),
        cam.clone(),
        vec![lamp(DVec3::new(0.2, 0.1, 0.5), 0.3, Some(1.0))],
        material(20.0),
        DMat4::IDENTITY,
    );
    run_case(
        r,
        "shading",
        "point light, inverse-square falloff with range 1",
        &s,
        (65, 65),
        rows,
    );
    // An inverse-square light 1e-3 in front of the point pixel (40, 30) sees (off the
    // centre, whose point lies on a triangle edge): 1 / d^2 = 1e6 there, where the falloff is
    // evaluated at MIN_LIGHT_DISTANCE (1e-2) instead (intensity 1e-4: radiance about kd).
    let mut level = flat();
    for (p, n) in level.positions.iter_mut().zip(level.normals.iter_mut()) {
        // The wavy plane's ripple (0.02 high) flattened: the surface at z = 0.
        (p.z, *n) = (0.0, DVec3::Z);
    }
    level.surface = None;
    let s = one_object_scene(
        level,
        cam.clone(),
        vec![lamp(
            above_pixel(&cam, (40, 30), (65, 65), 1e-3),
            1e-4,
            None,
        )],
        material(20.0),
        DMat4::IDENTITY,
    );
    run_case(
        r,
        "shading",
        "inverse-square light 1e-3 from the surface",
        &s,
        (65, 65),
        rows,
    );
    // Spot lights whose cone edge crosses the plane (the camera's axis at the plane's
    // centre): a soft edge and one where inner is all but outer (SPOT_CONE: the angular scale
    // stops at 1 / 1e-3).
    for (case, inner, outer) in [
        ("spot light, cone edge 29 to 30 degrees", 29.0, 30.0),
        (
            "spot light, inner cone 1e-9 degrees in the outer",
            25.0,
            25.0 + 1e-9,
        ),
    ] {
        let spot = anisophong::scene::Spot {
            position: DVec3::new(0.1, 0.05, 0.8),
            direction: DVec3::new(0.0, 0.0, -1.0),
            inner_cone_deg: inner,
            outer_cone_deg: outer,
        };
        let s = one_object_scene(
            flat(),
            cam.clone(),
            vec![Light::spot(spot, DVec3::splat(0.5), Falloff::None)],
            material(20.0),
            DMat4::IDENTITY,
        );
        run_case(r, "shading", case, &s, (65, 65), rows);
    }
    // The eye on the axis and the light along it: H = N exactly at the centre.
    let s = one_object_scene(
        flat(),
        cam.clone(),
        vec![light(DVec3::Z)],
        material(1e4),
        DMat4::IDENTITY,
    );
    run_case(r, "shading", "N.H = 1 at the centre", &s, (65, 65), rows);
    let s = one_object_scene(
        flat(),
        cam.clone(),
        vec![light(-DVec3::Z)],
        material(50.0),
        DMat4::IDENTITY,
    );
    run_case(r, "shading", "light exactly behind", &s, (65, 65), rows);
    // The plane seen from behind (its normals point away from the eye) with a light behind
    // it on the axis: at the centre N.L = 1 and L = -V, so H = (L + V) / |L + V| is 0/0.
    let mut back = flat();
    for n in &mut back.normals {
        *n = -*n;
    }
    let s = one_object_scene(
        back,
        cam,
        vec![light(-DVec3::Z)],
        material(50.0),
        DMat4::IDENTITY,
    );
    run_case(
        r,
        "shading",
        "eye opposite the light (L + V = 0)",
        &s,
        (65, 65),
        rows,
    );
    // Seen from behind with the light in front of the normal: N.H < 0, so max(N.H, 0) = 0
    // over an area, and shininess 0 asks for 0^0 there.
    let mut back = flat();
    for n in &mut back.normals {
        *n = -*n;
    }
    let cam = axis_camera();
    let s = one_object_scene(
        back,
        cam,
        vec![light(DVec3::new(0.3, 0.2, -1.0))],
        material(0.0),
        DMat4::IDENTITY,
    );
    run_case(
        r,
        "shading",
        "0^0: shininess 0 where N.H < 0",
        &s,
        (65, 65),
        rows,
    );
    // |L + V| below the guard's 1e-6 but not 0: at the centre pixel (the optical axis of a
    // 65 x 65 image) the light is 1e-7 rad off -V, seen from behind through tilted vertex
    // normals (N.L = 0.8 > 0, N.V < 0). Without the guard H would be a direction made of
    // rounding noise, here along x where N.H = 0.6.
    let tilted = DVec3::new(0.6, 0.0, -0.8);
    let m = triangle(
        [
            DVec3::new(-1.0, -0.8, 0.0),
            DVec3::new(1.0, -0.8, 0.0),
            DVec3::new(0.0, 1.0, 0.0),
        ],
        [tilted; 3],
    );
    let cam = axis_camera();
    let s = one_object_scene(
        m,
        cam,
        vec![light(DVec3::new(1e-7, 0.0, -1.0))],
        material(1.0),
        DMat4::IDENTITY,
    );
    run_case(
        r,
        "shading",
        "L + V of length 1e-7 (H undefined in f32)",
        &s,
        (65, 65),
        rows,
    );
}

/// Near and far planes from 1e-6 to 1e6 apart.
pub fn clip_planes(r: &Renderer, rows: &mut Vec<Row>) {
    // The eye is 2 units from the plane's centre.
    for (near, far) in [
        (2.0 - 5e-7, 2.0 + 5e-7),
        (1.9, 2.1),
        (1e-3, 1e3),
        (1e-6, 1e6),
        (1.0, 1e6),
    ] {
        let cam = camera(DVec3::new(0.0, 1.2, 1.6), DVec3::ZERO, DVec3::Y, near, far);
        let s = one_object_scene(
            ripple(1.0, 8),
            cam,
            vec![light(DVec3::new(0.3, 1.0, 0.5))],
            material(200.0),
            DMat4::IDENTITY,
        );
        run_case(
            r,
            "near/far",
            &format!("near {near:e}, far {far:e}"),
            &s,
            (64, 64),
            rows,
        );
    }
}

/// One row of the barycentric comparison: the fraction of points at relative distance `delta`
/// (in units of the triangle's height) from an edge that a form classifies differently in f32
/// from the f64 signed answer.
#[derive(Clone, Debug)]
pub struct BaryRow {
    pub aspect: f64,
    pub delta: f64,
    pub robust: f64,
    pub paper: f64,
    pub paper_eps: f64,
    /// Paper-form coordinates that came out NaN in f32 without the clamp at 0.
    pub paper_nan_without_clamp: f64,
}

fn paper_coordinate_f32(
    p: glam::Vec3,
    pj: glam::Vec3,
    pk: glam::Vec3,
    tau: f32,
    clamp: bool,
) -> f32 {
    let a2 = (p - pj).length_squared();
    let b2 = (p - pk).length_squared();
    let c2 = (pj - pk).length_squared();
    let t = a2 + b2 - c2;
    let v = a2 * b2 - 0.25 * t * t;
    ((if clamp { v.max(0.0) } else { v }) * tau).sqrt()
}

/// The f32 inside tests (as the shader computes them) against the f64 truth, for triangles of
/// aspect ratio 1 to 1e6 and points 1e-1 to 1e-8 triangle heights from the longest edge.
pub fn barycentric_forms() -> Vec<BaryRow> {
    use glam::Vec3;
    let mut rows = Vec::new();
    for aspect in [1.0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6] {
        // In the plane z = -2, rotated so that no edge is axis-aligned.
        let rot = glam::DMat3::from_rotation_z(0.37) * glam::DMat3::from_rotation_x(0.21);
        let a = rot * DVec3::new(0.0, 0.0, 0.0) + DVec3::new(0.3, -0.2, -2.0);
        let b = rot * DVec3::new(1.0, 0.0, 0.0) + DVec3::new(0.3, -0.2, -2.0);
        let c = rot * DVec3::new(0.4, 1.0 / aspect, 0.0) + DVec3::new(0.3, -0.2, -2.0);
        let height = 1.0 / aspect;
        let out_dir = (rot * DVec3::new(0.0, -1.0, 0.0)).normalize();
        for delta in [1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8] {
            let n = 400;
            let (mut robust, mut paper, mut paper_eps, mut nan) = (0, 0, 0, 0);
            for i in 0..n {
                let along = a + (b - a) * (0.05 + 0.9 * (i as f64 + 0.5) / n as f64);
                let side = if i % 2 == 0 { -1.0 } else { 1.0 };
                let p = along + out_dir * (side * delta * height);
                // The exact answer, in f64 (near the ends of the edge a point moved inwards can
                // still be outside another edge).
                let inside =
                    anisophong::method::barycentric::signed(p, a, b, c).min_element() >= 0.0;
                let (pf, af, bf, cf) = (p.as_vec3(), a.as_vec3(), b.as_vec3(), c.as_vec3());
                let nf = (bf - af).cross(cf - af);
                let inv = 1.0 / nf.length_squared();
                let sc = Vec3::new(
                    nf.dot((bf - pf).cross(cf - pf)),
                    nf.dot((cf - pf).cross(af - pf)),
                    nf.dot((af - pf).cross(bf - pf)),
                ) * inv;
                if (sc.min_element() >= 0.0) != inside {
                    robust += 1;
                }
                let pc = |clamp| {
                    Vec3::new(
                        paper_coordinate_f32(pf, bf, cf, inv, clamp),
                        paper_coordinate_f32(pf, cf, af, inv, clamp),
                        paper_coordinate_f32(pf, af, bf, inv, clamp),
                    )
                };
                let q = pc(true);
                if (q.x + q.y + q.z <= 1.0) != inside {
                    paper += 1;
                }
                if (q.x + q.y + q.z <= 1.0 + 1e-5) != inside {
                    paper_eps += 1;
                }
                if pc(false).is_nan() {
                    nan += 1;
                }
            }
            let f = |k: usize| k as f64 / n as f64;
            rows.push(BaryRow {
                aspect,
                delta,
                robust: f(robust),
                paper: f(paper),
                paper_eps: f(paper_eps),
                paper_nan_without_clamp: f(nan),
            });
        }
    }
    rows
}

/// The walking sweeps' camera: 80 degrees from the normal of the y = 0 plane.
fn grazing_camera() -> Camera {
    camera(
        DVec3::new(0.0, 0.35, 1.9),
        DVec3::new(0.0, 0.0, -0.2),
        DVec3::Y,
        0.01,
        100.0,
    )
}

/// The deferred candidate walk's extremes (each also run in every other mode): a rippled
/// plane of triangles a third of a pixel across seen from above (a pixel's 3 x 3 centres see
/// 9 different triangles), the same at 80 degrees (sub-pixel triangles, long footprints), and
/// one triangle 1.5 px across (a pixel whose neighbours all see the background).
pub fn candidate_scenes() -> Vec<(&'static str, Scene, (u32, u32))> {
    let size = (64, 64);
    let lights = vec![light(DVec3::new(0.3, 1.0, 0.5))];
    let above = camera(
        DVec3::new(0.0, 2.2, 0.0),
        DVec3::ZERO,
        -DVec3::Z,
        0.01,
        100.0,
    );
    let grazing = grazing_camera();
    let dense = || ripple_with(1.0, 180, 0.02);
    let cam = axis_camera();
    // 1.5 px across at the image's centre, facing the camera.
    let (sx, _) = cam.ray_scale(size.0, size.1);
    let px = 2.0 * 2.2 * sx / size.0 as f64;
    let centre = above_pixel(&cam, (32, 32), size, 0.0);
    let r = 0.75 * px;
    let tiny = triangle(
        [
            centre + DVec3::new(-r, -r * 0.6, 0.0),
            centre + DVec3::new(r, -r * 0.6, 0.0),
            centre + DVec3::new(0.0, r, 0.0),
        ],
        [
            DVec3::new(-0.2, -0.1, 1.0),
            DVec3::new(0.2, -0.1, 1.0),
            DVec3::new(0.0, 0.2, 1.0),
        ]
        .map(|n| n.normalize()),
    );
    vec![
        (
            "9 candidates, from above",
            one_object_scene(
                dense(),
                above,
                lights.clone(),
                material(80.0),
                DMat4::IDENTITY,
            ),
            size,
        ),
        (
            "sub-pixel triangles at 80 degrees",
            one_object_scene(
                dense(),
                grazing,
                lights.clone(),
                material(80.0),
                DMat4::IDENTITY,
            ),
            size,
        ),
        (
            "background on every side",
            one_object_scene(tiny, cam, lights, material(80.0), DMat4::IDENTITY),
            size,
        ),
    ]
}

/// The candidate-walk sweep: [`candidate_scenes`] in every mode.
pub fn candidates(r: &Renderer, rows: &mut Vec<Row>) {
    for (case, scene, size) in candidate_scenes() {
        run_case(r, "candidates", case, &scene, size, rows);
    }
}

/// Meshes that stress walking (`--edge walk`), each seen at a grazing 80 degrees so that
/// footprints cross many triangles: zero-area neighbours (a collinear triangle in every quad
/// of a flat dyadic grid, exact in f32, under a varying normal field), inconsistent winding
/// (every other triangle of a ripple reversed), and seams (a ripple with every triangle's
/// vertices its own).
pub fn walking(r: &Renderer, rows: &mut Vec<Row>) {
    let grazing = grazing_camera();
    let lights = vec![light(DVec3::new(0.2, 1.0, -0.6))];
    // A flat grid of 16 x 16 quads on y = 0 with corners at multiples of 1/8: each quad
    // [a, b, c, d] as [a, b, c], [a, m, d], [m, c, d] and the zero-area [a, c, m], m the
    // midpoint of a and c (exact in f32, so the cross product is exactly 0 there too).
    let n = 16usize;
    let mut degenerate = Mesh::default();
    let normal = |p: DVec3| DVec3::new(0.35 * p.x, 1.0, 0.35 * p.z).normalize();
    let push = |m: &mut Mesh, p: DVec3| {
        m.positions.push(p);
        m.normals.push(normal(p));
        m.position_ids.push(m.position_ids.len() as u32);
        (m.positions.len() - 1) as u32
    };
    let at = |i: usize, j: usize| DVec3::new(i as f64 / 8.0 - 1.0, 0.0, j as f64 / 8.0 - 1.0);
    let mut grid = vec![0u32; (n + 1) * (n + 1)];
    for j in 0..=n {
        for i in 0..=n {
            grid[j * (n + 1) + i] = push(&mut degenerate, at(i, j));
        }
    }
    for j in 0..n {
        for i in 0..n {
            let v = |i: usize, j: usize| grid[j * (n + 1) + i];
            let (a, b, c, d) = (v(i, j + 1), v(i + 1, j + 1), v(i + 1, j), v(i, j));
            let m = push(&mut degenerate, (at(i, j + 1) + at(i + 1, j)) * 0.5);
            degenerate
                .indices
                .extend([[a, b, c], [a, m, d], [m, c, d], [a, c, m]]);
        }
    }
    let mut winding = ripple_with(1.0, 12, 0.02);
    for (k, t) in winding.indices.iter_mut().enumerate() {
        if k % 2 == 1 {
            t.swap(1, 2);
        }
    }
    let ripple = ripple_with(1.0, 12, 0.02);
    let mut seams = Mesh::default();
    for t in &ripple.indices {
        let mut tri = [0u32; 3];
        for (k, &i) in t.iter().enumerate() {
            seams.positions.push(ripple.positions[i as usize]);
            seams.normals.push(ripple.normals[i as usize]);
            seams.position_ids.push(ripple.position_ids[i as usize]);
            tri[k] = (seams.positions.len() - 1) as u32;
        }
        seams.indices.push(tri);
    }
    for (case, mesh) in [
        ("degenerate neighbours", degenerate),
        ("inconsistent winding", winding),
        ("seams", seams),
    ] {
        let s = one_object_scene(
            mesh,
            grazing.clone(),
            lights.clone(),
            material(200.0),
            DMat4::IDENTITY,
        );
        run_case(r, "walking", case, &s, (64, 64), rows);
    }
}
