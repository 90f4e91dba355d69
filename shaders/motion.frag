#version 450
// TAA's motion pass (shaders/motion.vert): per pixel, where the surface its centre sees was
// the frame before: (NDC x, y there, its view depth there, its view depth now), the last
// signed: positive where the surface's object moved (taa.comp then reprojects by this),
// negative where only the camera did (taa.comp reprojects by the camera, as without the
// pass). A pixel no object covers keeps the clear, 0.
layout(location = 0) in vec4 v_then;
layout(location = 1) in float v_depth;
layout(location = 2) flat in float v_moving;

layout(location = 0) out vec4 motion;

void main() {
    float now = v_moving > 0.5 ? v_depth : -v_depth;
    // A point at or behind the previous frame's eye (clip w <= 0: an object that moved from
    // behind the camera) needs no guard of its own: its view depth then, w <= 0 (or tiny), lies
    // below every depth range the history stores (at least the near plane), so taa.comp
    // rejects every tap (whatever place the division gives, inf included: taps off the image
    // are skipped) and takes this frame alone.
    motion = vec4(v_then.xy / v_then.w, v_then.w, now);
}
