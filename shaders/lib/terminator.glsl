// ============================================================================
// The shadow terminator fix for smooth meshes: Hanika, "Hacking the Shadow Terminator", Ray Tracing Gems II,
// ch. 4 (2021). Twin: raytracer/reference/terminator.py. Shadow rays start from P' = sum_i b_i q_i with
// q_i = P - min(0, (P - v_i) . n_i) n_i: P lifted onto each vertex's tangent plane that it lies below.
// ============================================================================

vec3 terminatorPoint(vec3 p, vec3 bary, vec3 v0, vec3 v1, vec3 v2, vec3 n0, vec3 n1, vec3 n2) {
    // sum_i b_i q_i = P - sum_i b_i min(0, (P - v_i) . n_i) n_i (sum b_i = 1): exactly P where nothing lifts
    return p - (bary.x * min(0.0, dot(p - v0, n0)) * n0 + bary.y * min(0.0, dot(p - v1, n1)) * n1 +
                bary.z * min(0.0, dot(p - v2, n2)) * n2);
}
