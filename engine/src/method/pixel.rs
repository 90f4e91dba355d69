//! The per-pixel algorithm (METHOD.md), in f64: K samples in the footprint ellipse, the edge
//! policy's inside test (3) and normal field (2), shading (1), average. Twin of
//! shaders/anisotropic.frag, decision for decision.
use glam::{DVec2, DVec3};

use super::adaptive;
use super::albedo::{self, SampleAt, SceneAlbedo};
use super::barycentric;
use super::enlarged_triangle::{enlarged_normals, enlarged_triangle, to_enlarged};
use super::footprint::{
    anisotropy_clamp, backproject, barycentric_jacobian, clamp_offset, plane_jacobian, Screen,
};
use super::normal_field::{unit_normal, QuadraticField};
use super::pattern::{disk_sample, pixel_rotation};
use super::walk::{self, WalkMesh, WalkStats};
use crate::method::shading::{shade, ViewLight};
use crate::options::{
    Adaptive, Bary, Edge, Footprint, Normals, Pattern, ShadingOptions, WalkFallback, WalkSilhouette,
};
use crate::scene::Material;

/// A triangle in view space with everything the geometry stage would emit.
#[derive(Clone, Copy, Debug)]
pub struct PreparedTriangle {
    /// Vertices A, B, C.
    pub p: [DVec3; 3],
    /// (B - A) x (C - A).
    pub n: DVec3,
    /// Unit face normal on the side of the vertex normals.
    pub face: DVec3,
    /// The quadratic normal field on the triangle (2).
    pub field: QuadraticField,
    /// The enlarged triangle's vertices (4).
    pub pe: [DVec3; 3],
    /// The field on the enlarged triangle, with its adjusted normals (5).
    pub field_e: QuadraticField,
}

impl PreparedTriangle {
    /// Prepare the triangle with vertices `p` and vertex normals `normals` (view space).
    pub fn new(p: [DVec3; 3], normals: [DVec3; 3]) -> PreparedTriangle {
        let nv = normals.map(|n| n.normalize_or(DVec3::Z));
        let n = (p[1] - p[0]).cross(p[2] - p[0]);
        // Guard ZERO_AREA (as in the geometry stage): a zero-area triangle uses the mean vertex
        // normal.
        let mut face = n
            .try_normalize()
            .unwrap_or_else(|| unit_normal(nv[0] + nv[1] + nv[2], nv[0]));
        if face.dot(nv[0] + nv[1] + nv[2]) < 0.0 {
            face = -face;
        }
        PreparedTriangle {
            p,
            n,
            face,
            field: QuadraticField::new(nv, face),
            pe: enlarged_triangle(p),
            field_e: QuadraticField::new(enlarged_normals(nv), face),
        }
    }

    fn field(&self, f: &QuadraticField, c: DVec3, normals: Normals) -> DVec3 {
        match normals {
            Normals::Quadratic => f.quadratic(c),
            Normals::Linear => f.linear(c),
        }
    }

    /// The edge policy at plane point `p` with signed coordinates `c` over ABC: `Some(N)`
    /// (not normalised) if the sample survives the inside test.
    pub fn normal_at(&self, p: DVec3, c: DVec3, o: &ShadingOptions) -> Option<DVec3> {
        let inside = |c: DVec3| match o.bary {
            Bary::Robust => barycentric::inside_robust(c, o.bary_eps),
            Bary::Paper => barycentric::inside_paper(c, o.bary_eps),
        };
        if o.edge != Edge::Enlarged {
            let ca = match o.bary {
                Bary::Robust => c,
                Bary::Paper => barycentric::paper(p, self.p[0], self.p[1], self.p[2]),
            };
            let in_abc = inside(ca);
            if in_abc || o.edge == Edge::Clip {
                return in_abc.then(|| self.field(&self.field, ca, o.normals));
            }
        }
        let ce = match o.bary {
            Bary::Robust => to_enlarged(c),
            Bary::Paper => barycentric::paper(p, self.pe[0], self.pe[1], self.pe[2]),
        };
        inside(ce).then(|| self.field(&self.field_e, ce, o.normals))
    }

    /// The normal the pixel centre falls back to when no sample survives.
    pub fn centre_normal(&self, c0: DVec3, o: &ShadingOptions) -> DVec3 {
        if o.edge == Edge::Enlarged {
            self.field(&self.field_e, to_enlarged(c0), o.normals)
        } else {
            self.field(&self.field, c0, o.normals)
        }
    }
}

/// Shading context of one object.
pub struct ShadeContext<'a> {
    /// The object's material.
    pub material: &'a Material,
    /// Ambient intensity.
    pub ambient: DVec3,
    /// The lights in view space.
    pub lights: &'a [ViewLight],
    /// The image the pixels belong to.
    pub screen: Screen,
    /// The scene's textures and texture coordinates (None: untextured), with the pixel's
    /// object and scene triangle.
    pub albedo: Option<(&'a SceneAlbedo, u32, u32)>,
}

impl ShadeContext<'_> {
    /// The material at a sample on scene triangle `t` (`tri`), coordinates `c`, view-space
    /// point `p`, screen point `s`, over `share` pixel widths: with its albedo where the
    /// object is textured.
    pub fn material_at(
        &self,
        on: (u32, &PreparedTriangle),
        at: (DVec3, DVec3),
        s: DVec2,
        share: f64,
    ) -> Material {
        self.material.with_albedo(self.albedo_at(on, at, s, share))
    }

    /// The albedo there, as `material_at` applies it (1 where the object is untextured).
    pub fn albedo_at(
        &self,
        (t, tri): (u32, &PreparedTriangle),
        (c, p): (DVec3, DVec3),
        s: DVec2,
        share: f64,
    ) -> DVec3 {
        let Some((a, object, _)) = self.albedo else {
            return DVec3::ONE;
        };
        let at = SampleAt {
            object,
            triangle: t,
            tri,
            c,
            p,
            s,
            share,
        };
        a.albedo(at, &self.screen).unwrap_or(DVec3::ONE)
    }

    /// The pixel's own scene triangle (0 where untextured: not read).
    pub fn triangle(&self) -> u32 {
        self.albedo.map_or(0, |(_, _, t)| t)
    }
}

/// `--samples auto`: K from how far the normal turns over the footprint (the policy's field at
/// the ends of the ellipse's axes, first order) and how much (1) can vary for that; as the
/// shader.
fn adaptive_k(
    tri: &PreparedTriangle,
    (c0, p0): (DVec3, DVec3),
    (dp, dc, clamp): ([DVec3; 2], [DVec3; 2], (f64, DVec2)),
    o: &ShadingOptions,
    ctx: &ShadeContext<'_>,
) -> u32 {
    let nc = unit_normal(tri.centre_normal(c0, o), tri.face);
    // The largest angle as the smallest cosine (as the shader, which needs no acos); the
    // footprint's reach, its axis ends' plane points' distance from p0.
    let (mut cos_delta, mut reach): (f64, f64) = (1.0, 0.0);
    for axis in [DVec2::X, -DVec2::X, DVec2::Y, -DVec2::Y] {
        let off = clamp_offset(axis * o.radius, clamp);
        let c = c0 + dc[0] * off.x + dc[1] * off.y;
        let n = unit_normal(tri.centre_normal(c, o), tri.face);
        cos_delta = cos_delta.min(n.dot(nc));
        reach = reach.max((dp[0] * off.x + dp[1] * off.y).length());
    }
    let range = adaptive::shading_range(p0, nc, cos_delta, reach, ctx.material, ctx.lights);
    adaptive::adaptive_samples(range, o.tolerance, o.effective_samples())
}

/// The triangle a pixel's centre hit, and the mesh it belongs to, for `--edge walk`; the
/// walks' counts accumulate in `stats`.
pub struct OnMesh<'a> {
    /// The mesh.
    pub mesh: &'a WalkMesh<'a>,
    /// The triangle the centre hit.
    pub index: u32,
    /// What the walks did.
    pub stats: WalkStats,
}

/// `--edge walk` for one sample outside its triangle at plane point `p`, coordinates `c`, ray
/// `d`: the walk, then the fallback where it ended early. `Some((N, point))` (N not normalised,
/// with the face normal it falls back to) if the sample survives, and where it is shaded: the
/// scene triangle, its prepared form and the coordinates there.
#[allow(clippy::type_complexity)]
fn walk_normal(
    tri: &PreparedTriangle,
    on: &mut OnMesh<'_>,
    (p, c, d): (DVec3, DVec3, DVec3),
    facing: f64,
    o: &ShadingOptions,
) -> Option<((DVec3, DVec3, DVec3), (u32, PreparedTriangle, DVec3))> {
    let w = walk::walk(on.mesh, on.index, c, p, d, facing, o.bary_eps, o.max_walk);
    on.stats.add(&w);
    // Past a silhouette (the crest): the last triangle's field at its point nearest the
    // sample, where the ray grazes the surface. The coordinates sum to 1, so the clamped ones
    // sum to at least 1 (no vanishing denominator; NaN coordinates of a triangle without a
    // plane give a NaN field, which unit_normal takes as the face's).
    let crest = w.end == Some(walk::WalkEnd::Facing) && o.walk_silhouette == WalkSilhouette::Crest;
    if w.end.is_none() || o.walk_fallback == WalkFallback::Extrapolate || crest {
        let t = on.mesh.triangles.triangle(w.triangle);
        let c = if crest {
            let clamped = w.c.max(DVec3::ZERO);
            clamped / (clamped.x + clamped.y + clamped.z)
        } else {
            w.c
        };
        let shaded = (w.triangle, *t, c);
        return Some(((t.field(&t.field, c, o.normals), t.face, w.p), shaded));
    }
    if o.walk_fallback == WalkFallback::Drop {
        return None;
    }
    let ce = to_enlarged(c);
    barycentric::inside_robust(ce, o.bary_eps).then(|| {
        (
            (tri.field(&tri.field_e, ce, o.normals), tri.face, p),
            (on.index, *tri, c),
        )
    })
}

/// The colour of pixel (x, y) whose centre s0 = (x + 0.5, y + 0.5) hits `tri` at signed
/// coordinates `c0`, and the sample count it took (K, or with `--samples auto` the K it
/// chose); `on` is where `tri` lies in its mesh (needed by `--edge walk` only).
pub fn shade_pixel(
    tri: &PreparedTriangle,
    c0: DVec3,
    pixel: (u32, u32),
    o: &ShadingOptions,
    ctx: &ShadeContext<'_>,
    mut on: Option<&mut OnMesh<'_>>,
) -> (DVec3, u32) {
    let k = o.effective_samples();
    let s0 = DVec2::new(pixel.0 as f64 + 0.5, pixel.1 as f64 + 0.5);
    let [a, b, c] = tri.p;
    let p0 = a * c0.x + b * c0.y + c * c0.z;
    let (dp, dc, clamp) = if k > 1 {
        let dp = plane_jacobian(&ctx.screen, s0, p0, tri.face);
        let clamp = anisotropy_clamp(dp, o.max_anisotropy);
        (dp, barycentric_jacobian(dp, a, b, c), clamp)
    } else {
        ([DVec3::ZERO; 2], [DVec3::ZERO; 2], (1.0, DVec2::X))
    };
    let two_stage = o.adaptive && o.adaptive_mode == Adaptive::TwoStage;
    let k = if o.adaptive && !two_stage && k > 1 {
        adaptive_k(tri, (c0, p0), (dp, dc, clamp), o, ctx)
    } else {
        k
    };
    let rotation = if o.pattern == Pattern::Rotated {
        pixel_rotation(pixel.0, pixel.1)
    } else {
        0.0
    };
    // The side the pixel sees its triangle from: a walk ends at a neighbour seen from the
    // other side.
    let facing = if tri.face.dot(ctx.screen.ray(s0)) < 0.0 {
        -1.0
    } else {
        1.0
    };
    let mut sum = DVec3::ZERO;
    let mut count = 0u32;
    // --samples auto, two-stage: the first stage's samples on their own spiral, then from
    // their spread K2 more on a spiral of K2 where K2 exceeds the first stage (as the shader).
    let first_stage = k.min(4);
    let (mut total, mut stage_k) = if two_stage {
        (first_stage + 1, first_stage)
    } else {
        (k, k)
    };
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    // K = 1 is the pixel centre: no test, straight to the centre's shading (as the shader).
    let mut i = 0;
    while i < if k == 1 { 0 } else { total } {
        if two_stage && i == first_stage {
            let spread = if count > 1 { hi - lo } else { DVec3::ZERO };
            let k2 = adaptive::adaptive_samples(spread.max_element(), o.tolerance, k);
            if k2 <= first_stage {
                total = first_stage;
                break;
            }
            (stage_k, total) = (k2, first_stage + k2);
        }
        let j = if two_stage && i >= first_stage {
            i - first_stage
        } else {
            i
        };
        i += 1;
        let off = clamp_offset(disk_sample(j, stage_k, rotation) * o.radius, clamp);
        let (p, cs) = if o.footprint == Footprint::Jacobian {
            (
                p0 + dp[0] * off.x + dp[1] * off.y,
                c0 + dc[0] * off.x + dc[1] * off.y,
            )
        } else {
            match backproject(&ctx.screen, s0 + off, a, tri.face) {
                Some(p) => (p, barycentric::signed(p, a, b, c)),
                None => continue,
            }
        };
        if let Some(on) = on.as_deref_mut() {
            on.stats.samples += 1;
        }
        let walked = match on.as_deref_mut() {
            Some(on) if o.edge == Edge::Walk && !barycentric::inside_robust(cs, o.bary_eps) => {
                let d = ctx.screen.ray(s0 + off);
                walk_normal(tri, on, (p, cs, d), facing, o)
            }
            _ => tri
                .normal_at(p, cs, o)
                .map(|n| ((n, tri.face, p), (ctx.triangle(), *tri, cs))),
        };
        let Some(((n, face, p), (t, shaded_on, c))) = walked else {
            continue;
        };
        let m = ctx.material_at(
            (t, &shaded_on),
            (c, p),
            s0 + off,
            albedo::share(o.radius, stage_k),
        );
        let radiance = shade(p, unit_normal(n, face), &m, ctx.ambient, ctx.lights);
        sum += radiance;
        count += 1;
        if two_stage && i <= first_stage {
            (lo, hi) = (lo.min(radiance), hi.max(radiance));
        }
    }
    // The samples the pixel took.
    let k = if two_stage && k > 1 { total } else { k };
    if count == 0 {
        let n = tri.centre_normal(c0, o);
        let m = ctx.material_at((ctx.triangle(), tri), (c0, p0), s0, 1.0);
        let centre = shade(p0, unit_normal(n, tri.face), &m, ctx.ambient, ctx.lights);
        return (centre, k);
    }
    (sum / count as f64, k)
}
