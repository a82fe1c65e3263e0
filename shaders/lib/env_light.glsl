// ============================================================================
// Image-based lighting (docs/model.md, "Image-based lighting"): the estimate of
// (1/pi) integral T(w) Le(w) max(n_f . w, 0) dw from a sample of the map's piecewise-constant distribution
// and a cosine sample, combined by the power heuristic (Veach 1997). The CDFs are R32F buffer textures
// searched exactly with texelFetch: unit 10 the marginal over rows (H + 1 entries), unit 11 each row's
// conditional (W + 1 entries per row, row by row); the pdf is read from the same texels. Twin: raytracer/reference/env_light.py.
// ============================================================================

#if HAS_ENV_LIGHT
uniform samplerBuffer uEnvMarginal;     // unit 10
uniform samplerBuffer uEnvConditional;  // unit 11

#define ENV_MIS 0
#define ENV_MAP 1
#define ENV_COSINE 2
const float ENV_PI = 3.14159265358979;
const float ENV_SHADOW_DISTANCE = 1e30;  // to the sky: as far as closestHit's NO_HIT

float envMarginal(int k) { return texelFetch(uEnvMarginal, k).r; }
float envConditional(int k, int row) { return texelFetch(uEnvConditional, row * (gEnvSize[0].x + 1) + k).r; }

// The row j with cdf(j) <= xi < cdf(j + 1): cdf(0) = 0 <= xi < 1 = cdf(H), so the search keeps
// cdf(lo) <= xi < cdf(hi) and never ends on a row of probability 0.
int envSearchRow(float xi, int rows) {
    int lo = 0, hi = rows;
    while (hi - lo > 1) {
        int mid = (lo + hi) >> 1;
        if (envMarginal(mid) <= xi) lo = mid; else hi = mid;
    }
    return lo;
}

int envSearchColumn(float xi, int columns, int row) {
    int lo = 0, hi = columns;
    while (hi - lo > 1) {
        int mid = (lo + hi) >> 1;
        if (envConditional(mid, row) <= xi) lo = mid; else hi = mid;
    }
    return lo;
}

// p(u, v) on texel (i, j): (cdf_m(j+1) - cdf_m(j)) H (cdf_c(i+1, j) - cdf_c(i, j)) W.
float envPdfUv(int i, int j, ivec2 size) {
    return (envMarginal(j + 1) - envMarginal(j)) * float(size.y)
         * (envConditional(i + 1, j) - envConditional(i, j)) * float(size.x);
}

// p_m(d) = p(u, v) / (2 pi^2 sin theta) of the direction d whose (u, v) is uv = envUv(d); 0 at the poles.
float envPdfAt(vec2 uv, vec3 d) {
    ivec2 size = gEnvSize[0];
    int i = wrapTexel(int(floor(uv.x * float(size.x))), size.x, WRAP_REPEAT);  // u = 1 is column 0
    int j = wrapTexel(int(floor(uv.y * float(size.y))), size.y, WRAP_CLAMP);
    float sinTheta = sqrt(max(0.0, 1.0 - d.y * d.y));  // the rotation is about y: theta is d's
    return sinTheta > 0.0 ? envPdfUv(i, j, size) / (2.0 * ENV_PI * ENV_PI * sinTheta) : 0.0;
}

// The direction of (u, v): d' = (sin th cos ph, cos th, sin th sin ph), th = pi v, ph = 2 pi (u - 1/2), d = Ry(r) d'.
vec3 envDirection(vec2 uv) {
    float theta = ENV_PI * uv.y, phi = 2.0 * ENV_PI * (uv.x - 0.5);
    float s = sin(theta);
    vec3 dp = vec3(s * cos(phi), cos(theta), s * sin(phi));
    vec3 r = gEnvRot[0];  // envBegin's private (cos r, sin r): a uniform is read again at every use on llvmpipe
    return vec3(r.x * dp.x + r.y * dp.z, dp.y, -r.y * dp.x + r.x * dp.z);
}

float powerHeuristic(float a, float b) {
    float a2 = a * a, b2 = b * b;
    return a2 + b2 > 0.0 ? a2 / (a2 + b2) : 0.0;
}

// The irradiance estimate at p with facing normal nf; `spawn` is the surface at p (as for the lights' shadows).
rvec3 envIrradiance(rvec3 p, rvec3 nf, Spawn spawn) {
    ivec2 size = gEnvSize[0];
    float x0 = float(rand()), x1 = float(rand()), x2 = float(rand()), x3 = float(rand());
    int j = envSearchRow(x0, size.y);
    int i = envSearchColumn(x1, size.x, j);
    vec2 uv = vec2((float(i) + x2) / float(size.x), (float(j) + x3) / float(size.y));
    vec3 w1 = envDirection(uv);
    float sin1 = sin(ENV_PI * uv.y);
    float pm1 = sin1 > 0.0 ? envPdfUv(i, j, size) / (2.0 * ENV_PI * ENV_PI * sin1) : 0.0;
    rvec3 w2 = sampleCosine(nf);  // two more numbers
    rvec3 E = rvec3(0.0);
#if ENV_STRATEGY != ENV_COSINE
    float c1 = float(dot(nf, rvec3(w1)));
    if (c1 > 0.0 && pm1 > 0.0) {
        float weight = ENV_STRATEGY == ENV_MIS ? powerHeuristic(pm1, c1 / ENV_PI) : 1.0;
        gRayCount += 1.0;
        rvec3 T = shadowTransmittance(p, rvec3(w1), real(ENV_SHADOW_DISTANCE), spawn);
        E += T * environment(rvec3(w1)) * real(c1 / (ENV_PI * pm1) * weight);
    }
#endif
#if ENV_STRATEGY != ENV_MAP
    float c2 = float(dot(nf, w2));
    if (c2 > 0.0) {
        vec2 uv2 = envUv(vec3(w2));  // once, for its pdf and its E (environment() would form it again)
        float weight = ENV_STRATEGY == ENV_MIS ? powerHeuristic(c2 / ENV_PI, envPdfAt(uv2, vec3(w2))) : 1.0;
        gRayCount += 1.0;
        rvec3 T = shadowTransmittance(p, w2, real(ENV_SHADOW_DISTANCE), spawn);
        E += T * rvec3(gEnvRot[0].z * envBilinear(uv2)) * real(weight);
    }
#endif
    return E;
}
#endif
