"""Where a background-only environment map's frame time goes on the default scene (issue 28's 1.1x target).

    python -m tests.env_cost [--frames 12]

One process compiles the plain gradient's program and the map's (`bench_env.background_cases`, the
shipped map with light = false), the map's also in variants that change one thing each, and times
their frames interleaved (gpu/timer.time_interleaved: draw + glFinish, after warm-up), printing each
median against the plain gradient's:

- `default sky (follow_lights)`: the default scene as it is, its gradient with a glow around each light;
- `map`: the shader as shipped (rotation, atan/acos to uv, four texelFetch, bilinear);
- `map, gradient's prune weight`: uPruneWeight as the gradient's (the sun's 5e4 bounds every branch);
- `map clipped to 1`: the map's texels clipped to [0, 1], so its prune weight is the gradient's too;
- `constant`: environment() returns a constant (no uv, no fetch): what HAS_ENV_MAP costs besides the lookup;
- `no trigonometry`: uv = d.xy / 2 + 1/2 in place of atan/acos (four fetches kept);
- `one texelFetch`: the nearest texel in place of the bilinear four.

The variants swap one line of shaders/lib/environment.glsl in memory (no file is written); their images
are wrong on purpose and only their times are read. docs/performance.md, "The environment map", quotes
a run.
"""

from __future__ import annotations

import argparse
import pathlib
import sys
from dataclasses import replace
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
    args = p.parse_args(argv)

    import raytracer  # noqa: F401  (PyOpenGL's platform first)
    from raytracer.core.environment import EnvironmentMap
    from raytracer.core.fly_camera import FlyCamera
    from raytracer.core.pruning import prune_weight
    from raytracer.gl import open_context
    from raytracer.gpu import tracer_program
    from raytracer.gpu.objects import RenderTarget
    from raytracer.gpu.renderer import GpuRenderer
    from raytracer.gpu.timer import time_interleaved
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
        times = [float(np.median(ms)) for ms in time_interleaved(draws, args.frames)]
    finally:
        pathlib.Path.read_text = read_text
        for renderer, target in renderers:
            target.delete()
            renderer.delete()
        ctx.close()
    for (label, *_), ms in zip(rows, times, strict=True):
        print(f"{label:30s} {ms:8.1f} ms  {ms / times[0]:.3f}x the plain gradient")
    return 0


if __name__ == "__main__":
    sys.exit(main())
