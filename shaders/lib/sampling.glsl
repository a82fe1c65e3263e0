// ============================================================================
// Random numbers and sample warps for the Monte Carlo options (docs/model.md, "Sampling").
// ============================================================================

uniform uint uSeed;    // --seed
uniform uint uSample;  // index of this pass's sample per pixel
uniform bool uJitter;  // sub-pixel jitter (spp > 1, progressive refinement); off: pixel centres

uint gRng;

// PCG hash (Jarzynski & Olano, "Hash Functions for GPU Rendering", JCGT 2020).
uint pcgHash(uint v) {
    uint state = v * 747796405u + 2891336453u;
    uint word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

void seedRng(uvec2 pixel) {
    gRng = pcgHash(pixel.x + pcgHash(pixel.y + pcgHash(uSample + pcgHash(uSeed))));
}

// Uniform in [0, 1) with 24 random bits.
real rand() {
    gRng = pcgHash(gRng);
    return real(gRng >> 8) * (1.0 / 16777216.0);
}

const real PI = 3.14159265358979;

// Uniform point in the unit disc (polar map: r = sqrt(u1), phi = 2 pi u2).
rvec2 sampleDisk() {
    real r = sqrt(rand());
    real phi = 2.0 * PI * rand();
    return r * rvec2(cos(float(phi)), sin(float(phi)));  // no double trigonometry in GLSL
}

// Orthonormal t, b with n (Duff et al., "Building an Orthonormal Basis, Revisited", JCGT 2017).
void basis(rvec3 n, out rvec3 t, out rvec3 b) {
    real s = n.z >= 0.0 ? 1.0 : -1.0;
    real a = -1.0 / (s + n.z);
    real c = n.x * n.y * a;
    t = rvec3(1.0 + s * n.x * n.x * a, s * c, -s * n.x);
    b = rvec3(c, s + n.y * n.y * a, -n.y);
}

// Cosine-distributed direction about n (Malley: project a disc sample onto the hemisphere).
rvec3 sampleCosine(rvec3 n) {
    rvec2 d = sampleDisk();
    rvec3 t, b;
    basis(n, t, b);
    return normalize(d.x * t + d.y * b + sqrt(max(0.0, 1.0 - dot(d, d))) * n);
}
