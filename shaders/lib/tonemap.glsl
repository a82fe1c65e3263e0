// ============================================================================
// Exposure and tone curves for display (docs/model.md, "Exposure and tone mapping"): c * 2^EV, then one
// curve to display-referred [0, 1], then the sRGB encoding (present.frag). Twin: raytracer/core/tonemap.py.
// Sources: three.js tonemapping_pars_fragment.glsl.js (Reinhard, ACESFilmic after Stephen Hill's fit, AgX
// after Filament PR 7236 / Blender), Khronos PBR Neutral (KhronosGroup/ToneMapping PBR_Neutral/README.md).
// GLSL's mat3(a, b, c) takes columns.
// ============================================================================

#define TONE_CLAMP 0
#define TONE_REINHARD 1
#define TONE_ACES 2
#define TONE_AGX 3
#define TONE_NEUTRAL 4

// three.js ReinhardToneMapping: saturate(c / (1 + c)).
vec3 reinhard(vec3 c) {
    return clamp(c / (1.0 + c), 0.0, 1.0);
}

// three.js RRTAndODTFit (Stephen Hill's fit of the ACES RRT + ODT).
vec3 rrtAndOdtFit(vec3 v) {
    vec3 a = v * (v + 0.0245786) - 0.000090537;
    vec3 b = v * (0.983729 * v + 0.4329510) + 0.238081;
    return a / b;
}

// three.js ACESFilmicToneMapping: c / 0.6 (three.js #19621), input matrix, fit, output matrix, saturate.
vec3 acesFilmic(vec3 c) {
    const mat3 ACESInputMat = mat3(
        vec3(0.59719, 0.07600, 0.02840),
        vec3(0.35458, 0.90834, 0.13383),
        vec3(0.04823, 0.01566, 0.83777));
    const mat3 ACESOutputMat = mat3(
        vec3(1.60475, -0.10208, -0.00327),
        vec3(-0.53108, 1.10813, -0.07276),
        vec3(-0.07367, -0.00605, 1.07602));
    c = ACESInputMat * (c / 0.6);
    c = rrtAndOdtFit(c);
    c = ACESOutputMat * c;
    return clamp(c, 0.0, 1.0);
}

// three.js agxDefaultContrastApprox: the 6th-order sigmoid fit.
vec3 agxDefaultContrastApprox(vec3 x) {
    vec3 x2 = x * x;
    vec3 x4 = x2 * x2;
    return 15.5 * x4 * x2 - 40.14 * x4 * x + 31.96 * x4 - 6.868 * x2 * x + 0.4298 * x2 + 0.1191 * x - 0.00232;
}

// three.js AgXToneMapping: Rec.2020, inset, log2 encoding over [-12.47393, 4.026069] EV, sigmoid, outset,
// pow 2.2, back to sRGB, clamp.
vec3 agx(vec3 c) {
    const mat3 LINEAR_SRGB_TO_LINEAR_REC2020 = mat3(
        vec3(0.6274, 0.0691, 0.0164),
        vec3(0.3293, 0.9195, 0.0880),
        vec3(0.0433, 0.0113, 0.8956));
    const mat3 LINEAR_REC2020_TO_LINEAR_SRGB = mat3(
        vec3(1.6605, -0.1246, -0.0182),
        vec3(-0.5876, 1.1329, -0.1006),
        vec3(-0.0728, -0.0083, 1.1187));
    const mat3 AgXInsetMatrix = mat3(
        vec3(0.856627153315983, 0.137318972929847, 0.11189821299995),
        vec3(0.0951212405381588, 0.761241990602591, 0.0767994186031903),
        vec3(0.0482516061458583, 0.101439036467562, 0.811302368396859));
    const mat3 AgXOutsetMatrix = mat3(
        vec3(1.1271005818144368, -0.1413297634984383, -0.14132976349843826),
        vec3(-0.11060664309660323, 1.157823702216272, -0.11060664309660294),
        vec3(-0.016493938717834573, -0.016493938717834257, 1.2519364065950405));
    const float AgxMinEv = -12.47393;
    const float AgxMaxEv = 4.026069;
    c = LINEAR_SRGB_TO_LINEAR_REC2020 * c;
    c = AgXInsetMatrix * c;
    c = clamp((log2(max(c, 1e-10)) - AgxMinEv) / (AgxMaxEv - AgxMinEv), 0.0, 1.0);
    c = agxDefaultContrastApprox(c);
    c = AgXOutsetMatrix * c;
    c = pow(max(c, vec3(0.0)), vec3(2.2));
    c = LINEAR_REC2020_TO_LINEAR_SRGB * c;
    return clamp(c, 0.0, 1.0);
}

// Khronos PBR Neutral (as three.js NeutralToneMapping): offset by min(r,g,b), identity below Ks = 0.76, above
// it a compressed peak and a desaturation toward it.
vec3 pbrNeutral(vec3 c) {
    const float StartCompression = 0.8 - 0.04;
    const float Desaturation = 0.15;
    float x = min(c.r, min(c.g, c.b));
    float offset = x < 0.08 ? x - 6.25 * x * x : 0.04;
    c -= offset;
    float peak = max(c.r, max(c.g, c.b));
    if (peak < StartCompression) return c;
    const float d = 1.0 - StartCompression;
    float newPeak = 1.0 - d * d / (peak + d - StartCompression);
    c *= newPeak / peak;
    float g = 1.0 - 1.0 / (Desaturation * (peak - newPeak) + 1.0);
    return mix(c, vec3(newPeak), g);
}

// The curve `mode` (TONE_*) of exposed radiance c; TONE_CLAMP leaves c as it is (the sRGB encoder clamps).
vec3 toneMap(vec3 c, int mode) {
    if (mode == TONE_REINHARD) return reinhard(c);
    if (mode == TONE_ACES) return acesFilmic(c);
    if (mode == TONE_AGX) return agx(c);
    if (mode == TONE_NEUTRAL) return pbrNeutral(c);
    return c;
}
