// ============================================================================
// Pinhole camera at the origin of camera space (docs/model.md, "Camera").
// ============================================================================

uniform vec3 uCamForward;
uniform vec3 uCamRight;
uniform vec3 uCamUp;
uniform float uTanHalfFov;  // the paper's focal = tan(FOV / 2)
uniform vec2 uResolution;   // render target size in pixels
uniform vec3 uRayOrigin;    // the camera in the uploaded frame: 0 when positions are camera-relative

// rd = normalize(f + x r + y u) through the pixel centre; gl_FragCoord counts rows from the bottom,
// so 2 * fragCoord / size - 1 is (2(i + 1/2)/W - 1, 1 - 2(j + 1/2)/H) with j from the top.
vec3 primaryRay(vec2 fragCoord) {
    vec2 ndc = 2.0 * fragCoord / uResolution - 1.0;
    float x = ndc.x * (uResolution.x / uResolution.y) * uTanHalfFov;
    float y = ndc.y * uTanHalfFov;
    return normalize(uCamForward + x * uCamRight + y * uCamUp);
}
