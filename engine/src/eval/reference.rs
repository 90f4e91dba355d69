//! The CPU reference renderer, in f64: for each pixel centre a ray, the nearest triangle (BVH),
//! its perspective-correct barycentric coordinates, and the same shading as the GPU mode. It
//! is the oracle of the tests.
use std::sync::Arc;

use glam::{DMat3, DVec2, DVec3};

use crate::error::{EngineError, Result};
use crate::method::albedo::SceneAlbedo;
use crate::method::footprint::Screen;
use crate::method::pixel::{shade_pixel, OnMesh, PreparedTriangle, ShadeContext};
use crate::method::shading::{shade, specaa_material, ViewLight};
use crate::method::walk::{self, Triangles, WalkMesh, WalkStats};
use crate::options::{Mode, Normals, ShadingOptions};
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

/// A CPU-rendered image with per-pixel hit information for the tests' masks.
#[derive(Clone, Debug)]
pub struct ReferenceImage {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// RGBA, alpha = coverage (1 where a triangle was hit).
    pub radiance: Vec<[f32; 4]>,
    /// Screen-space distance (pixels) from the pixel centre to the nearest edge of the hit
    /// triangle: where it is below the rasteriser's sub-pixel precision (1/256 px on many
    /// GPUs), the GPU may give the pixel to the neighbour. 0 where a vertex is behind the eye.
    pub edge_distance_px: Vec<f32>,
    /// What the walks did (`--edge walk`; zero otherwise).
    pub walk: WalkStats,
    /// Each pixel's sample count (`--samples auto`: the K it chose; 0 where uncovered).
    pub samples: Vec<u32>,
    /// What the deferred candidate walk did (`--pipeline deferred --edge walk`, K > 1; zero
    /// otherwise).
    pub candidates: crate::eval::deferred::CandidateStats,
}

impl Triangles for Vec<SceneTriangle> {
    fn triangle(&self, i: u32) -> &PreparedTriangle {
        &self[i as usize].prepared
    }
}

/// The neighbours of every triangle of `scene`, in the order of [`scene_triangles`] (that of
/// the GPU scene's records): each object's mesh welded by position, never across objects.
pub fn scene_adjacency(scene: &PreparedScene) -> Vec<[u32; 3]> {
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
pub fn scene_albedo(scene: &PreparedScene, tris: &[SceneTriangle]) -> SceneAlbedo {
    SceneAlbedo {
        textures: scene.objects.iter().map(|o| o.texture.clone()).collect(),
        uvs: tris.iter().map(|t| t.texcoords).collect(),
    }
}

/// View-space triangles of a prepared scene.
pub fn scene_triangles(scene: &PreparedScene) -> Vec<SceneTriangle> {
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

/// Render `scene` on the CPU with the GPU mode's semantics.
pub fn render(scene: &Arc<PreparedScene>, opts: &ShadingOptions) -> Result<ReferenceImage> {
    opts.validate()?;
    crate::render::check_prepared(scene, opts)?;
    if opts.taa.is_some() {
        return Err(EngineError::option(
            "{taa} accumulates jittered frames on the GPU; the CPU twin renders one frame at \
             the pixel centres (drop it)",
        ));
    }
    if scene.textured() && opts.texture_filter != crate::options::TextureFilter::Trilinear {
        return Err(EngineError::option(
            "the CPU twin filters textures trilinearly only (an anisotropic filter is the \
             device's own): give {texture_filter|--texture-filter} trilinear",
        ));
    }
    if opts.candidate_walk() {
        return crate::eval::deferred::render(scene, opts);
    }
    let (w, h) = (scene.width, scene.height);
    let tris = scene_triangles(scene);
    let adjacency = scene_adjacency(scene);
    let bvh = Bvh::build(&tris);
    let lights = scene.view_lights();
    let screen = Screen::of(&scene.camera, w, h);
    let albedo = scene_albedo(scene, &tris);
    let albedo = &albedo;
    let threads = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(h as usize)
        .max(1);
    let rows_per = (h as usize).div_ceil(threads);
    let mut out = ReferenceImage {
        width: w,
        height: h,
        radiance: vec![[0.0; 4]; (w * h) as usize],
        edge_distance_px: vec![0.0; (w * h) as usize],
        walk: WalkStats::default(),
        samples: vec![0; (w * h) as usize],
        candidates: Default::default(),
    };
    let chunk = rows_per * w as usize;
    let walks = std::thread::scope(|s| {
        let mut handles = Vec::new();
        for (((t, rad), edge), ks) in out
            .radiance
            .chunks_mut(chunk)
            .enumerate()
            .zip(out.edge_distance_px.chunks_mut(chunk))
            .zip(out.samples.chunks_mut(chunk))
        {
            let (tris, bvh, lights, adjacency) = (&tris, &bvh, &lights, &adjacency);
            handles.push(s.spawn(move || {
                let mesh = WalkMesh {
                    triangles: tris,
                    adjacency,
                };
                let mut on = OnMesh {
                    mesh: &mesh,
                    index: 0,
                    stats: WalkStats::default(),
                };
                for (k, px) in rad.iter_mut().enumerate() {
                    let idx = t * chunk + k;
                    let (x, y) = ((idx % w as usize) as u32, (idx / w as usize) as u32);
                    let d = screen.ray(DVec2::new(x as f64 + 0.5, y as f64 + 0.5));
                    let Some((ti, _t, c)) =
                        bvh.intersect(tris, DVec3::ZERO, d, scene.camera.near, scene.camera.far)
                    else {
                        continue;
                    };
                    let tri = &tris[ti as usize];
                    let ctx = ShadeContext {
                        material: &scene.objects[tri.object as usize].material,
                        ambient: scene.ambient,
                        lights,
                        screen,
                        albedo: scene.textured().then_some((albedo, tri.object, ti)),
                    };
                    on.index = ti;
                    let (color, samples) =
                        shade_reference_pixel(tri, c, (x, y), opts, &ctx, &mut on);
                    *px = [color.x as f32, color.y as f32, color.z as f32, 1.0];
                    edge[k] = edge_distance_px(&tri.prepared.p, c, &screen, x, y) as f32;
                    ks[k] = samples;
                }
                on.stats
            }));
        }
        let mut walks = WalkStats::default();
        for h in handles {
            // A panicking thread is a bug in this module: pass the panic on.
            walks.merge(&h.join().unwrap_or_else(|e| std::panic::resume_unwind(e)));
        }
        walks
    });
    out.walk = walks;
    Ok(out)
}

fn shade_reference_pixel(
    tri: &SceneTriangle,
    c: DVec3,
    pixel: (u32, u32),
    opts: &ShadingOptions,
    ctx: &ShadeContext<'_>,
    on: &mut OnMesh<'_>,
) -> (DVec3, u32) {
    let p = tri.prepared.p;
    let pos = p[0] * c.x + p[1] * c.y + p[2] * c.z;
    let s0 = DVec2::new(pixel.0 as f64 + 0.5, pixel.1 as f64 + 0.5);
    // The pixel's one fetch: its albedo over the pixel (the interpolated pipeline's gradients
    // of the texture coordinates, here the plane's).
    let albedo = ctx.albedo_at((ctx.triangle(), &tri.prepared), (c, pos), s0, 1.0);
    let textured = ctx.material.with_albedo(albedo);
    let colour = match opts.mode {
        Mode::Gouraud => {
            let col: [DVec3; 3] = std::array::from_fn(|i| {
                shade(p[i], tri.normals[i], ctx.material, ctx.ambient, ctx.lights)
            });
            // Modulated by the albedo, as the fragment stage does.
            (col[0] * c.x + col[1] * c.y + col[2] * c.z) * albedo
        }
        Mode::Phong if opts.normals == Normals::Linear => {
            let n = tri.normals[0] * c.x + tri.normals[1] * c.y + tri.normals[2] * c.z;
            shade(
                pos,
                crate::method::normal_field::unit_normal(n, tri.prepared.face),
                &textured,
                ctx.ambient,
                ctx.lights,
            )
        }
        Mode::Specaa => {
            let normal = |s: DVec2| specaa_normal(tri, s, c, opts, ctx);
            let (x, y) = pixel;
            let centre = |x: u32, y: u32| DVec2::new(x as f64 + 0.5, y as f64 + 0.5);
            // dFdxFine, dFdyFine: the 2x2 quad's differences along the pixel's own row and
            // column, the quad's other pixels on the triangle's plane (as helper invocations).
            let dx = normal(centre(x | 1, y)) - normal(centre(x & !1, y));
            let dy = normal(centre(x, y | 1)) - normal(centre(x, y & !1));
            let m = specaa_material(
                &textured,
                dx.length_squared() + dy.length_squared(),
                opts.specaa_sigma2,
                opts.specaa_kappa,
            );
            shade(
                pos,
                specaa_normal_at(tri, c, opts),
                &m,
                ctx.ambient,
                ctx.lights,
            )
        }
        _ => return shade_pixel(&tri.prepared, c, pixel, opts, ctx, Some(on)),
    };
    // One sample at the pixel centre.
    (colour, 1)
}

/// The unit normal specaa shades with at coordinates `c`: the linear field, or the footprint
/// pipeline's centre field (formula (2), enlarged under `--edge enlarged`).
fn specaa_normal_at(tri: &SceneTriangle, c: DVec3, opts: &ShadingOptions) -> DVec3 {
    let n = match opts.normals {
        Normals::Linear => tri.prepared.field.linear(c),
        Normals::Quadratic => tri.prepared.centre_normal(c, opts),
    };
    crate::method::normal_field::unit_normal(n, tri.prepared.face)
}

/// specaa's unit normal at screen point `s` on the triangle's plane, inside or outside the
/// triangle (a helper invocation's extrapolated attributes). Where the ray misses the plane
/// (seen edge-on) the pixel centre's coordinates `centre` stand in, so that difference is 0.
fn specaa_normal(
    tri: &SceneTriangle,
    s: DVec2,
    centre: DVec3,
    opts: &ShadingOptions,
    ctx: &ShadeContext<'_>,
) -> DVec3 {
    let [a, b, c] = tri.prepared.p;
    let coords = crate::method::footprint::backproject(&ctx.screen, s, a, tri.prepared.face)
        .map_or(centre, |p| crate::method::barycentric::signed(p, a, b, c));
    specaa_normal_at(tri, coords, opts)
}

impl PreparedScene {
    /// The scene's lights in view space.
    pub fn view_lights(&self) -> Vec<ViewLight> {
        self.lights
            .iter()
            .map(|l| ViewLight::from_world(l, &self.view))
            .collect()
    }
}
