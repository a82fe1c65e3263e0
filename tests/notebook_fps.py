"""The notebook viewer's frames per second at 800x500 (docs/performance.md, "The notebook viewer"):

    python -m tests.notebook_fps            # the kernel alone (synthetic events), then JupyterLab + chromium
    python -m tests.notebook_fps --kernel   # the kernel alone

"drag": the pointer drags across the canvas the whole time (frames at the governor's reduced size, JPEG);
"still": the view refines sample by sample at full size (PNG).  The kernel-alone numbers are get_frame()
calls per second (render, the GPU's 8-bit pass, the read-back; no encoding, no browser); the browser's are
jupyter_rfb's get_stats() (frames the browser confirmed per second).  Never asserted anywhere: the
machine's load decides them, so the load is printed beside them.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
WIDTH, HEIGHT = 800, 500
SECONDS = 6.0


def _load() -> str:
    return Path("/proc/loadavg").read_text().split(" ", 3)[:3].__str__()


def kernel_alone() -> dict:
    from raytracer.notebook import Viewer

    v = Viewer(ROOT / "scenes" / "default.toml", width=WIDTH, height=HEIGHT, controls=False)
    v.handle_event({"type": "resize", "width": WIDTH, "height": HEIGHT, "pwidth": WIDTH, "pheight": HEIGHT, "ratio": 1})
    out = {}
    try:
        for _ in range(3):
            v.get_frame()  # compile and warm up
        v.handle_event({"type": "pointer_down", "x": 100, "y": 100, "button": 1, "buttons": (1,), "modifiers": ()})
        times, sizes, x, start = [], [], 100.0, time.perf_counter()
        while time.perf_counter() - start < SECONDS:
            x = 100.0 + (x - 95.0) % 400.0
            v.handle_event({"type": "pointer_move", "x": x, "y": 100, "button": 0, "buttons": (1,), "modifiers": ()})
            t = time.perf_counter()
            frame = v.get_frame()
            times.append(time.perf_counter() - t)
            sizes.append(frame.shape[1::-1])
        v.handle_event({"type": "pointer_up", "x": x, "y": 100, "button": 1, "buttons": (), "modifiers": ()})
        out["drag"] = {
            "fps": len(times) / (time.perf_counter() - start),
            "median_ms": 1000 * statistics.median(times),
            "size": statistics.mode(sizes),
        }
        v.get_frame()
        times, start = [], time.perf_counter()
        while time.perf_counter() - start < SECONDS and not v.progressive.converged:
            t = time.perf_counter()
            v.get_frame()
            times.append(time.perf_counter() - t)
        out["still"] = {
            "fps": len(times) / (time.perf_counter() - start),
            "median_ms": 1000 * statistics.median(times),
            "samples": v.progressive.samples,
        }
    finally:
        v.close()
    return out


def conversion(repeats: int = 30) -> dict:
    """The 8-bit frame two ways, interleaved in one process: the float32 read-back plus NumPy's sRGB
    (core.image_io.to_srgb8), and the GPU's pass (gpu/srgb8.py); median ms of `repeats` each."""
    import raytracer
    from raytracer.core.fly_camera import FlyCamera
    from raytracer.core.image_io import to_srgb8
    from raytracer.gpu.presenter import Presenter
    from raytracer.gpu.srgb8 import Srgb8Pass

    scene = raytracer.load_scene(ROOT / "scenes" / "default.toml")
    with raytracer.Renderer(scene, width=WIDTH, height=HEIGHT) as r:
        gpu = r.frame_renderer()
        target = gpu.new_target(WIDTH, HEIGHT)
        gpu.draw(FlyCamera.from_scene(scene.camera), scene.lights_at(0.0), target)
        encoder = Srgb8Pass(Presenter(gpu.quad))
        cpu, gpu_ms = [], []
        for _ in range(repeats):
            t = time.perf_counter()
            a = to_srgb8(target.read())
            cpu.append(time.perf_counter() - t)
            t = time.perf_counter()
            b = encoder.encode(target)
            gpu_ms.append(time.perf_counter() - t)
        assert abs(a.astype(int) - b.astype(int)).max() <= 1
        encoder.delete()
        encoder.presenter.delete()
        target.delete()
    return {"numpy_ms": 1000 * statistics.median(cpu), "gpu_pass_ms": 1000 * statistics.median(gpu_ms)}


STATS = (
    "import json as _j; print(_j.dumps({**v.get_stats(), 'samples': v.progressive.samples, "
    "'reduced': v.progressive.reduced_size, 'size': list(v.size)}))"
)


def in_browser() -> dict:
    from tests.test_notebook_browser import RUN_IN_KERNEL, _state, _wait, viewer_page

    def stats(page) -> dict:
        return json.loads(page.evaluate(RUN_IN_KERNEL, STATS).strip().splitlines()[-1])

    out = {}
    with tempfile.TemporaryDirectory() as tmp, viewer_page(Path(tmp), WIDTH, HEIGHT, max_samples=4096) as (page, img):
        _wait(page, lambda s: s["frames"] > 0, "a frame")
        box = img.bounding_box()
        x0, y = box["x"] + 100, box["y"] + box["height"] / 2
        page.mouse.move(x0, y)
        page.mouse.down()
        page.evaluate(RUN_IN_KERNEL, "v.reset_stats()")
        start = time.perf_counter()
        i = 0
        while time.perf_counter() - start < SECONDS:
            i += 1
            page.mouse.move(x0 + (i * 7) % 500, y)
            time.sleep(0.02)
        s = stats(page)
        page.mouse.up()
        out["drag"] = {
            "fps": s["fps"],
            "roundtrip_ms": 1000 * s["roundtrip"],
            "img_encoding_ms": 1000 * s["img_encoding"],
            "reduced": s["reduced"],
            "size": s["size"],
        }
        _wait(page, lambda st: st["quality"] == 100, "still")
        page.evaluate(RUN_IN_KERNEL, "v.reset_stats()")
        time.sleep(SECONDS)
        s = stats(page)
        out["still"] = {
            "fps": s["fps"],
            "roundtrip_ms": 1000 * s["roundtrip"],
            "img_encoding_ms": 1000 * s["img_encoding"],
            "samples": s["samples"],
        }
        _state(page)
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--kernel", action="store_true", help="the kernel alone (no JupyterLab, no browser)")
    args = parser.parse_args(argv)
    print(f"load before: {_load()}")
    print("8-bit conversion at 800x500:", json.dumps(conversion()))
    print("kernel alone:", json.dumps(kernel_alone()))
    if not args.kernel:
        print("JupyterLab + chromium:", json.dumps(in_browser()))
    print(f"load after: {_load()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
