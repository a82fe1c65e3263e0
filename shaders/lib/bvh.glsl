// ============================================================================
// BVH traversal (raytracer/bvh.py builds it): boxes relative to the BVH's origin in float32,
// rounded outwards; a small stack holds the pending children. Leaves list sphere slots.
// ============================================================================

uniform samplerBuffer uBvhNodes;  // 2 texels per node: (lo, first), (hi, count); count 0: interior
uniform vec3 uFrameToBvh;         // the upload frame's origin minus the BVH origin
uniform float uBoxSlack;          // widens every box by the rounding of the ray origin in the BVH frame

#define BVH_STACK 40

// Slab test: does the ray enter the box before tMax (and after 0)?
bool boxHit(vec3 lo, vec3 hi, vec3 ro, vec3 invD, float tMax) {
    vec3 t0 = (lo - uBoxSlack - ro) * invD;
    vec3 t1 = (hi + uBoxSlack - ro) * invD;
    vec3 tmin = min(t0, t1);
    vec3 tmax = max(t0, t1);
    float tn = max(max(tmin.x, tmin.y), max(tmin.z, 0.0));
    float tf = min(min(tmax.x, tmax.y), min(tmax.z, tMax));
    return tn <= tf;
}

// 1/d with zero components replaced by +-1e-30, so the slabs stay finite (no 0 * inf).
vec3 safeInverse(vec3 d) {
    vec3 tiny = mix(vec3(-1e-30), vec3(1e-30), greaterThanEqual(d, vec3(0.0)));
    return 1.0 / mix(d, tiny, lessThan(abs(d), vec3(1e-30)));
}

// Does the ray enter the box of `node` before tMax?
bool nodeHit(int node, vec3 roB, vec3 invD, float tMax) {
    return boxHit(texelFetch(uBvhNodes, 2 * node).xyz, texelFetch(uBvhNodes, 2 * node + 1).xyz, roB, invD, tMax);
}

// One traversal for both queries: it visits the leaves whose boxes the ray enters before the closest
// hit so far (closest-hit query) or before the light (shadow query, which multiplies T and returns
// false at the first opaque sphere). `shadow` is a literal at each call, so each copy compiles lean.
// Children are box-tested at their parent, only those hit pushed (docs/performance.md, "Optimisation log").
bool bvhTraverse(bool shadow, rvec3 ro, rvec3 rd, real dist, Spawn spawn, bool primary, inout Hit h,
                 inout rvec3 T) {
    vec3 roB = vec3(ro) + uFrameToBvh;
    vec3 invD = safeInverse(vec3(rd));
    int stack[BVH_STACK];
    int sp = 0;
    // No spheres (the general shader on a sphere-less scene): no BVH is bound, and texels of 0 would
    // make node 0 its own child, overflowing the stack.
    if (SPHERE_COUNT > 0 && nodeHit(0, roB, invD, float(shadow ? dist : h.t))) stack[sp++] = 0;
    if (sp > 0) do {  // do-while, as the light loop (lights.glsl): no extra pass of the body
        int node = stack[--sp];
        int first = int(texelFetch(uBvhNodes, 2 * node).w);
        int count = int(texelFetch(uBvhNodes, 2 * node + 1).w);
        if (count > 0) {
            int k = 0;
            do {
                if (!shadow) {
                    closestSphere(first + k, ro, rd, spawn, primary, h);
                } else if (!shadowSphere(first + k, ro, rd, dist, spawn, T)) {
                    return false;
                }
            } while (++k < count);
        } else {
            float tMax = float(shadow ? dist : h.t);
            bool left = nodeHit(first, roB, invD, tMax);
            bool right = nodeHit(first + 1, roB, invD, tMax);
            if (right) stack[sp++] = first + 1;
            if (left) stack[sp++] = first;
        }
    } while (sp > 0);
    return true;
}

void bvhClosest(rvec3 ro, rvec3 rd, Spawn spawn, bool primary, inout Hit h) {
    rvec3 unused = rvec3(1.0);
    bvhTraverse(false, ro, rd, h.t, spawn, primary, h, unused);
}

bool bvhShadow(rvec3 p, rvec3 wl, real dist, Spawn spawn, inout rvec3 T) {
    Hit unused = NO_HIT(dist);
    return bvhTraverse(true, p, wl, dist, spawn, false, unused, T);
}
