"""The mesh benchmark (`python -m raytracer.bench --suite meshes`, issue #24; docs/performance.md, "Meshes").

Newell's teapot tessellated ever finer (raytracer/tools/models.py: about 64 n^2 triangles), placed as in
scenes/meshes.toml, over a matte plane under one point light, at 1200x800 and max_bounces 0: a primary
ray and one shadow ray per pixel that hits. Each row: our frame time (median, p10, p90 of the timed frames
after warm-up), Mrays/s, the BVH build time, the bytes of the mesh buffer textures, and Mitsuba 3's time
for the same mesh, camera, light and rays (raytracer/tools/bench_mitsuba.py: `direct`, one emitter
sample, no BSDF sample), run in its own interpreter (BENCH_PYTHON, default this one: pip install '.[bench]') when it is
importable there, else reported as unavailable.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from ..core.mesh import MeshGeometry
from ..core.mesh_bvh import build_mesh_bvh
from ..core.scene import Camera, Light, Mesh, Plane, Render, Scene, Sky
from .models import teapot

TEAPOT_N = (4, 12, 40, 48, 125)  # ~1k, 9k, 102k, 147k (the Mitsuba anchor of the issue) and 1M triangles
MITSUBA_PYTHON = os.environ.get("BENCH_PYTHON", sys.executable)  # pip install '.[bench]', or another venv
ROOT = Path(__file__).resolve().parents[2]


def mesh_scene(n: int, width: int = 1200, height: int = 800) -> Scene:
    """The benchmark scene of bench_mitsuba.py in our terms: the same camera, light, teapot and ground."""
    vertices, faces = teapot(n)
    mesh = Mesh.from_arrays(vertices, faces, scale=0.5, rotation=(-90.0, 0.0, 0.0), color=(0.8, 0.8, 0.8))
    return Scene(
        camera=Camera(position=(0.0, 1.6, 6.0), yaw=-90.0, pitch=-8.0, fov=60.0),
        render=Render(width=width, height=height, max_bounces=0, ambient=(0.05, 0.05, 0.05)),
        sky=Sky(),
        planes=(Plane(position=(0.0, 0.0, 0.0), normal=(0.0, 1.0, 0.0), color=(0.8, 0.8, 0.8)),),
        lights=(Light(position=(4.0, 5.0, 3.0), color=(1.0, 1.0, 1.0)),),
        meshes=(mesh,),
        source=f"teapot n={n}",
    )


def mitsuba_row(n: int, frames: int, width: int, height: int) -> dict:
    """bench_mitsuba's JSON for teapot(n), or {"mitsuba": "unavailable: why"}."""
    command = [MITSUBA_PYTHON, "-m", "raytracer.tools.bench_mitsuba", "--teapot-n", str(n), "--frames", str(frames)]
    command += ["--width", str(width), "--height", str(height)]
    try:
        done = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=1200, check=False)
    except (OSError, subprocess.TimeoutExpired) as e:
        return {"mitsuba": f"unavailable: {e}"}
    if done.returncode != 0:
        return {"mitsuba": "unavailable: " + (done.stderr.strip().splitlines() or ["no output"])[-1][:200]}
    return json.loads(done.stdout.strip().splitlines()[-1])


def mesh_rows(
    measure: Callable[[Scene, int], dict],
    frames: int,
    teapot_n: tuple[int, ...] = TEAPOT_N,
    width: int = 1200,
    height: int = 800,
    rounds: int = 3,
) -> list[dict]:
    """One row per teapot; `measure(scene, frames)` is bench.py's timing of one scene (passed in: no cycle).
    Ours and Mitsuba alternate `rounds` times (the machine is shared: A/B interleaved); median_ms and
    mitsuba_ms are the medians of the rounds' medians, ratio the median of the rounds' ratios."""
    rows = []
    for n in teapot_n:
        scene = mesh_scene(n, width, height)
        world_v = scene.meshes[0].world_vertices()
        t0 = time.perf_counter()
        bvh = build_mesh_bvh(world_v, scene.meshes[0].world_faces())
        build_s = time.perf_counter() - t0
        ours, theirs, mi = [], [], {}
        for _ in range(rounds):
            row = measure(scene, frames)
            row.pop("image")
            ours.append(row)
            mi = mitsuba_row(n, max(5, frames // 2), width, height)
            theirs.append(mi.get("median_ms"))
        mid = sorted(ours, key=lambda r: r["median_ms"])[len(ours) // 2]
        ratios = [o["median_ms"] / t for o, t in zip(ours, theirs, strict=True) if t]
        rows.append(
            {
                "triangles": bvh.triangle_count,
                **{k: mid[k] for k in ("width", "height", "median_ms", "p10_ms", "p90_ms", "mrays_per_s", "rays")},
                "rounds_ms": [o["median_ms"] for o in ours],
                "bvh_build_s": round(build_s, 2),
                "bvh_depth": bvh.depth,
                "gpu_bytes": _buffer_bytes(scene),
                "mitsuba_ms": float(np.median(theirs)) if all(theirs) else mi.get("mitsuba", "unavailable"),
                "mitsuba_rounds_ms": theirs,
                "ratio": round(float(np.median(ratios)), 2) if ratios else None,
                "load_average": [round(x, 2) for x in os.getloadavg()],
            }
        )
        print(f"  {bvh.triangle_count} triangles: ours {rows[-1]['rounds_ms']} ms, Mitsuba {theirs}", file=sys.stderr)
    rows.append(textured_row(measure, frames, width, height, rounds))
    return rows


TEXTURED_N = 40  # the textured row's teapot: ~102k triangles, as the third untextured row


def textured_row(measure: Callable[[Scene, int], dict], frames: int, width: int, height: int, rounds: int) -> dict:
    """The same teapot with a 1024^2 label texture and a second material (tools/textured_model.py) against
    itself untextured, interleaved `rounds` times: the frame-time ratio (issue #27: target <= 1.15), the
    texture's load time (decode + the scene's material table) and its GPU bytes."""
    from dataclasses import replace

    from ..core.mesh_world import mesh_world
    from .textured_model import textured_teapot

    plain = mesh_scene(TEXTURED_N, width, height)
    t0 = time.perf_counter()
    geometry = textured_teapot(TEXTURED_N, 1024)  # the texture's sRGB decode and the uv
    decode_s = time.perf_counter() - t0
    textured = replace(plain, meshes=(replace(plain.meshes[0], geometry=geometry),), source="textured teapot")
    mesh_world(textured)  # builds (and caches) the BVH, which is no part of the texture's cost
    t0 = time.perf_counter()
    table = mesh_world(textured).materials  # the material table alone: the geometry comes from the cache
    load_s = decode_s + time.perf_counter() - t0
    plain = replace(plain, meshes=(replace(plain.meshes[0], geometry=MeshGeometry(geometry.vertices, geometry.faces)),))
    a, b = [], []
    for _ in range(rounds):
        for scene, out in ((plain, a), (textured, b)):
            row = measure(scene, frames)
            row.pop("image")
            out.append(row["median_ms"])
    ratios = [y / x for x, y in zip(a, b, strict=True)]
    return {
        "textured": True,
        "triangles": len(geometry.faces),
        "width": width,
        "height": height,
        "median_ms": float(np.median(b)),
        "untextured_ms": float(np.median(a)),
        "rounds_ms": b,
        "untextured_rounds_ms": a,
        "ratio_textured": round(float(np.median(ratios)), 3),
        "texture_load_s": round(load_s, 3),
        "texture_gpu_bytes": int(table.texture_bytes) if table is not None else 0,
        "gpu_bytes": _buffer_bytes(textured) + (int(table.texture_bytes) if table is not None else 0),
        "load_average": [round(x, 2) for x in os.getloadavg()],
    }


def _buffer_bytes(scene: Scene) -> int:
    from ..core.mesh_world import mesh_world
    from ..gpu.mesh_upload import mesh_texels

    return sum(int(t.nbytes) for t in mesh_texels(mesh_world(scene)).values())
