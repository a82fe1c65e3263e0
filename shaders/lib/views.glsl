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
#define VIEW_ALBEDO 6

rvec3 idColor(int id) {
    uint h = uint(id + 1) * 2654435761u;  // Knuth's multiplicative hash
    return rvec3(real((h >> 8) & 255u), real((h >> 16) & 255u), real((h >> 24) & 255u)) / 255.0;
}

rvec3 heat(real x) {
    x = clamp(x, 0.0, 1.0);
    return clamp(rvec3(1.5 * x, 1.5 * x - 0.5, 3.0 * x - 2.0) + rvec3(0.0, 0.0, 0.3 * (1.0 - x)), 0.0, 1.0);
}

rvec4 debugView(rvec3 ro, rvec3 rd) {
#if VIEW == VIEW_BOUNCES
    radiance(ro, rd);
    return rvec4(heat(real(gMaxDepth + 1) / real(MAX_BOUNCES + 1)), real(gMaxDepth));
#else
    Hit h = closestHit(ro, rd, FROM_CAMERA, true);
    if (h.id == NO_PRIM) return rvec4(0.0, 0.0, 0.0, VIEW == VIEW_FRESNEL ? 0.0 : -1.0);
    Surface s = surfaceAt(h, ro, rd);
#if VIEW == VIEW_NORMALS
    return rvec4(0.5 * s.n + 0.5, 1.0);
#elif VIEW == VIEW_ID
    int sceneId = isSphere(h.id) ? sphereSceneId(h.id) : h.id - SPHERE_CAP + SPHERE_COUNT;  // spheres, then planes
#if SHADES_MESHES
    if (isMesh(h.id)) sceneId = SPHERE_COUNT + PLANE_COUNT + meshIndex(h.slot);  // then meshes
#endif
    return rvec4(idColor(sceneId), real(sceneId));
#elif VIEW == VIEW_DISTANCE
    return rvec4(rvec3(1.0 / (1.0 + 0.1 * h.t)), h.t);
#elif VIEW == VIEW_ALBEDO
    return rvec4(s.rho, 1.0);  // the linear rho at the primary hit, unlit (Mitsuba's aov albedo)
#else
    real dn = dot(rd, s.n);
    real f = s.tau > 0.0 ? frDielectric(-dn, s.eta) : (s.kr > 0.0 ? frSchlick(s.kr, abs(dn)) : 0.0);
    return rvec4(rvec3(f), f);
#endif
#endif
}
