//! Pluggable collision checkers over link poses: 2-D gripper circles, segments against boxes, parry3d shapes and a fast SIMD sphere model
