"""The window's own pixels against headless renders of the states it logged (issue 22).

    python -m tests.window_grabs [--light-motion scaled|bands] [--grabs 12] [--motion-frame-ms MS]

Runs `python main.py --log-state` at its default start (default scene, 1200x800, the lights
orbiting) under a private Xvfb, grabs the window with xwd now and then, and compares each grab in
16x16 tiles with the headless render of every logged frame that can have been on screen during the
grab: traced at the frame's render_size with its camera and light time, scaled to the window as
the window scales (video.scale_as_shown, GL_LINEAR), encoded to 8-bit sRGB.  A tile matches a state
when no pixel differs by more than one level (the window encodes in float32 on the GPU, the truth in
float64).  Prints, per grab, the tiles that match no single state, and for the grabs that are one
state, how far that state's reduced frame is from its full-size render (what the reduced size costs).
Not part of the pytest run: it measures; tests/test_window_light_motion.py asserts.
"""

from __future__ import annotations

import argparse
import io
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from PIL import Image

from raytracer.app.video import scale_as_shown
from raytracer.core.image_io import to_srgb8

TILE = 16


def grab(session) -> tuple[np.ndarray, int, int]:
    """The window's pixels now (tests.test_window_e2e.Session), with the last frame logged before and after."""
    before = session.last()["frame"]
    xwd = subprocess.run(
        ["xwd", "-silent", "-id", session.window, "-display", session.display], capture_output=True, check=True
    ).stdout
    as_png = subprocess.run(["convert", "xwd:-", "png:-"], input=xwd, capture_output=True, check=True, timeout=30)
    image = np.asarray(Image.open(io.BytesIO(as_png.stdout)).convert("RGB"))
    after = session.wait_state(lambda st: True, "a frame after the grab", session.last()["frame"])["frame"]
    return image, before, after


def fly(session, grabs: int, pause: float = 0.3) -> tuple[list[np.ndarray], list[list[dict]]]:
    """`grabs` grabs of a running session, each with the logged states that can have been on screen, then Esc Esc."""
    images, spans = [], []
    session.wait_state(lambda st: st["frame"] > 30, "the first frames (compiling, warming up)")
    session.xdotool("windowfocus", "--sync", session.window)
    for _ in range(grabs):
        time.sleep(pause)
        image, before, after = grab(session)
        images.append(image)
        spans.append((before - 1, after + 1))  # frame `after` + 1 may be swapped but not yet logged
    session.key("Escape")
    time.sleep(0.3)
    session.key("Escape")
    if session.proc.wait(60) != 0:
        raise RuntimeError(session.stderr()[-2000:])
    by_frame = {st["frame"]: st for st in session.read()}
    return images, [[by_frame[f] for f in range(a, b + 1) if f in by_frame] for a, b in spans]


def camera_of(scene, state: dict):
    from raytracer.core.fly_camera import FlyCamera

    camera = FlyCamera.from_scene(scene.camera)
    camera.position = np.array(state["position"], dtype=np.float64)
    camera.yaw, camera.pitch = state["yaw"], state["pitch"]
    return camera


def truth(renderer, scene, state: dict, size: list[int] | None = None) -> np.ndarray:
    """The headless render of one logged state as the window shows it: 8-bit sRGB at the window's size,
    traced at `size` (default: the state's render_size)."""
    width, height = size or state["render_size"]
    image = renderer.render(camera_of(scene, state), scene.lights_at(state["light_time"]), width, height)
    if [width, height] != state["size"]:
        image = scale_as_shown(image, tuple(state["size"]))
    return to_srgb8(image)


def tiles_off(window: np.ndarray, offline: np.ndarray) -> np.ndarray:
    """Per 16x16 tile: does some pixel differ by more than one level?"""
    diff = np.abs(window.astype(int) - offline.astype(int)).max(axis=2) > 1
    h, w = diff.shape
    padded = np.zeros((-(-h // TILE) * TILE, -(-w // TILE) * TILE), bool)
    padded[:h, :w] = diff
    return padded.reshape(padded.shape[0] // TILE, TILE, -1, TILE).any(axis=(1, 3))


def compare(renderer, scene, image: np.ndarray, candidates: list[dict]) -> dict:
    """One grab against its candidate states: the state it equals (None: none), the tiles that match no
    single candidate, the tiles whose truth differs between candidates, the fewest tiles off."""
    if not all(st["size"] == [image.shape[1], image.shape[0]] for st in candidates):
        raise RuntimeError("the grab is not the framebuffer's size")
    truths = [truth(renderer, scene, st) for st in candidates]
    off = [tiles_off(image, t) for t in truths]
    fewest = min(range(len(off)), key=lambda i: int(off[i].sum()))
    moving = np.zeros_like(off[0])
    for t in truths[1:]:
        moving |= tiles_off(truths[0], t)
    return {
        "state": candidates[fewest] if not off[fewest].any() else None,
        "no_single_state": int(np.logical_and.reduce(off).sum()),
        "light_dependent": int(moving.sum()),
        "fewest_off": int(off[fewest].sum()),
        "tiles": int(off[0].size),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--light-motion", choices=("scaled", "bands"), help="passed to main.py (default: its own)")
    parser.add_argument("--motion-frame-ms", type=float, help="passed to main.py")
    parser.add_argument("--grabs", type=int, default=12)
    args = parser.parse_args(argv)
    import raytracer  # noqa: F401  (PyOpenGL's platform before any OpenGL import)
    from raytracer.core.loader import load_scene
    from raytracer.gl import open_context
    from raytracer.gpu.renderer import GpuRenderer
    from raytracer.resources import DEFAULT_SCENE
    from tests.test_window_e2e import Session
    from tests.xvfb import start_xvfb

    extra = ["--no-reload"] + (["--light-motion", args.light_motion] if args.light_motion else [])
    extra += ["--motion-frame-ms", str(args.motion_frame_ms)] if args.motion_frame_ms is not None else []
    server, display = start_xvfb()
    try:
        with tempfile.TemporaryDirectory() as folder:
            session = Session(display, Path(folder), extra)
            try:
                images, candidates = fly(session, args.grabs)
            finally:
                session.close()
    finally:
        server.terminate()
        server.wait(10)
    with open_context():
        scene = load_scene(DEFAULT_SCENE)
        renderer = GpuRenderer(scene)
        totals = {"no_single_state": 0, "light_dependent": 0, "tiles": 0}
        one_state, sizes, loss = 0, [], []
        for n, (image, cands) in enumerate(zip(images, candidates, strict=True), start=1):
            r = compare(renderer, scene, image, cands)
            for key in totals:
                totals[key] += r[key]
            st = r["state"]
            line = f"grab {n}: {r['no_single_state']} of {r['tiles']} tiles match no single state"
            line += f" ({r['light_dependent']} light-dependent), {r['fewest_off']} off the closest one"
            if st is not None:
                one_state += 1
                sizes.append("x".join(map(str, st["render_size"])))
                if st["render_size"] != st["size"]:  # what the reduced size costs against the full-size image
                    full = truth(renderer, scene, st, st["size"]).astype(float)
                    err = np.abs(image.astype(float) - full)
                    off = int(tiles_off(image, full.astype(np.uint8)).sum())
                    loss.append((err.mean(), off))
                    line += f"; one state at {sizes[-1]}: {off} tiles off its full-size render"
                    line += f", mean |diff| {err.mean():.2f}/255"
                else:
                    line += f"; one state at {sizes[-1]} (full size)"
            print(line)
        renderer.delete()
    print(
        f"{one_state} of {len(images)} grabs are one state; {totals['no_single_state']} of "
        f"{totals['light_dependent']} light-dependent tiles ({totals['tiles']} in all) match no single state"
    )
    if loss:
        print(
            f"reduced grabs against the full-size render of their state: {np.mean([o for _, o in loss]):.0f} tiles off "
            f"of {totals['tiles'] // len(images)}, mean |diff| {np.mean([e for e, _ in loss]):.2f}/255"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
