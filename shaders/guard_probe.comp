#version 450
// The guard probe: the shaders' guarded functions evaluated on the GPU at their extremes, for
// the guard tests (tests/guards.rs, `make stability`). The functions are the ones the
// renderer's pipelines use, from the same include files; compiled with NO_GUARD_<NAME>, a
// guard is left out, and the tests show that their check then fails.
//
// Each invocation runs one call: 8 vec4 of arguments (a[0].x = the function's id below),
// 4 vec4 of raw results.
#include "include/normal_field.glsl"
#include "include/shading.glsl"
#include "include/barycentric.glsl"
#include "include/footprint.glsl"

layout(local_size_x = 64) in;

// Bindings 0 and 1 are the frame set's, declared by the includes and unused here.
layout(set = 0, binding = 2, std430) readonly buffer Calls {
    vec4 calls[];
};
layout(set = 0, binding = 3, std430) writeonly buffer Results {
    vec4 results[];
};

const uint MIDPOINT = 0u;     // midpoint_normal(a1, a2, a3)                       -> r0.xyz
const uint UNIT = 1u;         // unit_normal(a1, a2)                               -> r0.xyz
const uint FACE = 2u;         // face_normal(a1, a2, a3, a4, a5)                   -> r0.xyz
const uint SPECULAR = 3u;     // blinn_phong_specular(a1, a2, a3, a4.x)            -> r0.x
const uint SPECAA = 4u;       // specaa_shininess(a1.x, a1.y, a1.z, a1.w)          -> r0.x
const uint PAPER = 5u;        // paper_coordinate(a1, a2, a3, a4.x)                -> r0.x
const uint BACKPROJECT = 6u;  // backproject_ray(a1, a2, a3) -> r0 = (P, hit); r1.xyz =
                              // signed_barycentric(P, a2, a4, a5, (a4 - a2) x (a5 - a2))
const uint JACOBIAN = 7u;     // dP = plane_jacobian_ray(a1, a2, a3, a4.x, a5) -> r0.xyz, r1.xyz;
                              // r2.xyz = Gram (a, b, c) of dP; r3.xyz = anisotropy_clamp(dP, a4.y)
const uint CLAMP = 8u;        // anisotropy_clamp(mat2x3(a1, a2), a3.x)            -> r0.xyz
const uint CENTRE = 9u;       // c0 = centre_point(a1, a2, a3, a4, (a3 - a2) x (a4 - a2), a5, a6)
                              // -> r0.xyz = c0, r1.xyz = P0
const uint LIGHT_AT = 10u;    // light_at(Light((a1, 1), (1, 1, 1, a2.x), 0), a3, L, Il)
                              // -> r0 = (L, lit), r1.xyz = Il

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= uint(calls.length()) / 8u) {
        return;
    }
    vec4 a[8];
    for (uint k = 0u; k < 8u; ++k) {
        a[k] = calls[8u * i + k];
    }
    vec4 r[4] = vec4[4](vec4(0.0), vec4(0.0), vec4(0.0), vec4(0.0));
    uint f = uint(a[0].x);
    if (f == MIDPOINT) {
        r[0].xyz = midpoint_normal(a[1].xyz, a[2].xyz, a[3].xyz);
    } else if (f == UNIT) {
        r[0].xyz = unit_normal(a[1].xyz, a[2].xyz);
    } else if (f == FACE) {
        r[0].xyz = face_normal(a[1].xyz, a[2].xyz, a[3].xyz, a[4].xyz, a[5].xyz);
    } else if (f == SPECULAR) {
        r[0].x = blinn_phong_specular(a[1].xyz, a[2].xyz, a[3].xyz, a[4].x);
    } else if (f == SPECAA) {
        r[0].x = specaa_shininess(a[1].x, a[1].y, a[1].z, a[1].w);
    } else if (f == PAPER) {
        r[0].x = paper_coordinate(a[1].xyz, a[2].xyz, a[3].xyz, a[4].x);
    } else if (f == BACKPROJECT) {
        vec3 P;
        bool hit = backproject_ray(a[1].xyz, a[2].xyz, a[3].xyz, P);
        r[0] = vec4(P, hit ? 1.0 : 0.0);
        vec3 A = a[2].xyz, B = a[4].xyz, C = a[5].xyz;
        r[1].xyz = signed_barycentric(P, A, B, C, cross(B - A, C - A));
    } else if (f == JACOBIAN) {
        mat2x3 dP = plane_jacobian_ray(a[1].xyz, a[2].xyz, a[3].xyz, a[4].x, a[5].xyz);
        r[0].xyz = dP[0];
        r[1].xyz = dP[1];
        r[2].xyz = vec3(dot(dP[0], dP[0]), dot(dP[0], dP[1]), dot(dP[1], dP[1]));
        r[3].xyz = anisotropy_clamp(dP, a[4].y);
    } else if (f == CLAMP) {
        r[0].xyz = anisotropy_clamp(mat2x3(a[1].xyz, a[2].xyz), a[3].x);
    } else if (f == CENTRE) {
        vec3 A = a[2].xyz, B = a[3].xyz, C = a[4].xyz;
        vec3 P0;
        // The record's gradients and plane flag, as triangle_setup.comp computes them.
        vec3 g1, g2;
        float n2 = plane_gradients(A, B, C, g1, g2);
        r[0].xyz = centre_point(a[1].xyz, A, g1, g2, n2 > 1e-36, a[5].xyz, a[6].xyz, P0);
        r[1].xyz = P0;
    } else if (f == LIGHT_AT) {
        Light l = Light(vec4(a[1].xyz, 1.0), vec4(1.0, 1.0, 1.0, a[2].x), vec4(0.0));
        vec3 L, Il;
        bool lit = light_at(l, a[3].xyz, L, Il);
        r[0] = vec4(L, lit ? 1.0 : 0.0);
        r[1].xyz = Il;
    }
    for (uint k = 0u; k < 4u; ++k) {
        results[4u * i + k] = r[k];
    }
}
