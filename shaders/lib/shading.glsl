// ============================================================================
// Shading: sky, the local term, and L = (1-tau)(1-k) local + [(1-tau)k + tau F] L_r
// + tau (1-F) L_t evaluated with an explicit stack (docs/model.md, "Radiance along a ray").
// ============================================================================

rvec3 sky(rvec3 d) {
    return uSkyHorizon + (uSkyZenith - uSkyHorizon) * max(d.y, 0.0);
}

struct Surface {
    rvec3 p;        // hit point (camera space)
    rvec3 n;        // outward normal
    rvec3 rho;      // colour
    real kr;      // Schlick F0
    real tau;     // transparency
    rvec3 sigma_a;  // absorption
    real eta;     // index of refraction
};

rvec3 planeColor(int j, rvec3 p) {
    rvec3 rho = uPlaneColor[j].rgb;
#if HAS_CHECKER
    real s = uPlaneChecker[j].w;
    if (s > 0.0) {
        rvec2 uv = rvec2(dot(p, uPlaneTangent[j]), dot(p, uPlaneBitangent[j])) + uPlaneUV[j];
        rvec2 cell = floor(uv / s);
        if (mod(cell.x + cell.y, 2.0) != 0.0) rho = uPlaneChecker[j].rgb;
    }
#endif
    return rho;
}

Surface surfaceAt(Hit h, rvec3 ro, rvec3 rd) {
    Surface s;
    rvec3 p = ro + h.t * rd;  // eq. (1)
    if (isSphere(h.id)) {
        rvec4 sph = sphereGeom(h.id);
        s.n = sphNormal(p, sph);
        s.p = sph.xyz + sph.w * s.n;  // re-projected onto the surface
        rvec4 color = sphereColor(h.id);
        rvec4 medium = sphereMedium(h.id);
        s.rho = color.rgb;
        s.kr = color.w;
        s.tau = sphereTau(h.id);
        s.sigma_a = medium.xyz;
        s.eta = medium.w;
    }
#if HAS_PLANES
    else {
        int j = h.id - SPHERE_CAP;
        s.n = uPlaneGeom[j].xyz;
        s.p = p;
        s.rho = planeColor(j, p);
        s.kr = uPlaneColor[j].w;
        s.tau = 0.0;
        s.sigma_a = rvec3(0.0);
        s.eta = 1.0;
    }
#endif
    return s;
}

// Rays traced by this fragment (closest-hit and shadow queries), written to alpha for the benchmark,
// and the deepest depth at which a surface was hit (-1: the primary ray saw the sky).
real gRayCount = 0.0;
int gMaxDepth = -1;

#if HAS_AREA_LIGHTS
uniform real uLightRadius[LIGHT_CAP];  // 0: a point light
#endif
#if HAS_INDIRECT
uniform bool uIndirect;
#endif

// Where light l is sampled from p: its centre, or a point uniform on the disc of radius R facing p.
rvec3 lightPoint(int l, rvec3 p) {
    rvec3 c = uLightPos[l];
#if HAS_AREA_LIGHTS
    real R = uLightRadius[l];
    if (R > 0.0) {
        rvec3 t, b;
        basis(normalize(c - p), t, b);
        rvec2 d = R * sampleDisk();
        c += d.x * t + d.y * b;
    }
#endif
    return c;
}

// ambient + sum_l T_l color_l max(0, n_f . w_l); lights behind the surface trace no shadow ray.
rvec3 irradiance(rvec3 p, rvec3 nf, int id, bool inside) {
    rvec3 E = uAmbient;
#if HAS_LIGHTS
    for (int l = 0; l < LIGHT_COUNT; ++l) {
        rvec3 toLight = lightPoint(l, p) - p;
        real dist = length(toLight);
        rvec3 wl = toLight / dist;
        real cosL = dot(nf, wl);
        if (!(cosL > 0.0)) continue;  // also skips a light at p itself (0/0 = NaN), as the reference does
        // A shadow ray leaving through the inside of its sphere goes into it.
        gRayCount += 1.0;
        E += shadowTransmittance(p, wl, dist, id, inside) * uLightColor[l] * cosL;
    }
#endif
    return E;
}

// One diffuse bounce: sky, or the local term (without indirect) of what a cosine-sampled ray hits.
rvec3 indirectLight(rvec3 p, rvec3 nf, int id, bool inside) {
    rvec3 w = sampleCosine(nf);
    gRayCount += 1.0;
    Hit h = closestHit(p, w, id, inside, false);
    if (h.id == NO_PRIM) return sky(w);
    Surface s = surfaceAt(h, p, w);
    real dn = dot(w, s.n);
    bool hitInside = dn > 0.0 && isSphere(h.id);
    rvec3 L = s.rho * irradiance(s.p, dn > 0.0 ? -s.n : s.n, h.id, hitInside);
#if HAS_ABSORPTION
    if (hitInside) L *= beerLambert(s.sigma_a, h.t);
#endif
    return L;
}

// local = rho (ambient + direct light [+ one-bounce indirect]).
rvec3 localTerm(Surface s, rvec3 nf, int id, bool inside) {
    rvec3 E = irradiance(s.p, nf, id, inside);
#if HAS_INDIRECT
    if (uIndirect) E += indirectLight(s.p, nf, id, inside);
#endif
    return s.rho * E;
}

struct Ray {
    rvec3 ro;
    rvec3 rd;
    rvec3 weight;  // product of the branch weights along the path
    int depth;    // depth of the hit this ray will make
    int from;     // primitive it was spawned on (same-primitive rule)
    bool into;    // whether it goes into the sphere `from`
};

// Branches whose weight stays below uPruneWeight are not traced: their radiance is at most
// weight * Lmax (L is a weighted mean of local terms and sky, see docs/performance.md).
uniform real uPruneWeight;

bool worthTracing(rvec3 weight) {
    return max(weight.r, max(weight.g, weight.b)) >= uPruneWeight;
}

// The tree is walked depth first: the reflected child continues in registers, a refracted
// sibling waits on a small stack (at most one per depth), so opaque scenes need no stack.
// Both children are formed with selects; only pushing a second one branches.
rvec3 radiance(rvec3 ro, rvec3 rd) {
    rvec3 L = rvec3(0.0);
#if HAS_TRANSPARENT && MAX_BOUNCES_CAP > 0
    Ray stack[MAX_BOUNCES_CAP];
    int sp = 0;
#endif
    Ray ray = Ray(ro, rd, rvec3(1.0), 0, NO_PRIM, false);
    Hit h = closestHit(ro, rd, NO_PRIM, false, true);  // primary ray outside the loop: `primary` is a literal
    for (;;) {
        if (ray.depth > 0) h = closestHit(ray.ro, ray.rd, ray.from, ray.into, false);
        gRayCount += 1.0;
        bool haveNext = false;
        Ray next;
        if (h.id == NO_PRIM) {
            L += ray.weight * sky(ray.rd);
        } else {
            gMaxDepth = max(gMaxDepth, ray.depth);
            Surface s = surfaceAt(h, ray.ro, ray.rd);
            real dn = dot(ray.rd, s.n);
            bool sphereHit = isSphere(h.id);
            bool inside = dn > 0.0 && sphereHit;  // planes are two-sided: no inside
            rvec3 nf = dn > 0.0 ? -s.n : s.n;
            real cosTheta = abs(dn);
            rvec3 w = ray.weight;
#if HAS_ABSORPTION
            if (inside) w *= beerLambert(s.sigma_a, h.t);  // eq. (12)
#endif
#if HAS_REFLECTIVE
            real k = s.kr > 0.0 ? frSchlick(s.kr, cosTheta) : 0.0;
#else
            real k = 0.0;
#endif
#if HAS_TRANSPARENT
            real F = s.tau > 0.0 ? frDielectric(-dn, s.eta) : 0.0;
#else
            real F = 0.0;
#endif
            real wLocal = (1.0 - s.tau) * (1.0 - k);
            if (wLocal > 0.0) L += w * wLocal * localTerm(s, nf, h.id, inside);
#if MAX_BOUNCES_CAP > 0
            bool deeper = ray.depth < MAX_BOUNCES;
            rvec3 wR = w * ((1.0 - s.tau) * k + s.tau * F);
            bool reflects = deeper && worthTracing(wR);
            next = Ray(s.p, reflect(ray.rd, s.n), wR, ray.depth + 1, h.id, inside);
            haveNext = reflects;
#if HAS_TRANSPARENT
            rvec3 wT = w * (s.tau * (1.0 - F));
            rvec3 dt;
            bool bends = refractDir(-ray.rd, s.n, s.eta, dt);
            bool refracts = deeper && worthTracing(wT) && bends;
            Ray refracted = Ray(s.p, dt, wT, ray.depth + 1, h.id, sphereHit && !inside);
            if (reflects && refracts) stack[sp++] = refracted;
            next = reflects ? next : refracted;
            haveNext = reflects || refracts;
#endif
#endif
        }
        if (!haveNext) {
#if HAS_TRANSPARENT && MAX_BOUNCES_CAP > 0
            if (sp == 0) break;
            next = stack[--sp];
#else
            break;
#endif
        }
        ray = next;
    }
    return L;
}
