"""What the light-following sky costs: the default scene's frame with [sky] follow_lights off and on.

    python -m tests.sky_cost [--rounds 30] [--width 1200 --height 800] [--time 0]

Both programs are compiled in one process and their frames alternate (A B, then B A, ...), each
frame being draw + glFinish like raytracer.bench, after warm-up. Per frame it takes the wall time and
the process's CPU time (llvmpipe's rasteriser threads included), which other processes on shared
cores disturb less; it prints the medians and the median of the per-round ratios on/off.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from dataclasses import replace
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m tests.sky_cost", description=__doc__.split("\n")[0])
    p.add_argument("--rounds", type=int, default=30)
    p.add_argument("--width", type=int, default=1200)
    p.add_argument("--height", type=int, default=800)
    p.add_argument("--time", type=float, default=0.0, help="light time in seconds")
    args = p.parse_args(argv)

    from raytracer.gl import open_context
    from raytracer.tools import bench_scenes as bs

    ctx = open_context()
    from OpenGL import GL

    from raytracer.core.fly_camera import FlyCamera
    from raytracer.gpu.renderer import GpuRenderer, RenderTarget

    scene = bs.with_size(bs.default_scene(), args.width, args.height)
    scenes = {f"follow_lights = {on}": replace(scene, sky=replace(scene.sky, follow_lights=on)) for on in (False, True)}
    renderers = {name: GpuRenderer(s) for name, s in scenes.items()}
    target = RenderTarget(args.width, args.height)
    camera, lights = FlyCamera.from_scene(scene.camera), scene.lights_at(args.time)

    def frame(r: GpuRenderer) -> tuple[float, float]:
        wall, cpu = time.perf_counter(), time.process_time()
        r.draw(camera, lights, target)
        GL.glFinish()
        return (time.perf_counter() - wall) * 1e3, (time.process_time() - cpu) * 1e3

    try:
        for r in renderers.values():
            r.prepare(camera, args.width, args.height)
        names = list(renderers)
        times: dict[str, list[tuple[float, float]]] = {n: [] for n in names}
        for _ in range(3):
            for n in names:
                frame(renderers[n])
        for i in range(args.rounds):
            for n in names if i % 2 == 0 else names[::-1]:
                times[n].append(frame(renderers[n]))
    finally:
        target.delete()
        for r in renderers.values():
            r.delete()
        ctx.close()
    off, on = (times[n] for n in names)
    print(
        f"default scene {args.width}x{args.height}, t = {args.time:g} s, {args.rounds} interleaved rounds "
        f"(draw + glFinish, ms):"
    )
    for k, what in enumerate(("wall", "CPU")):
        medians = "  ".join(f"{n}: {statistics.median(t[k] for t in times[n]):7.1f}" for n in names)
        ratio = statistics.median(b[k] / a[k] for a, b in zip(off, on, strict=True))
        print(f"  {what:4s} {medians}   per-round on/off: median {ratio:.3f} ({(ratio - 1) * 100:+.1f} %)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
