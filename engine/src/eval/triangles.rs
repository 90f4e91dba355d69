//! The scene's triangles as the CPU evaluation sees them: view-space triangles with their
//! prepared per-triangle quantities, a BVH to cast rays against them, their neighbours and
//! textures (for the reference, the truth and the deferred pass's twin).
use glam::{DMat3, DVec2, DVec3};

use crate::method::albedo::SceneAlbedo;
use crate::method::footprint::Screen;
use crate::method::pixel::PreparedTriangle;
use crate::method::walk::{self, Triangles};
use crate::render::prepare::PreparedScene;
/// A view-space triangle of the scene.
#[derive(Clone, Copy, Debug)]
pub struct SceneTriangle {
    /// The triangle's view-space geometry and fields, as the geometry stage would emit them.
    pub prepared: PreparedTriangle,
    /// Its unit vertex normals (view space).
    pub normals: [DVec3; 3],
    /// The object it belongs to.
    pub object: u32,
    /// Surface parameters of the vertices, where the mesh has an analytic surface.
    pub uv: Option<[DVec2; 3]>,
    /// Texture coordinates of the vertices, where the object has a texture.
    pub texcoords: Option<[DVec2; 3]>,
}

#[derive(Clone, Copy, Debug)]
struct Aabb {
    min: DVec3,
    max: DVec3,
}

impl Aabb {
    fn empty() -> Aabb {
        Aabb {
            min: DVec3::splat(f64::INFINITY),
            max: DVec3::splat(f64::NEG_INFINITY),
        }
    }
    fn grow(&mut self, p: DVec3) {
        self.min = self.min.min(p);
        self.max = self.max.max(p);
    }
    fn hit(&self, o: DVec3, inv_d: DVec3, t_max: f64) -> bool {
        let t1 = (self.min - o) * inv_d;
        let t2 = (self.max - o) * inv_d;
        let tmin = t1.min(t2).max_element().max(0.0);
        let tmax = t1.max(t2).min_element().min(t_max);
        tmin <= tmax
    }
}

enum Node {
    Leaf {
        bounds: Aabb,
        first: usize,
        count: usize,
    },
    Inner {
        bounds: Aabb,
        left: usize,
        right: usize,
    },
}

/// A bounding-volume hierarchy over triangles (median split on the longest axis).
pub struct Bvh {
    nodes: Vec<Node>,
    order: Vec<u32>,
}

impl Bvh {
    /// A bounding-volume hierarchy over `tris`.
    pub fn build(tris: &[SceneTriangle]) -> Bvh {
        let mut bvh = Bvh {
            nodes: Vec::new(),
            order: (0..tris.len() as u32).collect(),
        };
        if !tris.is_empty() {
            let centroids: Vec<DVec3> = tris
                .iter()
                .map(|t| t.prepared.p.iter().sum::<DVec3>() / 3.0)
                .collect();
            let n = tris.len();
            bvh.build_node(tris, &centroids, 0, n);
        }
        bvh
    }

    fn build_node(
        &mut self,
        tris: &[SceneTriangle],
        centroids: &[DVec3],
        first: usize,
        count: usize,
    ) -> usize {
        let mut bounds = Aabb::empty();
        let mut cb = Aabb::empty();
        for &i in &self.order[first..first + count] {
            for p in tris[i as usize].prepared.p {
                bounds.grow(p);
            }
            cb.grow(centroids[i as usize]);
        }
        let index = self.nodes.len();
        self.nodes.push(Node::Leaf {
            bounds,
            first,
            count,
        });
        if count <= 4 {
            return index;
        }
        let ext = cb.max - cb.min;
        let axis = if ext.x >= ext.y && ext.x >= ext.z {
            0
        } else if ext.y >= ext.z {
            1
        } else {
            2
        };
        let mid = count / 2;
        self.order[first..first + count].select_nth_unstable_by(mid, |&a, &b| {
            centroids[a as usize][axis].total_cmp(&centroids[b as usize][axis])
        });
        let left = self.build_node(tris, centroids, first, mid);
        let right = self.build_node(tris, centroids, first + mid, count - mid);
        self.nodes[index] = Node::Inner {
            bounds,
            left,
            right,
        };
        index
    }

    /// Nearest hit with t in [t_min, t_max] of the ray o + t d: (triangle, t, barycentric).
    pub fn intersect(
        &self,
        tris: &[SceneTriangle],
        o: DVec3,
        d: DVec3,
        t_min: f64,
        t_max: f64,
    ) -> Option<(u32, f64, DVec3)> {
        if self.nodes.is_empty() {
            return None;
        }
        let inv_d = d.recip();
        let mut best: Option<(u32, f64, DVec3)> = None;
        let mut limit = t_max;
        let mut stack = vec![0usize];
        while let Some(i) = stack.pop() {
            match &self.nodes[i] {
                Node::Leaf {
                    bounds,
                    first,
                    count,
                } => {
                    if !bounds.hit(o, inv_d, limit) {
                        continue;
                    }
                    for &ti in &self.order[*first..first + count] {
                        if let Some((t, c)) = ray_triangle(o, d, &tris[ti as usize].prepared.p) {
                            if t >= t_min && t <= limit {
                                limit = t;
                                best = Some((ti, t, c));
                            }
                        }
                    }
                }
                Node::Inner {
                    bounds,
                    left,
                    right,
                } => {
                    if bounds.hit(o, inv_d, limit) {
                        stack.push(*left);
                        stack.push(*right);
                    }
                }
            }
        }
        best
    }
}

/// Distance in pixels from the centre of pixel (x, y) to the nearest edge of the projected
/// triangle `p` (view space). A triangle with a vertex behind the eye has no projection:
/// then a centre clearly inside (every barycentric coordinate `c` above 1e-4) counts as far
/// from the edges, any other as on one.
pub(crate) fn edge_distance_px(p: &[DVec3; 3], c: DVec3, screen: &Screen, x: u32, y: u32) -> f64 {
    if p.iter().any(|v| v.z >= 0.0) {
        return if c.min_element() > 1e-4 {
            f64::INFINITY
        } else {
            0.0
        };
    }
    let q = p.map(|v| {
        DVec2::new(
            ((v.x / -v.z) / screen.sx + 1.0) * 0.5 * screen.width,
            (1.0 - (v.y / -v.z) / screen.sy) * 0.5 * screen.height,
        )
    });
    let c = DVec2::new(x as f64 + 0.5, y as f64 + 0.5);
    (0..3)
        .map(|i| {
            let (a, b) = (q[i], q[(i + 1) % 3]);
            let e = b - a;
            let len = e.length();
            if len == 0.0 {
                (c - a).length()
            } else {
                (e.perp_dot(c - a) / len).abs()
            }
        })
        .fold(f64::INFINITY, f64::min)
}

/// Möller-Trumbore: (t, barycentric (1-u-v, u, v)); both faces count.
fn ray_triangle(o: DVec3, d: DVec3, p: &[DVec3; 3]) -> Option<(f64, DVec3)> {
    let e1 = p[1] - p[0];
    let e2 = p[2] - p[0];
    let h = d.cross(e2);
    let det = e1.dot(h);
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let inv = 1.0 / det;
    let s = o - p[0];
    let u = s.dot(h) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = d.dot(q) * inv;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = e2.dot(q) * inv;
    Some((t, DVec3::new(1.0 - u - v, u, v)))
}

impl Triangles for Vec<SceneTriangle> {
    fn triangle(&self, i: u32) -> &PreparedTriangle {
        &self[i as usize].prepared
    }
}

/// The neighbours of every triangle of `scene`, in the order of [`scene_triangles`] (that of
/// the GPU scene's records): each object's mesh welded by position, never across objects.
pub(crate) fn scene_adjacency(scene: &PreparedScene) -> Vec<[u32; 3]> {
    let mut out = Vec::with_capacity(scene.triangle_count());
    for o in &scene.objects {
        let first = out.len() as u32;
        out.extend(
            walk::adjacency(&o.mesh.positions, &o.mesh.indices)
                .into_iter()
                .map(|a| a.map(|n| if n == walk::NONE { n } else { first + n })),
        );
    }
    out
}

/// The textures of `scene`'s objects and the texture coordinates of its triangles `tris`
/// (`scene_triangles`), for the twin's fetches.
pub(crate) fn scene_albedo(scene: &PreparedScene, tris: &[SceneTriangle]) -> SceneAlbedo {
    SceneAlbedo {
        textures: scene.objects.iter().map(|o| o.texture.clone()).collect(),
        uvs: tris.iter().map(|t| t.texcoords).collect(),
    }
}

/// View-space triangles of a prepared scene.
pub(crate) fn scene_triangles(scene: &PreparedScene) -> Vec<SceneTriangle> {
    let mut tris = Vec::new();
    for (oi, o) in scene.objects.iter().enumerate() {
        let mv = scene.view * o.transform;
        let nm = DMat3::from_mat4(mv).inverse().transpose();
        let m = &o.mesh;
        for t in &m.indices {
            let p = t.map(|i| mv.transform_point3(m.positions[i as usize]));
            let n = t.map(|i| (nm * m.normals[i as usize]).normalize_or(DVec3::Z));
            let uv = m.has_surface().then(|| t.map(|i| m.params[i as usize]));
            let texcoords = (o.texture.is_some() && m.texcoords.len() == m.positions.len())
                .then(|| t.map(|i| m.texcoords[i as usize]));
            tris.push(SceneTriangle {
                prepared: PreparedTriangle::new(p, n),
                normals: n,
                object: oi as u32,
                uv,
                texcoords,
            });
        }
    }
    tris
}
