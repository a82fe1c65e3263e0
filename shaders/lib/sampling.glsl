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
float rand() {
    gRng = pcgHash(gRng);
    return float(gRng >> 8) * (1.0 / 16777216.0);
}

const float PI = 3.14159265358979;

// Uniform point in the unit disc (polar map: r = sqrt(u1), phi = 2 pi u2).
vec2 sampleDisk() {
    float r = sqrt(rand());
    float phi = 2.0 * PI * rand();
    return r * vec2(cos(phi), sin(phi));
}

// Orthonormal t, b with n (Duff et al., "Building an Orthonormal Basis, Revisited", JCGT 2017).
void basis(vec3 n, out vec3 t, out vec3 b) {
    float s = n.z >= 0.0 ? 1.0 : -1.0;
    float a = -1.0 / (s + n.z);
    float c = n.x * n.y * a;
    t = vec3(1.0 + s * n.x * n.x * a, s * c, -s * n.x);
    b = vec3(c, s + n.y * n.y * a, -n.y);
}

// Cosine-distributed direction about n (Malley: project a disc sample onto the hemisphere).
vec3 sampleCosine(vec3 n) {
    vec2 d = sampleDisk();
    vec3 t, b;
    basis(n, t, b);
    return normalize(d.x * t + d.y * b + sqrt(max(0.0, 1.0 - dot(d, d))) * n);
}
