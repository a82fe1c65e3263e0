"""Issue 22: while the lights orbit, every frame the window shows is an image of one state.

`python main.py` at its default start (default scene, 1200x800, the lights orbiting) runs under a
private Xvfb with --log-state; the window's own pixels are grabbed with xwd while it runs.  Each
grab must equal, in every 16x16 tile, the headless render of one logged frame that can have been on
screen then: traced at that frame's render_size with its camera and light time, scaled to the window
as the window scales, within one level of 255 (tests/window_grabs.py).  The same check on
--light-motion bands, where rows of several light states are on screen at once, must find grabs
that match no single state.
"""

from __future__ import annotations

import json
import shutil

import pytest

from raytracer.resources import DEFAULT_SCENE
from tests.test_window_e2e import Session, headless
from tests.window_grabs import compare, fly

# soak: the longest module of the suite (about 50 s: a 1200x800 window and a full-size render per candidate
# state), and timing-sensitive (the governor must trace reduced frames, the lights must move between grabs);
# CI runs it in its soak step, alone (-m soak), not beside the parallel suite
pytestmark = [pytest.mark.window, pytest.mark.slow, pytest.mark.soak]
GRABS = 6


@pytest.fixture
def default_scene_renderer(gl):
    from raytracer.core.loader import load_scene
    from raytracer.gpu.renderer import GpuRenderer

    if not (shutil.which("xwd") and shutil.which("convert")):
        pytest.fail("xwd and ImageMagick's convert are needed (apt-get install x11-apps imagemagick)")
    scene = load_scene(DEFAULT_SCENE)
    renderer = GpuRenderer(scene)
    yield renderer, scene
    renderer.delete()


def grabs_of(display, folder, renderer, scene, extra: list[str]) -> tuple[list[dict], list[dict]]:
    """Per grab, what window_grabs.compare finds; and every logged state."""
    session = Session(display, folder, ["--no-reload", *extra])
    try:
        images, candidates = fly(session, GRABS)
    finally:
        session.close()
    found = [compare(renderer, scene, image, cands) for image, cands in zip(images, candidates, strict=True)]
    return found, session.states


def test_every_grab_while_the_lights_orbit_is_one_state(display, tmp_path, default_scene_renderer):
    found, states = grabs_of(display, tmp_path, *default_scene_renderer, ["--record", "flight.jsonl"])
    assert all(r["state"] is not None for r in found), [(r["fewest_off"], r["no_single_state"]) for r in found]
    shown = [r["state"] for r in found]
    assert len({st["light_time"] for st in shown}) == GRABS, "the lights moved between the grabs"
    assert not any(st["paused"] or st["held"] for st in shown)
    assert any(st["render_size"] != st["size"] for st in shown), "the lights' frames were traced reduced"
    # the recording replays to the same states traced at the same sizes (so the same images, test_window_e2e)
    r = headless(
        "--replay", "flight.jsonl", "--output-dir", "frames", "--every", "1000000", "--log-state", cwd=tmp_path
    )
    assert r.returncode == 0, r.stderr
    replayed = [json.loads(line) for line in r.stdout.splitlines()]
    keys = ("frame", "dt", "size", "render_size", "light_time", "position", "yaw", "pitch", "samples")
    assert [[st[k] for k in keys] for st in replayed] == [[st[k] for k in keys] for st in states]


def test_the_same_check_finds_the_mixed_frames_of_the_bands_mode(display, tmp_path, default_scene_renderer):
    """--light-motion bands with a 2 ms budget: 12 phases, each frame a twelfth of the rows newer."""
    extra = ["--light-motion", "bands", "--motion-frame-ms", "2"]
    found, _ = grabs_of(display, tmp_path, *default_scene_renderer, extra)
    assert sum(r["state"] is None for r in found) >= GRABS - 1, [r["fewest_off"] for r in found]
