"""The shipped map's generator (raytracer/tools/sky_map.py) against the model it states: Preetham et al. 1999's
zenith values and Perez distribution, the sun disc's radiance x solid angle, the Lambertian ground, and the
shipped file is what the tool makes and loads as a scene."""

from __future__ import annotations

import math

import numpy as np

from raytracer.core.hdr_io import read_environment
from raytracer.resources import SCENE_DIR
from raytracer.tools import sky_map as sm


def test_zenith_is_preethams_closed_form():
    # Preetham A.2 at T = 2.5, sun 25 degrees up (theta_s = 65 degrees): written out by hand from the paper
    t, ts = 2.5, math.radians(65.0)
    chi = (4 / 9 - t / 120) * (math.pi - 2 * ts)
    yz = ((4.0453 * t - 4.9710) * math.tan(chi) - 0.2155 * t + 2.4192) * 1000
    xz = (0.00166 * ts**3 - 0.00375 * ts**2 + 0.00209 * ts) * t * t + (
        -0.02903 * ts**3 + 0.06377 * ts**2 - 0.03202 * ts + 0.00394) * t + (
        0.11693 * ts**3 - 0.21196 * ts**2 + 0.06052 * ts + 0.25886)  # fmt: skip
    got = sm.zenith(t, ts)
    assert math.isclose(got[0], yz, rel_tol=1e-12) and math.isclose(got[1], xz, rel_tol=1e-12)
    # the sky straight up is the zenith value: F(0, theta_s) / F(0, theta_s) = 1
    np.testing.assert_allclose(sm.sky_xyY(np.array(0.0), np.array(ts), t, ts), got, rtol=1e-12)
    assert 0.2 < got[1] < 0.3 and 0.2 < got[2] < 0.3, "a clear sky's zenith is bluish (white: 0.313, 0.329)"


def test_sun_disc_carries_its_radiance_times_its_solid_angle_and_the_ground_is_lambertian():
    w, h, elev, az = 256, 128, 30.0, 40.0
    with_sun = sm.make_map(w, h, 2.5, elev, az).astype(np.float64)
    d_omega = (2 * math.pi / w) * (np.cos(math.pi * np.arange(h) / h) - np.cos(math.pi * (np.arange(h) + 1) / h))
    v, u = np.meshgrid((np.arange(h) + 0.5) / h, (np.arange(w) + 0.5) / w, indexing="ij")
    d = sm.direction(u, v)
    s = sm.sun_direction(elev, az)
    near = np.degrees(np.arccos(np.clip(d @ s, -1, 1))) < 3.0
    theta_s = math.pi / 2 - math.radians(elev)
    theta = np.arccos(np.clip(d[..., 1], 1e-6, 1))
    gamma = np.arccos(np.clip(d @ s, -1, 1))
    sky = sm.xyY_to_srgb(sm.sky_xyY(theta, gamma, 2.5, theta_s)) / sm.RADIANCE_UNIT
    # the sun's share is the excess over the sky model near it
    excess = (with_sun - np.where((d[..., 1] > 0)[..., None], sky, 0.0))[near]
    energy = float((excess[:, 1] * d_omega[np.nonzero(near)[0]]).sum())
    want = sm.sun_radiance(elev, 2.5) * sm.SUN_SOLID_ANGLE
    assert abs(energy / want - 1) < 0.02, (energy, want)
    # the ground below the horizon is albedo x E_h / pi, E_h the horizontal irradiance of the model itself (not of
    # the map's texels): the sun's closed form L_sun Omega_sun sin(elevation), and the sky's radiance integrated
    # by a midpoint rule on 1024 x 2048 cells in (cos theta, phi), a grid the tool does not use. The map holds the
    # sun at texel centres up to half a texel (0.7 deg) from the disc's, so its cos theta is off by up to
    # tan(theta_s) pi / 256 = 2 %, on a share of E_h under 0.75: 1.5 %.
    z = (np.arange(1024) + 0.5) / 1024
    phi = (np.arange(2048) + 0.5) / 2048 * 2 * math.pi
    zz, pp = np.meshgrid(z, phi, indexing="ij")
    dd = np.stack([np.sqrt(1 - zz**2) * np.cos(pp), zz, np.sqrt(1 - zz**2) * np.sin(pp)], axis=-1)
    l_sky = sm.xyY_to_srgb(sm.sky_xyY(np.arccos(zz), np.arccos(np.clip(dd @ s, -1, 1)), 2.5, theta_s))
    e_sky = np.einsum("abc,ab->c", l_sky / sm.RADIANCE_UNIT, zz) * (2 * math.pi / 2048) / 1024
    e_sun = sm.sun_radiance(elev, 2.5) * sm.SUN_SOLID_ANGLE * math.sin(math.radians(elev))
    assert np.all(e_sun / (e_sky + e_sun) < 0.75)
    ground, want = with_sun[d[..., 1] < 0], 0.25 * (e_sky + e_sun) / math.pi
    assert np.all(np.abs(ground / want - 1) <= 1.5e-2), (ground[0], want)


def test_the_shipped_map_is_the_tools_output_and_the_scene_loads():
    from raytracer.core.loader import load_scene

    shipped = read_environment(SCENE_DIR / "maps" / "preetham-sky.hdr")
    made = sm.make_map()
    assert shipped.shape == (256, 512, 3)
    assert np.all(np.abs(shipped - made) <= made.max(axis=2, keepdims=True) * 2.0**-7)  # RGBE's 8-bit mantissa
    scene = load_scene(SCENE_DIR / "environment.toml")
    assert scene.sky.light and scene.sky.environment == __import__(
        "raytracer.core.environment", fromlist=["x"]).EnvironmentMap(shipped)  # fmt: skip
