// ============================================================================
// The environment map as the sky (docs/model.md, "The environment map"): intensity * E(d), E bilinear
// (lib/texture.glsl's arithmetic) with REPEAT in u and CLAMP in v; three.js's direction-to-uv convention. The
// map is an RGBA32F buffer texture on unit 9 (alpha unused: 16-byte texels fetch faster on llvmpipe), row by
// row from the file's top row (v = 0 straight up): texel (x, y) at y W + x (gpu/env_upload.py). Twin:
// reference/environment.py.
// ============================================================================

#include "texture.glsl"

// atan2(y, x) in (-pi, pi] from a polynomial: atan(t) ~ t P(t^2) on t = min(|x|, |y|) / max(|x|, |y|) in [0, 1]
// (P of degree 6, fitted here by reweighted least squares towards the least maximum error: 3e-7 rad on [0, 1] in
// float32, 5.2e-7 on the whole circle on llvmpipe, tests/test_env_atan.py), then the octant's pi/2 - a, pi - a and
// sign. Mesa's atan(y, x) costs 1.2 times as much (54.6 against 45.5 ms for 32 calls a pixel at 1200 x 800) and
// leaves atan2(0, 0) undefined; here atan2(+-0, 0) = 0, the pole's rule, with no test of its own.
float envAtan2(float y, float x) {
    float ax = abs(x), ay = abs(y);
    float t = min(ax, ay) / max(max(ax, ay), 1e-37), t2 = t * t;
    float x2 = t2 * t2, x4 = x2 * x2;  // Estrin's scheme: three steps deep after t2, where Horner's is six
    float a = t * (((0.9999961256980896 - 0.3331736922264099 * t2) + x2 * (0.19807815551757812 - 0.1323334276676178 * t2))
                   + x4 * ((0.07962368428707123 - 0.033604227006435394 * t2) + x2 * 0.00681179529055953));
    a = ay > ax ? 1.5707963267948966 - a : a;
    a = x < 0.0 ? 3.141592653589793 - a : a;
    return y < 0.0 ? -a : a;
}

#if HAS_ENV_MAP
uniform samplerBuffer uEnvMap;  // unit 9
uniform ivec2 uEnvSize;          // (W, H)
uniform float uEnvIntensity;
uniform vec2 uEnvRotation;   // (cos r, sin r) of [sky] rotation, formed in float64 on the host

// Private copies, made once per fragment by envBegin() (skyBegin): inside the ray loop llvmpipe reads a uniform
// again at every use (docs/performance.md, "Uniform reads"). One-element arrays, as sky.glsl's.
vec3 gEnvRot[1];  // (cos r, sin r, intensity)
ivec2 gEnvSize[1];

void envBegin() {
    gEnvRot[0] = vec3(uEnvRotation, uEnvIntensity);
    gEnvSize[0] = uEnvSize;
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
    float phi = envAtan2(dp.z, dp.x);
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
    int r0 = y0 * size.x, r1 = y1 * size.x;
    vec3 top = mix(texelFetch(uEnvMap, r0 + x0).rgb, texelFetch(uEnvMap, r0 + x1).rgb, f.x);
    vec3 bottom = mix(texelFetch(uEnvMap, r1 + x0).rgb, texelFetch(uEnvMap, r1 + x1).rgb, f.x);
    return mix(top, bottom, f.y);
}

// intensity * E(d).
rvec3 environment(rvec3 d) {
    return rvec3(gEnvRot[0].z * envBilinear(envUv(vec3(d))));
}
#endif
