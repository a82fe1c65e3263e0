// ============================================================================
// A mesh hit's file material (issue #27; docs/model.md, "Materials from the model file"):
// rho = factor x texture(u, 1 - v) x vertex colour. Twin: raytracer/reference/material.py.
// Needs texture.glsl; only compiled with HAS_MESH_MATERIALS.
// ============================================================================

uniform samplerBuffer uMeshAttribs;        // 5 texels per slot: (uv0, uv1), (uv2, 0, 0), colour 0, 1, 2
uniform sampler2DArray uMaterialTextures;  // unit 8: linear RGB32F layers of one common size

// The interpolated uv b0 uv0 + b1 uv1 + b2 uv2 (trimesh's convention, v up) of a hit on a slot.
vec2 meshUv(int slot, vec4 bary) {
    vec4 a = texelFetch(uMeshAttribs, 5 * slot);
    vec2 uv2 = texelFetch(uMeshAttribs, 5 * slot + 1).xy;
    return bary.x * a.xy + bary.y * a.zw + bary.z * uv2;
}

// The linear texel of a material at uv, looked up at (u, 1 - v): row 0 is the file's top row.
vec3 meshTexel(int material, vec2 uv) {
    vec4 t = texelFetch(uMeshMaterial, MESH_MATERIAL_STRIDE * material + 3);  // layer, wrap u, wrap v
    if (t.x < 0.0) return vec3(1.0);
    return bilinearLayer(uMaterialTextures, int(t.x), vec2(uv.x, 1.0 - uv.y), ivec2(t.yz)).rgb;
}

// rho = factor x texel x interpolated vertex colour, each where the material uses it.
vec3 meshRho(int material, int slot, vec4 bary) {
    vec3 rho = texelFetch(uMeshMaterial, MESH_MATERIAL_STRIDE * material).rgb * meshTexel(material, meshUv(slot, bary));
    if (texelFetch(uMeshMaterial, MESH_MATERIAL_STRIDE * material + 2).w != 0.0) {
        rho *= bary.x * texelFetch(uMeshAttribs, 5 * slot + 2).rgb + bary.y * texelFetch(uMeshAttribs, 5 * slot + 3).rgb +
               bary.z * texelFetch(uMeshAttribs, 5 * slot + 4).rgb;
    }
    return rho;
}
