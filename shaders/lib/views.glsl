// ============================================================================
// Debug views (VIEW, compiled in one at a time). RGB is for people; alpha carries the raw value:
// rays traced (shaded), object id (-1 sky), hit distance (-1 sky), deepest bounce, Fresnel term.
// ============================================================================

#define VIEW_SHADED 0
#define VIEW_NORMALS 1
#define VIEW_ID 2
#define VIEW_DISTANCE 3
#define VIEW_BOUNCES 4
#define VIEW_FRESNEL 5

vec3 idColor(int id) {
    uint h = uint(id + 1) * 2654435761u;  // Knuth's multiplicative hash
    return vec3(float((h >> 8) & 255u), float((h >> 16) & 255u), float((h >> 24) & 255u)) / 255.0;
}

vec3 heat(float x) {
    x = clamp(x, 0.0, 1.0);
    return clamp(vec3(1.5 * x, 1.5 * x - 0.5, 3.0 * x - 2.0) + vec3(0.0, 0.0, 0.3 * (1.0 - x)), 0.0, 1.0);
}

vec4 debugView(vec3 ro, vec3 rd) {
#if VIEW == VIEW_BOUNCES
    radiance(ro, rd);
    return vec4(heat(float(gMaxDepth + 1) / float(MAX_BOUNCES + 1)), float(gMaxDepth));
#else
    Hit h = closestHit(ro, rd, NO_PRIM, false, true);
    if (h.id == NO_PRIM) return vec4(0.0, 0.0, 0.0, VIEW == VIEW_FRESNEL ? 0.0 : -1.0);
    Surface s = surfaceAt(h, ro, rd);
#if VIEW == VIEW_NORMALS
    return vec4(0.5 * s.n + 0.5, 1.0);
#elif VIEW == VIEW_ID
    int sceneId = isSphere(h.id) ? h.id : h.id - SPHERE_CAP + SPHERE_COUNT;  // scene order: spheres, then planes
    return vec4(idColor(sceneId), float(sceneId));
#elif VIEW == VIEW_DISTANCE
    return vec4(vec3(1.0 / (1.0 + 0.1 * h.t)), h.t);
#else
    float dn = dot(rd, s.n);
    float f = s.tau > 0.0 ? frDielectric(-dn, s.eta) : (s.kr > 0.0 ? frSchlick(s.kr, abs(dn)) : 0.0);
    return vec4(vec3(f), f);
#endif
#endif
}
