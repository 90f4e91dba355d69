//! The CPU reference renderer, in f64: for each pixel centre a ray, the nearest triangle (BVH),
//! its perspective-correct barycentric coordinates, and the same shading as the GPU mode. It
//! is the oracle of the tests.
use std::sync::Arc;

use glam::{DVec2, DVec3};

pub(crate) use super::triangles::{
    edge_distance_px, scene_adjacency, scene_albedo, scene_triangles, Bvh, SceneTriangle,
};
use crate::error::{EngineError, Result};
use crate::method::footprint::Screen;
use crate::method::pixel::{shade_pixel, OnMesh, ShadeContext};
use crate::method::shading::{shade, specaa_material, ViewLight};
use crate::method::walk::WalkMesh;
/// What the CPU walks did (the reference's `walk`).
pub use crate::method::walk::WalkStats;
use crate::options::{Mode, Normals, ShadingOptions};
use crate::render::prepare::PreparedScene;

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
    pub(crate) fn view_lights(&self) -> Vec<ViewLight> {
        self.lights
            .iter()
            .map(|l| ViewLight::from_world(l, &self.view))
            .collect()
    }
}
