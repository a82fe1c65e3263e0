#version 330 core
// The mesh queries of lib/mesh.glsl evaluated on arrays of rays, one per fragment, for
// tests/test_mesh_geometry.py: the same float32 rays go to the float64 twins (raytracer/reference/mesh.py).

#include "lib/triangle.glsl"
#include "lib/mesh.glsl"

uniform sampler2D uIn0;  // (ro, tMax) in the BVH's frame
uniform sampler2D uIn1;  // (rd, 0), unit
uniform sampler2D uIn2;  // KERNEL_SPAWN_SHADOW: (light position, 0)
out vec4 result;

#define KERNEL_CLOSEST 0        // (t, input face, b1, b2); face -1 on a miss
#define KERNEL_ANY 1            // (occluded, 0, 0, 0)
#define KERNEL_INSIDE 2         // (l, c, 0, 0)
#define KERNEL_SPAWN_SHADOW 3   // (hit, occluded, t, n . w): shadow ray from the closest hit to the light

void main() {
    ivec2 texel = ivec2(gl_FragCoord.xy);
    vec4 a = texelFetch(uIn0, texel, 0);
    vec4 b = texelFetch(uIn1, texel, 0);
    vec4 c = texelFetch(uIn2, texel, 0);
#if KERNEL == KERNEL_CLOSEST
    MeshHit h;
    meshClosestHit(a.xyz, b.xyz, a.w, h);
    result = vec4(h.t, h.slot >= 0 ? float(meshFace(h.slot)) : -1.0, h.bary.y, h.bary.z);
#elif KERNEL == KERNEL_ANY
    result = vec4(meshAnyHit(a.xyz, b.xyz, a.w) ? 1.0 : 0.0, 0.0, 0.0, 0.0);
#elif KERNEL == KERNEL_INSIDE
    result = vec4(meshInsideLength(a.xyz, b.xyz, a.w), 0.0, 0.0);
#elif KERNEL == KERNEL_SPAWN_SHADOW
    MeshHit h;
    result = vec4(0.0);
    if (meshClosestHit(a.xyz, b.xyz, a.w, h)) {
        vec3 v0, v1, v2;
        meshTriangle(h.slot, v0, v1, v2);
        vec3 pError;
        vec3 p = triHitPoint(h.bary, v0, v1, v2, pError);
        vec3 n = triNormal(v0, v1, v2);
        vec3 po = triSpawnOrigin(p, pError, n, c.xyz - p);
        vec3 w = normalize(c.xyz - po);
        result = vec4(1.0, meshAnyHit(po, w, length(c.xyz - po)) ? 1.0 : 0.0, h.t, dot(n, w));
    }
#endif
}
