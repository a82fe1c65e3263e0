#version 330 core
// Single GLSL functions evaluated on arrays of inputs, one per fragment, for the precision tests
// (tests/test_stability.py): the same float32 inputs go to the float64 reference.
#define VIEW 0
#define DOUBLE_PRECISION 0
#define HAS_ENV_MAP 0

#include "lib/precision.glsl"
#include "lib/intersect.glsl"
#include "lib/fresnel.glsl"
#include "lib/environment.glsl"

uniform sampler2D uIn0;
uniform sampler2D uIn1;
uniform sampler2D uIn2;
out vec4 result;

#define KERNEL_FR_DIELECTRIC 0
#define KERNEL_FR_SCHLICK 1
#define KERNEL_REFRACT 2
#define KERNEL_BEER_LAMBERT 3
#define KERNEL_SPHERE 4
#define KERNEL_PLANE 5
#define KERNEL_SPHERE_OCCLUDES 6
#define KERNEL_SIN2_THETA_T 7
#define KERNEL_ENV_ATAN2 8

void main() {
    ivec2 texel = ivec2(gl_FragCoord.xy);
    vec4 a = texelFetch(uIn0, texel, 0);
    vec4 b = texelFetch(uIn1, texel, 0);
    vec4 c = texelFetch(uIn2, texel, 0);
#if KERNEL == KERNEL_FR_DIELECTRIC
    result = vec4(frDielectric(a.x, a.y), 0.0, 0.0, 0.0);
#elif KERNEL == KERNEL_FR_SCHLICK
    result = vec4(frSchlick(a.x, a.y), 0.0, 0.0, 0.0);
#elif KERNEL == KERNEL_REFRACT
    vec3 wt = vec3(0.0);
    bool ok = refractDir(a.xyz, b.xyz, a.w, wt);  // wi, outward normal, eta
    result = vec4(wt, ok ? 1.0 : 0.0);
#elif KERNEL == KERNEL_BEER_LAMBERT
    result = vec4(beerLambert(a.xyz, a.w), 0.0);
#elif KERNEL == KERNEL_SPHERE
    // ro, rd, sphere; with b.w = 1, a.w is the constant term c from the host (as for primary rays)
    float cc = (b.w == 1.0 && NAIVE_INTERSECT == 0) ? a.w : sphC(a.xyz, c);
    result = vec4(sphIntersect(a.xyz, b.xyz, c, cc), 0.0, 0.0);
#elif KERNEL == KERNEL_PLANE
    result = vec4(plaIntersect(a.xyz, b.xyz, c), 0.0, 0.0, 0.0);
#elif KERNEL == KERNEL_SPHERE_OCCLUDES
    result = vec4(sphOccludes(a.xyz, b.xyz, a.w, c) ? 1.0 : 0.0, 0.0, 0.0, 0.0);  // ro, rd, tMax, sphere
#elif KERNEL == KERNEL_SIN2_THETA_T
    result = vec4(sin2ThetaT(a.x, a.y), 0.0, 0.0, 0.0);
#elif KERNEL == KERNEL_ENV_ATAN2
    result = vec4(envAtan2(a.x, a.y), 0.0, 0.0, 0.0);  // y, x
#endif
}
