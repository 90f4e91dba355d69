#version 450
// The per-triangle data of the footprint pipeline, once per GPU scene (at upload), in object
// space: the face normal, the midpoint normals of formula (2), the enlarged triangle of (4),
// its adjusted normals of (5) and their midpoint normals. What the geometry stage used to
// compute for every triangle of every frame. Mirrors engine/src/method/enlarged_triangle.rs.
#define TRIANGLE_DATA_OUTPUT
#include "include/normal_field.glsl"
#include "include/barycentric.glsl"
#include "include/triangle_data.glsl"

layout(local_size_x = 64) in;

struct Corners {
    vec4 p[3]; // object-space positions
    vec4 n[3]; // object-space vertex normals (not necessarily unit)
    uvec4 adj; // neighbours (engine/src/method/walk.rs, adjacency), copied as they are
};

layout(set = 0, binding = 0, std430) readonly buffer Inputs {
    Corners corners[];
};
layout(set = 0, binding = 1, std430) writeonly buffer Outputs {
    Triangle records[];
};
layout(push_constant) uniform Count {
    uint triangles;
} count;

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= count.triangles) {
        return;
    }
    Corners c = corners[i];
    vec3 A = c.p[0].xyz, B = c.p[1].xyz, C = c.p[2].xyz;
    vec3 NA = normalize(c.n[0].xyz), NB = normalize(c.n[1].xyz), NC = normalize(c.n[2].xyz);
    vec3 face = face_normal(A, B, C, NA + NB + NC, NA);
    Triangle t;
    // The barycentric gradients (the plane's coordinates as dot products, plane_gradients),
    // n[0].w whether the triangle has a plane, and the face normal in the w's: the drawing
    // stages fetch A, the gradients and the face in three texels.
    vec3 g1, g2;
    float n2 = plane_gradients(A, B, C, g1, g2);
    t.a = vec4(A, face.x);
    t.g[0] = vec4(g1, face.y);
    t.g[1] = vec4(g2, face.z);
    t.bc[0] = vec4(B, 0.0);
    t.bc[1] = vec4(C, 0.0);
    t.n[0] = vec4(NA, n2 > 1e-36 ? 1.0 : 0.0);
    t.n[1] = vec4(NB, 0.0);
    t.n[2] = vec4(NC, 0.0);
    // Formula (2): midpoint normals of ABC.
    t.m[0] = vec4(midpoint_normal(NA, NB, face), 0.0);
    t.m[1] = vec4(midpoint_normal(NB, NC, face), 0.0);
    t.m[2] = vec4(midpoint_normal(NC, NA, face), 0.0);
    // Formula (4): each side extended by its own length, going round A, B, C.
    t.pe[0] = vec4(2.0 * A - C, 0.0);
    t.pe[1] = vec4(2.0 * B - A, 0.0);
    t.pe[2] = vec4(2.0 * C - B, 0.0);
    // Formula (5): each enlarged normal is the previous vertex's normal reflected about this
    // vertex's normal (unit by construction, twice the angle away).
    vec3 Ne0 = 2.0 * dot(NA, NC) * NA - NC;
    vec3 Ne1 = 2.0 * dot(NB, NA) * NB - NA;
    vec3 Ne2 = 2.0 * dot(NC, NB) * NC - NB;
    t.ne[0] = vec4(Ne0, 0.0);
    t.ne[1] = vec4(Ne1, 0.0);
    t.ne[2] = vec4(Ne2, 0.0);
    t.me[0] = vec4(midpoint_normal(Ne0, Ne1, face), 0.0);
    t.me[1] = vec4(midpoint_normal(Ne1, Ne2, face), 0.0);
    t.me[2] = vec4(midpoint_normal(Ne2, Ne0, face), 0.0);
    // WALK_DEGENERATE's test (include/walk.glsl): corners collinear to f32's precision, |n|
    // below 1e-5 |B - A| |C - A| (the sine of the angle at A; the cross product's rounding
    // alone is about 1e-7 of that).
    bool degenerate = !(n2 > 1e-10 * dot(B - A, B - A) * dot(C - A, C - A));
    t.adj = uvec4(c.adj.xyz, degenerate ? 1u : 0u);
    records[i] = t;
}
