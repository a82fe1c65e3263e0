"""The shipped environment map, made here (no HDRI can be downloaded): python -m raytracer.tools.sky_map [FILE]

A clear sky by the analytic model of A. J. Preetham, P. Shirley and B. Smits, "A Practical Analytic Model for
Daylight", SIGGRAPH 1999 (their eqs. and appendix A.2: the Perez et al. 1993 distribution with coefficients
linear in turbidity T, the zenith luminance and chromaticity), plus a sun disc of the sun's real solid angle
and a grey Lambertian ground, as an equirectangular map in the project's convention (docs/model.md, "The
environment map"; row 0 straight up).

- Sky: Y(theta, gamma) = Y_z F(theta, gamma) / F(0, theta_s), the same for the chromaticities x and y, with
  F(theta, gamma) = (1 + A exp(B / cos theta)) (1 + C exp(D gamma) + E cos^2 gamma), theta the zenith angle of
  the view direction, gamma its angle to the sun, theta_s the sun's zenith angle; xyY -> XYZ -> linear sRGB
  (IEC 61966-2-1 matrix).  Y in cd/m^2 (Preetham's Y_z is in kcd/m^2), written divided by RADIANCE_UNIT.
- Sun: a disc of angular radius 0.2667 degrees (solid angle 2 pi (1 - cos r) = 6.8e-5 sr) of luminance
  SUN_LUMINANCE (cd/m^2 outside the atmosphere, ~1.9e9 for the solar constant's luminous part) times
  exp(-0.1 T m) (a broadband attenuation by the relative air mass m of Kasten & Young 1989, an approximation
  this tool states, not Preetham's spectral transmittance), white.  It is smaller than a texel, so each texel
  gets the disc's luminance times the fraction of its solid angle the disc covers (64 x 64 samples a texel):
  the sum of texel value x texel solid angle is the disc's radiance x solid angle.
- Ground (below the horizon): radiance = albedo x (horizontal irradiance of sky and sun) / pi, a Lambertian
  ground lit by this sky.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

from ..core.hdr_io import write_hdr_bytes
from ..core.image_io import write_atomic
from ..resources import SCENE_DIR

SUN_RADIUS_DEG = 0.2667  # the sun's mean angular radius
SUN_SOLID_ANGLE = 2.0 * math.pi * (1.0 - math.cos(math.radians(SUN_RADIUS_DEG)))
SUN_LUMINANCE = 1.9e9  # cd/m^2 outside the atmosphere
RADIANCE_UNIT = 1e4  # cd/m^2 per map unit: a clear sky is ~0.3 .. 1 of them
XYZ_TO_SRGB = np.array([[3.2406, -1.5372, -0.4986], [-0.9689, 1.8758, 0.0415], [0.0557, -0.2040, 1.0570]])

# Preetham et al. 1999, appendix A.2: Perez coefficients (A..E) = a T + b, for Y, x, y.
PEREZ = {
    "Y": ((0.1787, -1.4630), (-0.3554, 0.4275), (-0.0227, 5.3251), (0.1206, -2.5771), (-0.0670, 0.3703)),
    "x": ((-0.0193, -0.2592), (-0.0665, 0.0008), (-0.0004, 0.2125), (-0.0641, -0.8989), (-0.0033, 0.0452)),
    "y": ((-0.0167, -0.2608), (-0.0950, 0.0092), (-0.0079, 0.2102), (-0.0441, -1.6537), (-0.0109, 0.0529)),
}
ZENITH_X = np.array([[0.00166, -0.00375, 0.00209, 0.0], [-0.02903, 0.06377, -0.03202, 0.00394],
                     [0.11693, -0.21196, 0.06052, 0.25886]])  # fmt: skip
ZENITH_Y = np.array([[0.00275, -0.00610, 0.00317, 0.0], [-0.04214, 0.08970, -0.04153, 0.00516],
                     [0.15346, -0.26756, 0.06670, 0.26688]])  # fmt: skip


def perez(theta: np.ndarray, gamma: np.ndarray, coeffs: tuple[float, ...]) -> np.ndarray:
    """F(theta, gamma) = (1 + A e^(B / cos theta)) (1 + C e^(D gamma) + E cos^2 gamma)."""
    a, b, c, d, e = coeffs
    return (1.0 + a * np.exp(b / np.cos(theta))) * (1.0 + c * np.exp(d * gamma) + e * np.cos(gamma) ** 2)


def zenith(turbidity: float, theta_s: float) -> tuple[float, float, float]:
    """(Y_z in cd/m^2, x_z, y_z): Preetham's zenith luminance (kcd/m^2 there) and chromaticities."""
    t = turbidity
    chi = (4.0 / 9.0 - t / 120.0) * (math.pi - 2.0 * theta_s)
    y_lum = ((4.0453 * t - 4.9710) * math.tan(chi) - 0.2155 * t + 2.4192) * 1000.0
    tv, sv = np.array([t * t, t, 1.0]), np.array([theta_s**3, theta_s**2, theta_s, 1.0])
    return y_lum, float(tv @ ZENITH_X @ sv), float(tv @ ZENITH_Y @ sv)


def sky_xyY(theta: np.ndarray, gamma: np.ndarray, turbidity: float, theta_s: float) -> np.ndarray:
    """(..., 3) Y (cd/m^2), x, y of the sky toward zenith angle theta (< pi/2), angle gamma from the sun."""
    zen = zenith(turbidity, theta_s)
    out = []
    for value, key in zip(zen, ("Y", "x", "y"), strict=True):
        coeffs = tuple(a * turbidity + b for a, b in PEREZ[key])
        out.append(value * perez(theta, gamma, coeffs) / perez(np.array(0.0), np.array(theta_s), coeffs))
    return np.stack(out, axis=-1)


def xyY_to_srgb(xyY: np.ndarray) -> np.ndarray:
    Y, x, y = xyY[..., 0], xyY[..., 1], xyY[..., 2]
    xyz = np.stack([x * Y / y, Y, (1.0 - x - y) * Y / y], axis=-1)
    return np.maximum(xyz @ XYZ_TO_SRGB.T, 0.0)


def direction(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """The map's convention at rotation 0: theta = pi v, phi = 2 pi (u - 1/2), d = (sin th cos ph, cos th,
    sin th sin ph)."""
    th, ph = math.pi * v, 2.0 * math.pi * (u - 0.5)
    return np.stack([np.sin(th) * np.cos(ph), np.cos(th), np.sin(th) * np.sin(ph)], axis=-1)


def sun_direction(elevation: float, azimuth: float) -> np.ndarray:
    """Unit direction of a sun `elevation` degrees above the horizon, `azimuth` degrees from +X toward +Z."""
    e, a = math.radians(elevation), math.radians(azimuth)
    return np.array([math.cos(e) * math.cos(a), math.sin(e), math.cos(e) * math.sin(a)])


def air_mass(elevation: float) -> float:
    """Kasten & Young 1989: m = 1 / (sin h + 0.50572 (h + 6.07995 deg)^-1.6364)."""
    return 1.0 / (math.sin(math.radians(elevation)) + 0.50572 * (elevation + 6.07995) ** -1.6364)


def sun_radiance(elevation: float, turbidity: float) -> float:
    """The disc's luminance in map units."""
    return SUN_LUMINANCE * math.exp(-0.1 * turbidity * air_mass(elevation)) / RADIANCE_UNIT


def make_map(
    width: int = 512,
    height: int = 256,
    turbidity: float = 2.5,
    elevation: float = 25.0,
    azimuth: float = -60.0,
    ground_albedo: float = 0.25,
) -> np.ndarray:
    """The (H, W, 3) float32 map, row 0 straight up."""
    v, u = np.meshgrid((np.arange(height) + 0.5) / height, (np.arange(width) + 0.5) / width, indexing="ij")
    d = direction(u, v)
    s = sun_direction(elevation, azimuth)
    theta_s = math.pi / 2 - math.radians(elevation)
    above = d[..., 1] > 0.0
    theta = np.arccos(np.clip(d[..., 1], 1e-6, 1.0))
    gamma = np.arccos(np.clip(d @ s, -1.0, 1.0))
    rgb = np.where(above[..., None], xyY_to_srgb(sky_xyY(theta, gamma, turbidity, theta_s)) / RADIANCE_UNIT, 0.0)
    # the sun disc: each texel's covered share of its solid angle, by 64 x 64 samples in (u, cos theta)
    k = 64
    sun_rgb = sun_radiance(elevation, turbidity)
    cos_r = math.cos(math.radians(SUN_RADIUS_DEG))
    near = np.argwhere(gamma < math.radians(SUN_RADIUS_DEG) + 2.0 * math.pi / min(width, height))
    for j, i in near:
        z0, z1 = math.cos(math.pi * j / height), math.cos(math.pi * (j + 1) / height)
        uu = (i + (np.arange(k) + 0.5) / k) / width
        zz = z0 + (np.arange(k) + 0.5) / k * (z1 - z0)  # uniform in cos theta: equal solid angles
        uu, zz = np.meshgrid(uu, zz)
        dd = direction(uu, np.arccos(zz) / math.pi)
        rgb[j, i] += sun_rgb * float(np.mean(dd @ s >= cos_r))
    # the ground: Lambertian, lit by the upper hemisphere of this map
    d_omega = (2.0 * math.pi / width) * (np.cos(math.pi * np.arange(height) / height)
                                         - np.cos(math.pi * (np.arange(height) + 1) / height))  # fmt: skip
    e_h = np.einsum("hwc,hw,h->c", rgb, np.maximum(d[..., 1], 0.0), d_omega)
    rgb[~above] = ground_albedo * e_h / math.pi
    return rgb.astype(np.float32)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m raytracer.tools.sky_map", description=__doc__.splitlines()[0])
    p.add_argument("file", nargs="?", default=str(SCENE_DIR / "maps" / "preetham-sky.hdr"), help="the .hdr to write")
    p.add_argument("--width", type=int, default=512)
    p.add_argument("--turbidity", type=float, default=2.5)
    p.add_argument("--elevation", type=float, default=25.0, help="the sun's elevation in degrees")
    p.add_argument("--azimuth", type=float, default=-60.0, help="degrees from +X toward +Z")
    args = p.parse_args(argv)
    texels = make_map(args.width, args.width // 2, args.turbidity, args.elevation, args.azimuth)
    path = Path(args.file)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_atomic(path, write_hdr_bytes(texels), "sky_map")
    print(f"wrote {path} ({texels.shape[1]} x {texels.shape[0]}, max {texels.max():.4g})", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
