// ============================================================================
// Texture lookup by hand (docs/model.md, "Textures"): bilinear on level 0 from four texelFetch reads, so no
// implicit derivatives (undefined inside the trace loop) and no hardware weight quantisation; the same
// arithmetic as the float64 twin, raytracer/reference/texture.py. Row 0 is the image file's top row, texel
// centres are at (i + 0.5) / size, v = 0 at row 0. bilinearLayer reads the mesh textures; the environment map
// has its own envBilinear on a samplerBuffer (environment.glsl), and env_light.glsl shares only wrapTexel.
// ============================================================================

#define WRAP_REPEAT 0
#define WRAP_CLAMP 1
#define WRAP_MIRROR 2

// The texel index that integer index i reads along an axis of `size` texels under wrap `mode`.
int wrapTexel(int i, int size, int mode) {
    if (mode == WRAP_CLAMP) return clamp(i, 0, size - 1);
    int period = mode == WRAP_MIRROR ? 2 * size : size;
    int k = i - period * int(floor(float(i) / float(period)));  // mod with a non-negative result
    return (mode == WRAP_MIRROR && k >= size) ? 2 * size - 1 - k : k;
}

// Along one axis: the two texels around x (in [0, 1) units) and the weight of the second.
ivec2 bilinearWeights(float x, int size, int mode, out float f) {
    float s = x * float(size) - 0.5;
    float i0 = floor(s);
    f = s - i0;
    int i = int(i0);
    return ivec2(wrapTexel(i, size, mode), wrapTexel(i + 1, size, mode));
}

// The bilinear value of layer `layer` of a texture array at uv.
vec4 bilinearLayer(sampler2DArray tex, int layer, vec2 uv, ivec2 wrap) {
    ivec2 size = textureSize(tex, 0).xy;
    float fx, fy;
    ivec2 x = bilinearWeights(uv.x, size.x, wrap.x, fx);
    ivec2 y = bilinearWeights(uv.y, size.y, wrap.y, fy);
    vec4 top = mix(texelFetch(tex, ivec3(x.x, y.x, layer), 0), texelFetch(tex, ivec3(x.y, y.x, layer), 0), fx);
    vec4 bottom = mix(texelFetch(tex, ivec3(x.x, y.y, layer), 0), texelFetch(tex, ivec3(x.y, y.y, layer), 0), fx);
    return mix(top, bottom, fy);
}
