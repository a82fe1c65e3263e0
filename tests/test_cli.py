"""`python main.py` headless: output formats, flags, exit codes, and nothing lost on failure."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from raytracer.core.image_io import read_pfm, to_srgb8
from tests.cli_runs import run_cli
from tests.util import assert_one_line_error

ROOT = Path(__file__).resolve().parent.parent
SMALL = ["--width", "48", "--height", "32"]


def run(*args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    """`python main.py ARGS` without a display, run in this process (tests/cli_runs.py says why)."""
    return run_cli(*args, cwd=cwd)


@pytest.mark.gl
def test_png_npy_pfm_agree(tmp_path):
    outs = {s: tmp_path / f"out{s}" for s in (".png", ".npy", ".pfm")}
    for out in outs.values():
        r = run("--output", str(out), *SMALL)
        assert r.returncode == 0, r.stderr
    linear = np.load(outs[".npy"])
    assert linear.dtype == np.float32 and linear.shape == (32, 48, 3)
    assert np.isfinite(linear).all()
    assert np.array_equal(read_pfm(outs[".pfm"]), linear)
    png = np.asarray(Image.open(outs[".png"]).convert("RGB"))
    assert np.array_equal(png, to_srgb8(linear))


def test_srgb_curve_known_values():
    assert list(to_srgb8(np.array([0.0, 0.0031308, 0.18, 0.5, 1.0, 2.0, -1.0]))) == [0, 10, 118, 188, 255, 255, 0]


@pytest.mark.gl
def test_flags_override_the_scene(tmp_path):
    out = tmp_path / "a.npy"
    assert run("--output", str(out), "--width", "20", "--height", "10", "--max-bounces", "0").returncode == 0
    assert np.load(out).shape == (10, 20, 3)
    a, b = tmp_path / "t0.npy", tmp_path / "t3.npy"
    assert run("--output", str(a), *SMALL).returncode == 0
    assert run("--output", str(b), "--time", "3", *SMALL).returncode == 0
    assert not np.array_equal(np.load(a), np.load(b)), "--time moves the orbiting light"
    c = tmp_path / "again.npy"
    assert run("--output", str(c), *SMALL, "--headless").returncode == 0
    assert np.array_equal(np.load(a), np.load(c)), "renders are deterministic"


@pytest.mark.parametrize(
    "args,needles",
    [
        (["--width", "0"], ["--width", "[1,"]),
        (["--height", "x"], ["--height", "integer"]),
        (["--max-bounces", "-2"], ["--max-bounces"]),
        (["--time", "nan"], ["--time", "finite"]),
        (["--headless"], ["--headless", "--output"]),
    ],
)
def test_bad_flags_exit_2_with_one_line(tmp_path, args, needles):
    r = run(*args, "--output", str(tmp_path / "x.png")) if "--headless" not in args else run(*args)
    assert_one_line_error(r, 2, *needles)
    assert not (tmp_path / "x.png").exists()


def test_bad_scene_exits_2_and_leaves_no_output(tmp_path):
    scene = tmp_path / "bad.toml"
    scene.write_text("[[sphere]]\nposition = [0, 0, 0]\nradius = -1\n")
    out = tmp_path / "out.png"
    assert_one_line_error(run("--scene", str(scene), "--output", str(out)), 2, "bad.toml", "sphere[0].radius", "> 0")
    assert not out.exists()
    assert_one_line_error(run("--scene", str(tmp_path / "missing.toml"), "--output", str(out)), 2, "missing.toml")


@pytest.mark.parametrize("name,needle", [("x.jpg", "unknown image type"), ("nodir/x.png", "does not exist")])
def test_bad_output_path_exits_2(tmp_path, name, needle):
    assert_one_line_error(run("--output", str(tmp_path / name), *SMALL), 2, needle)


def test_output_into_a_directory_exits_2(tmp_path):
    (tmp_path / "dir.png").mkdir()
    assert_one_line_error(run("--output", str(tmp_path / "dir.png"), *SMALL), 2, "is a directory")


def test_unwritable_folder_is_refused_before_rendering(tmp_path, monkeypatch):
    from raytracer.core import image_io
    from raytracer.errors import UserError

    monkeypatch.setattr(image_io.os, "access", lambda path, mode: False)  # as for a read-only folder
    with pytest.raises(UserError, match="not writable"):
        image_io.check_output_path(tmp_path / "x.png")


@pytest.mark.gl
def test_failed_write_keeps_existing_file_and_leaves_no_temp(tmp_path, monkeypatch):
    from raytracer.core import image_io
    from raytracer.errors import UserError

    good = tmp_path / "img.npy"
    good.write_bytes(b"old")

    def broken_replace(src, dst):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(image_io.os, "replace", broken_replace)
    with pytest.raises(UserError, match="No space left"):
        image_io.write_image(good, np.zeros((2, 2, 3), np.float32))
    assert good.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["img.npy"]


def test_help_shows_the_key_table():
    r = run("--help")
    assert r.returncode == 0
    for word in ("W", "Space", "Shift", "Esc", "mouse", "--output", "--max-bounces", "--time"):
        assert word in r.stdout


@pytest.mark.gl
def test_view_and_naive_switches(tmp_path):
    ids, naive = tmp_path / "id.npy", tmp_path / "naive.npy"
    assert run("--output", str(ids), *SMALL, "--view", "id").returncode == 0
    assert run("--output", str(naive), *SMALL, "--naive-intersect").returncode == 0
    assert np.isfinite(np.load(ids)).all() and np.isfinite(np.load(naive)).all()
    assert_one_line_error(run("--output", str(ids), *SMALL, "--view", "nope"), 2, "--view")


@pytest.mark.gl
def test_double_flag_and_its_sphere_limit(tmp_path):
    out = tmp_path / "d.npy"
    assert run("--output", str(out), *SMALL, "--double").returncode == 0
    many = tmp_path / "many.toml"
    many.write_text("".join(f"[[sphere]]\nposition = [{i}, 0, -5]\nradius = 0.3\n" for i in range(300)))
    assert_one_line_error(run("--scene", str(many), "--output", str(out), *SMALL, "--double"), 2, "--double", "256")


def test_the_options_dataclass_holds_every_flag_and_is_frozen():
    import dataclasses

    from raytracer.cli.options import RunOptions, build_parser, parse_options

    dests = {a.dest for a in build_parser()._actions if a.dest not in ("help", "version")}  # they print and exit
    assert {f.name for f in dataclasses.fields(RunOptions)} == dests
    opts = parse_options(["--spp", "3", "--camera-position=-1,2,3"])
    assert (opts.spp, opts.camera_position, opts.seed) == (3, (-1.0, 2.0, 3.0), None)
    with pytest.raises(dataclasses.FrozenInstanceError):
        opts.spp = 4  # type: ignore[misc]


@pytest.mark.parametrize(
    "argv0,prog",
    [
        ("main.py", "main.py"),
        ("/usr/local/bin/raytracer", "raytracer"),
        ("/site-packages/raytracer/__main__.py", "python -m raytracer"),
    ],
)
def test_usage_errors_name_the_command_as_typed(monkeypatch, capsys, argv0, prog):
    from raytracer import cli

    monkeypatch.setattr(sys, "argv", [argv0, "--width", "0"])
    with pytest.raises(SystemExit) as e:
        cli.parse_options()
    assert e.value.code == 2
    assert capsys.readouterr().err == f"{prog}: error: argument --width: must be in [1, 16384], got 0\n"


def test_info_runs_on_its_own(tmp_path):
    from raytracer.cli.options import check_combinations, parse_options
    from raytracer.errors import UserError

    with pytest.raises(UserError, match="--info: prints the OpenGL context and exits"):
        check_combinations(parse_options(["--info", "--output", str(tmp_path / "x.png")]))
