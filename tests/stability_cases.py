"""Stiff and extreme cases for docs/stability.md: each scene is rendered by the shader (ours, and the
naive variant where one exists) and compared with the float64 reference.

    python -m tests.stability_cases      prints the table of docs/stability.md
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from raytracer import reference
from raytracer.core.loader import parse_scene
from raytracer.core.scene import Scene

W, H = 160, 100
LIGHT = {"position": [4.0, 6.0, 5.0], "color": [0.9, 0.85, 0.8]}
# Plain: a checker boundary that falls exactly on a pixel centre (symmetric views do that) flips with
# rounding in any precision; checkers are compared in the reference images instead (docs/accuracy.md).
PLANE = {"position": [0, 0, 0], "color": [0.8, 0.8, 0.8]}


def make(camera, spheres=(), planes=(), lights=(LIGHT,), bounces=5, ambient=0.1, width=W, height=H, sky=None):
    data = {
        "camera": camera,
        "render": {"width": width, "height": height, "max_bounces": bounces, "ambient": ambient},
        "sphere": list(spheres),
        "plane": list(planes),
        "light": list(lights),
    }
    if sky:
        data["sky"] = sky
    return parse_scene(data, "stability")


def shifted(scene: Scene, offset) -> Scene:
    """The same scene moved rigidly by `offset`."""
    o = np.asarray(offset, float)

    def move(p):
        return tuple(float(v) for v in np.asarray(p) + o)

    return replace(
        scene,
        camera=replace(scene.camera, position=move(scene.camera.position)),
        spheres=tuple(replace(s, position=move(s.position)) for s in scene.spheres),
        planes=tuple(replace(p, position=move(p.position)) for p in scene.planes),
        lights=tuple(
            replace(light, position=move(light.position), orbit_center=move(light.orbit_center))
            for light in scene.lights
        ),
    )


def _glass_row():
    iors = (0.25, 0.5, 1.0, 1.33, 2.0, 4.0)
    return [
        {"position": [2.2 * (k - 2.5), 1.0, 0.0], "radius": 1.0, "transparency": 1.0, "ior": ior, "absorption": 0.1}
        for k, ior in enumerate(iors)
    ]


def _overlapping(count=40, seed=7):
    rng = np.random.default_rng(seed)
    out = []
    for k in range(count):
        c = rng.uniform([-2, 0.2, -2], [2, 2.2, 1])
        out.append(
            {
                "position": list(map(float, c)),
                "radius": float(rng.uniform(0.2, 0.9)),
                "color": list(map(float, rng.uniform(0.1, 0.9, 3))),
                "transparency": [0.0, 1.0, 0.5][k % 3],
                "reflectivity": [0.0, 0.0, 0.3][k % 3],
                "absorption": 0.3,
                "ior": 1.2 + 0.1 * (k % 4),
            }
        )
    return out


DEFAULT_CAM = {"position": [0.0, 1.6, 6.0], "pitch": -8.0}
BASE = make(
    DEFAULT_CAM,
    spheres=[
        {"position": [0, 1, 0], "radius": 1, "color": [0.85, 0.2, 0.15]},
        {"position": [2.4, 1, -0.6], "radius": 1, "reflectivity": 0.95},
        {"position": [-2.3, 1, 0.4], "radius": 1, "transparency": 1, "absorption": [0.6, 0.08, 0.5]},
    ],
    planes=[PLANE],
)

GRAZE = 1e-5  # light elevation above the plane, radians


@dataclass(frozen=True)
class Case:
    name: str
    scene: Scene
    what: str  # why the case is stiff
    naive: str = "intersect"  # which switch shows the failure: "intersect", "rebase" or "" (none)


CASES: tuple[Case, ...] = (
    Case(
        "small far sphere",
        make(
            {"position": [0, 0, 0], "fov": 0.02},
            spheres=[{"position": [0, 0, -1e4], "radius": 1.0, "color": [0.9, 0.6, 0.2]}],
            lights=[{"position": [0, 1e4, 0]}],
        ),
        "b^2 and c agree to ~8 digits: the textbook discriminant b^2 - c cancels",
    ),
    Case(
        "huge ground sphere r=1e5",
        make(
            {"position": [0, 1, 5], "pitch": -12},
            spheres=[
                {"position": [0, -1e5, 0], "radius": 1e5, "color": [0.6, 0.7, 0.5]},
                {"position": [0, 0.5, 0], "radius": 0.5, "reflectivity": 0.8},
            ],
        ),
        "c = |f|^2 - r^2 is a small difference of two numbers near 1e10",
    ),
    Case(
        "radius 1e6 sphere",
        make(
            {"position": [0, 2, 5], "pitch": -15},
            spheres=[{"position": [0, -1e6, 0], "radius": 1e6, "color": [0.7, 0.6, 0.5]}],
        ),
        "as above, a million-unit sphere",
    ),
    Case(
        "radius 1e-6 sphere",
        make(
            {"position": [0, 0, 1e-5], "fov": 20.0},
            spheres=[{"position": [0, 0, 0], "radius": 1e-6, "color": [0.2, 0.7, 0.9]}],
        ),
        "a micro-sphere close to the camera",
    ),
    Case(
        "light grazing a plane (1e-5 rad)",
        make(
            {"position": [0, 2, 4], "pitch": -35},
            planes=[{"position": [0, 0, 0], "color": [0.9, 0.9, 0.9]}],
            lights=[{"position": [1e3, 1e3 * math.tan(GRAZE), 0], "color": [1e4, 1e4, 1e4]}],
            ambient=0.0,
        ),
        "the shadow ray leaves at 1e-5 rad: any re-hit of the plane is acne",
        naive="",
    ),
    Case(
        "nested spheres",
        make(
            {"position": [0, 1.2, 5], "pitch": -5},
            spheres=[
                {"position": [0, 1.2, 0], "radius": 1.5, "transparency": 1.0, "ior": 1.5, "absorption": 0.2},
                {"position": [0, 1.2, 0], "radius": 0.8, "transparency": 1.0, "ior": 1.33},
                {"position": [0.3, 1.2, 0], "radius": 0.3, "color": [0.9, 0.2, 0.2]},
                {"position": [-0.9, 1.5, 0.6], "radius": 0.25, "transparency": 1.0, "ior": 0.67},
            ],
            planes=[PLANE],
            bounces=8,
        ),
        "rays spawned inside nested glass must not re-hit their own surface",
        naive="",
    ),
    Case(
        "far from origin (1e5)",
        shifted(BASE, (1e5, 0.0, 1e5)),
        "float32 coordinates near 1e5 are 0.008 apart",
        naive="rebase",
    ),
    Case(
        "ior 0.25 .. 4, grazing and TIR",
        make({"position": [0, 1.5, 9], "pitch": -5, "fov": 70}, spheres=_glass_row(), planes=[PLANE], bounces=8),
        "Fresnel at and past the critical angle, eta < 1 and > 1",
        naive="",
    ),
    Case(
        "camera inside glass",
        make(
            {"position": [0, 1, 0], "pitch": -20, "fov": 90},
            spheres=[{"position": [0, 1, 0], "radius": 2.0, "transparency": 1.0, "ior": 1.5, "absorption": 0.3}],
            planes=[PLANE],
        ),
        "primary rays start inside a sphere: only the far root is valid",
        naive="",
    ),
    Case(
        "camera on a plane",
        make({"position": [0, 0, 4], "pitch": 10}, spheres=[{"position": [0, 1, 0], "radius": 1}], planes=[PLANE]),
        "the plane through the eye is seen edge-on (t = 0): sky below, no NaN",
        naive="",
    ),
    Case(
        "fov 0.01 deg",
        make({"position": [0, 1, 6], "fov": 0.01}, spheres=[{"position": [0, 1, 0], "radius": 1}], planes=[PLANE]),
        "tiny pixel footprints: primary directions differ by 1e-6 rad",
        naive="",
    ),
    Case(
        "fov 179 deg",
        make({"position": [0, 1, 3], "fov": 179.0}, spheres=[{"position": [0, 1, 0], "radius": 1}], planes=[PLANE]),
        "extreme perspective: |x r + y u| >> |f|",
        naive="",
    ),
    Case(
        "pitch +89 (asked 120)",
        make({"position": [0, 5, 0.5], "pitch": 120}, spheres=[{"position": [0, 8, 0], "radius": 1}], planes=[PLANE]),
        "near the pole the basis must stay orthonormal",
        naive="",
    ),
    Case(
        "pitch -89",
        make(
            {"position": [0.3, 4, 0], "pitch": -89, "yaw": 270},
            spheres=[{"position": [0, 1, 0], "radius": 1}],
            planes=[PLANE],
        ),
        "looking straight down, yaw wrapped",
        naive="",
    ),
    Case(
        "40 overlapping spheres",
        make({"position": [0, 1.2, 6], "pitch": -6}, spheres=_overlapping(), planes=[PLANE], bounces=6),
        "coincident and intersecting surfaces",
        naive="",
    ),
    Case(
        "absorption sigma*d up to 1e4",
        make(
            {"position": [0, 1, 4]},
            spheres=[
                {"position": [-1.1, 1, 0], "radius": 1, "transparency": 1, "absorption": 5e3},
                {"position": [1.1, 1, 0], "radius": 1, "transparency": 1, "absorption": [1e-6, 1.0, 40.0]},
            ],
            planes=[PLANE],
        ),
        "exp underflow must give exactly 0, never NaN",
        naive="",
    ),
)


def guard_band(ids: np.ndarray) -> np.ndarray:
    """Pixels whose 3x3 neighbourhood in the reference id map is uniform (edges are excluded)."""
    pad = np.pad(ids, 1, mode="edge")
    same = np.ones(ids.shape, bool)
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            same &= pad[1 + dy : 1 + dy + ids.shape[0], 1 + dx : 1 + dx + ids.shape[1]] == ids
    return same


def gpu_render(scene: Scene, view: str = "shaded", naive: bool = False, rebase: bool = True) -> np.ndarray:
    """(H, W, 4) float32 from the shader in the current GL context: RGB and the view's alpha."""
    from raytracer.core.fly_camera import FlyCamera
    from raytracer.gpu.objects import RenderTarget
    from raytracer.gpu.renderer import GpuRenderer

    r = GpuRenderer(scene, naive_intersect=naive, rebase=rebase, view=view)
    target = RenderTarget(scene.render.width, scene.render.height)
    try:
        r.draw(FlyCamera.from_scene(scene.camera), scene.lights_at(0.0), target)
        return target.read(channels=4)
    finally:
        target.delete()
        r.delete()


def measure(case: Case, naive: bool = False) -> dict:
    """Pixel-id disagreement (outside the guard band), |error| percentiles, non-finite count vs float64."""
    options = {"naive": naive and case.naive == "intersect", "rebase": not (naive and case.naive == "rebase")}
    shaded = gpu_render(case.scene, **options)
    ids = gpu_render(case.scene, view="id", **options)[..., 3]
    ref_ids, _ = reference.primary_hits(case.scene)
    ref = reference.render_reference(case.scene)
    err = np.abs(shaded[..., :3] - ref)
    band = guard_band(ref_ids)
    finite = np.isfinite(shaded).all(axis=-1)
    return {
        "id_mismatch": float(np.mean(ids[band] != ref_ids[band])),
        "p99": float(np.percentile(np.where(np.isfinite(err), err, 1.0), 99)),
        "mean": float(np.mean(np.where(np.isfinite(err), err, 1.0))),
        "nonfinite": int((~finite).sum()),
    }


def table() -> str:
    rows = [
        "| case | why it is stiff | naive: id mismatch / p99 / mean | ours: id mismatch / p99 / mean |",
        "|---|---|---|---|",
    ]
    for case in CASES:
        ours = measure(case)
        fmt = "{id_mismatch:.2%} / {p99:.1e} / {mean:.1e}"
        naive = fmt.format(**measure(case, naive=True)) + f" ({case.naive})" if case.naive else "—"
        rows.append(f"| {case.name} | {case.what} | {naive} | {fmt.format(**ours)} |")
    return "\n".join(rows)


if __name__ == "__main__":
    from raytracer.gl import open_context

    with open_context():
        print(table())
