#version 450
// The paper's baselines without a geometry stage: Gouraud (interpolated colour) and Phong
// with linearly interpolated normals, shaded once at the pixel centre.
#include "include/shading.glsl"

layout(constant_id = 0) const uint MODE = 0; // 0 = Gouraud, 1 = Phong (linear normals)

layout(location = 0) in vec3 v_position;
layout(location = 1) in vec3 v_normal;
layout(location = 2) in vec3 v_color;

layout(location = 0) out vec4 out_radiance;

void main() {
    vec3 c;
    if (MODE == 0u) {
        c = v_color;
    } else {
        c = shade(v_position, normalize(v_normal), objects[push.object]);
    }
    out_radiance = vec4(c, 1.0);
}
