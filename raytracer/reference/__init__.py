"""Float64 CPU reference renderer: docs/model.md evaluated directly, vectorised over rays.

Independent of the GPU path: it reads only the `Scene`.  Its modules mirror shaders/lib/ one to
one (docs/model.md, "Equations and their code"): `physics` is fresnel.glsl + intersect.glsl,
`query`, `sky`, `surface`, `lights` and `integrator` the files of the same names, and `camera`,
`sampling` the pixel rays and random numbers.
"""

from .camera import camera_basis, jittered_rays, primary_rays
from .env_light import env_irradiance, power_heuristic
from .environment import env_uv, environment
from .integrator import CHUNK, branch_weights, primary_hits, render_reference, trace_rays
from .lights import local_term
from .physics import (
    beer_lambert,
    fr_dielectric,
    fr_schlick,
    pla_intersect,
    reflect,
    refract_dir,
    sin2_theta_t,
    sph_intersect,
    sph_occludes,
)
from .sampling import STREAM_JITTER, STREAM_TRACE
from .sky import sky
from .surface import surface_at
from .world import NO_PRIMITIVE

__all__ = [
    "CHUNK",
    "NO_PRIMITIVE",
    "STREAM_JITTER",
    "STREAM_TRACE",
    "beer_lambert",
    "branch_weights",
    "camera_basis",
    "env_irradiance",
    "env_uv",
    "environment",
    "fr_dielectric",
    "fr_schlick",
    "jittered_rays",
    "local_term",
    "pla_intersect",
    "power_heuristic",
    "primary_hits",
    "primary_rays",
    "reflect",
    "refract_dir",
    "render_reference",
    "sin2_theta_t",
    "sky",
    "sph_intersect",
    "sph_occludes",
    "surface_at",
    "trace_rays",
]
