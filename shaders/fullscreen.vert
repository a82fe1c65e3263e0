#version 330 core
// The paper's minimal vertex stage: a fullscreen quad given as 2D corners, z = 0.
layout(location = 0) in vec2 aPosition;

void main() {
    gl_Position = vec4(aPosition, 0.0, 1.0);
}
