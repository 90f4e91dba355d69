#version 450
// The per-triangle data of the footprint pipeline, once per GPU scene (at upload), in object
// space: the face normal, the midpoint normals of formula (2), the enlarged triangle of (4),
// its adjusted normals of (5) and their midpoint normals. What the geometry stage used to
// compute for every triangle of every frame. Mirrors engine/src/method/enlarged_triangle.rs.
#define TRIANGLE_DATA_OUTPUT
#include "include/normal_field.glsl"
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
    // The face normal rides in the corners' w as well: the drawing stages fetch A, B, C and
    // the face in three texels (include/triangle_data.glsl, tri_face).
    t.p[0] = vec4(A, face.x);
    t.p[1] = vec4(B, face.y);
    t.p[2] = vec4(C, face.z);
    t.n[0] = vec4(NA, 0.0);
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
    t.face = vec4(face, 0.0);
    t.adj = c.adj;
    records[i] = t;
}
