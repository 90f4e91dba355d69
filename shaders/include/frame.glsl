// Per-frame and per-object data shared by every stage. Layouts mirror engine/src/gpu_data.rs.
#ifndef FRAME_GLSL
#define FRAME_GLSL

#define MAX_LIGHTS 16

struct Light {
    vec4 position;  // w = 0: directional, xyz = unit direction towards the light (view space)
                    // w = 1: point light, xyz = view-space position
    vec4 intensity; // Il (rgb)
};

layout(set = 0, binding = 0, std140) uniform Frame {
    mat4 proj;          // view -> clip (Vulkan: y down, depth 0..1)
    vec4 ambient;       // Ia (rgb)
    vec4 screen;        // width, height, sx = tan(fov/2) * aspect, sy = tan(fov/2)
    uvec4 counts;       // x = number of lights
    Light lights[MAX_LIGHTS];
} frame;

struct Object {
    mat4 model_view;
    mat4 normal_matrix; // inverse transpose of model_view's upper 3x3 (in a mat4)
    mat4 view_to_object; // inverse of model_view: its 3x3 maps view-space rays into object
                         // space, its last column is the eye in object space
    vec4 ka;
    vec4 kd;
    vec4 ks_shininess;  // rgb = ks, a = shininess n
};

// The drawn object's record: a dynamic uniform buffer, each draw bound at its object's offset
// (a uniform load at a constant offset; on llvmpipe a storage-buffer load runs lane by lane).
layout(set = 0, binding = 1, std140) uniform ObjectRecord {
    Object draw_object;
};

layout(push_constant) uniform Push {
    uint object;         // read by no shader (the record is bound per draw as draw_object)
    float radius;        // footprint disk radius, pixels
    float bary_eps;      // epsilon of the inside test (3)
    float specaa_sigma2; // geometric specular AA: variance scale
    float specaa_kappa;  // geometric specular AA: clamp
    float max_anisotropy; // footprint: longest allowed major/minor axis ratio
    uint first_triangle; // the draw's first triangle in the scene's per-triangle records
    float tolerance;     // --samples auto: the estimated error allowed, radiance units
} push;

// View-space direction of the ray through screen point `s` (pixels, y down; the eye is at the
// origin looking down -z).
vec3 screen_ray(vec2 s) {
    vec2 ndc = 2.0 * s / frame.screen.xy - 1.0;
    return vec3(ndc.x * frame.screen.z, -ndc.y * frame.screen.w, -1.0);
}

// The view-space point the rasteriser interpolated at a fragment, from its window position
// and depth (gl_FragCoord): the view ray through it, scaled to its depth. With z_clip =
// proj[2][2] z + proj[3][2] and w_clip = -z, z = -proj[3][2] / (z_ndc + proj[2][2]); the
// denominator vanishes only at z = infinity, beyond any far plane a fragment passes.
vec3 rasterised_position(vec4 frag) {
    float z = -frame.proj[3][2] / (frag.z + frame.proj[2][2]);
    return screen_ray(frag.xy) * -z;
}

#endif
