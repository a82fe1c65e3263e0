"""Where a background-only environment map's frame time goes on the default scene (issue 28's 1.1x target).

    python -m tests.env_cost [--frames 12] [--classes]

One process compiles the plain gradient's program and the map's (`bench_env.background_cases`, the
shipped map with light = false), the map's also in variants that change one thing each, and times
their frames interleaved (gpu/timer.time_interleaved: draw + glFinish, after warm-up). The rows:

- `default sky (follow_lights)`: the default scene as it is, its gradient with a glow around each light;
- `map`: the shader as shipped (rotation, atan/acos to uv, four texelFetch, bilinear);
- `map, gradient's prune weight`: uPruneWeight as the gradient's (the sun's 5e4 bounds every branch);
- `map clipped to 1`: the map's texels clipped to [0, 1], so its prune weight is the gradient's too;
- `constant`: environment() returns a constant (no uv, no fetch): what HAS_ENV_MAP costs besides the lookup;
- `no trigonometry`: uv = d.xy / 2 + 1/2 in place of atan/acos (four fetches kept);
- `one texelFetch`: the nearest texel in place of the bilinear four;
- `constant, gradient's weight`: the constant sky with the gradient's prune weight, so that against
  `constant` it prices the deeper tree the sun's prune weight asks for, traced with a free sky.

Each row is given against the plain gradient and the default sky as a ratio of medians, and against the
default sky frame by frame (gpu/timer.paired_ratio: the median and quartiles of the per-frame ratios, which a
slow phase of the machine does not move). `--classes` then times the first three rows again tile class by
tile class (GpuRenderer.tile_draws: each class's program on its own rectangles), to show where the map's
time goes.

The variants swap one line of shaders/lib/environment.glsl in memory (no file is written); their images
are wrong on purpose and only their times are read. docs/performance.md, "The environment map", quotes
a run.
"""

from __future__ import annotations

import argparse
import pathlib
import sys
from dataclasses import replace
from functools import partial
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

LOOKUP = "return rvec3(gEnvRot[0].z * envBilinear(envUv(vec3(d))));"
VARIANTS = {
    "constant": "return rvec3(gEnvRot[0].z * vec3(0.5, 0.6, 0.7));",
    "no trigonometry": "return rvec3(gEnvRot[0].z * envBilinear(vec2(d.x, d.y) * 0.5 + 0.5));",
    "one texelFetch": "return rvec3(gEnvRot[0].z * texelFetch(uEnvMap, int(envUv(vec3(d)).y * float(gEnvSize[0].y))"
    " * gEnvSize[0].x + int(envUv(vec3(d)).x * float(gEnvSize[0].x))).rgb);",
}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m tests.env_cost", description=__doc__.split("\n")[0])
    p.add_argument("--frames", type=int, default=12)
    p.add_argument("--classes", action="store_true", help="also time each tile class of the first three rows")
    args = p.parse_args(argv)

    import raytracer  # noqa: F401  (PyOpenGL's platform first)
    from raytracer.core.environment import EnvironmentMap
    from raytracer.core.fly_camera import FlyCamera
    from raytracer.core.pruning import prune_weight
    from raytracer.gl import open_context
    from raytracer.gpu import tracer_program
    from raytracer.gpu.objects import RenderTarget
    from raytracer.gpu.renderer import GpuRenderer
    from raytracer.gpu.timer import paired_ratio, time_interleaved
    from raytracer.resources import SHADER_DIR
    from raytracer.tools.bench_env import background_cases

    env_glsl = (SHADER_DIR / "lib" / "environment.glsl").resolve()
    shipped = env_glsl.read_text(encoding="utf-8")
    if LOOKUP not in shipped:
        print(
            f"error: {env_glsl}: the lookup line this tool swaps has changed; update tests/env_cost.py", file=sys.stderr
        )
        return 2
    sources = {"": shipped} | {name: shipped.replace(LOOKUP, line) for name, line in VARIANTS.items()}
    current = [""]
    read_text = pathlib.Path.read_text

    def patched(self, *a, **kw):  # the variant's environment.glsl, for programs compiled while it is current
        return sources[current[0]] if self.resolve() == env_glsl else read_text(self, *a, **kw)

    pathlib.Path.read_text = patched

    ctx = open_context()
    cases = dict(background_cases())
    plain, mapped = cases["plain gradient"], cases["map, light = false"]
    env = mapped.sky.environment
    clipped = replace(
        mapped, sky=replace(mapped.sky, image=None, environment=EnvironmentMap(np.clip(env.texels, 0, 1)))
    )
    gradient_weight = prune_weight(plain, True)
    rows = [  # (label, scene, variant, forced prune weight)
        ("plain gradient", plain, "", None),
        ("default sky (follow_lights)", cases["default sky (follow_lights)"], "", None),
        ("map", mapped, "", None),
        ("map, gradient's prune weight", mapped, "", gradient_weight),
        ("map clipped to 1", clipped, "", None),
        *((name, mapped, name, None) for name in VARIANTS),
        ("constant, gradient's weight", mapped, "constant", gradient_weight),  # the tree's cost, free sky
    ]
    w, h = plain.render.width, plain.render.height
    camera, lights = FlyCamera.from_scene(plain.camera), plain.lights_at(0.0)
    shipped_weight, renderers, draws = tracer_program.prune_weight, [], []
    try:
        for _, scene, variant, weight in rows:
            current[0] = variant
            if weight is not None:
                tracer_program.prune_weight = lambda s, prune, w=weight: w
            renderer, target = GpuRenderer(scene), RenderTarget(w, h)
            renderer.prepare(camera, w, h)  # every tile program compiled now, under this variant
            tracer_program.prune_weight = shipped_weight
            renderers.append((renderer, target))

            def draw(renderer=renderer, target=target, variant=variant):
                current[0] = variant
                renderer.draw(camera, lights, target)

            draws.append(draw)
        print(
            f"map {env.width} x {env.height}, largest texel {env.max_value():g}; prune weight: gradient "
            f"{gradient_weight:.3g}, map {prune_weight(mapped, True):.3g}; {w} x {h}, {args.frames} frames each",
            file=sys.stderr,
        )
        series = time_interleaved(draws, args.frames)
        if args.classes:  # rows 0-2 (plain, default, map) class by class, interleaved again
            by_class = [(rows[k][0], program, rects) for k in range(3) for program, rects in
                        renderers[k][0].tile_draws(camera, w, h)]  # fmt: skip
            class_draws = [
                partial(program.draw, camera, lights, renderers[0][1], None, rects) for _, program, rects in by_class
            ]
            class_ms = [float(np.median(ms)) for ms in time_interleaved(class_draws, args.frames)]
    finally:
        pathlib.Path.read_text = read_text
        for renderer, target in renderers:
            target.delete()
            renderer.delete()
        ctx.close()
    plain_ms, default_ms = float(np.median(series[0])), float(np.median(series[1]))
    print(f"{'':30s} {'median':>8s}     {'/ plain':>7s}  {'/ default sky':>13s}  frame by frame (quartiles)")
    for (label, *_), ms in zip(rows, series, strict=True):
        med, q25, q75 = paired_ratio(ms, series[1])
        print(
            f"{label:30s} {np.median(ms):8.1f} ms  {np.median(ms) / plain_ms:7.3f}  {np.median(ms) / default_ms:13.3f}"
            f"  {med:.3f} ({q25:.3f}-{q75:.3f})"
        )
    if args.classes:
        print("\ntile classes (one program each), median ms; area: the class's share of the screen")
        for (label, program, rects), ms in zip(by_class, class_ms, strict=True):
            area = sum(rw * rh for _, _, rw, rh in rects) / (w * h)
            c = program.config
            what = "glass" if c.shades_glass else "sky only" if c.primary_spheres == c.primary_planes == 0 else "opaque"
            print(f"  {label:28s} area {area:5.3f}  {what:8s} {ms:7.2f} ms")
    return 0


if __name__ == "__main__":
    sys.exit(main())
