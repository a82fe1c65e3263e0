#version 330 core
// Probe "closest hit": the primary ray against every sphere and plane, shaded with the ambient term.
#include "common.glsl"

void main() {
    vec3 rd = cameraRay();
    float t;
    int id;
    closest(vec3(0.0), rd, t, id);
    vec3 L = sky(rd);
    if (id >= 0) {
        vec3 n;
        vec4 color;
        float tau, eta;
        material(id, t * rd, n, color, tau, eta);
        L = color.rgb * uAmbient;
    }
    fragColor = vec4(L, gRays);
}
