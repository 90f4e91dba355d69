#version 450
// The deferred pipeline's shading pass (`--pipeline deferred`): one invocation per pixel over
// 8 x 8 tiles, shading the surface the visibility pass found under the pixel centre
// (visibility.frag: its object record, triangle and depth) with the forward fragment stage's
// own footprint shading (include/footprint_shading.glsl, compiled with DEFERRED: no coverage
// mask, the enlarged triangle from the record), so with the centre's triangle as the only
// candidate it gives the forward image wherever the centre is covered. A pixel whose centre
// sees no surface is background (radiance 0, alpha 0). Every pixel runs once, whatever the
// triangles' sizes: the forward stage's lanes that small triangles leave empty are gone.
// With `--edge walk` and K > 1 each sample finds the surface its own ray sees among the
// candidates around the pixel (candidate_walk below), silhouettes and occlusion included.
#define DEFERRED
#define INSTANCED
#include "include/frame.glsl"
#include "include/footprint_shading.glsl"

layout(local_size_x = 8, local_size_y = 8) in;

layout(set = 2, binding = 0, rgba32ui) uniform readonly uimage2D visibility;
layout(set = 2, binding = 1, rgba32f) uniform writeonly image2D radiance_out;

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
const int MAX_CANDIDATES = 9;
// A sample inside a candidate still walks from the candidates whose planes its ray meets in
// front of that hit by more than this fraction of the depth: a surface in front that no
// pixel centre saw (a thin rim, an ear edge-on) is reached by walking from a candidate
// beside it. Below it (a curved surface's neighbouring tangent planes lie just in front of
// the hit) no walk. Chosen by measurement (BENCHMARKS.md, "Deferred shading"); the twin's
// FRONT_GAP (engine/src/eval/deferred.rs).
const float FRONT_GAP = 3e-4;
// Each candidate: (object record, triangle), its plane (A, the face normal and the gradients
// of plane_barycentric, eye-relative in its object's space), and the ray through screen
// offset `off` from the pixel centre in that space, affine in off: d = d0 + off.x dx + off.y dy.
uvec2 cand[MAX_CANDIDATES];
vec3 cand_A[MAX_CANDIDATES], cand_face[MAX_CANDIDATES], cand_g1[MAX_CANDIDATES],
     cand_g2[MAX_CANDIDATES];
vec3 cand_d0[MAX_CANDIDATES], cand_dx[MAX_CANDIDATES], cand_dy[MAX_CANDIDATES];
vec3 cand_eye[MAX_CANDIDATES];

// The candidates of pixel p (the centre's first, then its 8 neighbours'), and their count;
// `mixed`: a centre of the 3 x 3 saw the background, or the candidates hold two objects, or
// a neighbour's depth is off the centre's plane (another surface of the object in front or
// behind).
int gather_candidates(ivec2 p, out bool mixed) {
    int n = 0;
    mixed = false;
    ivec2 size = imageSize(visibility);
    vec3 dv0 = screen_ray(vec2(p) + 0.5);
    vec3 ex = vec3(2.0 * frame.screen.z / frame.screen.x, 0.0, 0.0);
    vec3 ey = vec3(0.0, -2.0 * frame.screen.w / frame.screen.y, 0.0);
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
            // is not where the first candidate's plane puts its centre (2% of the depth; a
            // pixel's step along a smooth surface is far less, except edge-on).
            // (The view depth, -z, of the neighbour's fragment: rasterised_position's z.)
            float depth = frame.proj[3][2] / (uintBitsToFloat(seen.z) + frame.proj[2][2]);
            vec3 d = cand_d0[0] + float(q.x - p.x) * cand_dx[0] + float(q.y - p.y) * cand_dy[0];
            vec3 X;
            mixed = !backproject_ray(d, cand_A[0], cand_face[0], X)
                || abs(dot(X, d) / dot(d, d) - depth) > 0.02 * depth;
        }
        bool known = false;
        for (int i = 0; i < n; ++i) {
            known = known || cand[i] == c;
        }
        if (!known) {
            Object o = instance_record(c.x);
            mat3 to_object = mat3(o.view_to_object);
            cand[n] = c;
            cand_eye[n] = o.view_to_object[3].xyz;
            cand_A[n] = tri_a(c.y) - cand_eye[n];
            cand_face[n] = tri_face(c.y);
            cand_g1[n] = tri_g(c.y, 0);
            cand_g2[n] = tri_g(c.y, 1);
            cand_d0[n] = to_object * dv0;
            cand_dx[n] = to_object * ex;
            cand_dy[n] = to_object * ey;
            n += 1;
        }
    }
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
// than one surface or the background (`mixed`, gather_candidates), else the forward estimate from the first candidate's data (the field's
// turn over the footprint's axis ends, the lobes' range over that cone: include/adaptive.glsl)
// at its plane point P0.
int candidate_samples(bool mixed, vec2 s0, vec3 P0, Object o) {
    if (ADAPTIVE == 0 || mixed) {
        return SAMPLES;
    }
    uint t = cand[0].y;
    vec3 N0 = triangle_field(t, plane_barycentric(P0, cand_A[0], cand_g1[0], cand_g2[0]));
    float cos_delta = 1.0;
    for (int j = 0; j < 4; ++j) {
        vec2 axis = j < 2 ? vec2(j == 0 ? 1.0 : -1.0, 0.0) : vec2(0.0, j == 2 ? 1.0 : -1.0);
        vec2 off = push.radius * axis;
        vec3 d = cand_d0[0] + off.x * cand_dx[0] + off.y * cand_dy[0], X;
        if (backproject_ray(d, cand_A[0], cand_face[0], X)) {
            vec3 c = plane_barycentric(X, cand_A[0], cand_g1[0], cand_g2[0]);
            cos_delta = min(cos_delta, dot(triangle_field(t, c), N0));
        }
    }
    vec3 Nv = normalize(mat3(o.normal_matrix) * N0);
    return adaptive_samples(shading_range(mat3(o.model_view) * P0, Nv, cos_delta, o),
                            push.tolerance, SAMPLES);
}

// Pixel p's radiance and coverage from `n` candidates (`mixed`: see candidate_samples) with
// K footprint samples (written to `k_taken`).
vec4 candidate_walk(ivec2 p, int n, bool mixed, out int k_taken) {
    vec2 s0 = vec2(p) + 0.5;
    // The footprint is the disk on the screen, each sample a ray: no anisotropy clamp (the
    // forward pipeline's bound on how far its Jacobian's and walk's plane points run at
    // grazing views; a ray needs none, PARALLEL_RAY guards each).
    vec3 P0;
    bool centre_hit = backproject_ray(cand_d0[0], cand_A[0], cand_face[0], P0);
    float rotation = PATTERN == 1 ? pixel_rotation(uvec2(s0)) : 0.0;
    // The first candidate's object, which most samples see (15 texel fetches saved a sample).
    Object o0 = instance_record(cand[0].x);
    int k = candidate_samples(mixed || !centre_hit, s0, P0, o0);
    k_taken = k;
    vec3 sum = vec3(0.0);
    int hits = 0;
    for (int j = 0; j < k; ++j) {
        vec2 off = push.radius * disk_sample(j, k, rotation);
        // The nearest candidate whose triangle the ray meets inside.
        float nearest = 1e30;
        int hit = -1;
        uint hit_tri = 0u;
        vec3 hit_X = vec3(0.0), hit_c = vec3(0.0);
        for (int i = 0; i < n; ++i) {
            vec3 d = cand_d0[i] + off.x * cand_dx[i] + off.y * cand_dy[i];
            vec3 X;
            if (!backproject_ray(d, cand_A[i], cand_face[i], X)) {
                continue;
            }
            vec3 c = plane_barycentric(X, cand_A[i], cand_g1[i], cand_g2[i]);
            float depth = dot(X, d) / dot(d, d);
            if (inside_robust(c, push.bary_eps) && depth < nearest) {
                nearest = depth;
                hit = i;
                hit_tri = cand[i].y;
                hit_X = X;
                hit_c = c;
            }
        }
        // Then a walk from every candidate the sample lies outside of whose plane the ray
        // meets in front of that hit (by more than FRONT_GAP of its depth; anywhere where
        // there is none): a walk that ends inside a triangle nearer than the best so far is
        // the new best; one that ends any other way finds nothing. No hit: the background.
        for (int i = 0; i < n; ++i) {
            vec3 d = cand_d0[i] + off.x * cand_dx[i] + off.y * cand_dy[i];
            vec3 X;
            if (!backproject_ray(d, cand_A[i], cand_face[i], X)) {
                continue;
            }
            vec3 c = plane_barycentric(X, cand_A[i], cand_g1[i], cand_g2[i]);
            float depth = dot(X, d) / dot(d, d);
            if (inside_robust(c, push.bary_eps) || !(depth < nearest * (1.0 - FRONT_GAP))) {
                continue;
            }
            uint t = cand[i].y;
            float facing = dot(cand_face[i], d) < 0.0 ? -1.0 : 1.0;
            int end = walk_mesh(t, c, X, d, facing, cand_eye[i], push.bary_eps, MAX_WALK);
            depth = dot(X, d) / dot(d, d);
            if (end != WALK_INSIDE || !(depth < nearest)) {
                continue;
            }
            nearest = depth;
            hit = i;
            hit_tri = t;
            hit_X = X;
            hit_c = c;
        }
        if (hit < 0) {
            continue; // the background
        }
        Object o = cand[hit].x == cand[0].x ? o0 : instance_record(cand[hit].x);
        vec3 Nv = normalize(mat3(o.normal_matrix) * triangle_field(hit_tri, hit_c));
        sum += shade(mat3(o.model_view) * hit_X, Nv, o);
        hits += 1;
    }
    return vec4(sum / float(k), float(hits) / float(k));
}

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(p, imageSize(visibility)))) {
        return;
    }
    uvec4 seen = imageLoad(visibility, p);
    vec4 result = vec4(0.0);
    if (EDGE == 3 && SAMPLES > 1) {
        bool mixed;
        int n = gather_candidates(p, mixed);
        if (n > 0) {
            int k;
            result = candidate_walk(p, n, mixed, k);
#ifdef K_MAP
            result = vec4(float(k), 0.0, 0.0, 1.0);
#endif
        }
    } else if (seen.x != 0u) {
        Object o = instance_record(seen.x - 1u);
        // The fragment as the rasteriser gave it to the forward stage: the pixel centre and
        // the depth interpolated there.
        vec4 frag = vec4(vec2(p) + 0.5, uintBitsToFloat(seen.z), 1.0);
        int k;
        result = vec4(footprint_radiance(frag, seen.y, o, k), 1.0);
#ifdef K_MAP
        result = vec4(float(k), 0.0, 0.0, 1.0);
#endif
    }
    imageStore(radiance_out, p, result);
}
