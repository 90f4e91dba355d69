//! Procedural meshes named `builtin:NAME` in scene files.
use std::f64::consts::{PI, TAU};

use glam::{DVec2, DVec3};
use serde::Deserialize;

use super::mesh::Mesh;
use super::surface::Surface;
use crate::error::{EngineError, Result};

/// Parameters of a builtin mesh (`[objects.params]`); each builtin reads the ones it uses.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BuiltinParams {
    /// Tessellation: segments around (sphere, torus) or along each side (wavy-plane).
    pub segments: Option<u32>,
    /// Radius (sphere), major radius (torus), half-width (planes), half-edge (cube).
    pub size: Option<f64>,
    /// Ripple height of the wavy plane.
    pub amplitude: Option<f64>,
    /// Number of ripple periods across the wavy plane.
    pub waves: Option<f64>,
    /// Minor radius of the torus.
    pub minor: Option<f64>,
}

/// The builtin meshes' names (`builtin:NAME` in scene files).
pub const NAMES: &[&str] = &["sphere", "torus", "wavy-plane", "cube", "plane"];

/// Build builtin `name` with `p`; `what` names it in messages.
pub fn build(name: &str, p: &BuiltinParams, what: &str) -> Result<Mesh> {
    let bad =
        |key: &str, why: &str| EngineError::Scene(format!("{what}: key 'params.{key}' {why}"));
    let size = p.size.unwrap_or(1.0);
    if !(size.is_finite() && size > 0.0) {
        return Err(bad("size", "must be a positive finite number"));
    }
    let segments = p.segments.unwrap_or(match name {
        "wavy-plane" => 96,
        "torus" => 48,
        _ => 32,
    });
    // Guard against a small file claiming a huge mesh: at most 1024 segments (a wavy plane of
    // 2 million triangles).
    if !(3..=1024).contains(&segments) {
        return Err(bad("segments", "must be from 3 to 1024"));
    }
    for (key, v) in [
        ("amplitude", p.amplitude),
        ("waves", p.waves),
        ("minor", p.minor),
    ] {
        if v.is_some_and(|v| !v.is_finite()) {
            return Err(bad(key, "must be a finite number"));
        }
    }
    let mesh = match name {
        "sphere" => sphere(size, segments),
        "torus" => {
            let minor = p.minor.unwrap_or(0.35 * size);
            if !(minor > 0.0 && minor < size) {
                return Err(bad("minor", "must be in (0, size)"));
            }
            torus(size, minor, segments)
        }
        "wavy-plane" => wavy_plane(
            size,
            segments,
            p.amplitude.unwrap_or(0.02),
            p.waves.unwrap_or(8.0),
        ),
        "cube" => cube(size),
        "plane" => wavy_plane(size, 1, 0.0, 0.0),
        _ => {
            return Err(EngineError::Scene(format!(
                "{what}: unknown builtin mesh 'builtin:{name}'; known: {}",
                NAMES.join(", ")
            )))
        }
    };
    Ok(mesh)
}

/// Grid of (u, v) in [0,1]^2 with `nu` x `nv` cells; `f` gives position and normal. Every
/// vertex keeps its (u, v) so that the analytic surface can be evaluated at interpolated
/// parameters; a wrapped seam (`wrap_u`) has its own u = 1 column, welded to u = 0 by
/// position id.
fn grid(nu: u32, nv: u32, wrap_u: bool, f: impl Fn(f64, f64) -> (DVec3, DVec3)) -> Mesh {
    let mut m = Mesh::default();
    let cols = nu + 1;
    for j in 0..=nv {
        for i in 0..cols {
            let (u, v) = (i as f64 / nu as f64, j as f64 / nv as f64);
            let (p, n) = f(u, v);
            m.positions.push(p);
            m.normals.push(n.normalize_or(DVec3::Y));
            let id = if wrap_u && i == nu {
                j * cols
            } else {
                j * cols + i
            };
            m.position_ids.push(id);
            m.params.push(DVec2::new(u, v));
        }
    }
    let idx = |i: u32, j: u32| j * cols + i;
    for j in 0..nv {
        for i in 0..nu {
            let (a, b, c, d) = (idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1));
            m.indices.push([a, d, c]);
            m.indices.push([a, c, b]);
        }
    }
    m
}

fn sphere(r: f64, segments: u32) -> Mesh {
    let rings = (segments / 2).max(2);
    let mut m = grid(segments, rings, true, |u, v| {
        let (phi, theta) = (u * TAU, v * PI);
        let n = DVec3::new(
            theta.sin() * phi.cos(),
            theta.cos(),
            -theta.sin() * phi.sin(),
        );
        (n * r, n)
    });
    // The poles are one point each: weld their ring so that no sliver of zero area remains
    // with a gap, and drop the degenerate triangles.
    let cols = segments + 1;
    let last = rings * cols;
    for i in 0..cols {
        m.position_ids[i as usize] = 0;
        m.position_ids[(last + i) as usize] = last;
    }
    m.indices.retain(|t| {
        let ids = t.map(|v| m.position_ids[v as usize]);
        ids[0] != ids[1] && ids[1] != ids[2] && ids[0] != ids[2]
    });
    m.surface = Some(Surface::Sphere);
    m
}

fn torus(major: f64, minor: f64, segments: u32) -> Mesh {
    let mut m = grid(segments, (segments / 2).max(3), true, |u, v| {
        let (a, b) = (u * TAU, v * TAU);
        let n = DVec3::new(b.cos() * a.cos(), b.sin(), -b.cos() * a.sin());
        let centre = DVec3::new(a.cos(), 0.0, -a.sin()) * major;
        (centre + n * minor, n)
    });
    // Close the seam in v: the last ring is the first.
    let cols = segments + 1;
    let rows = (segments / 2).max(3);
    for i in 0..cols {
        m.position_ids[(rows * cols + i) as usize] = m.position_ids[i as usize];
    }
    m.surface = Some(Surface::Torus { major, minor });
    m
}

/// A square of half-width `size` in the XZ plane (y up) with a ripple along z (crests
/// parallel to x, so a camera looking down -z sees them crowd towards the horizon):
/// y = amplitude * sin(2 pi waves (z + size) / (2 size)).
fn wavy_plane(size: f64, segments: u32, amplitude: f64, waves: f64) -> Mesh {
    let k = TAU * waves / (2.0 * size);
    let mut m = grid(segments, segments, false, |u, v| {
        let x = -size + 2.0 * size * u;
        let z = size - 2.0 * size * v;
        let y = amplitude * (k * (z + size)).sin();
        let dydz = amplitude * k * (k * (z + size)).cos();
        (DVec3::new(x, y, z), DVec3::new(0.0, 1.0, -dydz))
    });
    m.surface = Some(Surface::Wavy { size, amplitude, k });
    m
}

/// An axis-aligned cube of half-edge `h` with 8 shared corners whose normals are the average
/// of the three faces' (the case the subdivision rule exists for).
fn cube(h: f64) -> Mesh {
    let mut m = Mesh::default();
    for i in 0..8u32 {
        let p = DVec3::new(
            if i & 1 != 0 { h } else { -h },
            if i & 2 != 0 { h } else { -h },
            if i & 4 != 0 { h } else { -h },
        );
        m.positions.push(p);
        m.normals.push(p.normalize());
        m.position_ids.push(i);
    }
    let quads = [
        [0, 2, 3, 1], // -z
        [4, 5, 7, 6], // +z
        [0, 1, 5, 4], // -y
        [2, 6, 7, 3], // +y
        [0, 4, 6, 2], // -x
        [1, 3, 7, 5], // +x
    ];
    for q in quads {
        m.indices.push([q[0], q[1], q[2]]);
        m.indices.push([q[0], q[2], q[3]]);
    }
    m
}
