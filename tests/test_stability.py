"""Numerical stability on stiff and extreme cases: the float32 shader against the float64 reference
(docs/stability.md). Single-ray kernels get the same float32 inputs on both sides."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from raytracer import reference
from raytracer.core.loader import parse_scene
from tests.gl_kernels import run_kernel
from tests.stability_cases import CASES, make, measure

pytestmark = pytest.mark.gl
P99_BOUND, MEAN_BOUND = 2e-3, 5e-4  # the reference-image bounds of docs/accuracy.md


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_case_matches_float64_reference(gl, case):
    m = measure(case)
    assert m["nonfinite"] == 0
    assert m["id_mismatch"] == 0.0, f"{m['id_mismatch']:.2%} of pixels see another object"
    assert m["p99"] <= P99_BOUND and m["mean"] <= MEAN_BOUND, m


@pytest.mark.parametrize("name,switch", [("small far sphere", "intersect"), ("far from origin (1e5)", "rebase")])
def test_naive_variant_fails_where_ours_holds(gl, name, switch):
    case = next(c for c in CASES if c.name == name)
    assert case.naive == switch
    naive, ours = measure(case, naive=True), measure(case)
    assert naive["p99"] > 10 * ours["p99"] and naive["p99"] > P99_BOUND, (naive, ours)


def _unit(v):
    v = np.asarray(v, np.float32).astype(float)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _cone(n, axis_angle, seed=0):
    """n unit directions around -Z within `axis_angle` radians."""
    rng = np.random.default_rng(seed)
    a, phi = axis_angle * np.sqrt(rng.uniform(0, 1, n)), rng.uniform(0, 2 * np.pi, n)
    return np.column_stack([np.sin(a) * np.cos(phi), np.sin(a) * np.sin(phi), -np.cos(a)])


def _sphere_kernel(ro, rd, centre, radius, naive=False, host_c=False):
    n = len(rd)
    ro = np.broadcast_to(np.asarray(ro, float), (n, 3))
    f = np.linalg.norm(ro - centre, axis=-1)
    c = (f - radius) * (f + radius) if host_c else np.zeros(n)  # the host's float64 value, as for primary rays
    out = run_kernel(
        "sphIntersect",
        np.column_stack([ro, c]),
        np.column_stack([rd, np.full(n, float(host_c))]),
        np.tile([*centre, radius], (n, 1)),
        naive=naive,
    )
    return out[:, 0].astype(float)


def test_small_far_sphere_hit_distance(gl):
    centre = np.array([0.0, 0.0, -1e4])
    rd = _unit(_cone(2000, 0.99e-4))
    exact, _ = reference.sph_intersect(np.zeros(3), rd, centre, 1.0)
    ours = np.abs(_sphere_kernel(np.zeros(3), rd, centre, 1.0) - exact) / exact
    naive = np.abs(_sphere_kernel(np.zeros(3), rd, centre, 1.0, naive=True) - exact) / exact
    assert ours.max() < 1e-6, ours.max()
    assert np.nanmax(naive) > 1e-5  # the textbook quadratic is off by up to the sphere's radius


def test_huge_ground_sphere_hit_distance(gl):
    centre, radius = np.array([0.0, -1e5, 0.0]), 1e5
    ro = np.array([0.0, 1.0, 0.0])
    rng = np.random.default_rng(3)
    rd = _unit(np.column_stack([rng.uniform(-1, 1, 2000), -rng.uniform(0.05, 1, 2000), rng.uniform(-1, 1, 2000)]))
    exact, _ = reference.sph_intersect(ro, rd, centre, radius)
    ours = np.abs(_sphere_kernel(ro, rd, centre, radius, host_c=True) - exact) / exact
    naive = np.abs(_sphere_kernel(ro, rd, centre, radius, naive=True) - exact) / exact
    assert ours.max() < 1e-5, ours.max()
    assert np.nanmax(naive) > 100 * ours.max()


def _occludes_truth(ro, rd, t_max, centre, radius):
    """float64 roots of the same float32 inputs: blocked iff [near, far] meets [0, t_max]; and a margin."""
    near, far = reference.sph_intersect(ro, rd, centre, radius)
    hit = ~np.isnan(near)
    blocked = hit & (far > 0) & (near < t_max)
    f = ro - centre
    b = np.sum(f * rd, axis=1)
    disc = radius**2 - np.sum((f - b[:, None] * rd) ** 2, axis=1)
    margin = 64 * np.finfo(np.float32).eps * np.maximum(np.linalg.norm(f, axis=1), radius)  # float32 rounding
    clear = np.abs(disc) > margin * radius  # not grazing
    for t in (near, far):  # no root within rounding of either end of the segment
        clear &= ~hit | ((np.abs(t) > margin) & (np.abs(t - t_max) > margin))
    return blocked, clear


@pytest.mark.parametrize("far_away", [False, True])
def test_opaque_shadow_test_agrees_with_the_roots(gl, far_away):
    """sphOccludes (closest point of the segment, no root) against the float64 stable roots."""
    rng = np.random.default_rng(11)
    n = 6000
    if far_away:  # a unit sphere 1e4 away, rays within its angular radius, segments ending around it
        centre, radius = np.array([0.0, 0.0, -1e4]), 1.0
        ro, rd = np.zeros((n, 3)), _unit(_cone(n, 1.2e-4))
        t_max = rng.uniform(9998.0, 10002.0, n)
    else:
        centre, radius = np.array([0.3, -0.2, 0.1]), 1.0
        ro = rng.uniform(-4, 4, (n, 3))  # some inside the sphere
        rd = _unit(centre + rng.uniform(-1.3, 1.3, (n, 3)) - ro)  # aimed near it
        t_max = rng.uniform(0.0, 8.0, n)
    ro, rd, t_max = (np.asarray(x, np.float32).astype(float) for x in (ro, rd, t_max))
    out = run_kernel(
        "sphOccludes",
        np.column_stack([ro, t_max]),
        np.column_stack([rd, np.zeros(n)]),
        np.tile([*centre, radius], (n, 1)),
    )[:, 0]
    blocked, clear = _occludes_truth(ro, rd, t_max, centre, radius)
    assert clear.mean() > 0.8  # most cases are decided well clear of rounding
    assert 0.2 < blocked[clear].mean() < 0.8
    assert np.array_equal(out[clear] == 1.0, blocked[clear])
    twin = reference.sph_occludes(ro, rd, t_max, centre, radius)  # the same closest-point test in float64
    assert np.array_equal(twin[clear], blocked[clear])


ETAS = (0.25, 0.5, 1 / 1.5, 1.0, 1.33, 1.5, 2.0, 4.0)


def _fresnel_inputs():
    cos = list(np.linspace(-1.0, 1.0, 801)) + [0.0, -0.0, 1e-7, -1e-7]
    rows = []
    for eta in ETAS:
        rows += [(c, eta) for c in cos]
        if eta != 1.0:  # exactly at and just past the critical angle, seen from the dense side
            dense = eta if eta < 1 else 1 / eta  # the relative index as seen from inside
            crit = np.float32(math.sqrt(1 - dense * dense))
            for c in (crit, np.nextafter(crit, np.float32(0)), np.nextafter(crit, np.float32(1))):
                rows.append((-float(c) if eta > 1 else float(c), eta))
    return np.array(rows, np.float32)


def test_fresnel_matches_reference_over_eta_and_angle(gl):
    inp = _fresnel_inputs()
    gpu = run_kernel("frDielectric", np.column_stack([inp, np.zeros((len(inp), 2))]))[:, 0]
    ref = reference.fr_dielectric(inp[:, 0].astype(float), inp[:, 1].astype(float))
    assert np.isfinite(gpu).all() and ((gpu >= 0) & (gpu <= 1)).all()
    assert np.all(gpu[inp[:, 1] == 1.0] == 0.0), "eta = 1 is no interface"
    # Near the critical angle dR/dcos is unbounded; elsewhere float32 gives ~1e-6.
    assert np.percentile(np.abs(gpu - ref), 99) < 1e-5 and np.abs(gpu - ref).max() < 5e-3


def test_refraction_obeys_snell_and_tir_agrees_with_fresnel(gl):
    rng = np.random.default_rng(5)
    n = 4000
    cos_i = rng.uniform(-1, 1, n)
    sin_i = np.sqrt(1 - cos_i**2)
    wi = np.column_stack([sin_i, np.zeros(n), cos_i])  # normal +Z; cos < 0: arriving from inside
    eta = rng.choice(ETAS, n)
    out = run_kernel("refractDir", np.column_stack([wi, eta]), np.tile([0.0, 0.0, 1.0, 0.0], (n, 1)))
    ok = out[:, 3] == 1.0
    fresnel = reference.fr_dielectric(wi[:, 2].astype(np.float32).astype(float), eta)
    assert np.all(ok[fresnel < 1.0 - 1e-5]) and not np.any(ok & (fresnel == 1.0) & (eta != 1.0))
    wt = out[ok, :3].astype(float)
    assert np.abs(np.linalg.norm(wt, axis=1) - 1).max() < 1e-6
    rel = np.where(cos_i[ok] >= 0, eta[ok], 1 / eta[ok])  # eta_t / eta_i on the ray's path
    assert np.abs(np.hypot(wt[:, 0], wt[:, 1]) * rel - sin_i[ok]).max() < 1e-5  # sin_t * eta = sin_i
    assert np.all(np.sign(wt[:, 2]) == -np.sign(cos_i[ok]))  # it crosses the surface


def test_sin2_theta_t_matches_reference_and_marks_tir_past_the_critical_angle(gl):
    inp = _fresnel_inputs()
    cos, eta = np.abs(inp[:, 0]).astype(float), inp[:, 1].astype(float)
    gpu = run_kernel("sin2ThetaT", np.column_stack([cos, eta, np.zeros((len(inp), 2))]))[:, 0].astype(float)
    ref = reference.sin2_theta_t(cos, eta)
    assert np.abs(gpu - ref).max() <= 4 * np.finfo(np.float32).eps * np.maximum(ref, 1.0).max()
    sin_i = np.sqrt(1.0 - cos * cos)
    tir = sin_i >= eta  # Snell: sin t = sin i / eta has no solution (eq. 11)
    clear = np.abs(sin_i - eta) > 1e-5  # not at the critical angle within float32 rounding
    assert np.array_equal((gpu >= 1.0)[clear], tir[clear])


def test_schlick_kernel_matches_reference(gl):
    f0, cos = np.meshgrid(np.linspace(0.0, 1.0, 41), np.linspace(-0.2, 1.0, 121))
    inp = np.column_stack([f0.ravel(), cos.ravel(), np.zeros((f0.size, 2))]).astype(np.float32)
    gpu = run_kernel("frSchlick", inp)[:, 0].astype(float)
    ref = reference.fr_schlick(inp[:, 0].astype(float), np.clip(inp[:, 1].astype(float), 0.0, 1.0))
    assert np.abs(gpu - ref).max() < 1e-6


def test_plane_kernel_matches_reference(gl):
    rng = np.random.default_rng(13)
    n = 3000
    normal = _unit(rng.normal(size=(n, 3)))
    w = rng.uniform(-50, 50, n)
    ro, rd = rng.uniform(-20, 20, (n, 3)), _unit(rng.normal(size=(n, 3)))
    ro, w = np.asarray(ro, np.float32).astype(float), np.asarray(w, np.float32).astype(float)
    pla = np.column_stack([normal, w])  # N.x + w = 0
    gpu = run_kernel("plaIntersect", np.column_stack([ro, np.zeros(n)]), np.column_stack([rd, np.zeros(n)]), pla)
    gpu = gpu[:, 0].astype(float)
    ref = np.array([reference.pla_intersect(o, d, -wi * m, m) for o, d, wi, m in zip(ro, rd, w, normal, strict=True)])
    denom = np.abs(np.sum(normal * rd, axis=1))
    ok = denom > 1e-2  # away from parallel, where t is ill-conditioned
    scale = (np.abs(np.sum(normal * ro, axis=1)) + np.abs(w)) / denom  # the size of the terms that cancel
    assert np.all(np.abs(gpu[ok] - ref[ok]) <= 1e-5 * scale[ok] + 1e-6)


def test_beer_lambert_underflows_to_zero_never_nan(gl):
    sd = np.concatenate([[0.0], np.logspace(-8, 4, 400)])
    out = run_kernel("beerLambert", np.column_stack([sd, sd, sd, np.ones_like(sd)]))[:, 0]
    assert np.isfinite(out).all()
    assert out[0] == 1.0 and out[-1] == 0.0
    big = sd > 200  # exp(-200) is far below float32's smallest normal
    assert np.all(out[big] == 0.0)
    keep = out > 1e-30
    assert np.abs(out[keep] / np.exp(-sd[keep]) - 1).max() < 1e-4  # (3 + 2|x|) ulp allowed by GLSL


def test_no_acne_under_a_grazing_light(render_gpu):
    case = next(c for c in CASES if c.name.startswith("light grazing"))
    image = render_gpu(case.scene)
    ref = reference.render_reference(case.scene)
    ids, _ = reference.primary_hits(case.scene)
    plane = ids == 0
    assert plane.sum() > 1000 and np.all(image[plane] > 0), "every plane pixel is lit: no self-shadowing"
    assert np.abs(image[plane] / ref[plane] - 1).max() < 1e-3


def test_inside_an_opaque_sphere_its_own_shadow_rays_are_blocked(render_gpu):
    """The same-primitive rule for shadow rays that go into their own opaque sphere (camera and a light
    inside it): blocked, as in the float64 reference, so the inner wall shows only the ambient term."""
    wall = {"position": [0, 0, 0], "radius": 5, "color": [0.8, 0.6, 0.4]}
    scene = make({"position": [0, 0, 0], "pitch": 0}, spheres=[wall], lights=[{"position": [1, 1, 1]}], ambient=0.1)
    image, ref = render_gpu(scene), reference.render_reference(scene)
    assert np.abs(image - ref).max() < 1e-5
    assert np.allclose(ref, 0.1 * np.array([0.8, 0.6, 0.4]), atol=1e-6)  # ambient only: the light is walled in


def test_render_sizes_1x1_and_4096(render_gpu):
    base = make(
        {"position": [0, 1, 4], "pitch": -5},
        spheres=[{"position": [0, 1, 0], "radius": 1, "reflectivity": 0.3}],
        planes=[{"position": [0, 0, 0]}],
    )
    one = replace(base, render=replace(base.render, width=1, height=1))
    assert np.abs(render_gpu(one) - reference.render_reference(one)).max() < 1e-4
    big = replace(base, render=replace(base.render, width=4096, height=4096))
    image = render_gpu(big)
    assert image.shape == (4096, 4096, 3)
    rng = np.random.default_rng(11)
    js, is_ = rng.integers(0, 4096, 500), rng.integers(0, 4096, 500)
    d = reference.primary_rays(big.camera, 4096, 4096).reshape(4096, 4096, 3)[js, is_]
    ref = reference.trace_rays(big, np.asarray(big.camera.position), d)
    assert np.percentile(np.abs(image[js, is_] - ref), 99) < 2e-3


def test_equivalent_cameras_and_scenes_render_identically(render_gpu):
    def s(camera=None, light_color=(1.0, 1.0, 1.0), normal=(0, 1, 0), lights=True):
        return parse_scene(
            {
                "camera": camera or {"position": [0, 1.5, 4], "yaw": -90, "pitch": -10},
                "render": {"width": 64, "height": 40},
                "sphere": [{"position": [0, 1, 0], "radius": 1}],
                "plane": [{"position": [0, 0, 0], "normal": list(normal)}],
                "light": [{"position": [2, 4, 3], "color": list(light_color)}] if lights else [],
            }
        )

    a = render_gpu(s())
    assert np.array_equal(a, render_gpu(s(camera={"position": [0, 1.5, 4], "yaw": 270, "pitch": -10})))
    assert np.array_equal(a, render_gpu(s(normal=(0, 7.5, 0)))), "plane normals are normalised"
    assert np.array_equal(render_gpu(s(light_color=(0, 0, 0))), render_gpu(s(lights=False)))
    up = render_gpu(s(camera={"position": [0, 1, 4], "pitch": 89}))
    assert np.array_equal(up, render_gpu(s(camera={"position": [0, 1, 4], "pitch": 500})))
