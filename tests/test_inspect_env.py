"""The ray inspector with an environment map: an escaping ray's (u, v), texel and E by the convention, the
image-based lighting samples' fields reproduce their terms, and the tree sums to the reference's pixel; the
panel's edits of the map's keys go through the scene rules."""

from __future__ import annotations

import json
import math

import numpy as np

from raytracer.app.panel_model import apply_edit
from raytracer.core.environment import EnvironmentMap
from raytracer.core.scene import Camera, Render, Scene, Sky, Sphere
from raytracer.inspector import inspect_scene
from raytracer.reference import trace_rays
from raytracer.reference.camera import primary_rays
from raytracer.reference.vectors import normalize


def _scene():
    rng = np.random.default_rng(8)
    texels = rng.uniform(0.2, 3.0, (16, 32, 3)).astype(np.float32)
    return Scene(
        camera=Camera(position=(0.0, 0.0, 4.0), yaw=-90.0, pitch=0.0, fov=50.0),
        render=Render(width=32, height=24, ambient=(0.0, 0.0, 0.0), max_bounces=2),
        sky=Sky(environment=EnvironmentMap(texels), light=True, rotation=90.0, intensity=0.5),
        spheres=(Sphere((0.0, 0.0, 0.0), 1.0, (0.6, 0.5, 0.4), reflectivity=0.3),),
    )


def test_escaping_ray_shows_uv_texel_and_E():
    sc = _scene()
    tree = inspect_scene(sc, 0, 0)
    node = tree.root
    assert node.hit is None and node.environment is not None
    d = np.asarray(node.direction)
    # the convention written out: d' = Ry(-90) d = (-d.z, d.y, d.x)
    dp = np.array([-d[2], d[1], d[0]])
    u, v = 0.5 + math.atan2(dp[2], dp[0]) / (2 * math.pi), math.acos(dp[1]) / math.pi
    assert np.allclose(node.environment.uv, (u, v), atol=1e-12)
    assert node.environment.texel == (int(u * 32) % 32, int(v * 16))
    np.testing.assert_allclose(node.sky, 0.5 * np.asarray(node.environment.value), rtol=1e-12)
    assert "texel" in str(tree) and "environment" in json.dumps(tree.to_dict())


def test_ibl_samples_reproduce_their_terms_and_the_tree_sums_to_the_reference():
    sc = _scene()
    x, y = 16, 12
    tree = inspect_scene(sc, x, y)
    hit = tree.root.hit
    assert hit is not None and len(hit.local.environment) == 2
    rho = np.array(sc.spheres[0].color)
    n = np.asarray(hit.normal)
    for s in hit.local.environment:
        cos = float(np.asarray(s.direction) @ n)
        want = rho * np.asarray(s.transmittance) * np.asarray(s.radiance) * max(cos, 0.0) / (math.pi * s.pdf)
        np.testing.assert_allclose(s.term, want * s.mis_weight, rtol=1e-10, atol=1e-15)
    weights = sorted(s.mis_weight for s in hit.local.environment)
    assert all(0.0 <= w <= 1.0 for w in weights)
    d = normalize(primary_rays(sc.camera, 32, 24)[y * 32 + x][None, :])
    ref = trace_rays(sc, np.asarray(sc.camera.position), d)[0]
    np.testing.assert_allclose(tree.radiance, ref, rtol=1e-12)


def test_panel_edits_of_the_map_keys_follow_the_rules():
    sc = _scene()
    edited = apply_edit(sc, "sky.rotation", 45.0)
    assert edited.sky.rotation == 45.0 and edited.sky.environment is sc.sky.environment
    assert apply_edit(sc, "sky.light", False).sky.light is False
    import pytest

    from raytracer.errors import SceneError

    with pytest.raises(SceneError, match="sky.intensity"):
        apply_edit(sc, "sky.intensity", -1.0)
    with pytest.raises(SceneError, match="render.tone_map"):
        apply_edit(sc, "render.tone_map", "filmic")
    assert apply_edit(sc, "render.exposure", -2.5).render.exposure == -2.5
