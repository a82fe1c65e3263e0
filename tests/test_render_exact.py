"""The shader against the exact consequences of docs/model.md, computed here in float64."""

from __future__ import annotations

import numpy as np
import pytest

from raytracer.core.loader import parse_scene
from tests.util import primary_rays, sphere_hits

pytestmark = pytest.mark.gl

W, H = 160, 120
CAM = {"position": [0.0, 0.0, 4.0], "yaw": -90.0, "pitch": 0.0, "fov": 45.0}
UNIFORM_SKY = {"zenith": [0.6, 0.7, 0.8], "horizon": [0.6, 0.7, 0.8]}


def scene(spheres, lights=(), sky=UNIFORM_SKY, ambient=0.0, bounces=5, planes=(), camera=CAM):
    return parse_scene(
        {
            "camera": camera,
            "sky": sky,
            "sphere": list(spheres),
            "plane": list(planes),
            "light": list(lights),
            "render": {"width": W, "height": H, "max_bounces": bounces, "ambient": ambient},
        }
    )


def rays(camera=CAM):
    return primary_rays(camera["position"], camera["yaw"], camera["pitch"], camera["fov"], W, H)


def away_from_silhouette(impact, radius, margin=0.02):
    """Pixels whose ray is clearly inside or clearly outside the disc (no partial-edge ambiguity)."""
    return np.abs(impact - radius) > margin * radius


def test_lambert_sphere_matches_closed_form(render_gpu):
    centre, radius, rho, amb = np.array([0.3, -0.2, 0.0]), 1.0, np.array([0.8, 0.5, 0.2]), 0.1
    light, colour = np.array([3.0, 4.0, 5.0]), np.array([0.9, 1.0, 0.7])
    sc = scene(
        [{"position": list(centre), "radius": radius, "color": list(rho)}],
        lights=[{"position": list(light), "color": list(colour)}],
        ambient=amb,
    )
    image = render_gpu(sc)
    d = rays()
    t0, _, impact = sphere_hits(CAM["position"], d, centre, radius)
    hit = np.isfinite(t0)
    p = np.asarray(CAM["position"]) + t0[..., None] * d
    n = (p - centre) / radius
    w = light - p
    w /= np.linalg.norm(w, axis=-1, keepdims=True)
    expected = rho * (amb + colour * np.clip(np.sum(n * w, axis=-1), 0, None)[..., None])
    expected = np.where(hit[..., None], expected, UNIFORM_SKY["zenith"])
    ok = away_from_silhouette(impact, radius)
    assert hit[ok].sum() > 3000, "the sphere must cover a good part of the image"
    err = np.abs(image - expected)[ok]
    assert err.max() < 2e-4, f"max |error| {err.max():.2e}"


@pytest.mark.parametrize(
    "material",
    [
        {"reflectivity": 1.0, "color": [0.3, 0.9, 0.1]},
        {"transparency": 1.0, "ior": 1.5, "color": [0.3, 0.9, 0.1]},
    ],
    ids=["mirror", "clear-glass"],
)
def test_furnace_sphere_is_invisible(render_gpu, material):
    sc = scene([{"position": [0.0, 0.0, 0.0], "radius": 1.2, **material}], bounces=12)
    image = render_gpu(sc, prune=False)  # the exact model: no throughput pruning
    sky = np.array(UNIFORM_SKY["zenith"], dtype=np.float32)
    err = np.abs(image - sky)
    # Glass: a path still inside after 12 bounces keeps weight <= F^11, below 1e-4 except at grazing rims.
    _, _, impact = sphere_hits(CAM["position"], rays(), [0, 0, 0], 1.2)
    interior = impact < 0.97 * 1.2
    assert interior.sum() > 3000
    assert err[interior].max() < 1e-4, f"max |error| inside the disc {err[interior].max():.2e}"
    assert np.percentile(err, 99) < 1e-3


def test_index_matched_glass_shows_sky_times_beer_lambert(render_gpu):
    sigma = np.array([0.7, 0.2, 1.5])
    radius = 1.0
    sky = {"zenith": [0.9, 0.8, 0.7], "horizon": [0.3, 0.4, 0.5]}
    sc = scene(
        [{"position": [0.0, 0.0, 0.0], "radius": radius, "transparency": 1.0, "ior": 1.0, "absorption": list(sigma)}],
        sky=sky,
        bounces=2,
    )
    image = render_gpu(sc)
    d = rays()
    t0, t1, impact = sphere_hits(CAM["position"], d, [0, 0, 0], radius)
    chord = np.nan_to_num(t1 - t0)
    sky_d = np.array(sky["horizon"]) + (np.array(sky["zenith"]) - sky["horizon"]) * np.clip(d[..., 1:2], 0, None)
    expected = sky_d * np.exp(-sigma * chord[..., None])
    ok = away_from_silhouette(impact, radius)
    err = np.abs(image - expected)[ok]
    assert np.isfinite(t0)[ok].sum() > 1500
    assert err.max() < 1e-4, f"max |error| {err.max():.2e}"


def test_mirror_at_zero_bounces_is_black(render_gpu):
    sc = scene(
        [{"position": [0.0, 0.0, 0.0], "radius": 1.0, "reflectivity": 1.0}],
        bounces=0,
        lights=[{"position": [0.0, 5.0, 5.0]}],
        ambient=0.2,
    )
    image = render_gpu(sc)
    t0, _, impact = sphere_hits(CAM["position"], rays(), [0, 0, 0], 1.0)
    inside = np.isfinite(t0) & away_from_silhouette(impact, 1.0)
    assert np.abs(image[inside]).max() == 0.0


def test_row_zero_is_the_top_and_columns_run_left_to_right(render_gpu):
    # A red sphere above and left of the view axis must land in the upper-left quadrant.
    sc = scene([{"position": [-1.0, 0.8, 0.0], "radius": 0.4, "color": [1.0, 0.0, 0.0]}], ambient=1.0)
    image = render_gpu(sc)
    red = (image[..., 0] > 0.9) & (image[..., 1] < 0.1)
    rows, cols = np.nonzero(red)
    assert rows.size > 50
    assert rows.mean() < H / 2 and cols.mean() < W / 2


def test_shadow_of_opaque_sphere_on_plane_is_ambient_only(render_gpu):
    # Light straight above an opaque sphere: the plane point right below it sees only ambient.
    cam = {"position": [0.0, 3.0, 3.0], "yaw": -90.0, "pitch": -45.0, "fov": 60.0}
    sc = scene(
        [{"position": [0.0, 1.0, 0.0], "radius": 0.5}],
        camera=cam,
        ambient=0.25,
        lights=[{"position": [0.0, 10.0, 0.0], "color": [1, 1, 1]}],
        planes=[{"position": [0, 0, 0], "color": [0.5, 0.5, 0.5]}],
    )
    image = render_gpu(sc)
    d = primary_rays(cam["position"], cam["yaw"], cam["pitch"], cam["fov"], W, H)
    t = -cam["position"][1] / d[..., 1]
    p = np.asarray(cam["position"]) + t[..., None] * d
    radial = np.hypot(p[..., 0], p[..., 2])
    umbra = (t > 0) & (radial < 0.3)  # the sphere (r = 0.5) blocks a vertical light well beyond 0.3
    _, _, impact = sphere_hits(cam["position"], d, [0, 1, 0], 0.5)
    umbra &= impact > 0.55  # the sphere itself does not hide the spot
    assert umbra.sum() > 20
    assert np.allclose(image[umbra], 0.5 * 0.25, atol=1e-6)
    lit = (t > 0) & (radial > 1.0) & (radial < 2.0) & (impact > 0.55)
    cos = (10.0 - 0.0) / np.linalg.norm(np.array([0.0, 10.0, 0.0]) - p[lit], axis=-1)
    assert np.allclose(image[lit][:, 0], 0.5 * (0.25 + cos), atol=2e-5)
