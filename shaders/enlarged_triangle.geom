#version 450
// Geometry stage of the footprint pipeline (`--stage geometry`, the default): emits the
// original triangle (rasterising the 7x enlarged one would overdraw its neighbours) carrying,
// as flat per-vertex attributes, the enlarged triangle A'B'C' of formula (4) and its adjusted
// normals of formula (5), plus the triangle's index, by which the fragment stage fetches the
// rest of its record (include/triangle_data.glsl): 19 components per vertex (no position:
// the fragment stage takes the rasteriser's from gl_FragCoord). Where the fragment stage does
// not read the enlarged triangle (ENLARGED = 0: K = 1 with the hybrid or clip policy, walking
// without the enlarged fallback) it is neither fetched nor emitted, nor declared
// (LEAN_INTERFACE, defined with ENLARGED = 0 here and in anisotropic.frag: llvmpipe sizes its
// vertices by the declared outputs): 1 component. The record is computed once per GPU scene
// (triangle_setup.comp). With INSTANCED the instance's index passes through, flat.
#include "include/frame.glsl"
#include "include/triangle_data.glsl"

layout(constant_id = 0) const int ENLARGED = 1; // 1 = emit A'B'C' and its normals

layout(triangles) in;
layout(triangle_strip, max_vertices = 3) out;

#ifdef INSTANCED
layout(location = INSTANCE_LOCATION) flat in uint v_instance[];
layout(location = INSTANCE_LOCATION) flat out uint g_instance;
#endif
layout(location = 1) flat out uint g_triangle; // index of the triangle's record
#ifndef LEAN_INTERFACE
layout(location = 2) flat out vec3 g_Pe[3];  // A', B', C'              (4), object space
layout(location = 5) flat out vec3 g_Ne[3];  // N_A', N_B', N_C'        (5), object space
#endif

void main() {
    uint index = push.first_triangle + uint(gl_PrimitiveIDIn);
    vec3 Pe[3], Ne[3];
    if (ENLARGED == 1) {
        Pe = vec3[3](tri_pe(index, 0), tri_pe(index, 1), tri_pe(index, 2));
        Ne = vec3[3](tri_ne(index, 0), tri_ne(index, 1), tri_ne(index, 2));
    }
    for (int i = 0; i < 3; ++i) {
        gl_Position = gl_in[i].gl_Position;
        g_triangle = index;
#ifdef INSTANCED
        g_instance = v_instance[i];
#endif
#ifndef LEAN_INTERFACE
        if (ENLARGED == 1) {
            g_Pe = Pe;
            g_Ne = Ne;
        }
#endif
        EmitVertex();
    }
    EndPrimitive();
}
