// ============================================================================
// Fresnel, Snell and Beer-Lambert, named as pbrt-v4 names them.
// ============================================================================

// Schlick's approximation of the reflectance, F0 + (1 - F0)(1 - cos)^5 (section 2.4).
real frSchlick(real F0, real cosTheta) {
    real x = clamp(1.0 - cosTheta, 0.0, 1.0);
    real x2 = x * x;
    return F0 + (1.0 - F0) * x2 * x2 * x;
}

// Snell's law squared, sin^2 theta_t = sin^2 theta_i / eta^2; >= 1 is total internal reflection (eq. 11).
real sin2ThetaT(real cosTheta_i, real eta) {
    return max(0.0, 1.0 - cosTheta_i * cosTheta_i) / (eta * eta);
}

// Exact unpolarised dielectric reflectance, eqs. (8)-(10); eta = eta_t / eta_i.
// cosTheta_i < 0 means the ray arrives from the inside: eta is inverted (pbrt's FrDielectric).
// Total internal reflection (sin theta_t >= 1, eq. 11) gives 1; eta == 1 is no interface: 0.
real frDielectric(real cosTheta_i, real eta) {
    cosTheta_i = clamp(cosTheta_i, -1.0, 1.0);
    bool inside = cosTheta_i < 0.0;
    eta = inside ? 1.0 / eta : eta;
    cosTheta_i = abs(cosTheta_i);
    real sin2Theta_t = sin2ThetaT(cosTheta_i, eta);
    real cosTheta_t = sqrt(max(0.0, 1.0 - sin2Theta_t));
    real r_parl = (eta * cosTheta_i - cosTheta_t) / (eta * cosTheta_i + cosTheta_t);
    real r_perp = (cosTheta_i - eta * cosTheta_t) / (cosTheta_i + eta * cosTheta_t);
    real R = sin2Theta_t >= 1.0 ? real(1.0) : 0.5 * (r_parl * r_parl + r_perp * r_perp);
    return eta == 1.0 ? real(0.0) : R;
}

// Snell's law (pbrt's Refract): wi points away from the surface, n is the outward normal,
// eta = eta_t / eta_i seen from outside.  False on total internal reflection.
bool refractDir(rvec3 wi, rvec3 n, real eta, out rvec3 wt) {
    real cosTheta_i = dot(n, wi);
    bool inside = cosTheta_i < 0.0;
    eta = inside ? 1.0 / eta : eta;
    cosTheta_i = abs(cosTheta_i);
    n = inside ? -n : n;
    real sin2Theta_t = sin2ThetaT(cosTheta_i, eta);
    real cosTheta_t = sqrt(max(0.0, 1.0 - sin2Theta_t));
    bool matched = eta == 1.0;  // index-matched: the ray goes straight on
    wt = matched ? -wi : normalize(-wi / eta + (cosTheta_i / eta - cosTheta_t) * n);
    return matched || sin2Theta_t < 1.0;
}

// Beer-Lambert attenuation exp(-sigma_a d), eq. (12); underflows to exactly 0.
rvec3 beerLambert(rvec3 sigma_a, real d) {
    return rexp(-sigma_a * d);
}
