#version 330 core
// The ray tracer: one primary ray per fragment, the model of docs/model.md.
// The Python side prepends #defines (counts, features) and a #line directive; see shader_source.py.

#include "lib/scene.glsl"
#include "lib/intersect.glsl"
#include "lib/query.glsl"
#include "lib/fresnel.glsl"
#include "lib/shading.glsl"
#include "lib/camera.glsl"

out vec4 fragColor;

void main() {
    vec3 rd = primaryRay(gl_FragCoord.xy);
    vec3 L = radiance(vec3(0.0), rd);
    fragColor = vec4(L, gRayCount);  // alpha: rays traced, read by the benchmark
}
