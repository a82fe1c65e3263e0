"""--replay F --video out.mp4: frame count and size against --output-dir, decoded with imageio-ffmpeg's
own reader; the bilinear upscale of reduced frames in closed form; the one-line errors, no partial file."""

from __future__ import annotations

import json
import sys

import imageio_ffmpeg
import numpy as np
import pytest
from PIL import Image

from raytracer.app.video import VideoWriter, default_fps, scale_as_shown
from tests.test_cli_replay import SCENE, record_lines, run
from tests.util import assert_one_line_error


def decode(path) -> tuple[dict, list[np.ndarray]]:
    reader = imageio_ffmpeg.read_frames(str(path))
    meta = next(reader)
    w, h = meta["size"]
    return meta, [np.frombuffer(f, np.uint8).reshape(h, w, 3) for f in reader]


@pytest.fixture
def flight(tmp_path):
    (tmp_path / "scene.toml").write_text(SCENE)
    frames = [{"dt": 0.0, "events": [["resize", 48, 32]]}, {"dt": 0.1, "events": [["press", "forward"]]}]
    frames += [{"dt": 0.1}] * 3 + [{"dt": 0.1, "events": [["release", "forward"], ["mouse", 30.0, 0.0]]}]
    frames += [{"dt": 0.1}] * 4
    (tmp_path / "r.jsonl").write_text(record_lines(frames))
    return tmp_path


@pytest.mark.gl
@pytest.mark.parametrize("size", [None, (47, 31)])  # the recorded even size (yuv420p), an odd one (yuv444p)
def test_the_video_holds_the_frames_output_dir_writes(flight, size):
    sized = ["--width", str(size[0]), "--height", str(size[1])] if size else []
    args = ["--scene", str(flight / "scene.toml"), "--replay", str(flight / "r.jsonl"), "--every", "2", *sized]
    r = run(*args, "--video", str(flight / "v.mp4"), "--output-dir", str(flight / "frames"))
    assert r.returncode == 0, r.stderr
    assert "100%" in r.stderr, "a progress bar on stderr"
    pngs = sorted((flight / "frames").iterdir())
    assert [p.name for p in pngs] == [f"frame-{i:06d}.png" for i in (0, 2, 4, 6, 8)]
    meta, video = decode(flight / "v.mp4")
    w, h = size or (48, 32)
    assert meta["codec"] == "h264" and meta["size"] == (w, h) and len(video) == len(pngs)
    assert meta["fps"] == pytest.approx(5 / 0.9, abs=0.01), "by default the video lasts as long as the flight"
    stills = [np.asarray(Image.open(p).convert("RGB")).astype(int) for p in pngs]
    errors = [
        np.abs(frame - still).mean() for frame, still in zip(video, stills, strict=True) if still.shape[:2] == (h, w)
    ]  # frames drawn in full; the others were traced smaller while moving
    # limited-range YUV and CRF 18 on 48x32 frames: 2.3 levels (of 255) measured; frames 0 and 8 see the
    # scene from two places: a video of other frames would miss by far more
    assert len(errors) == 3 and max(errors) < 3.0, errors
    assert np.abs(video[0] - stills[-1]).mean() > 4 * max(errors)
    alone = flight / "alone.mp4"  # --video without --output-dir, at a chosen rate
    assert run(*args, "--video", str(alone), "--fps", "24").returncode == 0
    meta, again = decode(alone)
    assert meta["fps"] == 24.0 and len(again) == len(video)
    assert sorted(p.name for p in flight.iterdir() if p.suffix == ".mp4") == ["alone.mp4", "v.mp4"], "no temp files"


def test_reduced_frames_are_scaled_up_as_gl_linear_shows_them():
    a, b = np.full((1, 1, 3), 0.2), np.full((1, 1, 3), 1.0)
    wide = scale_as_shown(np.concatenate([a, b], axis=1), (4, 1))[0, :, 0]
    # texel centres at x = 0.25 and 0.75 of the row: the output pixels sit at 1/8, 3/8, 5/8, 7/8
    assert np.allclose(wide, [0.2, 0.2 + 0.25 * 0.8, 0.2 + 0.75 * 0.8, 1.0])
    same = np.random.default_rng(1).random((5, 7, 3))
    assert np.allclose(scale_as_shown(same, (7, 5)), same)


def test_the_default_rate_makes_the_video_as_long_as_the_flight():
    assert default_fps(30, 1.0) == 30.0 and default_fps(5, 0.9) == pytest.approx(5.556)
    assert default_fps(0, 1.0) == default_fps(3, 0.0) == 30.0 and default_fps(10**6, 1.0) == 240.0


def test_a_video_ffmpeg_fails_to_write_is_an_error_not_an_empty_file(tmp_path):
    from raytracer.errors import UserError

    writer = VideoWriter(tmp_path / "v.mp4", (16, 8), 1e-9, progress=False)  # ffmpeg refuses a rate of 0/1
    writer.write(np.zeros((8, 16, 3), np.float32))  # a frame this small fits in the pipe: no broken pipe
    with pytest.raises(UserError, match="ffmpeg wrote no video"):
        writer.finish()
    assert list(tmp_path.iterdir()) == []


def test_an_aborted_video_leaves_no_file(tmp_path):
    writer = VideoWriter(tmp_path / "v.mp4", (16, 8), 10.0, progress=False)
    writer.write(np.zeros((8, 16, 3), np.float32))
    writer.abort()
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "extra,needles",
    [
        (["--video", "no/such/dir/v.mp4"], ["no/such/dir/v.mp4", "--video", "does not exist"]),
        (["--video", "v.avi"], ["--video", ".mp4"]),
        (["--video", "."], ["--video"]),
        (["--video", "v.mp4", "--fps", "0"], ["--fps"]),
        (["--video", "v.mp4", "--fps", "fast"], ["--fps", "fast"]),
        (["--video", "v.mp4", "--fps", "nan"], ["--fps"]),
        (["--video", "v.mp4", "--fps", "1e-9"], ["--fps", "0.01"]),  # ffmpeg got 0/1: an empty video, exit 0
        (["--fps", "30"], ["--fps", "--video"]),
    ],
)
def test_bad_video_flags_exit_2_with_one_line_and_write_nothing(flight, extra, needles):
    before = sorted(flight.iterdir())
    assert_one_line_error(run("--scene", "scene.toml", "--replay", "r.jsonl", *extra, cwd=flight), 2, *needles)
    assert sorted(flight.iterdir()) == before


@pytest.mark.parametrize("module,package", [("imageio_ffmpeg", "imageio-ffmpeg"), ("tqdm", "tqdm")])
def test_a_missing_package_of_the_video_extra_is_named_before_anything_is_written(
    tmp_path, monkeypatch, module, package
):
    from raytracer.app.video import check_video_path
    from raytracer.errors import UserError

    monkeypatch.setitem(sys.modules, module, None)  # without tqdm the writer left its temporary file behind
    with pytest.raises(UserError, match=f"needs the {package} package"):
        check_video_path(tmp_path / "v.mp4")
    assert list(tmp_path.iterdir()) == []


def test_a_recording_that_changes_size_needs_one_size_for_the_video(flight):
    lines = (flight / "r.jsonl").read_text().splitlines()
    lines.append(json.dumps({"dt": 0.1, "events": [["resize", 64, 40]]}))
    (flight / "r.jsonl").write_text("\n".join(lines) + "\n")
    assert_one_line_error(
        run("--scene", "scene.toml", "--replay", "r.jsonl", "--video", "v.mp4", cwd=flight),
        2,
        "48x32 to 64x40",
        "--width",
    )
    assert not (flight / "v.mp4").exists()
