"""Scenes for the benchmark, built in code so their sizes can be swept."""

from __future__ import annotations

import math
from dataclasses import replace

from ..core.loader import load_scene
from ..core.scene import Render, Scene, Sphere
from ..resources import DEFAULT_SCENE

FULL_FEATURED_SCENE = DEFAULT_SCENE.with_name("full-featured.toml")


def default_scene() -> Scene:
    return load_scene(DEFAULT_SCENE)


def full_featured() -> Scene:
    """Every feature at once: Lambert, mirror, glossy, clear and absorbing glass, checker mirror plane, 3 lights."""
    return replace(load_scene(FULL_FEATURED_SCENE), source="full-featured")


def sphere_grid(count: int) -> Scene:
    """`count` spheres on a square grid over a plane, every fourth one glass and every fourth a mirror."""
    side = math.ceil(math.sqrt(count))
    spacing = 2.4
    radius = 0.8
    spheres = []
    for k in range(count):
        i, j = divmod(k, side)
        x = (j - (side - 1) / 2) * spacing
        z = -i * spacing
        kind = k % 4
        spheres.append(
            Sphere(
                (x, radius, z),
                radius,
                color=(0.3 + 0.6 * ((k * 37) % 11) / 10, 0.4, 0.8 - 0.5 * ((k * 17) % 7) / 6),
                reflectivity=0.9 if kind == 1 else 0.0,
                transparency=1.0 if kind == 2 else 0.0,
                absorption=(0.3, 0.05, 0.2) if kind == 2 else (0.0, 0.0, 0.0),
            )
        )
    base = default_scene()
    height = 2.0 + 0.25 * side
    camera = replace(base.camera, position=(0.0, height, 6.0), pitch=-20.0)
    return replace(base, camera=camera, spheres=tuple(spheres), source=f"{count} spheres")


def reduced(kind: str) -> Scene:
    """The full-featured scene with one thing it does not need taken away (specialisation benchmark)."""
    s = full_featured()
    if kind == "spheres only":
        return replace(s, planes=(), lights=(), source=kind)
    if kind == "no glass":
        return replace(s, spheres=tuple(o for o in s.spheres if o.transparency == 0.0), source=kind)
    if kind == "one light":
        return replace(s, lights=s.lights[:1], source=kind)
    if kind == "max_bounces 1":
        return replace(s, render=replace(s.render, max_bounces=1), source=kind)
    if kind == "no plane":
        return replace(s, planes=(), source=kind)
    if kind == "full":
        return replace(s, source="full-featured")
    raise ValueError(kind)


REDUCED_KINDS = ("full", "spheres only", "no glass", "one light", "max_bounces 1", "no plane")


def profile_stages() -> list[tuple[str, Scene]]:
    """The default scene at 1200x800 built up stage by stage: where its frame time goes."""
    d = with_size(default_scene(), 1200, 800)
    return [
        ("sky only (no objects, no lights)", replace(d, spheres=(), planes=(), lights=())),
        ("objects, max_bounces 0, no lights", replace(with_size(d, 1200, 800, 0), lights=())),
        ("+ 2 lights (shadow rays)", with_size(d, 1200, 800, 0)),
        ("max_bounces 1", with_size(d, 1200, 800, 1)),
        ("max_bounces 5 (the default)", d),
    ]


# The probe (shaders/probes/, raytracer/tools/stage_probes.py) that does the bare work of each profile stage.
STAGE_PROBES = ("sky", "closest_hit", "occlusion", "tree", "tree")


def probe_stages() -> list[tuple[str, Scene, str]]:
    """Each profile stage with its probe, and the full-featured scene at 1200x800 with the tree walk;
    the sky is the plain gradient, as the probes' (the light-following sky has its own measurement)."""
    plain = [(label, plain_sky(scene)) for label, scene in profile_stages()]
    stages = [(label, scene, probe) for (label, scene), probe in zip(plain, STAGE_PROBES, strict=True)]
    return stages + [("full-featured", plain_sky(with_size(full_featured(), 1200, 800)), "tree")]


def plain_sky(scene: Scene) -> Scene:
    return replace(scene, sky=replace(scene.sky, follow_lights=False))


def with_size(scene: Scene, width: int, height: int, max_bounces: int | None = None) -> Scene:
    render: Render = replace(scene.render, width=width, height=height)
    if max_bounces is not None:
        render = replace(render, max_bounces=max_bounces)
    return replace(scene, render=render)
