// ============================================================================
// The two scene queries: closest hit, and transmittance of a shadow segment.
// Same-primitive rule (docs/model.md): a ray spawned on primitive `from` ignores it
// when leaving it; when going into sphere `from` it takes only the far root.
// ============================================================================

struct Hit {
    real t;
    int id;  // NO_PRIM on a miss
#if HAS_MESHES
    int slot;   // id MESH_PRIM: the triangle's BVH slot
    vec4 bary;  // and triIntersect's (b0, b1, b2, s)
#endif
};
#if HAS_MESHES
#define NO_HIT(t) Hit(t, NO_PRIM, -1, vec4(0.0))
#else
#define NO_HIT(t) Hit(t, NO_PRIM)
#endif

// Where a ray starts, for the same-primitive rule: the primitive it leaves and whether it goes into it.
struct Spawn {
    int from;   // NO_PRIM: the camera
    bool into;  // whether it goes into the sphere `from`
#if HAS_MESHES
    // Off a mesh (from == MESH_PRIM): the hit point in the BVH's frame with its error bound and the face
    // normal, from which each ray's mesh-frame origin is offset to its side (triSpawnOrigin): no same-
    // primitive rule for triangles, a mesh may shadow or refract into itself.
    vec3 pB;
    vec3 pError;
    vec3 ng;
#endif
};

#if HAS_MESHES
const Spawn FROM_CAMERA = Spawn(NO_PRIM, false, vec3(0.0), vec3(0.0), vec3(0.0));
#define SPAWN(id, into) Spawn(id, into, vec3(0.0), vec3(0.0), vec3(0.0))

// Where a ray from ro (shader frame) along rd starts in the mesh BVH's frame.
vec3 meshOrigin(Spawn spawn, rvec3 ro, rvec3 rd) {
    return spawn.from == MESH_PRIM ? triSpawnOrigin(spawn.pB, spawn.pError, spawn.ng, vec3(rd))
                                   : vec3(ro) + uMeshFrame;
}
#else
const Spawn FROM_CAMERA = Spawn(NO_PRIM, false);
#define SPAWN(id, into) Spawn(id, into)
#endif

// Rays traced by this fragment (closest-hit and shadow queries), written to alpha for the benchmark.
real gRayCount = 0.0;

// Constant term of the sphere quadratic; primary rays use the host's float64 value.
real sphereC(int i, rvec3 ro, bool primary) {
#if NAIVE_INTERSECT
    return sphC(ro, sphereGeom(i));
#else
    return primary ? sphereHostC(i) : sphC(ro, sphereGeom(i));
#endif
}

// Sphere i against the closest hit so far, under the same-primitive rule (selects, no branch).
void closestSphere(int i, rvec3 ro, rvec3 rd, Spawn spawn, bool primary, inout Hit h) {
    bool own = (i == spawn.from);
    rvec2 t = sphIntersect(ro, rd, sphereGeom(i), sphereC(i, ro, primary));
    real ti = (own || t.x <= 0.0) ? t.y : t.x;
    bool closer = !(own && !spawn.into) && ti > 0.0 && ti < h.t;
    h.t = closer ? ti : h.t;
    h.id = closer ? i : h.id;
}

// Whether sphere i stops all light: a literal per sphere in a specialised shader (KNOWN_GLASS,
// GLASS_MASK from ShaderConfig), so each unrolled opaque sphere compiles to sphOccludes alone.
bool sphereOpaque(int i) {
#if !HAS_TRANSPARENT
    return true;
#elif KNOWN_GLASS
    return ((GLASS_MASK >> i) & 1) == 0;
#else
    return sphereTau(i) == 0.0;
#endif
}

// p - centre per sphere (and c = |p - centre|^2 - r^2 per glass sphere), the part of the shadow test
// that depends on the point and not on the light: formed once per shading point (shadowFrom) for all
// its lights. Only where the sphere loops unroll
// (a specialised shader without BVH): with the general shader's dynamic index it cost +18 %.
#define SHADOW_FROM_POINT (!USE_BVH && !COUNTS_ARE_UNIFORMS)
#if SHADOW_FROM_POINT
rvec3 gShadowF[SPHERE_CAP];
real gShadowC[SPHERE_CAP];
#endif

// The glass spheres' transparency and absorption, copied once per fragment by glassBegin() where the
// sphere loops unroll: the shadow rays of every light read them inside the light loop, lane by lane.
#if SHADOW_FROM_POINT && HAS_TRANSPARENT
real gGlassTau[SPHERE_CAP];
rvec3 gGlassSigma[SPHERE_CAP];
#endif
void glassBegin() {
#if SHADOW_FROM_POINT && HAS_TRANSPARENT
    for (int i = 0; i < SPHERE_COUNT; ++i) {
        if (!sphereOpaque(i)) {
            gGlassTau[i] = sphereTau(i);
            gGlassSigma[i] = sphereMedium(i).xyz;
        }
    }
#endif
}

void shadowFrom(rvec3 p) {
#if SHADOW_FROM_POINT
    for (int i = 0; i < SPHERE_COUNT; ++i) {
        gShadowF[i] = p - sphereGeom(i).xyz;
        if (!sphereOpaque(i)) gShadowC[i] = sphC(p, sphereGeom(i));
    }
#endif
}

// Multiplies T by sphere i's transmittance tau exp(-sigma chord) along p + t wl, 0 < t < dist;
// false once nothing can pass (an opaque sphere on the segment).
bool shadowSphere(int i, rvec3 p, rvec3 wl, real dist, Spawn spawn, inout rvec3 T) {
    bool own = (i == spawn.from);
    rvec4 sph = sphereGeom(i);
#if SHADOW_FROM_POINT
    rvec3 fp = gShadowF[i];
#else
    rvec3 fp = p - sph.xyz;
#endif
    if (sphereOpaque(i)) return own ? !spawn.into : !sphOccludesFrom(fp, wl, dist, sph.w);
#if HAS_TRANSPARENT
    rvec3 f = fp;
#if SHADOW_FROM_POINT
    real c = gShadowC[i];
#else
    real c = sphC(p, sph);
#endif
    rvec2 t = sphIntersectFrom(f, wl, sph.w, c);
    real t0 = own ? real(0.0) : max(t.x, real(0.0));
    real chord = min(t.y, dist) - t0;
    bool receding = !own && c > 0.0 && dot(f, wl) > 0.0;  // outside and receding: cannot cross
    bool crosses = !(own && !spawn.into) && !receding && chord > 0.0 && t.y >= 0.0;
#if HAS_ABSORPTION
#if SHADOW_FROM_POINT
    rvec3 Ti = gGlassTau[i] * beerLambert(gGlassSigma[i], chord);
#else
    rvec3 Ti = sphereTau(i) * beerLambert(sphereMedium(i).xyz, chord);
#endif
#else
#if SHADOW_FROM_POINT
    rvec3 Ti = rvec3(gGlassTau[i]);
#else
    rvec3 Ti = rvec3(sphereTau(i));
#endif
#endif
    T = crosses ? T * Ti : T;
    return max(T.r, max(T.g, T.b)) > 0.0;
#else
    return false;
#endif
}

#if USE_BVH
#include "bvh.glsl"
#endif

// Whether a primary (or a secondary) ray tests sphere i / plane j: every one, unless this tracer draws
// a class of screen tiles whose rays cannot reach the others (raytracer/screen_tiles.py: masks as
// literals, so an unrolled test of a primitive the class leaves out compiles to nothing).
bool testsSphere(int i, bool primary) {
#if PRIMARY_SPHERES == -1 && CHILD_SPHERES == -1
    return true;
#else
    return (((primary ? PRIMARY_SPHERES : CHILD_SPHERES) >> i) & 1) != 0;
#endif
}

bool testsPlane(int j, bool primary) {
#if PRIMARY_PLANES == -1 && CHILD_PLANES == -1
    return true;
#else
    return (((primary ? PRIMARY_PLANES : CHILD_PLANES) >> j) & 1) != 0;
#endif
}

Hit closestHit(rvec3 ro, rvec3 rd, Spawn spawn, bool primary) {
    Hit h = NO_HIT(real(1e30));
#if USE_BVH
    if ((primary ? PRIMARY_SPHERES : CHILD_SPHERES) != 0) bvhClosest(ro, rd, spawn, primary, h);  // sky tiles: none
#else
    for (int i = 0; i < SPHERE_COUNT; ++i)
        if (testsSphere(i, primary)) closestSphere(i, ro, rd, spawn, primary, h);
#endif
#if HAS_PLANES
    for (int j = 0; j < PLANE_COUNT; ++j) {
        if (!testsPlane(j, primary)) continue;
        real t = plaIntersect(ro, rd, uPlaneGeom[j]);
        bool closer = planeId(j) != spawn.from && t > 0.0 && t < h.t;
        h.t = closer ? t : h.t;
        h.id = closer ? planeId(j) : h.id;
    }
#endif
#if SHADES_MESHES  // the full tracer only: a tile whose rays may reach a mesh is FULL (tiles.py)
    MeshHit m;
    if (MESHES_PRESENT && meshClosestHit(meshOrigin(spawn, ro, rd), vec3(rd), float(h.t), m))  // float32 too with doubles
        h = Hit(real(m.t), MESH_PRIM, m.slot, m.bary);
#endif
    return h;
}

// Fraction of a light's colour that reaches p along unit wl over distance dist:
// the product of tau * exp(-sigma * chord) over the spheres crossed; 0 past any plane
// or opaque sphere. A blocking plane returns early, the sphere tests do not (docs/performance.md,
// "Optimisation log").
rvec3 shadowTransmittance(rvec3 p, rvec3 wl, real dist, Spawn spawn) {
#if HAS_PLANES
    for (int j = 0; j < PLANE_COUNT; ++j) {
        real t = plaIntersect(p, wl, uPlaneGeom[j]);
        if (planeId(j) != spawn.from && t > 0.0 && t < dist) return rvec3(0.0);
    }
#endif
#if HAS_MESH_GLASS
    rvec3 T = MESHES_PRESENT ? rvec3(meshShadow(meshOrigin(spawn, p, wl), vec3(wl), float(dist))) : rvec3(1.0);
    if (T == rvec3(0.0)) return T;
#elif HAS_MESHES
    if (MESHES_PRESENT && meshAnyHit(meshOrigin(spawn, p, wl), vec3(wl), float(dist))) return rvec3(0.0);
    rvec3 T = rvec3(1.0);
#else
    rvec3 T = rvec3(1.0);
#endif
#if USE_BVH
    if (!bvhShadow(p, wl, dist, spawn, T)) return rvec3(0.0);
#else
    bool open = true;
    for (int i = 0; i < SPHERE_COUNT; ++i) {
        bool passes = shadowSphere(i, p, wl, dist, spawn, T);
        open = open && passes;
    }
    if (!open) return rvec3(0.0);
#endif
    return T;
}
