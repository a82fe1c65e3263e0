// ============================================================================
// The sky a ray that misses everything sees (docs/model.md, "The sky"): the fixed gradient, or with
// HAS_SKY_LIGHTS and uSkyFollow the sky that follows the lights. Twin: raytracer/reference/sky.py.
// What does not depend on d (the dusk dimming D and the warmed horizon h') the host forms once per
// frame in float64 (raytracer/sky_upload.py); per ray only the glows remain.
// ============================================================================

uniform rvec3 uSkyZenith;
uniform rvec3 uSkyHorizon;

// Private copies, made once per fragment by skyBegin(): inside the ray loop llvmpipe reads a uniform
// again at every sky evaluation (8 lane-by-lane loads per component), a private value it keeps. They
// are one-element arrays: a plain variable copied from a uniform is read from the uniform again.
rvec3 gSkyZenith[1];
rvec3 gSkyHorizon[1];  // set where the plain gradient can be drawn (read only there)

rvec3 skyGradient(rvec3 horizon, rvec3 d) {
    return horizon + (gSkyZenith[0] - horizon) * max(d.y, 0.0);
}

#if HAS_SKY_LIGHTS
#if COUNTS_ARE_UNIFORMS
uniform bool uSkyFollow;  // the general shader: on per scene; a specialised one is compiled for it
#define SKY_FOLLOW uSkyFollow
#else
#define SKY_FOLLOW true
#endif
uniform real uSkyDim;                    // D
uniform rvec3 uSkyDuskHorizon;           // h'
uniform real uSkyGlowA;                  // a of g(x) = (1 + a x)^(-3/2), x = |d - s|^2
uniform rvec3 uSkyLightDir[LIGHT_CAP];   // s_l, unit, from the light's orbit centre
uniform rvec3 uSkyGlowColor[LIGHT_CAP];  // glow * color_l (0: a light without a direction)

// Private copies, made once per fragment by skyBegin(): inside the ray loop llvmpipe reads a
// uniform again at every sky evaluation, a private value it keeps (docs/performance.md, "Uniform reads").
rvec3 gSkyDir[LIGHT_CAP];
rvec3 gSkyGlow[LIGHT_CAP];
real gSkyA;
real gSkyDim[1];
rvec3 gSkyDusk[1];

void skyBegin() {
#if HAS_ENV_MAP
    envBegin();
#endif
    for (int l = 0; l < LIGHT_COUNT; ++l) {
        gSkyDir[l] = uSkyLightDir[l];
        gSkyGlow[l] = uSkyGlowColor[l];
    }
    gSkyA = uSkyGlowA;
    gSkyDim[0] = uSkyDim;
    gSkyDusk[0] = uSkyDuskHorizon;
    gSkyZenith[0] = uSkyZenith;
#if COUNTS_ARE_UNIFORMS
    gSkyHorizon[0] = uSkyHorizon;
#endif
}

// D (h' + (zenith - h') max(d.y, 0)) + sum_l glow color_l g(|d - s_l|^2)
rvec3 followingSky(rvec3 d) {
    rvec3 glow = rvec3(0.0);
    for (int l = 0; l < LIGHT_COUNT; ++l) {
        rvec3 v = d - gSkyDir[l];
        real q = 1.0 / (1.0 + gSkyA * dot(v, v));
        glow += gSkyGlow[l] * (q * sqrt(q));  // (1 + a x)^(-3/2)
    }
    return gSkyDim[0] * skyGradient(gSkyDusk[0], d) + glow;
}
#else
void skyBegin() {
#if HAS_ENV_MAP
    envBegin();
#endif
    gSkyZenith[0] = uSkyZenith;
    gSkyHorizon[0] = uSkyHorizon;
}
#endif

rvec3 sky(rvec3 d) {
#if HAS_ENV_MAP
    return environment(d);  // [sky] image replaces the gradient (lib/environment.glsl)
#endif
#if HAS_SKY_LIGHTS
    if (SKY_FOLLOW) return followingSky(d);
#endif
    return skyGradient(gSkyHorizon[0], d);
}
