#version 330 core
// The ray tracer: one primary ray per fragment, the model of docs/model.md.
// The Python side prepends #defines (counts, features) and a #line directive; see shader_source.py.

#include "lib/scene.glsl"
#include "lib/sampling.glsl"
#include "lib/intersect.glsl"
#include "lib/query.glsl"
#include "lib/fresnel.glsl"
#include "lib/shading.glsl"
#include "lib/camera.glsl"
#include "lib/views.glsl"

out vec4 fragColor;

void main() {
    seedRng(uvec2(gl_FragCoord.xy));
    vec2 offset = uJitter ? vec2(rand(), rand()) : vec2(0.5);  // where in the pixel this sample goes
    vec3 rd = primaryRay(floor(gl_FragCoord.xy) + offset);
#if VIEW == VIEW_SHADED
    vec3 L = radiance(uRayOrigin, rd);
    fragColor = vec4(L, gRayCount);  // alpha: rays traced, read by the benchmark
#else
    fragColor = debugView(uRayOrigin, rd);
#endif
}
