// Sample placement inside the unit disk. Mirrors engine/src/method/pattern.rs.
#ifndef SAMPLE_PATTERN_GLSL
#define SAMPLE_PATTERN_GLSL

const float GOLDEN_ANGLE = 2.39996322972865332;
const float TWO_PI = 6.28318530717958648;

// Sample i of k on a golden-angle (Vogel) spiral, equal area per sample; k = 1 is the centre.
vec2 disk_sample(int i, int k, float rotation) {
    if (k == 1) {
        return vec2(0.0);
    }
    float r = sqrt((float(i) + 0.5) / float(k));
    float t = float(i) * GOLDEN_ANGLE + rotation;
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
