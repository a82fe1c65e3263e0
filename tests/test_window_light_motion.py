"""Issue 22: while the lights orbit, every frame the window shows is an image of one state.

`python main.py` at its default start (default scene, 1200x800, the lights orbiting) runs under a
private Xvfb with --log-state; the window's own pixels are grabbed with xwd while it runs.  Each
grab must equal, in every 16x16 tile, the headless render of one logged frame: traced at that
frame's render_size with its camera and light time, scaled to the window as the window scales
(video.scale_as_shown, GL_LINEAR) and encoded to sRGB, within one level of 255 (the window encodes
on the GPU in float32, the truth in float64).  The same check on --light-motion bands, where rows of
several light states are on screen at once, must find grabs that match no single state.
"""

from __future__ import annotations

import io
import shutil
import subprocess
import time

import numpy as np
import pytest
from PIL import Image

from raytracer.image_io import to_srgb8
from raytracer.resources import DEFAULT_SCENE
from raytracer.video import scale_as_shown
from tests.test_window_e2e import Session

pytestmark = [pytest.mark.window, pytest.mark.slow]
TILE = 16
GRABS = 6


def grab(s: Session) -> tuple[np.ndarray, int, int]:
    """The window's pixels now, with the last frame logged before and after the grab."""
    before = s.last()["frame"]
    xwd = subprocess.run(
        ["xwd", "-silent", "-id", s.window, "-display", s.display], capture_output=True, check=True, timeout=30
    ).stdout
    as_png = subprocess.run(["convert", "xwd:-", "png:-"], input=xwd, capture_output=True, check=True, timeout=30)
    image = np.asarray(Image.open(io.BytesIO(as_png.stdout)).convert("RGB"))
    after = s.wait_state(lambda st: True, "a frame after the grab", s.last()["frame"])["frame"]
    return image, before, after


def fly(display: str, folder, extra: list[str]) -> tuple[list[np.ndarray], list[tuple[int, int]], list[dict]]:
    s = Session(display, folder, ["--no-reload", *extra])
    grabs, spans = [], []
    try:
        s.wait_state(lambda st: st["frame"] > 30, "the first frames (compiling, warming up)")
        s.xdotool("windowfocus", "--sync", s.window)
        for _ in range(GRABS):
            time.sleep(0.3)
            image, before, after = grab(s)
            grabs.append(image)
            spans.append((before, after))
        s.key("Escape")
        time.sleep(0.3)
        s.key("Escape")
        assert s.proc.wait(60) == 0, s.stderr()
        s.read()
    finally:
        s.close()
    return grabs, spans, s.states


def truth(renderer, scene, state: dict) -> np.ndarray:
    """The headless render of one logged state, as the window shows it (8-bit sRGB at the window's size)."""
    from raytracer.camera import FlyCamera

    camera = FlyCamera.from_scene(scene.camera)
    camera.position = np.array(state["position"], dtype=np.float64)
    camera.yaw, camera.pitch = state["yaw"], state["pitch"]
    width, height = state["render_size"]
    image = renderer.render(camera, scene.lights_at(state["light_time"]), width, height)
    if [width, height] != state["size"]:
        image = scale_as_shown(image, tuple(state["size"]))
    return to_srgb8(image)


def tiles_off(window: np.ndarray, offline: np.ndarray) -> int:
    """How many 16x16 tiles differ by more than one level somewhere."""
    diff = np.abs(window.astype(int) - offline.astype(int)).max(axis=2) > 1
    h, w = diff.shape
    padded = np.zeros((-(-h // TILE) * TILE, -(-w // TILE) * TILE), bool)
    padded[:h, :w] = diff
    return int(padded.reshape(padded.shape[0] // TILE, TILE, -1, TILE).any(axis=(1, 3)).sum())


def matches(renderer, scene, grabs, spans, states) -> list[tuple[dict | None, int]]:
    """Per grab: the logged state it equals (None: none) and the fewest tiles off over the candidates,
    the frames that can have been on screen while it was taken."""
    by_frame = {st["frame"]: st for st in states}
    out = []
    for image, (before, after) in zip(grabs, spans, strict=True):
        candidates = [by_frame[f] for f in range(before - 1, after + 2) if f in by_frame]
        assert all(st["size"] == [image.shape[1], image.shape[0]] for st in candidates), "the grab is the framebuffer"
        scored = [(tiles_off(image, truth(renderer, scene, st)), st) for st in candidates]
        fewest, best = min(scored, key=lambda x: x[0])
        out.append((best if fewest == 0 else None, fewest))
    return out


@pytest.fixture
def default_scene_renderer(gl):
    from raytracer.renderer import GpuRenderer
    from raytracer.scene_loader import load_scene

    scene = load_scene(DEFAULT_SCENE)
    renderer = GpuRenderer(scene)
    yield renderer, scene
    renderer.delete()


def test_every_grab_while_the_lights_orbit_is_one_state(display, tmp_path, default_scene_renderer):
    if not (shutil.which("xwd") and shutil.which("convert")):
        pytest.fail("xwd and ImageMagick's convert are needed (apt-get install x11-apps imagemagick)")
    renderer, scene = default_scene_renderer
    grabs, spans, states = fly(display, tmp_path, [])
    found = matches(renderer, scene, grabs, spans, states)
    assert all(state is not None for state, _ in found), [n for _, n in found]
    shown = [state for state, _ in found]
    assert len({st["light_time"] for st in shown}) == GRABS, "the lights moved between the grabs"
    assert not any(st["paused"] or st["held"] for st in shown)
    assert any(st["render_size"] != st["size"] for st in shown), "the lights' frames were traced reduced"


def test_the_same_check_finds_the_mixed_frames_of_the_bands_mode(display, tmp_path, default_scene_renderer):
    """--light-motion bands with a 2 ms budget: 12 phases, each frame a twelfth of the rows newer."""
    renderer, scene = default_scene_renderer
    grabs, spans, states = fly(display, tmp_path, ["--light-motion", "bands", "--motion-frame-ms", "2"])
    found = matches(renderer, scene, grabs, spans, states)
    assert sum(state is None for state, _ in found) >= GRABS - 1, [n for _, n in found]
