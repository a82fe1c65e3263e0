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
};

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
    return s;
}
