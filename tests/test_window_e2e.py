"""The window as a person uses it, driven end to end with xdotool under a private Xvfb.

One flight (`flight` fixture, one `python main.py` run) presses W/A/S/D/Space/Shift, moves the
mouse, changes speed, pauses the lights, switches views, takes F12 screenshots, resets the
camera, resizes, minimises and restores, goes fullscreen and back, prints the key help and quits
with Esc Esc, with `--log-state` and `--record` on.  The tests then check, from the program's own
output only: each key moved the camera as docs/model.md says (frame by frame, dt and speed from
the log), each screenshot equals the headless render of the state its sidecar names, the
recording replays headless to the same camera states and images, and no pixel was ever NaN/Inf.
A second run, from a copy of the program in tmp_path, edits the scene and a shader under it.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

ROOT = Path(__file__).resolve().parent.parent
pytestmark = [pytest.mark.window, pytest.mark.slow]
SIZE = (320, 200)
SCENE = """\
[camera]
position = [0.0, 1.6, 6.0]
yaw = -90.0
pitch = -8.0
[render]
max_bounces = 3
[[sphere]]
position = [0.0, 1.0, 0.0]
radius = 1.0
color = [0.85, 0.18, 0.15]
[[sphere]]
position = [-2.3, 1.0, 0.4]
radius = 1.0
transparency = 1.0
absorption = [0.6, 0.08, 0.5]
[[sphere]]
position = [2.4, 1.0, -0.6]
radius = 1.0
reflectivity = 0.9
[[plane]]
position = [0.0, 0.0, 0.0]
checker_color = [0.18, 0.18, 0.2]
[[light]]
position = [4.0, 5.0, 3.0]
orbit_speed = 30.0
radius = 0.3
"""
MOVES = {"forward": "w", "left": "a", "back": "s", "right": "d", "up": "space", "down": "shift"}


class Session:
    """`python main.py ... --log-state` in the window, its stdout and stderr in files."""

    def __init__(self, display: str, folder: Path, args: list[str], main: Path = ROOT / "main.py") -> None:
        self.display, self.folder = display, folder
        self.out_path, self.err_path = folder / "stdout.jsonl", folder / "stderr.txt"
        self.states: list[dict] = []
        self._offset = 0
        self.started = time.monotonic()
        with open(self.out_path, "w") as out, open(self.err_path, "w") as err:
            self.proc = subprocess.Popen(
                [sys.executable, str(main), "--log-state", *args],
                cwd=folder,
                stdout=out,
                stderr=err,
                env={**os.environ, "DISPLAY": display},
            )
        self.window = self.wait(lambda: self.xdotool("search", "--name", "^Raytracer").split(), "the window")[0]

    def xdotool(self, *args: str) -> str:
        env = {**os.environ, "DISPLAY": self.display}
        return subprocess.run(["xdotool", *args], env=env, capture_output=True, text=True, timeout=30).stdout.strip()

    def key(self, *names: str) -> None:
        self.xdotool("key", *names)

    def title(self) -> str:
        return self.xdotool("getwindowname", self.window)

    def stderr(self) -> str:
        return self.err_path.read_text()

    def read(self) -> list[dict]:
        with open(self.out_path) as f:
            f.seek(self._offset)
            chunk = f.read()
        complete = chunk[: chunk.rfind("\n") + 1]
        self._offset += len(complete)
        self.states += [json.loads(line) for line in complete.splitlines()]
        return self.states

    def wait(self, predicate, what: str, timeout: float = 30.0):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            value = predicate()
            if value:
                return value
            if self.proc.poll() is not None:
                pytest.fail(f"the app exited ({self.proc.returncode}) waiting for {what}: {self.stderr()[-2000:]}")
            time.sleep(0.05)
        pytest.fail(f"timed out waiting for {what}")

    def wait_state(self, predicate, what: str, after: int = -1, timeout: float = 30.0) -> dict:
        """The first logged frame after frame `after` that satisfies `predicate`."""

        def find():
            return next((s for s in self.read() if s["frame"] > after and predicate(s)), None)

        return self.wait(find, what, timeout)

    def last(self) -> dict:
        return self.read()[-1]

    def close(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()


def headless(*args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k != "DISPLAY"}
    return subprocess.run(
        [sys.executable, str(ROOT / "main.py"), *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=120
    )


def replayed_states(tmp_path: Path) -> list[dict]:
    """--log-state of a headless replay of tmp_path/flight.jsonl on tmp_path/scene.toml (no frame written)."""
    (tmp_path / "replayed").mkdir()
    r = headless(
        *("--scene", str(tmp_path / "scene.toml"), "--replay", str(tmp_path / "flight.jsonl")),
        *("--output-dir", str(tmp_path / "frames"), "--every", "1000000"),
        *("--screenshot-dir", str(tmp_path / "replayed"), "--log-state"),
    )
    assert r.returncode == 0, r.stderr
    return [json.loads(line) for line in r.stdout.splitlines()]


def png(path: Path) -> np.ndarray:
    return np.asarray(Image.open(path).convert("RGB"))


@pytest.fixture(scope="module")
def flight(display, tmp_path_factory):
    folder = tmp_path_factory.mktemp("flight")
    (folder / "scene.toml").write_text(SCENE)
    (folder / "shots").mkdir()
    args = [
        "--scene",
        "scene.toml",
        "--width",
        str(SIZE[0]),
        "--height",
        str(SIZE[1]),
        "--record",
        "flight.jsonl",
        "--screenshot-dir",
        "shots",
    ]
    s = Session(display, folder, args)
    marks: dict[str, tuple[int, int]] = {}  # phase -> (first frame, last frame)
    try:
        s.wait_state(lambda st: st["captured"] and st["samples"] >= 1, "frames to be drawn")
        s.xdotool("windowfocus", "--sync", s.window)
        s.xdotool("mousemove", "--window", s.window, "100", "100")
        time.sleep(0.3)
        for action, key in MOVES.items():
            start = s.last()["frame"]
            s.xdotool("keydown", key)
            held = s.wait_state(lambda st, a=action: a in st["held"], f"{key} to be held", start)["frame"]
            time.sleep(0.3)
            s.xdotool("keyup", key)
            end = s.wait_state(lambda st, a=action: a not in st["held"], f"{key} to be released", held)["frame"]
            marks[action] = (start, end)
        for name, dx, dy in (("mouse-x", "40", "0"), ("mouse-y", "0", "25")):
            before = s.last()
            s.xdotool("mousemove_relative", "--", dx, dy)
            changed = s.wait_state(
                lambda st, b=before: (st["yaw"], st["pitch"]) != (b["yaw"], b["pitch"]),
                f"the {name} motion",
                before["frame"],
            )
            time.sleep(0.2)
            marks[name] = (before["frame"], s.last()["frame"])
            assert changed
        start = s.last()["frame"]
        s.key("equal")
        s.wait_state(lambda st: st["speed"] == 6.0, "+ to double the speed", start)
        s.key("minus", "minus")
        s.wait_state(lambda st: st["speed"] == 1.5, "- - to halve it twice", start)
        s.key("p")
        paused = s.wait_state(lambda st: st["paused"], "P to pause the lights", start)
        marks["pause"] = (start, paused["frame"])
        s.key("2")
        normals = s.wait_state(lambda st: st["view"] == "normals", "view 2 (normals)", start)
        s.key("F12")
        s.wait(lambda: (s.folder / "shots" / "screenshot-0001.png").exists(), "screenshot 1")
        s.key("1")
        s.wait_state(lambda st: st["view"] == "shaded" and st["samples"] >= 5, "5 samples of view 1", normals["frame"])
        s.key("F12")
        s.wait(lambda: (s.folder / "shots" / "screenshot-0002.png").exists(), "screenshot 2")
        start = s.last()["frame"]
        s.key("r")
        s.wait_state(
            lambda st: st["position"] == [0.0, 1.6, 6.0] and (st["yaw"], st["pitch"]) == (-90.0, -8.0),
            "R to reset the camera",
            start,
        )
        marks["reset"] = (start, s.last()["frame"])
        start = s.last()["frame"]
        s.xdotool("windowsize", "--sync", s.window, "400", "260")
        s.wait_state(lambda st: st["size"] == [400, 260], "the resize", start)
        s.xdotool("windowminimize", "--sync", s.window)
        time.sleep(0.5)
        s.xdotool("windowmap", "--sync", s.window)
        s.xdotool("windowfocus", "--sync", s.window)
        restored = s.last()["frame"]
        s.wait_state(lambda st: st["frame"] > restored + 5, "frames after the restore", restored)
        start = s.last()["frame"]
        s.key("f")
        s.wait_state(lambda st: st["size"] == [1280, 1024], "fullscreen", start)
        s.key("f")
        s.wait_state(lambda st: st["size"] == [400, 260], "back from fullscreen", start)
        marks["fullscreen"] = (start, s.last()["frame"])
        s.key("h")
        s.wait(lambda: "keys in the window:" in s.stderr(), "H to print the key help")
        start = s.last()["frame"]
        s.key("Escape")
        s.wait_state(lambda st: not st["captured"], "Esc to release the mouse", start)
        time.sleep(0.3)
        assert s.proc.poll() is None, "the first Esc only releases the mouse"
        s.key("Escape")
        assert s.proc.wait(60) == 0, s.stderr()
        s.read()
    finally:
        s.close()
    s.marks = marks
    s.seconds = time.monotonic() - s.started
    return s


def by_frame(states: list[dict]) -> dict[int, dict]:
    return {st["frame"]: st for st in states}


def test_each_movement_key_moves_the_camera_as_the_paper_says(flight):
    """W/S along the horizontal view direction, A/D along its right, Space/Shift along world Y, by
    speed * dt of each frame the key was held (docs/model.md, camera.move); no key, no motion."""
    states = flight.states
    moved = {a: 0 for a in MOVES}
    for prev, st in zip(states, states[1:], strict=False):
        held = [a for a in st["held"] if a in MOVES]
        delta = np.subtract(st["position"], prev["position"])
        if st["frame"] != prev["frame"] + 1 or not held:
            continue
        assert len(held) == 1, "the flight holds one key at a time"
        y = np.radians(st["yaw"])
        ahead, right = np.array([np.cos(y), 0, np.sin(y)]), np.array([-np.sin(y), 0, np.cos(y)])
        axis = {"forward": ahead, "back": -ahead, "right": right, "left": -right, "up": [0, 1, 0], "down": [0, -1, 0]}
        assert np.allclose(delta, st["speed"] * st["dt"] * np.asarray(axis[held[0]]), rtol=0, atol=1e-12), st
        moved[held[0]] += 1
    assert all(n >= 2 for n in moved.values()), moved
    for action, (start, end) in flight.marks.items():
        if action in MOVES:
            first, last = by_frame(states)[start], by_frame(states)[end]
            assert np.linalg.norm(np.subtract(last["position"], first["position"])) > 0.2, action
    # the scene's camera looks down -Z: W went to -Z, D to +X, Space to +Y
    f0, f1 = (by_frame(states)[f] for f in flight.marks["forward"])
    assert f1["position"][2] < f0["position"][2]
    d0, d1 = (by_frame(states)[f] for f in flight.marks["right"])
    assert d1["position"][0] > d0["position"][0]
    u0, u1 = (by_frame(states)[f] for f in flight.marks["up"])
    assert u1["position"][1] > u0["position"][1]


def test_mouse_turns_yaw_and_pitch_by_its_sensitivity(flight):
    frames = by_frame(flight.states)
    x0, x1 = (frames[f] for f in flight.marks["mouse-x"])
    assert x1["yaw"] == pytest.approx(x0["yaw"] + 40 * 0.1, abs=1e-9) and x1["pitch"] == x0["pitch"]
    y0, y1 = (frames[f] for f in flight.marks["mouse-y"])
    assert y1["pitch"] == pytest.approx(y0["pitch"] - 25 * 0.1, abs=1e-9), "moving the mouse down looks down"
    assert y1["yaw"] == y0["yaw"]
    f0, f1 = (frames[f] for f in flight.marks["fullscreen"])
    assert (f1["yaw"], f1["pitch"]) == (f0["yaw"], f0["pitch"]), "fullscreen and back make no mouse jump"


def test_pause_reset_speed_resize_fullscreen_minimise_and_quit(flight):
    states = flight.states
    start, paused_at = flight.marks["pause"]
    before = [st["light_time"] for st in states if st["frame"] < paused_at]
    after = [st["light_time"] for st in states if st["frame"] >= paused_at]
    assert before[-1] > before[0] and len(set(after)) == 1, "P stops the light clock"
    assert max(st["samples"] for st in states) >= 5, "paused and still, the image accumulates"
    assert {1.5, 3.0, 6.0} <= {st["speed"] for st in states}
    sizes = {tuple(st["size"]) for st in states}
    assert {(320, 200), (400, 260), (1280, 1024)} <= sizes
    assert states[-1]["size"] == [400, 260]
    assert flight.proc.returncode == 0 and "Traceback" not in flight.stderr()
    assert "F12" in flight.stderr() and "fullscreen" in flight.stderr(), "H printed the key table"


def test_no_pixel_was_ever_nan_or_inf(flight):
    last = flight.states[-1]
    assert last["nonfinite"] == 0 and last["nan_checks"] >= 5
    assert "NaN" not in flight.stderr()


def test_f12_screenshots_equal_headless_renders_of_the_logged_state(flight):
    frames = by_frame(flight.states)
    shots = flight.folder / "shots"
    for n, view in ((1, "normals"), (2, "shaded")):
        side = json.loads((shots / f"screenshot-000{n}.json").read_text())
        logged = frames[side["frame"]]
        for key in ("position", "yaw", "pitch", "light_time", "samples", "view", "time"):
            assert side[key] == logged[key], key
        assert side["view"] == view and (side["width"], side["height"]) == SIZE and side["nonfinite_pixels"] == 0
        r = headless(*side["headless"])
        assert r.returncode == 0, r.stderr
        window, offline = png(shots / side["image"]), png(Path(side["headless"][-1]))
        assert window.shape == (SIZE[1], SIZE[0], 3)
        assert np.array_equal(window, offline), f"screenshot {n}: max diff {np.abs(window - offline.astype(int)).max()}"
    assert json.loads((shots / "screenshot-0002.json").read_text())["samples"] >= 5


def test_the_recording_replays_headless_to_the_same_states_and_images(flight, tmp_path):
    shot = json.loads((flight.folder / "shots" / "screenshot-0002.json").read_text())
    (tmp_path / "shots").mkdir()
    r = headless(
        "--scene",
        str(flight.folder / "scene.toml"),
        "--replay",
        str(flight.folder / "flight.jsonl"),
        "--output-dir",
        str(tmp_path / "frames"),
        "--every",
        str(shot["frame"]),
        "--log-state",
        "--screenshot-dir",
        str(tmp_path / "shots"),
    )
    assert r.returncode == 0, r.stderr
    assert json.loads((flight.folder / "flight.jsonl").read_text().splitlines()[0])["light_motion"] == "scaled"
    replayed = [json.loads(line) for line in r.stdout.splitlines()]
    assert len(replayed) == len(flight.states)
    for a, b in zip(flight.states, replayed, strict=True):
        for key in (
            "frame",
            "time",
            "dt",
            "position",
            "yaw",
            "pitch",
            "size",
            "render_size",  # the motion governor's choices, from the recorded frame times and light_motion
            "samples",
            "view",
            "light_time",
            "held",
            "speed",
            "captured",
        ):
            assert a[key] == b[key], (a["frame"], key, a[key], b[key])
    written = sorted(p.name for p in (tmp_path / "frames").iterdir())
    assert written[:2] == ["frame-000000.png", f"frame-{shot['frame']:06d}.png"]
    assert np.array_equal(png(tmp_path / "frames" / written[1]), png(flight.folder / "shots" / shot["image"]))
    for n in (1, 2):  # the replay pressed F12 at the same frames
        name = f"screenshot-000{n}.png"
        assert np.array_equal(png(tmp_path / "shots" / name), png(flight.folder / "shots" / name))


def test_the_recording_replays_in_the_window(flight, display, tmp_path):
    """The first seconds of the flight, replayed in a window: the same camera states, paced in real time."""
    lines = (flight.folder / "flight.jsonl").read_text().splitlines()
    keep, total = [lines[0]], 0.0
    for line in lines[1:]:
        total += json.loads(line)["dt"]
        keep.append(line)
        if total > 2.5 and len(keep) > 40:
            break
    (tmp_path / "short.jsonl").write_text("\n".join(keep) + "\n")
    shutil.copy(flight.folder / "scene.toml", tmp_path / "scene.toml")
    s = Session(display, tmp_path, ["--scene", "scene.toml", "--replay", "short.jsonl"])
    try:
        assert s.proc.wait(60) == 0, s.stderr()
        s.read()
    finally:
        s.close()
    assert len(s.states) == len(keep) - 1
    for a, b in zip(flight.states, s.states, strict=False):
        assert (a["position"], a["yaw"], a["pitch"], a["time"]) == (b["position"], b["yaw"], b["pitch"], b["time"])
    assert time.monotonic() - s.started > 2.0, "paced to the recorded frame times"


def test_scene_and_shader_edits_reload_and_a_broken_edit_keeps_the_last_good_frame(display, tmp_path):
    app = tmp_path / "app"  # a copy of the program, so that its shaders can be edited
    shutil.copytree(ROOT / "raytracer", app / "raytracer", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copytree(ROOT / "shaders", app / "shaders")
    shutil.copy(ROOT / "main.py", app / "main.py")
    scene = tmp_path / "scene.toml"
    still = SCENE.replace("orbit_speed = 30.0", "orbit_speed = 0.0")
    scene.write_text(still)
    (tmp_path / "shots").mkdir()
    args = [
        "--scene",
        str(scene),
        "--width",
        "160",
        "--height",
        "100",
        "--max-samples",
        "1",
        "--screenshot-dir",
        "shots",
    ]
    s = Session(display, tmp_path, args, main=app / "main.py")
    shots = tmp_path / "shots"

    def screenshot(n: int) -> np.ndarray:
        s.key("F12")
        s.wait(lambda: (shots / f"screenshot-{n:04d}.png").exists(), f"screenshot {n}")
        return png(shots / f"screenshot-{n:04d}.png")

    def edit(path: Path, text: str, message: str) -> None:
        seen = s.stderr().count(message)
        path.write_text(text)
        s.wait(lambda: s.stderr().count(message) > seen, f"'{message}' on stderr")

    try:
        s.wait(lambda: "fps" in s.title(), "frames to be drawn")
        s.xdotool("windowfocus", "--sync", s.window)
        s.xdotool("mousemove", "--window", s.window, "50", "50")
        first = screenshot(1)
        edit(scene, still.replace("color = [0.85, 0.18, 0.15]", "color = [0.1, 0.2, 0.9]"), "scene reloaded")
        blue = screenshot(2)
        assert not np.array_equal(first, blue), "the edited scene is drawn"
        edit(scene, still.replace("radius = 1.0", "radius = -1.0", 1), "keeping the last good scene")
        assert "sphere[0].radius" in s.stderr().splitlines()[-1]
        s.wait(lambda: "error" in s.title() and "sphere[0].radius" in s.title(), "the error in the title")
        assert np.array_equal(screenshot(3), blue), "a broken scene keeps the last good frame"
        edit(scene, still, "scene reloaded")
        s.wait(lambda: "fps" in s.title(), "the title back to normal")
        glsl = app / "shaders" / "lib" / "integrator.glsl"
        good = glsl.read_text()
        edit(glsl, good + "\nthis is not GLSL;\n", "keeping the last good shaders")
        assert "shaders/lib/integrator.glsl:" in s.stderr(), "the driver log maps to the edited file"
        s.wait(lambda: "error" in s.title() and "integrator.glsl" in s.title(), "the shader error in the title")
        assert np.array_equal(screenshot(4), first), "a broken shader keeps the last good program"
        edit(glsl, good, "shaders reloaded")
        s.wait(lambda: "fps" in s.title(), "the title back to normal")
        assert np.array_equal(screenshot(5), first)
        s.key("Escape")
        time.sleep(0.3)
        s.key("Escape")
        assert s.proc.wait(60) == 0, s.stderr()
    finally:
        s.close()
    assert "Traceback" not in s.stderr()


def test_the_first_mouse_motion_after_the_start_turns_the_camera(display, tmp_path):
    """Issue 14: with the cursor inside the window from the start, the first two 60-pixel motions
    turn the camera 12 degrees (before the fix the first one was lost: 6)."""
    (tmp_path / "scene.toml").write_text(SCENE)
    subprocess.run(["xdotool", "mousemove", "100", "100"], env={**os.environ, "DISPLAY": display}, check=True)
    s = Session(
        display,
        tmp_path,
        ["--scene", "scene.toml", "--width", "320", "--height", "200", "--no-reload", "--max-samples", "1"],
    )
    try:
        start = s.wait_state(lambda st: st["captured"], "the mouse to be captured")
        for turned in (6.0, 12.0):  # 60 pixels at 0.1 degrees per pixel
            s.xdotool("mousemove_relative", "--", "60", "0")
            s.wait_state(
                lambda st, t=turned: abs(st["yaw"] - start["yaw"] - t) < 1e-9,
                f"a turn to {turned}",
                start["frame"],
                timeout=10,
            )
        time.sleep(0.5)
        assert s.last()["yaw"] == pytest.approx(start["yaw"] + 12.0, abs=1e-9), "no motion beyond the two"
    finally:
        s.close()
