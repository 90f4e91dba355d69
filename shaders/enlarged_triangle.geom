#version 450
// Geometry stage of the anisotropic pipeline: emits the original triangle (rasterising the
// 7x enlarged one would overdraw its neighbours) carrying, as attributes, everything the
// fragment stage needs to place and shade footprint samples:
//   the triangle ABC in view space and its vertex normals,
//   the edge-midpoint normals of formula (2),
//   the enlarged triangle A'B'C' of formula (4) and its adjusted normals of formula (5),
//     with their own midpoint normals,
//   each vertex's barycentric coordinates in ABC (the fragment stage's fallback where the
//   pixel centre's ray cannot be intersected with the plane).
// Mirrors engine/src/method/enlarged_triangle.rs.
#include "include/normal_field.glsl"

layout(triangles) in;
layout(triangle_strip, max_vertices = 3) out;

layout(location = 0) in vec3 v_position[];
layout(location = 1) in vec3 v_normal[];
layout(location = 2) in vec3 v_color[];

layout(location = 0) out vec3 g_bary;           // barycentric in ABC (perspective-correct)
layout(location = 2) flat out vec3 g_P[3];      // A, B, C
layout(location = 5) flat out vec3 g_N[3];      // N_A, N_B, N_C
layout(location = 8) flat out vec3 g_M[3];      // N_AB, N_BC, N_CA            (2)
layout(location = 11) flat out vec3 g_Pe[3];    // A', B', C'                  (4)
layout(location = 14) flat out vec3 g_Ne[3];    // N_A', N_B', N_C'            (5)
layout(location = 17) flat out vec3 g_Me[3];    // N_A'B', N_B'C', N_C'A'      (2) on A'B'C'
layout(location = 20) flat out vec3 g_face;     // unit face normal, on the vertex normals' side

void main() {
    vec3 A = v_position[0], B = v_position[1], C = v_position[2];
    vec3 NA = normalize(v_normal[0]), NB = normalize(v_normal[1]), NC = normalize(v_normal[2]);
    vec3 face = face_normal(A, B, C, NA + NB + NC, NA);

    // Formula (2): midpoint normals of ABC.
    vec3 M[3] = vec3[3](midpoint_normal(NA, NB, face), midpoint_normal(NB, NC, face),
                        midpoint_normal(NC, NA, face));
    // Formula (4): each side extended by its own length, going round A, B, C.
    vec3 Pe[3] = vec3[3](2.0 * A - C, 2.0 * B - A, 2.0 * C - B);
    // Formula (5): each enlarged normal is the previous vertex's normal reflected about this
    // vertex's normal (unit by construction, twice the angle away).
    vec3 Ne[3] = vec3[3](2.0 * dot(NA, NC) * NA - NC, 2.0 * dot(NB, NA) * NB - NA,
                         2.0 * dot(NC, NB) * NC - NB);
    vec3 Me[3] = vec3[3](midpoint_normal(Ne[0], Ne[1], face), midpoint_normal(Ne[1], Ne[2], face),
                         midpoint_normal(Ne[2], Ne[0], face));

    vec3 P[3] = vec3[3](A, B, C);
    vec3 N[3] = vec3[3](NA, NB, NC);
    for (int i = 0; i < 3; ++i) {
        vec3 e = vec3(i == 0 ? 1.0 : 0.0, i == 1 ? 1.0 : 0.0, i == 2 ? 1.0 : 0.0);
        gl_Position = gl_in[i].gl_Position;
        g_bary = e;
        g_P = P;
        g_N = N;
        g_M = M;
        g_Pe = Pe;
        g_Ne = Ne;
        g_Me = Me;
        g_face = face;
        EmitVertex();
    }
    EndPrimitive();
}
