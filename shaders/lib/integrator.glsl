// ============================================================================
// The integrator: L = (1-tau)(1-k) local + [(1-tau)k + tau F] L_r + tau (1-F) L_t
// evaluated with an explicit stack (docs/model.md, "Radiance along a ray").
// ============================================================================

// The deepest depth at which a surface was hit (-1: the primary ray saw the sky), for the bounces view.
int gMaxDepth = -1;

struct Ray {
    rvec3 ro;
    rvec3 rd;
    rvec3 weight;  // product of the branch weights along the path
    int depth;     // depth of the hit this ray will make
    Spawn spawn;   // the surface it leaves (same-primitive rule)
};

// Branches whose weight stays below uPruneWeight are not traced: their radiance is at most
// weight * Lmax (L is a weighted mean of local terms and sky, see docs/performance.md).
uniform real uPruneWeight;

bool worthTracing(rvec3 weight) {
    return max(weight.r, max(weight.g, weight.b)) >= uPruneWeight;
}

// The three branch weights of the ray tree at surface s, hit with dn = d . n: local (1-tau)(1-k),
// reflected (1-tau)k + tau F, refracted tau(1-F); Schlick k at cos = |dn|, Fresnel F, eqs. (8)-(11).
void branchWeights(Surface s, real dn, out real wLocal, out real wR, out real wT) {
#if HAS_REFLECTIVE
    real k = s.kr > 0.0 ? frSchlick(s.kr, abs(dn)) : 0.0;
#else
    real k = 0.0;
#endif
#if SHADES_GLASS && HAS_MESH_MATERIALS
    // a thin wall is entered from whichever side the ray comes (glTF KHR_materials_transmission): F at |d.n|
    real F = s.tau > 0.0 ? frDielectric(s.thin ? abs(dn) : -dn, s.eta) : 0.0;
#elif SHADES_GLASS
    real F = s.tau > 0.0 ? frDielectric(-dn, s.eta) : 0.0;
#else
    real F = 0.0;
#endif
    wLocal = (1.0 - s.tau) * (1.0 - k);
    wR = (1.0 - s.tau) * k + s.tau * F;
    wT = s.tau * (1.0 - F);
}

// Whether a hit on primitive id shades nothing: its local weight (1-tau)(1-k) is 0 at every angle, for clear
// glass (tau = 1) or a perfect mirror (k_r = 1, so Schlick's k = 1). A leaf ray (depth MAX_BOUNCES: it has no
// children) that ends there adds nothing to L, so the search goes on without the shading pass it would take:
// the same L to the bit, and in the glass of a deep tree many fewer passes (docs/performance.md).
bool shadesNothing(int id) {
#if KNOWN_GLASS
    if (isSphere(id)) return ((DARK_SPHERES >> id) & 1) != 0;  // literals of ShaderConfig.dark_spheres
#else
    if (isSphere(id)) return sphereTau(id) == 1.0 || sphereColor(id).w == 1.0;
#endif
#if HAS_PLANES && KNOWN_GLASS
    int j = id - SPHERE_CAP;
    return j >= 0 && j < PLANE_COUNT && ((DARK_PLANES >> j) & 1) != 0;
#elif HAS_PLANES
    int j = id - SPHERE_CAP;
    return j >= 0 && j < PLANE_COUNT && PLANE_COLOR(j).w == 1.0;
#else
    return false;
#endif
}

// The tree is walked depth first: the reflected child continues in registers, a refracted
// sibling waits on a small stack (at most one per depth), so opaque scenes need no stack.
// Both children are formed with selects; only pushing a second one branches. Each iteration
// shades one surface: a ray that leaves the scene adds its sky in the search for the next ray
// and takes no iteration (llvmpipe runs the whole loop body for all 8 lanes of a SIMD group
// while any lane needs it, and `if` does not skip code there: docs/performance.md).
// One site for the map's lookup (below), where primary rays can hit something (a sky tile's cannot).
#define SKY_IN_SEARCH (HAS_ENV_MAP && MAX_BOUNCES_CAP > 0 && (PRIMARY_SPHERES != 0 || PRIMARY_PLANES != 0 || SHADES_MESHES))

rvec3 radiance(rvec3 ro, rvec3 rd) {
    rvec3 L = rvec3(0.0);
#if SHADES_GLASS && MAX_BOUNCES_CAP > 0
    Ray stack[MAX_BOUNCES_CAP];
    int sp = 0;
#endif
    Ray ray = Ray(ro, rd, rvec3(1.0), 0, FROM_CAMERA);
    Hit h = closestHit(ro, rd, FROM_CAMERA, true);  // primary ray outside the loop: `primary` is a literal
    gRayCount += 1.0;
#if SKY_IN_SEARCH
    // The map's lookup is dear and `if` skips no code on llvmpipe, so it keeps one site, the search's below: a
    // primary ray that leaves the scene shades nothing in the first iteration (on a valid id: its values are
    // unused) and is the search's first ray, whose hit is known to be none. L = 0 + 1 E(d) = E(d) exactly.
    bool primarySky = h.id == NO_PRIM;
    if (primarySky) h.id = SPHERE_CAP;
#else
    if (h.id == NO_PRIM) return sky(rd);
#endif
    for (;;) {
#if SKY_IN_SEARCH
        if (!primarySky) gMaxDepth = max(gMaxDepth, ray.depth);
#else
        gMaxDepth = max(gMaxDepth, ray.depth);
#endif
        Surface s = surfaceAt(h, ray.ro, ray.rd);
        real dn = dot(ray.rd, s.n);
        bool sphereHit = isSphere(h.id);
#if SHADES_MESHES
        // a mesh hit from behind: inside if it is glass (closed); opaque ones shade two-sided all the same
        bool inside = dn > 0.0 && (sphereHit || isMesh(h.id));
#else
        bool inside = dn > 0.0 && sphereHit;  // planes are two-sided: no inside
#endif
        rvec3 nf = dn > 0.0 ? -s.n : s.n;
        rvec3 w = ray.weight;
#if SHADES_GLASS && HAS_ABSORPTION
        if (inside) w *= beerLambert(s.sigma_a, h.t);  // eq. (12)
#endif
        real wLocal, wR, wT;
        branchWeights(s, dn, wLocal, wR, wT);
#if SKY_IN_SEARCH
        if (primarySky) wLocal = wR = wT = 0.0;
#endif
#if HAS_TERMINATOR
        if (wLocal > 0.0) L += w * wLocal * localTermFrom(s, nf, LEAVING(h.id, inside, s), SHADOW_LEAVING(h.id, inside, s));
#else
        if (wLocal > 0.0) L += w * wLocal * localTerm(s, nf, LEAVING(h.id, inside, s));
#endif
#if MAX_BOUNCES_CAP == 0
        break;
#else
        bool deeper = ray.depth < MAX_BOUNCES;
        rvec3 weightR = w * wR;
        bool reflects = deeper && worthTracing(weightR);
        Ray next = Ray(s.p, reflect(ray.rd, s.n), weightR, ray.depth + 1, LEAVING(h.id, inside, s));
        bool haveNext = reflects;
#if SHADES_GLASS
        rvec3 weightT = w * wT;
        rvec3 dt;
        bool bends = refractDir(-ray.rd, s.n, s.eta, dt);
#if HAS_MESH_MATERIALS
        if (s.thin) {  // thin-walled: the transmitted ray goes on in the same direction
            dt = ray.rd;
            bends = true;
        }
#endif
        bool refracts = deeper && worthTracing(weightT) && bends;
        Ray refracted = Ray(s.p, dt, weightT, ray.depth + 1, LEAVING(h.id, sphereHit && !inside, s));
        if (reflects && refracts) stack[sp++] = refracted;
        next = reflects ? next : refracted;
        haveNext = reflects || refracts;
#endif
#if SKY_IN_SEARCH
        if (primarySky) {
            next = Ray(ro, rd, rvec3(1.0), 0, FROM_CAMERA);
            haveNext = true;
        }
#endif
        // The next ray to shade: the child, else the rays waiting on the stack in turn (a spent leaf is not).
        for (;;) {
#if SHADES_GLASS
            if (!haveNext) {
                if (sp == 0) break;
                next = stack[--sp];
            }
#else
            if (!haveNext) break;
#endif
            h = closestHit(next.ro, next.rd, next.spawn, false);
#if SKY_IN_SEARCH
            if (primarySky) h.id = NO_PRIM;  // the primary ray's own hit (traced only with its SIMD group)
            gRayCount += primarySky ? 0.0 : 1.0;
            primarySky = false;
#else
            gRayCount += 1.0;
#endif
            bool escapes = h.id == NO_PRIM;
            bool spent = !escapes && next.depth == MAX_BOUNCES && shadesNothing(h.id);  // a leaf that adds nothing
            if (spent) gMaxDepth = max(gMaxDepth, next.depth);  // as its pass would have
            haveNext = !escapes && !spent;
            if (escapes) L += next.weight * sky(next.rd);
#if SHADES_GLASS
            if (haveNext || sp == 0) break;
#else
            break;
#endif
        }
        if (!haveNext) break;
        ray = next;
#endif
    }
    return L;
}
