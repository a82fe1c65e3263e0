#version 330 core
// The ray tracer: one primary ray per fragment, the model of docs/model.md.
// The Python side prepends #defines (counts, features) and a #line directive; see shader_source.py.

#include "lib/precision.glsl"
#include "lib/scene.glsl"
#include "lib/sampling.glsl"
#include "lib/environment.glsl"
#include "lib/intersect.glsl"
#if HAS_MESHES
#include "lib/triangle.glsl"
#include "lib/mesh.glsl"
#endif
#if HAS_TERMINATOR
#include "lib/terminator.glsl"
#endif
#if HAS_MESH_MATERIALS
#include "lib/texture.glsl"
#include "lib/material.glsl"
#endif
#include "lib/fresnel.glsl"
#include "lib/query.glsl"
#include "lib/sky.glsl"
#include "lib/surface.glsl"
#include "lib/env_light.glsl"
#include "lib/lights.glsl"
#include "lib/integrator.glsl"
#include "lib/camera.glsl"
#include "lib/views.glsl"

out vec4 fragColor;

void main() {
    planesBegin();  // the one plane's uniforms (lib/scene.glsl)
    lightsBegin();  // private copies of the light uniforms (lib/lights.glsl)
    glassBegin();  // the glass spheres' tau and sigma_a (lib/query.glsl)
    spheresBegin();  // the sphere geometry (lib/scene.glsl)
    skyBegin();  // the sky's per-light values, once per fragment (lib/sky.glsl)
    seedRng(uvec2(gl_FragCoord.xy));
    rvec2 offset = uJitter ? rvec2(rand(), rand()) : rvec2(0.5);  // where in the pixel this sample goes
    rvec3 rd = primaryRay(floor(rvec2(gl_FragCoord.xy)) + offset);
#if VIEW == VIEW_SHADED
    fragColor = vec4(radiance(uRayOrigin, rd), gRayCount);  // alpha: rays traced, read by the benchmark
#else
    fragColor = vec4(debugView(uRayOrigin, rd));
#endif
}
