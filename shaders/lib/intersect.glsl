// ============================================================================
// Intersectors in Inigo Quilez's form, one per primitive.
// Selects, not branches: cheaper on SIMD drivers (docs/performance.md, "Optimisation log").
// ============================================================================

// Ray/sphere, eqs. (2)-(4) with unit rd. sph = (centre, radius); c = |ro - C|^2 - r^2.
// Discriminant in the Hearn-Baker form r^2 - |f - (f.d)d|^2 (Ray Tracing Gems ch. 7)
// where that is the better conditioned of the two, else b'^2 - c; stable root pair
// q = -b' - sign(b') sqrt(disc), roots c/q and q (Press et al.).
// Returns (tNear, tFar), or (-1, -1) on a miss.
rvec2 sphIntersectFrom(rvec3 f, rvec3 rd, real r, real c) {
    real b = dot(f, rd);
    real r2 = r * r;
#if NAIVE_INTERSECT
    real disc = b * b - c;                      // textbook: cancels for small far spheres
    if (disc < 0.0) return rvec2(-1.0);
    real s = sqrt(disc);
    return rvec2(-b - s, -b + s);
#else
    rvec3 fd = f - b * rd;
    real disc = (b * b >= r2) ? r2 - dot(fd, fd) : b * b - c;
    real q = -b - (b >= 0.0 ? 1.0 : -1.0) * sqrt(max(disc, real(0.0)));
    real t0 = c / q;  // q == 0 (ro on the surface, tangent) is selected away below
    rvec2 t = t0 < q ? rvec2(t0, q) : rvec2(q, t0);
    t = q == 0.0 ? rvec2(0.0) : t;
    return disc < 0.0 ? rvec2(-1.0) : t;
#endif
}

rvec2 sphIntersect(rvec3 ro, rvec3 rd, rvec4 sph, real c) {
    return sphIntersectFrom(ro - sph.xyz, rd, sph.w, c);
}

real sphC(rvec3 ro, rvec4 sph) {
    rvec3 f = ro - sph.xyz;
    return dot(f, f) - sph.w * sph.w;
}

// Any-hit for shadow rays against an opaque sphere: does ro + t rd, 0 <= t <= tMax, come closer
// to the centre than the radius?  The segment's closest point decides, so no root is needed:
// |f + clamp(-f.d, 0, tMax) d|^2 < r^2 with f = ro - C (the Hearn-Baker form of RTG ch. 7).
bool sphOccludesFrom(rvec3 f, rvec3 rd, real tMax, real r) {
    rvec3 g = f + clamp(-dot(f, rd), real(0.0), tMax) * rd;
    return dot(g, g) < r * r;
}

bool sphOccludes(rvec3 ro, rvec3 rd, real tMax, rvec4 sph) {
    return sphOccludesFrom(ro - sph.xyz, rd, tMax, sph.w);
}

// Outward unit normal at p on the sphere.
rvec3 sphNormal(rvec3 p, rvec4 sph) {
    return normalize(p - sph.xyz);
}

// Ray/plane, eq. (7): t = -(N.ro + w) / (N.rd); -1 when the ray runs parallel.
real plaIntersect(rvec3 ro, rvec3 rd, rvec4 pla) {
    real denom = dot(pla.xyz, rd);
    real t = -(dot(pla.xyz, ro) + pla.w) / denom;
    return denom == 0.0 ? real(-1.0) : t;
}
