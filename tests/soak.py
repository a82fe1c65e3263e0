"""Long runs: memory (RSS and live GL objects) stays flat and frames do not slow down.

    python -m tests.soak --frames 10000              # headless, one GpuRenderer and RenderTarget reused
    python -m tests.soak --window-seconds 120        # `python main.py` under a private Xvfb

Not part of the default pytest run (tests/test_soak_short.py runs a 300-frame version).

Headless: frames are drawn the way the window draws them (`GpuRenderer.draw` into one reused
`RenderTarget`; the camera sways and the lights orbit with a period of 100 frames, so every tenth
of the run sees the same), each finished with glFinish so its time is real; every
`--resize-every` frames the target is recreated at another size and back, as a window resize
does, and one `GpuRenderer.render` makes and deletes a target of its own. Sampled at intervals: RSS
(VmRSS of /proc/self/status), live GL objects counted two ways (glGen*/glCreate* minus
glDelete* calls, and the driver's own glIs* answers over the ids handed out), and whether the
image is finite; between blocks of frames, how much CPU other processes took (/proc/stat).

Window: Xvfb -displayfd, then this module as a child (`--window-child`) running raytracer.cli.main
exactly as main.py does, with the same GL call counters, a frame counter (wrapped
glfw.swap_buffers) and CPU figures written to a file every second; the parent samples the child's
VmRSS from /proc/PID/status and quits with Esc Esc through xdotool.  At exit the child reports
what is still alive after Application.close (should be nothing).

Exit status 1 when RSS grows more than --max-rss-growth-mib, live GL objects grow, the fast end
of the frame times (see FAST_QUANTILE) in the last tenth of the run is more than --max-slowdown
times that of the first tenth, a frame is not finite, or the window does not quit cleanly.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import statistics
import subprocess
import sys
import threading
import time
from array import array
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import raytracer  # noqa: E402,F401  (PyOpenGL's EGL platform before any OpenGL import)
from tests.xvfb import start_xvfb, xdotool  # noqa: E402

# The slowdown check compares the fast end of the frame times, not the median: on a shared VM
# the median moves with other processes and with how quickly idle vCPUs wake up (llvmpipe's
# threads hand every frame over), by up to 1.8x either way with the renderer unchanged; a
# renderer that really degrades (more work per frame) moves the fast end as well.
FAST_QUANTILE = 0.02
KINDS = ("texture", "framebuffer", "buffer", "vertex_array", "program", "shader")
_GEN = {
    "glGenTextures": "texture",
    "glGenFramebuffers": "framebuffer",
    "glGenBuffers": "buffer",
    "glGenVertexArrays": "vertex_array",
}
_DELETE = {
    "glDeleteTextures": "texture",
    "glDeleteFramebuffers": "framebuffer",
    "glDeleteBuffers": "buffer",
    "glDeleteVertexArrays": "vertex_array",
}
_IS = {
    "texture": "glIsTexture",
    "framebuffer": "glIsFramebuffer",
    "buffer": "glIsBuffer",
    "vertex_array": "glIsVertexArray",
    "program": "glIsProgram",
    "shader": "glIsShader",
}


def _quantile(values, q: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(q * len(ordered)))]


def machine_busy_s() -> float:
    """CPU seconds all processes have spent busy since boot (/proc/stat), summed over cores."""
    with open("/proc/stat") as f:
        fields = [int(x) for x in f.readline().split()[1:]]
    idle = fields[3] + (fields[4] if len(fields) > 4 else 0)  # idle + iowait
    return (sum(fields[:8]) - idle) / os.sysconf("SC_CLK_TCK")


def process_cpu_s(pid: int | str = "self") -> float:
    """CPU seconds (user + system, all threads) of one process, 0 if it is gone."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            fields = f.read().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    except (OSError, IndexError, ValueError):
        return 0.0


def rss_kib(pid: int | str = "self") -> int:
    """Resident set size in KiB from /proc/PID/status (0 if the process is gone)."""
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1])
    except OSError:
        pass
    return 0


class GLCounter:
    """Counts GL objects made and deleted by wrapping OpenGL.GL's glGen*/glCreate*/glDelete* in place.

    The raytracer calls these through the module (`GL.glGenTextures`), so wrapping the module
    attributes sees every call; install() before the first GpuRenderer is made.
    """

    def __init__(self) -> None:
        self.made = dict.fromkeys(KINDS, 0)
        self.deleted = dict.fromkeys(KINDS, 0)
        self.max_id = dict.fromkeys(KINDS, 0)
        self._originals: dict[str, object] = {}

    def live(self) -> dict[str, int]:
        return {k: self.made[k] - self.deleted[k] for k in KINDS}

    def _note_ids(self, kind: str, ids) -> None:
        try:
            values = [int(ids)]
        except TypeError:
            values = [int(i) for i in ids]
        self.max_id[kind] = max(self.max_id[kind], *values)

    def install(self) -> GLCounter:
        from OpenGL import GL

        def wrap(name, fn):
            self._originals[name] = getattr(GL, name)
            setattr(GL, name, fn)

        for name, kind in _GEN.items():
            orig = getattr(GL, name)

            def gen(n, *args, _orig=orig, _kind=kind):
                ids = _orig(n, *args)
                self.made[_kind] += int(n)
                self._note_ids(_kind, ids)
                return ids

            wrap(name, gen)
        for name, kind in _DELETE.items():
            orig = getattr(GL, name)

            def delete(n, ids, _orig=orig, _kind=kind):
                self.deleted[_kind] += int(n)
                return _orig(n, ids)

            wrap(name, delete)
        for create, delete_name, kind in (
            ("glCreateProgram", "glDeleteProgram", "program"),
            ("glCreateShader", "glDeleteShader", "shader"),
        ):
            orig_c, orig_d = getattr(GL, create), getattr(GL, delete_name)

            def make(*args, _orig=orig_c, _kind=kind):
                obj = _orig(*args)
                self.made[_kind] += 1
                self._note_ids(_kind, obj)
                return obj

            def drop(obj, _orig=orig_d, _kind=kind):
                self.deleted[_kind] += 1
                return _orig(obj)

            wrap(create, make)
            wrap(delete_name, drop)
        return self

    def uninstall(self) -> None:
        from OpenGL import GL

        for name, fn in self._originals.items():
            setattr(GL, name, fn)
        self._originals.clear()

    def driver_live(self) -> dict[str, int]:
        """The driver's view: how many ids up to the highest handed out it still calls objects."""
        from OpenGL import GL

        out = {}
        for kind, is_name in _IS.items():
            is_fn = getattr(GL, is_name)
            out[kind] = sum(1 for i in range(1, self.max_id[kind] + 17) if is_fn(i))
        return out


@dataclass
class Sample:
    frame: int
    seconds: float
    rss_kib: int
    live: dict[str, int]
    driver_live: dict[str, int] = field(default_factory=dict)


@dataclass
class HeadlessReport:
    frames: int
    width: int
    height: int
    seconds: float
    samples: list[Sample]
    frame_ms: list[float]  # per frame, wall clock; array('d') while running, so the harness does not grow
    blocks: list[tuple[float, float]]  # per `period` frames: (mean ms per frame, other processes' cores)
    nonfinite_frames: int

    def rss_mib(self) -> tuple[float, float, float]:
        """(after warm-up, end, max) in MiB; the first sample is taken after the warm-up frames."""
        values = [s.rss_kib / 1024 for s in self.samples]
        return values[0], values[-1], max(values)

    def tenths(self, q: float = 0.5) -> list[float]:
        """The q-quantile of frame time (ms) in each tenth of the run."""
        return _tenths(self.frame_ms, q)

    def slowdown(self) -> float:
        """Fast-end (FAST_QUANTILE) frame time of the last tenth of the run over the first tenth."""
        t = self.tenths(FAST_QUANTILE)
        return t[-1] / t[0]

    def gl_growth(self) -> dict[str, int]:
        a, b = self.samples[0], self.samples[-1]
        grown = {k: b.live[k] - a.live[k] for k in KINDS if b.live[k] != a.live[k]}
        grown.update(
            {
                f"driver {k}": b.driver_live[k] - a.driver_live[k]
                for k in KINDS
                if b.driver_live.get(k) != a.driver_live.get(k)
            }
        )
        return grown

    def summary(self) -> str:
        start, end, peak = self.rss_mib()
        a, b = self.samples[0], self.samples[-1]
        live = ", ".join(f"{k} {a.live[k]}->{b.live[k]}" for k in KINDS)
        driver = ", ".join(f"{k} {a.driver_live[k]}->{b.driver_live[k]}" for k in KINDS)
        wall, fast = self.tenths(), self.tenths(FAST_QUANTILE)
        busy = [o for _, o in self.blocks] or [0.0]
        return "\n".join(
            [
                f"headless soak: {self.frames} frames at {self.width}x{self.height} in {self.seconds:.1f} s",
                f"  RSS MiB: {start:.1f} after warm-up, {end:.1f} at the end, {peak:.1f} max "
                f"(growth {end - start:+.2f})",
                f"  RSS MiB by sample: {' '.join(f'{x.rss_kib / 1024:.1f}' for x in self.samples)}",
                f"  live GL objects (calls): {live}",
                f"  live GL objects (driver glIs*): {driver}",
                f"  frame time ms, median of each tenth: {' '.join(f'{x:.2f}' for x in wall)} "
                f"(mean {statistics.fmean(self.frame_ms):.3f})",
                f"  frame time ms, {FAST_QUANTILE:.0%} quantile of each tenth: {' '.join(f'{x:.2f}' for x in fast)} "
                f"(last/first {fast[-1] / fast[0]:.3f})",
                f"  other processes' CPU use (cores) while it ran: mean {statistics.fmean(busy):.2f}, "
                f"max {max(busy):.2f}",
                f"  non-finite frames: {self.nonfinite_frames} of {len(self.samples)} checked",
            ]
        )


def _tenths(values: list[float], q: float) -> list[float]:
    n = max(1, len(values) // 10)
    return [_quantile(values[i * n : (i + 1) * n], q) for i in range(min(10, len(values)))]


def soak_headless(
    frames: int,
    width: int = 64,
    height: int = 48,
    scene_path: str | Path | None = None,
    samples: int = 20,
    resize_every: int = 1000,
    warmup: int = 100,
    period: int = 100,
) -> HeadlessReport:
    """Draw `frames` frames with one GpuRenderer; needs a current GL context (see main()).

    The camera sways and the lights orbit with a period of `period` frames, so that every tenth
    of the run (a whole number of periods) costs the same if nothing degrades: what a frame
    costs depends on what it sees.
    """
    import numpy as np
    from OpenGL import GL

    from raytracer.core.fly_camera import FlyCamera
    from raytracer.core.loader import load_scene
    from raytracer.gpu.objects import RenderTarget
    from raytracer.gpu.renderer import GpuRenderer

    scene = load_scene(scene_path or ROOT / "scenes" / "default.toml")
    counter = GLCounter().install()
    renderer = target = None
    try:
        renderer = GpuRenderer(scene)
        camera = FlyCamera.from_scene(scene.camera)
        yaw0, pitch0 = camera.yaw, camera.pitch
        period = max(1, min(period, frames // 10))
        sizes = [(width, height), (width + 16, height + 12)]
        target = RenderTarget(*sizes[0])
        every = max(1, frames // samples)
        report = HeadlessReport(frames, width, height, 0.0, [], array("d", bytes(8 * frames)), [], 0)
        block_ms, block_others = array("d", bytes(8 * (frames // period))), array("d", bytes(8 * (frames // period)))
        block_start = [0.0, 0.0, 0.0]  # wall, machine busy, our CPU

        def block_edge(i: int) -> None:  # between frames, every `period` frames: who else used the CPU
            now, busy, ours = time.perf_counter(), machine_busy_s(), process_cpu_s()
            if i:
                b = i // period - 1
                block_ms[b] = sum(report.frame_ms[i - period : i]) / period
                block_others[b] = max(0.0, (busy - block_start[1]) - (ours - block_start[2])) / (now - block_start[0])
            block_start[:] = [now, busy, ours]

        def sample(frame: int, t0: float) -> None:
            image = target.read()
            report.nonfinite_frames += int(not np.isfinite(image).all())
            report.samples.append(
                Sample(frame, time.perf_counter() - t0, rss_kib(), counter.live(), counter.driver_live())
            )

        def frame(i: int) -> None:
            nonlocal target
            if resize_every and i and i % resize_every == 0:
                # A resize there and back, as Application._target_for does it (the timed frames all
                # stay at the first size: a frame's cost depends on its pixel count), and one
                # GpuRenderer.render, the headless path, with a target of its own.
                for size in (sizes[1], sizes[0]):
                    target.delete()
                    target = RenderTarget(*size)
                    renderer.draw(camera, scene.lights_at(0.0), target)
                image = renderer.render(camera, scene.lights_at(0.0), 16, 12)
                report.nonfinite_frames += int(not np.isfinite(image).all())
            phase = (i % period) / period
            camera.yaw, camera.pitch = (
                yaw0 + 20.0 * math.sin(2 * math.pi * phase),
                pitch0 + 5.0 * math.sin(4 * math.pi * phase),
            )
            renderer.draw(camera, scene.lights_at(12.0 * phase), target)  # lights: one turn at 30 deg/s
            GL.glFinish()

        for i in range(warmup):
            frame(i)
        t0 = time.perf_counter()
        sample(0, t0)
        for i in range(frames):
            if i % period == 0:
                block_edge(i)
            start = time.perf_counter()
            frame(warmup + i)
            report.frame_ms[i] = 1000.0 * (time.perf_counter() - start)
            if (i + 1) % every == 0 or i + 1 == frames:
                sample(i + 1, t0)
        if frames % period == 0:
            block_edge(frames)
        report.seconds = time.perf_counter() - t0
        report.frame_ms = report.frame_ms.tolist()
        report.blocks = list(zip(block_ms.tolist(), block_others.tolist(), strict=True))
        return report
    finally:
        if target is not None:
            target.delete()
        if renderer is not None:
            renderer.delete()
        counter.uninstall()


def headless_failures(report: HeadlessReport, max_rss_growth_mib: float, max_slowdown: float) -> list[str]:
    start, end, _ = report.rss_mib()
    out = []
    if end - start > max_rss_growth_mib:
        out.append(f"RSS grew {end - start:.1f} MiB (limit {max_rss_growth_mib})")
    if report.gl_growth():
        out.append(f"live GL objects grew: {report.gl_growth()}")
    ratio = report.slowdown()
    if ratio > max_slowdown:
        out.append(f"frames slowed down {ratio:.2f}x (limit {max_slowdown})")
    if report.nonfinite_frames:
        out.append(f"{report.nonfinite_frames} frames were not finite")
    return out


# --- window -------------------------------------------------------------------------------------


def _window_child(stats_path: str, cli_args: list[str]) -> int:
    """Run raytracer.cli.main like main.py, with GL counters written to `stats_path` every second."""
    import glfw

    from raytracer import cli
    from raytracer.gl import load_gl

    load_gl()
    counter = GLCounter().install()
    frames = [0]
    swap = glfw.swap_buffers

    def counted_swap(handle) -> None:  # raytracer.window.glfw_window calls glfw.swap_buffers once per frame
        swap(handle)
        frames[0] += 1

    glfw.swap_buffers = counted_swap
    stop = threading.Event()
    t0 = time.monotonic()

    ours = ("self", *os.environ.get("SOAK_OTHER_PIDS", "").split())  # Xvfb and the parent: part of the run

    def write(final: bool = False) -> None:
        line = {
            "t": time.monotonic() - t0,
            "frames": frames[0],
            "live": counter.live(),
            "final": final,
            "busy": machine_busy_s(),
            "ours": sum(process_cpu_s(p) for p in ours),
        }
        with open(stats_path, "a") as f:
            f.write(json.dumps(line) + "\n")

    def loop() -> None:
        while not stop.wait(1.0):
            write()

    thread = threading.Thread(target=loop, daemon=True)
    thread.start()
    try:
        return cli.main(cli_args)
    finally:
        stop.set()
        thread.join()
        write(final=True)  # after Application.close: what is still alive


def soak_window(seconds: float, width: int = 320, height: int = 200, extra: list[str] | None = None) -> dict:
    """Run the window for `seconds` under a private Xvfb; returns the samples and the child's exit."""
    if not (shutil.which("Xvfb") and shutil.which("xdotool")):
        raise SystemExit("the window soak needs Xvfb and xdotool (apt-get install xvfb xdotool)")
    server, display = start_xvfb()
    stats = Path(f"/tmp/raytracer-soak-{os.getpid()}.jsonl")
    stats.unlink(missing_ok=True)
    env = {**os.environ, "DISPLAY": display, "SOAK_OTHER_PIDS": f"{server.pid} {os.getpid()}"}
    cmd = [
        sys.executable,
        "-m",
        "tests.soak",
        "--window-child",
        str(stats),
        "--",
        "--width",
        str(width),
        "--height",
        str(height),
        *(extra or []),
    ]
    child = subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    samples: list[dict] = []
    try:
        end = time.monotonic() + 60
        window = None
        while time.monotonic() < end and window is None and child.poll() is None:
            found = xdotool(display, "search", "--name", "^Raytracer").split()
            window = found[0] if found else None
            time.sleep(0.2)
        if window is None:
            raise RuntimeError(f"no window appeared: {child.stderr.read() if child.poll() is not None else ''}")
        t0 = time.monotonic()
        while (now := time.monotonic() - t0) < seconds and child.poll() is None:
            samples.append({"t": now, "rss_kib": rss_kib(child.pid)})
            time.sleep(1.0)
        xdotool(display, "windowfocus", "--sync", window)
        xdotool(display, "key", "Escape")  # releases the mouse
        time.sleep(0.5)
        xdotool(display, "key", "Escape")  # quits
        rc = child.wait(60)
    finally:
        if child.poll() is None:
            child.kill()
            child.wait()
        server.terminate()
        server.wait(10)
    stderr = child.stderr.read()
    lines = [json.loads(line) for line in stats.read_text().splitlines()] if stats.exists() else []
    stats.unlink(missing_ok=True)
    return {
        "seconds": seconds,
        "width": width,
        "height": height,
        "rc": rc,
        "stderr": stderr,
        "samples": samples,
        "gl": lines,
    }


def window_summary(
    result: dict, max_rss_growth_mib: float, max_slowdown: float, warmup_s: float = 5.0
) -> tuple[str, list[str]]:
    """RSS from the parent's samples, frames and GL objects from the child's, both after `warmup_s`."""
    samples = [s for s in result["samples"] if s["rss_kib"]]
    warm = [s for s in samples if s["t"] >= warmup_s] or samples[-1:]  # the first seconds compile shaders
    rss = [s["rss_kib"] / 1024 for s in warm]
    running = [g for g in result["gl"] if not g["final"]]
    steady = [g for g in running if g["t"] >= warmup_s] or running[-1:]
    final = next((g for g in result["gl"] if g["final"]), {"live": {}, "frames": 0})
    blocks = [
        (
            1000.0 * (b["t"] - a["t"]) / (b["frames"] - a["frames"]),
            max(0.0, (b["busy"] - a["busy"]) - (b["ours"] - a["ours"])) / (b["t"] - a["t"]),
        )
        for a, b in zip(steady, steady[1:], strict=False)
        if b["frames"] > a["frames"]
    ]
    ms = [m for m, _ in blocks]
    tenths, fast = _tenths(ms, 0.5), _tenths(ms, 0.0)  # a second's mean already smooths single frames
    ratio = fast[-1] / fast[0] if ms else float("nan")
    busy = [o for _, o in blocks] or [0.0]
    gl_first, gl_last = (steady[0]["live"], steady[-1]["live"]) if steady else ({}, {})
    text = "\n".join(
        [
            f"window soak: {result['seconds']:.0f} s at {result['width']}x{result['height']} under Xvfb, "
            f"{final['frames']} frames, exit {result['rc']}",
            f"  child RSS MiB (after {warmup_s:.0f} s): start {rss[0]:.1f}, end {rss[-1]:.1f}, max {max(rss):.1f} "
            f"(growth {rss[-1] - rss[0]:+.2f})",
            f"  RSS MiB every 10 s: {' '.join(f'{x:.1f}' for x in rss[::10])}",
            f"  live GL objects at {warmup_s:.0f} s: {gl_first}",
            f"  live GL objects at the end: {gl_last}; after close: {final['live']}",
            f"  frame time ms (per second), median of each tenth: {' '.join(f'{x:.2f}' for x in tenths)}",
            f"  frame time ms (per second), fastest second of each tenth: {' '.join(f'{x:.2f}' for x in fast)} "
            f"(last/first {ratio:.3f})",
            f"  other processes' CPU use (cores) while it ran: mean {statistics.fmean(busy):.2f}, max {max(busy):.2f}",
        ]
    )
    final = final["live"]
    failures = []
    if result["rc"] != 0:
        failures.append(f"the window exited {result['rc']}: {result['stderr'].strip()[-500:]}")
    if "Traceback" in result["stderr"]:
        failures.append("a traceback on stderr")
    if gl_first != gl_last:
        failures.append("live GL objects changed while running")
    if any(final.values()):
        failures.append(f"GL objects left after close: {final}")
    if rss[-1] - rss[0] > max_rss_growth_mib:
        failures.append(f"RSS grew {rss[-1] - rss[0]:.1f} MiB (limit {max_rss_growth_mib})")
    if ratio > max_slowdown:
        failures.append(f"frames slowed down {ratio:.2f}x (limit {max_slowdown})")
    return text, failures


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["--window-child"]:
        rest = argv[2:]
        return _window_child(argv[1], rest[1:] if rest[:1] == ["--"] else rest)
    p = argparse.ArgumentParser(prog="python -m tests.soak", description=__doc__.split("\n\n")[0])
    p.add_argument("--frames", type=int, help="headless: draw this many frames")
    p.add_argument("--window-seconds", type=float, help="window: run main.py under Xvfb this long")
    p.add_argument("--width", type=int)
    p.add_argument("--height", type=int)
    p.add_argument("--scene", help="scene file (default scenes/default.toml)")
    p.add_argument("--samples", type=int, default=20, help="headless: RSS/GL samples over the run")
    p.add_argument("--resize-every", type=int, default=1000, help="headless: recreate the target every N frames")
    p.add_argument("--max-rss-growth-mib", type=float, default=16.0)
    p.add_argument("--max-slowdown", type=float, default=1.25)
    args = p.parse_args(argv)
    if not args.frames and not args.window_seconds:
        p.error("give --frames N and/or --window-seconds S")
    failures: list[str] = []
    if args.frames:
        from raytracer.gl import open_context

        with open_context():
            report = soak_headless(
                args.frames,
                args.width or 64,
                args.height or 48,
                args.scene,
                samples=args.samples,
                resize_every=args.resize_every,
            )
        print(report.summary(), flush=True)
        failures += headless_failures(report, args.max_rss_growth_mib, args.max_slowdown)
    if args.window_seconds:
        extra = ["--scene", args.scene] if args.scene else []
        result = soak_window(args.window_seconds, args.width or 320, args.height or 200, extra)
        text, more = window_summary(result, args.max_rss_growth_mib, args.max_slowdown)
        print(text, flush=True)
        failures += more
    for f in failures:
        print(f"FAIL: {f}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
