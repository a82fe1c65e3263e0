"""Exposure and tone map on the way out: .png and F12 take them, .npy/.pfm/.exr stay linear, bad values are one
line (exit 2), and an F12 sidecar's headless arguments render its PNG again bit for bit."""

from __future__ import annotations

import json

import numpy as np
import pytest
from PIL import Image

from raytracer.core import tonemap
from raytracer.core.image_io import srgb_encode, to_srgb8
from tests.test_cli import ROOT, SMALL, run
from tests.util import assert_one_line_error


@pytest.mark.gl
def test_cli_png_takes_exposure_and_tone_map_and_npy_stays_linear(tmp_path):
    png, npy, plain = tmp_path / "a.png", tmp_path / "a.npy", tmp_path / "plain.npy"
    for out in (png, npy):
        r = run("--output", str(out), *SMALL, "--exposure", "1.5", "--tone-map", "agx")
        assert r.returncode == 0, r.stderr
    assert run("--output", str(plain), *SMALL).returncode == 0
    linear = np.load(npy)
    assert np.array_equal(linear, np.load(plain)), "the .npy holds radiance, untouched by the display settings"
    want = np.floor(srgb_encode(tonemap.agx(linear.astype(np.float64) * 2.0**1.5)) * 255.0 + 0.5)
    assert np.array_equal(np.asarray(Image.open(png).convert("RGB")), want.astype(np.uint8))


@pytest.mark.parametrize(
    "args,needles",
    [
        (["--exposure", "21"], ["--exposure", "[-20, 20]"]),
        (["--exposure", "nan"], ["--exposure", "finite"]),
        (["--tone-map", "filmic"], ["--tone-map", "filmic"]),
    ],
)
def test_bad_display_flags_exit_2_with_one_line(tmp_path, args, needles):
    assert_one_line_error(run(*args, "--output", str(tmp_path / "x.png")), 2, *needles)
    assert not (tmp_path / "x.png").exists()


@pytest.mark.parametrize(
    "line,needles",
    [
        ("exposure = -20.5", ["render.exposure", "[-20, 20]"]),
        ('tone_map = "filmic"', ["render.tone_map", "unknown tone map", "aces"]),
        ("tone_map = 3", ["render.tone_map", "must be a string"]),
    ],
)
def test_bad_render_keys_exit_2_naming_file_and_key(tmp_path, line, needles):
    scene = tmp_path / "s.toml"
    scene.write_text(f"[render]\n{line}\n")
    assert_one_line_error(run("--scene", str(scene), "--output", str(tmp_path / "x.png")), 2, "s.toml", *needles)
    assert not (tmp_path / "x.png").exists()


@pytest.mark.gl
def test_f12_headless_arguments_carry_the_display_and_render_the_same_png(tmp_path):
    """The sidecar of a screenshot taken with exposure and a tone map: its headless command writes the same PNG."""
    import dataclasses

    import raytracer
    from raytracer.app.frame_output import save
    from raytracer.cli import build_parser

    scene = raytracer.load_scene(ROOT / "scenes" / "default.toml")
    scene = dataclasses.replace(scene, render=dataclasses.replace(scene.render, exposure=0.75, tone_map="neutral"))
    scene = scene.with_overrides(40, 24)
    with raytracer.Renderer(scene) as r:
        image = r.render(spp=1, progressive=True)
    state = {
        "position": list(scene.camera.position),
        "yaw": scene.camera.yaw,
        "pitch": scene.camera.pitch,
        "light_time": 0.0,
        "width": 40,
        "height": 24,
        "view": "shaded",
        "samples": 1,
        "seed": 0,
        "exposure": 0.75,
        "tone_map": "neutral",
    }
    path = save(tmp_path, image, state, ("--scene", str(ROOT / "scenes" / "default.toml")))
    side = json.loads(path.with_suffix(".json").read_text())
    args = build_parser().parse_args(side["headless"])
    assert (args.exposure, args.tone_map) == (0.75, "neutral")
    r = run(*side["headless"])
    assert r.returncode == 0, r.stderr
    shot = np.asarray(Image.open(path))
    assert np.array_equal(np.asarray(Image.open(args.output)), shot)
    assert np.array_equal(shot, to_srgb8(image, 0.75, "neutral"))
    assert not np.array_equal(shot, to_srgb8(image)), "the display settings changed the picture"
