#version 450
// Geometry stage of the footprint pipeline (`--stage geometry`, the default): emits the
// original triangle (rasterising the 7x enlarged one would overdraw its neighbours) carrying,
// as flat per-vertex attributes, the enlarged triangle A'B'C' of formula (4) and its adjusted
// normals of formula (5), plus the triangle's index, by which the fragment stage fetches the
// rest of its record (include/triangle_data.glsl), and the interpolated view-space position:
// 22 components per vertex. The record is computed once per GPU scene (triangle_setup.comp).
#include "include/frame.glsl"
#include "include/triangle_data.glsl"

layout(triangles) in;
layout(triangle_strip, max_vertices = 3) out;

layout(location = 0) in vec3 v_position[];

layout(location = 0) out vec3 g_position;    // view space (interpolated)
layout(location = 1) flat out uint g_triangle; // index of the triangle's record
layout(location = 2) flat out vec3 g_Pe[3];  // A', B', C'              (4), object space
layout(location = 5) flat out vec3 g_Ne[3];  // N_A', N_B', N_C'        (5), object space

void main() {
    uint index = push.first_triangle + uint(gl_PrimitiveIDIn);
    Triangle t = triangles[index];
    for (int i = 0; i < 3; ++i) {
        gl_Position = gl_in[i].gl_Position;
        g_position = v_position[i];
        g_triangle = index;
        g_Pe = vec3[3](t.pe[0].xyz, t.pe[1].xyz, t.pe[2].xyz);
        g_Ne = vec3[3](t.ne[0].xyz, t.ne[1].xyz, t.ne[2].xyz);
        EmitVertex();
    }
    EndPrimitive();
}
