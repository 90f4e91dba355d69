// The normal field over a triangle. Mirrors engine/src/method/normal_field.rs.
#ifndef NORMAL_FIELD_GLSL
#define NORMAL_FIELD_GLSL

// Formula (2), the midpoint normal: N_ij = (Ni + Nj) / sqrt(2 (1 + Ni.Nj)) = normalize(Ni + Nj).
vec3 midpoint_normal(vec3 ni, vec3 nj, vec3 face) {
    vec3 s = ni + nj;
    float l2 = dot(s, s);
    // Guard: Ni.Nj -> -1 (opposite normals) makes the denominator of (2) vanish and the
    // midpoint undefined. The subdivision pre-pass splits such triangles; where its depth limit
    // leaves one, the midpoint is taken as the face normal made perpendicular to Ni (a point
    // on a great circle from Ni to -Ni, towards the face), or the face normal itself.
    if (l2 < 1e-12) {
        vec3 p = face - dot(face, ni) * ni;
        float p2 = dot(p, p);
        return p2 > 1e-12 ? p * inversesqrt(p2) : face;
    }
    return s * inversesqrt(l2);
}

// Formula (2): quadratic Lagrange interpolation over the 3 vertex normals N[0..2] and the
// 3 edge-midpoint normals M[0] = N12, M[1] = N23, M[2] = N31, at barycentric c.
vec3 quadratic_normal(vec3 c, vec3 N0, vec3 N1, vec3 N2, vec3 M0, vec3 M1, vec3 M2) {
    return N0 * (c.x * (2.0 * c.x - 1.0)) + N1 * (c.y * (2.0 * c.y - 1.0))
         + N2 * (c.z * (2.0 * c.z - 1.0))
         + 4.0 * (M0 * (c.x * c.y) + M1 * (c.y * c.z) + M2 * (c.z * c.x));
}

// Classic Phong: linear interpolation of the vertex normals.
vec3 linear_normal(vec3 c, vec3 N0, vec3 N1, vec3 N2) {
    return c.x * N0 + c.y * N1 + c.z * N2;
}

// Unit normal for shading. Guard: the interpolated field can vanish (opposite vertex normals,
// or far outside the triangle on the enlarged field); then the face normal is used.
vec3 unit_normal(vec3 n, vec3 face) {
    float l2 = dot(n, n);
    return l2 > 1e-20 ? n * inversesqrt(l2) : face;
}

#endif
