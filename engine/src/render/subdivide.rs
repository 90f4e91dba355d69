//! The subdivision rule of the paper as a pre-pass: every triangle whose enlarged normals (5)
//! have a pair more than 90 degrees apart is split 1-to-4 at its edge midpoints, repeatedly,
//! up to a depth limit. Neighbours of a split edge are split too (into 2, 3 or 4, the
//! red-green rule), so no T-junction appears; edges are keyed by position ids, so seams that
//! duplicate vertices for their normals stay closed. New vertex normals at edge midpoints are
//! normalize(Ni + Nj) (with the guard of formula (2) for opposite normals).
use std::collections::HashMap;

use glam::DVec3;
use serde::Serialize;

use crate::method::enlarged_triangle::needs_split;
use crate::method::normal_field::midpoint_normal;
use crate::scene::mesh::Mesh;

/// What the pre-pass did.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct SubdivStats {
    /// Triangles before the pre-pass.
    pub input_triangles: usize,
    /// Triangles that met the rule and were split (counted at every level).
    pub split_triangles: usize,
    /// Triangles after it.
    pub output_triangles: usize,
    /// Levels actually run.
    pub levels: u32,
    /// Triangles still meeting the rule at the depth limit.
    pub unresolved: usize,
    /// The pre-pass stopped early because another level could exceed MAX_TRIANGLES.
    pub stopped_at_budget: bool,
}

/// The most triangles the pre-pass may produce (each level can multiply the count by 4).
pub const MAX_TRIANGLES: usize = 1 << 23;

fn face_normal(m: &Mesh, t: [u32; 3]) -> DVec3 {
    let [a, b, c] = t.map(|i| m.positions[i as usize]);
    let n = (b - a).cross(c - a);
    let sum = t.iter().map(|&i| m.normals[i as usize]).sum::<DVec3>();
    let f = n.try_normalize().unwrap_or(DVec3::Z);
    if f.dot(sum) < 0.0 {
        -f
    } else {
        f
    }
}

fn marked(m: &Mesh, t: [u32; 3]) -> bool {
    needs_split(t.map(|i| m.normals[i as usize]))
}

/// Run the pre-pass. Returns the mesh unchanged (cloned) when nothing needs splitting.
pub fn subdivide(mesh: &Mesh, max_depth: u32) -> (Mesh, SubdivStats) {
    subdivide_within(mesh, max_depth, MAX_TRIANGLES)
}

/// The pre-pass with a triangle budget: a level that could exceed `budget` is not run.
pub fn subdivide_within(mesh: &Mesh, max_depth: u32, budget: usize) -> (Mesh, SubdivStats) {
    let mut m = mesh.clone();
    let mut stats = SubdivStats {
        input_triangles: mesh.triangle_count(),
        ..Default::default()
    };
    for _ in 0..max_depth {
        let marks: Vec<bool> = m.indices.iter().map(|&t| marked(&m, t)).collect();
        let count = marks.iter().filter(|&&b| b).count();
        if count == 0 {
            break;
        }
        // Guard: a deep limit on a large mesh could need more memory than the machine has.
        if m.triangle_count() + 3 * count * 4 > budget {
            stats.stopped_at_budget = true;
            log::warn!(
                "subdivision stopped after {} levels: the next could exceed {budget} triangles",
                stats.levels
            );
            break;
        }
        stats.split_triangles += count;
        stats.levels += 1;
        m = split_level(&m, &marks);
    }
    stats.unresolved = m.indices.iter().filter(|&&t| marked(&m, t)).count();
    stats.output_triangles = m.triangle_count();
    (m, stats)
}

fn edge_key(m: &Mesh, a: u32, b: u32) -> (u32, u32) {
    let (pa, pb) = (m.position_ids[a as usize], m.position_ids[b as usize]);
    (pa.min(pb), pa.max(pb))
}

fn split_level(m: &Mesh, marks: &[bool]) -> Mesh {
    // Edges to split: every edge of a marked triangle, as geometric (position-id) edges.
    let mut split_edges = std::collections::HashSet::new();
    for (t, _) in m.indices.iter().zip(marks).filter(|(_, &k)| k) {
        for e in 0..3 {
            split_edges.insert(edge_key(m, t[e], t[(e + 1) % 3]));
        }
    }
    let mut out = m.clone();
    out.indices.clear();
    let mut next_pid = m.position_ids.iter().copied().max().map_or(0, |x| x + 1);
    let mut pid_of_edge: HashMap<(u32, u32), u32> = HashMap::new();
    // A midpoint vertex per (geometric edge, the two vertex records): vertices that share a
    // position but not a normal get their own midpoint normal on the same midpoint position.
    let mut vert_of_edge: HashMap<(u32, u32), u32> = HashMap::new();
    let mut midpoint = |out: &mut Mesh, a: u32, b: u32, face: DVec3| -> u32 {
        let vk = (a.min(b), a.max(b));
        if let Some(&v) = vert_of_edge.get(&vk) {
            return v;
        }
        let key = edge_key(m, a, b);
        let pid = *pid_of_edge.entry(key).or_insert_with(|| {
            next_pid += 1;
            next_pid - 1
        });
        // The same position bits whichever side computes it: order by position id.
        let (lo, hi) = if m.position_ids[a as usize] <= m.position_ids[b as usize] {
            (a, b)
        } else {
            (b, a)
        };
        let p = (m.positions[lo as usize] + m.positions[hi as usize]) * 0.5;
        let n = midpoint_normal(m.normals[lo as usize], m.normals[hi as usize], face);
        out.positions.push(p);
        out.normals.push(n);
        out.position_ids.push(pid);
        if m.params.len() == m.positions.len() {
            out.params
                .push((m.params[lo as usize] + m.params[hi as usize]) * 0.5);
        }
        // Texture coordinates are linear over the triangle: the midpoint's is the mean.
        if m.texcoords.len() == m.positions.len() {
            out.texcoords
                .push((m.texcoords[lo as usize] + m.texcoords[hi as usize]) * 0.5);
        }
        let v = (out.positions.len() - 1) as u32;
        vert_of_edge.insert(vk, v);
        v
    };
    for &t in &m.indices {
        let face = face_normal(m, t);
        let s: [bool; 3] =
            std::array::from_fn(|e| split_edges.contains(&edge_key(m, t[e], t[(e + 1) % 3])));
        let mids: [Option<u32>; 3] =
            std::array::from_fn(|e| s[e].then(|| midpoint(&mut out, t[e], t[(e + 1) % 3], face)));
        let [a, b, c] = t;
        match mids {
            [None, None, None] => out.indices.push(t),
            [Some(ab), Some(bc), Some(ca)] => {
                out.indices
                    .extend([[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]);
            }
            _ => {
                // Rotate so that the split edges come first: edge 0 is split.
                let r = (0..3)
                    .find(|&r| mids[r].is_some() && (mids[(r + 2) % 3].is_none()))
                    .unwrap_or(0);
                let v = [t[r], t[(r + 1) % 3], t[(r + 2) % 3]];
                let mm = [mids[r], mids[(r + 1) % 3], mids[(r + 2) % 3]];
                match mm {
                    [Some(m0), None, None] => {
                        out.indices.extend([[v[0], m0, v[2]], [m0, v[1], v[2]]])
                    }
                    [Some(m0), Some(m1), None] => {
                        out.indices
                            .extend([[v[0], m0, v[2]], [m0, v[1], m1], [m0, m1, v[2]]])
                    }
                    _ => out.indices.push(t),
                }
            }
        }
    }
    out
}

/// Every geometric edge (by position ids) and how many triangles use it.
pub fn edge_use_counts(m: &Mesh) -> HashMap<(u32, u32), usize> {
    let mut counts = HashMap::new();
    for t in &m.indices {
        for e in 0..3 {
            *counts.entry(edge_key(m, t[e], t[(e + 1) % 3])).or_insert(0) += 1;
        }
    }
    counts
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::builtin::{build, BuiltinParams};

    #[test]
    fn cube_is_split_and_stays_watertight() {
        let cube = build("cube", &BuiltinParams::default(), "test").unwrap();
        assert!(edge_use_counts(&cube).values().all(|&c| c == 2));
        let (m, stats) = subdivide(&cube, 4);
        assert!(stats.split_triangles > 0, "{stats:?}");
        assert!(m.triangle_count() > cube.triangle_count());
        let counts = edge_use_counts(&m);
        assert!(
            counts.values().all(|&c| c == 2),
            "an edge is not shared by exactly two triangles"
        );
        // Areas add up: splitting changes no geometry.
        let area = |m: &Mesh| -> f64 {
            m.indices
                .iter()
                .map(|t| {
                    let [a, b, c] = t.map(|i| m.positions[i as usize]);
                    (b - a).cross(c - a).length() * 0.5
                })
                .sum()
        };
        assert!((area(&m) - area(&cube)).abs() < 1e-9);
        for n in &m.normals {
            assert!((n.length() - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn the_triangle_budget_stops_the_pre_pass() {
        // Guard test: without the budget a deep limit on a large mesh runs out of memory; here
        // a small budget stands for it.
        let cube = build("cube", &BuiltinParams::default(), "test").unwrap();
        let (full, s_full) = subdivide_within(&cube, 4, usize::MAX);
        assert!(!s_full.stopped_at_budget && s_full.levels >= 2);
        let (m, s) = subdivide_within(&cube, 4, 100);
        assert!(s.stopped_at_budget, "{s:?}");
        assert!(m.triangle_count() <= 100 && m.triangle_count() < full.triangle_count());
        assert!(
            edge_use_counts(&m).values().all(|&c| c == 2),
            "still watertight"
        );
    }

    #[test]
    fn smooth_sphere_is_left_alone() {
        let s = build("sphere", &BuiltinParams::default(), "test").unwrap();
        let (m, stats) = subdivide(&s, 4);
        assert_eq!(stats.split_triangles, 0);
        assert_eq!(m.triangle_count(), s.triangle_count());
    }
}
