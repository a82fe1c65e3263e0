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
    return sphC(ro, sphereGeom(i));
#else
    return primary ? sphereHostC(i) : sphC(ro, sphereGeom(i));
#endif
}

// Sphere i against the closest hit so far, under the same-primitive rule.
void closestSphere(int i, rvec3 ro, rvec3 rd, int from, bool into, bool primary, inout Hit h) {
    bool own = (i == from);
    if (own && !into) return;
    rvec2 t = sphIntersect(ro, rd, sphereGeom(i), sphereC(i, ro, primary));
    real ti = (own || t.x <= 0.0) ? t.y : t.x;
    if (ti > 0.0 && ti < h.t) h = Hit(ti, i);
}

// Multiplies T by sphere i's transmittance tau exp(-sigma chord) along p + t wl, 0 < t < dist;
// false once nothing can pass (an opaque sphere on the segment).
bool shadowSphere(int i, rvec3 p, rvec3 wl, real dist, int from, bool into, inout rvec3 T) {
    bool own = (i == from);
    if (own && !into) return true;
    rvec4 sph = sphereGeom(i);
    rvec3 f = p - sph.xyz;
    real c = dot(f, f) - sph.w * sph.w;
    if (!own && c > 0.0 && dot(f, wl) > 0.0) return true;  // outside and receding: cannot cross
    rvec2 t = sphIntersect(p, wl, sph, c);
    real t0 = own ? real(0.0) : max(t.x, real(0.0));
    real chord = min(t.y, dist) - t0;
    if (chord <= 0.0 || t.y < 0.0) return true;
#if HAS_TRANSPARENT
    real tau = sphereTau(i);
    if (tau == 0.0) return false;
#if HAS_ABSORPTION
    T *= tau * rexp(-sphereMedium(i).xyz * chord);
#else
    T *= tau;
#endif
    return max(T.r, max(T.g, T.b)) > 0.0;
#else
    return false;
#endif
}

#if USE_BVH
#include "bvh.glsl"
#endif

Hit closestHit(rvec3 ro, rvec3 rd, int from, bool into, bool primary) {
    Hit h = Hit(real(1e30), NO_PRIM);
#if USE_BVH
    bvhClosest(ro, rd, from, into, primary, h);
#else
    for (int i = 0; i < SPHERE_COUNT; ++i) closestSphere(i, ro, rd, from, into, primary, h);
#endif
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
// or opaque sphere (the search stops at the first opaque occluder).
rvec3 shadowTransmittance(rvec3 p, rvec3 wl, real dist, int from, bool into) {
#if HAS_PLANES
    for (int j = 0; j < PLANE_COUNT; ++j) {
        if (planeId(j) == from) continue;
        real t = plaIntersect(p, wl, uPlaneGeom[j]);
        if (t > 0.0 && t < dist) return rvec3(0.0);
    }
#endif
    rvec3 T = rvec3(1.0);
#if USE_BVH
    if (!bvhShadow(p, wl, dist, from, into, T)) return rvec3(0.0);
#else
    for (int i = 0; i < SPHERE_COUNT; ++i) {
        if (!shadowSphere(i, p, wl, dist, from, into, T)) return rvec3(0.0);
    }
#endif
    return T;
}
