"""Regenerate the reference images of tests/scenes/ and print the GPU-vs-reference table.

    python -m tests.make_references            # every case
    python -m tests.make_references tir bounces_0 --frames 9

For each case of CASES it renders the scene with the float64 CPU reference
(raytracer/reference/) and writes tests/reference/<case>.npy (float32 linear radiance) and
<case>.png (8-bit sRGB, for people); then renders it with the GPU path, times it, and compares
the two as tests/test_reference_images.py does.  The printed markdown table is the one in
docs/accuracy.md.  Run it after any change to the model (docs/model.md) or to a scene file, and
commit the images with the change.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
SCENES = HERE / "scenes"
REFERENCES = HERE / "reference"

if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))


@dataclass(frozen=True)
class Case:
    """One reference image: a scene file, optionally with max_bounces overridden, lights at `time`."""

    name: str
    scene: str  # file name under tests/scenes/
    max_bounces: int | None = None
    time: float = 0.0

    def load(self):
        from raytracer.core.loader import load_scene

        return load_scene(SCENES / self.scene).with_overrides(max_bounces=self.max_bounces)

    @property
    def npy(self) -> Path:
        return REFERENCES / f"{self.name}.npy"

    @property
    def png(self) -> Path:
        return REFERENCES / f"{self.name}.png"


JITTER = (1e-6, 1e-5)  # camera nudge of jittered_reference: scene units per coordinate, degrees of yaw and pitch

CASES = (
    Case("lambert_lights", "lambert_lights.toml"),
    Case("mirror_glossy", "mirror_glossy.toml"),
    Case("planes", "planes.toml"),
    Case("glass_clear", "glass_clear.toml"),
    Case("glass_absorbing", "glass_absorbing.toml"),
    Case("glass_mixed", "glass_mixed.toml"),
    Case("glass_shadows", "glass_shadows.toml"),
    Case("tir", "tir.toml"),
    Case("camera_inside_glass", "camera_inside_glass.toml"),
    Case("bounces_0", "bounces.toml", max_bounces=0),
    Case("bounces_1", "bounces.toml", max_bounces=1),
    Case("bounces_2", "bounces.toml", max_bounces=2),
    Case("bounces_5", "bounces.toml", max_bounces=5),
    Case("orbit_light", "orbit_light.toml", time=2.25),
    Case("sky_follow_t0", "sky_follow.toml", time=0.0),
    Case("sky_follow_t2", "sky_follow.toml", time=2.0),
)


def time_reference(case: Case) -> tuple[np.ndarray, float]:
    """The float64 reference image and its wall time in seconds (one render)."""
    from raytracer.reference import render_reference

    scene = case.load()
    start = time.perf_counter()
    image = render_reference(scene, case.time)
    return image, time.perf_counter() - start


def jittered_reference(case: Case) -> np.ndarray:
    """The reference with the camera nudged by JITTER: how sensitive the scene itself is at float32 scale.

    A pixel that changes by more than the bound under this nudge sits on a discontinuity (an edge,
    a checker boundary seen through glass, the aliased horizon), where any float32 renderer may
    legitimately disagree with the float64 one.
    """
    from dataclasses import replace

    from raytracer.reference import render_reference

    scene = case.load()
    dp, da = JITTER
    cam = scene.camera
    nudged = replace(cam, position=tuple(p + dp for p in cam.position), yaw=cam.yaw + da, pitch=cam.pitch + da)
    return render_reference(replace(scene, camera=nudged), case.time)


def time_gpu(case: Case, frames: int = 5) -> tuple[np.ndarray, float]:
    """The GPU image and the median wall time of `frames` draws, each ended by glFinish.

    The shader is compiled and one untimed frame drawn first; readback is not timed.
    Needs a current GL context.
    """
    from OpenGL import GL

    from raytracer.core.fly_camera import FlyCamera
    from raytracer.gpu.objects import RenderTarget
    from raytracer.gpu.renderer import GpuRenderer

    scene = case.load()
    renderer = GpuRenderer(scene)
    target = RenderTarget(scene.render.width, scene.render.height)
    try:
        camera = FlyCamera.from_scene(scene.camera)
        lights = scene.lights_at(case.time)
        renderer.draw(camera, lights, target)
        GL.glFinish()
        times = []
        for _ in range(frames):
            start = time.perf_counter()
            renderer.draw(camera, lights, target)
            GL.glFinish()
            times.append(time.perf_counter() - start)
        return target.read(), statistics.median(times)
    finally:
        target.delete()
        renderer.delete()


@dataclass(frozen=True)
class Row:
    case: Case
    bounces: int
    metrics: dict
    over: int  # GPU pixels with max-channel |error| > P99_BOUND
    jitter_over: int  # jittered-reference pixels with max-channel |change| > P99_BOUND
    gpu_s: float
    ref_s: float


def table(rows: list[Row]) -> str:
    from raytracer.tools.compare import P99_BOUND

    b = f"{P99_BOUND:g}"
    lines = [
        f"| case | bounces | max err | mean err | p99 err | RMSE | FLIP | px > {b} | jitter px > {b} "
        "| GPU ms | reference s |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        m = r.metrics
        lines.append(
            f"| {r.case.name} | {r.bounces} | {m['max_abs']:.1e} | {m['mean_abs']:.1e} | {m['p99_abs']:.1e} "
            f"| {m['rmse']:.1e} | {m['flip']:.5f} | {r.over} | {r.jitter_over} | {r.gpu_s * 1e3:.1f} | {r.ref_s:.2f} |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m tests.make_references", description=__doc__.split("\n")[0])
    parser.add_argument("cases", nargs="*", help="case names (default: all)")
    parser.add_argument("--frames", type=int, default=5, help="timed GPU frames per case (median)")
    parser.add_argument("--no-write", action="store_true", help="measure and print only; keep the stored images")
    args = parser.parse_args(argv)

    known = {c.name: c for c in CASES}
    unknown = [n for n in args.cases if n not in known]
    if unknown:
        parser.error(f"unknown case(s) {', '.join(unknown)}; known: {', '.join(known)}")
    cases = [known[n] for n in args.cases] if args.cases else list(CASES)

    from raytracer.core.image_io import write_image
    from raytracer.gl import open_context
    from raytracer.tools.compare import P99_BOUND, image_metrics, pixel_error

    REFERENCES.mkdir(exist_ok=True)
    ctx = open_context()
    from OpenGL import GL  # after the context: raytracer.gl.platform has chosen EGL by then

    renderer_name = GL.glGetString(GL.GL_RENDERER).decode()
    rows = []
    try:
        for case in cases:
            ref, ref_s = time_reference(case)
            ref32 = ref.astype(np.float32)
            if not args.no_write:
                write_image(case.npy, ref32)
                write_image(case.png, ref)
            gpu, gpu_s = time_gpu(case, args.frames)
            m = image_metrics(gpu, ref32)
            over = int((pixel_error(gpu, ref32) > P99_BOUND).sum())
            jitter_over = int((pixel_error(jittered_reference(case), ref) > P99_BOUND).sum())
            rows.append(Row(case, case.load().render.max_bounces, m, over, jitter_over, gpu_s, ref_s))
            print(f"{case.name}: p99 {m['p99_abs']:.2e} mean {m['mean_abs']:.2e} flip {m['flip']:.5f}", file=sys.stderr)
    finally:
        ctx.close()
    s = rows[0].case.load().render
    print(
        f"{s.width}x{s.height} pixels; GPU ({renderer_name}) = median of {args.frames} frames (draw + glFinish), "
        f"reference = one render_reference call.\n"
    )
    print(table(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
