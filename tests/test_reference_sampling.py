"""The Monte Carlo options of the CPU reference (docs/model.md, "Sampling") against independent truths.

Expected values come from this file only: pixel coverage by clipping the pixel square with the
plane's vanishing line, disc averages by a fine equal-area quadrature with its own ray-sphere
test, and closed forms for cosine-weighted hemispheres (a cap of half-angle alpha about the
normal has cosine-weighted measure sin^2 alpha; chord 2R mu inside a sphere, pdf 2 mu).

Monte Carlo checks use many identical rays in one `trace_rays` call (each ray draws its own light
point and indirect direction), and allow 4 standard errors computed from the sample variance.
Everything is seeded, so every run draws the same numbers.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from raytracer.core.scene import Camera, Light, Plane, Render, Scene, Sky, Sphere
from raytracer.reference import integrator, primary_rays, render_reference, trace_rays
from tests.make_references import CASES

Z = 4.0  # standard errors allowed
BLACK = (0.0, 0.0, 0.0)


def uniform_sky(s) -> Sky:
    return Sky(zenith=tuple(s), horizon=tuple(s))


def within_se(samples: np.ndarray, expected, slack: float = 0.0) -> None:
    """Mean of samples (rows) equals expected within Z standard errors of the mean (+ slack)."""
    samples = np.asarray(samples, float)
    mean = samples.mean(axis=0)
    se = samples.std(axis=0, ddof=1) / math.sqrt(len(samples))
    err = np.abs(mean - np.asarray(expected, float))
    assert np.all(err <= Z * se + slack + 1e-12), f"mean {mean}, expected {expected}, |err| {err}, se {se}"


def many(point, n: int, lift: float = 0.1) -> tuple[np.ndarray, np.ndarray]:
    """n copies of a ray that comes straight down from `lift` above `point` and hits it."""
    o = np.tile(np.asarray(point, float) + [0.0, lift, 0.0], (n, 1))
    return o, np.tile([0.0, -1.0, 0.0], (n, 1))


def frame(axis: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Any orthonormal pair perpendicular to the unit axis (cross products, not the reference's)."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.6 else np.array([0.0, 1.0, 0.0])
    e1 = np.cross(axis, helper)
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(axis, e1)


def disc_quadrature(p, center, radius: float, k: int = 300) -> np.ndarray:
    """(k*k, 3) points of equal area covering the disc (centre, radius) perpendicular to centre - p."""
    p, center = np.asarray(p, float), np.asarray(center, float)
    axis = (center - p) / np.linalg.norm(center - p)
    e1, e2 = frame(axis)
    r = radius * np.sqrt((np.arange(k) + 0.5) / k)  # rings of equal area
    phi = 2.0 * math.pi * (np.arange(k) + 0.5) / k
    rr, pp = np.meshgrid(r, phi)
    return center + (rr * np.cos(pp)).reshape(-1, 1) * e1 + (rr * np.sin(pp)).reshape(-1, 1) * e2


def segment_hits_sphere(p: np.ndarray, q: np.ndarray, c: np.ndarray, r: float) -> np.ndarray:
    """Whether the segment p -> q (rows of q) passes within r of c (closest-point test)."""
    v = q - p
    s = np.clip(np.sum((c - p) * v, axis=1) / np.sum(v * v, axis=1), 0.0, 1.0)
    closest = p + s[:, None] * v
    return np.sum((closest - c) ** 2, axis=1) < r * r


# --------------------------------------------------------------------------- the deterministic path


@pytest.mark.parametrize("case", CASES[::3], ids=[c.name for c in CASES[::3]])
def test_one_sample_is_the_pixel_centre_ray(case) -> None:
    """spp=1 with point lights and no indirect: exactly the centre rays, for any seed."""
    scene = case.load()
    image = render_reference(scene, case.time)
    d = primary_rays(scene.camera, scene.render.width, scene.render.height)
    centre = trace_rays(scene, np.asarray(scene.camera.position), d, case.time)
    np.testing.assert_array_equal(image, centre.reshape(image.shape))
    np.testing.assert_array_equal(render_reference(scene, case.time, spp=1, seed=12345), image)


def test_jitter_is_off_in_a_constant_image() -> None:
    """spp > 1 averages identical samples where nothing varies across a pixel."""
    scene = Scene(render=Render(width=8, height=6, ambient=BLACK), sky=uniform_sky((0.3, 0.6, 0.9)))
    np.testing.assert_allclose(render_reference(scene, spp=7), np.broadcast_to([0.3, 0.6, 0.9], (6, 8, 3)), rtol=1e-15)


def test_arguments_are_checked() -> None:
    scene = Scene(render=Render(width=2, height=2))
    for bad in (0, -1, 1.5, True):
        with pytest.raises(ValueError, match="spp"):
            render_reference(scene, spp=bad)
    with pytest.raises(ValueError, match="seed"):
        render_reference(scene, seed=-1)
    with pytest.raises(ValueError, match="seed"):
        trace_rays(scene, np.zeros(3), np.array([0.0, 0.0, -1.0]), seed=-3)


# --------------------------------------------------------------------------- seeding


def soft_scene(indirect: bool, radius: float = 0.8, size: tuple[int, int] = (24, 18)) -> Scene:
    """A diffuse sphere on a plane under one spherical light: soft shadow, optional indirect light."""
    return Scene(
        camera=Camera(position=(0.0, 1.5, 5.0), pitch=-15.0, fov=50.0),
        render=Render(width=size[0], height=size[1], max_bounces=1, ambient=(0.1, 0.1, 0.1), indirect=indirect),
        sky=Sky(zenith=(0.2, 0.4, 0.8), horizon=(0.8, 0.85, 0.9)),
        spheres=(Sphere((0.0, 1.0, 0.0), 1.0, color=(0.8, 0.3, 0.2)),),
        planes=(Plane((0.0, 0.0, 0.0), color=(0.7, 0.7, 0.7), checker_color=(0.3, 0.3, 0.3)),),
        lights=(Light((2.0, 4.0, 2.0), color=(0.9, 0.9, 0.8), radius=radius),),
    )


@pytest.mark.parametrize(
    "scene, spp",
    [(soft_scene(False), 1), (soft_scene(True, radius=0.0), 1), (soft_scene(False, radius=0.0), 3)],
    ids=["spherical-light", "indirect", "jitter"],
)
def test_same_seed_same_image_other_seed_other_image(scene: Scene, spp: int) -> None:
    a = render_reference(scene, spp=spp, seed=3)
    np.testing.assert_array_equal(render_reference(scene, spp=spp, seed=3), a)
    assert np.isfinite(a).all() and a.min() >= 0.0
    b = render_reference(scene, spp=spp, seed=4)
    assert not np.array_equal(a, b)
    assert np.abs(a - b).mean() < 0.1  # the same image, other noise


def test_one_stochastic_sample_is_trace_rays_of_the_centres() -> None:
    scene = soft_scene(True)
    d = primary_rays(scene.camera, scene.render.width, scene.render.height)
    centre = trace_rays(scene, np.asarray(scene.camera.position), d, seed=9)
    np.testing.assert_array_equal(render_reference(scene, seed=9), centre.reshape(18, 24, 3))


def test_chunking_is_reproducible_and_leaves_deterministic_images_alone(monkeypatch: pytest.MonkeyPatch) -> None:
    stochastic, point = soft_scene(True), soft_scene(False, radius=0.0)
    whole = render_reference(point)
    monkeypatch.setattr(integrator, "CHUNK", 50)
    np.testing.assert_array_equal(render_reference(point), whole)
    a = render_reference(stochastic, seed=2)
    np.testing.assert_array_equal(render_reference(stochastic, seed=2), a)


# --------------------------------------------------------------------------- pixel jitter


def covered_fraction(c: tuple[float, float, float], i: int, j: int) -> float:
    """Area of {(a, b) in [i, i+1] x [j, j+1] : c0 + c1 a + c2 b < 0} (Sutherland-Hodgman + shoelace)."""
    g = lambda v: c[0] + c[1] * v[0] + c[2] * v[1]  # noqa: E731
    square = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)]
    poly = []
    for k, cur in enumerate(square):
        nxt = square[(k + 1) % 4]
        gc, gn = g(cur), g(nxt)
        if gc < 0.0:
            poly.append(cur)
        if (gc < 0.0) != (gn < 0.0):
            s = gc / (gc - gn)
            poly.append((cur[0] + s * (nxt[0] - cur[0]), cur[1] + s * (nxt[1] - cur[1])))
    area = 0.0
    for k, (x0, y0) in enumerate(poly):
        x1, y1 = poly[(k + 1) % len(poly)]
        area += x0 * y1 - x1 * y0
    return abs(area) / 2.0


def test_jittered_pixels_converge_to_the_covered_area() -> None:
    """A tilted infinite plane against the sky: its vanishing line N.d = 0 crosses pixels obliquely.

    No lights, so every plane sample is rho*ambient and every sky sample S: pixel = S + a (rho A - S)
    with a the area of the pixel on the plane's side of the line, in pixel coordinates (i + xi_1,
    j + xi_2), j from the top.
    """
    width, height, fov, pitch = 16, 12, 50.0, -10.0
    cam = Camera(position=(0.0, 1.0, 5.0), yaw=-90.0, pitch=pitch, fov=fov)
    normal = np.array([0.3, 1.0, 0.2]) / np.linalg.norm([0.3, 1.0, 0.2])
    rho, ambient, sky = np.array([0.6, 0.4, 0.2]), 0.5, np.array([0.9, 0.7, 0.5])
    scene = Scene(
        camera=cam,
        render=Render(width=width, height=height, max_bounces=0, ambient=(ambient,) * 3),
        sky=uniform_sky(sky),
        planes=(Plane((0.0, 0.0, 0.0), normal=tuple(normal), color=tuple(rho)),),
    )
    # Camera frame of the model, here: yaw -90 gives f = (0, sin p, -cos p), r = (1, 0, 0), u = (0, cos p, sin p).
    p, h = math.radians(pitch), math.tan(math.radians(fov) / 2.0)
    f = np.array([0.0, math.sin(p), -math.cos(p)])
    r = np.array([1.0, 0.0, 0.0])
    u = np.array([0.0, math.cos(p), math.sin(p)])
    aspect = width / height
    # N.d up to a positive factor, with x = (2a/W - 1) aspect h and y = (1 - 2b/H) h.
    nf, nr, nu = normal @ f, normal @ r, normal @ u
    c = (nf - aspect * h * nr + h * nu, 2.0 * aspect * h * nr / width, -2.0 * h * nu / height)
    assert normal @ (np.zeros(3) - np.array(cam.position)) < 0.0  # so the plane is where N.d < 0
    area = np.array([[covered_fraction(c, i, j) for i in range(width)] for j in range(height)])
    partial = (area > 0.05) & (area < 0.95)
    assert partial.sum() >= 8 and (area == 0.0).any() and (area == 1.0).any()

    spp = 1200
    image = render_reference(scene, spp=spp, seed=5)
    delta = rho * ambient - sky
    expected = sky + area[..., None] * delta
    se = np.sqrt(area * (1.0 - area) / spp)[..., None] * np.abs(delta)  # Bernoulli per sample
    assert np.all(np.abs(image - expected) <= Z * se + 1e-12), np.abs(image - expected).max()
    assert np.abs(image - expected)[partial].max() > 0.0  # they are estimates, not the centre value


# --------------------------------------------------------------------------- spherical lights


def test_unoccluded_spherical_light_is_the_disc_average_of_the_cosine() -> None:
    """L = rho * color * E_q[n.omega_q], q uniform on the disc facing P (all of it above the horizon)."""
    center, radius = np.array([1.5, 1.0, 0.0]), 0.8
    scene = Scene(
        render=Render(max_bounces=0, ambient=BLACK),
        planes=(Plane((0.0, 0.0, 0.0), color=(1.0, 1.0, 1.0)),),
        lights=(Light(tuple(center), color=(1.0, 1.0, 1.0), radius=radius),),
    )
    q = disc_quadrature(np.zeros(3), center, radius)
    cos = q[:, 1] / np.linalg.norm(q, axis=1)
    assert cos.min() > 0.0
    samples = trace_rays(scene, *many(np.zeros(3), 40000), seed=1)[:, 0]
    within_se(samples, cos.mean())
    within_se(samples**2, np.mean(cos**2))  # the second moment too: uniform on the disc, not its rim
    point = center[1] / np.linalg.norm(center)
    se = samples.std() / math.sqrt(len(samples))
    assert abs(samples.mean() - point) > 10 * se  # it is not the point light
    assert samples.min() < point < samples.max()


def test_penumbra_visibility_goes_from_zero_to_one() -> None:
    """Points on the ground across the shadow edge of an opaque sphere under a spherical light."""
    light, radius = np.array([0.0, 5.0, 0.0]), 1.5
    occ, occ_r = np.array([0.0, 2.0, 0.0]), 0.8
    scene = Scene(
        render=Render(max_bounces=0, ambient=BLACK),
        spheres=(Sphere(tuple(occ), occ_r, color=(1.0, 1.0, 1.0)),),
        planes=(Plane((0.0, 0.0, 0.0), color=(1.0, 1.0, 1.0)),),
        lights=(Light(tuple(light), color=(1.0, 1.0, 1.0), radius=radius),),
    )
    xs = np.linspace(0.0, 4.0, 17)
    n = 20000
    vis_est, vis_true = [], []
    for k, x in enumerate(xs):
        p = np.array([x, 0.0, 0.0])
        q = disc_quadrature(p, light, radius, k=200)
        cos = (q - p)[:, 1] / np.linalg.norm(q - p, axis=1)
        lit = ~segment_hits_sphere(p, q, occ, occ_r)
        samples = trace_rays(scene, *many(p, n), seed=10 + k)[:, 0]
        within_se(samples, np.mean(cos * lit), slack=3e-3)  # + the quadrature's error at the edge
        vis_est.append(samples.mean() / cos.mean())
        vis_true.append(np.mean(cos * lit) / cos.mean())
        if not lit.any():
            assert np.all(samples == 0.0)  # umbra: every sample shadowed
    vis_est, vis_true = np.array(vis_est), np.array(vis_true)
    assert vis_true[0] == 0.0 and vis_true[-1] == 1.0 and ((vis_true > 0.1) & (vis_true < 0.9)).sum() >= 3
    assert vis_est[0] == 0.0 and vis_est[-1] == pytest.approx(1.0, abs=0.02)
    assert np.all(np.diff(vis_est) >= -0.02)  # monotonic up to Monte Carlo noise


def test_tiny_light_radius_tends_to_the_point_light() -> None:
    point, tiny = soft_scene(False, radius=0.0), soft_scene(False, radius=1e-9)
    np.testing.assert_allclose(render_reference(tiny), render_reference(point), atol=1e-7)


# --------------------------------------------------------------------------- one-bounce indirect


def test_indirect_furnace_plane_under_a_uniform_sky_is_exact() -> None:
    """Every cosine-distributed ray above an infinite plane sees the sky: L = rho S, no variance."""
    rho, sky = (0.7, 0.5, 0.3), (0.9, 0.8, 0.6)
    scene = Scene(
        camera=Camera(position=(0.0, 1.0, 4.0), pitch=-20.0),
        render=Render(width=20, height=14, max_bounces=0, ambient=BLACK, indirect=True),
        sky=uniform_sky(sky),
        planes=(Plane((0.0, 0.0, 0.0), color=rho),),
    )
    image = render_reference(scene, seed=1)
    d = primary_rays(scene.camera, 20, 14).reshape(14, 20, 3)
    ground = d[..., 1] < 0.0
    assert ground.any() and (~ground).any()
    np.testing.assert_array_equal(image[ground], np.broadcast_to(np.array(rho) * np.array(sky), image[ground].shape))
    np.testing.assert_array_equal(image[~ground], np.broadcast_to(sky, image[~ground].shape))


def test_indirect_under_a_sphere_blocks_a_cap_of_the_sky() -> None:
    """Right below a sphere of angular radius alpha: L = rho (A + S (1 - sin^2 a) + rho2 A sin^2 a)."""
    rho, rho2, ambient, sky = np.array([0.7, 0.5, 0.3]), np.array([0.4, 0.6, 0.8]), 0.2, np.array([0.9, 0.8, 0.6])
    height, r = 2.0, 1.0
    sin2 = (r / height) ** 2
    scene = Scene(
        render=Render(max_bounces=0, ambient=(ambient,) * 3, indirect=True),
        sky=uniform_sky(sky),
        spheres=(Sphere((0.0, height, 0.0), r, color=tuple(rho2)),),
        planes=(Plane((0.0, 0.0, 0.0), color=tuple(rho)),),
    )
    samples = trace_rays(scene, *many(np.zeros(3), 40000), seed=2)
    expected = rho * (ambient + sky * (1.0 - sin2) + rho2 * ambient * sin2)
    within_se(samples, expected)
    assert np.abs(samples.mean(axis=0) - rho * (ambient + sky)).min() > 0.01  # the sphere matters


def test_indirect_inside_a_closed_sphere_stays_inside() -> None:
    """Camera at the centre of a diffuse sphere: every indirect ray hits the inner wall again.

    L = e^(-sigma R) rho2 (A + rho2 A e^(-sigma 2R mu)), mu ~ 2 mu dmu on [0, 1] (chord 2R cos theta),
    so E = e^(-sigma R) rho2 (A + rho2 A * 2 (1 - e^-k (1 + k)) / k^2), k = 2 R sigma; sigma = 0 is exact.
    """
    big_r, rho2, ambient = 2.0, np.array([0.5, 0.7, 0.9]), 0.3
    sigma = np.array([0.0, 0.3, 1.0])
    scene = Scene(
        render=Render(max_bounces=0, ambient=(ambient,) * 3, indirect=True),
        sky=uniform_sky((5.0, 5.0, 5.0)),  # any escape would show
        spheres=(Sphere((0.0, 0.0, 0.0), big_r, color=tuple(rho2), absorption=tuple(sigma)),),
    )
    rng = np.random.default_rng(0)
    d = rng.normal(size=(30000, 3))
    samples = trace_rays(scene, np.zeros(3), d, seed=3)
    np.testing.assert_allclose(samples[:, 0], rho2[0] * (ambient + rho2[0] * ambient), rtol=1e-14)
    k = 2.0 * big_r * sigma[1:]
    mean_chord_att = 2.0 * (1.0 - np.exp(-k) * (1.0 + k)) / k**2
    expected = np.exp(-sigma[1:] * big_r) * rho2[1:] * (ambient + rho2[1:] * ambient * mean_chord_att)
    within_se(samples[:, 1:], expected)


# --------------------------------------------------------------------------- convergence rate


def test_monte_carlo_error_falls_as_one_over_root_spp() -> None:
    scene = soft_scene(True, radius=1.0, size=(20, 15))
    truth = render_reference(scene, spp=512, seed=1000)
    spps = np.array([4, 8, 16, 32, 64])
    rmse = [np.sqrt(np.mean((render_reference(scene, spp=int(n), seed=int(n)) - truth) ** 2)) for n in spps]
    slope = np.polyfit(np.log(spps), np.log(rmse), 1)[0]
    assert -0.65 <= slope <= -0.35, (slope, rmse)
