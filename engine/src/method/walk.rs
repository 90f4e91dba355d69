//! Walking the mesh (`--edge walk`), in f64; the twin of shaders/include/walk.glsl, decision
//! for decision. A footprint sample outside its pixel's triangle crosses the edge it leaves
//! through (its most negative barycentric coordinate) into the neighbour, where its ray meets
//! the neighbour's plane; it goes on until it lies inside a triangle, or the walk ends early.
//! Where the neighbour faces away (the ray passes over a crest), the ray is followed along its
//! track on the mesh to the surface behind (`pass_over`).
use std::collections::HashMap;

use glam::DVec3;

use super::barycentric;
use super::footprint::backproject_ray;
use super::pixel::PreparedTriangle;

/// No neighbour across an edge: a boundary, a degenerate edge, or a non-manifold edge (three
/// or more triangles on it).
pub const NONE: u32 = u32::MAX;

/// The neighbours of every triangle: entry i is the triangle across the edge opposite vertex
/// i (where coordinate c_i is 0), or [`NONE`]. Edges are welded by position (bit for bit, -0 as
/// +0), so vertices duplicated for their normals or uvs (OBJ seams) do not stop a walk.
pub fn adjacency(positions: &[DVec3], indices: &[[u32; 3]]) -> Vec<[u32; 3]> {
    let key = |p: DVec3| {
        // + 0.0 turns -0.0 into +0.0, so that the two zeros weld.
        let p = p + DVec3::ZERO;
        [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()]
    };
    let mut ids: HashMap<[u64; 3], u32> = HashMap::new();
    let welded: Vec<u32> = positions
        .iter()
        .map(|&p| {
            let next = ids.len() as u32;
            *ids.entry(key(p)).or_insert(next)
        })
        .collect();
    // Each undirected edge: the (triangle, edge) pairs on it.
    let mut edges: HashMap<(u32, u32), Vec<(u32, usize)>> = HashMap::new();
    for (t, tri) in indices.iter().enumerate() {
        for i in 0..3 {
            let (a, b) = (
                welded[tri[(i + 1) % 3] as usize],
                welded[tri[(i + 2) % 3] as usize],
            );
            if a == b {
                continue; // a collapsed edge has no neighbour
            }
            edges
                .entry((a.min(b), a.max(b)))
                .or_default()
                .push((t as u32, i));
        }
    }
    let mut out = vec![[NONE; 3]; indices.len()];
    for pairs in edges.values() {
        if let [(t0, e0), (t1, e1)] = pairs[..] {
            if t0 != t1 {
                out[t0 as usize][e0] = t1;
                out[t1 as usize][e1] = t0;
            }
        }
    }
    out
}

/// Where a walk ended before its sample lay inside a triangle.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum WalkEnd {
    /// The edge it leaves through has no neighbour.
    Boundary,
    /// `--max-walk` crossings were made.
    Cap,
    /// The neighbour faces away from the ray (the ray passes a silhouette).
    Facing,
    /// The ray does not usably meet the neighbour's plane (parallel, or behind the eye).
    Miss,
    /// The neighbour has no usable plane (corners collinear to f32's precision).
    Degenerate,
    /// In the neighbour the sample is outside through the edge it came in by, by more than
    /// [`TIE`]: the ray passes between the two planes.
    Fold,
}

/// How far outside the entry edge a sample may lie in the triangle it walked into and still
/// count as on that edge (a tie, up to the rounding of the two planes' coordinates in f32).
pub const TIE: f64 = 1e-4;

/// The triangles a walk reads, by index.
pub trait Triangles {
    /// Triangle `i`, prepared.
    fn triangle(&self, i: u32) -> &PreparedTriangle;
}

impl Triangles for Vec<PreparedTriangle> {
    fn triangle(&self, i: u32) -> &PreparedTriangle {
        &self[i as usize]
    }
}

/// The end of one sample's walk: the triangle it lies in (`end` None) or the last triangle it
/// reached (`end` Some), its coordinates there and its point on that triangle's plane.
#[derive(Clone, Copy, Debug)]
pub struct Walked {
    /// The triangle reached.
    pub triangle: u32,
    /// The sample's barycentric coordinates there.
    pub c: DVec3,
    /// The sample's point on that triangle's plane (view space).
    pub p: DVec3,
    /// Edges crossed.
    pub steps: u32,
    /// Why the walk ended early, if it did.
    pub end: Option<WalkEnd>,
    /// It passed over a silhouette to get there (`pass_over`).
    pub passed_over: bool,
}

/// What the walks of a render did (`--edge walk`): the f64 twin counts them.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct WalkStats {
    /// Footprint samples evaluated (K per pixel where K > 1).
    pub samples: u64,
    /// Samples outside their pixel's triangle, which walked.
    pub walked: u64,
    /// Of those, the ones that ended inside a triangle.
    pub arrived: u64,
    /// Of the arrivals, those that passed over a silhouette to get there.
    pub passed_over: u64,
    /// Edge crossings, summed over the walks, and the most in one.
    pub steps: u64,
    /// The most edge crossings of one walk.
    pub max_steps: u32,
    /// Walks that ended early, by cause (then `--walk-fallback` decides).
    pub boundary: u64,
    /// Walks that reached `--max-walk` crossings.
    pub cap: u64,
    /// Walks that reached a back-facing triangle.
    pub facing: u64,
    /// Walks whose ray missed the next triangle's plane.
    pub miss: u64,
    /// Walks that reached a degenerate triangle.
    pub degenerate: u64,
    /// Walks that reached a fold (the ray's plane point behind the eye).
    pub fold: u64,
}

impl WalkStats {
    /// Count one walk.
    pub fn add(&mut self, w: &Walked) {
        self.walked += 1;
        self.steps += w.steps as u64;
        self.max_steps = self.max_steps.max(w.steps);
        self.passed_over += w.passed_over as u64;
        match w.end {
            None => self.arrived += 1,
            Some(WalkEnd::Boundary) => self.boundary += 1,
            Some(WalkEnd::Cap) => self.cap += 1,
            Some(WalkEnd::Facing) => self.facing += 1,
            Some(WalkEnd::Miss) => self.miss += 1,
            Some(WalkEnd::Degenerate) => self.degenerate += 1,
            Some(WalkEnd::Fold) => self.fold += 1,
        }
    }

    /// Add another render's (or thread's) counts.
    pub fn merge(&mut self, o: &WalkStats) {
        self.samples += o.samples;
        self.walked += o.walked;
        self.arrived += o.arrived;
        self.passed_over += o.passed_over;
        self.steps += o.steps;
        self.max_steps = self.max_steps.max(o.max_steps);
        self.boundary += o.boundary;
        self.cap += o.cap;
        self.facing += o.facing;
        self.miss += o.miss;
        self.degenerate += o.degenerate;
        self.fold += o.fold;
    }

    /// Walks that ended early.
    pub fn fell_back(&self) -> u64 {
        self.walked - self.arrived
    }
}

/// The mesh a walk runs on.
pub struct WalkMesh<'a> {
    /// Its triangles, prepared.
    pub triangles: &'a dyn Triangles,
    /// Each triangle's neighbours across the edges opposite A, B and C (`NONE` where none).
    pub adjacency: &'a [[u32; 3]],
}

/// Walk the sample whose ray from the eye (the origin) has direction `d`, starting on
/// triangle `start` at coordinates `c` and plane point `p`. `facing` is the sign of the start
/// triangle's face normal against the pixel centre's ray: a neighbour whose face normal has
/// the other sign against `d` faces away. `eps` is the inside test's epsilon.
///
/// Ties: the edge a sample came in through is never crossed back, so a sample on a shared
/// edge or vertex (inside both triangles up to rounding, [`TIE`]) stays in the first triangle
/// that holds it; none is lost, none counted twice.
#[allow(clippy::too_many_arguments)]
pub fn walk(
    mesh: &WalkMesh<'_>,
    start: u32,
    c: DVec3,
    p: DVec3,
    d: DVec3,
    facing: f64,
    eps: f64,
    max_walk: u32,
) -> Walked {
    let mut w = Walked {
        triangle: start,
        c,
        p,
        steps: 0,
        end: None,
        passed_over: false,
    };
    let mut from = NONE;
    loop {
        let adj = mesh.adjacency[w.triangle as usize];
        let outside = |c: f64| c.is_nan() || c < -eps;
        // The edge it leaves through: the most negative coordinate other than the entry
        // edge's. A NaN coordinate counts as outside (crossed unless a negative one is worse).
        let mut exit: Option<usize> = None;
        let mut entry: Option<usize> = None;
        for (i, &n) in adj.iter().enumerate() {
            if from != NONE && n == from {
                entry = Some(i);
            } else if outside(w.c[i]) && exit.map_or(true, |e| w.c[i] < w.c[e]) {
                exit = Some(i);
            }
        }
        let ended = |w: Walked, end| Walked {
            end: Some(end),
            ..w
        };
        let Some(e) = exit else {
            // Outside through the entry edge only: on the shared edge up to rounding (a tie,
            // it stays here), or the ray passes between the two planes (over a fold).
            return match entry {
                // (NaN, or below -TIE: either is a fold.)
                Some(i) if outside(w.c[i]) && (w.c[i].is_nan() || w.c[i] < -TIE) => {
                    ended(w, WalkEnd::Fold)
                }
                _ => w,
            };
        };
        if w.steps >= max_walk {
            return ended(w, WalkEnd::Cap);
        }
        let next = adj[e];
        if next == NONE {
            return ended(w, WalkEnd::Boundary);
        }
        let t = mesh.triangles.triangle(next);
        // Guard (WALK_DEGENERATE, as in walk.glsl): a neighbour whose corners are collinear to
        // f32's precision (|n| below 1e-5 |B - A| |C - A|) has no usable coordinates; the walk
        // ends on the last triangle with a plane, whose coordinates extrapolate still uses.
        // Tested before the facing test: its face normal is noise too.
        if degenerate(t) {
            return ended(w, WalkEnd::Degenerate);
        }
        let nd = t.face.dot(d);
        if nd * facing <= 0.0 || nd.is_nan() {
            // The ray passes over a silhouette: follow it to the surface behind, or end here.
            let args = (w.triangle, next, w.steps + 1);
            return pass_over(mesh, args, d, facing, eps, max_walk)
                .unwrap_or_else(|| ended(w, WalkEnd::Facing));
        }
        // As backproject (footprint.rs): a ray within 1e-7 rad of the plane, or meeting it
        // behind the eye or beyond 1e30, does not usably meet it.
        let Some(q) = backproject_ray(d, t.p[0], t.face) else {
            return ended(w, WalkEnd::Miss);
        };
        from = w.triangle;
        w = Walked {
            triangle: next,
            c: barycentric::signed(q, t.p[0], t.p[1], t.p[2]),
            p: q,
            steps: w.steps + 1,
            end: None,
            passed_over: false,
        };
    }
}

/// Guard (WALK_DEGENERATE, as in walk.glsl): corners collinear to f32's precision (|n| below
/// 1e-5 |B - A| |C - A|, the sine of the angle at A): no usable coordinates.
fn degenerate(t: &PreparedTriangle) -> bool {
    let (e1, e2) = (t.p[1] - t.p[0], t.p[2] - t.p[0]);
    let n2 = t.n.length_squared();
    n2.is_nan() || n2 <= 1e-10 * e1.length_squared() * e2.length_squared()
}

/// A walk whose next triangle faces away: the sample's ray passes over a silhouette (a crest
/// of the surface) and meets, if anything, the surface behind it, which the walk by ray and
/// plane cannot reach (in the triangle beyond the crest the ray meets the plane in front of
/// the crest: a fold). Instead the ray is followed along its track on the mesh: in each
/// triangle the coordinates of the ray's points t d, projected on the plane, are affine in t,
/// c(t) = c(0) + t (c(d) - c(0)), and the track leaves through the edge (not the one it came
/// in by) whose coordinate falls to 0 first. The first triangle on the track that faces the
/// eye as the start triangle does and that the ray meets inside (the inside test's `eps`) is
/// where the sample lies. `(from, first, steps)`: the triangle it left, the one facing away
/// that it enters, and the crossings so far. None (the walk ends at the silhouette, as
/// before) where the track reaches a boundary, a degenerate triangle or the step cap, or
/// does not leave a triangle.
fn pass_over(
    mesh: &WalkMesh<'_>,
    (mut from, mut tri, mut steps): (u32, u32, u32),
    d: DVec3,
    facing: f64,
    eps: f64,
    max_walk: u32,
) -> Option<Walked> {
    loop {
        let t = mesh.triangles.triangle(tri);
        if degenerate(t) {
            return None;
        }
        let [a, b, c] = t.p;
        // Facing the eye as the start does, and the ray meets the plane usably (as in walk)
        // and inside: arrived.
        let front = t.face.dot(d) * facing > 0.0;
        if let Some(q) = backproject_ray(d, a, t.face).filter(|_| front) {
            let cq = barycentric::signed(q, a, b, c);
            if barycentric::inside_robust(cq, eps) {
                return Some(Walked {
                    triangle: tri,
                    c: cq,
                    p: q,
                    steps,
                    end: None,
                    passed_over: true,
                });
            }
        }
        if steps >= max_walk {
            return None;
        }
        let c0 = barycentric::signed(DVec3::ZERO, a, b, c);
        let cd = barycentric::signed(d, a, b, c) - c0;
        let adj = mesh.adjacency[tri as usize];
        // The exit: the first coordinate to fall to 0 as t grows (NaN never exits).
        let mut exit: Option<(usize, f64)> = None;
        for i in 0..3 {
            if adj[i] != from && cd[i] < 0.0 {
                let ti = -c0[i] / cd[i];
                if exit.map_or(true, |(_, te)| ti < te) {
                    exit = Some((i, ti));
                }
            }
        }
        let next = adj[exit?.0];
        if next == NONE {
            return None;
        }
        (from, tri, steps) = (tri, next, steps + 1);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::method::normal_field::unit_normal;

    /// An n x n grid of quads (two triangles each) on the plane z = -3 - y, in view space.
    fn grid(n: usize, size: f64) -> (Vec<DVec3>, Vec<[u32; 3]>) {
        let mut pos = Vec::new();
        for j in 0..=n {
            for i in 0..=n {
                let x = (i as f64 / n as f64 - 0.5) * size;
                let y = (j as f64 / n as f64 - 0.5) * size;
                pos.push(DVec3::new(x, y, -3.0 - y));
            }
        }
        let mut idx = Vec::new();
        let v = |i: usize, j: usize| (j * (n + 1) + i) as u32;
        for j in 0..n {
            for i in 0..n {
                idx.push([v(i, j), v(i + 1, j), v(i + 1, j + 1)]);
                idx.push([v(i, j), v(i + 1, j + 1), v(i, j + 1)]);
            }
        }
        (pos, idx)
    }

    fn prepared(
        pos: &[DVec3],
        idx: &[[u32; 3]],
        normal: impl Fn(DVec3) -> DVec3,
    ) -> Vec<PreparedTriangle> {
        idx.iter()
            .map(|t| {
                PreparedTriangle::new(
                    t.map(|i| pos[i as usize]),
                    t.map(|i| normal(pos[i as usize])),
                )
            })
            .collect()
    }

    fn hit(t: &PreparedTriangle, d: DVec3) -> Option<(DVec3, DVec3)> {
        let dist = t.face.dot(t.p[0]) / t.face.dot(d);
        let q = d * dist;
        Some((q, barycentric::signed(q, t.p[0], t.p[1], t.p[2]))).filter(|_| dist > 0.0)
    }

    /// The triangle a ray meets first, by brute force.
    fn cast(tris: &[PreparedTriangle], d: DVec3) -> Option<u32> {
        let mut best: Option<(f64, u32)> = None;
        for (i, t) in tris.iter().enumerate() {
            if let Some((q, c)) = hit(t, d) {
                if barycentric::inside_robust(c, 1e-12) && best.is_none_or(|b| q.length() < b.0) {
                    best = Some((q.length(), i as u32));
                }
            }
        }
        best.map(|b| b.1)
    }

    #[test]
    fn a_grid_is_welded_into_a_manifold() {
        let (pos, idx) = grid(4, 2.0);
        let adj = adjacency(&pos, &idx);
        let inner = adj.iter().flatten().filter(|&&a| a != NONE).count();
        // 4 x 4 quads: 32 triangles, 3 * 32 edge slots, 16 boundary edges.
        assert_eq!(inner, 3 * 32 - 16);
        for (t, a) in adj.iter().enumerate() {
            for &n in a.iter().filter(|&&n| n != NONE) {
                assert!(
                    adj[n as usize].contains(&(t as u32)),
                    "{t} -> {n} is not mutual"
                );
            }
        }
    }

    #[test]
    fn an_unwelded_copy_has_the_same_neighbours() {
        // Seams: every triangle with its own three vertices (an OBJ split by normals or uvs).
        let (pos, idx) = grid(5, 2.0);
        let split: Vec<DVec3> = idx.iter().flatten().map(|&i| pos[i as usize]).collect();
        let split_idx: Vec<[u32; 3]> = (0..idx.len() as u32)
            .map(|t| [3 * t, 3 * t + 1, 3 * t + 2])
            .collect();
        assert_eq!(adjacency(&pos, &idx), adjacency(&split, &split_idx));
    }

    #[test]
    fn a_non_manifold_edge_ends_the_walk() {
        // Three triangles on the edge (0, 1).
        let pos = vec![DVec3::ZERO, DVec3::X, DVec3::Y, -DVec3::Y, DVec3::Z];
        let idx = vec![[0, 1, 2], [1, 0, 3], [0, 1, 4]];
        let adj = adjacency(&pos, &idx);
        assert!(adj.iter().all(|a| a[2] == NONE), "{adj:?}");
    }

    #[test]
    fn walking_a_plane_of_one_normal_changes_nothing() {
        let (pos, idx) = grid(16, 2.0);
        let normal = |_p: DVec3| DVec3::new(0.0, 1.0, 1.0).normalize();
        let tris = prepared(&pos, &idx, normal);
        let adj = adjacency(&pos, &idx);
        let mesh = WalkMesh {
            triangles: &tris,
            adjacency: &adj,
        };
        let start = 100u32;
        let t0 = &tris[start as usize];
        let centre = (t0.p[0] + t0.p[1] + t0.p[2]) / 3.0;
        let facing = t0.face.dot(centre).signum();
        let mut walked = 0;
        for k in 0..400 {
            let a = k as f64 * 2.39996;
            let r = 0.02 + 0.3 * (k as f64 / 400.0);
            let target = centre + DVec3::new(r * a.cos(), r * a.sin(), -r * a.sin());
            let d = target.normalize();
            let (q, c) = hit(t0, d).unwrap();
            let w = walk(&mesh, start, c, q, d, facing, 1e-9, 64);
            assert_eq!(w.end, None, "sample {k}");
            walked += (w.steps > 0) as u32;
            // The same plane point, the same normal as the start triangle's field beyond it.
            assert!((w.p - q).length() < 1e-9, "sample {k}: {:?} vs {q:?}", w.p);
            let t = &tris[w.triangle as usize];
            let n = unit_normal(t.field.quadratic(w.c), t.face);
            assert!((n - normal(q)).length() < 1e-12);
            assert!(barycentric::inside_robust(w.c, 1e-9));
        }
        assert!(walked > 300, "only {walked} samples walked");
    }

    /// A UV sphere of radius 1 at (0, 0, -4), with its own normals.
    fn sphere(rings: usize, segments: usize) -> (Vec<DVec3>, Vec<[u32; 3]>) {
        let centre = DVec3::new(0.0, 0.0, -4.0);
        let mut pos = vec![centre + DVec3::Y];
        for r in 1..rings {
            let th = std::f64::consts::PI * r as f64 / rings as f64;
            for s in 0..segments {
                let ph = std::f64::consts::TAU * s as f64 / segments as f64;
                pos.push(centre + DVec3::new(th.sin() * ph.cos(), th.cos(), th.sin() * ph.sin()));
            }
        }
        pos.push(centre - DVec3::Y);
        let ring = |r: usize, s: usize| (1 + (r - 1) * segments + s % segments) as u32;
        let mut idx = Vec::new();
        for s in 0..segments {
            idx.push([0, ring(1, s + 1), ring(1, s)]);
            idx.push([
                pos.len() as u32 - 1,
                ring(rings - 1, s),
                ring(rings - 1, s + 1),
            ]);
        }
        for r in 1..rings - 1 {
            for s in 0..segments {
                idx.push([ring(r, s), ring(r, s + 1), ring(r + 1, s + 1)]);
                idx.push([ring(r, s), ring(r + 1, s + 1), ring(r + 1, s)]);
            }
        }
        (pos, idx)
    }

    #[test]
    fn on_a_sphere_every_walk_ends_on_the_triangle_a_ray_cast_finds() {
        let (pos, idx) = sphere(24, 48);
        let centre = DVec3::new(0.0, 0.0, -4.0);
        let tris = prepared(&pos, &idx, |p| (p - centre).normalize());
        let adj = adjacency(&pos, &idx);
        let mesh = WalkMesh {
            triangles: &tris,
            adjacency: &adj,
        };
        let cast = |d: DVec3| cast(&tris, d);
        let (mut checked, mut walked, mut missed) = (0, 0, 0);
        for start in (0..tris.len() as u32).step_by(7) {
            let t0 = &tris[start as usize];
            let c0 = (t0.p[0] + t0.p[1] + t0.p[2]) / 3.0;
            let d0 = c0.normalize();
            if t0.face.dot(d0) >= 0.0 {
                continue; // the back of the sphere: no pixel sees it
            }
            for k in 0..12 {
                let a = k as f64 * 2.39996;
                let off = DVec3::new(a.cos(), a.sin(), 0.0) * 0.06 * (1.0 + k as f64 / 4.0);
                let d = (d0 + off).normalize();
                let Some((q, c)) = hit(t0, d) else { continue };
                let w = walk(&mesh, start, c, q, d, -1.0, 1e-12, 64);
                match (w.end, cast(d)) {
                    (None, Some(found)) => {
                        checked += 1;
                        walked += (w.steps > 0) as u32;
                        if found != w.triangle {
                            // A tie: the sample on the edge or vertex the two share.
                            let t = &tris[found as usize];
                            let cf = barycentric::signed(w.p, t.p[0], t.p[1], t.p[2]);
                            assert!(
                                cf.min_element() > -1e-9 && w.c.min_element() > -1e-9,
                                "start {start} sample {k}: walk {} vs cast {found}",
                                w.triangle
                            );
                        }
                    }
                    (Some(WalkEnd::Facing), None) => missed += 1,
                    (end, found) => panic!("start {start} sample {k}: {end:?} vs cast {found:?}"),
                }
            }
        }
        assert!(
            walked > 500 && missed > 10,
            "{checked} checked, {walked} walked, {missed} missed"
        );
    }

    #[test]
    fn a_sample_on_a_shared_edge_or_vertex_stays_where_it_is_first_inside() {
        let (pos, idx) = grid(2, 2.0);
        let tris = prepared(&pos, &idx, |_| DVec3::new(0.0, 1.0, 1.0).normalize());
        let adj = adjacency(&pos, &idx);
        let mesh = WalkMesh {
            triangles: &tris,
            adjacency: &adj,
        };
        // Every vertex and every edge midpoint of triangle 0, from triangle 0 and from each
        // neighbour: the sample is inside where it starts or one crossing away, never lost.
        let t0 = tris[0];
        let points = [
            t0.p[0],
            t0.p[1],
            t0.p[2],
            (t0.p[0] + t0.p[1]) * 0.5,
            (t0.p[1] + t0.p[2]) * 0.5,
            (t0.p[2] + t0.p[0]) * 0.5,
        ];
        for (k, &x) in points.iter().enumerate() {
            let d = x.normalize();
            for start in 0..tris.len() as u32 {
                let t = &tris[start as usize];
                let (q, c) = hit(t, d).unwrap();
                let w = walk(&mesh, start, c, q, d, -1.0, 1e-12, 16);
                assert_eq!(w.end, None, "point {k} from {start}");
                if barycentric::inside_robust(c, 1e-12) {
                    assert_eq!(
                        w.triangle, start,
                        "point {k}: left {start} though inside it"
                    );
                }
                let again = walk(&mesh, start, c, q, d, -1.0, 1e-12, 16);
                assert_eq!(again.triangle, w.triangle, "deterministic");
            }
        }
    }

    /// Waves seen at a grazing angle (the wavy-grazing scene's shape): the crests hide the
    /// troughs, and a sample whose ray passes over a crest meets the next wave. Every walk
    /// that arrives ends on the triangle a brute-force ray cast finds (or on a tie), the
    /// walks past a crest included; a walk that cannot pass ends at the silhouette.
    #[test]
    fn a_ray_past_a_crest_lands_on_the_wave_behind_it() {
        // x across, z into the screen (-2 to -8), y = -1 + 0.12 sin(2 pi z / 0.8), in view space.
        let (nx, nz) = (6, 240);
        let height = |z: f64| -1.0 + 0.12 * (z * std::f64::consts::TAU / 0.8).sin();
        let mut pos = Vec::new();
        for j in 0..=nz {
            for i in 0..=nx {
                let x = (i as f64 / nx as f64 - 0.5) * 2.0;
                let z = -2.0 - 6.0 * j as f64 / nz as f64;
                pos.push(DVec3::new(x, height(z), z));
            }
        }
        let v = |i: usize, j: usize| (j * (nx + 1) + i) as u32;
        let mut idx = Vec::new();
        for j in 0..nz {
            for i in 0..nx {
                idx.push([v(i, j), v(i + 1, j + 1), v(i + 1, j)]);
                idx.push([v(i, j), v(i, j + 1), v(i + 1, j + 1)]);
            }
        }
        let slope =
            |z: f64| 0.12 * (std::f64::consts::TAU / 0.8) * (z * std::f64::consts::TAU / 0.8).cos();
        let tris = prepared(&pos, &idx, |p| {
            DVec3::new(0.0, 1.0, -slope(p.z)).normalize()
        });
        let adj = adjacency(&pos, &idx);
        let mesh = WalkMesh {
            triangles: &tris,
            adjacency: &adj,
        };
        let cast = |d: DVec3| cast(&tris, d);
        let (mut arrived, mut passed, mut ended, mut hidden) = (0, 0, 0, 0);
        for r in 0..60 {
            // Pixel centres down the screen, from near the horizon towards the viewer.
            let d0 = DVec3::new(0.13, -0.16 - 0.004 * r as f64, -1.0).normalize();
            let Some(start) = cast(d0) else { continue };
            let t0 = &tris[start as usize];
            let facing = t0.face.dot(d0).signum();
            for k in 0..12 {
                // Samples below and (most) above the centre, where a crest can come between.
                let d = (d0 + DVec3::new(0.0, 0.0015 * (k as f64 - 3.5), 0.0)).normalize();
                let Some((q, c)) = hit(t0, d) else { continue };
                let w = walk(&mesh, start, c, q, d, facing, 1e-12, 64);
                match (w.end, cast(d)) {
                    (None, Some(found)) => {
                        arrived += 1;
                        let t = &tris[found as usize];
                        let cf = barycentric::signed(w.p, t.p[0], t.p[1], t.p[2]);
                        // The same triangle, or a tie on the edge or vertex the two share.
                        let same = found == w.triangle
                            || (cf.min_element() > -1e-9 && w.c.min_element() > -1e-9);
                        if w.passed_over {
                            passed += 1;
                            assert!(
                                same,
                                "row {r} sample {k}: past a crest to {} vs cast {found}",
                                w.triangle
                            );
                        } else if !same {
                            // Walked towards the eye, onto the surface a nearer crest hides.
                            hidden += 1;
                        }
                    }
                    (Some(_), _) => ended += 1,
                    (None, None) => panic!("row {r} sample {k}: arrived where no ray hits"),
                }
            }
        }
        eprintln!(
            "{arrived} arrived ({passed} past a crest, {hidden} hidden), {ended} ended early"
        );
        assert!(
            arrived > 300 && passed > 40 && ended * 20 < arrived,
            "{arrived} arrived ({passed} past a crest), {ended} ended early"
        );
        // The limit the walk keeps: an occluder between the eye and the triangle it reaches
        // towards the eye is not seen (a ray cast would); here a few percent of the walks.
        assert!(
            hidden * 10 < arrived,
            "{hidden} of {arrived} behind a nearer crest"
        );
    }

    #[test]
    fn a_walk_that_would_loop_ends_at_the_cap() {
        // A corrupt mesh: three triangles that send a sample round in a circle.
        let (pos, idx) = grid(2, 2.0);
        let tris = prepared(&pos, &idx, |_| DVec3::new(0.0, 1.0, 1.0).normalize());
        let adj = vec![[1, 1, 1], [2, 2, 2], [0, 0, 0]];
        let mesh = WalkMesh {
            triangles: &tris,
            adjacency: &adj,
        };
        let d = DVec3::new(5.0, 0.0, -3.0).normalize(); // far outside all three
        let (q, c) = hit(&tris[0], d).unwrap();
        let w = walk(&mesh, 0, c, q, d, -1.0, 0.0, 7);
        assert_eq!(w.end, Some(WalkEnd::Cap), "{w:?}");
        assert_eq!(w.steps, 7);
    }

    #[test]
    fn a_ray_between_two_planes_ends_at_the_fold() {
        // Two triangles that call each other neighbours across every edge: in the second the
        // sample is far outside the edge it came in by.
        let (pos, idx) = grid(1, 2.0);
        let tris = prepared(&pos, &idx, |_| DVec3::new(0.0, 1.0, 1.0).normalize());
        let adj = vec![[1, 1, 1], [0, 0, 0]];
        let mesh = WalkMesh {
            triangles: &tris,
            adjacency: &adj,
        };
        let d = DVec3::new(5.0, 0.0, -3.0).normalize();
        let (q, c) = hit(&tris[0], d).unwrap();
        let w = walk(&mesh, 0, c, q, d, -1.0, 0.0, 7);
        assert_eq!(w.end, Some(WalkEnd::Fold), "{w:?}");
        assert_eq!((w.triangle, w.steps), (1, 1));
    }

    #[test]
    fn a_degenerate_neighbour_ends_the_walk_on_the_last_plane() {
        // Triangle 1 has collinear corners.
        let pos = vec![
            DVec3::new(-1.0, -1.0, -3.0),
            DVec3::new(1.0, -1.0, -3.0),
            DVec3::new(0.0, 1.0, -3.0),
            DVec3::new(2.0, 1.0, -3.0),
        ];
        // Triangle 1 = (1, 2, 3) made collinear by moving 3 onto the line 1-2.
        let mut pos = pos;
        pos[3] = pos[1] * 2.0 - pos[2];
        let idx = vec![[0, 1, 2], [2, 1, 3]];
        let tris = prepared(&pos, &idx, |_| DVec3::Z);
        let adj = adjacency(&pos, &idx);
        assert_eq!(adj[0][0], 1);
        let mesh = WalkMesh {
            triangles: &tris,
            adjacency: &adj,
        };
        let d = DVec3::new(1.0, 0.5, -3.0).normalize();
        let (q, c) = hit(&tris[0], d).unwrap();
        let w = walk(&mesh, 0, c, q, d, -1.0, 0.0, 16);
        assert_eq!(w.end, Some(WalkEnd::Degenerate), "{w:?}");
        assert_eq!(w.triangle, 0);
        assert!(w.c.is_finite());
    }
}
