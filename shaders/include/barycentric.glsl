// Barycentric coordinates and the inside test (3). Mirrors engine/src/method/barycentric.rs.
#ifndef BARYCENTRIC_GLSL
#define BARYCENTRIC_GLSL

// Signed barycentric coordinates of point P (on the plane of A, B, C); n = (B-A) x (C-A).
// Each coordinate is linear in P: c_i = (n . ((Pj - P) x (Pk - P))) / |n|^2.
// No guard here: for a triangle without a plane in f32 (|n|^2 = 0) the result is NaN, which
// the callers absorb (centre_point falls back to the rasteriser's coordinates, the inside
// tests reject NaN, unit_normal falls back to the face normal).
vec3 signed_barycentric(vec3 P, vec3 A, vec3 B, vec3 C, vec3 n) {
    float inv = 1.0 / dot(n, n);
    return vec3(dot(n, cross(B - P, C - P)),
                dot(n, cross(C - P, A - P)),
                dot(n, cross(A - P, B - P))) * inv;
}

// The same coordinates from the plane's barycentric gradients g1, g2 (the per-triangle
// record's, triangle_setup.comp): c1 = g1.(X - A), c2 = g2.(X - A), c0 = 1 - c1 - c2; two dot
// products. c0 so derived is off by rounding of 1 (about 1e-7) near the edge BC, far inside
// the inside test's epsilon (1e-5). A triangle without a plane has NaN or noise gradients
// (its coordinates are 0/0), which the callers absorb as for signed_barycentric.
// The gradients g1 = n x (A - C) / |n|^2 and g2 = n x (B - A) / |n|^2 of c1 and c2 over ABC
// (n = (B - A) x (C - A)), for plane_barycentric; returns |n|^2. No guard: a triangle without
// a plane gets 0/0 or rounding noise, as its coordinates would; the callers test |n|^2
// (triangle_setup.comp keeps whether it exceeds ZERO_AREA's 1e-36).
float plane_gradients(vec3 A, vec3 B, vec3 C, out vec3 g1, out vec3 g2) {
    vec3 n = cross(B - A, C - A);
    float n2 = dot(n, n);
    g1 = cross(n, A - C) / n2;
    g2 = cross(n, B - A) / n2;
    return n2;
}

vec3 plane_barycentric(vec3 X, vec3 A, vec3 g1, vec3 g2) {
    vec3 d = X - A;
    float c1 = dot(g1, d), c2 = dot(g2, d);
    return vec3(1.0 - c1 - c2, c1, c2);
}

// The paper's "accelerated" form from side lengths only: for the sub-triangle (P, Pj, Pk) with
// a = |P-Pj|, b = |P-Pk|, c = |Pj-Pk|, a^2 b^2 - (a^2 + b^2 - c^2)^2 / 4 = (2 area)^2, and
// tau = 1 / (2 area(ABC))^2; the root of their product is the unsigned coordinate of vertex i.
float paper_coordinate(vec3 P, vec3 Pj, vec3 Pk, float tau) {
    vec3 da = P - Pj, db = P - Pk, dc = Pj - Pk;
    float a2 = dot(da, da), b2 = dot(db, db), c2 = dot(dc, dc);
    float t = a2 + b2 - c2;
    float area2 = a2 * b2 - 0.25 * t * t;
#ifndef NO_GUARD_PAPER_AREA
    // Guard (PAPER_AREA): the difference cancels catastrophically on thin sub-triangles (P
    // on or near an edge) and can come out slightly negative in f32: the root would be NaN.
    // The squared area is clamped at 0.
    area2 = max(area2, 0.0);
#endif
    return sqrt(area2 * tau);
}

vec3 paper_barycentric(vec3 P, vec3 A, vec3 B, vec3 C, vec3 n) {
    float tau = 1.0 / dot(n, n);
    return vec3(paper_coordinate(P, B, C, tau), paper_coordinate(P, C, A, tau),
                paper_coordinate(P, A, B, tau));
}

// Inside test. Robust: min(c) >= -eps. The paper's (3): c1 + c2 + c3 > 1 + eps => outside.
// Both are written as comparisons that are false for NaN coordinates (GLSL's min may drop a
// NaN operand), so a sample whose coordinates are undefined is rejected.
bool inside_robust(vec3 c, float eps) {
    return c.x >= -eps && c.y >= -eps && c.z >= -eps;
}
bool inside_paper(vec3 c, float eps) {
    return c.x + c.y + c.z <= 1.0 + eps;
}

// Barycentric coordinates over the enlarged triangle A'B'C' of formula (4), from those over
// ABC: A = (4,1,2)/7, B = (2,4,1)/7, C = (1,2,4)/7 in A'B'C'.
vec3 to_enlarged(vec3 c) {
    return vec3(4.0 * c.x + 2.0 * c.y + c.z,
                c.x + 4.0 * c.y + 2.0 * c.z,
                2.0 * c.x + c.y + 4.0 * c.z) * (1.0 / 7.0);
}

#endif
