// The footprint shading of one pixel, shared by the forward fragment stage
// (anisotropic.frag) and the deferred shading pass (deferred_shading.comp, compiled with
// DEFERRED): the pixel's footprint on its triangle's plane, K samples in it, each through the
// edge policy (the inside test (3), the enlarged field of (4) and (5), or a walk), shaded with
// (1) on the normal field (2) and averaged (METHOD.md, "The per-pixel algorithm"). The
// specialization constants are the footprint pipeline's (FootprintConstants in
// engine/src/render/interface.rs); what the stage provides is the fragment (window position and
// depth), the triangle's record index and the object's record.
#ifndef FOOTPRINT_SHADING_GLSL
#define FOOTPRINT_SHADING_GLSL
#include "shading.glsl"
#include "specaa.glsl"
#include "normal_field.glsl"
#include "barycentric.glsl"
#include "footprint.glsl"
#include "sample_pattern.glsl"
#include "triangle_data.glsl"
#include "walk.glsl"
#include "counters.glsl"
#include "adaptive.glsl"

layout(constant_id = 0) const int SAMPLES = 1;   // K, 1..64
layout(constant_id = 1) const int NORMALS = 1;   // 0 = linear, 1 = quadratic (2)
layout(constant_id = 2) const int EDGE = 0;      // 0 = clip, 1 = enlarged, 2 = hybrid, 3 = walk
layout(constant_id = 3) const int FOOTPRINT = 0; // 0 = jacobian, 1 = exact
layout(constant_id = 4) const int PATTERN = 0;   // 0 = spiral, 1 = rotated (per pixel)
layout(constant_id = 5) const int BARY = 0;      // 0 = robust (signed), 1 = paper (side lengths)
layout(constant_id = 6) const int SPECAA = 0;    // 1 = specaa on the centre (needs K = 1)
layout(constant_id = 7) const int MAX_WALK = 0;  // --edge walk: the step cap, 1..64
layout(constant_id = 8) const int WALK_FALLBACK = 1; // 0 = enlarged, 1 = extrapolate, 2 = drop
layout(constant_id = 9) const int MSAA = 1;      // --msaa N: rasterisation samples, 1..8
layout(constant_id = 10) const int COVERAGE = 0; // 1 = footprint samples limited to coverage
layout(constant_id = 11) const int ADAPTIVE = 0; // 1 = estimate, 2 = two-stage (0: a fixed K)
layout(constant_id = 12) const int WALK_SILHOUETTE = 0; // 0 = crest, 1 = fallback
// (and constant 13, TEXTURE_FILTER, in texture.glsl)
#include "texture.glsl"

// The share of the footprint of one of k samples over the disk of radius push.radius, in
// pixel widths: the side of a square of the disk's area over k (1 for the pixel centre alone).
// Mirrors engine/src/method/albedo.rs, share.
float footprint_share(int k) {
    return k > 1 ? push.radius * sqrt(3.14159265 / float(k)) : 1.0;
}

#ifdef TEXTURED
// Object o's record with its albedo at plane point X (eye-relative object space) of triangle
// t, whose coordinates there are c, seen along the ray d whose screen derivatives are ddx and
// ddy: the texture coordinates at c, and their screen-space gradients (the plane's Jacobian
// along the ray, plane_jacobian_ray, through t's barycentric gradients) scaled by `share`,
// the sample's share of the footprint (footprint_share), so that each sample fetches with
// the level of detail of its own part of the footprint. On a walk's triangle, its own coordinates and Jacobian. `one`: the pixel's only
// fetch (its centre), else one of its samples (include/texture.glsl, TEXTURE_FILTER).
Object textured_at(Object o, uint t, vec3 X, vec3 c, vec3 d, vec3 ddx, vec3 ddy,
                   float share, bool one) {
    if (o.ka.w < 0.0) {
        return o;
    }
    vec2 a, b, cc;
    triangle_uv_corners(t, a, b, cc);
    vec2 uv = c.x * a + c.y * b + c.z * cc;
    mat2x3 dP = plane_jacobian_ray(d, ddx, ddy, dot(X, d) / dot(d, d), tri_face(t));
    mat2x3 dc = barycentric_jacobian(dP, tri_g(t, 0), tri_g(t, 1));
    vec2 gx = share * (dc[0].y * (b - a) + dc[0].z * (cc - a));
    vec2 gy = share * (dc[1].y * (b - a) + dc[1].z * (cc - a));
    // A triangle without a plane in f32 has NaN gradients (barycentric_jacobian), and a NaN
    // gradient an undefined level of detail: the finest level there (its coordinates are
    // NaN too only where the sample itself would be rejected).
    if (any(isnan(vec4(gx, gy)))) {
        gx = gy = vec2(0.0);
    }
    return with_albedo(o, albedo(o, uv, gx, gy, one));
}
#else
// An untextured scene: the record as it is.
Object textured_at(Object o, uint t, vec3 X, vec3 c, vec3 d, vec3 ddx, vec3 ddy,
                   float share, bool one) {
    return o;
}
#endif

// The triangle in eye-relative object space, with its fields: P[0] = A always, B and C
// (P[1], P[2]) only for the paper's side-length coordinates (BARY = 1; every other
// coordinate is plane_barycentric's, from A and the gradients g1, g2), n = (B - A) x (C - A)
// only for those too.
vec3 P[3], N[3], M[3], Pe[3], Ne[3], Me[3];
vec3 face, g1, g2;

vec3 field_original(vec3 c) {
    return NORMALS == 1 ? quadratic_normal(c, N[0], N[1], N[2], M[0], M[1], M[2])
                        : linear_normal(c, N[0], N[1], N[2]);
}

vec3 field_enlarged(vec3 c) {
    return NORMALS == 1 ? quadratic_normal(c, Ne[0], Ne[1], Ne[2], Me[0], Me[1], Me[2])
                        : linear_normal(c, Ne[0], Ne[1], Ne[2]);
}

bool inside(vec3 c) {
    return BARY == 0 ? inside_robust(c, push.bary_eps) : inside_paper(c, push.bary_eps);
}

// The edge policy: the inside test (3) and the normal at plane point X, whose signed
// coordinates over ABC are c. False: the sample is rejected.
bool normal_at(vec3 X, vec3 c, vec3 n, out vec3 Nx) {
    if (EDGE == 2 && BARY == 0) {
        // Hybrid: the original field inside ABC, the enlarged one outside, as below, but one
        // evaluation of (2) on the chosen field's coefficients and coordinates (the same
        // numbers): on llvmpipe both sides of a branch run.
        bool in_abc = inside(c);
        vec3 ce = to_enlarged(c);
        bool outer = !in_abc;
        vec3 cc = outer ? ce : c;
        Nx = NORMALS == 1
            ? quadratic_normal(cc, outer ? Ne[0] : N[0], outer ? Ne[1] : N[1], outer ? Ne[2] : N[2],
                               outer ? Me[0] : M[0], outer ? Me[1] : M[1], outer ? Me[2] : M[2])
            : linear_normal(cc, outer ? Ne[0] : N[0], outer ? Ne[1] : N[1], outer ? Ne[2] : N[2]);
        return in_abc || inside(ce);
    }
    Nx = face;
    if (EDGE != 1) {
        vec3 ca = BARY == 0 ? c : paper_barycentric(X, P[0], P[1], P[2], n);
        bool in_abc = inside(ca);
        if (in_abc || EDGE == 0) {
            Nx = field_original(ca);
            return in_abc;
        }
    }
    vec3 ce = BARY == 0 ? to_enlarged(c) : paper_barycentric(X, Pe[0], Pe[1], Pe[2], 7.0 * n);
    Nx = field_enlarged(ce);
    return inside(ce);
}

// The view-space unit normal that the pixel centre at screen point s would shade with on this
// triangle's plane (inside or outside the triangle): for specaa, whose normal variance is
// taken from the 2x2 quad's pixel centres like dFdxFine and dFdyFine, but evaluated here in
// the pixel's own invocation (on lavapipe a helper invocation's storage loads read zeros, so
// derivatives of fetched data are wrong at triangle edges). Where the ray misses the plane the
// centre's coordinates c0 stand in (that difference is then 0).
vec3 centre_normal_at(vec2 s, mat3 to_object, mat3 normal_to_view, vec3 c0) {
    vec3 X;
    vec3 c = backproject_ray(to_object * screen_ray(s), P[0], face, X)
                 ? plane_barycentric(X, P[0], g1, g2)
                 : c0;
    vec3 Nc = EDGE == 1 ? field_enlarged(to_enlarged(c)) : field_original(c);
    return normalize(normal_to_view * unit_normal(Nc, face));
}

// `--edge walk` for a sample outside ABC at plane point X (updated to where it is shaded),
// coordinates c and ray d (include/walk.glsl), then the fallback where its walk ended early.
// The unit normal of the triangle it is shaded on, in object space; false: dropped.
bool walk_normal(uint index, inout vec3 X, vec3 c, vec3 d, float facing, vec3 eye,
                 out vec3 Nx, out uint t_shaded, out vec3 c_shaded) {
    uint t = index;
    vec3 cw = c, Xw = X;
    int end = walk_mesh(t, cw, Xw, d, facing, eye, push.bary_eps, MAX_WALK);
    Nx = face;
    // Where it is shaded (the texture's coordinates): the fallbacks below stay on the
    // pixel's triangle.
    t_shaded = index;
    c_shaded = c;
    // Past a silhouette (WALK_SILHOUETTE = 0, the crest): the last triangle's field at its point
    // nearest the sample, where the ray grazes the surface. The coordinates sum to 1, so the
    // clamped ones sum to at least 1 (no vanishing denominator; NaN coordinates of a triangle
    // without a plane give a NaN field, which unit_normal takes as the face's).
    bool crest = end == WALK_FACING && WALK_SILHOUETTE == 0;
    if (crest) {
        cw = max(cw, vec3(0.0));
        cw /= cw.x + cw.y + cw.z;
    }
    if (end == WALK_INSIDE || WALK_FALLBACK == 1 || crest) {
        vec3 n0 = tri_n(t, 0), n1 = tri_n(t, 1), n2 = tri_n(t, 2);
        vec3 field = NORMALS == 1
            ? quadratic_normal(cw, n0, n1, n2, tri_m(t, 0), tri_m(t, 1), tri_m(t, 2))
            : linear_normal(cw, n0, n1, n2);
        Nx = unit_normal(field, tri_face(t));
        X = Xw;
        t_shaded = t;
        c_shaded = cw;
        return true;
    }
    if (WALK_FALLBACK == 2) {
        return false;
    }
    vec3 ce = to_enlarged(c);
    Nx = field_enlarged(ce);
    return inside(ce);
}

// Vulkan's standard sample locations (the specification's table of them) for 2, 4 and 8
// samples, in pixels from the pixel's top-left corner (y down, as gl_FragCoord).
const vec2 LOCATIONS_2[2] = vec2[2](vec2(0.75, 0.75), vec2(0.25, 0.25));
const vec2 LOCATIONS_4[4] = vec2[4](vec2(0.375, 0.125), vec2(0.875, 0.375), vec2(0.125, 0.625),
                                    vec2(0.625, 0.875));
const vec2 LOCATIONS_8[8] = vec2[8](vec2(0.5625, 0.3125), vec2(0.4375, 0.6875),
                                    vec2(0.8125, 0.5625), vec2(0.3125, 0.1875),
                                    vec2(0.1875, 0.8125), vec2(0.0625, 0.4375),
                                    vec2(0.6875, 0.9375), vec2(0.9375, 0.0625));

vec2 sample_location(int i) {
    return MSAA == 2 ? LOCATIONS_2[i] : (MSAA == 4 ? LOCATIONS_4[i] : LOCATIONS_8[i]);
}

// With --msaa and COVERAGE = 1: whether the footprint sample at screen offset `off` from the
// pixel centre lies in the part of the pixel this fragment covers, i.e. whether the nearest
// rasterisation sample is in gl_SampleMaskIn. Without, every footprint sample counts.
bool covered(vec2 off) {
#ifdef DEFERRED
    // The shading pass has no coverage mask: every footprint sample counts.
    return true;
#else
    if (COVERAGE == 0 || MSAA == 1) {
        return true;
    }
    int nearest = 0;
    float best = 1e30;
    for (int i = 0; i < MSAA; ++i) {
        vec2 e = off - (sample_location(i) - 0.5);
        if (dot(e, e) < best) {
            best = dot(e, e);
            nearest = i;
        }
    }
    return (gl_SampleMaskIn[0] & (1 << nearest)) != 0;
#endif
}

// The policy's field at the pixel centre's coordinates c (inside or outside ABC), for the
// centre's shading and the adaptive estimate.
vec3 centre_field(vec3 c) {
    return EDGE == 1 ? field_enlarged(to_enlarged(c)) : field_original(c);
}

// The enlarged triangle's vertex i and its field's coefficients, into Pe, Ne and Me.
void load_enlarged(uint index, int i, vec3 eye) {
#if defined(STORAGE_STAGE) || defined(LEAN_INTERFACE) || defined(DEFERRED)
    Pe[i] = tri_pe(index, i) - eye;
    Ne[i] = tri_ne(index, i);
#else
    Pe[i] = g_Pe[i] - eye;
    Ne[i] = g_Ne[i];
#endif
    if (NORMALS == 1) {
        Me[i] = tri_me(index, i);
    }
}

// The pixel's radiance (formula (1) averaged over its footprint's samples) for the fragment
// `frag` (the pixel centre's window position and depth, as gl_FragCoord) on triangle `index`
// of object `o`; `k_taken` the samples it took.
vec3 footprint_radiance(vec4 frag, uint index, Object o, out int k_taken) {
    vec3 interpolated = rasterised_position(frag);
    mat3 to_object = mat3(o.view_to_object);
    vec3 eye = o.view_to_object[3].xyz;
    mat3 to_view = mat3(o.model_view);
    mat3 normal_to_view = mat3(o.normal_matrix);
    for (int i = 0; i < 3; ++i) {
        if (i == 0 || BARY == 1) {
            P[i] = tri_p(index, i) - eye;
        }
        N[i] = tri_n(index, i);
        if (NORMALS == 1) {
            M[i] = tri_m(index, i);
        }
        if (EDGE == 1) {
            load_enlarged(index, i, eye);
        }
    }
    face = tri_face(index);
    g1 = tri_g(index, 0);
    g2 = tri_g(index, 1);
    vec3 A = P[0];
    vec3 n = BARY == 1 ? cross(P[1] - A, P[2] - A) : vec3(0.0);
    vec2 s0 = frag.xy;
    vec3 d0 = to_object * screen_ray(s0);
    vec3 P0;
    vec3 c0 = centre_point(d0, A, g1, g2, tri_planar(index), face, to_object * interpolated, P0);
    // The rays' screen derivatives (object space), for the texture's gradients.
    vec3 tex_ddx = to_object * vec3(2.0 * frame.screen.z / frame.screen.x, 0.0, 0.0);
    vec3 tex_ddy = to_object * vec3(0.0, -2.0 * frame.screen.w / frame.screen.y, 0.0);

    // The footprint's samples, where K > 1 (a specialization constant; with the K > 1 code
    // outside this branch, llvmpipe still paid for it at K = 1). At K = 1 the pixel centre is
    // shaded below.
    int k = SAMPLES;
    vec3 sum = vec3(0.0);
    int count = 0;
    if (SAMPLES > 1) {
        // dP/ds at the centre: the view-space ray's screen derivatives mapped into object
        // space; t is the centre's distance along d0 (view space d0.z = -1, so t = -P0view.z).
        vec3 ddx = to_object * vec3(2.0 * frame.screen.z / frame.screen.x, 0.0, 0.0);
        vec3 ddy = to_object * vec3(0.0, -2.0 * frame.screen.w / frame.screen.y, 0.0);
        mat2x3 dP = plane_jacobian_ray(d0, ddx, ddy, -(to_view * P0).z, face);
        vec3 clamp_sv = anisotropy_clamp(dP, push.max_anisotropy);
        mat2x3 dc = mat2x3(0.0);
        if (FOOTPRINT == 0 || ADAPTIVE == 1) {
            dc = barycentric_jacobian(dP, g1, g2);
        }
        // --samples auto: how far the normal turns over the footprint (the policy's field at the
        // ends of the ellipse's axes, first order), how much (1) can vary for that, and so K.
        if (ADAPTIVE == 1) {
            // The angles in object space: the model-view transform is a similarity, so a normal
            // turns by the same angle in view space. The largest angle is the smallest cosine,
            // which shading_range takes as it is (no acos).
            vec3 No = unit_normal(centre_field(c0), face);
            float cos_delta = 1.0;
            // The footprint's reach from P0 (view space): its axis ends' plane points (only
            // read for spot lights: frame.counts.z).
            float reach = 0.0;
            for (int j = 0; j < 4; ++j) {
                vec2 axis = j < 2 ? vec2(j == 0 ? 1.0 : -1.0, 0.0) : vec2(0.0, j == 2 ? 1.0 : -1.0);
                vec2 off = clamp_offset(push.radius * axis, clamp_sv);
                vec3 c = c0 + dc * off;
                cos_delta = min(cos_delta, dot(unit_normal(centre_field(c), face), No));
                if (frame.counts.z > 0u) {
                    reach = max(reach, length(to_view * (dP * off)));
                }
            }
            vec3 Nc = normalize(normal_to_view * No);
            k = adaptive_samples(shading_range(to_view * P0, Nc, cos_delta, reach, o),
                                 push.tolerance, SAMPLES);
        }
        // The enlarged field for the samples of hybrid and walk's enlarged fallback, only where
        // the pixel takes more than one: a loop run once or not at all, since llvmpipe skips a
        // loop that no pixel of a block enters (both sides of a branch run).
        if (EDGE == 2 || (EDGE == 3 && WALK_FALLBACK == 0)) {
            for (int once = 0; once < (k > 1 ? 1 : 0); ++once) {
                for (int i = 0; i < 3; ++i) {
                    load_enlarged(index, i, eye);
                }
            }
        }
        float rotation = PATTERN == 1 ? pixel_rotation(uvec2(s0)) : 0.0;
        // The side the pixel sees its triangle from: a walk ends at a neighbour seen from the
        // other side.
        float facing = dot(face, d0) < 0.0 ? -1.0 : 1.0;

        // --samples auto, two-stage (ADAPTIVE = 2): the first FIRST_STAGE samples (their own
        // spiral), then, from their spread (the largest channel's max - min over those that
        // survive), K2 more on a spiral of K2 where K2 > FIRST_STAGE; every sample averaged.
        // `total` is the loop's length (one more than the first stage until the decision at its
        // end), `stage_k` the current stage's spiral.
        const int FIRST_STAGE = SAMPLES < 4 ? SAMPLES : 4;
        int total = ADAPTIVE == 2 ? FIRST_STAGE + 1 : k;
        int stage_k = ADAPTIVE == 2 ? FIRST_STAGE : k;
        vec3 lo = vec3(1e30), hi = vec3(-1e30);
        // K = 1 is the pixel centre, inside the triangle by rasterisation: no test (it would only
        // flip on rounding), straight to the centre's shading below.
        for (int i = 0; i < (k == 1 ? 0 : total); ++i) {
            if (ADAPTIVE == 2 && i == FIRST_STAGE) {
                vec3 spread = count > 1 ? hi - lo : vec3(0.0);
                int k2 = adaptive_samples(max(spread.r, max(spread.g, spread.b)), push.tolerance,
                                          SAMPLES);
                if (k2 <= FIRST_STAGE) {
                    total = FIRST_STAGE;
                    break;
                }
                stage_k = k2;
                total = FIRST_STAGE + k2;
            }
            int j = ADAPTIVE == 2 && i >= FIRST_STAGE ? i - FIRST_STAGE : i;
            vec2 off = clamp_offset(push.radius * disk_sample(j, stage_k, rotation), clamp_sv);
            if (!covered(off)) {
                continue;
            }
            vec3 X, c;
            vec3 d = to_object * screen_ray(s0 + off);
            if (FOOTPRINT == 0) {
                X = P0 + dP * off;
                c = c0 + dc * off;
            } else {
                if (!backproject_ray(d, A, face, X)) {
                    continue;
                }
                c = plane_barycentric(X, A, g1, g2);
            }
            vec3 Nx;
            uint t_shaded = index;
            vec3 c_shaded = c;
            if (EDGE == 3 && !inside_robust(c, push.bary_eps)) {
                if (!walk_normal(index, X, c, d, facing, eye, Nx, t_shaded, c_shaded)) {
                    continue;
                }
            } else if (!normal_at(X, c, n, Nx)) {
                continue;
            }
            vec3 Nv = normalize(normal_to_view * unit_normal(Nx, face));
            Object os = textured_at(o, t_shaded, X, c_shaded, d, tex_ddx, tex_ddy,
                                    footprint_share(stage_k), false);
            vec3 radiance = shade(to_view * X, Nv, os);
            sum += radiance;
            count += 1;
            if (ADAPTIVE == 2 && i < FIRST_STAGE) {
                lo = min(lo, radiance);
                hi = max(hi, radiance);
            }
        }
        if (ADAPTIVE == 2) {
            // The samples the pixel took (its K in the k-map and the stats).
            k = k == 1 ? 1 : total;
        }
    }
#ifndef NO_GUARD_EMPTY_FOOTPRINT
    // Guard (EMPTY_FOOTPRINT): no sample survived (a sliver, a grazing footprint) and the
    // average would be 0/0; as for K = 1, the pixel centre is shaded with the policy's field,
    // without the test.
    if (count == 0 && SPECAA == 0) {
#else
    if (k == 1 && SPECAA == 0) {
#endif
        vec3 Nc = centre_field(c0);
        // The pixel centre alone: its albedo over the whole pixel.
        Object o_centre = textured_at(o, index, P0, c0, d0, tex_ddx, tex_ddy, 1.0, true);
        sum = shade(to_view * P0, normalize(normal_to_view * unit_normal(Nc, face)), o_centre);
        count = 1;
    }
    if (SPECAA == 1) {
        // The normal's screen-space variance from the quad's pixel centres along this pixel's
        // row and column (what dFdxFine and dFdyFine difference), then the widened lobe.
        vec2 qx = vec2(floor(s0.x * 0.5) * 2.0 + 0.5, s0.y);
        vec2 qy = vec2(s0.x, floor(s0.y * 0.5) * 2.0 + 0.5);
        vec3 dx = centre_normal_at(qx + vec2(1.0, 0.0), to_object, normal_to_view, c0)
                - centre_normal_at(qx, to_object, normal_to_view, c0);
        vec3 dy = centre_normal_at(qy + vec2(0.0, 1.0), to_object, normal_to_view, c0)
                - centre_normal_at(qy, to_object, normal_to_view, c0);
        vec3 Nc = EDGE == 1 ? field_enlarged(to_enlarged(c0)) : field_original(c0);
        vec3 Nv = normalize(normal_to_view * unit_normal(Nc, face));
        Object o_centre = textured_at(o, index, P0, c0, d0, tex_ddx, tex_ddy, 1.0, true);
        sum = shade_specaa_variance(to_view * P0, Nv, o_centre, dot(dx, dx) + dot(dy, dy));
        count = 1;
    }
    k_taken = k;
    return sum / float(count);
}


#endif
