"""A leaf ray (depth max_bounces: no children) that ends on a surface whose local weight (1 - tau)(1 - k) is 0 at
every angle (clear glass, tau = 1; a perfect mirror, k_r = 1) adds nothing, and the shader's search goes on
without the shading pass it would take (integrator.glsl, shadesNothing; docs/performance.md). Which surfaces
those are is decided on the host (ShaderConfig.dark_spheres / dark_planes); the images are held to the float64
reference, which shades every leaf, on a scene whose mirrors send their leaves to each kind of surface."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from raytracer.core.scene import Camera, Light, Plane, Render, Scene, Sphere
from raytracer.gpu.shader_source import GLASS_MASK_BITS, ShaderConfig
from raytracer.reference import render_reference
from raytracer.tools.compare import image_metrics


def _scene(haze: float = 0.9) -> Scene:
    """A mirror wall in front of the camera and a mirror sphere (k_r = 1: both dark), at max_bounces 1, so every
    ray they reflect is a leaf: it lands on the mirror sphere (dark), on clear glass (dark), on a nearly clear
    sphere of transparency `haze` (not dark: its local term is (1 - haze)(1 - k) rho E), on the floor, on a wall
    or in the sky. The two glass spheres stand behind the camera: only the leaves see them."""
    return Scene(
        camera=Camera(position=(0.0, 1.4, 5.0), yaw=-90.0, pitch=-4.0, fov=60.0),
        render=Render(width=96, height=64, ambient=(0.05, 0.05, 0.05), max_bounces=1),
        spheres=(
            Sphere((-2.0, 1.0, 0.0), 0.8, (0.9, 0.9, 0.9), reflectivity=1.0),  # a mirror sphere
            Sphere((-1.6, 1.3, 7.5), 1.2, (1.0, 1.0, 1.0), transparency=1.0, ior=1.5),  # clear glass
            Sphere((1.6, 1.3, 7.5), 1.2, (0.2, 0.9, 0.3), transparency=haze, ior=1.5),  # nearly clear
        ),
        planes=(
            Plane((0.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.7, 0.7, 0.7)),  # the floor
            Plane((0.0, 0.0, -3.0), (0.0, 0.0, 1.0), (0.9, 0.9, 0.9), reflectivity=1.0),  # the mirror wall
            Plane((0.0, 0.0, 11.0), (0.0, 0.0, -1.0), (0.8, 0.3, 0.2)),  # the wall behind the glass
        ),
        lights=(Light((0.0, 6.0, 6.0), (1.0, 1.0, 1.0)),),
    )


def test_the_host_marks_the_surfaces_that_shade_nothing():
    config = ShaderConfig.for_scene(_scene())
    assert (config.dark_spheres, config.dark_planes) == (0b011, 0b010)  # mirror sphere, clear glass; mirror wall
    defines = config.defines()
    assert (defines["KNOWN_GLASS"], defines["DARK_SPHERES"], defines["DARK_PLANES"]) == (1, 0b011, 0b010)
    # k_r or tau just under 1 leaves a local term: not dark
    mirror, clear, hazy = _scene().spheres
    dim = replace(_scene(), spheres=(replace(mirror, reflectivity=0.999), clear, hazy))
    assert ShaderConfig.for_scene(dim).dark_spheres == 0b010
    misty = replace(_scene(), spheres=(mirror, replace(clear, transparency=0.999), hazy))
    assert ShaderConfig.for_scene(misty).dark_spheres == 0b001
    # the general shader reads the materials at run time; so does one past the mask's bits
    assert ShaderConfig.general().defines()["DARK_SPHERES"] == 0
    many = replace(_scene(), spheres=_scene().spheres[:1] * (GLASS_MASK_BITS + 1))
    assert ShaderConfig.for_scene(many).dark_spheres == -1


@pytest.mark.gl
@pytest.mark.parametrize("general", [False, True])  # the host's masks; the materials read at run time
def test_leaves_on_dark_surfaces_and_the_others_match_the_reference(render_gpu, general):
    sc = _scene()
    ref = render_reference(sc)
    gpu = render_gpu(sc, general=general)
    m = image_metrics(gpu, ref)
    assert m["p99_abs"] <= 2e-3 and m["mean_abs"] <= 5e-4, m  # docs/accuracy.md's bounds
    # where the leaves see the nearly clear sphere, its local term is what a wrong skip would drop: the reference
    # without it (the sphere made clear) differs there by more than 0.02, the GPU from the reference by far less
    seen = np.abs(render_reference(_scene(haze=1.0)) - ref).max(axis=2) > 0.02
    assert seen.sum() >= 20, int(seen.sum())
    assert np.abs(gpu - ref).max(axis=2)[seen].max() <= 2e-3
