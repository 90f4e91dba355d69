#version 450
// The per-pixel baselines without a geometry stage, shaded once per pixel (or once per sample
// under MSAA with sample-rate shading, compiled with PER_SAMPLE):
//   MODE 0: Gouraud (the colour interpolated from the vertices);
//   MODE 1: Phong with linearly interpolated normals;
//   MODE 2: geometric specular antialiasing: Phong whose Blinn-Phong lobe is widened by the
//           normal's screen-space variance, its energy kept (shade_specaa in
//           include/shading.glsl).
#include "include/shading.glsl"
#include "include/specaa.glsl"
#include "include/normal_field.glsl"
#include "include/counters.glsl"

layout(constant_id = 0) const uint MODE = 0; // 0 = gouraud, 1 = phong, 2 = specaa
// (and constant 13, TEXTURE_FILTER, in include/texture.glsl)
#include "include/texture.glsl"

#ifdef PER_SAMPLE
#define INTERPOLATION sample
#else
#define INTERPOLATION
#endif

layout(location = 0) INTERPOLATION in vec3 v_position;
layout(location = 1) INTERPOLATION in vec3 v_normal;
layout(location = 2) INTERPOLATION in vec3 v_color;
#ifdef TEXTURED
layout(location = 4) INTERPOLATION in vec2 v_uv;
#endif

#ifdef INSTANCED
// An instanced draw: the object's record is the instance's (include/frame.glsl).
layout(location = INSTANCE_LOCATION) flat in uint v_instance;
#endif

layout(location = 0) out vec4 out_radiance;

void main() {
    count_fragment();
#ifdef INSTANCED
    Object o = instance_record(v_instance);
#else
    Object o = draw_object;
#endif
#ifdef TEXTURED
    // The albedo with the rasteriser's screen-space gradients of uv (taken in uniform control
    // flow), the ordinary filtered fetch. Gouraud modulates its interpolated colour by it, as
    // fixed-function texturing did (the vertices shade untextured, so the highlight is
    // tinted too).
    vec3 a = albedo(o, v_uv, dFdx(v_uv), dFdy(v_uv), true);
    o = with_albedo(o, a);
#else
    vec3 a = vec3(1.0);
#endif
    vec3 c;
    if (MODE == 0u) {
        c = v_color * a;
    } else {
        // The geometric normal of the surface is the fallback where linearly interpolated
        // opposite normals vanish (unit_normal's guard); derivatives taken in uniform control
        // flow.
        vec3 geometric = normalize(cross(dFdx(v_position), dFdy(v_position)));
        vec3 N = unit_normal(v_normal, geometric);
        c = MODE == 2u ? shade_specaa(v_position, N, o) : shade(v_position, N, o);
    }
    out_radiance = vec4(c, 1.0);
}
