// The per-triangle record of the footprint pipeline, in object space, computed once per GPU
// scene by triangle_setup.comp (formulas (2), (4), (5), the face normal, and the neighbours
// welded by position on the CPU), and read by the geometry stage or, with no geometry stage,
// by the fragment stage. Mirrors
// engine/src/render/interface.rs (GpuTriangle).
#ifndef TRIANGLE_DATA_GLSL
#define TRIANGLE_DATA_GLSL

struct Triangle {
    vec4 p[3];  // A, B, C
    vec4 n[3];  // unit vertex normals N_A, N_B, N_C
    vec4 m[3];  // midpoint normals of (2): N_AB, N_BC, N_CA
    vec4 pe[3]; // the enlarged triangle A', B', C' of (4)
    vec4 ne[3]; // its adjusted normals N_A', N_B', N_C' of (5)
    vec4 me[3]; // their midpoint normals N_A'B', N_B'C', N_C'A' ((2) on A'B'C')
    vec4 face;  // unit face normal, on the side of the vertex normals
    uvec4 adj;  // the neighbours across the edges opposite A, B, C (NO_NEIGHBOUR: none), 0
};

// No triangle across an edge (engine/src/method/walk.rs, NONE).
const uint NO_NEIGHBOUR = 0xffffffffu;

#ifndef TRIANGLE_DATA_OUTPUT
layout(set = 1, binding = 0, std430) readonly buffer Triangles {
    Triangle triangles[];
};
#endif

#endif
