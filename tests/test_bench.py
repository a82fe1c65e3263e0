"""The benchmark's fixed scenes and its command line (GL-free); timings are measured, never asserted."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from raytracer.gpu.shader_source import BVH_MIN_SPHERES
from raytracer.gpu.timer import paired_ratio
from raytracer.tools import bench, bench_scenes

from .util import assert_one_line_error

ROOT = Path(__file__).resolve().parent.parent


def test_profile_stages_add_one_thing_at_a_time():
    stages = dict(bench_scenes.profile_stages())
    sky, objects, lit, mb1, full = stages.values()
    default = bench_scenes.default_scene()
    assert not (sky.spheres or sky.planes or sky.lights)
    assert objects.spheres == default.spheres and objects.planes == default.planes and not objects.lights
    assert objects.render.max_bounces == lit.render.max_bounces == 0 and lit.lights == default.lights
    assert mb1.render.max_bounces == 1 and full.render.max_bounces == default.render.max_bounces
    assert all((s.render.width, s.render.height) == (1200, 800) for s in stages.values())


def test_the_bvh_threshold_is_the_measured_break_even():
    """BVH_MIN_SPHERES against the committed crossover measurement (docs/data/crossover.json): the
    array path was faster at every count up to it, the BVH at every count past it."""
    rows = json.loads((ROOT / "docs" / "data" / "crossover.json").read_text())
    assert [r["spheres"] for r in rows] == list(bench.CROSSOVER_COUNTS)
    assert all(r["faster"] == ("arrays" if r["spheres"] <= BVH_MIN_SPHERES else "bvh") for r in rows), rows


def test_scene_and_suite_together_are_a_usage_error(capsys):
    with pytest.raises(SystemExit) as e:
        bench.main(["--scene", "scenes/default.toml", "--suite", "profile"])
    assert e.value.code == 2 and "--suite profile" in capsys.readouterr().err


def test_unknown_suite_is_a_usage_error(capsys):
    with pytest.raises(SystemExit) as e:
        bench.main(["--suite", "nope"])
    assert e.value.code == 2 and "invalid choice" in capsys.readouterr().err


def test_the_performance_tables_are_the_committed_data():
    """docs/performance.md's tables are rendered from docs/data/*.json (python -m tests.perf_figures):
    rendering them again changes nothing, so no table drifts from its measurement."""
    from tests import perf_figures

    text = perf_figures.DOC.read_text(encoding="utf-8")
    assert perf_figures.render_tables(text) == text


def test_no_timed_frames_is_a_usage_error(capsys):
    with pytest.raises(SystemExit) as e:
        bench.main(["--frames", "0"])
    assert e.value.code == 2 and "--frames: at least 1" in capsys.readouterr().err


def test_an_unwritable_json_path_fails_before_measuring(tmp_path):
    """One line, exit 2, and no measuring first: the folder check comes before the context opens."""
    missing = tmp_path / "no-such-folder" / "rows.json"
    result = subprocess.run(
        [sys.executable, "-m", "raytracer.bench", "--suite", "probes", "--json", str(missing)],
        capture_output=True,
        text=True,
        timeout=60,
        env={**os.environ, "RAYTRACER_GL_BACKEND": "no-such-backend"},
    )
    assert_one_line_error(result, 2, "rows.json", "--json", "does not exist")
    assert not missing.parent.exists()


def test_the_paired_ratio_cancels_a_slow_phase_that_hits_both_series():
    """Frames taken in turn: a phase in which the machine runs 3x slower scales both series' frames alike,
    so the frame-by-frame ratios (1.1, 1.2, 1.05) stay, while the ratio of the medians moves to 1.05."""
    times, base = np.array([11.0, 12.0, 10.5]), np.array([10.0, 10.0, 10.0])
    slow = np.array([1.0, 3.0, 3.0])
    assert paired_ratio(times, base) == pytest.approx((1.1, 1.075, 1.15))  # numpy's linear quartiles
    assert paired_ratio(times * slow, base * slow) == pytest.approx(paired_ratio(times, base))
    assert np.median(times * slow) / np.median(base * slow) == pytest.approx(1.05)


def test_the_paired_ratio_wants_two_series_of_one_length():
    with pytest.raises(ValueError, match="same nonzero length"):
        paired_ratio(np.ones(3), np.ones(4))
    with pytest.raises(ValueError, match="same nonzero length"):
        paired_ratio(np.ones(0), np.ones(0))
