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

#ifdef RECORD_CHUNKS
// A scene whose records outgrow one texel buffer has them in RECORD_CHUNKS buffers (at most
// 16) of 2^RECORD_CHUNK_SHIFT triangles each (engine/src/render/gpu_scene.rs, RecordChunks),
// at bindings 0, 1, ...: the chunk is the index's high bits. The index varies per lane (walks
// cross into any chunk), and indexing an array of texel buffers per lane needs a
// descriptor-indexing feature that llvmpipe lacks, so each chunk is a binding of its own and
// a branch picks it. Without the define (one chunk) the shaders are as they were.
layout(set = 1, binding = 0) uniform usamplerBuffer triangle_records;
#if RECORD_CHUNKS > 1
layout(set = 1, binding = 1) uniform usamplerBuffer triangle_records_1;
#endif
#if RECORD_CHUNKS > 2
layout(set = 1, binding = 2) uniform usamplerBuffer triangle_records_2;
#endif
#if RECORD_CHUNKS > 3
layout(set = 1, binding = 3) uniform usamplerBuffer triangle_records_3;
#endif
#if RECORD_CHUNKS > 4
layout(set = 1, binding = 4) uniform usamplerBuffer triangle_records_4;
#endif
#if RECORD_CHUNKS > 5
layout(set = 1, binding = 5) uniform usamplerBuffer triangle_records_5;
#endif
#if RECORD_CHUNKS > 6
layout(set = 1, binding = 6) uniform usamplerBuffer triangle_records_6;
#endif
#if RECORD_CHUNKS > 7
layout(set = 1, binding = 7) uniform usamplerBuffer triangle_records_7;
#endif
#if RECORD_CHUNKS > 8
layout(set = 1, binding = 8) uniform usamplerBuffer triangle_records_8;
#endif
#if RECORD_CHUNKS > 9
layout(set = 1, binding = 9) uniform usamplerBuffer triangle_records_9;
#endif
#if RECORD_CHUNKS > 10
layout(set = 1, binding = 10) uniform usamplerBuffer triangle_records_10;
#endif
#if RECORD_CHUNKS > 11
layout(set = 1, binding = 11) uniform usamplerBuffer triangle_records_11;
#endif
#if RECORD_CHUNKS > 12
layout(set = 1, binding = 12) uniform usamplerBuffer triangle_records_12;
#endif
#if RECORD_CHUNKS > 13
layout(set = 1, binding = 13) uniform usamplerBuffer triangle_records_13;
#endif
#if RECORD_CHUNKS > 14
layout(set = 1, binding = 14) uniform usamplerBuffer triangle_records_14;
#endif
#if RECORD_CHUNKS > 15
layout(set = 1, binding = 15) uniform usamplerBuffer triangle_records_15;
#endif

uvec4 record_texel(uint t, int texel) {
    uint chunk = t >> RECORD_CHUNK_SHIFT;
    int i = int(t & ((1u << RECORD_CHUNK_SHIFT) - 1u)) * TRIANGLE_TEXELS + texel;
#if RECORD_CHUNKS > 1
    if (chunk == 1u) return texelFetch(triangle_records_1, i);
#endif
#if RECORD_CHUNKS > 2
    if (chunk == 2u) return texelFetch(triangle_records_2, i);
#endif
#if RECORD_CHUNKS > 3
    if (chunk == 3u) return texelFetch(triangle_records_3, i);
#endif
#if RECORD_CHUNKS > 4
    if (chunk == 4u) return texelFetch(triangle_records_4, i);
#endif
#if RECORD_CHUNKS > 5
    if (chunk == 5u) return texelFetch(triangle_records_5, i);
#endif
#if RECORD_CHUNKS > 6
    if (chunk == 6u) return texelFetch(triangle_records_6, i);
#endif
#if RECORD_CHUNKS > 7
    if (chunk == 7u) return texelFetch(triangle_records_7, i);
#endif
#if RECORD_CHUNKS > 8
    if (chunk == 8u) return texelFetch(triangle_records_8, i);
#endif
#if RECORD_CHUNKS > 9
    if (chunk == 9u) return texelFetch(triangle_records_9, i);
#endif
#if RECORD_CHUNKS > 10
    if (chunk == 10u) return texelFetch(triangle_records_10, i);
#endif
#if RECORD_CHUNKS > 11
    if (chunk == 11u) return texelFetch(triangle_records_11, i);
#endif
#if RECORD_CHUNKS > 12
    if (chunk == 12u) return texelFetch(triangle_records_12, i);
#endif
#if RECORD_CHUNKS > 13
    if (chunk == 13u) return texelFetch(triangle_records_13, i);
#endif
#if RECORD_CHUNKS > 14
    if (chunk == 14u) return texelFetch(triangle_records_14, i);
#endif
#if RECORD_CHUNKS > 15
    if (chunk == 15u) return texelFetch(triangle_records_15, i);
#endif
    return texelFetch(triangle_records, i);
}
#else
layout(set = 1, binding = 0) uniform usamplerBuffer triangle_records;

uvec4 record_texel(uint t, int texel) {
    return texelFetch(triangle_records, int(t) * TRIANGLE_TEXELS + texel);
}
#endif

vec4 record_vec4(uint t, int texel) {
    return uintBitsToFloat(record_texel(t, texel));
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
    return record_texel(t, TEXEL_ADJ);
}
uvec3 tri_adj(uint t) { return tri_adj4(t).xyz; }
#endif

#endif
