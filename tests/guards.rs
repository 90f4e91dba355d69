//! Every clamp and guard in the shaders, each with the checks that hold with it and fail
//! without it. A guard is wrapped in `#ifndef NO_GUARD_<NAME>` in its shader; a check runs
//! either on the guard probe (shaders/guard_probe.comp: the guarded function itself, on the
//! GPU, at its extreme) or on a sweep case (a render against the f64 twin). The test
//! `tests/tests/guards.rs` asserts both directions for every guard, and `stability-report`
//! writes the outcomes to docs/stability.md.
use std::f32::consts::PI;

use anisophong::eval::guard_probe::{evaluate, Call, Function, Output};
use anisophong::render::{Instrumentation, RendererDesc};
use anisophong::scene::Falloff;
use anisophong::Renderer;
use glam::{DMat2, DVec2, DVec3, Vec3};

use crate::sweeps::{self, Row};

/// What a check found: whether it holds, and the numbers behind that.
#[derive(Clone, Debug)]
pub struct Outcome {
    pub holds: bool,
    pub detail: String,
}

/// One check of a guard.
pub struct Check {
    /// What it asserts, as a sentence fragment for the report.
    pub what: &'static str,
    pub run: fn(&Renderer) -> Outcome,
}

/// A guard (or clamp) in the shaders.
pub struct Guard {
    /// `NO_GUARD_<name>` compiles it out.
    pub name: &'static str,
    /// Shader file (under shaders/) and function.
    pub place: &'static str,
    /// The extreme it handles.
    pub extreme: &'static str,
    pub checks: &'static [Check],
}

/// Run `check` with the shaders compiled without `removed` guards (none: as shipped), on a
/// renderer of the same device made to compile them so.
pub fn run_without(r: &Renderer, removed: &[&str], check: &Check) -> Outcome {
    if removed.is_empty() {
        return (check.run)(r);
    }
    let without = Renderer::with_desc(
        r.gpu().clone(),
        RendererDesc {
            instrumentation: Instrumentation {
                removed_guards: removed.iter().map(|n| n.to_string()).collect(),
                ..Default::default()
            },
            ..Default::default()
        },
    );
    (check.run)(&without)
}

fn probe(r: &Renderer, calls: &[Call]) -> Vec<Output> {
    evaluate(r, calls).unwrap_or_else(|e| panic!("guard probe: {e}"))
}

/// Probe `function` once per input, with the vector and scalar arguments `args` makes of it;
/// each input is paired with what `read` takes of its result.
fn probe_each<T: Copy, U>(
    r: &Renderer,
    function: Function,
    inputs: &[T],
    args: impl Fn(T) -> (Vec<Vec3>, Vec<f32>),
    read: impl Fn(&Output) -> U,
) -> Vec<(T, U)> {
    let calls: Vec<Call> = inputs
        .iter()
        .map(|i| {
            let (vectors, scalars) = args(*i);
            let vectors: Vec<[f32; 3]> = vectors.iter().map(|v| v.to_array()).collect();
            Call::new(function, &vectors, &scalars)
        })
        .collect();
    let out = probe(r, &calls);
    inputs
        .iter()
        .zip(&out)
        .map(|(i, o)| (*i, read(o)))
        .collect()
}

/// The first result vector.
fn r0(o: &Output) -> Vec3 {
    xyz(&o[0])
}

/// The first result scalar.
fn r0x(o: &Output) -> f32 {
    o[0][0]
}

fn xyz(o: &[f32; 4]) -> Vec3 {
    Vec3::new(o[0], o[1], o[2])
}

fn finite3(v: Vec3) -> bool {
    v.is_finite()
}

/// `function` probed on each input (its arguments from `args`): every first result finite and
/// within `tol` of `want`.
fn probe_near<T: Copy + std::fmt::Debug>(
    r: &Renderer,
    (function, inputs, args): (Function, &[T], impl Fn(T) -> (Vec<Vec3>, Vec<f32>)),
    (want, tol): (Vec3, f32),
    what: &str,
) -> Outcome {
    let rows = probe_each(r, function, inputs, args, r0);
    all(
        &rows,
        |(_, m)| finite3(*m) && (*m - want).length() < tol,
        what,
    )
}

/// Holds when every item passes; the detail names the first that does not.
fn all<T: std::fmt::Debug>(items: &[T], pass: impl Fn(&T) -> bool, what: &str) -> Outcome {
    match items.iter().find(|i| !pass(i)) {
        None => Outcome {
            holds: true,
            detail: format!("{} {what}: all pass", items.len()),
        },
        Some(bad) => Outcome {
            holds: false,
            detail: format!("{what}: {bad:?}"),
        },
    }
}

/// Unit vectors in f32 whose negation is exact, spread over the sphere.
fn unit_vectors(count: usize) -> Vec<Vec3> {
    (0..count)
        .map(|i| {
            let z = 1.0 - 2.0 * (i as f32 + 0.5) / count as f32;
            let phi = i as f32 * 2.399_963;
            let r = (1.0 - z * z).sqrt();
            Vec3::new(r * phi.cos(), r * phi.sin(), z).normalize()
        })
        .collect()
}

// ---- normal field ----------------------------------------------------------------------

fn midpoint_opposite(r: &Renderer) -> Outcome {
    let face = Vec3::new(0.3, 0.5, 0.8).normalize();
    let ns: Vec<Vec3> = unit_vectors(16)
        .into_iter()
        .filter(|n| n.dot(face).abs() < 0.99)
        .collect();
    let rows = probe_each(
        r,
        Function::Midpoint,
        &ns,
        |n| (vec![n, -n, face], vec![]),
        r0,
    );
    // Finite, unit, on the great circle between N and -N (perpendicular to N), towards the face.
    all(
        &rows,
        |(n, m)| {
            finite3(*m)
                && (m.length() - 1.0).abs() < 1e-5
                && m.dot(*n).abs() < 1e-5
                && m.dot(face) > 0.0
        },
        "midpoint_normal(N, -N, face) is a unit normal perpendicular to N, towards the face",
    )
}

fn midpoint_opposite_scene(r: &Renderer) -> Outcome {
    sweep_case(r, sweeps::normals, "opposite (N1.N2 = -1)", 2e-3)
}

fn midpoint_face(r: &Renderer) -> Outcome {
    let ns = unit_vectors(8);
    let rows = probe_each(r, Function::Midpoint, &ns, |n| (vec![n, -n, n], vec![]), r0);
    all(
        &rows,
        |(n, m)| finite3(*m) && (*m - *n).length() < 1e-6,
        "midpoint_normal(N, -N, N) = N",
    )
}

fn unit_normal(r: &Renderer) -> Outcome {
    let fallback = Vec3::new(0.0, 0.6, 0.8);
    let inputs = [
        Vec3::ZERO,
        Vec3::splat(1e-30),
        Vec3::new(1e-25, 0.0, 0.0),
        Vec3::NAN,
    ];
    let args = |n| (vec![n, fallback], vec![]);
    probe_near(
        r,
        (Function::Unit, &inputs, args),
        (fallback, 1e-6),
        "unit_normal of a vanishing (0, 1e-30, 1e-25) or NaN field is the fallback",
    )
}

fn zero_area(r: &Renderer) -> Outcome {
    let nsum = Vec3::new(0.2, 0.1, 2.9);
    let tris = [
        // Collinear, exactly representable.
        [
            Vec3::new(0.0, 0.0, -1.0),
            Vec3::new(1.0, 0.0, -1.0),
            Vec3::new(2.0, 0.0, -1.0),
        ],
        // Coincident.
        [Vec3::new(0.5, 0.25, -2.0); 3],
        // A sliver whose cross product underflows in f32 (|n|^2 ~ 1e-40).
        [
            Vec3::new(0.0, 0.0, -1.0),
            Vec3::new(1e-10, 0.0, -1.0),
            Vec3::new(0.0, 1e-10, -1.0),
        ],
    ];
    let face = |t: [Vec3; 3]| (vec![t[0], t[1], t[2], nsum, Vec3::Z], vec![]);
    probe_near(
        r,
        (Function::Face, &tris, face),
        (nsum.normalize(), 1e-5),
        "face_normal of a collinear, coincident or underflowing triangle is the mean vertex normal",
    )
}

// ---- shading ---------------------------------------------------------------------------

fn half_vector(r: &Renderer) -> Outcome {
    let l = Vec3::new(0.0, 0.0, 1.0);
    let n = Vec3::new(0.6, 0.0, 0.8);
    // V = -L exactly, and V 1e-7 rad from -L (|L + V| = 1e-7: rounding noise in f32).
    let near = Vec3::new(1e-7, 0.0, -1.0).normalize();
    let cases: Vec<(Vec3, f32)> = [-l, near]
        .into_iter()
        .flat_map(|v| [0.0, 1.0, 50.0].map(|shininess| (v, shininess)))
        .collect();
    let spec = |(v, shininess): (Vec3, f32)| (vec![n, l, v], vec![shininess]);
    let rows = probe_each(r, Function::Specular, &cases, spec, r0x);
    all(
        &rows,
        |(_, s)| *s == 0.0,
        "blinn_phong_specular with L + V = 0 or |L + V| = 1e-7 is 0 (no highlight)",
    )
}

fn light_at_point(r: &Renderer) -> Outcome {
    // A point light at the origin, P at it and 1e-13 from it (d^2 = 1e-26, below f32's
    // direction bound 1e-24), without falloff (code 0) and with inverse-square (code -1).
    let cases: Vec<(Vec3, f32)> = [Vec3::ZERO, Vec3::new(1e-13, 0.0, 0.0)]
        .into_iter()
        .flat_map(|p| [0.0, -1.0].map(|code| (p, code)))
        .collect();
    let args = |(p, code): (Vec3, f32)| (vec![Vec3::ZERO, Vec3::new(code, 0.0, 0.0), p], vec![]);
    let rows = probe_each(r, Function::LightAt, &cases, args, |o| (o[0], xyz(&o[1])));
    all(
        &rows,
        |(_, (l, il))| l[3] == 0.0 && Vec3::new(l[0], l[1], l[2]).is_finite() && il.is_finite(),
        "light_at with P at the light (d = 0, 1e-13) lights nothing, finitely",
    )
}

fn light_distance(r: &Renderer) -> Outcome {
    // An inverse-square light at the origin and P at distance d along x: the factor on the
    // intensity is the f64 twin's (1e4 for every d below MIN_LIGHT_DISTANCE), and with range
    // 1 at d = 0.5 the window's.
    let cases: Vec<(f32, f32)> = [(1e-3, -1.0), (1e-6, -1.0), (1e-11, -1.0), (0.5, 1.0)].into();
    let args = |(d, code): (f32, f32)| {
        let p = Vec3::new(d, 0.0, 0.0);
        (vec![Vec3::ZERO, Vec3::new(code, 0.0, 0.0), p], vec![])
    };
    let rows = probe_each(r, Function::LightAt, &cases, args, |o| o[1][0]);
    let want = |(d, code): (f32, f32)| {
        let range = (code > 0.0).then_some(code as f64);
        Falloff::InverseSquare { range }.factor((d as f64) * (d as f64))
    };
    all(
        &rows,
        |(c, il)| ((*il as f64) - want(*c)).abs() <= 1e-5 * want(*c),
        "light_at's inverse-square factor at d = 1e-3, 1e-6, 1e-11 (1e4) and 0.5 with range 1 \
         is the f64 twin's (relative 1e-5)",
    )
}

fn zero_pow_zero(r: &Renderer) -> Outcome {
    let l = Vec3::new(0.0, 0.6, 0.8);
    let v = Vec3::Z;
    let h = (l + v).normalize();
    // N.H < 0, and N.H = 0 exactly (N perpendicular to H, built from exact components).
    let perp = Vec3::new(1.0, 0.0, 0.0);
    assert_eq!(perp.dot(h), 0.0);
    let spec = |n: Vec3| (vec![n, l, v], vec![0.0]);
    let rows = probe_each(r, Function::Specular, &[-h, perp], spec, r0x);
    all(
        &rows,
        |(_, s)| *s == 1.0,
        "blinn_phong_specular with N.H <= 0 and shininess 0 is 0^0 = 1",
    )
}

fn zero_pow_zero_scene(r: &Renderer) -> Outcome {
    sweep_case(r, sweeps::shading, "0^0: shininess 0 where N.H < 0", 2e-3)
}

const SIGMA2: f32 = 1.0 / (2.0 * PI);
const KAPPA: f32 = 0.18;

/// specaa_shininess at each (shininess, normal variance): (shininess, the widened one).
fn specaa_rows(r: &Renderer, cases: &[(f32, f32)]) -> Vec<(f32, f32)> {
    let specaa = |(n, var): (f32, f32)| (vec![], vec![n, var, SIGMA2, KAPPA]);
    probe_each(r, Function::Specaa, cases, specaa, r0x)
        .into_iter()
        .map(|((n, _), np)| (n, np))
        .collect()
}

fn specaa_kappa(r: &Renderer) -> Outcome {
    let cases = [(1000.0f32, 1e6f32), (100.0, 1e3), (1e5, 1e9)];
    let rows = specaa_rows(r, &cases);
    // n' = 2 / (2 / (n + 2) + kappa) - 2 at most widening.
    all(
        &rows,
        |(n, np)| {
            let floor = 2.0 / (2.0 / (n + 2.0) + KAPPA) - 2.0;
            np.is_finite() && *np >= floor * (1.0 - 1e-5)
        },
        "specaa_shininess under a huge normal variance widens by at most kappa",
    )
}

fn specaa_roughest(r: &Renderer) -> Outcome {
    let cases = [(0.0f32, 1.0f32), (0.0, 1e-3), (0.5, 10.0), (1.0, 100.0)];
    let rows = specaa_rows(r, &cases);
    all(
        &rows,
        |(n, np)| np.is_finite() && *np >= 0.0 && *np <= *n,
        "specaa_shininess of a low shininess is in [0, n]",
    )
}

// ---- barycentric -----------------------------------------------------------------------

fn paper_area(r: &Renderer) -> Outcome {
    // Points on the edges of a triangle, rounded to f32: the bracket of the side-length form
    // is a difference of nearly equal products there.
    let (a, b, c) = (
        Vec3::new(-0.71, -0.43, -2.3),
        Vec3::new(0.93, -0.37, -2.9),
        Vec3::new(0.11, 0.88, -2.6),
    );
    let n = (b - a).cross(c - a);
    let tau = 1.0 / n.dot(n);
    let mut calls = Vec::new();
    for (pj, pk) in [(b, c), (c, a), (a, b)] {
        for i in 1..64 {
            let p = pj.lerp(pk, i as f32 / 64.0);
            calls.push(Call::new(
                Function::Paper,
                &[p.to_array(), pj.to_array(), pk.to_array()],
                &[tau],
            ));
        }
    }
    let out = probe(r, &calls);
    let rows: Vec<f32> = out.iter().map(|o| o[0][0]).collect();
    all(
        &rows,
        |x| x.is_finite() && *x >= 0.0 && *x < 1e-3,
        "paper_coordinate of a point on the opposite edge is a real root near 0",
    )
}

// ---- footprint -------------------------------------------------------------------------

/// A ray `d`, a plane through `a` with normal `nh`, and the triangle (a, b, c) on it.
fn backproject_calls(cases: &[(Vec3, Vec3, Vec3)]) -> Vec<Call> {
    cases
        .iter()
        .map(|(d, a, nh)| {
            // Two more points of the plane: a + e1, a + e2 with e1, e2 perpendicular to nh.
            let e1 = nh.any_orthonormal_vector();
            let e2 = nh.cross(e1);
            Call::new(
                Function::Backproject,
                &[
                    d.to_array(),
                    a.to_array(),
                    nh.to_array(),
                    (*a + e1).to_array(),
                    (*a + e2).to_array(),
                ],
                &[],
            )
        })
        .collect()
}

/// Accepted samples are usable: a finite point in front of the eye with finite barycentric
/// coordinates, and an ordinary ray is accepted at the f64 intersection.
fn backproject_check(r: &Renderer, cases: &[(Vec3, Vec3, Vec3)], what: &str) -> Outcome {
    let ordinary = (
        Vec3::new(0.1, -0.2, -1.0),
        Vec3::new(0.0, -1.0, -3.0),
        Vec3::new(0.0, 1.0, 0.2).normalize(),
    );
    let mut all_cases = vec![ordinary];
    all_cases.extend_from_slice(cases);
    let out = probe(r, &backproject_calls(&all_cases));
    // The ordinary ray, against f64 on the same f32 inputs.
    let (d, a, nh) = (
        ordinary.0.as_dvec3(),
        ordinary.1.as_dvec3(),
        ordinary.2.as_dvec3(),
    );
    let want = d * (nh.dot(a) / nh.dot(d));
    let got = xyz(&out[0][0]).as_dvec3();
    if out[0][0][3] != 1.0 || (got - want).length() > 1e-5 * want.length() {
        return Outcome {
            holds: false,
            detail: format!(
                "an ordinary ray: hit {} at {got:?}, f64 {want:?}",
                out[0][0][3]
            ),
        };
    }
    let rows: Vec<(Vec3, f32, Vec3, Vec3)> = all_cases[1..]
        .iter()
        .zip(&out[1..])
        .map(|(c, o)| (c.0, o[0][3], xyz(&o[0]), xyz(&o[1])))
        .collect();
    all(
        &rows,
        |(d, hit, p, bary)| *hit == 0.0 || (finite3(*p) && p.dot(*d) > 0.0 && finite3(*bary)),
        what,
    )
}

fn parallel_ray(r: &Renderer) -> Outcome {
    // Rays within 1e-8 .. 1e-20 rad of a plane above the eye, the plane 1e3 and 1e6 away: the
    // intersection lies 1e11 .. 1e26 away.
    let nh = Vec3::Y;
    let mut cases = Vec::new();
    for height in [1e3f32, 1e6] {
        for angle in [1e-8f32, 1e-12, 1e-16, 1e-20] {
            cases.push((
                Vec3::new(0.3, angle, -1.0),
                Vec3::new(0.0, height, -5.0),
                nh,
            ));
        }
    }
    backproject_check(
        r,
        &cases,
        "rays within 1e-8 rad of parallel: every accepted sample is finite with finite \
         barycentrics",
    )
}

fn ray_range(r: &Renderer) -> Outcome {
    // Rays that meet the plane behind the eye (the plane below the eye, the ray going up).
    let nh = Vec3::Y;
    let cases: Vec<_> = [0.5f32, 1e-3, 10.0]
        .iter()
        .map(|up| (Vec3::new(0.0, *up, -1.0), Vec3::new(0.0, -1.0, -5.0), nh))
        .collect();
    backproject_check(
        r,
        &cases,
        "rays that meet the plane behind the eye are not accepted there",
    )
}

fn jacobian_calls(cases: &[(Vec3, f32)]) -> Vec<Call> {
    // 64 x 48 pixels, sx = 0.55, sy = 0.41 (the screen of the CPU unit tests).
    let ddx = Vec3::new(2.0 * 0.55 / 64.0, 0.0, 0.0);
    let ddy = Vec3::new(0.0, -2.0 * 0.41 / 48.0, 0.0);
    cases
        .iter()
        .map(|(d, t)| {
            Call::new(
                Function::Jacobian,
                &[d.to_array(), ddx.to_array(), ddy.to_array()],
                &[*t, 64.0],
            )
        })
        .collect()
}

fn edge_on_plane(r: &Renderer) -> Outcome {
    // The centre ray in the plane y = 0 (n.d = 0 exactly) or 1e-9 rad off it, the plane point
    // 5 and 1e6 away; plus an ordinary ray, checked against f64.
    let mut cases = vec![(Vec3::new(0.1, -0.3, -1.0), 4.0f32)];
    for t in [5.0f32, 1e6] {
        for y in [0.0f32, 1e-9, -1e-9] {
            cases.push((Vec3::new(0.3, y, -1.0), t));
        }
    }
    // The calls take nh through a5: rebuild them with nh = y.
    let mut calls = jacobian_calls(&cases);
    for c in &mut calls {
        c.args[4] = [0.0, 1.0, 0.0, 0.0];
    }
    let out = probe(r, &calls);
    // The ordinary ray against f64: dP/ds = t (dd - d (nh.dd) / (nh.d)).
    let (d, t) = (cases[0].0.as_dvec3(), cases[0].1 as f64);
    let nh = DVec3::Y;
    let ddx = Vec3::new(2.0 * 0.55 / 64.0, 0.0, 0.0).as_dvec3();
    let ddy = Vec3::new(0.0, -2.0 * 0.41 / 48.0, 0.0).as_dvec3();
    let want = [ddx, ddy].map(|dd| (dd - d * (nh.dot(dd) / nh.dot(d))) * t);
    for (k, w) in want.iter().enumerate() {
        let got = xyz(&out[0][k]).as_dvec3();
        if (got - *w).length() > 1e-5 * w.length() {
            return Outcome {
                holds: false,
                detail: format!("an ordinary ray: column {k} {got:?}, f64 {w:?}"),
            };
        }
    }
    let rows: Vec<[Vec3; 4]> = out[1..]
        .iter()
        .map(|o| [xyz(&o[0]), xyz(&o[1]), xyz(&o[2]), xyz(&o[3])])
        .collect();
    all(
        &rows,
        |o| o.iter().all(|v| finite3(*v)),
        "a plane seen (within 1e-9 rad of) edge-on: the Jacobian, its Gram matrix and the clamp are finite",
    )
}

/// The footprint after the clamp: dP applied to clamped offsets, its axes (major, minor).
fn clamped_axes(dp: [DVec3; 2], s: f64, v: DVec2) -> (f64, f64) {
    let m = |off: DVec2| {
        let o = off - v * ((1.0 - s) * v.dot(off));
        dp[0] * o.x + dp[1] * o.y
    };
    anisophong::method::footprint::ellipse_axes([m(DVec2::X), m(DVec2::Y)], 1.0)
}

/// Jacobians (as f32) with the limit 64: the clamped footprint's axes' ratio is at most 64
/// (a footprint shrunk to a point counts), and every output is finite.
fn clamp_check(r: &Renderer, dps: &[[Vec3; 2]], what: &str) -> Outcome {
    clamp_check_exact(r, dps, false, what)
}

/// As `clamp_check`; `exact`: also the ratio is 64 and the minor axis kept, within 0.1%.
fn clamp_check_exact(r: &Renderer, dps: &[[Vec3; 2]], exact: bool, what: &str) -> Outcome {
    let max = 64.0f32;
    let calls: Vec<Call> = dps
        .iter()
        .map(|dp| {
            Call::new(
                Function::Clamp,
                &[dp[0].to_array(), dp[1].to_array()],
                &[max],
            )
        })
        .collect();
    let out = probe(r, &calls);
    // (s, v), the clamped axes, and the footprint's size (its major axis before the clamp: a
    // rank-1 footprint shrinks to a point up to f32 rounding of this).
    let rows: Vec<(Vec3, f64, f64, f64, f64)> = dps
        .iter()
        .zip(&out)
        .map(|(dp, o)| {
            let sv = xyz(&o[0]);
            let dp64 = [dp[0].as_dvec3(), dp[1].as_dvec3()];
            let (major, minor) =
                clamped_axes(dp64, sv.x as f64, DVec2::new(sv.y as f64, sv.z as f64));
            let (size, minor0) = anisophong::method::footprint::ellipse_axes(dp64, 1.0);
            (sv, major, minor, size, minor0)
        })
        .collect();
    let max = max as f64;
    all(
        &rows,
        |(sv, major, minor, size, minor0)| {
            finite3(*sv)
                && major.is_finite()
                && *major <= max * 1.001 * minor + 1e-5 * size
                && (!exact
                    || ((major / minor - max).abs() < 1e-3 * max
                        && (minor - minor0).abs() < 1e-3 * minor0))
        },
        what,
    )
}

fn anisotropy(r: &Renderer) -> Outcome {
    // dP = U diag(s1, 1) R(phi): axes' ratios 1e2 .. 1e5, in general directions.
    let mut dps = Vec::new();
    for (i, ratio) in [1e2f64, 1e3, 1e4, 1e5].iter().enumerate() {
        let phi = 0.3 + i as f64;
        let rot = DMat2::from_angle(phi);
        let u0 = DVec3::new(0.48, 0.6, 0.64);
        let u1 = DVec3::new(0.8, -0.36, -0.48) * 1.0;
        let u1 = (u1 - u0 * u0.dot(u1)).normalize();
        let (c0, c1) = (rot.col(0), rot.col(1));
        let col = |c: DVec2| u0 * (ratio * c.x) + u1 * c.y;
        dps.push([col(c0), col(c1)].map(|v| v.as_vec3()));
    }
    clamp_check_exact(
        r,
        &dps,
        true,
        "footprints with axes' ratios 1e2 .. 1e5: after the clamp the ratio is 64 and the minor axis kept (0.1%)",
    )
}

fn major_axis(r: &Renderer) -> Outcome {
    let dps = [
        [Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 0.0, 1000.0)],
        [Vec3::new(0.0, 0.5, 0.0), Vec3::new(0.0, 0.0, -300.0)],
    ];
    clamp_check(
        r,
        &dps,
        "axis-aligned footprints, major axis along y: the clamp's outputs are finite and limit \
         the ratio",
    )
}

fn centre_ray(r: &Renderer) -> Outcome {
    // A triangle on the plane y = -1, the centre's ray ordinary, parallel (n.d = 0) and 1e-9
    // rad off parallel; the rasteriser's interpolated position given as a point just off the
    // plane (as f32 interpolation leaves it), inside the triangle.
    let (a, b, c) = (
        Vec3::new(-1.0, -1.0, -3.0),
        Vec3::new(1.0, -1.0, -3.0),
        Vec3::new(0.0, -1.0, -5.0),
    );
    let interpolated = Vec3::new(0.1, -1.0 + 1e-6, -3.5);
    let rays = [
        Vec3::new(0.1, -0.4, -1.0),
        Vec3::new(0.2, 0.0, -1.0),
        Vec3::new(0.2, -1e-9, -1.0),
    ];
    let call = |d: Vec3, a: Vec3, b: Vec3, c: Vec3| {
        let args = [d, a, b, c, Vec3::Y, interpolated].map(|v| v.to_array());
        Call::new(Function::Centre, &args, &[])
    };
    let mut calls: Vec<Call> = rays.iter().map(|d| call(*d, a, b, c)).collect();
    // A triangle with no plane (collinear vertices on y = -1) and an ordinary ray.
    calls.push(call(rays[0], a, b, Vec3::new(3.0, -1.0, -3.0)));
    let out = probe(r, &calls);
    // The ordinary ray against f64: P0 = d (nh.A) / (nh.d), c0 its signed coordinates.
    let d = rays[0].as_dvec3();
    let p_want = d * (-1.0 / d.y);
    let c_want =
        anisophong::method::barycentric::signed(p_want, a.as_dvec3(), b.as_dvec3(), c.as_dvec3());
    let (c_got, p_got) = (xyz(&out[0][0]).as_dvec3(), xyz(&out[0][1]).as_dvec3());
    if (p_got - p_want).length() > 1e-5 * p_want.length() || (c_got - c_want).length() > 1e-5 {
        return Outcome {
            holds: false,
            detail: format!(
                "an ordinary ray: P0 {p_got:?} c0 {c_got:?}, f64 {p_want:?} {c_want:?}"
            ),
        };
    }
    let rows: Vec<(Vec3, Vec3)> = out[1..].iter().map(|o| (xyz(&o[0]), xyz(&o[1]))).collect();
    all(
        &rows,
        |(c0, p0)| finite3(*c0) && (p0.y + 1.0).abs() < 1e-5 && p0.z < 0.0,
        "a centre ray parallel to the plane, or a triangle without a plane: the centre is placed \
         on the plane, in front of the eye, with finite coordinates",
    )
}

// ---- the per-pixel loop ------------------------------------------------------------------

fn walk_degenerate_scene(r: &Renderer) -> Outcome {
    sweep_case(r, sweeps::walking, "degenerate neighbours", 2e-3)
}

/// TAA (Phong, without the variance clamp, whose min / max would hide a NaN) of the sphere and
/// teapot turned by 90 degrees between two frames: most of the second frame's points were off
/// the first frame's screen. Holds when every pixel is finite.
fn taa_turn(r: &Renderer) -> Outcome {
    use anisophong::render::{FramePlan, Technique};
    let s = crate::scene(crate::SPHERE_AND_TEAPOT);
    let mut o = anisophong::ShadingOptions::new(anisophong::Mode::Phong);
    o.taa = Some(anisophong::options::Taa {
        clip: false,
        ..Default::default()
    });
    let prepared = std::sync::Arc::new(
        anisophong::prepare(&s, &o, Some((64, 48))).unwrap_or_else(|e| panic!("{e}")),
    );
    let up = r.upload(&prepared).unwrap_or_else(|e| panic!("{e}"));
    let t = Technique::new(&o).unwrap_or_else(|e| panic!("{e}"));
    let (frames, _) = r
        .render_sequence(&up, &t, &FramePlan::orbit(1, 90.0))
        .unwrap_or_else(|e| panic!("{e}"));
    let last = &frames[1];
    let bad = last
        .radiance
        .iter()
        .filter(|p| p.iter().any(|v| !v.is_finite()))
        .count();
    Outcome {
        holds: bad == 0,
        detail: format!("{bad} of {} pixels not finite", last.radiance.len()),
    }
}

fn empty_footprint_scene(r: &Renderer) -> Outcome {
    sweep_case(r, sweeps::triangle_size, "1e-1 px", 2e-3)
}

/// Run one sweep case in every mode: finite everywhere, GPU within `bound` of the f64 twin.
/// A case of the shading sweep, within 2e-3 and the f32 step at 1.
fn shading_case(r: &Renderer, case: &str) -> Outcome {
    sweep_case(r, sweeps::shading, case, 2e-3 + 2f64.powi(-23))
}

fn sweep_case(
    r: &Renderer,
    sweep: fn(&Renderer, &mut Vec<Row>),
    case: &str,
    bound: f64,
) -> Outcome {
    let mut rows = Vec::new();
    sweeps::only_case(Some(case));
    sweep(r, &mut rows);
    sweeps::only_case(None);
    assert!(!rows.is_empty(), "no sweep case named '{case}'");
    let worst = rows.iter().filter_map(|row| row.max_err).reduce(f64::max);
    let compared = match worst {
        Some(w) => format!("max |GPU - f64| {w:.1e} <= {bound:.1e}"),
        None => "no pixel away from silhouettes to compare".to_string(),
    };
    match rows.iter().find(|row| {
        !row.finite || row.cpu_finite == Some(false) || row.max_err.is_some_and(|e| e > bound)
    }) {
        None => Outcome {
            holds: true,
            detail: format!("'{case}', {} modes: finite, {compared}", rows.len()),
        },
        Some(bad) => Outcome {
            holds: false,
            detail: format!(
                "'{case}' {}: finite {}, max |GPU - f64| {}",
                bad.mode,
                bad.finite,
                bad.max_err.map_or("-".into(), |e| format!("{e:.2e}"))
            ),
        },
    }
}

/// Every guard and clamp in the shaders.
pub const GUARDS: &[Guard] = &[
    Guard {
        name: "MIDPOINT_OPPOSITE",
        place: "include/normal_field.glsl, midpoint_normal",
        extreme: "N_i . N_j = -1: formula (2) divides by 0",
        checks: &[
            Check {
                what: "probe: midpoint of opposite normals",
                run: midpoint_opposite,
            },
            Check {
                what: "sweep: vertex normals, opposite",
                run: midpoint_opposite_scene,
            },
        ],
    },
    Guard {
        name: "MIDPOINT_FACE",
        place: "include/normal_field.glsl, midpoint_normal",
        extreme: "opposite normals with the face normal along one of them",
        checks: &[Check {
            what: "probe: midpoint of N, -N with face N",
            run: midpoint_face,
        }],
    },
    Guard {
        name: "UNIT_NORMAL",
        place: "include/normal_field.glsl, unit_normal (also interpolated.frag)",
        extreme: "the interpolated normal field vanishes (or is NaN)",
        checks: &[Check {
            what: "probe: unit normal of a vanishing field",
            run: unit_normal,
        }],
    },
    Guard {
        name: "ZERO_AREA",
        place: "include/normal_field.glsl, face_normal (triangle_setup.comp)",
        extreme: "a degenerate triangle: collinear, coincident, or |n|^2 underflowing in f32",
        checks: &[Check {
            what: "probe: face normal of degenerate triangles",
            run: zero_area,
        }],
    },
    Guard {
        name: "HALF_VECTOR",
        place: "include/shading.glsl, blinn_phong_specular",
        extreme: "the eye opposite the light: L + V = 0, H = 0/0 (or rounding noise)",
        checks: &[
            Check {
                what: "probe: specular term at L + V = 0 and |L + V| = 1e-7",
                run: half_vector,
            },
            Check {
                what: "sweep: shading, |L + V| = 1e-7",
                run: |r| shading_case(r, "L + V of length 1e-7 (H undefined in f32)"),
            },
        ],
    },
    Guard {
        name: "LIGHT_AT_POINT",
        place: "include/shading.glsl, light_at",
        extreme: "a surface point at a point light: no direction (normalize(0) = 0/0, NaN)",
        checks: &[Check {
            what: "probe: light_at with P at the light",
            run: light_at_point,
        }],
    },
    Guard {
        name: "LIGHT_DISTANCE",
        place: "include/shading.glsl, light_falloff",
        extreme: "a surface point near an inverse-square light: 1 / d^2 overflows as d -> 0",
        checks: &[
            Check {
                what: "probe: inverse-square factor at d = 1e-3 .. 1e-11",
                run: light_distance,
            },
            Check {
                what: "sweep: shading, a light 1e-3 from the surface",
                run: |r| shading_case(r, "inverse-square light 1e-3 from the surface"),
            },
        ],
    },
    Guard {
        name: "ZERO_POW_ZERO",
        place: "include/shading.glsl, blinn_phong_specular",
        extreme: "shininess 0 where max(N.H, 0) = 0: pow(0, 0) is undefined in GLSL",
        checks: &[
            Check {
                what: "probe: specular term at N.H <= 0, n = 0",
                run: zero_pow_zero,
            },
            Check {
                what: "sweep: shading, 0^0",
                run: zero_pow_zero_scene,
            },
        ],
    },
    Guard {
        name: "SPECAA_KAPPA",
        place: "include/shading.glsl, specaa_shininess (a clamp of the method)",
        extreme: "a huge normal variance (silhouettes, creases)",
        checks: &[Check {
            what: "probe: widening under a huge variance",
            run: specaa_kappa,
        }],
    },
    Guard {
        name: "SPECAA_ROUGHEST",
        place: "include/shading.glsl, specaa_shininess",
        extreme: "low shininess plus widening: alpha'^2 > 1, a negative exponent",
        checks: &[Check {
            what: "probe: widened shininess of n = 0 .. 1",
            run: specaa_roughest,
        }],
    },
    Guard {
        name: "PAPER_AREA",
        place: "include/barycentric.glsl, paper_coordinate",
        extreme: "a point on or near an edge: the side-length bracket cancels below 0",
        checks: &[Check {
            what: "probe: paper coordinate on the edges",
            run: paper_area,
        }],
    },
    Guard {
        name: "PARALLEL_RAY",
        place: "include/footprint.glsl, ray_meets_plane (backproject_ray; include/candidates.glsl's candidate_point)",
        extreme: "a sample ray within 1e-7 rad of the plane (grazing view)",
        checks: &[Check {
            what: "probe: back-projection of near-parallel rays",
            run: parallel_ray,
        }],
    },
    Guard {
        name: "RAY_RANGE",
        place: "include/footprint.glsl, ray_meets_plane (backproject_ray; include/candidates.glsl's candidate_point)",
        extreme: "a sample ray past the horizon: it meets the plane behind the eye",
        checks: &[Check {
            what: "probe: back-projection of rays meeting the plane behind",
            run: ray_range,
        }],
    },
    Guard {
        name: "EDGE_ON_PLANE",
        place: "include/footprint.glsl, plane_jacobian_ray",
        extreme: "the centre ray within 1e-7 rad of the plane: n.d = 0, an infinite Jacobian",
        checks: &[Check {
            what: "probe: Jacobian of an edge-on plane",
            run: edge_on_plane,
        }],
    },
    Guard {
        name: "ANISOTROPY",
        place: "include/footprint.glsl, anisotropy_clamp (a clamp, --max-anisotropy)",
        extreme: "footprint anisotropy beyond the limit (1e4 near 89.99 degrees)",
        checks: &[Check {
            what: "probe: clamp of footprints with ratios 1e2 .. 1e5",
            run: anisotropy,
        }],
    },
    Guard {
        name: "MAJOR_AXIS",
        place: "include/footprint.glsl, anisotropy_clamp",
        extreme: "axes along x and y with the major one along y: the eigenvector formula is 0",
        checks: &[Check {
            what: "probe: clamp of axis-aligned footprints",
            run: major_axis,
        }],
    },
    Guard {
        name: "CENTRE_RAY",
        place: "include/footprint.glsl, centre_point (anisotropic.frag)",
        extreme: "the pixel centre's ray within 1e-7 rad of the plane, or a triangle without a \
                  plane in f32: no usable intersection",
        checks: &[Check {
            what: "probe: the centre of a pixel whose ray is parallel to the plane, or of a \
                   collinear triangle",
            run: centre_ray,
        }],
    },
    Guard {
        name: "EMPTY_FOOTPRINT",
        place: "anisotropic.frag, main",
        extreme: "no footprint sample survives the inside test (a sliver): 0/0",
        checks: &[Check {
            what: "sweep: triangle size 0.1 px",
            run: empty_footprint_scene,
        }],
    },
    Guard {
        name: "TAA_NO_TAP",
        place: "taa.comp, main",
        extreme: "no history tap left (reprojected off screen, or every tap another surface): \
                  the bilinear weights sum to 0, 0/0",
        checks: &[Check {
            what: "sweep: TAA (no clamp) over a 90-degree turn in one frame",
            run: taa_turn,
        }],
    },
    Guard {
        name: "WALK_DEGENERATE",
        place: "include/walk.glsl, walk_mesh (the test per triangle in triangle_setup.comp)",
        extreme: "a walk enters a zero-area neighbour: its coordinates are 0/0",
        checks: &[Check {
            what: "sweep: walking, a zero-area triangle in every quad",
            run: walk_degenerate_scene,
        }],
    },
];

/// The guard names that the shader sources wrap in `NO_GUARD_<NAME>`.
pub fn guards_in_shaders() -> Vec<String> {
    let mut names: Vec<String> = anisophong::render::shaders::LIBRARY
        .iter()
        .flat_map(|(_, text)| {
            text.match_indices("NO_GUARD_").map(move |(i, _)| {
                text[i + 9..]
                    .chars()
                    .take_while(|c| c.is_ascii_uppercase() || c.is_ascii_digit() || *c == '_')
                    .collect::<String>()
            })
        })
        // "NO_GUARD_<NAME>" in the comments that explain the scheme.
        .filter(|n| !n.is_empty())
        .collect();
    names.sort();
    names.dedup();
    names
}
