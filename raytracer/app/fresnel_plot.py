"""The panel's physics plot: a glass sphere's reflectance against the angle of incidence.

The curves come from the float64 reference's own functions (raytracer.reference: fr_dielectric is
eqs. (8)-(10) with TIR (11), fr_schlick is Schlick's approximation), so the plot is the model the
shader follows, not a second implementation of it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..reference import fr_dielectric, fr_schlick, sin2_theta_t


@dataclass(frozen=True)
class FresnelCurves:
    angle: np.ndarray  # degrees of incidence, 0 ... 90
    exact_outside: np.ndarray  # arriving from outside the sphere (eta_i = 1, eta_t = ior)
    exact_inside: np.ndarray  # arriving from inside (eta_i = ior, eta_t = 1): 1 past the critical angle
    schlick_outside: np.ndarray  # F0 = ((ior - 1) / (ior + 1))^2 with cos(theta_i)
    schlick_inside: np.ndarray  # the same F0 with cos(theta_t) of the way out; 1 on TIR
    critical_angle: float | None  # degrees, eq. (11), on the side where the light meets the lower index
    critical_inside: bool  # True: TIR happens from inside (ior > 1); False: from outside (ior < 1)


def critical_angle(eta_i: float, eta_t: float) -> float | None:
    """Eq. (11): sin(theta_c) = eta_t / eta_i, in degrees; None unless eta_i > eta_t (no TIR)."""
    return math.degrees(math.asin(eta_t / eta_i)) if eta_i > eta_t else None


def schlick_f0(ior: float) -> float:
    """Reflectance at normal incidence of an interface between 1 and `ior`, eq. (10) at theta = 0."""
    return ((ior - 1.0) / (ior + 1.0)) ** 2


def fresnel_curves(ior: float, samples: int = 181) -> FresnelCurves:
    """The plot's curves at `samples` angles from 0 to 90 degrees."""
    angle = np.linspace(0.0, 90.0, samples)
    cos_i = np.cos(np.radians(angle))
    cos_i[-1] = 0.0  # cos(90 deg) is 6e-17 in floating point: grazing exactly
    f0 = schlick_f0(ior)
    sin2_t = sin2_theta_t(cos_i, 1.0 / ior)  # leaving the sphere: Snell with eta_t / eta_i = 1 / ior
    cos_t = np.sqrt(np.maximum(0.0, 1.0 - sin2_t))
    schlick_in = np.where(sin2_t >= 1.0, 1.0, fr_schlick(f0, cos_t))
    inside = ior > 1.0
    return FresnelCurves(
        angle=angle,
        exact_outside=np.asarray(fr_dielectric(cos_i, ior), float),
        exact_inside=np.asarray(fr_dielectric(-cos_i, ior), float),  # cos < 0: from inside (pbrt's convention)
        schlick_outside=np.asarray(fr_schlick(f0, cos_i), float),
        schlick_inside=np.asarray(schlick_in, float),
        critical_angle=critical_angle(ior, 1.0) if inside else critical_angle(1.0, ior),
        critical_inside=inside,
    )
