// ============================================================================
// The two scene queries: closest hit, and transmittance of a shadow segment.
// Same-primitive rule (docs/model.md): a ray spawned on primitive `from` ignores it
// when leaving it; when going into sphere `from` it takes only the far root.
// ============================================================================

struct Hit {
    real t;
    int id;  // NO_PRIM on a miss
};

// Constant term of the sphere quadratic; primary rays use the host's float64 value.
real sphereC(int i, rvec3 ro, bool primary) {
#if NAIVE_INTERSECT
    return sphC(ro, uSphereGeom[i]);
#else
    return primary ? uSphereC[i] : sphC(ro, uSphereGeom[i]);
#endif
}

Hit closestHit(rvec3 ro, rvec3 rd, int from, bool into, bool primary) {
    Hit h = Hit(1e30, NO_PRIM);
    for (int i = 0; i < SPHERE_COUNT; ++i) {
        bool own = (i == from);
        if (own && !into) continue;
        rvec2 t = sphIntersect(ro, rd, uSphereGeom[i], sphereC(i, ro, primary));
        real ti = (own || t.x <= 0.0) ? t.y : t.x;
        if (ti > 0.0 && ti < h.t) h = Hit(ti, i);
    }
#if HAS_PLANES
    for (int j = 0; j < PLANE_COUNT; ++j) {
        if (planeId(j) == from) continue;
        real t = plaIntersect(ro, rd, uPlaneGeom[j]);
        if (t > 0.0 && t < h.t) h = Hit(t, planeId(j));
    }
#endif
    return h;
}

// Fraction of a light's colour that reaches p along unit wl over distance dist:
// the product of tau * exp(-sigma * chord) over the spheres crossed; 0 past any plane
// or opaque sphere (the loop stops at the first opaque occluder).
rvec3 shadowTransmittance(rvec3 p, rvec3 wl, real dist, int from, bool into) {
#if HAS_PLANES
    for (int j = 0; j < PLANE_COUNT; ++j) {
        if (planeId(j) == from) continue;
        real t = plaIntersect(p, wl, uPlaneGeom[j]);
        if (t > 0.0 && t < dist) return rvec3(0.0);
    }
#endif
    rvec3 T = rvec3(1.0);
    for (int i = 0; i < SPHERE_COUNT; ++i) {
        bool own = (i == from);
        if (own && !into) continue;
        rvec4 sph = uSphereGeom[i];
        rvec3 f = p - sph.xyz;
        real c = dot(f, f) - sph.w * sph.w;
        if (!own && c > 0.0 && dot(f, wl) > 0.0) continue;  // outside and receding: cannot cross
        rvec2 t = sphIntersect(p, wl, sph, c);
        real t0 = own ? 0.0 : max(t.x, 0.0);
        real chord = min(t.y, dist) - t0;
        if (chord <= 0.0 || t.y < 0.0) continue;
#if HAS_TRANSPARENT
        real tau = uSphereTau[i];
        if (tau == 0.0) return rvec3(0.0);
#if HAS_ABSORPTION
        T *= tau * rexp(-uSphereMedium[i].xyz * chord);
#else
        T *= tau;
#endif
        if (max(T.r, max(T.g, T.b)) == 0.0) return rvec3(0.0);
#else
        return rvec3(0.0);
#endif
    }
    return T;
}
