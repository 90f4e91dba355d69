//! The CPU f64 twin of the deferred pipeline's candidate walk (`--pipeline deferred --edge
//! walk`, K > 1; shaders/include/candidates.glsl, fused or as wavefront passes), decision for
//! decision: the visibility pass is a ray cast through every pixel centre (the nearest
//! triangle and its depth), each
//! footprint sample a ray through its own screen point (the footprint is the disk on the
//! screen), its surface the nearest of the candidate it meets inside and the ends of the walks
//! from the candidates in front of that (`DeferredScene::sample`), else the background.
use glam::{DVec2, DVec3};

use crate::error::Result;
use crate::eval::reference::{
    edge_distance_px, scene_adjacency, scene_triangles, Bvh, ReferenceImage, SceneTriangle,
};
use crate::method::adaptive;
use crate::method::albedo::{SampleAt, SceneAlbedo};
use crate::method::barycentric;
use crate::method::footprint::{backproject_ray, Screen};
use crate::method::normal_field::unit_normal;
use crate::method::pattern::{disk_sample, pixel_rotation};
use crate::method::shading::{shade, ViewLight};
use crate::method::walk::{self, WalkMesh, WalkStats};
use crate::options::{Normals, Pattern, ShadingOptions};
use crate::render::interface::CONTOUR_DEPTH;
use crate::render::prepare::PreparedScene;
/// The counts of the candidate walks: the GPU's counters and this twin's, one type (it lives
/// with the renderer's statistics).
pub use crate::render::CandidateStats;
use crate::scene::Material;

/// The most candidates a pixel's 3 x 3 centres give (the distinct triangles they saw); with
/// `--msaa N` its own N visibility samples may add N more.
pub const MAX_CANDIDATES: usize = 9;

/// The standard sample locations of Vulkan's multisampled rasterisation (the spec's table,
/// where `standardSampleLocations` holds), in pixel units from the pixel's corner: the
/// deferred pipeline's `--msaa N` visibility samples (N = 2, 4 or 8; none for 1).
pub fn standard_sample_locations(n: u32) -> &'static [(f64, f64)] {
    match n {
        2 => &[(0.75, 0.75), (0.25, 0.25)],
        4 => &[
            (0.375, 0.125),
            (0.875, 0.375),
            (0.125, 0.625),
            (0.625, 0.875),
        ],
        8 => &[
            (0.5625, 0.3125),
            (0.4375, 0.6875),
            (0.8125, 0.5625),
            (0.3125, 0.1875),
            (0.1875, 0.8125),
            (0.0625, 0.4375),
            (0.6875, 0.9375),
            (0.9375, 0.0625),
        ],
        _ => &[],
    }
}

/// A sample inside a candidate still walks from the candidates whose planes its ray meets
/// nearer than that hit by more than this fraction of its depth: a surface in front that no
/// pixel centre saw (a thin rim, an ear edge-on) is found by walking from the candidates
/// around it. Below it, a neighbour's plane (on a curved surface a tangent plane just in
/// front of the hit) is not walked from. Chosen by measurement (docs/benchmarks/deferred.md, "Deferred
/// shading"); the shader's FRONT_GAP.
pub const FRONT_GAP: f64 = 3e-4;

/// What the visibility pass saw at one pixel centre: the triangle (an index into the scene's
/// triangles) and the view depth (-z) of the point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Seen {
    /// The triangle.
    pub triangle: u32,
    /// Its point's view depth.
    pub depth: f64,
}

/// The visibility buffer: per pixel centre the nearest triangle, or `None` (the background),
/// and with `--msaa N` the same at the pixel's N standard sample locations.
pub struct Visibility {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Row-major, one per pixel.
    pub seen: Vec<Option<Seen>>,
    /// Visibility samples per pixel beyond the centre (0, or N of `--msaa N`).
    pub samples: u32,
    /// Row-major, `samples` per pixel in the order of [`standard_sample_locations`].
    pub seen_at_samples: Vec<Option<Seen>>,
}

impl Visibility {
    /// Cast a ray through every pixel centre (the visibility pass, at one sample per pixel)
    /// and, for `msaa` above 1, through its `msaa` standard sample locations (the pipeline's
    /// multisampled visibility pass).
    pub fn cast(
        tris: &[SceneTriangle],
        bvh: &Bvh,
        screen: &Screen,
        (near, far): (f64, f64),
        msaa: u32,
    ) -> Self {
        let (w, h) = (screen.width as u32, screen.height as u32);
        let seen_at = |s: DVec2| {
            bvh.intersect(tris, DVec3::ZERO, screen.ray(s), near, far)
                .map(|(t, _, c)| {
                    let p = tris[t as usize].prepared.p;
                    Seen {
                        triangle: t,
                        depth: -(p[0] * c.x + p[1] * c.y + p[2] * c.z).z,
                    }
                })
        };
        let corner = |i: u32| DVec2::new((i % w) as f64, (i / w) as f64);
        let seen = (0..w * h)
            .map(|i| seen_at(corner(i) + DVec2::splat(0.5)))
            .collect();
        let locations = standard_sample_locations(msaa);
        let seen_at_samples = (0..w * h)
            .flat_map(|i| {
                locations
                    .iter()
                    .map(move |&(x, y)| seen_at(corner(i) + DVec2::new(x, y)))
            })
            .collect();
        Visibility {
            width: w,
            height: h,
            seen,
            samples: locations.len() as u32,
            seen_at_samples,
        }
    }

    fn at(&self, x: i64, y: i64) -> Option<Option<Seen>> {
        (x >= 0 && y >= 0 && x < self.width as i64 && y < self.height as i64)
            .then(|| self.seen[(y * self.width as i64 + x) as usize])
    }
}

/// Everything a pixel's candidate walk reads.
pub struct DeferredScene<'a> {
    /// The scene's triangles, view space.
    pub tris: &'a [SceneTriangle],
    /// Their neighbours.
    pub mesh: &'a WalkMesh<'a>,
    /// Each object's material.
    pub materials: &'a [&'a Material],
    /// Ambient intensity.
    pub ambient: DVec3,
    /// The lights, view space.
    pub lights: &'a [ViewLight],
    /// The image.
    pub screen: Screen,
    /// The visibility pass.
    pub visibility: &'a Visibility,
    /// The objects' textures and the triangles' texture coordinates.
    pub albedo: &'a SceneAlbedo,
}

/// The surface one footprint sample found: the triangle, its coordinates and plane point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SampleHit {
    /// The triangle.
    pub triangle: u32,
    /// The sample's barycentric coordinates there.
    pub c: DVec3,
    /// Its point (view space).
    pub p: DVec3,
}

struct Candidate {
    triangle: u32,
    object: u32,
}

impl DeferredScene<'_> {
    /// The candidates of pixel (x, y) (the centre's first, then its 8 neighbours' in rows,
    /// then the triangles its own visibility samples saw, with `--msaa N`) and whether the
    /// footprint is mixed (gather_candidates in the shader; the centres decide it).
    fn candidates(&self, x: u32, y: u32) -> (Vec<Candidate>, bool) {
        let mut out: Vec<Candidate> =
            Vec::with_capacity(MAX_CANDIDATES + self.visibility.samples as usize);
        let mut mixed = false;
        let (px, py) = (x as i64, y as i64);
        let offsets = std::iter::once((0, 0))
            .chain((0..9).filter(|&j| j != 4).map(|j| (j % 3 - 1, j / 3 - 1)));
        for (dx, dy) in offsets {
            let Some(seen) = self.visibility.at(px + dx, py + dy) else {
                continue;
            };
            let Some(seen) = seen else {
                mixed = true;
                continue;
            };
            let object = self.tris[seen.triangle as usize].object;
            mixed = mixed || (!out.is_empty() && object != out[0].object);
            if !out.is_empty() && !mixed {
                // Another surface of the same object: the neighbour's depth off the first
                // candidate's plane at its centre by more than CONTOUR_DEPTH of the depth.
                let first = &self.tris[out[0].triangle as usize].prepared;
                let d = self
                    .screen
                    .ray(DVec2::new((px + dx) as f64 + 0.5, (py + dy) as f64 + 0.5));
                mixed = match backproject_ray(d, first.p[0], first.face) {
                    Some(q) => (-q.z - seen.depth).abs() > CONTOUR_DEPTH * seen.depth,
                    None => true,
                };
            }
            if !out.iter().any(|c| c.triangle == seen.triangle) {
                out.push(Candidate {
                    triangle: seen.triangle,
                    object,
                });
            }
        }
        // The pixel's own visibility samples: what they see joins the candidates (a part
        // smaller than a pixel that no centre of the 3 x 3 saw).
        let n = self.visibility.samples as usize;
        let first = (y as usize * self.visibility.width as usize + x as usize) * n;
        for seen in self.visibility.seen_at_samples[first..first + n]
            .iter()
            .flatten()
        {
            if !out.iter().any(|c| c.triangle == seen.triangle) {
                out.push(Candidate {
                    triangle: seen.triangle,
                    object: self.tris[seen.triangle as usize].object,
                });
            }
        }
        (out, mixed)
    }

    /// Where the ray `d` meets triangle `triangle`'s plane and its coordinates there (None:
    /// not usably, backproject_ray's guards).
    fn plane_point(&self, triangle: u32, d: DVec3) -> Option<SampleHit> {
        let t = &self.tris[triangle as usize].prepared;
        backproject_ray(d, t.p[0], t.face).map(|p| SampleHit {
            triangle,
            c: barycentric::signed(p, t.p[0], t.p[1], t.p[2]),
            p,
        })
    }

    /// The nearest of `cands` that the ray `d` meets inside.
    fn nearest_inside(&self, cands: &[Candidate], d: DVec3, eps: f64) -> Option<SampleHit> {
        let mut hit: Option<SampleHit> = None;
        for cand in cands {
            if let Some(s) = self.plane_point(cand.triangle, d) {
                if barycentric::inside_robust(s.c, eps) && hit.map_or(true, |h| s.p.z > h.p.z) {
                    hit = Some(s);
                }
            }
        }
        hit
    }

    fn field(&self, t: u32, c: DVec3, o: &ShadingOptions) -> DVec3 {
        let p = &self.tris[t as usize].prepared;
        let n = match o.normals {
            Normals::Quadratic => p.field.quadratic(c),
            Normals::Linear => p.field.linear(c),
        };
        unit_normal(n, p.face)
    }

    /// The surface the sample with ray `d` sees among `cands` (the shader's sample loop):
    /// the nearest candidate whose triangle the ray meets inside; then a walk from every
    /// candidate whose plane the ray meets in front of that (by more than [`FRONT_GAP`] of
    /// its depth) or, with no direct hit, anywhere, the sample outside it; a walk that ends
    /// inside a triangle nearer than the best so far is the new best. A walk that ends any
    /// other way (a boundary, a silhouette with nothing behind, the step cap, a fold, a
    /// degenerate or missed plane) finds nothing. No hit: the background.
    fn sample(
        &self,
        cands: &[Candidate],
        d: DVec3,
        o: &ShadingOptions,
        stats: &mut CandidateStats,
    ) -> Option<SampleHit> {
        let hit = self.nearest_inside(cands, d, o.bary_eps);
        let mut nearest = hit.map_or(f64::INFINITY, |h| -h.p.z);
        let mut hit = hit;
        // The walks' starts: each candidate's plane point and coordinates where the sample
        // lies outside it.
        let starts = cands.iter().filter_map(|cand| {
            self.plane_point(cand.triangle, d)
                .filter(|s| !barycentric::inside_robust(s.c, o.bary_eps))
        });
        let mut walked = false;
        for start in starts {
            if -start.p.z >= nearest * (1.0 - FRONT_GAP) {
                continue;
            }
            let face = self.tris[start.triangle as usize].prepared.face;
            let facing = if face.dot(d) < 0.0 { -1.0 } else { 1.0 };
            stats.walks += 1;
            let w = walk::walk(
                self.mesh,
                start.triangle,
                start.c,
                start.p,
                d,
                facing,
                o.bary_eps,
                o.max_walk,
            );
            if w.end.is_none() && -w.p.z < nearest {
                nearest = -w.p.z;
                walked = true;
                hit = Some(SampleHit {
                    triangle: w.triangle,
                    c: w.c,
                    p: w.p,
                });
            }
        }
        stats.background += hit.is_none() as u64;
        stats.walked_hits += walked as u64;
        stats.direct += (hit.is_some() && !walked) as u64;
        hit
    }

    /// `--samples auto`: the most samples where the footprint is mixed or the centre's ray
    /// misses the first candidate's plane, else the forward estimate at that candidate's
    /// centre point, each axis end's normal taken on the nearest candidate its ray meets
    /// inside (the first's field extrapolated where none).
    fn samples(
        &self,
        cands: &[Candidate],
        mixed: bool,
        centre: Option<SampleHit>,
        s0: DVec2,
        o: &ShadingOptions,
    ) -> u32 {
        let k = o.effective_samples();
        let Some(centre) = centre.filter(|_| o.adaptive && !mixed) else {
            return k;
        };
        let first = &cands[0];
        let n0 = self.field(first.triangle, centre.c, o);
        // The smallest cosine, and the footprint's reach: its axis ends' points' distance.
        let (mut cos_delta, mut reach): (f64, f64) = (1.0, 0.0);
        for axis in [DVec2::X, -DVec2::X, DVec2::Y, -DVec2::Y] {
            // The surface the axis end's ray meets among the candidates, else the first
            // candidate's field extrapolated to its plane point.
            let d = self.screen.ray(s0 + axis * o.radius);
            let end = self
                .nearest_inside(cands, d, o.bary_eps)
                .or_else(|| self.plane_point(first.triangle, d));
            if let Some(e) = end {
                cos_delta = cos_delta.min(self.field(e.triangle, e.c, o).dot(n0));
                reach = reach.max((e.p - centre.p).length());
            }
        }
        let m = self.materials[first.object as usize];
        let range = adaptive::shading_range(centre.p, n0, cos_delta, reach, m, self.lights);
        adaptive::adaptive_samples(range, o.tolerance, k)
    }

    /// Pixel (x, y): its radiance and coverage (the fraction of samples that hit), the
    /// samples it took, and each sample's surface (`None`: the background) passed to `seen`
    /// with its ray. `None` where no centre of its 3 x 3 sees a surface.
    pub fn pixel(
        &self,
        x: u32,
        y: u32,
        o: &ShadingOptions,
        stats: &mut CandidateStats,
        mut seen: impl FnMut(DVec3, Option<SampleHit>),
    ) -> Option<([f64; 4], u32)> {
        let (cands, mixed) = self.candidates(x, y);
        let first = cands.first()?;
        stats.pixels += 1;
        stats.candidates += cands.len() as u64;
        stats.max_candidates = stats.max_candidates.max(cands.len() as u32);
        stats.mixed += mixed as u64;
        let s0 = DVec2::new(x as f64 + 0.5, y as f64 + 0.5);
        // The footprint is the disk on the screen, each sample a ray: no anisotropy clamp
        // (the forward pipeline's bound on how far its Jacobian's and walk's plane points
        // run at grazing views; a ray needs none, PARALLEL_RAY guards each).
        let centre = self.plane_point(first.triangle, self.screen.ray(s0));
        let rotation = if o.pattern == Pattern::Rotated {
            pixel_rotation(x, y)
        } else {
            0.0
        };
        let k = self.samples(&cands, mixed, centre, s0, o);
        let (mut sum, mut hits) = (DVec3::ZERO, 0u32);
        for j in 0..k {
            let off = disk_sample(j, k, rotation) * o.radius;
            let d = self.screen.ray(s0 + off);
            stats.samples += 1;
            let hit = self.sample(&cands, d, o, stats);
            seen(d, hit);
            let Some(h) = hit else {
                continue;
            };
            let object = self.tris[h.triangle as usize].object;
            let n = self.field(h.triangle, h.c, o);
            // The albedo on the triangle the sample sees, over its share of the footprint.
            let m = self.albedo.apply(
                self.materials[object as usize],
                SampleAt {
                    object,
                    triangle: h.triangle,
                    tri: &self.tris[h.triangle as usize].prepared,
                    c: h.c,
                    p: h.p,
                    s: s0 + off,
                    share: crate::method::albedo::share(o.radius, k),
                },
                &self.screen,
            );
            sum += shade(h.p, n, &m, self.ambient, self.lights);
            hits += 1;
        }
        let c = sum / k as f64;
        Some(([c.x, c.y, c.z, hits as f64 / k as f64], k))
    }
}

/// What the twin reads of a prepared scene, built once: its view-space triangles, their
/// neighbours and BVH, the lights, the image and the visibility pass.
pub struct DeferredInputs<'s> {
    /// The scene.
    pub scene: &'s PreparedScene,
    /// Its triangles, view space.
    pub tris: Vec<SceneTriangle>,
    /// Their neighbours.
    pub adjacency: Vec<[u32; 3]>,
    /// A BVH over them (the visibility pass's ray cast; exact ray casting for comparisons).
    pub bvh: Bvh,
    /// The lights, view space.
    pub lights: Vec<ViewLight>,
    /// The image.
    pub screen: Screen,
    /// The visibility pass.
    pub visibility: Visibility,
    materials: Vec<&'s Material>,
    albedo: SceneAlbedo,
}

impl<'s> DeferredInputs<'s> {
    /// Build them for `scene`, with `msaa` visibility samples per pixel beyond the centre
    /// (`--msaa`; 1: the centre alone).
    pub fn new(scene: &'s PreparedScene, msaa: u32) -> Self {
        let tris = scene_triangles(scene);
        let bvh = Bvh::build(&tris);
        let screen = Screen::of(&scene.camera, scene.width, scene.height);
        let clip = (scene.camera.near, scene.camera.far);
        let visibility = Visibility::cast(&tris, &bvh, &screen, clip, msaa);
        DeferredInputs {
            scene,
            adjacency: scene_adjacency(scene),
            lights: scene.view_lights(),
            materials: scene.objects.iter().map(|o| &o.material).collect(),
            albedo: crate::eval::reference::scene_albedo(scene, &tris),
            tris,
            bvh,
            screen,
            visibility,
        }
    }

    /// Run `f` on the scene the candidate walk reads (made here: its walk mesh is a `dyn
    /// Triangles`, which is not shared between threads, so each thread makes its own).
    pub fn with<R>(&self, f: impl FnOnce(&DeferredScene<'_>) -> R) -> R {
        let mesh = WalkMesh {
            triangles: &self.tris,
            adjacency: &self.adjacency,
        };
        f(&DeferredScene {
            tris: &self.tris,
            mesh: &mesh,
            materials: &self.materials,
            ambient: self.scene.ambient,
            lights: &self.lights,
            screen: self.screen,
            visibility: &self.visibility,
            albedo: &self.albedo,
        })
    }
}

/// Render `scene` as the deferred pipeline's candidate walk does (`opts`: aniso, `--edge
/// walk`, K > 1), with the counts of what the candidates and walks did.
pub fn render(scene: &PreparedScene, opts: &ShadingOptions) -> Result<ReferenceImage> {
    let (w, h) = (scene.width, scene.height);
    let inputs = DeferredInputs::new(scene, opts.msaa);
    let n = (w * h) as usize;
    let threads = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .max(1);
    let chunk = n.div_ceil(threads).max(1);
    let mut radiance = vec![[0f32; 4]; n];
    let mut samples = vec![0u32; n];
    let mut stats = CandidateStats::default();
    std::thread::scope(|s| {
        let handles: Vec<_> = radiance
            .chunks_mut(chunk)
            .zip(samples.chunks_mut(chunk))
            .enumerate()
            .map(|(t, (rad, ks))| {
                let inputs = &inputs;
                s.spawn(move || {
                    inputs.with(|ds| {
                        let mut stats = CandidateStats::default();
                        for (k, (px, kk)) in rad.iter_mut().zip(ks.iter_mut()).enumerate() {
                            let i = (t * chunk + k) as u32;
                            if let Some((c, taken)) =
                                ds.pixel(i % w, i / w, opts, &mut stats, |_, _| {})
                            {
                                *px = c.map(|v| v as f32);
                                *kk = taken;
                            }
                        }
                        stats
                    })
                })
            })
            .collect();
        for h in handles {
            // A panicking thread is a bug in this module: pass the panic on.
            stats.merge(&h.join().unwrap_or_else(|e| std::panic::resume_unwind(e)));
        }
    });
    let DeferredInputs {
        tris,
        visibility,
        screen,
        ..
    } = inputs;
    let edge_distance_px = (0..n)
        .map(|i| {
            visibility.seen[i].map_or(0.0, |s| {
                let t = &tris[s.triangle as usize].prepared;
                let (x, y) = (i as u32 % w, i as u32 / w);
                let d = screen.ray(DVec2::new(x as f64 + 0.5, y as f64 + 0.5));
                let p = d * s.depth; // d.z = -1: the point at view depth s.depth
                let c = barycentric::signed(p, t.p[0], t.p[1], t.p[2]);
                edge_distance_px(&t.p, c, &screen, x, y) as f32
            })
        })
        .collect();
    Ok(ReferenceImage {
        width: w,
        height: h,
        radiance,
        edge_distance_px,
        walk: WalkStats::default(),
        samples,
        candidates: stats,
    })
}
