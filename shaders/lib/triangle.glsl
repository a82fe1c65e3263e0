// ============================================================================
// Ray/triangle: Woop, Benthin, Wald, "Watertight Ray/Triangle Intersection", JCGT 2(1), 2013,
// with pbrt-v4's error bounds for t and for spawned origins (Pharr, Jakob, Humphreys, PBR 4th ed.
// secs. 6.8.5-6.8.7). Float32 only (the buffer textures hold float32). Twin: raytracer/reference/triangle.py.
//
// Per ray, triRay folds the paper's permutation kx, ky, kz and shear Sx, Sy, Sz into one mat3, so a
// triangle costs three (v - ro) * mat3 and no dynamic vector indexing (which drivers lower to selects
// or scratch memory inside the traversal loop). The paper's double fallback for U, V or W == 0 is not
// available in GLSL 3.30; instead (see the twin's docstring): each edge function is computed with its
// vertices in a canonical order (so the two triangles of an edge get exactly opposite values, FMA or
// not), and an exact 0 is decided by a symbolic perturbation of the ray: exactly one triangle owns it.
// ============================================================================

#define TRI_EPS 5.9604644775390625e-8  // unit roundoff of float32, 2^-24

// pbrt's gamma_n = n u / (1 - n u), the bound on n chained roundings (PBR 4th ed. sec. 6.8.1).
float triGamma(float n) {
    return n * TRI_EPS / (1.0 - n * TRI_EPS);
}

// Shear of Woop et al. sec. 3 as rows e_kx - Sx e_kz, e_ky - Sy e_kz, Sz e_kz (columns of the mat3,
// applied as v * m): kz the dominant axis of rd, kx, ky cyclic after it, swapped if rd[kz] < 0.
mat3 triRay(vec3 rd) {
    vec3 a = abs(rd);
    int kz = a.x > a.y ? (a.x > a.z ? 0 : 2) : (a.y > a.z ? 1 : 2);
    int kx = kz == 2 ? 0 : kz + 1;
    int ky = kx == 2 ? 0 : kx + 1;
    vec3 ez = vec3(equal(ivec3(kz), ivec3(0, 1, 2)));
    float dz = dot(rd, ez);  // one-hot: exact
    int k = kx;
    kx = dz < 0.0 ? ky : kx;  // keeps the winding (the paper's swap)
    ky = dz < 0.0 ? k : ky;
    vec3 ex = vec3(equal(ivec3(kx), ivec3(0, 1, 2)));
    vec3 ey = vec3(equal(ivec3(ky), ivec3(0, 1, 2)));
    return mat3(ex - (dot(rd, ex) / dz) * ez, ey - (dot(rd, ey) / dz) * ez, (1.0 / dz) * ez);
}

// 2D edge function q.x p.y - q.y p.x of p -> q at the origin (the paper's U for p = B, q = C),
// computed with the lexicographically smaller vertex first and negated if that swapped them.
float triEdge(vec2 p, vec2 q) {
    bool swap = p.x > q.x || (p.x == q.x && p.y > q.y);
    vec2 lo = swap ? q : p;
    vec2 hi = swap ? p : q;
    float e = hi.x * lo.y - hi.y * lo.x;
    return swap ? -e : e;
}

// Is the origin inside edge p -> q of a triangle of projected-area sign s?  e == 0: perturb the ray by
// (eps, eps^2), which moves e by eps (q - p).y - eps^2 (q - p).x.
bool triOwns(float e, vec2 p, vec2 q, float s) {
    float ey = q.y - p.y;
    float ex = q.x - p.x;
    bool tie = ey != 0.0 ? ey * s > 0.0 : ex * s < 0.0;
    return e != 0.0 ? e * s > 0.0 : tie;
}

// pbrt-v4's bound on |t - fl(t)| from the largest sheared |x|, |y|, |z| and edge function (sec. 6.8.7).
float triDeltaT(float maxX, float maxY, float maxZ, float maxE, float invDet) {
    float deltaZ = triGamma(3.0) * maxZ;
    float deltaX = triGamma(5.0) * (maxX + maxZ);
    float deltaY = triGamma(5.0) * (maxY + maxZ);
    float deltaE = 2.0 * (triGamma(2.0) * maxX * maxY + deltaY * maxX + deltaX * maxY);
    return 3.0 * (triGamma(3.0) * maxE * maxZ + deltaE * maxZ + deltaZ * maxE) * abs(invDet);
}

// Watertight hit of the ray ro + t rd (ray = triRay(rd)): t > deltaT, or -1 on a miss.
// bary = (b0, b1, b2, s): the hit is b0 v0 + b1 v1 + b2 v2; s = +1 entering (rd . n < 0), -1 leaving.
float triIntersect(vec3 ro, mat3 ray, vec3 v0, vec3 v1, vec3 v2, out vec4 bary) {
    vec3 a = (v0 - ro) * ray;
    vec3 b = (v1 - ro) * ray;
    vec3 c = (v2 - ro) * ray;
    float u = triEdge(b.xy, c.xy);  // the paper's U, V, W
    float v = triEdge(c.xy, a.xy);
    float w = triEdge(a.xy, b.xy);
    float det = u + v + w;  // twice the projected area: > 0 where the ray enters
    float s = det < 0.0 ? -1.0 : 1.0;
    bool inside = all(bvec4(triOwns(u, b.xy, c.xy, s), triOwns(v, c.xy, a.xy, s), triOwns(w, a.xy, b.xy, s),
                            det != 0.0));
    float invDet = 1.0 / det;
    float t = (u * a.z + v * b.z + w * c.z) * invDet;  // the paper's T / det
    vec3 m = max(max(abs(a), abs(b)), abs(c));
    float maxE = max(max(abs(u), abs(v)), abs(w));
    bool hit = inside && t > triDeltaT(m.x, m.y, m.z, maxE, invDet);
    bary = hit ? vec4(vec3(u, v, w) * invDet, s) : vec4(0.0);
    return hit ? t : -1.0;
}

// The face normal convention of the meshes: normalize((v1 - v0) x (v2 - v0)).
vec3 triNormal(vec3 v0, vec3 v1, vec3 v2) {
    return normalize(cross(v1 - v0, v2 - v0));
}

// p = b0 v0 + b1 v1 + b2 v2 (not ro + t rd, whose error grows with the ray's length) and pbrt-v4's
// bound |p - fl(p)| <= gamma_7 sum |b_i v_i| (sec. 6.8.5).
vec3 triHitPoint(vec4 bary, vec3 v0, vec3 v1, vec3 v2, out vec3 pError) {
    vec3 p0 = bary.x * v0;
    vec3 p1 = bary.y * v1;
    vec3 p2 = bary.z * v2;
    pError = triGamma(7.0) * (abs(p0) + abs(p1) + abs(p2));
    return p0 + p1 + p2;
}

// One float from x in the direction of the sign of dir (pbrt's NextFloatUp / NextFloatDown); x finite.
vec3 triNextFloat(vec3 x, vec3 dir) {
    ivec3 bits = floatBitsToInt(x);
    ivec3 step = ivec3(mix(vec3(-1.0), vec3(1.0), equal(greaterThan(x, vec3(0.0)), greaterThan(dir, vec3(0.0)))));
    vec3 next = intBitsToFloat(bits + step);
    vec3 fromZero = sign(dir) * intBitsToFloat(ivec3(1));  // the smallest subnormal (0 where flushed)
    return mix(mix(next, fromZero, equal(x, vec3(0.0))), x, equal(dir, vec3(0.0)));
}

// pbrt-v4 OffsetRayOrigin (sec. 6.8.6): move p along n, to the side of w, by d = |n| . pError, past
// the error box of p, then one float further away from p in each moved coordinate.
vec3 triSpawnOrigin(vec3 p, vec3 pError, vec3 n, vec3 w) {
    vec3 offset = dot(abs(n), pError) * n;
    offset = dot(w, n) < 0.0 ? -offset : offset;
    return triNextFloat(p + offset, offset);
}
