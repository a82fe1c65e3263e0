// ============================================================================
// The sky: the radiance of a ray that hits nothing (docs/model.md, "Radiance along a ray").
// ============================================================================

uniform rvec3 uSkyZenith;
uniform rvec3 uSkyHorizon;

rvec3 sky(rvec3 d) {
    return uSkyHorizon + (uSkyZenith - uSkyHorizon) * max(d.y, 0.0);
}
