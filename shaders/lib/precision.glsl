// ============================================================================
// The arithmetic type of the tracer: float, or double with DOUBLE_PRECISION (GLSL 4.00).
// GLSL has no double exp/sin/cos: those are taken in float (the only places float64 is lost).
// ============================================================================

#if DOUBLE_PRECISION
#define real double
#define rvec2 dvec2
#define rvec3 dvec3
#define rvec4 dvec4
rvec3 rexp(rvec3 x) { return rvec3(exp(vec3(x))); }
#else
#define real float
#define rvec2 vec2
#define rvec3 vec3
#define rvec4 vec4
rvec3 rexp(rvec3 x) { return exp(x); }
#endif
