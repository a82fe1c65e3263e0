// ============================================================================
// Probe shaders (raytracer/probes.py, `python -m raytracer.bench --suite probes`): the least code
// that does the work of one stage of `--suite profile`, over the same scene and camera. Each is a
// floor for its stage: the tracer's stage should cost at most twice its probe (docs/performance.md).
// Same uniforms as the tracer (camera-relative positions); no same-primitive rule, an offset instead.
// ============================================================================

uniform vec3 uCamForward;
uniform vec3 uCamRight;
uniform vec3 uCamUp;
uniform float uTanHalfFov;
uniform vec2 uResolution;
uniform vec3 uSkyZenith;
uniform vec3 uSkyHorizon;
uniform vec3 uAmbient;
uniform float uPruneWeight;

uniform vec4 uSphereGeom[SPHERE_CAP];    // centre - camera, radius
uniform vec4 uSphereColor[SPHERE_CAP];   // rho, k_r
uniform vec4 uSphereMedium[SPHERE_CAP];  // sigma_a, eta
uniform float uSphereTau[SPHERE_CAP];
uniform vec4 uPlaneGeom[PLANE_CAP];      // unit normal, w
uniform vec4 uPlaneColor[PLANE_CAP];     // rho, k_r
uniform vec3 uLightPos[LIGHT_CAP];       // light - camera
uniform vec3 uLightColor[LIGHT_CAP];

out vec4 fragColor;

const float EPS = 1e-3;  // offset of secondary and shadow rays off their surface
float gRays = 0.0;       // rays traced, written to alpha as the tracer does

vec3 cameraRay() {
    vec2 ndc = 2.0 * gl_FragCoord.xy / uResolution - 1.0;
    return normalize(uCamForward + ndc.x * (uResolution.x / uResolution.y) * uTanHalfFov * uCamRight
                     + ndc.y * uTanHalfFov * uCamUp);
}

vec3 sky(vec3 d) {
    return uSkyHorizon + (uSkyZenith - uSkyHorizon) * max(d.y, 0.0);
}

// Closest hit over every sphere and plane: t, and id (spheres 0.., planes SPHERE_COUNT.., -1 none).
void closest(vec3 ro, vec3 rd, out float t, out int id) {
    t = 1e30;
    id = -1;
    gRays += 1.0;
    for (int i = 0; i < SPHERE_COUNT; ++i) {
        vec3 f = ro - uSphereGeom[i].xyz;
        float b = dot(f, rd);
        float h = b * b - (dot(f, f) - uSphereGeom[i].w * uSphereGeom[i].w);
        float s = sqrt(max(h, 0.0));
        float ti = -b - s > EPS ? -b - s : -b + s;
        bool ok = h >= 0.0 && ti > EPS && ti < t;
        t = ok ? ti : t;
        id = ok ? i : id;
    }
    for (int j = 0; j < PLANE_COUNT; ++j) {
        float tj = -(dot(uPlaneGeom[j].xyz, ro) + uPlaneGeom[j].w) / dot(uPlaneGeom[j].xyz, rd);
        bool ok = tj > EPS && tj < t;
        t = ok ? tj : t;
        id = ok ? SPHERE_COUNT + j : id;
    }
}

// Whether anything lies on p + t wl, 0 < t < dist (every sphere treated as opaque).
bool occluded(vec3 p, vec3 wl, float dist) {
    gRays += 1.0;
    bool hit = false;
    for (int j = 0; j < PLANE_COUNT; ++j) {
        float tj = -(dot(uPlaneGeom[j].xyz, p) + uPlaneGeom[j].w) / dot(uPlaneGeom[j].xyz, wl);
        hit = hit || (tj > 0.0 && tj < dist);
    }
    for (int i = 0; i < SPHERE_COUNT; ++i) {
        vec3 f = p - uSphereGeom[i].xyz;
        vec3 g = f + clamp(-dot(f, wl), 0.0, dist) * wl;
        hit = hit || dot(g, g) < uSphereGeom[i].w * uSphereGeom[i].w;
    }
    return hit;
}

// ambient + the lights in front of the surface that nothing blocks.
vec3 irradiance(vec3 p, vec3 n) {
    vec3 E = uAmbient;
    for (int l = 0; l < LIGHT_COUNT; ++l) {
        vec3 toLight = uLightPos[l] - p;
        float dist = length(toLight);
        vec3 wl = toLight / dist;
        float c = dot(n, wl);
        if (!(c > 0.0)) continue;
        if (!occluded(p, wl, dist)) E += uLightColor[l] * c;
    }
    return E;
}

// Hit point data for id: normal, albedo, k_r, tau, eta (material by dynamic index).
void material(int id, vec3 p, out vec3 n, out vec4 color, out float tau, out float eta) {
    if (id < SPHERE_COUNT) {
        n = normalize(p - uSphereGeom[id].xyz);
        color = uSphereColor[id];
        tau = uSphereTau[id];
        eta = uSphereMedium[id].w;
    } else {
        n = uPlaneGeom[id - SPHERE_COUNT].xyz;
        color = uPlaneColor[id - SPHERE_COUNT];
        tau = 0.0;
        eta = 1.0;
    }
}
