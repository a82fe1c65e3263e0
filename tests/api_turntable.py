"""What raytracer.Renderer costs: a 36-frame turntable at 320x200 against 36 bare draws (issue 12).

    python -m tests.api_turntable [--rounds 7] [--json PATH]

Per round, interleaved so the machine's slow phases hit every variant alike (docs/performance.md):
  renderer   `with raytracer.Renderer(scene, 320x200) as r:` 36 x `r.render(camera=...)`, the context
             creation, the compile and every read-back included;
  draws      36 draws of an already compiled program into one target, each finished (glFinish), no
             read-back: the floor;
  one-shot   36 x `raytracer.render(...)`, a context and a compile per frame (every 3rd round only).
Prints the medians over the rounds, their ratio renderer/draws (the issue bounds it by 1.5) and the
median of each round's own ratio (the two ran back to back, so a slow phase of the machine cancels).
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time

import raytracer
from raytracer.core.scene import Camera
from raytracer.resources import DEFAULT_SCENE

FRAMES, WIDTH, HEIGHT = 36, 320, 200


def turntable(scene: raytracer.Scene) -> list[Camera]:
    """FRAMES cameras on a circle around the origin at the scene camera's height and distance, facing in."""
    x, y, z = scene.camera.position
    radius = math.hypot(x, z)
    cams = []
    for i in range(FRAMES):
        a = 2.0 * math.pi * i / FRAMES
        position = (radius * math.sin(a), y, radius * math.cos(a))
        yaw = math.degrees(math.atan2(-position[2], -position[0]))  # forward = (cos yaw, 0, sin yaw) toward 0
        cams.append(Camera(position=position, yaw=yaw, pitch=scene.camera.pitch, fov=scene.camera.fov))
    return cams


def time_renderer(scene, cams) -> float:
    t = time.perf_counter()
    with raytracer.Renderer(scene, width=WIDTH, height=HEIGHT) as r:
        for c in cams:
            r.render(camera=c)
    return time.perf_counter() - t


def time_one_shot(scene, cams) -> float:
    t = time.perf_counter()
    for c in cams:
        raytracer.render(scene, width=WIDTH, height=HEIGHT, camera=c)
    return time.perf_counter() - t


def time_draws(scene, cams) -> float:
    from OpenGL import GL

    from raytracer.core.fly_camera import FlyCamera
    from raytracer.gl import open_context
    from raytracer.gpu.objects import RenderTarget
    from raytracer.gpu.renderer import GpuRenderer

    sized = scene.with_overrides(WIDTH, HEIGHT)
    lights = sized.lights_at(0.0)
    flys = [FlyCamera.from_scene(c) for c in cams]
    with open_context():
        gpu = GpuRenderer(sized)
        target = RenderTarget(WIDTH, HEIGHT)
        gpu.draw(flys[0], lights, target)  # warm-up: the first draw of a program costs extra on llvmpipe
        GL.glFinish()
        t = time.perf_counter()
        for cam in flys:
            gpu.draw(cam, lights, target)
            GL.glFinish()
        elapsed = time.perf_counter() - t
        target.delete()
        gpu.delete()
    return elapsed


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m tests.api_turntable", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("--rounds", type=int, default=7)
    p.add_argument("--scene", default=str(DEFAULT_SCENE))
    p.add_argument("--json", metavar="PATH")
    args = p.parse_args(argv)
    scene = raytracer.load_scene(args.scene)
    cams = turntable(scene)
    time_renderer(scene, cams[:2])  # warm the driver and the Python imports once
    times: dict[str, list[float]] = {"renderer": [], "draws": [], "one-shot": []}
    for i in range(args.rounds):
        order = [("renderer", time_renderer), ("draws", time_draws)]
        if i % 3 == 0:
            order.append(("one-shot", time_one_shot))
        for name, fn in order if i % 2 == 0 else order[::-1]:
            times[name].append(fn(scene, cams))
    med = {k: statistics.median(v) for k, v in times.items() if v}
    with raytracer.Renderer(scene, width=8, height=8) as r:
        info = r.info
    result = {
        "frames": FRAMES,
        "width": WIDTH,
        "height": HEIGHT,
        "rounds": args.rounds,
        **{f"{k}_s": round(v, 4) for k, v in med.items()},
        "renderer_over_draws": round(med["renderer"] / med["draws"], 3),
        "renderer_over_draws_per_round": round(
            statistics.median(  # each round's pair ran back to back
                r / d for r, d in zip(times["renderer"], times["draws"], strict=True)
            ),
            3,
        ),
        "one_shot_over_draws": round(med["one-shot"] / med["draws"], 3),
        **info,
    }
    print(json.dumps(result, indent=1))
    if args.json:
        from raytracer.core.image_io import write_atomic

        write_atomic(args.json, (json.dumps(result, indent=1) + "\n").encode(), "--json")
    return 0


if __name__ == "__main__":
    sys.exit(main())
