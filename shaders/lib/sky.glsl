// ============================================================================
// The sky a ray that misses everything sees (docs/model.md, "The sky"): the fixed gradient, or with
// HAS_SKY_LIGHTS and uSkyFollow the sky that follows the lights, dimming and warming at dusk,
// with a Henyey-Greenstein glow around each light's direction.  Twin: raytracer/reference/sky.py.
// ============================================================================

uniform rvec3 uSkyZenith;
uniform rvec3 uSkyHorizon;

rvec3 skyGradient(rvec3 horizon, rvec3 d) {
    return horizon + (uSkyZenith - horizon) * max(d.y, 0.0);
}

#if HAS_SKY_LIGHTS
uniform bool uSkyFollow;
uniform rvec4 uSkyLight[LIGHT_CAP];  // unit direction s_l from the orbit centre (host float64), 1 (0: none)
uniform rvec3 uSkyDusk;
uniform real uSkyGlow;       // peak glow, times the light's colour
uniform real uSkyGlowA;      // a of g(x) = (1 + a x)^(-3/2), x = |d - s|^2
uniform real uSkySinDusk;    // sigma = sin(dusk_elevation)
uniform real uSkyNight;

// D (h' + (zenith - h') max(d.y, 0)) + glow sum_l color_l g(|d - s_l|^2)
rvec3 followingSky(rvec3 d) {
    real total = 0.0, setSum = 0.0, warmSum = 0.0;
    rvec3 glow = rvec3(0.0);
    for (int l = 0; l < LIGHT_COUNT; ++l) {
        rvec4 s = uSkyLight[l];
        rvec3 c = uLightColor[l];
        real m = s.w * max(c.r, max(c.g, c.b));  // the light's weight; 0 without a direction
        total += m;
        setSum += m * (1.0 - smoothstep(-uSkySinDusk, uSkySinDusk, s.y));
        warmSum += m * (1.0 - smoothstep(0.0, uSkySinDusk, abs(s.y)));
        rvec3 v = d - s.xyz;
        real q = 1.0 / (1.0 + uSkyGlowA * dot(v, v));
        glow += s.w * c * (q * sqrt(q));  // (1 + a x)^(-3/2)
    }
    real N = total > 0.0 ? setSum / total : 0.0;
    real W = total > 0.0 ? warmSum / total : 0.0;
    real D = 1.0 - (1.0 - uSkyNight) * N;
    rvec3 horizon = uSkyHorizon + (uSkyDusk - uSkyHorizon) * W;
    return D * skyGradient(horizon, d) + uSkyGlow * glow;
}
#endif

rvec3 sky(rvec3 d) {
#if HAS_SKY_LIGHTS
    if (uSkyFollow) return followingSky(d);
#endif
    return skyGradient(uSkyHorizon, d);
}
