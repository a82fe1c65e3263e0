#version 330 core
// Shows the linear radiance image in the window: exposure and tone curve (lib/tonemap.glsl), then
// clamp to [0,1] and the sRGB curve.
uniform sampler2D uImage;
uniform vec2 uWindowSize;
uniform float uExposureScale;  // 2^EV (1: exposure 0, and c * 1 == c exactly)
uniform int uToneMap;          // TONE_* (0: clamp, today's image bit for bit)
out vec4 fragColor;

#include "lib/tonemap.glsl"

// IEC 61966-2-1 piecewise sRGB encoding, the same curve the PNG writer uses.
vec3 srgbEncode(vec3 c) {
    c = clamp(c, 0.0, 1.0);
    vec3 lo = 12.92 * c;
    vec3 hi = 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055;
    return mix(hi, lo, lessThanEqual(c, vec3(0.0031308)));
}

void main() {
    vec3 linear = texture(uImage, gl_FragCoord.xy / uWindowSize).rgb;
    fragColor = vec4(srgbEncode(toneMap(linear * uExposureScale, uToneMap)), 1.0);
}
