"""Mitsuba 3 as a yardstick for triangle meshes (issue #24): the time of one 1-spp direct-lighting frame.

    python -m raytracer.tools.bench_mitsuba [--teapot-n 48 | --model FILE] [--frames 10] [--width 1200 --height 800]

Renders a triangle mesh (vertex and face arrays) over a ground plane under one point light with Mitsuba's
`llvm_ad_rgb` variant (CPU, Dr.Jit's LLVM backend), the `direct` integrator with emitter_samples=1 and
bsdf_samples=0 (one shadow ray per hit, no BSDF sampling), 1 sample per pixel, and a perspective camera
matching ours (docs/model.md, "Camera and primary rays": vertical fov, forward from yaw and pitch, up
from world +Y).  Reports the median of N timed frames after warm-up frames (the first compiles the
kernel); each frame is mi.render + dr.eval + dr.sync_thread, so the time is the finished image.

Needs `pip install mitsuba==3.9.* drjit` and an LLVM library (Debian: apt-get install libllvm19;
DRJIT_LIBLLVM_PATH names it if Dr.Jit does not find it).  GL-free; only this benchmark imports it.
Mitsuba's point light falls off as 1/r^2 and ours does not: the images differ, the work per pixel is
the same (a camera ray, a shadow ray).
"""

from __future__ import annotations

import argparse
import glob
import json
import os
import re
import statistics
import sys
import time

import numpy as np

from ..core.scene import Camera, Mesh


def _find_llvm() -> None:
    """Point Dr.Jit at the newest system libLLVM (e.g. Debian's libllvm19) unless DRJIT_LIBLLVM_PATH is set."""
    if "DRJIT_LIBLLVM_PATH" in os.environ:
        return
    found = glob.glob("/usr/lib/*/libLLVM*.so*") + glob.glob("/usr/lib/llvm-*/lib/libLLVM*.so*")
    versions = {f: tuple(int(x) for x in re.findall(r"\d+", os.path.basename(f))[:1]) for f in found}
    if found:
        os.environ["DRJIT_LIBLLVM_PATH"] = max(found, key=lambda f: (versions[f], f))


def camera_frame(camera: Camera) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(origin, target, up) for look_at: forward f from yaw and pitch (model.md), up = r x f."""
    from ..reference.camera import camera_basis

    f, _, u = camera_basis(camera)
    origin = np.array(camera.position)
    return origin, origin + f, u


def build_scene(mi, vertices: np.ndarray, faces: np.ndarray, camera: Camera, width: int, height: int, light):
    """The Mitsuba scene: the mesh (world-space arrays), a 200 x 200 ground square at y = 0, one light."""
    import drjit as dr

    mesh = mi.Mesh("mesh", len(vertices), len(faces), has_vertex_normals=False, has_vertex_texcoords=False)
    params = mi.traverse(mesh)
    params["vertex_positions"] = dr.ravel(mi.Point3f(*np.asarray(vertices, dtype=np.float32).T))
    params["faces"] = dr.ravel(mi.Vector3u(*np.asarray(faces, dtype=np.uint32).T))
    params.update()
    origin, target, up = camera_frame(camera)
    T = mi.ScalarTransform4f
    return mi.load_dict(
        {
            "type": "scene",
            "integrator": {"type": "direct", "emitter_samples": 1, "bsdf_samples": 0},
            "sensor": {
                "type": "perspective",
                "fov_axis": "y",
                "fov": camera.fov,
                "to_world": T().look_at(origin=origin.tolist(), target=target.tolist(), up=up.tolist()),
                "film": {"type": "hdrfilm", "width": width, "height": height, "rfilter": {"type": "box"}},
                "sampler": {"type": "independent", "sample_count": 1},
            },
            "light": {"type": "point", "position": list(light), "intensity": {"type": "rgb", "value": [30.0] * 3}},
            "mesh": mesh,
            "ground": {
                "type": "rectangle",
                "to_world": T().rotate([1.0, 0.0, 0.0], -90.0).scale(100.0),  # the xy square turned into y = 0
                "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": [0.8, 0.8, 0.8]}},
            },
        }
    )


def time_frames(mi, scene, frames: int, warmup: int) -> list[float]:
    """Seconds per frame (render + eval + sync) for `frames` frames after `warmup` untimed ones."""
    import drjit as dr

    out = []
    for k in range(warmup + frames):
        t = time.perf_counter()
        image = mi.render(scene, spp=1, seed=0)
        dr.eval(image)
        dr.sync_thread()
        if k >= warmup:
            out.append(time.perf_counter() - t)
    return out


def main(argv: list[str] | None = None) -> int:
    prog, doc = "python -m raytracer.tools.bench_mitsuba", __doc__.splitlines()[0]
    parser = argparse.ArgumentParser(prog=prog, description=doc)
    parser.add_argument("--model", help="a model file (OBJ, PLY, STL, glTF) instead of the teapot")
    parser.add_argument("--teapot-n", type=int, default=48, help="teapot cells per patch side (48: ~147k triangles)")
    parser.add_argument("--frames", type=int, default=10)
    parser.add_argument("--warmup", type=int, default=2)
    parser.add_argument("--width", type=int, default=1200)
    parser.add_argument("--height", type=int, default=800)
    parser.add_argument("--save", help="write the last frame here (.exr), to look at")
    args = parser.parse_args(argv)

    _find_llvm()
    import mitsuba as mi

    mi.set_variant("llvm_ad_rgb")
    if args.model:
        mesh = Mesh(file=args.model)
    else:
        from .models import teapot

        # placed as in scenes/meshes.toml: Newell's z up turned to our y up, half size
        mesh = Mesh.from_arrays(*teapot(args.teapot_n), scale=0.5, rotation=(-90.0, 0.0, 0.0))
    camera = Camera(position=(0.0, 1.6, 6.0), yaw=-90.0, pitch=-8.0, fov=60.0)  # scenes/default.toml's
    scene = build_scene(
        mi, mesh.world_vertices(), mesh.world_faces(), camera, args.width, args.height, light=(4.0, 5.0, 3.0)
    )
    times = time_frames(mi, scene, args.frames, args.warmup)
    if args.save:
        mi.util.write_bitmap(args.save, mi.render(scene, spp=1, seed=0))
    report = {
        "triangles": len(mesh.geometry.faces),
        "size": [args.width, args.height],
        "variant": "llvm_ad_rgb",
        "median_ms": round(1000 * statistics.median(times), 2),
        "min_ms": round(1000 * min(times), 2),
        "frames": args.frames,
        "warmup": args.warmup,
        "load_average": os.getloadavg(),
        "cpus": os.cpu_count(),
        "mitsuba": mi.__version__,
    }
    print(json.dumps(report))
    return 0


if __name__ == "__main__":
    sys.exit(main())
