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

void bvhClosest(rvec3 ro, rvec3 rd, int from, bool into, bool primary, inout Hit h) {
    vec3 roB = vec3(ro) + uFrameToBvh;
    vec3 invD = safeInverse(vec3(rd));
    int stack[BVH_STACK];
    int sp = 0;
    stack[sp++] = 0;
    while (sp > 0) {
        int node = stack[--sp];
        vec4 a = texelFetch(uBvhNodes, 2 * node);
        vec4 b = texelFetch(uBvhNodes, 2 * node + 1);
        if (!boxHit(a.xyz, b.xyz, roB, invD, float(h.t))) continue;
        int first = int(a.w);
        int count = int(b.w);
        if (count > 0) {
            for (int k = 0; k < count; ++k) closestSphere(first + k, ro, rd, from, into, primary, h);
        } else {
            stack[sp++] = first + 1;
            stack[sp++] = first;
        }
    }
}

bool bvhShadow(rvec3 p, rvec3 wl, real dist, int from, bool into, inout rvec3 T) {
    vec3 roB = vec3(p) + uFrameToBvh;
    vec3 invD = safeInverse(vec3(wl));
    int stack[BVH_STACK];
    int sp = 0;
    stack[sp++] = 0;
    while (sp > 0) {
        int node = stack[--sp];
        vec4 a = texelFetch(uBvhNodes, 2 * node);
        vec4 b = texelFetch(uBvhNodes, 2 * node + 1);
        if (!boxHit(a.xyz, b.xyz, roB, invD, float(dist))) continue;
        int first = int(a.w);
        int count = int(b.w);
        if (count > 0) {
            for (int k = 0; k < count; ++k) {
                if (!shadowSphere(first + k, p, wl, dist, from, into, T)) return false;
            }
        } else {
            stack[sp++] = first + 1;
            stack[sp++] = first;
        }
    }
    return true;
}
