// The normal field over a triangle. Mirrors engine/src/method/normal_field.rs.
#ifndef NORMAL_FIELD_GLSL
#define NORMAL_FIELD_GLSL

// Formula (2), the midpoint normal: N_ij = (Ni + Nj) / sqrt(2 (1 + Ni.Nj)) = normalize(Ni + Nj).
vec3 midpoint_normal(vec3 ni, vec3 nj, vec3 face) {
    vec3 s = ni + nj;
    float l2 = dot(s, s);
#ifndef NO_GUARD_MIDPOINT_OPPOSITE
    // Guard (MIDPOINT_OPPOSITE): Ni.Nj -> -1 (opposite normals) makes the denominator of (2)
    // vanish and the midpoint undefined. The subdivision pre-pass splits such triangles; where
    // its depth limit leaves one, the midpoint is taken as the face normal made perpendicular
    // to Ni (a point on a great circle from Ni to -Ni, towards the face).
    if (l2 < 1e-12) {
        vec3 p = face - dot(face, ni) * ni;
        float p2 = dot(p, p);
#ifndef NO_GUARD_MIDPOINT_FACE
        // Guard (MIDPOINT_FACE): the face normal is itself parallel to Ni (one vertex normal
        // equal to the face normal, its neighbour flipped): nothing to make perpendicular;
        // the face normal is the midpoint.
        if (!(p2 > 1e-12)) {
            return face;
        }
#endif
        return p * inversesqrt(p2);
    }
#endif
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

// Unit normal for shading.
vec3 unit_normal(vec3 n, vec3 fallback) {
    float l2 = dot(n, n);
#ifndef NO_GUARD_UNIT_NORMAL
    // Guard (UNIT_NORMAL): the interpolated field can vanish (linear interpolation between
    // opposite vertex normals, or the enlarged field far outside the triangle); then the
    // fallback (the face normal) is used. Written so that a NaN field also falls back.
    if (!(l2 > 1e-20)) {
        return fallback;
    }
#endif
    return n * inversesqrt(l2);
}

// The unit face normal of ABC, turned to the side of the sum of the vertex normals `nsum`.
vec3 face_normal(vec3 A, vec3 B, vec3 C, vec3 nsum, vec3 fallback) {
    vec3 n = cross(B - A, C - A);
    float n2 = dot(n, n);
    vec3 face = n * inversesqrt(n2);
#ifndef NO_GUARD_ZERO_AREA
    // Guard (ZERO_AREA): a degenerate triangle (collinear vertices, or a sliver whose cross
    // product cancels or underflows in f32: |n|^2 below 1e-36, near f32's smallest normal
    // number) has no plane; its face normal falls back to the mean vertex normal so that
    // nothing downstream is NaN.
    if (!(n2 > 1e-36)) {
        face = unit_normal(nsum, fallback);
    }
#endif
    return dot(face, nsum) < 0.0 ? -face : face;
}

#endif
