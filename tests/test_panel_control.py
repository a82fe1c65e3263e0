"""The Application with the panel's collaborator, without a window or GL: an edit shows on the next
frame, a rejected one changes nothing, settings and shader switches, a new shader variant is
reported once, hot reload keeps unsaved edits, a screenshot of an edited scene saves a copy, and a
recording with panel events replays to the same states and scenes bit for bit."""

from __future__ import annotations

import io
import json

import pytest

from raytracer.app import Application, AppOptions
from raytracer.app.frame_sources import Recorder, ReplayFrames
from raytracer.app.hot_reload import reload_scene
from raytracer.app.panel_control import PanelControl
from raytracer.app.panel_model import SceneEditor
from raytracer.app.protocols import Frame
from raytracer.app.record_file import read_record
from raytracer.core.loader import load_scene
from raytracer.window.null import NullWindow
from tests.test_app import FakeRenderer, FakeWindow, ScriptedFrames, still_scene


class VariantRenderer(FakeRenderer):
    """Knows its compiled variants as the real one does: one per set of features (here: glass or not)."""

    def __init__(self, scene=None, view="shaded", double=False, general=False):
        super().__init__(scene, view)
        self.double, self.general = double, general
        self.variants = {self._variant(scene)} if scene is not None else set()

    @staticmethod
    def _variant(scene):
        return any(s.transparency > 0 for s in scene.spheres)

    def compiles_for(self, scene):
        return self._variant(scene) not in self.variants

    def set_scene(self, scene):
        super().set_scene(scene)
        self.variants.add(self._variant(scene))


class PanelFrames(ScriptedFrames):
    """ScriptedFrames whose script may hold panel events, pushed as the panel pushes them."""

    def next(self):
        events = self.script[0][2] if self.script else []
        frame = super().next()
        for ev in events:
            if ev[0] in ("edit", "set", "revert"):
                self.window.input.push_panel(list(ev))
        return frame


@pytest.fixture
def make(tmp_path):
    made = []

    def build(scene=None, frames=None, window=None, log=None):
        scene = scene or still_scene()
        window = window or FakeWindow([])
        factory = lambda s, v, double, general: VariantRenderer(s, v, double, general)  # noqa: E731
        control = PanelControl(SceneEditor(scene, tmp_path / "scene.toml"), factory)
        app = Application(
            scene,
            window,
            VariantRenderer(scene),
            frames=frames,
            panel=control,
            options=AppOptions(screenshot_dir=tmp_path, log_state=log, max_samples=8),
        )
        made.append(app)
        return app

    return build


def step(app, *events):
    for ev in events:
        app.input.push_panel(list(ev))
    app.step(Frame(0.01, (8, 4), (8, 4)))


def test_an_edit_shows_on_the_next_frame(make):
    a = make()
    step(a)
    a.input.push_panel(["edit", "sphere[0].color", [0.1, 0.2, 0.9]])
    assert a.scene.spheres[0].color != (0.1, 0.2, 0.9), "not before the next frame starts"
    step(a)
    assert a.scene.spheres[0].color == (0.1, 0.2, 0.9) and a.renderer.scene is a.scene
    assert a.progressive.samples == 1, "a changed scene restarts the running mean"
    assert a.panel.editor.dirty


def test_a_rejected_edit_changes_nothing_and_says_why(make):
    a = make()
    step(a)
    before = a.scene
    step(a, ["edit", "sphere[0].radius", -1.0])
    assert a.scene is before and a.renderer.scene is before
    assert a.panel.editor.error.startswith("sphere[0].radius: must be > 0") and not a.panel.editor.dirty


def test_a_new_shader_variant_compiles_once_and_says_so(make):
    a = make()
    step(a, ["edit", "sphere[0].transparency", 1.0])
    assert a.panel.status.startswith("compiled a new shader variant")
    a.panel.status = ""
    step(a, ["edit", "sphere[0].ior", 1.33])
    assert a.panel.status == "", "the glass variant is cached now"


def test_settings_and_the_shader_switches(make):
    a = make()
    step(
        a,
        ["set", "view", "normals"],
        ["set", "paused", True],
        ["set", "speed_level", 2],
        ["set", "max_samples", 3],
        ["set", "motion_frame_ms", 0],
    )
    assert (a.view, a.paused, a.speed_level, a.progressive.max_samples, a.progressive.motion_frame_ms) == (
        "normals",
        True,
        2,
        3,
        None,
    )
    old = a.renderer
    step(a, ["set", "double", True])
    assert a.renderer is not old and old.deleted and a.renderer.double and not a.renderer.general
    assert a.panel.status.startswith("compiled the float64 shader")
    step(a, ["set", "general_shader", True])
    assert a.renderer.double and a.renderer.general and a.panel.changed


def test_revert_and_hot_reload_with_unsaved_edits(make, capsys):
    a = make()
    step(a, ["edit", "sphere[0].radius", 0.5])
    on_disk = still_scene(render={"ambient": [0.3, 0.3, 0.3]})
    reload_scene(a, lambda: on_disk)
    assert a.scene.spheres[0].radius == 0.5 and a.scene.render.ambient != (0.3, 0.3, 0.3), "the edits stay"
    assert "changed on disk; keeping your unsaved edits" in capsys.readouterr().err
    step(a, ["revert"])
    assert a.scene == on_disk and a.renderer.scene == on_disk and not a.panel.editor.dirty
    newer = still_scene(render={"ambient": [0.4, 0.4, 0.4]})
    reload_scene(a, lambda: newer)
    assert a.scene == newer, "without edits a change on disk is loaded"


def test_a_screenshot_of_an_edited_scene_points_at_a_saved_copy(make, tmp_path):
    a = make()
    a.output.headless_flags = ("--scene", "/x/scene.toml", "--max-bounces", "2", "--naive-intersect")
    step(a, ["edit", "sphere[0].position", [0.5, 1.0, 0.0]], ["set", "general_shader", True])
    a.keys.act(a, "screenshot")
    step(a)
    side = json.loads((tmp_path / "screenshot-0001.json").read_text())
    args = side["headless"]
    copy = args[args.index("--scene") + 1]
    assert copy.endswith("screenshot-0001.toml") and side["scene"] == "screenshot-0001.toml"
    assert load_scene(copy) == a.scene
    assert "--general-shader" in args and "--naive-intersect" in args
    assert "--max-bounces" not in args, "the copy holds the edited max_bounces; the flag would override it"
    b = make()
    b.output.headless_flags = ("--scene", "/x/scene.toml")
    b.keys.act(b, "screenshot")
    step(b)
    assert json.loads((tmp_path / "screenshot-0002.json").read_text())["headless"][:2] == ["--scene", "/x/scene.toml"]
    assert not (tmp_path / "screenshot-0002.toml").exists(), "an unedited scene needs no copy"


def test_recorded_panel_edits_replay_to_the_same_states_and_scenes(make, tmp_path):
    edits = [
        ["edit", "sphere[0].radius", 0.75],
        ["set", "max_samples", 5],
        ["edit", "sphere[0].radius", -3.0],
        ["edit", "light[0].color", [0.2, 0.4, 0.6]],
        ["set", "view", "normals"],
        ["set", "paused", True],
        ["edit", "sky.zenith", [0.1, 0.1, 0.3]],
        ["set", "double", True],
        ["revert"],
        ["edit", "render.max_bounces", 1],
        ["set", "view", "shaded"],
    ]
    script = []
    for i in range(60):
        events = [["press", "forward"]] if i == 3 else [["release", "forward"]] if i == 9 else []
        if i % 5 == 2 and edits:
            events.append(edits.pop(0))
        script.append((0.01 + 0.001 * (i % 7), (16, 8), events))
    script += [(0.01, (16, 8), [["press", "escape"], ["release", "escape"]])] * 2
    window = FakeWindow([])
    window.should_close = lambda: window.closed
    record_file, live_log = io.StringIO(), io.StringIO()
    frames = Recorder(PanelFrames(window, script), window.input, record_file, {"width": 16, "height": 8})
    live = make(frames=frames, window=window, log=live_log)
    scenes = []
    live.frames = frames
    original_step = live.step
    live.step = lambda frame: (original_step(frame), scenes.append(live.scene))[0]
    live.run()
    path = tmp_path / "r.jsonl"
    path.write_text(record_file.getvalue())
    assert json.loads(record_file.getvalue().splitlines()[0])["version"] == 2
    record = read_record(path)
    replay_frames = ReplayFrames(record)
    replay_log = io.StringIO()
    replay = make(frames=replay_frames, window=NullWindow(replay_frames.input), log=replay_log)
    replay.input = replay_frames.input
    replayed = []
    original = replay.step
    replay.step = lambda frame: (original(frame), replayed.append(replay.scene))[0]
    replay.run()
    assert replayed == scenes and len(scenes) == 62
    a, b = live_log.getvalue().splitlines(), replay_log.getvalue().splitlines()
    for x, y in zip(a, b, strict=True):
        x, y = json.loads(x), json.loads(y)
        x.pop("captured"), y.pop("captured")
        assert x == y
    states = [json.loads(line) for line in a]
    assert {s["view"] for s in states} == {"shaded", "normals"} and any(s["edited"] for s in states)
    assert scenes[-1].render.max_bounces == 1 and scenes[-1].spheres[0].radius == 1.0, "revert, then an edit"


@pytest.mark.gl
def test_a_replayed_edit_draws_exactly_the_edited_scene(tmp_path):
    """Headless replay of a recording with a panel edit: the frame after it is bit for bit the headless
    render of the edited scene saved with save_scene (the image an independent run of the file gives)."""
    import numpy as np
    from PIL import Image

    from raytracer.app.panel_model import apply_edit
    from raytracer.core.writer import save_scene
    from tests.test_cli_replay import SCENE, record_lines, run

    (tmp_path / "scene.toml").write_text(SCENE)
    edit = ["edit", "sphere[0].color", [0.1, 0.2, 0.9]]
    frames = [{"dt": 0.0, "events": [["resize", 48, 32]]}, {"dt": 0.1}, {"dt": 0.1, "events": [edit]}, {"dt": 0.1}]
    (tmp_path / "r.jsonl").write_text(record_lines(frames).replace('"version": 1', '"version": 2'))
    r = run("--scene", "scene.toml", "--replay", "r.jsonl", "--output-dir", "out", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    save_scene(apply_edit(load_scene(tmp_path / "scene.toml"), edit[1], tuple(edit[2])), tmp_path / "edited.toml")
    for scene, spp in (("scene.toml", 2), ("edited.toml", 1), ("edited.toml", 2)):  # the window's running mean
        out = f"{scene[:-5]}-{spp}.png"
        assert run("--scene", scene, "--progressive", "--spp", str(spp), "--output", out, cwd=tmp_path).returncode == 0
    png = lambda name: np.asarray(Image.open(tmp_path / name))  # noqa: E731
    assert np.array_equal(png("out/frame-000001.png"), png("scene-2.png"))
    assert np.array_equal(png("out/frame-000002.png"), png("edited-1.png")), "the edit shows in the frame it arrives"
    assert np.array_equal(png("out/frame-000003.png"), png("edited-2.png")), "and restarts the running mean"
    assert not np.array_equal(png("scene-2.png"), png("edited-2.png"))


def test_without_imgui_bundle_the_panel_key_says_how_to_install_it(make, capsys):
    a = make()
    a.input.press("panel")
    step(a)
    assert "pip install imgui-bundle" in capsys.readouterr().err
    assert a.frames_drawn == 1, "the window works on"


def test_esc_hides_the_panel_before_it_quits(make):
    class Shown:
        visible = True

        def toggle(self):
            self.visible = not self.visible

        def bind(self, app):
            pass

        def draw(self, size):
            pass

    a = make()
    a.panel.ui = Shown()
    a.window.mouse_captured = False  # the panel frees the mouse
    a.input.press("escape")
    step(a)
    assert not a.panel.shown and not a.window.closed
    a.input.press("escape")
    step(a)
    assert a.window.closed


def test_mrays_per_second_count_the_rays_the_last_frame_traced(make):
    import numpy as np

    a = make()
    rgba = np.zeros((4, 8, 4), np.float32)
    rgba[..., 3] = 3.0  # rays per pixel, as the shaded view's alpha holds them
    a.panel.count_rays(rgba, "shaded", 0.002)
    assert a.panel.mrays == pytest.approx(96 / 0.002 / 1e6)
    a.panel.count_rays(rgba, "shaded", 0.002, fraction=0.25)  # a banded frame traced a quarter of the rows
    assert a.panel.mrays == pytest.approx(24 / 0.002 / 1e6)
    a.panel.count_rays(rgba, "normals", 0.002)
    assert a.panel.mrays is None, "a debug view's alpha is not a ray count"


@pytest.mark.gl
def test_the_gpu_renderer_knows_when_an_edit_needs_another_shader_variant(gl):
    from raytracer.app.panel_model import apply_edit
    from raytracer.gpu.renderer import GpuRenderer

    scene = still_scene()
    glass = apply_edit(scene, "sphere[0].transparency", 1.0)
    r = GpuRenderer(scene)
    try:
        assert not r.compiles_for(apply_edit(scene, "sphere[0].radius", 0.5)), "same features, same program"
        assert r.compiles_for(glass), "glass needs the transparent variant"
        r.set_scene(glass)
        assert not r.compiles_for(apply_edit(glass, "sphere[0].ior", 1.33)) and not r.compiles_for(scene)
    finally:
        r.delete()
