#version 450
// Object -> view space. For Gouraud (constant_id 0 = 1) the colour is shaded here, per vertex.
#include "include/shading.glsl"

layout(constant_id = 0) const uint GOURAUD = 0;

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;

layout(location = 0) out vec3 v_position; // view space
layout(location = 1) out vec3 v_normal;   // view space, unit
layout(location = 2) out vec3 v_color;    // Gouraud only

void main() {
    Object o = draw_object;
    vec4 p = o.model_view * vec4(in_position, 1.0);
    v_position = p.xyz;
    v_normal = normalize(mat3(o.normal_matrix) * in_normal);
    v_color = GOURAUD == 1u ? shade(p.xyz, v_normal, o) : vec3(0.0);
    gl_Position = frame.proj * p;
}
