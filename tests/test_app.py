"""Application logic with a fake window and renderer: input handling, minimise, the frame path,
the keys beyond the paper's, hot reload, the NaN/Inf counter, record and replay."""

from __future__ import annotations

import io
import json

import numpy as np
import pytest

from raytracer.app import Application, AppOptions
from raytracer.app.frame_sources import LiveFrames, Recorder, ReplayFrames
from raytracer.app.input_map import MOUSE_SENSITIVITY, MOVE_SPEED, InputState
from raytracer.app.protocols import Frame
from raytracer.app.record_file import read_record
from raytracer.app.title_status import FrameClock
from raytracer.core.loader import parse_scene
from raytracer.errors import ShaderCompileError, UserError
from raytracer.window.null import NullWindow


class FakeWindow:
    def __init__(self, sizes):
        self.input = InputState()
        self.mouse_captured = False
        self.sizes = list(sizes)
        self.closed = False
        self.clock = 0.0
        self.swaps = 0
        self.waits = 0
        self.titles = []
        self.fullscreen_toggles = 0

    def capture_mouse(self, captured):
        self.mouse_captured = captured

    def request_close(self):
        self.closed = True

    def should_close(self):
        return self.closed or not self.sizes

    def poll(self):
        pass

    def wait(self, seconds):
        self.waits += 1

    def time(self):
        self.clock += 0.01
        return self.clock

    def framebuffer_size(self):
        return self.sizes.pop(0)

    def swap(self):
        self.swaps += 1

    def set_title(self, title):
        self.titles.append(title)

    def toggle_fullscreen(self):
        self.fullscreen_toggles += 1

    def close(self):
        pass


class FakeRenderer:
    def __init__(self, scene=None, view="shaded", broken_views=()):
        self.draws = []
        self.samplings = []
        self.bands = []
        self.scene, self.view = scene, view
        self.broken_views = broken_views
        self.deleted = False
        self.presents = 0

    def draw(self, camera, lights, target, sampling=None, bands=None):
        self.draws.append((target.width, target.height, lights))
        self.samplings.append(sampling)
        self.bands.append(bands)
        target.value = float(sampling.index) if target.value is not None else None

    def present(self, target, width, height):
        self.presents += 1

    def new_target(self, width, height):
        return FakeTarget(width, height)

    def set_view(self, view):
        self.view = view
        if view in self.broken_views:
            raise ShaderCompileError("shaders/raytrace.frag failed to compile:\nshaders/lib/views.glsl:3:1: error: x")

    def set_scene(self, scene):
        self.scene = scene
        if not scene.spheres:
            raise ShaderCompileError("shaders/raytrace.frag failed to compile:\n0:1(1): error: no spheres")

    def delete(self):
        self.deleted = True


class FakeTarget:
    def __init__(self, width, height):
        self.width, self.height = width, height
        self.value = 0.0  # None: the next draws leave NaN
        self.reads = 0

    def read(self):
        self.reads += 1
        return np.full((self.height, self.width, 3), np.nan if self.value is None else self.value, np.float32)

    def delete(self):
        pass


@pytest.fixture
def app():
    scene = parse_scene({"camera": {"position": [0, 1, 5]}, "light": [{"position": [1, 2, 3], "orbit_speed": 90}]})

    def make(sizes=((64, 32),) * 3):
        return Application(scene, FakeWindow(sizes), FakeRenderer())

    return make


def test_escape_releases_then_quits(app):
    a = app()
    a.window.capture_mouse(True)
    a.window.input.pressed.append("escape")
    a.process_input(0.016)
    assert not a.window.mouse_captured and not a.window.closed
    a.window.input.clicked = True
    a.process_input(0.016)
    assert a.window.mouse_captured, "a click captures the mouse again"
    a.window.input.pressed += ["escape", "escape"]
    a.process_input(0.016)
    assert a.window.closed


def test_movement_is_scaled_by_frame_time(app):
    a = app()
    a.window.input.held = {"forward", "up"}
    a.process_input(0.5)
    assert np.allclose(a.camera.position, [0, 1 + 0.5 * MOVE_SPEED, 5 - 0.5 * MOVE_SPEED])


def test_mouse_turns_only_while_captured(app):
    a = app()
    a.window.input.mouse_dx, a.window.input.mouse_dy = 50.0, 20.0
    a.process_input(0.0)
    assert (a.camera.yaw, a.camera.pitch) == (-90.0, 0.0)
    a.window.capture_mouse(True)
    a.window.input.mouse_dx, a.window.input.mouse_dy = 50.0, 20.0
    a.process_input(0.0)
    assert a.camera.yaw == pytest.approx(-90.0 + 50 * MOUSE_SENSITIVITY)
    assert a.camera.pitch == pytest.approx(-20 * MOUSE_SENSITIVITY), "moving the mouse down looks down"


def test_minimised_window_draws_nothing_and_resize_follows_framebuffer(app):
    a = app(sizes=[(64, 32), (0, 0), (0, 0), (100, 50)])
    a.run()
    assert [(w, h) for w, h, _ in a.renderer.draws] == [(64, 32), (100, 50)]
    assert a.window.waits == 2 and a.window.swaps == 2


def test_lights_rotate_with_time(app):
    """The light at (1, 2, 3) orbits the Y axis at 90 degrees/s; the fake window's clock steps 10 ms
    per frame, so the two frames see it turned by 0.9 and 1.8 degrees (right-handed about +Y)."""
    a = app()
    a.run(max_frames=2)
    (_, _, (l0,)), (_, _, (l1,)) = a.renderer.draws
    for light, degrees in ((l0, 0.9), (l1, 1.8)):
        t = np.radians(degrees)
        expected = [np.cos(t) * 1 + np.sin(t) * 3, 2.0, -np.sin(t) * 1 + np.cos(t) * 3]
        np.testing.assert_allclose(light, expected, rtol=0, atol=1e-12)


def test_frame_clock_title():
    c = FrameClock(0.0)
    assert all(c.tick(0.1 * k) is None for k in range(1, 5))
    assert c.tick(0.5, 12) == "Raytracer - 100.0 ms/frame (10 fps) - 12 samples"


def test_progressive_refinement_accumulates_while_still_and_restarts_on_change(app):
    a = app()
    a.scene = a.scene.__class__(**{**a.scene.__dict__, "lights": ()})  # nothing orbits
    for _ in range(3):
        a.draw_frame(64, 32, 0.0)
    assert [s.index for s in a.renderer.samplings] == [0, 1, 2]
    assert [s.jitter for s in a.renderer.samplings] == [False, True, True]
    a.camera.move(0.1, 0.0, 0.0)
    a.draw_frame(64, 32, 0.0)
    a.draw_frame(64, 32, 0.0)
    a.draw_frame(80, 32, 0.0)  # a resize restarts too
    assert [s.index for s in a.renderer.samplings[3:]] == [0, 1, 0]
    assert a.progressive.samples == 1


def test_orbiting_lights_restart_the_mean_every_frame(app):
    a = app()
    a.draw_frame(64, 32, 0.0)
    a.draw_frame(64, 32, 0.1)
    assert [s.index for s in a.renderer.samplings] == [0, 0]


# ---- the keys beyond the paper's ----------------------------------------------------------------


def still_scene(**extra):
    return parse_scene(
        {
            "camera": {"position": [0, 1, 5]},
            "sphere": [{"position": [0, 1, 0], "radius": 1.0}],
            "light": [{"position": [1, 2, 3], "orbit_speed": 90}],
            **extra,
        }
    )


@pytest.fixture
def make_app(tmp_path):
    def make(scene=None, **options):
        scene = scene or still_scene()
        opts = AppOptions(screenshot_dir=tmp_path, **options)
        return Application(scene, FakeWindow([]), FakeRenderer(scene), options=opts)

    return make


def press(app, *actions):
    for a in actions:
        app.input.press(a)
        app.input.release(a)


def test_pause_freezes_the_light_clock_and_resumes(make_app):
    a = make_app()
    a.step(Frame(0.1, (8, 4), (8, 4)))
    press(a, "pause")
    for _ in range(3):
        a.step(Frame(0.1, (8, 4), (8, 4)))
    assert a.light_time == pytest.approx(0.1) and a.clock == pytest.approx(0.4)
    assert len({d[2] for d in a.renderer.draws[1:]}) == 1, "paused lights stand still"
    assert [s.index for s in a.renderer.samplings] == [0, 1, 2, 3], "so the image accumulates"
    press(a, "pause")
    a.step(Frame(0.1, (8, 4), (8, 4)))
    assert a.light_time == pytest.approx(0.2)


def test_reset_returns_to_the_scene_camera(make_app):
    a = make_app()
    a.window.capture_mouse(True)
    a.input.held = {"forward", "left"}
    a.input.mouse_dx = 100.0
    a.process_input(0.5)
    assert a.camera.yaw != -90.0
    a.input.held = set()
    press(a, "reset")
    a.process_input(0.1)
    assert a.camera.position.tolist() == [0.0, 1.0, 5.0] and (a.camera.yaw, a.camera.pitch) == (-90.0, 0.0)


def test_plus_and_minus_double_and_halve_the_speed_within_limits(make_app):
    a = make_app()
    press(a, "faster")
    a.input.held = {"forward"}
    a.process_input(0.5)
    assert a.move_speed == 2 * MOVE_SPEED
    assert a.camera.position.tolist() == pytest.approx([0, 1, 5 - 0.5 * 2 * MOVE_SPEED])
    press(a, *["slower"] * 20)
    a.process_input(0.0)
    assert a.move_speed == MOVE_SPEED / 32, "at most 2^5 slower"
    press(a, *["faster"] * 20)
    a.process_input(0.0)
    assert a.move_speed == MOVE_SPEED * 32


def test_number_keys_switch_the_view_and_restart_the_mean(make_app):
    a = make_app()
    a.paused = True
    a.step(Frame(0.1, (8, 4), (8, 4)))
    a.step(Frame(0.1, (8, 4), (8, 4)))
    press(a, "view:normals")
    a.step(Frame(0.1, (8, 4), (8, 4)))
    assert a.renderer.view == a.view == "normals"
    assert [s.index for s in a.renderer.samplings] == [0, 1, 0]


def test_a_view_that_does_not_compile_keeps_the_current_one(make_app, capsys):
    a = make_app()
    a.renderer.broken_views = ("fresnel",)
    press(a, "view:fresnel")
    a.process_input(0.0)
    assert a.view == "shaded" and a.renderer.view == "shaded"
    assert "views.glsl:3:1: error: x" in a.window.titles[-1]
    assert "views.glsl:3:1" in capsys.readouterr().err


def test_fullscreen_and_help_keys(make_app, capsys):
    a = make_app()
    press(a, "fullscreen", "help")
    a.process_input(0.0)
    assert a.window.fullscreen_toggles == 1
    err = capsys.readouterr().err
    assert "F12" in err and "fullscreen" in err and "debug view: Fresnel term" in err


def test_title_shows_view_pause_and_speed(make_app):
    a = make_app()
    a.view, a.paused, a.speed_level = "id", True, -1
    a.title.line = "Raytracer - 1.0 ms/frame (1000 fps) - 1 sample"
    a.status.show(a)
    assert a.window.titles[-1] == (
        "Raytracer - 1.0 ms/frame (1000 fps) - 1 sample - view id - lights paused - speed x0.5"
    )


# ---- screenshots ------------------------------------------------------------------------------


def test_f12_writes_numbered_screenshots_with_a_sidecar_and_never_overwrites(make_app, tmp_path):
    from PIL import Image

    from raytracer.cli import build_parser

    (tmp_path / "screenshot-0001.png").write_bytes(b"someone else's")
    a = make_app(headless_flags=("--scene", "/s.toml"))
    a.paused = True
    a.step(Frame(0.25, (8, 4), (8, 4)))
    a.step(Frame(0.25, (8, 4), (8, 4)))
    press(a, "screenshot", "screenshot")  # twice in one frame: one image
    a.step(Frame(0.25, (8, 4), (8, 4)))
    assert (tmp_path / "screenshot-0001.png").read_bytes() == b"someone else's"
    assert a.output.screenshots == [tmp_path / "screenshot-0002.png"]
    png = np.asarray(Image.open(tmp_path / "screenshot-0002.png"))
    assert png.shape == (4, 8, 3) and (png == 255).all(), "the fake target holds 2.0 after sample 2"
    side = json.loads((tmp_path / "screenshot-0002.json").read_text())
    assert side["frame"] == 2 and side["samples"] == 3 and (side["width"], side["height"]) == (8, 4)
    assert side["light_time"] == 0.0 and side["time"] == 0.75 and side["nonfinite_pixels"] == 0
    args = build_parser().parse_args(side["headless"])
    assert args.camera_position == (0.0, 1.0, 5.0) and args.yaw == -90.0 and args.pitch == 0.0
    assert (args.time, args.spp, args.progressive, args.seed) == (0.0, 3, True, 0)
    assert args.scene == "/s.toml" and args.output.endswith("screenshot-0002-headless.png")
    press(a, "screenshot")
    a.step(Frame(0.25, (8, 4), (8, 4)))
    assert a.output.screenshots[-1].name == "screenshot-0003.png"
    assert not list(tmp_path.glob(".*tmp")), "no temporary file is left"


# ---- the NaN / Inf counter --------------------------------------------------------------------


def test_nonfinite_pixels_are_counted_once_a_second_and_reported(make_app, capsys):
    a = make_app()
    for _ in range(25):
        a.step(Frame(0.1, (8, 4), (8, 4)))
    assert a.nan.checks == 3 and a.nan.total == 0, "frames 0, 10 and 20: once per second"
    assert a.progressive.target.reads == 3
    a.progressive.target.value = None  # the shader starts producing NaN
    for _ in range(10):
        a.step(Frame(0.1, (8, 4), (8, 4)))
    assert a.nan.total == 32 and "32 pixels are NaN or Inf" in capsys.readouterr().err


# ---- hot reload -------------------------------------------------------------------------------


def test_scene_reload_keeps_the_last_good_scene_on_a_broken_edit(make_app, tmp_path, capsys):
    from raytracer.app.hot_reload import Reloader
    from raytracer.core.loader import load_scene

    path = tmp_path / "s.toml"
    good = "[camera]\nposition = [0, 1, 5]\n[[sphere]]\nposition = [0, 1, 0]\nradius = 1.0\n"
    path.write_text(good)
    shaders = tmp_path / "shaders"
    shaders.mkdir()
    a = make_app(load_scene(path))
    a.reloader = Reloader(path, shaders, lambda: load_scene(path), None)
    a.window.capture_mouse(True)
    a.input.mouse_dx = 30.0
    a.step(Frame(0.3, (8, 4), (8, 4)))
    yaw = a.camera.yaw
    stamp = [1_000_000_000]

    def edit(text):
        before = a.scene
        path.write_text(text)
        stamp[0] += 10**9
        import os

        os.utime(path, ns=(stamp[0], stamp[0]))
        a.step(Frame(0.3, (8, 4), (8, 4)))
        assert a.scene is before, "an edit is loaded once it has held for one poll"
        a.step(Frame(0.3, (8, 4), (8, 4)))

    edit(good.replace("radius = 1.0", "radius = 2.0"))
    assert a.scene.spheres[0].radius == 2.0 and a.camera.yaw == yaw, "a material edit keeps the camera"
    assert "scene reloaded: " in capsys.readouterr().err
    last_good = a.scene
    edit(good.replace("radius = 1.0", "radius = -1"))
    assert a.scene is last_good and a.renderer.scene is last_good
    assert "error" in a.window.titles[-1] and "sphere[0].radius" in a.window.titles[-1]
    err = capsys.readouterr().err
    assert "keeping the last good scene" in err and "sphere[0].radius" in err and len(err.splitlines()) == 1
    edit("[camera]\nposition = [0, 1, 5]\n")  # valid TOML, but the renderer cannot compile it (fake)
    assert a.scene is last_good and a.renderer.scene is last_good, "the renderer is back on the good scene"
    edit(good.replace("[0, 1, 5]", "[0, 2, 9]"))
    assert a.scene.camera.position == (0.0, 2.0, 9.0) and a.camera.position.tolist() == [0.0, 2.0, 9.0]
    assert not a.title.errors and "error" not in a.window.titles[-1]


def test_shader_reload_swaps_in_a_new_renderer_or_keeps_the_old_one(make_app, tmp_path, capsys):
    import os

    from raytracer.app.hot_reload import Reloader

    (tmp_path / "s.toml").write_text("")
    shaders = tmp_path / "shaders"
    (shaders / "lib").mkdir(parents=True)
    glsl = shaders / "lib" / "x.glsl"
    glsl.write_text("// 1")
    made = []

    def make_renderer(scene, view):
        if "broken" in glsl.read_text():
            raise ShaderCompileError("shaders/raytrace.frag failed to compile:\nshaders/lib/x.glsl:1:4: error: boom")
        made.append(FakeRenderer(scene, view))
        return made[-1]

    a = make_app()
    a.reloader = Reloader(tmp_path / "s.toml", shaders, None, make_renderer)
    a.view = "normals"
    a.step(Frame(0.6, (8, 4), (8, 4)))
    first = a.renderer
    glsl.write_text("// broken")
    os.utime(glsl, ns=(5 * 10**9, 5 * 10**9))
    a.step(Frame(0.3, (8, 4), (8, 4)))
    a.step(Frame(0.3, (8, 4), (8, 4)))
    assert a.renderer is first and not first.deleted and not made
    assert a.window.titles[-1] == "Raytracer - error: shaders/lib/x.glsl:1:4: error: boom"
    err = capsys.readouterr().err
    assert "failed to compile:\nshaders/lib/x.glsl:1:4: error: boom" in err, "the driver log keeps its lines"
    glsl.write_text("// fixed")
    os.utime(glsl, ns=(6 * 10**9, 6 * 10**9))
    a.step(Frame(0.3, (8, 4), (8, 4)))
    a.step(Frame(0.3, (8, 4), (8, 4)))
    assert a.renderer is made[0] and first.deleted and made[0].view == "normals"
    assert made[0].presents >= 1, "present.frag is compiled at reload, not mid-frame"
    assert not a.title.errors and a.progressive.samples == 1, "a new program restarts the mean"


# ---- record and replay, --log-state -----------------------------------------------------------


class ScriptedFrames:
    """A live window's frame source, driven by a script: events land in the InputState as the
    window's callbacks put them there (press/release, summed motion only while captured)."""

    def __init__(self, window, script):
        self.window, self.script = window, list(script)

    def start(self):
        pass

    def next(self):
        if not self.script:
            return None
        dt, size, events = self.script.pop(0)
        s = self.window.input
        for ev in events:
            if ev[0] == "press":
                s.press(ev[1])
            elif ev[0] == "release":
                s.release(ev[1])
            elif ev[0] == "mouse" and self.window.mouse_captured:
                s.mouse_dx += ev[1]
                s.mouse_dy += ev[2]
            elif ev[0] == "click":
                s.clicked = True
        return Frame(dt, size, size)

    def close(self):
        pass


def flight_script(n=300, seed=1):
    rng = np.random.default_rng(seed)
    actions = [
        "forward",
        "back",
        "left",
        "right",
        "up",
        "down",
        "faster",
        "slower",
        "pause",
        "view:normals",
        "view:shaded",
        "reset",
    ]
    script = []
    for i in range(n):
        events = []
        for _ in range(rng.integers(0, 3)):
            kind = rng.integers(0, 4)
            if kind == 0:
                events.append(["press", str(rng.choice(actions))])
            elif kind == 1:
                events.append(["release", str(rng.choice(actions))])
            else:
                events.append(["mouse", float(rng.normal() * 7), float(rng.normal() * 7)])
        if i % 50 == 49:
            events.append(["click"])
        size = (0, 0) if 100 <= i < 105 else ((16, 8) if i < 200 else (20, 10))
        script.append((float(rng.uniform(0.001, 0.05)), size, events))
    script += [(0.01, (20, 10), [["press", "escape"], ["release", "escape"]])] * 2  # release the mouse, quit
    script += [(0.01, (20, 10), [])] * 5  # never reached
    return script


def test_replay_reproduces_every_camera_state_bit_for_bit(tmp_path):
    scene = still_scene()
    live_log, record_file = io.StringIO(), io.StringIO()
    window = FakeWindow([])
    window.closed = False
    window.should_close = lambda: window.closed
    header = {"scene": "s.toml", "time": 0.5, "view": "shaded", "seed": 0, "max_samples": 8, "width": 16, "height": 8}
    frames = Recorder(ScriptedFrames(window, flight_script()), window.input, record_file, header)
    live = Application(
        scene,
        window,
        FakeRenderer(scene),
        start_time=0.5,
        frames=frames,
        options=AppOptions(max_samples=8, log_state=live_log, screenshot_dir=tmp_path),
    )
    live.run()
    path = tmp_path / "flight.jsonl"
    path.write_text(record_file.getvalue())

    record = read_record(path)
    assert len(record.frames) == live.frame_index
    replay_log = io.StringIO()
    replay_frames = ReplayFrames(record)
    replay = Application(
        scene,
        NullWindow(replay_frames.input),
        FakeRenderer(scene),
        start_time=0.5,
        frames=replay_frames,
        options=AppOptions(max_samples=8, log_state=replay_log, present=False, screenshot_dir=tmp_path),
    )
    replay.run()
    a, b = live_log.getvalue().splitlines(), replay_log.getvalue().splitlines()
    assert len(a) == len(b) == 302, "both end at the recorded Esc Esc"
    for x, y in zip(a, b, strict=True):
        x, y = json.loads(x), json.loads(y)
        assert x["captured"] == y["captured"]
        x.pop("captured"), y.pop("captured")
        assert x == y  # positions, yaw, pitch, time, sizes, samples, views: equal floats, not close ones
    states = [json.loads(line) for line in a]
    assert len({tuple(s["position"]) for s in states}) > 50 and len({s["yaw"] for s in states}) > 50
    assert {tuple(s["size"]) for s in states} == {(16, 8), (0, 0), (20, 10)}
    assert len(replay.renderer.draws) == len(live.renderer.draws)


def test_log_state_line(make_app):
    out = io.StringIO()
    a = make_app(log_state=out)
    a.step(Frame(0.02, (8, 4), (8, 4)))
    line = json.loads(out.getvalue())
    assert list(line)[:5] == ["time", "position", "yaw", "pitch", "fps"]
    assert line["time"] == 0.02 and line["position"] == [0.0, 1.0, 5.0] and line["fps"] == 50.0
    assert line["size"] == [8, 4] and line["samples"] == 1 and line["nonfinite"] == 0 and line["nan_checks"] == 1


@pytest.mark.parametrize(
    "lines,needle",
    [
        (['{"format": "other"}'], ":1: --replay: not a recording"),
        (['{"format": "raytracer-record", "version": 1}', '{"dt": -1}'], ":2: --replay: 'dt'"),
        (
            ['{"format": "raytracer-record", "version": 1}', '{"dt": 0}', '{"dt": 0.1, "events": [["press", "fly"]]}'],
            ":3: --replay: 'press' needs one known action name",
        ),
        (
            ['{"format": "raytracer-record", "version": 1}', '{"dt": 0.1, "events": [["resize", 1, -1]]}'],
            ":2: --replay: 'resize'",
        ),
        (['{"format": "raytracer-record", "version": 1}', "[1"], ":2: --replay: not a JSON line"),
    ],
)
def test_bad_records_are_one_line_errors_naming_the_line(tmp_path, lines, needle):
    path = tmp_path / "r.jsonl"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(UserError) as e:
        read_record(path)
    assert needle in str(e.value) and "\n" not in str(e.value)


def test_a_replay_in_the_window_ignores_live_input_but_stops_on_esc(tmp_path):
    path = tmp_path / "r.jsonl"
    lines = [{"format": "raytracer-record", "version": 1, "width": 16, "height": 8}]
    lines += [{"dt": 0.01, "events": [["resize", 16, 8], ["press", "forward"]]}] + [{"dt": 0.01}] * 3
    path.write_text("\n".join(json.dumps(x) for x in lines) + "\n")
    window = FakeWindow([(640, 480)] * 3)
    frames = ReplayFrames(read_record(path), window=window)
    frames.start()
    window.input.press("back")  # the live user's key: not the recording's
    first = frames.next()
    assert (first.dt, first.size, first.present_size) == (0.01, (16, 8), (640, 480))
    assert frames.input.held == {"forward"} and window.input.pressed == []
    window.input.press("escape")
    assert frames.next() is None, "the live Esc ends the replay"


def test_moving_views_render_at_reduced_resolution_and_still_ones_in_full(app):
    from raytracer.app import MOTION_FRAME_MS

    a = app()
    a.scene = a.scene.__class__(**{**a.scene.__dict__, "lights": ()})
    a.progressive.motion_frame_ms = MOTION_FRAME_MS
    a.window.sizes = [(640, 400)] * 6
    a.run(max_frames=1)  # the first frame is full size and tells what a full frame costs
    a.progressive.adapt(0.2)  # 200 ms at full size: a moving frame needs 1/3 of the size for 25 ms
    assert a.progressive.scale == 3
    a.camera.move(0.5, 0.0, 0.0)
    a.draw_frame(640, 400, 0.0)
    assert a.renderer.draws[-1][:2] == (213, 133)
    a.draw_frame(640, 400, 0.0)  # still again: full size, accumulation restarts at sample 0
    assert a.renderer.draws[-1][:2] == (640, 400) and a.renderer.samplings[-1].index == 0
    a.progressive.last_scale = 3
    a.progressive.adapt(0.01)  # a cheap 1/3-size frame: 90 ms at full size -> 1/2
    assert a.progressive.scale == 2


def test_moving_lights_alone_are_drawn_whole_at_the_motion_budgets_size(app):
    """Camera still, lights orbiting (light_motion "scaled", the default): each frame traces the whole
    image of this frame's lights, at the size the motion governor gives (as for a moving camera), into
    a target of its own; full size again when the governor allows it or the lights stop, and then the
    mean grows from sample 0."""
    from raytracer.app import MOTION_FRAME_MS

    a = app()
    assert a.progressive.light_motion == "scaled"
    a.progressive.motion_frame_ms = MOTION_FRAME_MS
    a.draw_frame(640, 400, 0.0)
    a.progressive.adapt(0.1)  # 100 ms for the whole image: 1/2 of the size for 25 ms
    assert a.progressive.scale == 2
    for t in (0.1, 0.2, 0.3):
        target = a.draw_frame(640, 400, t)
        assert a.renderer.bands[-1] is None and a.renderer.draws[-1] == (320, 200, a.scene.lights_at(t))
        assert (target.width, target.height) == (320, 200) and a.renderer.samplings[-1].index == 0
        assert a.progressive.reduced_size == (320, 200)
    a.progressive.scale = 1  # the budget allows the full size (test_frame_budget.py: when the governor says so)
    target = a.draw_frame(640, 400, 0.4)
    assert a.renderer.draws[-1][:2] == (640, 400) and a.renderer.samplings[-1].index == 0
    assert a.renderer.bands[-1] is None and a.progressive.reduced_size is None
    a.progressive.scale = 2
    a.draw_frame(640, 400, 0.5)
    assert a.renderer.draws[-1][:2] == (320, 200)
    for index in (0, 1):  # the lights stopped: full size, the mean starts again
        target = a.draw_frame(640, 400, 0.5)
        assert a.renderer.draws[-1][:2] == (640, 400) and a.renderer.samplings[-1].index == index
    assert a.progressive.samples == 2 and (target.width, target.height) == (640, 400)


def test_moving_lights_alone_trace_bands_of_rows_at_full_size_with_light_motion_bands(app):
    """Camera still, lights orbiting, light_motion "bands": each frame traces every k-th band of rows at
    full size (k from the last frame's cost), the rest keeps the previous lights; when the lights stop,
    one full frame restarts the mean; after the camera moved, the first still frame is whole again."""
    from raytracer.app import MOTION_FRAME_MS
    from raytracer.app.progressive import Progressive

    a = app()
    assert any(light.orbit_speed for light in a.scene.lights)
    a.progressive = Progressive(motion_frame_ms=MOTION_FRAME_MS, light_motion="bands")
    a.draw_frame(640, 400, 0.0)  # the first frame is whole
    assert a.renderer.bands[-1] is None
    a.progressive.adapt(0.1)  # 100 ms for the whole image: 4 phases for 25 ms
    assert a.progressive.phases == 4
    for k, t in enumerate((0.1, 0.2, 0.3, 0.4, 0.5)):
        a.draw_frame(640, 400, t)
        bands = a.renderer.bands[-1]
        assert (bands.phase, bands.count) == (k % 4, 4) and a.renderer.draws[-1][:2] == (640, 400)
        assert a.renderer.samplings[-1].index == 0
    a.progressive.adapt(0.025)  # a quarter of the rows took 25 ms: the whole image costs 100 ms
    assert a.progressive.phases == 4
    a.draw_frame(640, 400, 0.5)  # the lights stopped: one whole frame, the mean starts again
    assert a.renderer.bands[-1] is None and a.renderer.samplings[-1].index == 0
    a.draw_frame(640, 400, 0.5)
    assert a.renderer.bands[-1] is None and a.renderer.samplings[-1].index == 1
    a.camera.move(0.5, 0.0, 0.0)
    a.draw_frame(640, 400, 0.6)  # moving: reduced (scale 2 for 100 ms)
    assert a.renderer.draws[-1][:2] == (320, 200)
    a.draw_frame(640, 400, 0.7)  # still again, lights moving: the target shows the old view, so whole
    assert a.renderer.bands[-1] is None and a.renderer.draws[-1][:2] == (640, 400)
    a.draw_frame(640, 400, 0.8)
    assert a.renderer.bands[-1] is not None


@pytest.mark.parametrize("light_motion", ["scaled", "bands"])
def test_a_screenshot_frame_is_whole_while_the_lights_move(app, light_motion):
    from raytracer.app import MOTION_FRAME_MS
    from raytracer.app.progressive import Progressive

    a = app()
    a.progressive = Progressive(motion_frame_ms=MOTION_FRAME_MS, light_motion=light_motion)
    a.draw_frame(640, 400, 0.0)
    a.progressive.adapt(0.1)
    target = a.progressive.draw(a.renderer, a.camera, a.scene.lights_at(0.1), (640, 400), ("ctx",), full=False)
    assert (target.width, target.height) == ((320, 200) if light_motion == "scaled" else (640, 400))
    target = a.progressive.draw(a.renderer, a.camera, a.scene.lights_at(0.2), (640, 400), ("ctx",), full=True)
    assert a.renderer.bands[-1] is None and (target.width, target.height) == (640, 400)


def test_log_state_and_title_name_the_reduced_render_size_while_moving(make_app):
    from raytracer.app import MOTION_FRAME_MS

    out = io.StringIO()
    a = make_app(log_state=out, motion_frame_ms=MOTION_FRAME_MS)
    a.step(Frame(0.0, (640, 400), (640, 400)))  # the first frame, full size
    a.camera.move(0.5, 0.0, 0.0)
    a.step(Frame(0.2, (640, 400), (640, 400)))  # it took 200 ms: a moving frame is drawn at 1/3 of the size
    a.step(Frame(0.02, (0, 0), (0, 0)))  # minimised: nothing traced
    full, moving, minimised = (json.loads(line) for line in out.getvalue().splitlines())
    assert full["size"] == full["render_size"] == [640, 400]
    assert moving["size"] == [640, 400] and moving["render_size"] == [213, 133]
    assert minimised["render_size"] == [0, 0]
    a.status.show(a)
    assert "moving: drawn at 213x133" in a.window.titles[-1]


# ---- interfaces -------------------------------------------------------------------------------


def _methods(protocol) -> list[str]:
    return [name for name, value in vars(protocol).items() if callable(value) and not name.startswith("_")]


def test_the_window_the_headless_window_and_the_fake_share_one_interface():
    from raytracer.app.protocols import WindowLike
    from raytracer.window.glfw_window import Window

    assert isinstance(NullWindow(), WindowLike) and isinstance(FakeWindow([]), WindowLike)
    assert all(callable(getattr(Window, name, None)) for name in _methods(WindowLike))


def test_the_three_frame_sources_share_one_interface(tmp_path):
    from raytracer.app.protocols import FrameSource

    path = tmp_path / "r.jsonl"
    path.write_text('{"format": "raytracer-record", "version": 1}\n{"dt": 0.1}\n')
    window = FakeWindow([(8, 4)])
    live = LiveFrames(window)
    sources = [live, Recorder(live, window.input, io.StringIO(), {}), ReplayFrames(read_record(path))]
    assert all(isinstance(s, FrameSource) for s in sources)


def test_the_application_imports_no_opengl_and_no_glfw():
    import subprocess
    import sys

    code = "import sys, raytracer.app; print(sorted({m.split('.')[0] for m in sys.modules} & {'OpenGL', 'glfw'}))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_start_settings_take_the_flag_then_the_recording_then_the_default(tmp_path, capsys):
    from raytracer.app.record_file import Record, start_settings

    header = {
        "scene": str(tmp_path / "recorded.toml"),
        "time": 2.5,
        "view": "normals",
        "seed": 7,
        "max_samples": 16,
        "motion_frame_ms": 0,
    }
    record = Record(header, [])
    s = start_settings(record, str(tmp_path / "recorded.toml"), view="id", max_samples=4)
    assert (s.time, s.view, s.seed, s.max_samples, s.motion_frame_ms) == (2.5, "id", 7, 4, None)
    assert capsys.readouterr().err == "", "the same scene file: no warning"
    s = start_settings(record, str(tmp_path / "other.toml"), start_time=1.0, motion_frame_ms=10.0)
    assert (s.time, s.view, s.motion_frame_ms) == (1.0, "normals", 10.0)
    assert "recorded with --scene" in capsys.readouterr().err
    s = start_settings(None, "s.toml")
    assert (s.time, s.view, s.seed, s.max_samples, s.motion_frame_ms) == (0.0, "shaded", 0, None, 25.0)
    assert s.light_motion == "scaled"


def test_a_replay_draws_moving_lights_as_recorded(tmp_path):
    """The recorded light_motion wins over the default, a flag over both; a recording from before the
    mode existed was drawn with bands, so it replays with them."""
    from raytracer.app.record_file import Record, start_settings

    scene = str(tmp_path / "s.toml")
    assert start_settings(Record({"light_motion": "scaled"}, []), scene).light_motion == "scaled"
    assert start_settings(Record({"light_motion": "bands"}, []), scene).light_motion == "bands"
    assert start_settings(Record({}, []), scene).light_motion == "bands"
    assert start_settings(Record({}, []), scene, light_motion="scaled").light_motion == "scaled"
    path = tmp_path / "r.jsonl"
    path.write_text('{"format": "raytracer-record", "version": 2, "light_motion": "smeared"}\n{"dt": 0.1}\n')
    with pytest.raises(UserError) as e:
        read_record(path)
    assert ":1: --replay: 'light_motion' must be one of scaled, bands" in str(e.value)
