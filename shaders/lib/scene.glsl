// ============================================================================
// Scene data: uniforms uploaded by raytracer/renderer.py.
// All positions are camera-relative (the host subtracts the camera in float64).
// ============================================================================
// Counts: literals in a specialised shader, uniforms in the general one.
//   SPHERE_COUNT, PLANE_COUNT, LIGHT_COUNT, MAX_BOUNCES and their *_CAP array sizes.
// Features (0/1): HAS_REFLECTIVE, HAS_TRANSPARENT, HAS_ABSORPTION, HAS_CHECKER.

#if COUNTS_ARE_UNIFORMS
uniform int uSphereCount;
uniform int uPlaneCount;
uniform int uLightCount;
uniform int uMaxBounces;
#define SPHERE_COUNT uSphereCount
#define PLANE_COUNT uPlaneCount
#define LIGHT_COUNT uLightCount
#define MAX_BOUNCES uMaxBounces
#endif

// Spheres: uniform arrays in small scenes; buffer textures in BVH order with USE_BVH.
#if USE_BVH
uniform samplerBuffer uSphereFrame;     // 2 texels per slot, per frame: (centre - camera, radius), (c, 0, 0, 0)
uniform samplerBuffer uSphereMaterial;  // 4 texels per slot: (rho, k_r), (sigma_a, eta), (tau, scene index, 0, 0)
rvec4 sphereGeom(int i) { return rvec4(texelFetch(uSphereFrame, 2 * i)); }
real sphereHostC(int i) { return real(texelFetch(uSphereFrame, 2 * i + 1).x); }
rvec4 sphereColor(int i) { return rvec4(texelFetch(uSphereMaterial, 3 * i)); }
rvec4 sphereMedium(int i) { return rvec4(texelFetch(uSphereMaterial, 3 * i + 1)); }
real sphereTau(int i) { return real(texelFetch(uSphereMaterial, 3 * i + 2).x); }
int sphereSceneId(int i) { return int(texelFetch(uSphereMaterial, 3 * i + 2).y); }
#else
uniform rvec4 uSphereGeom[SPHERE_CAP];     // centre - camera, radius
uniform real uSphereC[SPHERE_CAP];         // |camera - centre|^2 - radius^2, float64 on the host
uniform rvec4 uSphereColor[SPHERE_CAP];    // rho, k_r
uniform rvec4 uSphereMedium[SPHERE_CAP];   // sigma_a, eta
uniform real uSphereTau[SPHERE_CAP];       // transparency
rvec4 sphereGeom(int i) { return uSphereGeom[i]; }
real sphereHostC(int i) { return uSphereC[i]; }
rvec4 sphereColor(int i) { return uSphereColor[i]; }
rvec4 sphereMedium(int i) { return uSphereMedium[i]; }
real sphereTau(int i) { return uSphereTau[i]; }
int sphereSceneId(int i) { return i; }
#endif

uniform rvec4 uPlaneGeom[PLANE_CAP];       // unit normal N, w with N.x + w = 0 (camera space)
uniform rvec4 uPlaneColor[PLANE_CAP];      // rho, k_r
uniform rvec4 uPlaneChecker[PLANE_CAP];    // second colour, square size (0: plain)
uniform rvec3 uPlaneTangent[PLANE_CAP];    // checker axis t
uniform rvec3 uPlaneBitangent[PLANE_CAP];  // checker axis b
uniform rvec2 uPlaneUV[PLANE_CAP];         // (u, v) of the camera position

uniform rvec3 uLightPos[LIGHT_CAP];        // light - camera
uniform rvec3 uLightColor[LIGHT_CAP];

uniform rvec3 uAmbient;

// The sphere geometry, copied once per fragment by spheresBegin() where the sphere loops unroll: the
// primary ray reads all of it anyway, and the hit sphere's centre and radius are then picked with
// selects instead of being read lane by lane at every surface (docs/performance.md, "Uniform reads").
#define GEOM_BY_SELECT (!USE_BVH && !COUNTS_ARE_UNIFORMS)
#if GEOM_BY_SELECT
rvec4 gSphereGeom[SPHERE_CAP];
void spheresBegin() {
    for (int i = 0; i < SPHERE_COUNT; ++i) gSphereGeom[i] = uSphereGeom[i];
}
rvec4 hitSphereGeom(int id) {
    rvec4 v = gSphereGeom[0];
    for (int k = 1; k < SPHERE_COUNT; ++k) v = id == k ? gSphereGeom[k] : v;
    return v;
}
#else
void spheresBegin() {}
rvec4 hitSphereGeom(int id) { return sphereGeom(id); }
#endif

// With one plane (a specialised shader), its uniforms copied once per fragment by planesBegin():
// inside the ray-tree loop llvmpipe would read each component lane by lane at every iteration.
#define ONE_PLANE_COPY (!COUNTS_ARE_UNIFORMS && PLANE_CAP == 1 && HAS_PLANES)
#if ONE_PLANE_COPY
rvec4 gPlaneGeom[1];
rvec4 gPlaneColor[1];
rvec4 gPlaneChecker[1];
rvec3 gPlaneTangent[1];
rvec3 gPlaneBitangent[1];
rvec2 gPlaneUV[1];
void planesBegin() {
    gPlaneGeom[0] = uPlaneGeom[0];
    gPlaneColor[0] = uPlaneColor[0];
    gPlaneChecker[0] = uPlaneChecker[0];
    gPlaneTangent[0] = uPlaneTangent[0];
    gPlaneBitangent[0] = uPlaneBitangent[0];
    gPlaneUV[0] = uPlaneUV[0];
}
#define PLANE_GEOM(j) gPlaneGeom[0]
#define PLANE_COLOR(j) gPlaneColor[0]
#define PLANE_CHECKER(j) gPlaneChecker[0]
#define PLANE_TANGENT(j) gPlaneTangent[0]
#define PLANE_BITANGENT(j) gPlaneBitangent[0]
#define PLANE_UV(j) gPlaneUV[0]
#else
void planesBegin() {}
#define PLANE_GEOM(j) uPlaneGeom[j]
#define PLANE_COLOR(j) uPlaneColor[j]
#define PLANE_CHECKER(j) uPlaneChecker[j]
#define PLANE_TANGENT(j) uPlaneTangent[j]
#define PLANE_BITANGENT(j) uPlaneBitangent[j]
#define PLANE_UV(j) uPlaneUV[j]
#endif

// Primitive ids: spheres 0..SPHERE_COUNT-1, then planes; NO_PRIM for none.
const int NO_PRIM = -1;
int planeId(int j) { return SPHERE_CAP + j; }
bool isSphere(int id) { return id >= 0 && id < SPHERE_CAP; }

// Meshes: one BVH over all their triangles in buffer textures (lib/mesh.glsl, raytracer/gpu/mesh_upload.py),
// float32 in the BVH's frame (world minus its origin) also in the float64 variant; every mesh hit has the
// id MESH_PRIM, Hit.slot names the triangle.
#if HAS_MESHES
uniform vec3 uMeshFrame;             // the shader frame's origin minus the BVH's: x + uMeshFrame is in the BVH's frame
uniform samplerBuffer uMeshNormals;  // 3 texels per slot: the vertex normals of smooth meshes
const int MESH_PRIM = SPHERE_CAP + PLANE_CAP;
bool isMesh(int id) { return id == MESH_PRIM; }
#if COUNTS_ARE_UNIFORMS
uniform bool uHasMeshes;  // the general shader: whether this scene has meshes (and their buffers are bound)
#define MESHES_PRESENT uHasMeshes
#else
#define MESHES_PRESENT true
#endif
#endif
