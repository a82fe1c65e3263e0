#version 330 core
// Probe "sky only": ray generation, the sky gradient, one write.
#include "common.glsl"

void main() {
    fragColor = vec4(sky(cameraRay()), 1.0);
}
