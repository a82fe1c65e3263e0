"""The environment map's benchmark rows (python -m raytracer.bench --suite environment; docs/performance.md).

- background: the default scene with its sky (the light-following gradient), with the plain gradient, and with
  the shipped map as a background only (light = false), timed interleaved frame by frame in one process
  (target: the map at most 1.1x the gradient's frame time), with each case's ratio to the default sky both as
  the ratio of medians and frame by frame (gpu/timer.paired_ratio: median and quartiles);
- lit: scenes/environment.toml (light = true) at 1200 x 800: ms per sample pass of each sampling strategy
  (MIS, the map's sample alone, the cosine sample alone), then at a reduced size the RMSE against a converged
  image (MIS, CONVERGED_SPP samples) after the same wall time for each strategy: importance against cosine
  sampling at equal time, and the ladder of (time, RMSE) that raytracer/tools/report.py can draw.
"""

from __future__ import annotations

import sys
import time
from dataclasses import replace
from functools import partial

import numpy as np

from ..core.environment import STRATEGY_COSINE, STRATEGY_MAP, STRATEGY_MIS
from ..core.loader import load_scene
from ..core.scene import Scene
from ..resources import DEFAULT_SCENE, SCENE_DIR
from . import bench_scenes as bs

STRATEGIES = {"mis": STRATEGY_MIS, "importance": STRATEGY_MAP, "cosine": STRATEGY_COSINE}  # ShaderConfig.env_strategy
CONVERGED_SPP = 512
SUN_PIXEL = 8.0  # converged radiance above this: a pixel that sees the sun disc
LADDER = (1, 2, 4, 8, 16, 32, 64)


def environment_scene() -> Scene:
    return replace(load_scene(SCENE_DIR / "environment.toml"), source="environment")


def background_cases() -> list[tuple[str, Scene]]:
    d = load_scene(DEFAULT_SCENE)
    plain = replace(d, sky=replace(d.sky, follow_lights=False))
    env_sky = replace(environment_scene().sky, light=False)
    mapped = replace(d, sky=env_sky)
    return [("default sky (follow_lights)", d), ("plain gradient", plain), ("map, light = false", mapped)]


def background_rows(frames: int) -> list[dict]:
    from ..core.fly_camera import FlyCamera
    from ..gpu.objects import RenderTarget
    from ..gpu.renderer import GpuRenderer
    from ..gpu.timer import paired_ratio, time_interleaved

    cases = background_cases()
    scene0 = cases[0][1]
    w, h = scene0.render.width, scene0.render.height
    camera, lights = FlyCamera.from_scene(scene0.camera), scene0.lights_at(0.0)
    renderers = [GpuRenderer(s) for _, s in cases]
    targets = [RenderTarget(w, h) for _ in cases]
    try:
        for r in renderers:
            r.prepare(camera, w, h)
        draws = [partial(r.draw, camera, lights, t) for r, t in zip(renderers, targets, strict=True)]
        series = time_interleaved(draws, frames)
    finally:
        for r, t in zip(renderers, targets, strict=True):
            t.delete()
            r.delete()
    rows = []
    for (label, _), ms in zip(cases, series, strict=True):
        med = float(np.median(ms))
        paired = paired_ratio(ms, series[0])  # frame by frame against the default sky: drift cancels
        rows.append({"case": label, "width": w, "height": h, "median_ms": round(med, 3),
                     "vs_default": round(med / float(np.median(series[0])), 3),
                     "vs_plain": round(med / float(np.median(series[1])), 3),
                     "vs_default_paired": [round(x, 3) for x in paired]})  # fmt: skip
        print(f"  {label}: {med:.1f} ms ({paired[0]:.3f}x the default sky frame by frame, "
              f"quartiles {paired[1]:.3f}-{paired[2]:.3f})", file=sys.stderr)  # fmt: skip
    return rows


def _accumulate(program, camera, lights, target, first: int, count: int, seed: int = 0) -> None:
    from ..core.schedule import Sampling

    for k in range(first, first + count):
        program.draw(camera, lights, target, Sampling(index=k, seed=seed, jitter=True))


def lit_rows(frames: int, width: int = 300, height: int = 200, budget_s: float | None = None) -> list[dict]:
    """Per strategy: ms per pass at 1200 x 800, then the RMSE ladder against the converged image at width x height."""
    from OpenGL import GL

    from ..core.fly_camera import FlyCamera
    from ..gpu.objects import FullscreenQuad, RenderTarget
    from ..gpu.shader_source import ShaderConfig
    from ..gpu.timer import time_interleaved
    from ..gpu.tracer_program import TracerProgram

    full = environment_scene()
    quad = FullscreenQuad()
    rows: list[dict] = []
    try:
        camera, lights = FlyCamera.from_scene(full.camera), full.lights_at(0.0)
        big = bs.with_size(full, 1200, 800)
        programs = {n: TracerProgram(big, replace(ShaderConfig.for_scene(big), env_strategy=s), quad)
                    for n, s in STRATEGIES.items()}  # fmt: skip
        targets = {n: RenderTarget(1200, 800) for n in STRATEGIES}
        try:
            draws = [partial(programs[n].draw, camera, lights, targets[n]) for n in STRATEGIES]
            timed = time_interleaved(draws, frames)
            pass_ms = {n: float(np.median(ms)) for n, ms in zip(STRATEGIES, timed, strict=True)}
        finally:
            for n in STRATEGIES:
                targets[n].delete()
                programs[n].delete()
        print("  lit 1200x800 ms per pass: " + ", ".join(f"{n} {v:.1f}" for n, v in pass_ms.items()), file=sys.stderr)
        small = bs.with_size(full, width, height)
        programs = {n: TracerProgram(small, replace(ShaderConfig.for_scene(small), env_strategy=s), quad)
                    for n, s in STRATEGIES.items()}  # fmt: skip
        try:
            ref_target = RenderTarget(width, height)
            t0 = time.perf_counter()
            _accumulate(programs["mis"], camera, lights, ref_target, 0, CONVERGED_SPP, seed=12345)
            GL.glFinish()
            converged = ref_target.read().astype(np.float64)
            ref_target.delete()
            print(f"  converged image: {CONVERGED_SPP} spp in {time.perf_counter() - t0:.0f} s", file=sys.stderr)
            # the pixels that see the sun (directly or in the mirror) are left out of the RMSE: their error is the
            # pixel jitter's over a disc smaller than a texel, the same for every strategy
            mask = converged.max(axis=2) < SUN_PIXEL
            for n, program in programs.items():
                target = RenderTarget(width, height)
                _accumulate(program, camera, lights, target, 0, 2)  # llvmpipe compiles the blended draw once
                GL.glFinish()
                done, spent = 0, 0.0
                ladder = []
                t_eq = rows[0]["ladder"][-1]["seconds"] if rows else None  # MIS's (first) time: interpolate to it
                # the generator asks between rungs of this strategy, so the closure reads this iteration's values
                for spp in _rungs(lambda: t_eq is not None and spent < t_eq):  # noqa: B023
                    t = time.perf_counter()
                    _accumulate(program, camera, lights, target, done, spp - done)
                    GL.glFinish()
                    spent += time.perf_counter() - t
                    done = spp
                    err = (target.read().astype(np.float64) - converged)[mask]
                    rmse = float(np.sqrt(np.mean(err**2)))
                    ladder.append({"spp": spp, "seconds": round(spent, 3), "rmse": rmse})
                target.delete()
                rows.append({"strategy": n, "ms_per_pass_1200x800": round(pass_ms[n], 2),
                             "ladder": ladder, "width": width, "height": height})  # fmt: skip
                print(f"  {n}: " + ", ".join(f"{p['spp']} spp {p['seconds']:.2f} s rmse {p['rmse']:.4g}"
                                           for p in ladder), file=sys.stderr)  # fmt: skip
        finally:
            for p in programs.values():
                p.delete()
    finally:
        quad.delete()
    _equal_time(rows)
    return rows


def _rungs(short_of_time):
    """LADDER's sample counts, then doubling while `short_of_time()` (at most 16 times LADDER's last): a faster
    strategy's ladder reaches MIS's time, so its RMSE there is interpolated, not its last rung's."""
    yield from LADDER
    spp = LADDER[-1]
    while short_of_time() and spp < 16 * LADDER[-1]:
        spp *= 2
        yield spp


def _equal_time(rows: list[dict]) -> None:
    """Each row gains rmse_at_equal_time: its RMSE interpolated (log-log) at the time of MIS's last rung."""
    mis = next(r for r in rows if r["strategy"] == "mis")
    t_eq = mis["ladder"][-1]["seconds"]
    for r in rows:
        ts = np.log([p["seconds"] for p in r["ladder"]])
        es = np.log([p["rmse"] for p in r["ladder"]])
        r["equal_time_s"] = round(t_eq, 3)
        r["rmse_at_equal_time"] = float(np.exp(np.interp(np.log(t_eq), ts, es)))


def environment_rows(frames: int) -> list[dict]:
    rows = [{"part": "background", **r} for r in background_rows(frames)]
    rows += [{"part": "lit", **r} for r in lit_rows(max(3, frames // 4))]
    keys = list(dict.fromkeys(k for r in rows for k in r))
    return [{k: r.get(k, "") for k in keys} for r in rows]  # one table: every row has every column
