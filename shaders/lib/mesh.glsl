// ============================================================================
// Ray queries on a triangle-mesh BVH (raytracer/mesh_bvh.py builds it; needs triangle.glsl).
// Twin: raytracer/reference/mesh.py. Rays are in the BVH's frame (world minus MeshBVH.origin).
// Nearest child first, boxes tested at their parent, a fixed stack of (entry, t_near).
// ============================================================================

uniform samplerBuffer uMeshNodes;  // 2 texels per entry: (lo, ref), (hi, count); count 0: children ref, ref + 1
uniform samplerBuffer uMeshTris;   // 3 texels per slot: (v0, face), (v1, mesh), (v2, 0)
uniform samplerBuffer uMeshMaterial;  // MESH_SHADOW: 3 texels per mesh, (rho, k_r), (sigma_a, eta), (tau, smooth, 0, 0)

#ifndef HAS_MESH_MATERIALS
#define HAS_MESH_MATERIALS 0  // the mesh kernels' programs: no file materials
#endif
#if HAS_MESH_MATERIALS
#define MESH_MATERIAL_STRIDE 4  // texels per file material (gpu/material_upload.py)
#else
#define MESH_MATERIAL_STRIDE 3
#endif

#define MESH_STACK 40        // mesh_bvh.MESH_STACK: the build refuses deeper trees
#define MESH_INF 3.0e38      // "no limit" (finite: no inf arithmetic)
#define MESH_CLOSEST 0
#define MESH_ANY 1
#define MESH_CROSSINGS 2
#define MESH_SHADOW 3

struct MeshHit {
    float t;
    int slot;    // the triangle's leaf slot (meshFace gives its input face); -1: none
    vec4 bary;   // (b0, b1, b2, s) of triIntersect
};

// 1/d with components below 1e-30 in magnitude replaced by +-1e-30, so slabs stay finite (no 0 * inf).
vec3 meshInverseDir(vec3 d) {
    vec3 tiny = mix(vec3(-1e-30), vec3(1e-30), greaterThanEqual(d, vec3(0.0)));
    return 1.0 / mix(d, tiny, lessThan(abs(d), vec3(1e-30)));
}

// Slab test: the entry t >= 0 of the box, or -1 if missed before tMax. The exit is widened by
// 1 + 2 gamma_3 (Ize, "Robust BVH Ray Traversal", JCGT 2(2), 2013) so rounding never culls a touched box.
float meshBoxEnter(vec3 lo, vec3 hi, vec3 ro, vec3 invD, float tMax) {
    vec3 t0 = (lo - ro) * invD;
    vec3 t1 = (hi - ro) * invD;
    vec3 tmin = min(t0, t1);
    vec3 tmax = max(t0, t1);
    float tn = max(max(tmin.x, tmin.y), max(tmin.z, 0.0));
    float tf = min(min(min(tmax.x, tmax.y), tmax.z) * (1.0 + 2.0 * triGamma(3.0)), tMax);
    return tn <= tf ? tn : -1.0;
}

// One ray through the BVH. MESH_CLOSEST keeps the nearest hit below h.t (the caller sets h.t = tMax);
// MESH_ANY returns true at the first hit with t < tMax; MESH_CROSSINGS sums
// acc = (sum t_entry, sum t_exit, entries, exits) over hits with t <= tMax and keeps in h the nearest hit
// past tMax (the caller sets h.t = MESH_INF); MESH_SHADOW (meshes of several materials in one BVH, see
// meshShadow) returns true at the first hit of an opaque mesh with t < tMax and sums the crossings of the
// transparent ones over the whole ray into acc. `mode` is a literal at each call, so each copy compiles lean.
bool meshTraverse(int mode, vec3 ro, vec3 rd, float tMax, inout MeshHit h, inout vec4 acc) {
    mat3 ray = triRay(rd);
    vec3 invD = meshInverseDir(rd);
    float limit = mode == MESH_CLOSEST ? h.t : (mode == MESH_ANY ? tMax : MESH_INF);
    vec4 root0 = texelFetch(uMeshNodes, 0);
    vec4 root1 = texelFetch(uMeshNodes, 1);
    if (meshBoxEnter(root0.xyz, root1.xyz, ro, invD, limit) < 0.0) return false;
    int ref = int(root0.w);
    int count = int(root1.w);
    int stackEntry[MESH_STACK];  // ref * 16 + count of a pending child (count <= 15)
    float stackT[MESH_STACK];    // its box's entry t
    int sp = 0;
    for (;;) {
        if (count > 0) {
            for (int k = ref; k < ref + count; ++k) {
                vec4 a = texelFetch(uMeshTris, 3 * k);
                vec4 bary;
                float t = triIntersect(ro, ray, a.xyz, texelFetch(uMeshTris, 3 * k + 1).xyz,
                                       texelFetch(uMeshTris, 3 * k + 2).xyz, bary);
                if (t < 0.0) continue;
                if (mode == MESH_ANY) {
                    if (t < tMax) return true;
                } else if (mode == MESH_CROSSINGS && t <= tMax) {
                    acc += bary.w > 0.0 ? vec4(t, 0.0, 1.0, 0.0) : vec4(0.0, t, 0.0, 1.0);  // entering: rd . n < 0
                } else if (mode == MESH_SHADOW) {
#if HAS_MESH_MATERIALS
                    int mesh = int(texelFetch(uMeshTris, 3 * k + 2).w);  // the slot's file material
                    vec4 extra = texelFetch(uMeshMaterial, MESH_MATERIAL_STRIDE * mesh + 2);
                    float tau = extra.x;
#else
                    int mesh = int(texelFetch(uMeshTris, 3 * k + 1).w);
                    float tau = texelFetch(uMeshMaterial, 3 * mesh + 2).x;
#endif
                    if (tau == 0.0) {
                        if (t < tMax) return true;
#if HAS_MESH_MATERIALS
                    } else if (extra.z != 0.0) {  // thin-walled: tau per crossing before tMax, no volume
                        if (t < tMax) acc.w += log(tau);
#endif
                    } else {
                        // +-sigma min(t, tMax) and +-log tau per crossing: see meshShadow
                        vec3 depth = texelFetch(uMeshMaterial, MESH_MATERIAL_STRIDE * mesh + 1).xyz * min(t, tMax);
                        float logTau = log(tau);
                        acc += bary.w < 0.0 ? vec4(depth, logTau) : vec4(-depth, t > tMax ? -logTau : 0.0);
                    }
                } else if (t < h.t) {  // MESH_CLOSEST, and MESH_CROSSINGS past tMax
                    h = MeshHit(t, k, bary);
                    limit = t;
                }
            }
        } else {
            vec4 l0 = texelFetch(uMeshNodes, 2 * ref);
            vec4 l1 = texelFetch(uMeshNodes, 2 * ref + 1);
            vec4 r0 = texelFetch(uMeshNodes, 2 * ref + 2);
            vec4 r1 = texelFetch(uMeshNodes, 2 * ref + 3);
            float tl = meshBoxEnter(l0.xyz, l1.xyz, ro, invD, limit);
            float tr = meshBoxEnter(r0.xyz, r1.xyz, ro, invD, limit);
            if (tl >= 0.0 || tr >= 0.0) {
                bool leftFirst = tl >= 0.0 && (tr < 0.0 || tl <= tr);
                if (tl >= 0.0 && tr >= 0.0) {  // both: the far one waits on the stack
                    stackEntry[sp] = leftFirst ? int(r0.w) * 16 + int(r1.w) : int(l0.w) * 16 + int(l1.w);
                    stackT[sp] = leftFirst ? tr : tl;
                    ++sp;
                }
                ref = int(leftFirst ? l0.w : r0.w);
                count = int(leftFirst ? l1.w : r1.w);
                continue;
            }
        }
        bool found = false;
        while (sp > 0 && !found) {  // pop, skipping entries the ray now reaches after the limit
            --sp;
            found = stackT[sp] <= limit;
        }
        if (!found) return false;
        ref = stackEntry[sp] >> 4;
        count = stackEntry[sp] & 15;
    }
    return false;
}

// Nearest hit with t < tMax; false (h.slot = -1, h.t = tMax) on a miss.
bool meshClosestHit(vec3 ro, vec3 rd, float tMax, out MeshHit h) {
    h = MeshHit(tMax, -1, vec4(0.0));
    vec4 unused = vec4(0.0);
    meshTraverse(MESH_CLOSEST, ro, rd, tMax, h, unused);
    return h.slot >= 0;
}

// The vertices of the triangle in a slot (in the BVH's frame).
void meshTriangle(int slot, out vec3 v0, out vec3 v1, out vec3 v2) {
    v0 = texelFetch(uMeshTris, 3 * slot).xyz;
    v1 = texelFetch(uMeshTris, 3 * slot + 1).xyz;
    v2 = texelFetch(uMeshTris, 3 * slot + 2).xyz;
}

// The index in the input faces of the triangle in a slot.
int meshFace(int slot) {
    return int(texelFetch(uMeshTris, 3 * slot).w);
}

// Shadow ray of an opaque mesh: is there a hit with t < tMax?
bool meshAnyHit(vec3 ro, vec3 rd, float tMax) {
    MeshHit unused = MeshHit(tMax, -1, vec4(0.0));
    vec4 acc = vec4(0.0);
    return meshTraverse(MESH_ANY, ro, rd, tMax, unused, acc);
}

// (l, c) of a closed mesh along [0, tMax] (unit rd): the inside length, l = sum t_exit - sum t_entry
// + tMax if the segment ends inside, and the number of inside pieces; the end is inside iff the first
// crossing past tMax leaves, the start iff s0 = s1 + exits - entries is 1, and c = entries + s0.
vec2 meshInsideLength(vec3 ro, vec3 rd, float tMax) {
    MeshHit beyond = MeshHit(MESH_INF, -1, vec4(0.0));
    vec4 acc = vec4(0.0);
    meshTraverse(MESH_CROSSINGS, ro, rd, tMax, beyond, acc);
    float endInside = beyond.slot >= 0 && beyond.bary.w < 0.0 ? 1.0 : 0.0;
    float startInside = endInside + acc.w - acc.z;
    return vec2(acc.y - acc.x + endInside * tMax, acc.z + startInside);
}

// tau^c exp(-sigma l) of a shadow segment with (l, c) = inside: eq. (12) once per inside piece.
vec3 meshTransmittance(vec2 inside, float tau, vec3 sigma) {
    float tauC = inside.y == 0.0 ? 1.0 : pow(tau, inside.y);  // pow(0, 0) is undefined in GLSL
    return tauC * exp(-sigma * inside.x);
}

// Transmittance prod_m tau_m^c_m exp(-sigma_m l_m) of the segment [0, tMax] through all meshes of the BVH,
// 0 if an opaque mesh crosses it (docs/model.md, "Shadow through a transparent mesh"). Each closed mesh
// is crossed an even number of times along the whole ray and the ray ends outside, so for each mesh
// l = sum_exits min(t, tMax) - sum_entries min(t, tMax) and c = exits - entries past tMax + exits
// before it: sums in any order over all crossings, of all meshes at once (no per-mesh state).
vec3 meshShadow(vec3 ro, vec3 rd, float tMax) {
    MeshHit unused = MeshHit(MESH_INF, -1, vec4(0.0));
    vec4 acc = vec4(0.0);  // (sum of +-sigma min(t, tMax), sum of +-log tau)
    if (meshTraverse(MESH_SHADOW, ro, rd, tMax, unused, acc)) return vec3(0.0);
    return exp(vec3(acc.w) - acc.xyz);
}
