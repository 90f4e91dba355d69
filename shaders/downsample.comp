#version 450
// Supersampling's resolve: box-filter each s x s block of the large target into one pixel.
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0, rgba32f) uniform readonly image2D large;
layout(set = 0, binding = 1, rgba32f) uniform writeonly image2D small;
layout(push_constant) uniform Push { uint factor; } push;

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(p, imageSize(small)))) {
        return;
    }
    int s = int(push.factor);
    vec4 sum = vec4(0.0);
    for (int j = 0; j < s; ++j) {
        for (int i = 0; i < s; ++i) {
            sum += imageLoad(large, p * s + ivec2(i, j));
        }
    }
    imageStore(small, p, sum / float(s * s));
}
