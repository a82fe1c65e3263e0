// ============================================================================
// Surface lookup: what a hit sees, the hit point, normal and material (docs/model.md, "Scene").
// ============================================================================

struct Surface {
    rvec3 p;        // hit point (camera space)
    rvec3 n;        // outward normal
    rvec3 rho;      // colour
    real kr;      // Schlick F0
    real tau;     // transparency
    rvec3 sigma_a;  // absorption
    real eta;     // index of refraction
#if HAS_MESHES
    vec3 pB;      // a mesh hit: the point in the BVH's frame, its error bound and the face normal (Spawn)
    vec3 pError;
    vec3 ng;
#endif
#if HAS_MESH_MATERIALS
    bool thin;    // a thin-walled file material: the transmitted ray goes straight on (docs/model.md)
#endif
#if HAS_TERMINATOR
    rvec3 pShadow;  // where shadow rays start: p, or on a smooth mesh the terminator offset (terminator.glsl)
    vec3 pShadowB;  // the same in the BVH's frame
#endif
};

// The Spawn of rays leaving surface s of primitive id (lib/query.glsl).
#if HAS_TERMINATOR
#define SHADOW_LEAVING(id, into, s) Spawn(id, into, s.pShadowB, s.pError, s.ng)
#endif
#if HAS_MESHES
#define LEAVING(id, into, s) Spawn(id, into, s.pB, s.pError, s.ng)
#else
#define LEAVING(id, into, s) Spawn(id, into)
#endif

#if SHADES_MESHES
int meshIndex(int slot) { return int(texelFetch(uMeshTris, 3 * slot + 1).w); }

// A mesh hit (docs/model.md, "Meshes"): p = sum b_i v_i, the face normal n_f, and with `smooth` the
// interpolated vertex normal for shading, unless it lies on the other side of the ray than n_f (a grazing
// hit): inside and outside stay the face normal's.
void meshSurface(Hit h, rvec3 rd, inout Surface s) {
    vec3 v0, v1, v2;
    meshTriangle(h.slot, v0, v1, v2);
    s.pB = triHitPoint(h.bary, v0, v1, v2, s.pError);
    s.ng = triNormal(v0, v1, v2);
    s.p = rvec3(s.pB - uMeshFrame);
#if HAS_TERMINATOR
    s.pShadowB = s.pB;
    s.pShadow = s.p;
#endif
#if HAS_MESH_MATERIALS
    int mesh = int(texelFetch(uMeshTris, 3 * h.slot + 2).w);  // the slot's file material
#else
    int mesh = meshIndex(h.slot);
#endif
    vec4 color = texelFetch(uMeshMaterial, MESH_MATERIAL_STRIDE * mesh);
    vec4 medium = texelFetch(uMeshMaterial, MESH_MATERIAL_STRIDE * mesh + 1);
    vec4 extra = texelFetch(uMeshMaterial, MESH_MATERIAL_STRIDE * mesh + 2);  // tau, smooth (, thin, colours)
    vec3 n = s.ng;
    if (extra.y != 0.0) {
        vec3 ns = normalize(h.bary.x * texelFetch(uMeshNormals, 3 * h.slot).xyz +
                            h.bary.y * texelFetch(uMeshNormals, 3 * h.slot + 1).xyz +
                            h.bary.z * texelFetch(uMeshNormals, 3 * h.slot + 2).xyz);
        n = dot(vec3(rd), ns) * dot(vec3(rd), s.ng) > 0.0 ? ns : s.ng;
#if HAS_TERMINATOR
        float side = dot(vec3(rd), s.ng) < 0.0 ? 1.0 : -1.0;  // the vertex normals on the side the ray came from
        s.pShadowB = terminatorPoint(s.pB, h.bary.xyz, v0, v1, v2, side * texelFetch(uMeshNormals, 3 * h.slot).xyz,
                                     side * texelFetch(uMeshNormals, 3 * h.slot + 1).xyz,
                                     side * texelFetch(uMeshNormals, 3 * h.slot + 2).xyz);
        s.pShadow = rvec3(s.pShadowB - uMeshFrame);
#endif
    }
    s.n = rvec3(n);
    s.rho = rvec3(color.rgb);
    s.kr = real(color.w);
    s.tau = real(extra.x);
    s.sigma_a = extra.x > 0.0 ? rvec3(medium.xyz) : rvec3(0.0);  // an open opaque mesh has no inside: no (12)
    s.eta = real(medium.w);
#if HAS_MESH_MATERIALS
    s.rho = rvec3(meshRho(mesh, h.slot, h.bary));
    s.thin = extra.z != 0.0;
    if (s.thin) s.sigma_a = rvec3(0.0);  // no volume: no Beer-Lambert
#endif
}
#endif

rvec3 planeColor(int j, rvec3 p) {
    rvec3 rho = PLANE_COLOR(j).rgb;
#if HAS_CHECKER
    real s = PLANE_CHECKER(j).w;
    if (s > 0.0) {
        rvec2 uv = rvec2(dot(p, PLANE_TANGENT(j)), dot(p, PLANE_BITANGENT(j))) + PLANE_UV(j);
        rvec2 cell = floor(uv / s);
        if (mod(cell.x + cell.y, 2.0) != 0.0) rho = PLANE_CHECKER(j).rgb;
    }
#endif
    return rho;
}

Surface surfaceAt(Hit h, rvec3 ro, rvec3 rd) {
    Surface s;
    rvec3 p = ro + h.t * rd;  // eq. (1)
#if HAS_MESHES
    s.pB = vec3(0.0);
    s.pError = vec3(0.0);
    s.ng = vec3(0.0);
#endif
#if HAS_MESH_MATERIALS
    s.thin = false;
#endif
#if SHADES_MESHES
    if (isMesh(h.id)) {
        meshSurface(h, rd, s);
    } else
#endif
#if SHADES_SPHERES
    if (isSphere(h.id)) {
        rvec4 sph = hitSphereGeom(h.id);
        s.n = sphNormal(p, sph);
        s.p = sph.xyz + sph.w * s.n;  // re-projected onto the surface
        rvec4 color = sphereColor(h.id);
        rvec4 medium = sphereMedium(h.id);
        s.rho = color.rgb;
        s.kr = color.w;
        s.tau = sphereTau(h.id);
        s.sigma_a = medium.xyz;
        s.eta = medium.w;
    } else
#endif
    {
#if SHADES_PLANES
        int j = h.id - SPHERE_CAP;
        s.n = PLANE_GEOM(j).xyz;
        s.p = p;
        s.rho = planeColor(j, p);
        s.kr = PLANE_COLOR(j).w;
        s.tau = 0.0;
        s.sigma_a = rvec3(0.0);
        s.eta = 1.0;
#endif
    }
#if HAS_TERMINATOR
    if (!isMesh(h.id)) {
        s.pShadow = s.p;
        s.pShadowB = s.pB;
    }
#endif
    return s;
}
