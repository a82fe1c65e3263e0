"""Leave out what a scene does not need: specialised shaders match the general one, unused code is gone,
programs are cached, and throughput pruning stays inside its documented bound (docs/performance.md)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from raytracer.core.image_io import to_srgb8
from raytracer.gpu.shader_source import ShaderConfig
from raytracer.tools import bench_scenes as bs

pytestmark = pytest.mark.gl


@pytest.mark.parametrize("kind", bs.REDUCED_KINDS)
def test_specialised_equals_general(render_gpu, kind):
    scene = bs.with_size(bs.reduced(kind), 120, 80)
    special = render_gpu(scene)
    general = render_gpu(scene, general=True)
    assert np.abs(special - general).max() <= 1e-6


@pytest.mark.parametrize(
    "kind,absent,general_has",
    [
        ("spheres only", ["uPlaneGeom", "uLightPos", "uLightColor"], ["uPlaneGeom", "uLightPos", "uLightColor"]),
        ("no glass", ["uSphereMedium"], ["uSphereMaterial"]),  # no refraction, Fresnel or Beer-Lambert
        ("no plane", ["uPlaneGeom", "uPlaneChecker"], ["uPlaneGeom", "uPlaneChecker"]),
    ],
)
def test_unused_features_are_compiled_out(gl, kind, absent, general_has):
    from OpenGL import GL

    from raytracer.gpu.renderer import GpuRenderer

    r = GpuRenderer(bs.reduced(kind))
    try:
        for name in absent:
            assert GL.glGetUniformLocation(r.active.program, name) == -1, f"{name} still in the {kind} shader"
    finally:
        r.delete()
    general = GpuRenderer(bs.reduced(kind), general=True)  # spheres in the BVH's buffers: uSphereMaterial
    try:
        for name in general_has:
            assert GL.glGetUniformLocation(general.active.program, name) >= 0, f"{name} missing in the general shader"
    finally:
        general.delete()


def test_feature_flags_follow_the_scene():
    full = ShaderConfig.for_scene(bs.reduced("full")).defines()
    assert full["HAS_TRANSPARENT"] == full["HAS_ABSORPTION"] == full["HAS_PLANES"] == full["HAS_LIGHTS"] == 1
    assert ShaderConfig.for_scene(bs.reduced("no glass")).defines()["HAS_TRANSPARENT"] == 0
    assert ShaderConfig.for_scene(bs.reduced("spheres only")).defines()["HAS_LIGHTS"] == 0
    assert ShaderConfig.for_scene(bs.reduced("max_bounces 1")).defines()["MAX_BOUNCES"] == 1
    clear = bs.reduced("full")
    clear = clear.__class__(
        **{
            **clear.__dict__,
            "spheres": tuple(s.__class__(**{**s.__dict__, "absorption": (0.0, 0.0, 0.0)}) for s in clear.spheres),
        }
    )
    assert ShaderConfig.for_scene(clear).defines()["HAS_ABSORPTION"] == 0


def test_each_spheres_transparency_is_known_to_the_specialised_shader():
    full = bs.reduced("full")
    defines = ShaderConfig.for_scene(full).defines()
    glass = sum(1 << i for i, o in enumerate(full.spheres) if o.transparency > 0.0)
    assert defines["KNOWN_GLASS"] == 1 and defines["GLASS_MASK"] == glass and 0 < glass < (1 << len(full.spheres)) - 1
    assert ShaderConfig.general().defines()["KNOWN_GLASS"] == 0  # reads tau at run time
    assert ShaderConfig.for_scene(bs.sphere_grid(64)).defines()["KNOWN_GLASS"] == 0  # BVH: spheres by index


def test_thirty_one_glass_spheres_use_the_whole_mask(render_gpu):
    """All 31 bits set (the largest positive int literal); a 32nd sphere makes the mask unknown. Past 14
    spheres the BVH path is the default, so the array path is compiled explicitly (as the float64
    variant does)."""
    from raytracer.core.fly_camera import FlyCamera
    from raytracer.gpu.objects import FullscreenQuad, RenderTarget
    from raytracer.gpu.renderer import TracerProgram

    grid = bs.sphere_grid(32)
    glass = replace(grid, spheres=tuple(replace(o, transparency=0.9) for o in grid.spheres))
    assert replace(ShaderConfig.for_scene(glass), bvh=False).defines()["KNOWN_GLASS"] == 0
    scene = bs.with_size(replace(glass, spheres=glass.spheres[:31]), 96, 64)
    config = replace(ShaderConfig.for_scene(scene), bvh=False)
    assert config.defines()["KNOWN_GLASS"] == 1 and config.defines()["GLASS_MASK"] == 2**31 - 1
    quad, target = FullscreenQuad(), RenderTarget(96, 64)
    tracer = TracerProgram(scene, config, quad)
    try:
        tracer.draw(FlyCamera.from_scene(scene.camera), scene.lights_at(0.0), target)
        arrays = target.read()
    finally:
        tracer.delete()
        target.delete()
        quad.delete()
    assert np.abs(arrays - render_gpu(scene, general=True)).max() <= 1e-6


def test_programs_compile_once_per_feature_set(gl, monkeypatch):
    import raytracer.gpu.renderer as renderer_module
    import raytracer.gpu.tracer_program as tracer_program
    from raytracer.core.fly_camera import FlyCamera

    links = []
    real_link = tracer_program.link_program
    monkeypatch.setattr(tracer_program, "link_program", lambda *a: links.append(1) or real_link(*a))
    full, no_glass = bs.with_size(bs.reduced("full"), 32, 24), bs.with_size(bs.reduced("no glass"), 32, 24)
    r = renderer_module.GpuRenderer(full)
    try:
        cam = FlyCamera.from_scene(full.camera)
        for _ in range(3):
            r.render(cam, full.lights_at(0.0), 32, 24)
        assert len(links) == 1, "drawing frames never compiles"
        r.set_scene(no_glass)
        r.set_scene(full)
        r.set_scene(no_glass)
        assert len(links) == 2, "a new feature set compiles once, a known one is reused"
    finally:
        r.delete()


@pytest.mark.parametrize(
    "scene",
    [bs.default_scene(), bs.full_featured(), bs.sphere_grid(64)],
    ids=["default", "full-featured", "64-spheres"],
)
def test_pruning_stays_within_one_8bit_step(render_gpu, scene):
    scene = bs.with_size(scene, 200, 130, max_bounces=10)
    exact = render_gpu(scene, prune=False)
    pruned = render_gpu(scene)
    linear = np.abs(exact - pruned)
    assert linear.max() <= 1e-3 and linear.mean() <= 1e-5, (linear.max(), linear.mean())
    codes = np.abs(to_srgb8(exact).astype(int) - to_srgb8(pruned).astype(int))
    assert codes.max() <= 1
    assert (codes.max(axis=-1) > 0).mean() < 0.01
