#version 330 core
// Probe "tree walk": the ray tree to MAX_BOUNCES, depth first, refracted children on a stack; at each
// node the closest hit and the shadow rays of occlusion.frag. Branch weights use k_r and, for glass,
// the normal-incidence reflectance F0 instead of Fresnel's law; they are pruned below uPruneWeight as
// the tracer prunes, so the probe walks a tree of about the same shape (the bench counts both trees' rays).
#include "common.glsl"

struct Ray {
    vec3 o;
    vec3 d;
    vec3 w;
    int depth;
};

void main() {
    vec3 L = vec3(0.0);
#if MAX_BOUNCES > 0
    Ray stack[MAX_BOUNCES];
#endif
    int sp = 0;
    Ray r = Ray(vec3(0.0), cameraRay(), vec3(1.0), 0);
    for (;;) {
        float t;
        int id;
        closest(r.o, r.d, t, id);
        bool more = false;
        if (id < 0) {
            L += r.w * sky(r.d);
        } else {
            vec3 p = r.o + t * r.d, n;
            vec4 color;
            float tau, eta;
            material(id, p, n, color, tau, eta);
            bool inside = dot(r.d, n) > 0.0;
            vec3 nf = inside ? -n : n;
            L += r.w * (1.0 - tau) * (1.0 - color.w) * color.rgb * irradiance(p + EPS * nf, nf);
            float f0 = (eta - 1.0) / (eta + 1.0);
            f0 *= f0;
            vec3 wR = r.w * ((1.0 - tau) * color.w + tau * f0), wT = r.w * (tau * (1.0 - f0));
            bool deeper = r.depth < MAX_BOUNCES;
            bool reflects = deeper && max(wR.r, max(wR.g, wR.b)) >= uPruneWeight;
            vec3 dt = refract(r.d, nf, inside ? eta : 1.0 / eta);
            bool refracts = deeper && max(wT.r, max(wT.g, wT.b)) >= uPruneWeight && dt != vec3(0.0);
#if MAX_BOUNCES > 0
            Ray refracted = Ray(p - EPS * nf, dt, wT, r.depth + 1);
            if (reflects && refracts) stack[sp++] = refracted;
            r = reflects ? Ray(p + EPS * nf, reflect(r.d, nf), wR, r.depth + 1) : refracted;
#endif
            more = reflects || refracts;
        }
        if (!more) {
#if MAX_BOUNCES > 0
            if (sp == 0) break;
            r = stack[--sp];
#else
            break;
#endif
        }
    }
    fragColor = vec4(L, gRays);
}
