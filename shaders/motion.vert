#version 450
// TAA's motion pass (engine/src/render/motion.rs): the frame's objects drawn once more, from
// the unjittered camera, into a motion image of the output's size and a depth target of its
// own, so that taa.comp can reproject an object that moved by its own motion, not only the
// camera's. Each object's record holds its object -> clip matrix this frame and the frame
// before (each its own transform seen by its frame's unjittered camera, computed in f64),
// indexed by gl_InstanceIndex (each draw's first instance is the object's place in the
// frame's draw order).
layout(location = 0) in vec3 in_position;

struct MotionObject {
    mat4 now;   // object -> clip, this frame
    mat4 then;  // object -> clip, the frame before
    vec4 flags; // x: 1 where the object's transform changed since the frame before
};

// engine/src/render/interface.rs, GpuMotion.
layout(std430, set = 0, binding = 0) readonly buffer Objects {
    MotionObject objects[];
};

layout(location = 0) out vec4 v_then;     // the point's clip coordinates the frame before
layout(location = 1) out float v_depth;   // its view depth this frame (clip w)
layout(location = 2) flat out float v_moving;

void main() {
    MotionObject o = objects[gl_InstanceIndex];
    vec4 p = vec4(in_position, 1.0);
    gl_Position = o.now * p;
    // Both are affine in the object-space point, so their perspective-correct interpolation
    // is exact at every fragment.
    v_then = o.then * p;
    v_depth = gl_Position.w;
    v_moving = o.flags.x;
}
