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

// Primitive ids: spheres 0..SPHERE_COUNT-1, then planes; NO_PRIM for none.
const int NO_PRIM = -1;
int planeId(int j) { return SPHERE_CAP + j; }
bool isSphere(int id) { return id >= 0 && id < SPHERE_CAP; }
