// ============================================================================
// Pinhole camera at the origin of camera space (docs/model.md, "Camera").
// ============================================================================

uniform rvec3 uCamForward;
uniform rvec3 uCamRight;
uniform rvec3 uCamUp;
uniform real uTanHalfFov;  // the paper's focal = tan(FOV / 2)
uniform rvec2 uResolution;   // render target size in pixels
uniform rvec3 uRayOrigin;    // the camera in the uploaded frame: 0 when positions are camera-relative

// rd = normalize(f + x r + y u) through the pixel centre; gl_FragCoord counts rows from the bottom,
// so 2 * fragCoord / size - 1 is (2(i + 1/2)/W - 1, 1 - 2(j + 1/2)/H) with j from the top.
rvec3 primaryRay(rvec2 fragCoord) {
    rvec2 ndc = 2.0 * fragCoord / uResolution - 1.0;
    real x = ndc.x * (uResolution.x / uResolution.y) * uTanHalfFov;
    real y = ndc.y * uTanHalfFov;
    return normalize(uCamForward + x * uCamRight + y * uCamUp);
}
