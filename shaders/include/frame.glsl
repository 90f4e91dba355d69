// Per-frame and per-object data shared by every stage. Layouts mirror engine/src/gpu_data.rs.
#ifndef FRAME_GLSL
#define FRAME_GLSL

#define MAX_LIGHTS 16

struct Light {
    vec4 position;  // w = 0: directional, xyz = unit direction towards the light (view space)
                    // w = 1: point light, xyz = view-space position
                    // w = 2: spot light, xyz = view-space position
    vec4 intensity; // Il (rgb); w: the falloff's code (light_falloff)
    vec4 spot;      // a spot light's cone: xyz = the unit view-space direction it points times
                    // KHR_lights_punctual's angular scale, w = its angular offset
};

layout(set = 0, binding = 0, std140) uniform Frame {
    mat4 proj;          // view -> clip (Vulkan: y down, depth 0..1)
    vec4 ambient;       // Ia (rgb)
    vec4 screen;        // width, height, sx = tan(fov/2) * aspect, sy = tan(fov/2)
    uvec4 counts;       // x = number of lights, y = the object records' stride in texels,
                        // z = number of spot lights among them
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

#ifdef INSTANCED
// An instanced draw's records: the same buffer as ObjectRecord's, seen as a uniform texel
// buffer of RGBA32F texels (frame.counts.y texels per record, in the frame's draw order), the
// record of instance i at gl_InstanceIndex = the draw's first instance + i. An instance's
// index varies per lane in the fragment stage (flat from its vertices), where a texel fetch is
// one gather per component on llvmpipe (a storage-buffer load would run lane by lane).
layout(set = 0, binding = 3) uniform samplerBuffer instance_records;

mat4 instance_mat4(int texel) {
    return mat4(texelFetch(instance_records, texel), texelFetch(instance_records, texel + 1),
                texelFetch(instance_records, texel + 2), texelFetch(instance_records, texel + 3));
}

// The record of the instance at index `i` (`Object`'s std140 layout: three mat4, three vec4).
Object instance_record(uint i) {
    int t = int(i * frame.counts.y);
    Object o;
    o.model_view = instance_mat4(t);
    o.normal_matrix = instance_mat4(t + 4);
    o.view_to_object = instance_mat4(t + 8);
    o.ka = texelFetch(instance_records, t + 12);
    o.kd = texelFetch(instance_records, t + 13);
    o.ks_shininess = texelFetch(instance_records, t + 14);
    return o;
}

// The drawn instance's index, passed flat from the vertex stage (through the geometry stage)
// to the fragment stage, at a location no other interface variable uses.
#define INSTANCE_LOCATION 8
#endif

layout(push_constant) uniform Push {
    uint object;         // read by no draw (the record is bound per draw as draw_object);
                         // the wavefront passes' band's first row (include/wavefront.glsl)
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
