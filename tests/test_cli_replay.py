"""The flags of the window's features, headless: camera overrides, --progressive, --replay into
--output-dir, and the one-line exit-2 errors of their combinations."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tests.util import assert_one_line_error

ROOT = Path(__file__).resolve().parent.parent
SCENE = """\
[camera]
position = [0.0, 1.6, 6.0]
yaw = -90.0
pitch = -8.0
[render]
width = 48
height = 32
max_bounces = 2
[[sphere]]
position = [0.0, 1.0, 0.0]
radius = 1.0
[[plane]]
position = [0.0, 0.0, 0.0]
checker_color = [0.2, 0.2, 0.2]
[[light]]
position = [4.0, 5.0, 3.0]
radius = 0.5
"""


def run(*args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k != "DISPLAY"}
    return subprocess.run(
        [sys.executable, str(ROOT / "main.py"), *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=120
    )


@pytest.fixture
def scene(tmp_path):
    path = tmp_path / "scene.toml"
    path.write_text(SCENE)
    return path


@pytest.mark.gl
def test_camera_flags_override_the_scene_camera_exactly(tmp_path, scene):
    moved = tmp_path / "moved.toml"
    moved.write_text(
        SCENE.replace("[0.0, 1.6, 6.0]", "[-0.5, 1.25, 4.0]").replace("-90.0", "-80.5").replace("-8.0", "-12.25")
    )
    a, b, c = tmp_path / "a.npy", tmp_path / "b.npy", tmp_path / "c.npy"
    assert run("--scene", str(moved), "--output", str(a)).returncode == 0
    r = run(
        "--scene", str(scene), "--camera-position=-0.5,1.25,4", "--yaw", "-80.5", "--pitch=-12.25", "--output", str(b)
    )
    assert r.returncode == 0, r.stderr
    assert run("--scene", str(scene), "--output", str(c)).returncode == 0
    assert np.array_equal(np.load(a), np.load(b))
    assert not np.array_equal(np.load(a), np.load(c))


@pytest.mark.gl
def test_progressive_samples_as_the_window_does(gl, tmp_path, scene):
    from raytracer.core.fly_camera import FlyCamera
    from raytracer.core.loader import load_scene
    from raytracer.core.schedule import Sampling
    from raytracer.gpu.objects import RenderTarget
    from raytracer.gpu.renderer import GpuRenderer

    out, one, plain = tmp_path / "p.npy", tmp_path / "one.npy", tmp_path / "plain.npy"
    r = run("--scene", str(scene), "--progressive", "--spp", "4", "--seed", "7", "--output", str(out))
    assert r.returncode == 0, r.stderr
    assert run("--scene", str(scene), "--progressive", "--output", str(one)).returncode == 0
    assert run("--scene", str(scene), "--output", str(plain)).returncode == 0
    assert np.array_equal(np.load(one), np.load(plain)), "sample 0 alone is the unjittered image"
    s = load_scene(scene)
    renderer, target = GpuRenderer(s), RenderTarget(48, 32)
    try:
        for i in range(4):  # Application.draw_frame's scheme
            renderer.draw(FlyCamera.from_scene(s.camera), s.lights_at(0.0), target, Sampling(i, 7, jitter=i > 0))
        assert np.array_equal(np.load(out), target.read())
    finally:
        target.delete()
        renderer.delete()


def record_lines(frames: list[dict], **header) -> str:
    head = {"format": "raytracer-record", "version": 1, "width": 48, "height": 32, **header}
    return "\n".join(json.dumps(x) for x in [head, *frames]) + "\n"


@pytest.mark.gl
def test_headless_replay_writes_every_nth_frame_and_logs_the_states(tmp_path, scene):
    frames = [{"dt": 0.0, "events": [["resize", 48, 32]]}, {"dt": 0.1, "events": [["press", "forward"]]}]
    frames += [{"dt": 0.1}] * 3 + [{"dt": 0.1, "events": [["release", "forward"], ["press", "screenshot"]]}]
    frames += [{"dt": 0.1, "events": [["release", "screenshot"], ["mouse", 30.0, 0.0]]}, {"dt": 0.1}]
    (tmp_path / "r.jsonl").write_text(record_lines(frames))
    (tmp_path / "shots").mkdir()
    r = run(
        "--scene",
        str(scene),
        "--replay",
        str(tmp_path / "r.jsonl"),
        "--output-dir",
        str(tmp_path / "out"),
        "--every",
        "3",
        "--log-state",
        "--screenshot-dir",
        str(tmp_path / "shots"),
    )
    assert r.returncode == 0, r.stderr
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == [f"frame-{i:06d}.png" for i in (0, 3, 6)]
    states = [json.loads(line) for line in r.stdout.splitlines()]
    assert [s["frame"] for s in states] == list(range(8))
    z = [s["position"][2] for s in states]
    assert z[0] == 6.0 and z[1] == pytest.approx(6.0 - 0.3), "forward is -Z here, 3 units/s for 0.1 s"
    assert z[4] == pytest.approx(6.0 - 4 * 0.3) and z[5] == z[4] == z[7], "released in frame 5"
    assert states[6]["yaw"] == pytest.approx(-87.0), "the mouse turns while captured (the app captures at start)"
    side = json.loads((tmp_path / "shots" / "screenshot-0001.json").read_text())
    assert side["frame"] == 5 and side["position"] == states[5]["position"]
    assert (tmp_path / "out" / "frame-000003.png").stat().st_size > 0


def test_bad_records_exit_2_with_one_line(tmp_path, scene):
    out = str(tmp_path / "out")
    assert_one_line_error(
        run("--scene", str(scene), "--replay", str(tmp_path / "none.jsonl"), "--output-dir", out),
        2,
        "none.jsonl",
        "no such file",
    )
    bad = tmp_path / "bad.jsonl"
    bad.write_text(record_lines([{"dt": 0.1, "events": [["press", "jump"]]}]))
    r = run("--scene", str(scene), "--replay", str(bad), "--output-dir", out)
    assert_one_line_error(r, 2, "bad.jsonl:2", "jump")
    bad.write_text('{"format": "raytracer-record", "version": 1, "view": "x-ray"}\n')
    assert_one_line_error(run("--scene", str(scene), "--replay", str(bad)), 2, "bad.jsonl:1", "'view'")


@pytest.mark.parametrize(
    "args,needles",
    [
        (["--output", "x.png", "--record", "r.jsonl"], ["--record", "--output"]),
        (["--output", "x.png", "--replay", "r.jsonl"], ["--replay", "--output-dir"]),
        (["--output", "x.png", "--log-state"], ["--log-state"]),
        (["--output-dir", "d"], ["--output-dir", "--replay"]),
        (["--replay", "r.jsonl", "--every", "2"], ["--every", "--output-dir"]),
        (["--progressive"], ["--progressive", "--output"]),
        (["--record", "a.jsonl", "--replay", "b.jsonl"], ["--record", "--replay"]),
        (["--output", "x.png", "--camera-position", "1,2"], ["--camera-position", "X,Y,Z"]),
        (["--output", "x.png", "--yaw", "inf"], ["--yaw", "finite"]),
        (["--screenshot-dir", "no/such/dir"], ["--screenshot-dir", "no such folder"]),
        (["--record", "no/such/dir/r.jsonl"], ["--record", "cannot write"]),
        (["--output", "x.png", "--renderer", "reference", "--progressive"], ["GPU-only"]),
    ],
)
def test_bad_combinations_exit_2_with_one_line(tmp_path, args, needles):
    assert_one_line_error(run(*args, cwd=tmp_path), 2, *needles)
    assert not list(tmp_path.iterdir()), "nothing is written"
