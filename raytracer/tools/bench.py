"""Benchmark: GPU frame times of fixed scenes, rendered headless (docs/performance.md).

    python -m raytracer.bench [--json PATH]                     the default set
    python -m raytracer.bench --scene S [--width W --height H] --json PATH
    python -m raytracer.bench --suite specialisation [--json PATH]
    python -m raytracer.bench --suite crossover [--json PATH]   arrays against the BVH
    python -m raytracer.bench --suite profile [--json PATH]     the default scene stage by stage
    python -m raytracer.bench --suite probes [--json PATH]      each stage against its probe shader
    python -m raytracer.bench --suite meshes [--json PATH]      teapots of 1k..1M triangles, beside Mitsuba 3
    python -m raytracer.bench --suite environment [--json PATH] the HDR sky: background cost, IBL at equal time

Each row: median, p10 and p90 of the frame time over >= 20 frames after warm-up. On Mesa's
llvmpipe a GL_TIME_ELAPSED query does not cover the rasteriser threads, so the frame time is the
wall time of draw + glFinish (the query's own median is kept as gpu_query_ms).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import dataclass
from functools import partial

import numpy as np

from ..core.image_io import check_output_path, write_atomic
from ..core.scene import Scene
from ..errors import GLEnvironmentError, UserError, report
from ..gl import GL_FIELDS, add_gl_flags
from . import bench_scenes as bs


@dataclass(frozen=True)
class Case:
    scene: Scene
    label: str


def default_cases() -> list[Case]:
    d, f = bs.default_scene(), bs.full_featured()
    cases = [Case(d, "default")]
    cases += [Case(bs.with_size(f, w, h), "full-featured") for w, h in ((600, 400), (1200, 800), (2400, 1600))]
    cases += [Case(bs.with_size(f, 600, 400, mb), f"full-featured mb{mb}") for mb in (1, 2, 5, 10)]
    cases += [Case(bs.with_size(bs.sphere_grid(n), 600, 400), f"{n} spheres") for n in (1, 8, 64, 512, 4096)]
    from .bench_env import environment_scene

    cases.append(Case(bs.with_size(environment_scene(), 1200, 800), "environment IBL (one sample pass)"))
    return cases


def measure(case: Case, frames: int = 20, warmup: int = 3, general: bool = False, prune: bool = True) -> dict:
    from ..core.fly_camera import FlyCamera
    from ..gpu.objects import RenderTarget
    from ..gpu.renderer import GpuRenderer
    from ..gpu.timer import time_frames

    scene = case.scene
    w, h = scene.render.width, scene.render.height
    renderer = GpuRenderer(scene, general=general, prune=prune)
    target = RenderTarget(w, h)
    camera = FlyCamera.from_scene(scene.camera)
    lights = scene.lights_at(0.0)
    try:
        renderer.prepare(camera, w, h)  # the screen tiles' programs: no timed frame compiles
        timing = time_frames(lambda: renderer.draw(camera, lights, target), frames=frames, warmup=warmup)
        rgba = target.read(channels=4)
    finally:
        target.delete()
        renderer.delete()
    rays = float(rgba[..., 3].astype(np.float64).sum())
    median = float(np.median(timing.wall_ms))
    return {
        "scene": case.label,
        "width": w,
        "height": h,
        "max_bounces": scene.render.max_bounces,
        "spp": 1,
        "spheres": len(scene.spheres),
        "median_ms": round(median, 3),
        "p10_ms": round(float(np.percentile(timing.wall_ms, 10)), 3),
        "p90_ms": round(float(np.percentile(timing.wall_ms, 90)), 3),
        "mrays_per_s": round(rays / (median * 1e-3) / 1e6, 2),
        "rays": int(rays),
        "gpu_query_ms": round(timing.median_ms, 3),
        "general": general,
        "prune": prune,
        "image": rgba[..., :3],
    }


def specialisation_rows(frames: int) -> list[dict]:
    """Each reduced scene rendered by the general and the specialised shader: time and image difference."""
    rows = []
    for kind in bs.REDUCED_KINDS:
        case = Case(bs.with_size(bs.reduced(kind), 600, 400), kind)
        general = measure(case, frames, general=True)
        special = measure(case, frames)
        diff = float(np.abs(general.pop("image") - special.pop("image")).max())
        speedup = round(general["median_ms"] / special["median_ms"], 2)
        rows.append({**special, "general_median_ms": general["median_ms"], "speedup": speedup, "max_abs_diff": diff})
    return rows


CROSSOVER_COUNTS = (8, 10, 12, 14, 16, 24, 32, 64)


def crossover_rows(frames: int) -> list[dict]:
    """The sphere grid at 600x400 with every sphere tested (arrays) and through the BVH, the two
    interleaved frame by frame: the measurement behind shader_source.BVH_MIN_SPHERES."""
    from dataclasses import replace

    from ..core.fly_camera import FlyCamera
    from ..gpu.objects import FullscreenQuad, RenderTarget
    from ..gpu.renderer import TracerProgram
    from ..gpu.shader_source import ShaderConfig
    from ..gpu.timer import time_interleaved

    rows, quad = [], FullscreenQuad()
    try:
        for n in CROSSOVER_COUNTS:
            scene = bs.with_size(bs.sphere_grid(n), 600, 400)
            camera, lights = FlyCamera.from_scene(scene.camera), scene.lights_at(0.0)
            tracers = [TracerProgram(scene, replace(ShaderConfig.for_scene(scene), bvh=b), quad) for b in (False, True)]
            targets = [RenderTarget(600, 400) for _ in tracers]
            try:
                draws = [partial(t.draw, camera, lights, g) for t, g in zip(tracers, targets, strict=True)]
                arrays, bvh = (round(float(np.median(ms)), 3) for ms in time_interleaved(draws, frames))
            finally:
                for t, g in zip(tracers, targets, strict=True):
                    g.delete()
                    t.delete()
            rows.append(
                {"spheres": n, "arrays_ms": arrays, "bvh_ms": bvh, "faster": "bvh" if bvh < arrays else "arrays"}
            )
            print(f"  {n} spheres: arrays {arrays:.1f} ms, BVH {bvh:.1f} ms", file=sys.stderr)
    finally:
        quad.delete()
    return rows


def probe_rows(frames: int) -> list[dict]:
    """Each profile stage (and the full-featured scene) timed against its probe shader, interleaved
    frame by frame in this process; ratio = tracer / probe."""
    from ..core.fly_camera import FlyCamera
    from ..gpu.renderer import GpuRenderer, RenderTarget
    from ..gpu.timer import time_interleaved
    from .stage_probes import ProbeProgram

    rows = []
    for label, scene, probe in bs.probe_stages():
        w, h = scene.render.width, scene.render.height
        camera, lights = FlyCamera.from_scene(scene.camera), scene.lights_at(0.0)
        renderer = GpuRenderer(scene)
        program = ProbeProgram(probe, scene, renderer.quad)
        ours, bare = RenderTarget(w, h), RenderTarget(w, h)
        try:
            renderer.prepare(camera, w, h)
            probe_ms, ours_ms = time_interleaved(
                [partial(program.draw, camera, lights, bare), partial(renderer.draw, camera, lights, ours)], frames
            )
            rays = [float(t.read(channels=4)[..., 3].astype(np.float64).sum()) for t in (bare, ours)]
        finally:
            for target in (ours, bare):
                target.delete()
            program.delete()
            renderer.delete()
        p, o = float(np.median(probe_ms)), float(np.median(ours_ms))
        rows.append(
            {
                "stage": label,
                "probe": probe,
                "width": w,
                "height": h,
                "probe_ms": round(p, 3),
                "ours_ms": round(o, 3),
                "ratio": round(o / p, 2),
                "probe_rays": int(rays[0]),
                "rays": int(rays[1]),
            }
        )
        print(f"  {label}: probe {probe} {p:.1f} ms, ours {o:.1f} ms, ratio {o / p:.2f}", file=sys.stderr)
    return rows


def print_table(rows: list[dict], out=sys.stdout) -> None:
    cols = [k for k in rows[0] if k != "image" and k not in GL_FIELDS]  # the context's fields: one line above
    print("| " + " | ".join(cols) + " |", file=out)
    print("|" + "---|" * len(cols), file=out)
    for r in rows:
        print("| " + " | ".join(f"{r[c]:.3g}" if isinstance(r[c], float) else str(r[c]) for c in cols) + " |", file=out)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m raytracer.bench", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("--scene", help="benchmark this scene file instead of the default set")
    p.add_argument("--width", type=int)
    p.add_argument("--height", type=int)
    p.add_argument("--frames", type=int, default=20, help="timed frames per row (>= 20 recommended)")
    p.add_argument(
        "--suite",
        choices=("default", "specialisation", "crossover", "profile", "probes", "meshes", "environment"),
        default="default",
    )
    p.add_argument("--json", metavar="PATH", help="write the rows as a JSON list")
    add_gl_flags(p)
    args = p.parse_args(argv)
    if args.scene and args.suite != "default":
        p.error(f"--scene benchmarks one scene; it cannot be combined with --suite {args.suite}")
    if args.frames < 1:
        p.error(f"--frames: at least 1 timed frame per row, got {args.frames}")
    try:
        if args.json:  # fail before the minutes of measuring, not after
            check_output_path(args.json, "--json", suffixes=(".json",), kind="JSON")
        from ..gl import open_context

        with open_context(args.gl_backend, args.gpu) as ctx:
            gl = ctx.info()  # every row records the context it was measured on (docs/gpu.md)
            print(f"OpenGL: {gl['backend']}, {gl['gl_renderer']}, {gl['gl_version']}", file=sys.stderr)
            if warning := ctx.software_warning():
                print(warning, file=sys.stderr)
            t0 = time.perf_counter()
            if args.suite == "specialisation":
                rows = specialisation_rows(args.frames)
            elif args.suite == "crossover":
                rows = crossover_rows(args.frames)
            elif args.suite == "probes":
                rows = probe_rows(args.frames)
            elif args.suite == "environment":
                from .bench_env import environment_rows

                rows = environment_rows(args.frames)
            elif args.suite == "meshes":
                from .bench_meshes import mesh_rows

                rows = mesh_rows(
                    lambda scene, n: measure(Case(scene, scene.source), n),
                    args.frames,
                    width=args.width or 1200,
                    height=args.height or 800,
                )
            else:
                if args.scene:
                    from ..core.loader import load_scene

                    scene = load_scene(args.scene).with_overrides(args.width, args.height)
                    cases = [Case(scene, args.scene)]
                elif args.suite == "profile":
                    cases = [Case(scene, label) for label, scene in bs.profile_stages()]
                else:
                    cases = default_cases()
                rows = []
                for case in cases:
                    row = measure(case, args.frames)
                    row.pop("image")
                    rows.append(row)
                    print(f"  {case.label} {row['width']}x{row['height']}: {row['median_ms']:.1f} ms", file=sys.stderr)
            rows = [{**row, **gl} for row in rows]
            print_table(rows)
            print(f"total {time.perf_counter() - t0:.0f} s", file=sys.stderr)
        if args.json:
            write_atomic(args.json, (json.dumps(rows, indent=1) + "\n").encode(), "--json")
    except (UserError, GLEnvironmentError) as e:
        return report(e)
    return 0


if __name__ == "__main__":
    sys.exit(main())
