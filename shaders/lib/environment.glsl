// ============================================================================
// The environment map as the sky (docs/model.md, "The environment map"): intensity * E(d), E bilinear
// (lib/texture.glsl's arithmetic) with REPEAT in u and CLAMP in v; three.js's direction-to-uv convention. The
// map is an RGBA32F texture on unit 9 (alpha unused: 16-byte texels fetch faster on llvmpipe), row 0 = the
// file's top row (v = 0 straight up). Twin: reference/environment.py.
// ============================================================================

#include "texture.glsl"

#if HAS_ENV_MAP
uniform sampler2D uEnvMap;   // unit 9
uniform float uEnvIntensity;
uniform vec2 uEnvRotation;   // (cos r, sin r) of [sky] rotation, formed in float64 on the host

// Private copies, made once per fragment by envBegin() (skyBegin): inside the ray loop llvmpipe reads a uniform
// again at every use (docs/performance.md, "Uniform reads"). One-element arrays, as sky.glsl's.
vec3 gEnvRot[1];  // (cos r, sin r, intensity)
ivec2 gEnvSize[1];

void envBegin() {
    gEnvRot[0] = vec3(uEnvRotation, uEnvIntensity);
    gEnvSize[0] = textureSize(uEnvMap, 0);
}

const float ENV_INV_2PI = 0.159154943091895;  // 1 / 2pi
const float ENV_INV_PI = 0.318309886183791;   // 1 / pi

// d' = Ry(-rotation) d.
vec3 rotateToMap(vec3 d) {
    vec3 r = gEnvRot[0];
    return vec3(r.x * d.x - r.y * d.z, d.y, r.y * d.x + r.x * d.z);
}

// u = 0.5 + atan2(d'.z, d'.x) / 2pi, v = acos(clamp(d'.y, -1, 1)) / pi; at the poles atan2(0, 0) is taken as 0
// (GLSL leaves it undefined).
vec2 envUv(vec3 d) {
    vec3 dp = rotateToMap(d);
    float phi = (dp.x == 0.0 && dp.z == 0.0) ? 0.0 : atan(dp.z, dp.x);
    return vec2(0.5 + phi * ENV_INV_2PI, acos(clamp(dp.y, -1.0, 1.0)) * ENV_INV_PI);
}

// bilinearLayer's arithmetic (texture.glsl) on uEnvMap with REPEAT in u, CLAMP in v, for u, v in [0, 1]: the
// wraps written for that range: u's texels are -1..W (-1 -> W - 1, W -> 0), v's are clamped.
vec3 envBilinear(vec2 uv) {
    ivec2 size = gEnvSize[0];
    vec2 s = uv * vec2(size) - 0.5;
    vec2 i0 = floor(s);
    vec2 f = s - i0;
    int x0 = int(i0.x), y0 = int(i0.y);
    int x1 = x0 + 1 >= size.x ? 0 : x0 + 1;
    x0 = x0 < 0 ? size.x - 1 : x0;
    int y1 = clamp(y0 + 1, 0, size.y - 1);
    y0 = clamp(y0, 0, size.y - 1);
    vec3 top = mix(texelFetch(uEnvMap, ivec2(x0, y0), 0).rgb, texelFetch(uEnvMap, ivec2(x1, y0), 0).rgb, f.x);
    vec3 bottom = mix(texelFetch(uEnvMap, ivec2(x0, y1), 0).rgb, texelFetch(uEnvMap, ivec2(x1, y1), 0).rgb, f.x);
    return mix(top, bottom, f.y);
}

// intensity * E(d).
rvec3 environment(rvec3 d) {
    return rvec3(gEnvRot[0].z * envBilinear(envUv(vec3(d))));
}
#endif
