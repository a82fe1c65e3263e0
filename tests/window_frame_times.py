"""Frame times of `python main.py` in a window, as a person flies: still, then W held, then still.

    python -m tests.window_frame_times [--scene S] [--light-motion M] [--hold-seconds 4] [--still-seconds 4]
                                       [--json PATH]

Runs the program under a private Xvfb with --log-state, holds W through xdotool, quits with Esc Esc,
and prints the median, p90 and max of the logged frame times (`dt`) while the key was held (reduced
resolution, docs/performance.md "Targets") and while the camera stood still (the lights orbiting:
reduced resolution too, or bands with --light-motion bands), with the sizes the frames were traced at.
Not part of the pytest run: it measures, it does not assert.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

import numpy as np

from raytracer.core.image_io import write_atomic
from tests.xvfb import start_xvfb, xdotool

ROOT = Path(__file__).resolve().parent.parent


def _wait_for_window(display: str, proc: subprocess.Popen, timeout: float = 60.0) -> str:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        ids = xdotool(display, "search", "--name", "^Raytracer").split()
        if ids:
            return ids[0]
        if proc.poll() is not None:
            raise RuntimeError(f"the program exited ({proc.returncode}) before its window appeared")
        time.sleep(0.1)
    raise RuntimeError("no window appeared")


def fly(scene: str | None, hold: float, still: float, light_motion: str | None = None) -> list[dict]:
    server, display = start_xvfb()
    args = [sys.executable, str(ROOT / "main.py"), "--log-state"] + (["--scene", scene] if scene else [])
    args += ["--light-motion", light_motion] if light_motion else []
    with tempfile.TemporaryFile("w+") as log:
        proc = subprocess.Popen(
            args, stdout=log, stderr=subprocess.DEVNULL, env={**os.environ, "DISPLAY": display}, cwd=ROOT
        )
        try:
            window = _wait_for_window(display, proc)
            time.sleep(still)  # warm-up and the first still frames
            xdotool(display, "windowfocus", "--sync", window)
            xdotool(display, "keydown", "w")
            time.sleep(hold)
            xdotool(display, "keyup", "w")
            time.sleep(still)
            xdotool(display, "key", "Escape")
            time.sleep(0.5)
            xdotool(display, "key", "Escape")
            proc.wait(60)
        finally:
            if proc.poll() is None:
                proc.kill()
            server.terminate()
            server.wait(10)
        log.seek(0)
        return [json.loads(line) for line in log if line.strip()]


def stats(states: list[dict]) -> dict:
    if not states:
        return {"frames": 0}
    ms = [1e3 * s["dt"] for s in states]
    sizes = Counter("x".join(map(str, s["render_size"])) for s in states)
    return {
        "frames": len(ms),
        "median_ms": round(float(np.median(ms)), 2),
        "p90_ms": round(float(np.percentile(ms, 90)), 2),
        "max_ms": round(max(ms), 2),
        "render_sizes": dict(sizes.most_common()),  # size traced at -> frames
    }


def summary(label: str, s: dict) -> str:
    if not s["frames"]:
        return f"{label}: no frames"
    sizes = ", ".join(f"{size} x{n}" for size, n in s["render_sizes"].items())
    return (
        f"{label}: {s['frames']} frames, median {s['median_ms']:.1f} ms, p90 {s['p90_ms']:.1f} ms, "
        f"max {s['max_ms']:.1f} ms; traced at {sizes}"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scene", help="scene file (default: the built-in default scene)")
    parser.add_argument("--light-motion", choices=("scaled", "bands"), help="passed to main.py (default: its own)")
    parser.add_argument("--hold-seconds", type=float, default=4.0)
    parser.add_argument("--still-seconds", type=float, default=4.0)
    parser.add_argument("--json", metavar="PATH", help="also write the figures as JSON")
    args = parser.parse_args(argv)
    states = fly(args.scene, args.hold_seconds, args.still_seconds, args.light_motion)
    states = states[5:]  # the first frames compile and warm up
    # The first frame logged with W held is timed over the full-size frame that was being drawn when
    # the key went down, so the moving figures start at the second.
    held = [i for i, s in enumerate(states) if "forward" in s["held"]]
    moving = stats([states[i] for i in held if i - 1 in held])
    still = stats([s for s in states if not s["held"]])
    size = states[-1]["size"] if states else None
    print(f"window {size}, {len(states)} frames logged")
    print(summary("W held (reduced resolution)", moving))
    print(summary("camera still, the lights orbiting", still))
    if args.json:
        mode = args.light_motion or "default"
        figures = {"window": size, "scene": args.scene or "default", "light_motion": mode}
        figures.update(w_held=moving, still=still)
        write_atomic(args.json, (json.dumps(figures, indent=1) + "\n").encode(), "--json")
    return 0


if __name__ == "__main__":
    sys.exit(main())
