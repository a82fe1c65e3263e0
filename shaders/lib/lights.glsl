// ============================================================================
// Lights: local = rho (ambient + sum_l T_l color_l max(0, n_f . w_l) [+ one-bounce indirect])
// (docs/model.md, "Local term" and "Sampling").
// ============================================================================

#if HAS_AREA_LIGHTS
uniform real uLightRadius[LIGHT_CAP];  // 0: a point light
#endif
#if HAS_INDIRECT
uniform bool uIndirect;
#endif

// Private copies of the light uniforms, made once per fragment by lightsBegin(): the light loop does
// not unroll, and llvmpipe reads uLightPos[l] at the loop's index l lane by lane (8 loads and a bounds
// check per component); selects over the copies at literal indices cost less (docs/performance.md,
// "Uniform reads").
#define LIGHT_COPIES (!COUNTS_ARE_UNIFORMS)
#if LIGHT_COPIES
rvec3 gLightPos[LIGHT_CAP];
rvec3 gLightColor[LIGHT_CAP];
void lightsBegin() {
    for (int l = 0; l < LIGHT_COUNT; ++l) {
        gLightPos[l] = uLightPos[l];
        gLightColor[l] = uLightColor[l];
    }
}
rvec3 lightPos(int l) {
    rvec3 v = gLightPos[0];
    for (int k = 1; k < LIGHT_COUNT; ++k) v = l == k ? gLightPos[k] : v;
    return v;
}
rvec3 lightColor(int l) {
    rvec3 v = gLightColor[0];
    for (int k = 1; k < LIGHT_COUNT; ++k) v = l == k ? gLightColor[k] : v;
    return v;
}
#else
void lightsBegin() {}
rvec3 lightPos(int l) { return uLightPos[l]; }
rvec3 lightColor(int l) { return uLightColor[l]; }
#endif

// Where light l is sampled from p: its centre, or a point uniform on the disc of radius R facing p.
rvec3 lightPoint(int l, rvec3 p) {
    rvec3 c = lightPos(l);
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
// `spawn` is the surface at p: a shadow ray leaving through the inside of its sphere goes into it.
rvec3 irradiance(rvec3 p, rvec3 nf, Spawn spawn) {
    rvec3 E = uAmbient;
#if HAS_LIGHTS
    // do-while: llvmpipe runs the body of a loop that tests first once more, for no lane
    // (docs/performance.md, "Optimisation log"); the general shader's count may be 0.
    shadowFrom(p);  // what the shadow rays from p share (lib/query.glsl)
    int l = 0;
#if COUNTS_ARE_UNIFORMS
    if (LIGHT_COUNT > 0)
#endif
    do {
        rvec3 toLight = lightPoint(l, p) - p;
        real dist = length(toLight);
        rvec3 wl = toLight / dist;
        real cosL = dot(nf, wl);
        if (!(cosL > 0.0)) continue;  // also skips a light at p itself (0/0 = NaN), as the reference does
        gRayCount += 1.0;
        E += shadowTransmittance(p, wl, dist, spawn) * lightColor(l) * cosL;
    } while (++l < LIGHT_COUNT);
#endif
#if HAS_ENV_LIGHT
    shadowFrom(p);  // (again: without lights it was not formed)
    E += envIrradiance(p, nf, spawn);  // image-based lighting (lib/env_light.glsl)
#endif
    return E;
}

// One diffuse bounce: sky, or the local term (without indirect) of what a cosine-sampled ray hits.
rvec3 indirectLight(rvec3 p, rvec3 nf, Spawn spawn) {
    rvec3 w = sampleCosine(nf);
    gRayCount += 1.0;
    Hit h = closestHit(p, w, spawn, false);
    if (h.id == NO_PRIM) return sky(w);
    Surface s = surfaceAt(h, p, w);
    real dn = dot(w, s.n);
#if SHADES_MESHES
    bool hitInside = dn > 0.0 && (isSphere(h.id) || isMesh(h.id));
#else
    bool hitInside = dn > 0.0 && isSphere(h.id);
#endif
#if HAS_TERMINATOR
    rvec3 L = s.rho * irradiance(s.pShadow, dn > 0.0 ? -s.n : s.n, SHADOW_LEAVING(h.id, hitInside, s));
#else
    rvec3 L = s.rho * irradiance(s.p, dn > 0.0 ? -s.n : s.n, LEAVING(h.id, hitInside, s));
#endif
#if HAS_ABSORPTION
    if (hitInside) L *= beerLambert(s.sigma_a, h.t);
#endif
    return L;
}

// local = rho (ambient + direct light [+ one-bounce indirect]).
rvec3 localTerm(Surface s, rvec3 nf, Spawn spawn) {
    rvec3 E = irradiance(s.p, nf, spawn);
#if HAS_INDIRECT
    if (uIndirect) E += indirectLight(s.p, nf, spawn);
#endif
    return s.rho * E;
}

#if HAS_TERMINATOR
// localTerm with the direct light's shadow rays from s.pShadow (the terminator offset of a smooth mesh hit).
rvec3 localTermFrom(Surface s, rvec3 nf, Spawn spawn, Spawn shadowSpawn) {
    rvec3 E = irradiance(s.pShadow, nf, shadowSpawn);
#if HAS_INDIRECT
    if (uIndirect) E += indirectLight(s.p, nf, spawn);
#endif
    return s.rho * E;
}
#endif
