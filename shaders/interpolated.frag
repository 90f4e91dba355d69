#version 450
// The per-pixel baselines without a geometry stage, shaded once per pixel (or once per sample
// under MSAA with sample-rate shading, compiled with PER_SAMPLE):
//   MODE 0: Gouraud (the colour interpolated from the vertices);
//   MODE 1: Phong with linearly interpolated normals;
//   MODE 2: geometric specular antialiasing (Kaplanyan et al. 2016, Tokuyoshi & Kaplanyan
//           2019/2021): Phong whose Blinn-Phong lobe is widened by the normal's screen-space
//           variance, alpha'^2 = alpha^2 + min(sigma2 (|dN/dx|^2 + |dN/dy|^2), kappa), with
//           alpha^2 = 2 / (n + 2) and back n' = 2 / alpha'^2 - 2.
#include "include/shading.glsl"

layout(constant_id = 0) const uint MODE = 0;

#ifdef PER_SAMPLE
#define INTERPOLATION sample
#else
#define INTERPOLATION
#endif

layout(location = 0) INTERPOLATION in vec3 v_position;
layout(location = 1) INTERPOLATION in vec3 v_normal;
layout(location = 2) INTERPOLATION in vec3 v_color;

layout(location = 0) out vec4 out_radiance;

void main() {
    Object o = objects[push.object];
    vec3 c;
    if (MODE == 0u) {
        c = v_color;
    } else {
        float l2 = dot(v_normal, v_normal);
        // Guard: linearly interpolated opposite normals vanish between them; fall back to the
        // geometric normal of the surface (derivatives taken in uniform control flow).
        vec3 geometric = normalize(cross(dFdx(v_position), dFdy(v_position)));
        vec3 N = l2 > 1e-20 ? v_normal * inversesqrt(l2) : geometric;
        float n = o.ks_shininess.a;
        if (MODE == 2u) {
            vec3 dx = dFdx(N), dy = dFdy(N);
            float widen = min(push.specaa_sigma2 * (dot(dx, dx) + dot(dy, dy)), push.specaa_kappa);
            // Guard: alpha'^2 stays in (0, 1]; n' >= 0.
            float alpha2 = min(2.0 / (n + 2.0) + widen, 1.0);
            n = 2.0 / alpha2 - 2.0;
        }
        c = shade_with_shininess(v_position, N, o, n);
    }
    out_radiance = vec4(c, 1.0);
}
