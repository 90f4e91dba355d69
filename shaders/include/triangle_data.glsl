// The per-triangle record of the footprint pipeline, in object space, computed once per GPU
// scene by triangle_setup.comp (formulas (2), (4), (5), the face normal, and the neighbours
// welded by position on the CPU), and read by the geometry stage or, with no geometry stage,
// by the fragment stage. Mirrors engine/src/render/interface.rs (GpuTriangle).
//
// The compute pass writes it as a storage buffer of `Triangle`; the drawing stages read it as
// a uniform texel buffer of RGBA32_UINT texels, TRIANGLE_TEXELS per triangle, through the
// accessors below (the bits as written: uintBitsToFloat is exact; A, the gradients and the
// face normal are three fetches). On llvmpipe a storage-buffer load with an index that varies
// per lane runs lane by lane with a branch and a bounds check per component; a texel fetch is
// one gather per component.
#ifndef TRIANGLE_DATA_GLSL
#define TRIANGLE_DATA_GLSL

struct Triangle {
    vec4 a;     // A; w: the face normal's x
    vec4 g[2];  // the gradients of c1 and c2 (barycentric coordinates of X on the plane:
                // c1 = g1.(X - A), c2 = g2.(X - A), c0 = 1 - c1 - c2); w: the face's y, z
    vec4 n[3];  // unit vertex normals N_A, N_B, N_C; n[0].w = 1 where the triangle has a
                // plane in f32 (|n|^2 > 1e-36, ZERO_AREA's threshold), else 0
    vec4 m[3];  // midpoint normals of (2): N_AB, N_BC, N_CA
    vec4 pe[3]; // the enlarged triangle A', B', C' of (4)
    vec4 ne[3]; // its adjusted normals N_A', N_B', N_C' of (5)
    vec4 me[3]; // their midpoint normals N_A'B', N_B'C', N_C'A' ((2) on A'B'C')
    vec4 bc[2]; // B, C
    uvec4 adj;  // the neighbours across the edges opposite A, B, C (NO_NEIGHBOUR: none);
                // w = 1 where a walk cannot use the triangle's coordinates (WALK_DEGENERATE)
};

// No triangle across an edge (engine/src/method/walk.rs, NONE).
const uint NO_NEIGHBOUR = 0xffffffffu;

#ifndef TRIANGLE_DATA_OUTPUT
// Texels per record and each field's first texel (the order of `Triangle`).
const int TRIANGLE_TEXELS = 21;
const int TEXEL_A = 0, TEXEL_G = 1, TEXEL_N = 3, TEXEL_M = 6, TEXEL_PE = 9, TEXEL_NE = 12,
          TEXEL_ME = 15, TEXEL_BC = 18, TEXEL_ADJ = 20;

layout(set = 1, binding = 0) uniform usamplerBuffer triangle_records;

vec4 record_vec4(uint t, int texel) {
    return uintBitsToFloat(texelFetch(triangle_records, int(t) * TRIANGLE_TEXELS + texel));
}
vec3 record_vec3(uint t, int texel) {
    return record_vec4(t, texel).xyz;
}
vec3 tri_a(uint t) { return record_vec3(t, TEXEL_A); }
// The corners A, B, C (B and C are read only by the paper's side-length coordinates).
vec3 tri_p(uint t, int i) { return i == 0 ? tri_a(t) : record_vec3(t, TEXEL_BC + i - 1); }
vec3 tri_g(uint t, int i) { return record_vec3(t, TEXEL_G + i); }
vec3 tri_n(uint t, int i) { return record_vec3(t, TEXEL_N + i); }
vec3 tri_m(uint t, int i) { return record_vec3(t, TEXEL_M + i); }
vec3 tri_pe(uint t, int i) { return record_vec3(t, TEXEL_PE + i); }
vec3 tri_ne(uint t, int i) { return record_vec3(t, TEXEL_NE + i); }
vec3 tri_me(uint t, int i) { return record_vec3(t, TEXEL_ME + i); }
// The unit face normal (on the side of the vertex normals), from the w's of A's and the
// gradients' texels: the same fetches as tri_a's and tri_g's.
vec3 tri_face(uint t) {
    return vec3(record_vec4(t, TEXEL_A).w, record_vec4(t, TEXEL_G).w,
                record_vec4(t, TEXEL_G + 1).w);
}
// Whether the triangle has a plane in f32 (n[0].w).
bool tri_planar(uint t) { return record_vec4(t, TEXEL_N).w > 0.5; }
uvec4 tri_adj4(uint t) {
    return texelFetch(triangle_records, int(t) * TRIANGLE_TEXELS + TEXEL_ADJ);
}
uvec3 tri_adj(uint t) { return tri_adj4(t).xyz; }
#endif

#endif
