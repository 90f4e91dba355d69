#version 450
// Anisotropic Phong shading (METHOD.md, "The per-pixel algorithm"): K samples in the pixel's
// footprint ellipse on the triangle's plane, those failing the inside test (3) dropped, each
// survivor shaded with (1) using the normal field (2), averaged. With K = 1 and the centre
// pattern this is Phong shading with the chosen normal field, and with SPECAA = 1 (K = 1 only)
// geometric specular antialiasing on that field (shade_specaa in include/shading.glsl).
#include "include/shading.glsl"
#include "include/specaa.glsl"
#include "include/normal_field.glsl"
#include "include/barycentric.glsl"
#include "include/footprint.glsl"
#include "include/sample_pattern.glsl"

layout(constant_id = 0) const int SAMPLES = 1;   // K, 1..64
layout(constant_id = 1) const int NORMALS = 1;   // 0 = linear, 1 = quadratic (2)
layout(constant_id = 2) const int EDGE = 0;      // 0 = clip, 1 = enlarged, 2 = hybrid
layout(constant_id = 3) const int FOOTPRINT = 0; // 0 = jacobian, 1 = exact
layout(constant_id = 4) const int PATTERN = 0;   // 0 = spiral, 1 = rotated (per pixel)
layout(constant_id = 5) const int BARY = 0;      // 0 = robust (signed), 1 = paper (side lengths)
layout(constant_id = 6) const int SPECAA = 0;    // 1 = specaa on the centre (needs K = 1)

layout(location = 0) in vec3 g_bary;
layout(location = 2) flat in vec3 g_P[3];
layout(location = 5) flat in vec3 g_N[3];
layout(location = 8) flat in vec3 g_M[3];
layout(location = 11) flat in vec3 g_Pe[3];
layout(location = 14) flat in vec3 g_Ne[3];
layout(location = 17) flat in vec3 g_Me[3];
layout(location = 20) flat in vec3 g_face;

layout(location = 0) out vec4 out_radiance;

vec3 field_original(vec3 c) {
    return NORMALS == 1 ? quadratic_normal(c, g_N[0], g_N[1], g_N[2], g_M[0], g_M[1], g_M[2])
                        : linear_normal(c, g_N[0], g_N[1], g_N[2]);
}

vec3 field_enlarged(vec3 c) {
    return NORMALS == 1 ? quadratic_normal(c, g_Ne[0], g_Ne[1], g_Ne[2], g_Me[0], g_Me[1], g_Me[2])
                        : linear_normal(c, g_Ne[0], g_Ne[1], g_Ne[2]);
}

bool inside(vec3 c) {
    return BARY == 0 ? inside_robust(c, push.bary_eps) : inside_paper(c, push.bary_eps);
}

// The edge policy: the inside test (3) and the normal at plane point P, whose signed
// coordinates over ABC are c. False: the sample is rejected.
bool normal_at(vec3 P, vec3 c, vec3 n, out vec3 N) {
    N = g_face;
    if (EDGE != 1) {
        vec3 ca = BARY == 0 ? c : paper_barycentric(P, g_P[0], g_P[1], g_P[2], n);
        bool in_abc = inside(ca);
        if (in_abc || EDGE == 0) {
            N = field_original(ca);
            return in_abc;
        }
    }
    vec3 ce = BARY == 0 ? to_enlarged(c) : paper_barycentric(P, g_Pe[0], g_Pe[1], g_Pe[2], 7.0 * n);
    N = field_enlarged(ce);
    return inside(ce);
}

void main() {
    Object o = objects[push.object];
    vec3 A = g_P[0], B = g_P[1], C = g_P[2];
    vec3 n = cross(B - A, C - A);
    vec2 s0 = gl_FragCoord.xy;
    vec3 d0 = screen_ray(s0);
    vec3 P0;
    vec3 c0 = centre_point(d0, A, B, C, n, g_face, g_bary, P0);

    mat2x3 dP = mat2x3(0.0);
    mat2x3 dc = mat2x3(0.0);
    vec3 clamp_sv = vec3(1.0, 1.0, 0.0);
    if (SAMPLES > 1) {
        dP = plane_jacobian(d0, P0, g_face);
        clamp_sv = anisotropy_clamp(dP, push.max_anisotropy);
        if (FOOTPRINT == 0) {
            dc = barycentric_jacobian(dP, A, B, C, n);
        }
    }
    float rotation = PATTERN == 1 ? pixel_rotation(uvec2(s0)) : 0.0;

    vec3 sum = vec3(0.0);
    int count = 0;
    // K = 1 is the pixel centre, inside the triangle by rasterisation: no test (it would only
    // flip on rounding), straight to the centre's shading below.
    for (int i = 0; i < (SAMPLES == 1 ? 0 : SAMPLES); ++i) {
        vec2 off = clamp_offset(push.radius * disk_sample(i, SAMPLES, rotation), clamp_sv);
        vec3 P, c;
        if (FOOTPRINT == 0) {
            P = P0 + dP * off;
            c = c0 + dc * off;
        } else {
            if (!backproject(s0 + off, A, g_face, P)) {
                continue;
            }
            c = signed_barycentric(P, A, B, C, n);
        }
        vec3 N;
        if (!normal_at(P, c, n, N)) {
            continue;
        }
        sum += shade(P, unit_normal(N, g_face), o);
        count += 1;
    }
#ifndef NO_GUARD_EMPTY_FOOTPRINT
    // Guard (EMPTY_FOOTPRINT): no sample survived (a sliver, a grazing footprint) and the
    // average would be 0/0; as for K = 1, the pixel centre is shaded with the policy's field,
    // without the test.
    if (count == 0 && SPECAA == 0) {
#else
    if (SAMPLES == 1 && SPECAA == 0) {
#endif
        vec3 N = EDGE == 1 ? field_enlarged(to_enlarged(c0)) : field_original(c0);
        sum = shade(P0, unit_normal(N, g_face), o);
        count = 1;
    }
    if (SPECAA == 1) {
        // Outside any branch (the derivatives need the quad's helpers): the centre's field.
        vec3 N = EDGE == 1 ? field_enlarged(to_enlarged(c0)) : field_original(c0);
        sum = shade_specaa(P0, unit_normal(N, g_face), o);
        count = 1;
    }
    out_radiance = vec4(sum / float(count), 1.0);
}
