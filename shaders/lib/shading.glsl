// ============================================================================
// Shading: sky, the local term, and L = (1-tau)(1-k) local + [(1-tau)k + tau F] L_r
// + tau (1-F) L_t evaluated with an explicit stack (docs/model.md, "Radiance along a ray").
// ============================================================================

vec3 sky(vec3 d) {
    return uSkyHorizon + (uSkyZenith - uSkyHorizon) * max(d.y, 0.0);
}

struct Surface {
    vec3 p;        // hit point (camera space)
    vec3 n;        // outward normal
    vec3 rho;      // colour
    float kr;      // Schlick F0
    float tau;     // transparency
    vec3 sigma_a;  // absorption
    float eta;     // index of refraction
};

vec3 planeColor(int j, vec3 p) {
    vec3 rho = uPlaneColor[j].rgb;
#if HAS_CHECKER
    float s = uPlaneChecker[j].w;
    if (s > 0.0) {
        vec2 uv = vec2(dot(p, uPlaneTangent[j]), dot(p, uPlaneBitangent[j])) + uPlaneUV[j];
        vec2 cell = floor(uv / s);
        if (mod(cell.x + cell.y, 2.0) != 0.0) rho = uPlaneChecker[j].rgb;
    }
#endif
    return rho;
}

Surface surfaceAt(Hit h, vec3 ro, vec3 rd) {
    Surface s;
    vec3 p = ro + h.t * rd;  // eq. (1)
    if (isSphere(h.id)) {
        vec4 sph = uSphereGeom[h.id];
        s.n = sphNormal(p, sph);
        s.p = sph.xyz + sph.w * s.n;  // re-projected onto the surface
        s.rho = uSphereColor[h.id].rgb;
        s.kr = uSphereColor[h.id].w;
        s.tau = uSphereTau[h.id];
        s.sigma_a = uSphereMedium[h.id].xyz;
        s.eta = uSphereMedium[h.id].w;
    }
#if HAS_PLANES
    else {
        int j = h.id - SPHERE_CAP;
        s.n = uPlaneGeom[j].xyz;
        s.p = p;
        s.rho = planeColor(j, p);
        s.kr = uPlaneColor[j].w;
        s.tau = 0.0;
        s.sigma_a = vec3(0.0);
        s.eta = 1.0;
    }
#endif
    return s;
}

// Rays traced by this fragment (closest-hit and shadow queries), written to alpha for the benchmark,
// and the deepest depth at which a surface was hit (-1: the primary ray saw the sky).
float gRayCount = 0.0;
int gMaxDepth = -1;

#if HAS_AREA_LIGHTS
uniform float uLightRadius[LIGHT_CAP];  // 0: a point light
#endif
#if HAS_INDIRECT
uniform bool uIndirect;
#endif

// Where light l is sampled from p: its centre, or a point uniform on the disc of radius R facing p.
vec3 lightPoint(int l, vec3 p) {
    vec3 c = uLightPos[l];
#if HAS_AREA_LIGHTS
    float R = uLightRadius[l];
    if (R > 0.0) {
        vec3 t, b;
        basis(normalize(c - p), t, b);
        vec2 d = R * sampleDisk();
        c += d.x * t + d.y * b;
    }
#endif
    return c;
}

// ambient + sum_l T_l color_l max(0, n_f . w_l); lights behind the surface trace no shadow ray.
vec3 irradiance(vec3 p, vec3 nf, int id, bool inside) {
    vec3 E = uAmbient;
#if HAS_LIGHTS
    for (int l = 0; l < LIGHT_COUNT; ++l) {
        vec3 toLight = lightPoint(l, p) - p;
        float dist = length(toLight);
        vec3 wl = toLight / dist;
        float cosL = dot(nf, wl);
        if (cosL <= 0.0) continue;
        // A shadow ray leaving through the inside of its sphere goes into it.
        gRayCount += 1.0;
        E += shadowTransmittance(p, wl, dist, id, inside) * uLightColor[l] * cosL;
    }
#endif
    return E;
}

// One diffuse bounce: sky, or the local term (without indirect) of what a cosine-sampled ray hits.
vec3 indirectLight(vec3 p, vec3 nf, int id, bool inside) {
    vec3 w = sampleCosine(nf);
    gRayCount += 1.0;
    Hit h = closestHit(p, w, id, inside, false);
    if (h.id == NO_PRIM) return sky(w);
    Surface s = surfaceAt(h, p, w);
    float dn = dot(w, s.n);
    bool hitInside = dn > 0.0 && isSphere(h.id);
    vec3 L = s.rho * irradiance(s.p, dn > 0.0 ? -s.n : s.n, h.id, hitInside);
#if HAS_ABSORPTION
    if (hitInside) L *= beerLambert(s.sigma_a, h.t);
#endif
    return L;
}

// local = rho (ambient + direct light [+ one-bounce indirect]).
vec3 localTerm(Surface s, vec3 nf, int id, bool inside) {
    vec3 E = irradiance(s.p, nf, id, inside);
#if HAS_INDIRECT
    if (uIndirect) E += indirectLight(s.p, nf, id, inside);
#endif
    return s.rho * E;
}

struct Ray {
    vec3 ro;
    vec3 rd;
    vec3 weight;  // product of the branch weights along the path
    int depth;    // depth of the hit this ray will make
    int from;     // primitive it was spawned on (same-primitive rule)
    bool into;    // whether it goes into the sphere `from`
};

// Branches whose weight stays below uPruneWeight are not traced: their radiance is at most
// weight * Lmax (L is a weighted mean of local terms and sky, see docs/performance.md).
uniform float uPruneWeight;

bool worthTracing(vec3 weight) {
    return max(weight.r, max(weight.g, weight.b)) >= uPruneWeight;
}

// The tree is walked depth first: the reflected child continues in registers, a refracted
// sibling waits on a small stack (at most one per depth), so opaque scenes need no stack.
vec3 radiance(vec3 ro, vec3 rd) {
    vec3 L = vec3(0.0);
#if HAS_TRANSPARENT && MAX_BOUNCES_CAP > 0
    Ray stack[MAX_BOUNCES_CAP];
    int sp = 0;
#endif
    Ray ray = Ray(ro, rd, vec3(1.0), 0, NO_PRIM, false);
    for (;;) {
        Hit h = closestHit(ray.ro, ray.rd, ray.from, ray.into, ray.depth == 0);
        gRayCount += 1.0;
        bool haveNext = false;
        Ray next;
        if (h.id == NO_PRIM) {
            L += ray.weight * sky(ray.rd);
        } else {
            gMaxDepth = max(gMaxDepth, ray.depth);
            Surface s = surfaceAt(h, ray.ro, ray.rd);
            float dn = dot(ray.rd, s.n);
            bool sphereHit = isSphere(h.id);
            bool inside = dn > 0.0 && sphereHit;  // planes are two-sided: no inside
            vec3 nf = dn > 0.0 ? -s.n : s.n;
            float cosTheta = abs(dn);
            vec3 w = ray.weight;
#if HAS_ABSORPTION
            if (inside) w *= beerLambert(s.sigma_a, h.t);  // eq. (12)
#endif
#if HAS_REFLECTIVE
            float k = s.kr > 0.0 ? frSchlick(s.kr, cosTheta) : 0.0;
#else
            float k = 0.0;
#endif
#if HAS_TRANSPARENT
            float F = s.tau > 0.0 ? frDielectric(-dn, s.eta) : 0.0;
#else
            float F = 0.0;
#endif
            float wLocal = (1.0 - s.tau) * (1.0 - k);
            if (wLocal > 0.0) L += w * wLocal * localTerm(s, nf, h.id, inside);
#if MAX_BOUNCES_CAP > 0
            if (ray.depth < MAX_BOUNCES) {
                vec3 wR = w * ((1.0 - s.tau) * k + s.tau * F);
                if (worthTracing(wR)) {
                    next = Ray(s.p, reflect(ray.rd, s.n), wR, ray.depth + 1, h.id, inside);
                    haveNext = true;
                }
#if HAS_TRANSPARENT
                vec3 wT = w * (s.tau * (1.0 - F));
                vec3 dt;
                if (worthTracing(wT) && refractDir(-ray.rd, s.n, s.eta, dt)) {
                    Ray refracted = Ray(s.p, dt, wT, ray.depth + 1, h.id, sphereHit && !inside);
                    if (haveNext) stack[sp++] = refracted;
                    else next = refracted;
                    haveNext = true;
                }
#endif
            }
#endif
        }
        if (haveNext) {
            ray = next;
            continue;
        }
#if HAS_TRANSPARENT && MAX_BOUNCES_CAP > 0
        if (sp > 0) {
            ray = stack[--sp];
            continue;
        }
#endif
        break;
    }
    return L;
}
