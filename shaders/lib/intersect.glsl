// ============================================================================
// Intersectors in Inigo Quilez's form, one per primitive.
// ============================================================================

// Ray/sphere, eqs. (2)-(4) with unit rd. sph = (centre, radius); c = |ro - C|^2 - r^2.
// Discriminant in the Hearn-Baker form r^2 - |f - (f.d)d|^2 (Ray Tracing Gems ch. 7)
// where that is the better conditioned of the two, else b'^2 - c; stable root pair
// q = -b' - sign(b') sqrt(disc), roots c/q and q (Press et al.).
// Returns (tNear, tFar), or (-1, -1) on a miss.
vec2 sphIntersect(vec3 ro, vec3 rd, vec4 sph, float c) {
    vec3 f = ro - sph.xyz;
    float b = dot(f, rd);
    float r2 = sph.w * sph.w;
#if NAIVE_INTERSECT
    float disc = b * b - c;                      // textbook: cancels for small far spheres
    if (disc < 0.0) return vec2(-1.0);
    float s = sqrt(disc);
    return vec2(-b - s, -b + s);
#else
    vec3 fd = f - b * rd;
    float disc = (b * b >= r2) ? r2 - dot(fd, fd) : b * b - c;
    if (disc < 0.0) return vec2(-1.0);
    float q = -b - (b >= 0.0 ? 1.0 : -1.0) * sqrt(disc);
    if (q == 0.0) return vec2(0.0);
    float t0 = c / q;
    return t0 < q ? vec2(t0, q) : vec2(q, t0);
#endif
}

float sphC(vec3 ro, vec4 sph) {
    vec3 f = ro - sph.xyz;
    return dot(f, f) - sph.w * sph.w;
}

// Outward unit normal at p on the sphere.
vec3 sphNormal(vec3 p, vec4 sph) {
    return normalize(p - sph.xyz);
}

// Ray/plane, eq. (7): t = -(N.ro + w) / (N.rd); -1 when the ray runs parallel.
float plaIntersect(vec3 ro, vec3 rd, vec4 pla) {
    float denom = dot(pla.xyz, rd);
    if (denom == 0.0) return -1.0;
    return -(dot(pla.xyz, ro) + pla.w) / denom;
}
