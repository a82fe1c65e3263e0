#version 330 core
// Probe "occlusion": the closest hit, then one shadow ray per light in front of the surface.
#include "common.glsl"

void main() {
    vec3 rd = cameraRay();
    float t;
    int id;
    closest(vec3(0.0), rd, t, id);
    vec3 L = sky(rd);
    if (id >= 0) {
        vec3 p = t * rd, n;
        vec4 color;
        float tau, eta;
        material(id, p, n, color, tau, eta);
        n = dot(rd, n) > 0.0 ? -n : n;
        L = color.rgb * irradiance(p + EPS * n, n);
    }
    fragColor = vec4(L, gRays);
}
