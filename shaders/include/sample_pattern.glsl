// Sample placement inside the unit disk. Mirrors engine/src/method/pattern.rs.
#ifndef SAMPLE_PATTERN_GLSL
#define SAMPLE_PATTERN_GLSL

const float GOLDEN_ANGLE = 2.39996322972865332;
const float TWO_PI = 6.28318530717958648;

// Sample i of k: a golden-angle (Vogel) spiral of antithetic pairs, equal area per sample.
// Samples 2j and 2j+1 are opposite points (r_j, t_j) and (r_j, t_j + pi), so the pattern's
// mean is the centre and shading that varies linearly over the footprint averages exactly.
// For odd k, sample k-1 is the centre (k = 1: the centre alone) and the pairs cover the disk
// outside the centre's share 1/k of the area.
vec2 disk_sample(int i, int k, float rotation) {
    int pairs = k / 2;
    if (i >= 2 * pairs) {
        return vec2(0.0);
    }
    int j = i / 2;
    float inner = (k % 2 == 1) ? 1.0 / float(k) : 0.0;
    float r = sqrt(inner + (1.0 - inner) * (float(j) + 0.5) / float(pairs));
    float t = float(j) * GOLDEN_ANGLE + rotation + ((i % 2 == 1) ? 3.14159265358979324 : 0.0);
    return r * vec2(cos(t), sin(t));
}

// A per-pixel rotation in [0, 2 pi) from an integer hash of the pixel (PCG-style).
uint pixel_hash(uvec2 p) {
    uint v = p.x * 1664525u + p.y * 22695477u + 1013904223u;
    v = v * 747796405u + 2891336453u;
    v = ((v >> ((v >> 28u) + 4u)) ^ v) * 277803737u;
    return (v >> 22u) ^ v;
}

float pixel_rotation(uvec2 p) {
    return float(pixel_hash(p) >> 8u) * (TWO_PI / 16777216.0);
}

#endif
