// The deferred candidate walk's candidates and the decisions of one footprint sample, shared
// by the fused shading pass (deferred_shading.comp: one invocation per pixel, looping over its
// samples) and the wavefront passes (wavefront_*.comp: one invocation per sample, then one per
// walking sample): the same functions, so the same decisions. Included after
// footprint_shading.glsl (compiled with DEFERRED and INSTANCED). The images of set 2 are
// declared here: every pass of the deferred pipeline reads the visibility image through them.
#ifndef CANDIDATES_GLSL
#define CANDIDATES_GLSL

layout(set = 2, binding = 0, rgba32ui) uniform readonly uimage2D visibility;
layout(set = 2, binding = 1, rgba32f) uniform writeonly image2D radiance_out;
#ifdef VISIBILITY_SAMPLES
// `--msaa N` with the candidate walk: what the pixel's N standard sample locations see (a
// second, multisampled visibility pass; MSAA is N), read with texelFetch.
layout(set = 2, binding = 2) uniform utexture2DMS visibility_samples;
#endif

// `--edge walk`: each footprint sample is a ray through its screen point (the footprint is
// the disk on the screen), and the surface it sees is found among the candidates: the
// distinct (object, triangle) pairs that the 3 x 3 pixel centres around it saw, the pixel's
// own first. The nearest candidate whose triangle the ray meets inside (3) is the first
// guess; then the sample walks the mesh (include/walk.glsl) from every candidate it lies
// outside of whose plane the ray meets in front of that guess (anywhere, where there is
// none): a walk that ends inside a triangle nearer than the best so far is the new best, one
// that ends any other way (a boundary, a silhouette with nothing behind, the step cap, a
// fold, a degenerate or missed plane) finds nothing. A sample with no hit sees the
// background (radiance 0). A hit is shaded with (1) on its triangle's field (2) and its
// object's material. The pixel is the samples' average, its alpha the fraction that hit.
// Twin: engine/src/eval/deferred.rs, decision for decision.
// The distinct triangles the 3 x 3 centres saw, and with `--msaa N` those the pixel's own N
// visibility samples saw (a part smaller than a pixel that no centre sees: a thin handle or
// rim in a far view; docs/benchmarks/deferred.md, "Deferred shading").
const int MAX_CANDIDATES = 9 + (MSAA > 1 ? MSAA : 0);

// A neighbour of the same object is another surface (an occlusion contour) where its depth is
// off the first candidate's plane at its centre by more than this fraction of the depth (a
// pixel's step along a smooth surface is far less, except edge-on). The CPU twin's is the same
// constant: engine/src/render/interface.rs, CONTOUR_DEPTH (checked by tests/tests/interface.rs).
const float CONTOUR_DEPTH = 0.02;
// A sample inside a candidate still walks from the candidates whose planes its ray meets in
// front of that hit by more than this fraction of the depth: a surface in front that no
// pixel centre saw (a thin rim, an ear edge-on) is reached by walking from a candidate
// beside it. Below it (a curved surface's neighbouring tangent planes lie just in front of
// the hit) no walk. Chosen by measurement (docs/benchmarks/deferred.md, "Deferred shading"); the twin's
// FRONT_GAP (engine/src/eval/deferred.rs).
const float FRONT_GAP = 3e-4;
// Each candidate: (object record, triangle); the ray through screen offset `off` from the
// pixel centre in its object's space (eye-relative), affine in off: d = d0 + off.x dx +
// off.y dy; and its plane and coordinates as affine functions of w = (1, off.x, off.y): with
// n the face normal, g1, g2 the gradients of plane_barycentric and A its corner, the ray
// meets the plane at t = (n.A) / (n.d) and there c1 = t (g1.d) - g1.A, c2 likewise, so
// cand_N = (n.d0, n.dx, n.dy, n.A) / |d0| (the ray's length at the centre scaled out, for
// PARALLEL_RAY), cand_G1 = (g1.d0, g1.dx, g1.dy, g1.A), cand_G2 likewise: a sample tests a
// candidate with three dot products and a division (candidate_point).
uvec2 cand[MAX_CANDIDATES];
vec4 cand_N[MAX_CANDIDATES], cand_G1[MAX_CANDIDATES], cand_G2[MAX_CANDIDATES];
vec3 cand_d0[MAX_CANDIDATES], cand_dx[MAX_CANDIDATES], cand_dy[MAX_CANDIDATES];
vec3 cand_eye[MAX_CANDIDATES];

// Where the ray through screen offset `off` meets candidate i's plane: its parameter t (the
// point is t d) and its coordinates c; false where it does not usably meet it, by
// backproject_ray's guards (ray_meets_plane; the centre ray's length, scaled out of cand_N,
// stands for the sample's, which differs by a fraction of a pixel's).
bool candidate_point(int i, vec2 off, out float t, out vec3 c) {
    vec3 w = vec3(1.0, off);
    c = vec3(0.0);
    if (!ray_meets_plane(dot(cand_N[i].xyz, w), 1.0, cand_N[i].w, t)) {
        return false;
    }
    float c1 = t * dot(cand_G1[i].xyz, w) - cand_G1[i].w;
    float c2 = t * dot(cand_G2[i].xyz, w) - cand_G2[i].w;
    c = vec3(1.0 - c1 - c2, c1, c2);
    return true;
}

// Candidate i's ray at screen offset `off`.
vec3 candidate_ray(int i, vec2 off) {
    return cand_d0[i] + off.x * cand_dx[i] + off.y * cand_dy[i];
}

// Candidate i's rays (cand_d0, cand_dx, cand_dy: at the pixel centre, whose view direction is
// dv0, and their screen derivatives) and eye in its object's space, from its object's record
// (cand[i].x): its view_to_object alone (4 texels).
void candidate_rays(int i, vec3 dv0) {
    vec3 ex = vec3(2.0 * frame.screen.z / frame.screen.x, 0.0, 0.0);
    vec3 ey = vec3(0.0, -2.0 * frame.screen.w / frame.screen.y, 0.0);
    mat4 view_to_object = instance_mat4(int(cand[i].x * frame.counts.y) + 8);
    mat3 to_object = mat3(view_to_object);
    cand_eye[i] = view_to_object[3].xyz;
    cand_d0[i] = to_object * dv0;
    cand_dx[i] = to_object * ex;
    cand_dy[i] = to_object * ey;
}

// Candidate c (object record, triangle) as the n-th, unless it is one already: its ray at the
// pixel centre (view direction dv0) in its object's space, and its plane and coordinates as
// affine functions of the screen offset (cand_N, cand_G1, cand_G2 above).
void add_candidate(inout int n, uvec2 c, vec3 dv0) {
    bool known = false;
    for (int i = 0; i < n; ++i) {
        known = known || cand[i] == c;
    }
    if (known) {
        return;
    }
    cand[n] = c;
    candidate_rays(n, dv0);
    vec3 eye = cand_eye[n], d0 = cand_d0[n], dx = cand_dx[n], dy = cand_dy[n];
    vec3 A = tri_a(c.y) - eye, face = tri_face(c.y);
    vec3 g1 = tri_g(c.y, 0), g2 = tri_g(c.y, 1);
    cand_N[n] = vec4(dot(face, d0), dot(face, dx), dot(face, dy), dot(face, A)) / length(d0);
    cand_G1[n] = vec4(dot(g1, d0), dot(g1, dx), dot(g1, dy), dot(g1, A));
    cand_G2[n] = vec4(dot(g2, d0), dot(g2, dx), dot(g2, dy), dot(g2, A));
    n += 1;
}

// The candidates of pixel p (the centre's first, then its 8 neighbours', then with `--msaa N`
// its own visibility samples'), and their count;
// `mixed`: a centre of the 3 x 3 saw the background, or the candidates hold two objects, or
// a neighbour's depth is off the centre's plane (another surface of the object in front or
// behind).
int gather_candidates(ivec2 p, out bool mixed) {
    int n = 0;
    mixed = false;
    ivec2 size = imageSize(visibility);
    vec3 dv0 = screen_ray(vec2(p) + 0.5);
    for (int j = 0; j < 10; ++j) {
        ivec2 q = p + (j == 0 ? ivec2(0) : ivec2((j - 1) % 3 - 1, (j - 1) / 3 - 1));
        if (j == 5) {
            continue; // (0, 0) again: the centre is j = 0
        }
        if (any(lessThan(q, ivec2(0))) || any(greaterThanEqual(q, size))) {
            continue;
        }
        uvec4 seen = imageLoad(visibility, q);
        if (seen.x == 0u) {
            mixed = true;
            continue;
        }
        uvec2 c = uvec2(seen.x - 1u, seen.y);
        mixed = mixed || (n > 0 && c.x != cand[0].x);
        if (n > 0 && !mixed) {
            // Another surface of the same object (an occlusion contour): the neighbour's depth
            // is not where the first candidate's plane puts its centre (CONTOUR_DEPTH).
            // (The view depth, -z, of the neighbour's fragment: rasterised_position's z.)
            float depth = frame.proj[3][2] / (uintBitsToFloat(seen.z) + frame.proj[2][2]);
            float t;
            vec3 unused;
            mixed = !candidate_point(0, vec2(q - p), t, unused) || abs(t - depth) > CONTOUR_DEPTH * depth;
        }
        add_candidate(n, c, dv0);
    }
#ifdef VISIBILITY_SAMPLES
    // The pixel's own visibility samples: what they see joins the candidates.
    for (int s = 0; s < MSAA; ++s) {
        uvec4 seen = texelFetch(visibility_samples, p, s);
        if (seen.x != 0u) {
            add_candidate(n, uvec2(seen.x - 1u, seen.y), dv0);
        }
    }
#endif
    return n;
}

// The field (2) (or the linear field) of triangle t at coordinates c, unit, object space.
vec3 triangle_field(uint t, vec3 c) {
    vec3 n0 = tri_n(t, 0), n1 = tri_n(t, 1), n2 = tri_n(t, 2);
    vec3 field = NORMALS == 1
        ? quadratic_normal(c, n0, n1, n2, tri_m(t, 0), tri_m(t, 1), tri_m(t, 2))
        : linear_normal(c, n0, n1, n2);
    return unit_normal(field, tri_face(t));
}

// `--samples auto` for the candidate walk: the most samples where the footprint meets more
// than one surface or the background (`mixed`, gather_candidates), else the forward estimate
// (include/adaptive.glsl: the lobes' range over the cone of normals between the centre's and
// those at the footprint's axis ends) at the first candidate's plane point P0, with each axis
// end's normal taken on the candidate its ray meets (on small triangles the normal turns
// across the triangles of the footprint, which one triangle's field does not show).
int candidate_samples(int n, bool mixed, vec3 c0, vec3 P0, Object o) {
    if (ADAPTIVE == 0 || mixed) {
        return SAMPLES;
    }
    uint t = cand[0].y;
    vec3 N0 = triangle_field(t, c0);
    float cos_delta = 1.0;
    // The footprint's reach from P0 (view space; the candidates are of o's object, or the
    // pixel is mixed): its axis ends' points (only read for spot lights: frame.counts.z).
    float reach = 0.0;
    mat3 to_view = mat3(o.model_view);
    for (int j = 0; j < 4; ++j) {
        vec2 axis = j < 2 ? vec2(j == 0 ? 1.0 : -1.0, 0.0) : vec2(0.0, j == 2 ? 1.0 : -1.0);
        vec2 off = push.radius * axis;
        // The field of the surface the axis end's ray meets: the nearest candidate that
        // contains it (the normal turns across the triangles of the footprint too), else
        // the first candidate's field extrapolated to its plane point.
        float nearest = 1e30;
        int seen = -1;
        vec3 seen_c = vec3(0.0);
        for (int i = 0; i < n; ++i) {
            float ta;
            vec3 c;
            if (candidate_point(i, off, ta, c) && inside_robust(c, push.bary_eps)
                && ta < nearest) {
                nearest = ta;
                seen = i;
                seen_c = c;
            }
        }
        float ta;
        vec3 c;
        if (seen >= 0) {
            cos_delta = min(cos_delta, dot(triangle_field(cand[seen].y, seen_c), N0));
            if (frame.counts.z > 0u) {
                reach = max(reach, length(to_view * (nearest * candidate_ray(seen, off) - P0)));
            }
        } else if (candidate_point(0, off, ta, c)) {
            cos_delta = min(cos_delta, dot(triangle_field(t, c), N0));
            if (frame.counts.z > 0u) {
                reach = max(reach, length(to_view * (ta * candidate_ray(0, off) - P0)));
            }
        }
    }
    vec3 Nv = normalize(mat3(o.normal_matrix) * N0);
    return adaptive_samples(shading_range(to_view * P0, Nv, cos_delta, reach, o),
                            push.tolerance, SAMPLES);
}


// The pixel's sample count from its n candidates (`mixed`: gather_candidates), o0 the first
// candidate's object record: candidate_samples at the first candidate's plane point under the
// centre (the most samples where the centre's ray misses that plane). The footprint is the
// disk on the screen, each sample a ray: no anisotropy clamp (the forward pipeline's bound on
// how far its Jacobian's and walk's plane points run at grazing views; a ray needs none,
// PARALLEL_RAY guards each).
int pixel_samples(int n, bool mixed, Object o0) {
    float t0;
    vec3 c0;
    bool centre_hit = candidate_point(0, vec2(0.0), t0, c0);
    vec3 P0 = t0 * cand_d0[0];
    return candidate_samples(n, mixed || !centre_hit, c0, P0, o0);
}

// What one footprint sample sees: the candidate it hit (-1: none yet) and that hit's
// triangle, ray parameter (`nearest`), point X (eye-relative object space) and coordinates c;
// and `starts`, the candidates (as bits) a walk may start from.
struct SampleSeen {
    int hit;
    uint tri;
    float nearest;
    vec3 X;
    vec3 c;
    uint starts;
};

// Sample `off` (screen offset from the pixel centre) against the pixel's n candidates: the
// nearest candidate whose triangle the ray meets inside (its triangle and point filled in by
// direct_hit_point), and the candidates the sample lies outside of whose plane the ray meets
// in front of that hit (by more than FRONT_GAP of its depth; anywhere where there is none),
// from which it walks (sample_walks). It reads the candidates' planes alone (cand_N, cand_G1,
// cand_G2).
SampleSeen sample_direct(int n, vec2 off) {
    SampleSeen s;
    s.nearest = 1e30;
    s.hit = -1;
    s.tri = 0u;
    s.X = vec3(0.0);
    s.c = vec3(0.0);
    uint outside = 0u;
    float plane_t[MAX_CANDIDATES];
    for (int i = 0; i < n; ++i) {
        float t;
        vec3 c;
        bool meets = candidate_point(i, off, t, c);
        bool inside = inside_robust(c, push.bary_eps);
        if (meets && inside && t < s.nearest) {
            s.nearest = t;
            s.hit = i;
            s.c = c;
        }
        outside |= meets && !inside ? 1u << i : 0u;
        plane_t[i] = t;
    }
    uint starts = 0u;
    for (int i = 0; i < n; ++i) {
        starts |= plane_t[i] < s.nearest * (1.0 - FRONT_GAP) ? 1u << i : 0u;
    }
    s.starts = starts & outside;
    return s;
}

// The triangle and point of sample `off`'s direct hit (sample_direct), where it has one: kept
// apart so that the wavefront passes read the hit candidate's rays and ids alone.
void direct_hit_point(inout SampleSeen s, vec2 off) {
    if (s.hit >= 0) {
        s.tri = cand[s.hit].y;
        s.X = s.nearest * candidate_ray(s.hit, off);
    }
}

// The walks of sample `off` from the candidates s.starts names, in candidate order: a walk
// that ends inside a triangle nearer than the best so far is the new best; one that ends any
// other way finds nothing. Returns the walks run; `walked`: a walk found the surface the
// sample sees. The loop runs over the set bits only: its trip count is the most walks of a
// lane, not the most candidates (on a SIMD machine every lane waits for the longest).
uint sample_walks(inout SampleSeen s, vec2 off, out bool walked) {
    uint walks = 0u;
    walked = false;
    uint starts = s.starts;
    while (starts != 0u) {
        int i = findLSB(starts);
        starts &= starts - 1u;
        float t;
        vec3 c;
        candidate_point(i, off, t, c);
        if (!(t < s.nearest * (1.0 - FRONT_GAP))) {
            continue; // a walk before found a surface in front of this one's plane
        }
        vec3 d = candidate_ray(i, off);
        vec3 X = t * d;
        uint tri = cand[i].y;
        float facing = cand_N[i].x + dot(cand_N[i].yz, off) < 0.0 ? -1.0 : 1.0;
        // A walk that would step into the triangle already hit ends there no nearer: it
        // stops at its edge (the same outcome, fewer steps).
        uint stop = s.hit < 0 ? NO_NEIGHBOUR : s.tri;
        int end = walk_mesh_until(tri, c, X, d, facing, cand_eye[i], push.bary_eps,
                                  MAX_WALK, stop);
        walks += 1u;
        float depth = dot(X, d) / dot(d, d);
        if (end != WALK_INSIDE || !(depth < s.nearest)) {
            continue;
        }
        s.nearest = depth;
        s.hit = i;
        s.tri = tri;
        s.X = X;
        s.c = c;
        walked = true;
    }
    return walks;
}

// The radiance of sample `off` (one of k) that hit (s.hit >= 0), with o the record of its
// candidate's object: (1) on its triangle's field (2) and its object's material, the albedo
// on that triangle over the sample's share of the footprint (footprint_shading.glsl,
// textured_at).
vec3 shade_seen(SampleSeen s, vec2 off, int k, Object o) {
    o = textured_at(o, s.tri, s.X, s.c, candidate_ray(s.hit, off), cand_dx[s.hit],
                    cand_dy[s.hit], footprint_share(k), false);
    vec3 Nv = normalize(mat3(o.normal_matrix) * triangle_field(s.tri, s.c));
    return shade(mat3(o.model_view) * s.X, Nv, o);
}

#endif
