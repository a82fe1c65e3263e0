"""The float64 CPU reference against closed forms and textbook values (no OpenGL).

Every expected value is computed here independently of raytracer/reference/: the Fresnel
equations in their s/p form with Snell's law, exact ray-sphere roots in rational / 60-digit
decimal arithmetic, and per-pixel geometry solved in this file.  docs/model.md is the contract.
"""

from __future__ import annotations

import math
from decimal import Decimal, localcontext
from fractions import Fraction

import numpy as np
import pytest

from raytracer.core.loader import parse_scene
from raytracer.core.scene import Camera, Light, Plane, Render, Scene, Sky, Sphere
from raytracer.reference import (
    beer_lambert,
    branch_weights,
    fr_dielectric,
    fr_schlick,
    pla_intersect,
    primary_rays,
    reflect,
    refract_dir,
    render_reference,
    sin2_theta_t,
    sph_intersect,
    sph_occludes,
    trace_rays,
)

ETA_GLASS = 1.5


# --------------------------------------------------------------------------- independent formulas


def textbook_fresnel(theta_i: float, n1: float, n2: float) -> tuple[float, float]:
    """(R, T) unpolarised, from the amplitude coefficients and Snell's law n1 sin i = n2 sin t.

    Hecht, *Optics* (5th ed.), sec. 4.6.2, eqs (4.42)-(4.45) and (4.56)-(4.62); R = 1, T = 0 past
    the critical angle.  T is the transmitted *power* fraction, (n2 cos t / n1 cos i) * t^2.
    """
    sin_t = n1 / n2 * math.sin(theta_i)
    if sin_t >= 1.0:
        return 1.0, 0.0
    ci, ct = math.cos(theta_i), math.sqrt(1.0 - sin_t * sin_t)
    r_s = (n1 * ci - n2 * ct) / (n1 * ci + n2 * ct)
    r_p = (n2 * ci - n1 * ct) / (n2 * ci + n1 * ct)
    t_s = 2.0 * n1 * ci / (n1 * ci + n2 * ct)
    t_p = 2.0 * n1 * ci / (n2 * ci + n1 * ct)
    ratio = (n2 * ct) / (n1 * ci)
    return 0.5 * (r_s**2 + r_p**2), ratio * 0.5 * (t_s**2 + t_p**2)


def camera_rays(pos: tuple[float, float, float], fov: float, width: int, height: int) -> np.ndarray:
    """Pixel-centre rays of a camera looking down -Z (yaw -90, pitch 0): f = -z, r = +x, u = +y."""
    h = math.tan(math.radians(fov) / 2.0)
    x = (2.0 * (np.arange(width) + 0.5) / width - 1.0) * (width / height) * h
    y = (1.0 - 2.0 * (np.arange(height) + 0.5) / height) * h
    xx, yy = np.meshgrid(x, y)
    d = np.stack([xx, yy, -np.ones_like(xx)], axis=-1)
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def textbook_roots(o: np.ndarray, d: np.ndarray, c: np.ndarray, r: float) -> tuple[np.ndarray, ...]:
    """Plain quadratic (4) with a = d.d: (disc', t_near, t_far, far - near); fine for R ~ distance."""
    f = o - c
    a = np.sum(d * d, axis=-1)
    b = np.sum(f * d, axis=-1)
    cc = np.sum(f * f, axis=-1) - r * r
    disc = b * b - a * cc
    root = np.sqrt(np.maximum(disc, 0.0))
    return disc, (-b - root) / a, (-b + root) / a, 2.0 * root / a


def exact_roots(o, d, c, r) -> tuple[float, float]:
    """Roots of |o + t d - c|^2 = r^2 for the float inputs taken exactly, to 60 digits."""
    fo = [Fraction(float(x)) for x in o]
    fd = [Fraction(float(x)) for x in d]
    fc = [Fraction(float(x)) for x in c]
    f = [a - b for a, b in zip(fo, fc, strict=False)]
    a = sum(x * x for x in fd)
    b = sum(x * y for x, y in zip(f, fd, strict=False))
    cc = sum(x * x for x in f) - Fraction(float(r)) ** 2
    disc = b * b - a * cc
    with localcontext() as ctx:
        ctx.prec = 60

        def dec(q: Fraction) -> Decimal:
            return Decimal(q.numerator) / Decimal(q.denominator)

        root = dec(disc).sqrt()
        near = (dec(-b) - root) / dec(a) if b > 0 else dec(cc) / (dec(-b) + root)  # no cancellation
        far = (dec(-b) + root) / dec(a) if b < 0 else dec(cc) / (dec(-b) - root)
        return float(near), float(far)


def uniform_sky_scene(obj: dict, max_bounces: int, size: int = 64) -> Scene:
    return parse_scene(
        {
            "camera": {"position": [0.0, 0.0, 4.0], "fov": 40.0},
            "render": {"width": size, "height": size, "max_bounces": max_bounces, "ambient": 0.0},
            "sky": {"zenith": [0.3, 0.5, 0.7], "horizon": [0.3, 0.5, 0.7]},
            "sphere": [{"position": [0.0, 0.0, 0.0], "radius": 1.0, **obj}],
        }
    )


def sphere_pixels(scene: Scene, guard: float = 1e-6) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per pixel: hit mask (away from the silhouette), cos of incidence and chord of sphere 0."""
    cam, s = scene.camera, scene.spheres[0]
    d = camera_rays(cam.position, cam.fov, scene.render.width, scene.render.height)
    disc, near, _, chord = textbook_roots(np.array(cam.position), d, np.array(s.position), s.radius)
    hit = disc > guard * s.radius**2
    n = (np.array(cam.position) + near[..., None] * d - np.array(s.position)) / s.radius
    cos_i = -np.sum(d * n, axis=-1)
    return hit, cos_i, chord


def miss_mask(scene: Scene, guard: float = 1e-6) -> np.ndarray:
    cam, s = scene.camera, scene.spheres[0]
    d = camera_rays(cam.position, cam.fov, scene.render.width, scene.render.height)
    disc = textbook_roots(np.array(cam.position), d, np.array(s.position), s.radius)[0]
    return disc < -guard * s.radius**2


# --------------------------------------------------------------------------- Fresnel


@pytest.mark.parametrize("deg", [0.0, 30.0, 60.0, 80.0, 89.0])
def test_fresnel_entering_matches_textbook(deg: float) -> None:
    theta = math.radians(deg)
    expected, _ = textbook_fresnel(theta, 1.0, ETA_GLASS)
    assert fr_dielectric(math.cos(theta), ETA_GLASS) == pytest.approx(expected, rel=1e-13, abs=1e-15)


def test_fresnel_tabulated_values() -> None:
    # Normal incidence on n = 1.5 glass reflects 4 % (Hecht, Optics, sec. 4.6.2).
    assert fr_dielectric(1.0, 1.5) == pytest.approx(0.04, rel=1e-14)
    # Brewster angle tan(theta_B) = n: r_p = 0, so R = r_s^2 / 2 with r_s = (1 - n^2)/(1 + n^2).
    theta_b = math.atan(1.5)
    assert fr_dielectric(math.cos(theta_b), 1.5) == pytest.approx(0.5 * ((1 - 2.25) / (1 + 2.25)) ** 2, rel=1e-12)
    # Grazing incidence reflects everything.
    assert fr_dielectric(0.0, 1.5) == pytest.approx(1.0, abs=1e-15)


@pytest.mark.parametrize("deg", [0.0, 20.0, 35.0, 41.0, 41.8])
def test_fresnel_from_inside_below_critical(deg: float) -> None:
    theta = math.radians(deg)
    expected, _ = textbook_fresnel(theta, ETA_GLASS, 1.0)
    assert expected < 1.0
    assert fr_dielectric(-math.cos(theta), ETA_GLASS) == pytest.approx(expected, rel=1e-10, abs=1e-15)


@pytest.mark.parametrize("deg", [41.82, 45.0, 60.0, 89.0, 90.0])
def test_fresnel_from_inside_total_internal_reflection(deg: float) -> None:
    assert math.degrees(math.asin(1.0 / ETA_GLASS)) == pytest.approx(41.8103, abs=1e-4)  # critical angle
    assert fr_dielectric(-math.cos(math.radians(deg)), ETA_GLASS) == 1.0


@pytest.mark.parametrize("eta", [0.25, 0.5, 0.8, 1.2, 1.33, 1.5, 2.0, 2.42, 3.0, 4.0])
def test_fresnel_normal_incidence_r0(eta: float) -> None:
    assert fr_dielectric(1.0, eta) == pytest.approx(((eta - 1.0) / (eta + 1.0)) ** 2, rel=1e-13, abs=1e-16)


@pytest.mark.parametrize("eta", [0.5, 1.33, 1.5, 2.42])
def test_fresnel_reflected_plus_transmitted_is_one(eta: float) -> None:
    for deg in np.linspace(0.0, 89.5, 40):
        for n1, n2, sign in ((1.0, eta, 1.0), (eta, 1.0, -1.0)):
            r, t = textbook_fresnel(math.radians(deg), n1, n2)
            assert r + t == pytest.approx(1.0, abs=1e-12)
            f = fr_dielectric(sign * math.cos(math.radians(deg)), eta)
            assert f == pytest.approx(r, abs=1e-12)
            assert 1.0 - f == pytest.approx(t, abs=1e-12)


def test_fresnel_index_matched_is_zero() -> None:
    cos = np.linspace(-1.0, 1.0, 201)
    assert np.all(fr_dielectric(cos, 1.0) == 0.0)
    assert fr_dielectric(0.0, 1.0) == 0.0  # pbrt's TIR branch would give 1 here; the model says 0


def test_fresnel_vectorised_over_eta() -> None:
    cos = np.array([1.0, 0.5, -0.5, -0.1])
    eta = np.array([1.5, 2.0, 1.5, 1.5])
    expected = [fr_dielectric(c, e) for c, e in zip(cos, eta, strict=False)]
    np.testing.assert_array_equal(fr_dielectric(cos, eta), expected)


# --------------------------------------------------------------------------- Snell, reflect, Schlick


def test_refract_obeys_snell() -> None:
    rng = np.random.default_rng(7)
    n = rng.normal(size=(500, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    wi = rng.normal(size=(500, 3))
    wi /= np.linalg.norm(wi, axis=1, keepdims=True)
    for eta in (1.5, 1.0 / 1.5, 2.4):
        ok, wt = refract_dir(wi, n, eta)
        cos_i = np.sum(wi * n, axis=1)
        eta_rel = np.where(cos_i < 0, 1.0 / eta, eta)
        sin_i = np.sqrt(1.0 - cos_i**2)
        expect_ok = sin_i / eta_rel < 1.0
        np.testing.assert_array_equal(ok, expect_ok)
        wt_ok, n_ok, wi_ok = wt[ok], n[ok], wi[ok]
        np.testing.assert_allclose(np.linalg.norm(wt_ok, axis=1), 1.0, atol=1e-12)
        cos_t = np.sum(wt_ok * n_ok, axis=1)
        assert np.all(np.sign(cos_t) == -np.sign(cos_i[ok]))  # crosses to the other side
        sin_t = np.sqrt(np.maximum(0.0, 1.0 - cos_t**2))
        np.testing.assert_allclose(sin_t, sin_i[ok] / eta_rel[ok], atol=1e-12)
        np.testing.assert_allclose(np.sum(wt_ok * np.cross(n_ok, wi_ok), axis=1), 0.0, atol=1e-12)  # coplanar
        np.testing.assert_array_equal(wt[~ok], 0.0)


def test_refract_total_internal_reflection_flag() -> None:
    n = np.array([0.0, 0.0, 1.0])
    crit = math.asin(1.0 / ETA_GLASS)
    for theta, expect in ((crit - 1e-6, True), (crit + 1e-6, False), (math.radians(80.0), False)):
        wi = np.array([math.sin(theta), 0.0, -math.cos(theta)])  # on the inside of the glass
        ok, _ = refract_dir(wi, n, ETA_GLASS)
        assert bool(ok) is expect
        assert bool(fr_dielectric(-math.cos(theta), ETA_GLASS) == 1.0) is (not expect)


def test_refract_normal_incidence_and_index_match() -> None:
    n = np.array([0.0, 1.0, 0.0])
    ok, wt = refract_dir(np.array([0.0, 1.0, 0.0]), n, 1.5)
    assert ok and np.allclose(wt, [0.0, -1.0, 0.0], atol=1e-15)
    wi = np.array([0.6, 0.8, 0.0])
    ok, wt = refract_dir(wi, n, 1.0)
    assert ok and np.allclose(wt, -wi, atol=1e-15)


def test_reflect() -> None:
    d = np.array([[0.6, -0.8, 0.0], [0.0, 0.0, 1.0]])
    n = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, -1.0]])
    np.testing.assert_allclose(reflect(d, n), [[0.6, 0.8, 0.0], [0.0, 0.0, -1.0]], atol=1e-15)


def test_schlick_end_points() -> None:
    f0 = np.linspace(0.0, 1.0, 11)
    np.testing.assert_array_equal(fr_schlick(f0, 1.0), f0)
    np.testing.assert_array_equal(fr_schlick(f0, 0.0), 1.0)
    assert fr_schlick(0.04, 0.5) == pytest.approx(0.04 + 0.96 * 0.5**5, rel=1e-15)


# --------------------------------------------------------------------------- Beer-Lambert


def test_beer_lambert_range_is_finite_and_exact_zero() -> None:
    x = np.concatenate([[0.0], np.logspace(-12, 4, 400)])
    t = beer_lambert(x, 1.0)
    assert np.all(np.isfinite(t)) and t[0] == 1.0 and t[-1] == 0.0
    assert np.all(np.diff(t) <= 0.0)
    np.testing.assert_allclose(t[x < 700], np.exp(-x[x < 700]), rtol=1e-15)
    assert beer_lambert(1e4, 1.0) == 0.0 and beer_lambert(1.0, 1e4) == 0.0
    assert beer_lambert(2.0, np.inf) == 0.0
    assert beer_lambert(0.0, np.inf) == 1.0  # no absorber: nothing absorbed, not NaN
    assert beer_lambert(np.inf, 0.0) == 1.0


def glass_eta1(sigma: list[float], radius: float) -> Scene:
    return Scene(
        camera=Camera(position=(0.0, 0.0, 10.0)),
        render=Render(width=4, height=4, max_bounces=2, ambient=(0.0, 0.0, 0.0)),
        sky=Sky(zenith=(0.9, 0.6, 0.3), horizon=(0.9, 0.6, 0.3)),
        spheres=(Sphere((0.0, 0.0, 0.0), radius, transparency=1.0, absorption=tuple(sigma), ior=1.0),),
    )


def test_beer_lambert_along_known_chords() -> None:
    radius, sigma = 1.7, np.array([0.05, 0.4, 1.3])
    scene = glass_eta1(list(sigma), radius)
    b = np.array([0.0, 0.3, 1.0, 1.6])  # impact parameters
    origins = np.stack([b, np.zeros_like(b), np.full_like(b, 10.0)], axis=1)
    out = trace_rays(scene, origins, np.tile([0.0, 0.0, -1.0], (len(b), 1)))
    chord = 2.0 * np.sqrt(radius**2 - b**2)  # through the centre: 2R
    assert chord[0] == 2.0 * radius
    np.testing.assert_allclose(out, np.array([0.9, 0.6, 0.3]) * np.exp(-np.outer(chord, sigma)), rtol=1e-12)


# --------------------------------------------------------------------------- sphere roots


def test_sph_intersect_small_far_sphere_exact() -> None:
    rng = np.random.default_rng(11)
    center = np.array([3.7, -2.1, -1.0e4])
    o = rng.uniform(-0.5, 0.5, size=(200, 3))
    aim = center + rng.uniform(-0.7, 0.7, size=(200, 3))  # inside the unit sphere: a hit
    d = (aim - o) / np.linalg.norm(aim - o, axis=1, keepdims=True)
    near, far = sph_intersect(o, d, center, 1.0)
    for k in range(len(o)):
        en, ef = exact_roots(o[k], d[k], center, 1.0)
        assert near[k] == pytest.approx(en, rel=1e-12)
        assert far[k] == pytest.approx(ef, rel=1e-12)


def test_sph_intersect_huge_sphere_exact() -> None:
    # Camera 1.5 above a sphere of radius 1e5; inputs are dyadic so f = O - C is exact in float64.
    rng = np.random.default_rng(12)
    center = np.array([0.0, -1.0e5, 0.0])
    o = np.array([0.25, 1.5, -0.75])
    d = rng.normal(size=(200, 3))
    d[:, 1] = -np.abs(d[:, 1]) - 0.05  # downwards: hits the ground sphere
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    near, far = sph_intersect(np.tile(o, (200, 1)), d, center, 1.0e5)
    for k in range(len(d)):
        en, ef = exact_roots(o, d[k], center, 1.0e5)
        assert near[k] == pytest.approx(en, rel=1e-12)
        assert far[k] == pytest.approx(ef, rel=1e-12)
    # From inside the sphere (above the surface, looking up): near < 0 < far.
    o_in = np.array([0.25, -1.5, -0.75])
    n2, f2 = sph_intersect(o_in, np.array([0.0, 1.0, 0.0]), center, 1.0e5)
    en, ef = exact_roots(o_in, [0.0, 1.0, 0.0], center, 1.0e5)
    assert n2 == pytest.approx(en, rel=1e-12) and f2 == pytest.approx(ef, rel=1e-12)


def test_sph_intersect_miss_and_zero_b() -> None:
    near, far = sph_intersect(np.array([0.0, 2.0, 5.0]), np.array([0.0, 0.0, -1.0]), np.zeros(3), 1.0)
    assert np.isnan(near) and np.isnan(far)
    near, far = sph_intersect(np.zeros(3), np.array([1.0, 0.0, 0.0]), np.zeros(3), 2.0)  # b' = 0
    assert (near, far) == (-2.0, 2.0)


def test_pla_intersect() -> None:
    t = pla_intersect(
        np.array([[0.0, 3.0, 0.0], [0.0, 3.0, 0.0]]),
        np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0]]),
        np.array([0.0, 1.0, 0.0]),
        np.array([0.0, 1.0, 0.0]),
    )
    assert t[0] == 2.0 and np.isnan(t[1])


def test_sph_occludes_agrees_with_the_roots() -> None:
    """The closest-point test blocks exactly the segments that meet [near, far] of the exact roots."""
    rng = np.random.default_rng(4)
    centre, radius = np.array([0.5, -0.3, 0.2]), 1.2
    ro = rng.uniform(-4, 4, (5000, 3))
    rd = centre + rng.uniform(-1.6, 1.6, (5000, 3)) - ro
    rd /= np.linalg.norm(rd, axis=1, keepdims=True)
    t_max = rng.uniform(0.0, 8.0, 5000)
    f = ro - centre
    b = np.sum(f * rd, axis=1)
    disc = radius**2 - (np.sum(f * f, axis=1) - b * b)
    root = np.sqrt(np.maximum(disc, 0.0))
    near, far = -b - root, -b + root
    blocked = (disc > 0) & (far > 0) & (near < t_max)
    clear = (np.abs(disc) > 1e-9) & (np.abs(near) > 1e-9) & (np.abs(far - t_max) > 1e-9) & (np.abs(near - t_max) > 1e-9)
    got = sph_occludes(ro, rd, t_max, centre, radius)
    assert 0.2 < blocked.mean() < 0.8
    np.testing.assert_array_equal(got[clear], blocked[clear])


def test_sin2_theta_t_is_snell_squared() -> None:
    for deg, eta in ((0.0, 1.5), (30.0, 1.5), (60.0, 1.0 / 1.5), (89.0, 1.33)):
        theta = math.radians(deg)
        assert sin2_theta_t(math.cos(theta), eta) == pytest.approx((math.sin(theta) / eta) ** 2, rel=1e-14)
    crit, inside = math.asin(1.0 / ETA_GLASS), 1.0 / ETA_GLASS  # seen from inside the glass: eta = 1 / 1.5
    assert sin2_theta_t(math.cos(crit - 1e-6), inside) < 1.0 < sin2_theta_t(math.cos(crit + 1e-6), inside)


def test_branch_weights_sum_to_one() -> None:
    """local + reflected + refracted = (1-tau)(1-k) + (1-tau)k + tau F + tau(1-F) = 1 (energy of the tree)."""
    from types import SimpleNamespace

    rng = np.random.default_rng(9)
    n = 2000
    kr, tau, ior = rng.choice([0.0, 0.04, 0.5, 1.0], n), rng.choice([0.0, 0.3, 1.0], n), rng.choice([1.0, 1.5, 2.4], n)
    thin = rng.choice([False, True], n)  # thin-walled glTF transmission: F at |d.n| from either side
    s = SimpleNamespace(kr=kr, tau=tau, ior=ior, thin=thin)
    dn = rng.uniform(-1.0, 1.0, n)
    w_local, w_r, w_t = branch_weights(s, dn)
    np.testing.assert_allclose(w_local + w_r + w_t, 1.0, rtol=0, atol=1e-15)
    assert np.all(w_local >= 0) and np.all(w_r >= 0) and np.all(w_t >= 0)
    opaque = s.tau == 0.0
    np.testing.assert_array_equal(w_t[opaque], 0.0)
    matte = opaque & (s.kr == 0.0)
    np.testing.assert_array_equal(w_local[matte], 1.0)


# --------------------------------------------------------------------------- camera


def test_primary_rays_camera_basis() -> None:
    cam = Camera(position=(0.0, 0.0, 0.0), yaw=-90.0, pitch=0.0, fov=50.0)
    np.testing.assert_allclose(
        primary_rays(cam, 32, 24).reshape(24, 32, 3), camera_rays(cam.position, 50.0, 32, 24), atol=1e-15
    )
    centre = primary_rays(Camera(yaw=30.0, pitch=20.0), 3, 3)[4]
    y, p = math.radians(30.0), math.radians(20.0)
    np.testing.assert_allclose(centre, [math.cos(y) * math.cos(p), math.sin(p), math.sin(y) * math.cos(p)], atol=1e-15)
    np.testing.assert_array_equal(primary_rays(Camera(pitch=120.0), 5, 3), primary_rays(Camera(pitch=89.0), 5, 3))
    top_left = primary_rays(Camera(yaw=-90.0, pitch=0.0, fov=90.0), 2, 2)[0]
    np.testing.assert_allclose(top_left, np.array([-0.5, 0.5, -1.0]) / math.sqrt(1.5), atol=1e-15)


# --------------------------------------------------------------------------- whole-image closed forms


def test_lambert_cosine_law() -> None:
    rho, ambient, color = np.array([0.7, 0.5, 0.3]), np.array([0.05, 0.1, 0.02]), np.array([0.9, 1.0, 0.6])
    light = np.array([3.0, 4.0, 2.0])
    scene = Scene(
        camera=Camera(position=(0.0, 0.0, 5.0), fov=45.0),
        render=Render(width=48, height=40, max_bounces=3, ambient=tuple(ambient)),
        sky=Sky(zenith=(0.2, 0.3, 0.9), horizon=(0.8, 0.8, 0.9)),
        spheres=(Sphere((0.2, -0.1, 0.0), 1.3, color=tuple(rho)),),
        lights=(Light(tuple(light), tuple(color)),),
    )
    image = render_reference(scene)
    hit, _, _ = sphere_pixels(scene)
    cam = np.array(scene.camera.position)
    d = camera_rays(scene.camera.position, scene.camera.fov, 48, 40)
    _, near, _, _ = textbook_roots(cam, d, np.array([0.2, -0.1, 0.0]), 1.3)
    p = cam + near[..., None] * d
    n = (p - np.array([0.2, -0.1, 0.0])) / 1.3
    omega = (light - p) / np.linalg.norm(light - p, axis=-1, keepdims=True)
    expected = rho * (ambient + color * np.maximum(0.0, np.sum(n * omega, axis=-1))[..., None])
    assert hit.sum() > 300 and (np.sum(n * omega, axis=-1)[hit] < 0).any()  # lit and unlit parts
    np.testing.assert_allclose(image[hit], expected[hit], rtol=1e-10, atol=1e-13)
    sky = np.array(scene.sky.horizon) + (np.array(scene.sky.zenith) - scene.sky.horizon) * np.maximum(d[..., 1:2], 0)
    np.testing.assert_allclose(image[miss_mask(scene)], sky[miss_mask(scene)], rtol=1e-14)


def test_furnace_mirror_is_invisible() -> None:
    scene = uniform_sky_scene({"reflectivity": 1.0}, max_bounces=1)
    image = render_reference(scene)
    assert sphere_pixels(scene)[0].sum() > 500
    np.testing.assert_allclose(image, np.broadcast_to([0.3, 0.5, 0.7], image.shape), rtol=1e-15)


def test_furnace_glass_is_invisible_up_to_truncation() -> None:
    # Entry reflects F, the inside keeps bouncing at the same angle with the same F (Fresnel
    # reciprocity), so the weight still inside at the depth-m hit is (1-F) F^(m-1): it is dropped
    # there, and the pixel is exactly sky * (1 - (1-F) F^(m-1)).  That residual is <= 1e-6 of the
    # sky wherever F <= 0.4 (0.6 * 0.4^15 = 6.4e-7 at m = 16); near the silhouette F -> 1 and the
    # residual peaks at 1/(e m) ~ 2 %, so "invisible to 1e-6" is asserted only where it holds.
    m = 16
    scene = uniform_sky_scene({"transparency": 1.0, "ior": ETA_GLASS, "color": [0.2, 0.9, 0.4]}, max_bounces=m)
    sky = np.array([0.3, 0.5, 0.7])
    image = render_reference(scene)
    hit, cos_i, _ = sphere_pixels(scene)
    fresnel = np.array([textbook_fresnel(math.acos(min(1.0, c)), 1.0, ETA_GLASS)[0] for c in cos_i[hit]])
    residual = (1.0 - fresnel) * fresnel ** (m - 1)
    np.testing.assert_allclose(image[hit], sky * (1.0 - residual)[:, None], rtol=1e-12)
    small = residual <= 1e-6
    assert small.mean() > 0.9
    np.testing.assert_allclose(image[hit][small], np.broadcast_to(sky, (small.sum(), 3)), rtol=1e-6)
    np.testing.assert_array_equal(image[miss_mask(scene)], np.broadcast_to(sky, (miss_mask(scene).sum(), 3)))


def test_index_matched_absorbing_glass_shows_attenuated_sky() -> None:
    sigma = np.array([0.1, 0.6, 1.5])
    scene = parse_scene(
        {
            "camera": {"position": [0.3, 0.4, 5.0], "fov": 40.0},
            "render": {"width": 40, "height": 40, "max_bounces": 2, "ambient": 0.3},
            "sky": {"zenith": [0.1, 0.2, 0.9], "horizon": [0.9, 0.8, 0.7]},
            "sphere": [
                {"position": [0.0, 0.0, 0.0], "radius": 1.2, "transparency": 1.0, "absorption": list(sigma), "ior": 1.0}
            ],
            "light": [{"position": [2.0, 3.0, 4.0]}],
        }
    )
    image = render_reference(scene)
    hit, _, chord = sphere_pixels(scene)
    d = camera_rays(scene.camera.position, 40.0, 40, 40)
    horizon, zenith = np.array([0.9, 0.8, 0.7]), np.array([0.1, 0.2, 0.9])
    sky = horizon + (zenith - horizon) * np.maximum(d[..., 1:2], 0.0)
    expected = sky * np.exp(-chord[..., None] * sigma)
    assert hit.sum() > 300
    np.testing.assert_allclose(image[hit], expected[hit], rtol=1e-12)


def test_mirror_with_zero_bounces_is_black() -> None:
    scene = uniform_sky_scene({"reflectivity": 1.0}, max_bounces=0)
    image = render_reference(scene)
    hit = sphere_pixels(scene)[0]
    assert hit.sum() > 500
    assert np.all(image[hit] == 0.0)
    miss = miss_mask(scene)
    np.testing.assert_array_equal(image[miss], np.broadcast_to([0.3, 0.5, 0.7], (miss.sum(), 3)))


def shadow_scene(sphere: Sphere, planes: tuple[Plane, ...] = ()) -> Scene:
    ground = Plane((0.0, 0.0, 0.0), (0.0, 1.0, 0.0), color=(0.5, 0.6, 0.7))
    return Scene(
        camera=Camera(),
        render=Render(width=2, height=2, max_bounces=4, ambient=(0.05, 0.04, 0.03)),
        sky=Sky(),
        spheres=(sphere,),
        planes=(ground, *planes),
        lights=(Light((0.3, 8.0, -0.2), (0.9, 0.8, 1.0)),),
    )


def shade_ground_point(scene: Scene, p: np.ndarray) -> np.ndarray:
    origin = np.array([6.0, 1.0, 5.0])  # sees p without crossing the sphere
    return trace_rays(scene, origin[None], (p - origin)[None])[0]


def test_shadow_through_glass_sphere() -> None:
    sigma = np.array([0.2, 0.5, 1.1])
    center, radius = np.array([0.0, 2.0, 0.0]), 1.0
    scene = shadow_scene(Sphere(tuple(center), radius, transparency=0.5, absorption=tuple(sigma), ior=1.5))
    light = np.array(scene.lights[0].position)
    rho, ambient, color = np.array([0.5, 0.6, 0.7]), np.array([0.05, 0.04, 0.03]), np.array([0.9, 0.8, 1.0])
    chords = []
    for p in (np.array([0.1, 0.0, 0.15]), np.array([-0.4, 0.0, 0.3]), np.array([3.0, 0.0, 0.0])):
        omega = (light - p) / np.linalg.norm(light - p)
        rel = center - p
        b2 = np.dot(rel, rel) - np.dot(rel, omega) ** 2  # squared impact parameter of the shadow ray
        chord = 2.0 * math.sqrt(radius**2 - b2) if b2 < radius**2 else 0.0
        trans = 0.5 * np.exp(-sigma * chord) if chord > 0 else np.ones(3)
        expected = rho * (ambient + trans * color * omega[1])
        np.testing.assert_allclose(shade_ground_point(scene, p), expected, rtol=1e-12)
        chords.append(chord)
    assert chords[0] > 1.5 and chords[1] > 0.5 and chords[2] == 0.0  # two shadowed, the last lit


def test_shadow_of_opaque_sphere_and_plane() -> None:
    rho_ambient = np.array([0.5, 0.6, 0.7]) * np.array([0.05, 0.04, 0.03])
    opaque = shadow_scene(Sphere((0.0, 2.0, 0.0), 1.0))
    np.testing.assert_allclose(shade_ground_point(opaque, np.array([0.1, 0.0, 0.15])), rho_ambient, rtol=1e-14)
    ceiling = Plane((0.0, 5.0, 0.0), (0.0, -1.0, 0.0))
    blocked = shadow_scene(Sphere((9.0, 2.0, 9.0), 0.5), (ceiling,))
    np.testing.assert_allclose(shade_ground_point(blocked, np.array([2.0, 0.0, -1.0])), rho_ambient, rtol=1e-14)


def test_inside_glass_own_sphere_shadow_and_absorption() -> None:
    # Camera and light at the centre of an eta = 1 sphere with tau = 0.5: each primary ray travels R
    # inside (Beer exp(-sigma R)), the inward shadow ray crosses R of its own sphere
    # (T = 0.5 exp(-sigma R)), and the refracted half exits unbent to the sky.
    sigma, radius = np.array([0.3, 0.7, 0.1]), 2.0
    rho, ambient, color = np.array([0.4, 0.8, 0.6]), np.array([0.1, 0.2, 0.05]), np.array([1.0, 0.5, 0.8])
    scene = Scene(
        camera=Camera(position=(1.0, 1.0, 1.0)),
        render=Render(width=2, height=2, max_bounces=1, ambient=tuple(ambient)),
        sky=Sky(zenith=(0.5, 0.5, 0.5), horizon=(0.5, 0.5, 0.5)),
        spheres=(
            Sphere((1.0, 1.0, 1.0), radius, color=tuple(rho), transparency=0.5, absorption=tuple(sigma), ior=1.0),
        ),
        lights=(Light((1.0, 1.0, 1.0), tuple(color)),),
    )
    rng = np.random.default_rng(3)
    d = rng.normal(size=(50, 3))
    out = trace_rays(scene, np.ones((50, 3)), d)
    att = np.exp(-sigma * radius)
    expected = att * (0.5 * rho * (ambient + 0.5 * att * color) + 0.5 * 0.5)
    np.testing.assert_allclose(out, np.broadcast_to(expected, out.shape), rtol=1e-12)


def test_checker_plane_colours() -> None:
    a, b = (0.9, 0.1, 0.1), (0.1, 0.1, 0.9)
    scene = Scene(
        camera=Camera(position=(0.0, 5.0, 0.0), pitch=-89.0),
        render=Render(width=1, height=1, max_bounces=0, ambient=(1.0, 1.0, 1.0)),
        planes=(Plane((0.0, 0.0, 0.0), (0.0, 2.0, 0.0), color=a, checker_color=b, checker_size=0.5),),
    )
    t, bt = scene.planes[0].tangent_frame()
    pts = np.array([[0.1, 0.0, 0.1], [0.6, 0.0, 0.1], [-0.1, 0.0, 0.1], [-0.6, 0.0, -0.7], [1.2, 0.0, -0.2]])
    origin = np.array([0.05, 5.0, 0.02])
    out = trace_rays(scene, origin[None], pts - origin)
    for p, got in zip(pts, out, strict=False):
        even = (math.floor(np.dot(p, t) / 0.5) + math.floor(np.dot(p, bt) / 0.5)) % 2 == 0
        np.testing.assert_allclose(got, a if even else b, rtol=1e-15)


def test_light_orbit_time_moves_the_lit_side() -> None:
    base = Scene(
        camera=Camera(position=(0.0, 0.0, 5.0)),
        render=Render(width=16, height=16, max_bounces=0, ambient=(0.0, 0.0, 0.0)),
        spheres=(Sphere((0.0, 0.0, 0.0), 1.0),),
        sky=Sky(zenith=(0.0, 0.0, 0.0), horizon=(0.0, 0.0, 0.0)),
        lights=(Light((0.0, 0.0, 10.0), orbit_speed=90.0),),
    )
    left = render_reference(base, time=3.0)  # rotated by 270 degrees about +Y: light at -X
    right = render_reference(base, time=1.0)  # 90 degrees: light at +X
    np.testing.assert_allclose(left, right[:, ::-1], atol=1e-12)
    assert left[8, :8].sum() > 0.0 and left[8, 8:].sum() == 0.0


def test_schlick_weights_lambert_and_mirror_terms() -> None:
    # k_r = 0.3, tau = 0: L = (1 - k) rho (ambient + c max(0, n.w)) + k sky, k = Schlick(0.3, cos i).
    rho, ambient, color, sky = np.array([0.7, 0.5, 0.3]), np.array([0.05, 0.1, 0.02]), np.array([0.9, 1.0, 0.6]), 0.4
    light = np.array([-2.0, 3.0, 4.0])
    scene = Scene(
        camera=Camera(position=(0.0, 0.0, 5.0), fov=45.0),
        render=Render(width=40, height=40, max_bounces=1, ambient=tuple(ambient)),
        sky=Sky(zenith=(sky, sky, sky), horizon=(sky, sky, sky)),
        spheres=(Sphere((0.0, 0.0, 0.0), 1.3, color=tuple(rho), reflectivity=0.3),),
        lights=(Light(tuple(light), tuple(color)),),
    )
    image = render_reference(scene)
    hit, cos_i, _ = sphere_pixels(scene)
    d = camera_rays(scene.camera.position, 45.0, 40, 40)
    _, near, _, _ = textbook_roots(np.array([0.0, 0.0, 5.0]), d, np.zeros(3), 1.3)
    p = np.array([0.0, 0.0, 5.0]) + near[..., None] * d
    n = p / 1.3
    omega = (light - p) / np.linalg.norm(light - p, axis=-1, keepdims=True)
    local = rho * (ambient + color * np.maximum(0.0, np.sum(n * omega, axis=-1))[..., None])
    k = (0.3 + 0.7 * (1.0 - cos_i) ** 5)[..., None]
    np.testing.assert_allclose(image[hit], ((1.0 - k) * local + k * sky)[hit], rtol=1e-10)


def test_partly_transparent_reflective_glass_series() -> None:
    # tau = 0.5, k_r = 0.2, eta = 1 (F = 0), no lights, uniform sky S, ambient A.  Every internal hit
    # has the entry's |cos| and chord, so with e = exp(-sigma chord) and k = Schlick(0.2, cos):
    #   entry:            0.5(1-k) rho A + 0.5 k S,  passes w_1 = 0.5 e inside;
    #   internal hit j:   w_j [0.5(1-k) rho A + 0.5 S (only if j < m)],  w_{j+1} = 0.5 k e w_j;
    # at depth m only the local term is kept (model: Depth).
    m, sigma, rho, ambient, sky = 3, np.array([0.2, 0.9, 0.05]), np.array([0.3, 0.6, 0.9]), 0.25, 0.7
    scene = Scene(
        camera=Camera(position=(0.0, 0.0, 4.0), fov=40.0),
        render=Render(width=40, height=40, max_bounces=m, ambient=(ambient,) * 3),
        sky=Sky(zenith=(sky,) * 3, horizon=(sky,) * 3),
        spheres=(
            Sphere(
                (0.0, 0.0, 0.0),
                1.0,
                color=tuple(rho),
                reflectivity=0.2,
                transparency=0.5,
                absorption=tuple(sigma),
                ior=1.0,
            ),
        ),
    )
    image = render_reference(scene)
    hit, cos_i, chord = sphere_pixels(scene)
    k = (0.2 + 0.8 * (1.0 - cos_i[hit]) ** 5)[:, None]
    e = np.exp(-chord[hit][:, None] * sigma)
    local = 0.5 * (1.0 - k) * rho * ambient
    expected = local + 0.5 * k * sky
    w = 0.5 * e
    for j in range(1, m + 1):
        expected = expected + w * (local + (0.5 * sky if j < m else 0.0))
        w = w * 0.5 * k * e
    np.testing.assert_allclose(image[hit], expected, rtol=1e-11)


def test_chunking_does_not_change_the_image(monkeypatch: pytest.MonkeyPatch) -> None:
    from raytracer.reference import integrator

    scene = uniform_sky_scene({"transparency": 0.7, "reflectivity": 0.1, "absorption": 0.3}, max_bounces=4, size=24)
    whole = render_reference(scene)
    monkeypatch.setattr(integrator, "CHUNK", 37)
    np.testing.assert_array_equal(render_reference(scene), whole)


def test_default_scene_is_finite() -> None:
    from raytracer.core.loader import load_scene
    from raytracer.resources import DEFAULT_SCENE

    image = render_reference(load_scene(DEFAULT_SCENE).with_overrides(width=96, height=64))
    assert image.shape == (64, 96, 3) and np.all(np.isfinite(image)) and image.min() >= 0.0
