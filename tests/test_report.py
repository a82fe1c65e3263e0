"""Error against run time: the report tool end to end, the Monte Carlo error slope and the
truncation error of max_bounces against what the model predicts."""

from __future__ import annotations

import csv
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from raytracer.core.loader import parse_scene

ROOT = Path(__file__).resolve().parent.parent
pytestmark = pytest.mark.gl


def test_report_writes_csv_markdown_and_plot(tmp_path):
    scene = tmp_path / "s.toml"
    scene.write_text(
        "[render]\nmax_bounces = 2\n[[sphere]]\nposition = [0, 1, 0]\nradius = 1\ntransparency = 1\n"
        "[[light]]\nposition = [2, 4, 3]\nradius = 0.5\n[[plane]]\nposition = [0, 0, 0]\n"
    )
    out = tmp_path / "rep"
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "raytracer.report",
            "--scene",
            str(scene),
            "--out",
            str(out),
            "--width",
            "32",
            "--height",
            "24",
            "--max-spp",
            "2",
            "--reference-spp",
            "8",
            "--frames",
            "1",
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr
    rows = list(csv.DictReader(open(out / "report.csv")))
    knobs = {row["knob"] for row in rows}
    assert knobs == {"max_bounces", "spp", "precision", "cpu reference"}
    assert [int(row["max_bounces"]) for row in rows if row["knob"] == "max_bounces"] == [0, 1, 2]
    assert {row["precision"] for row in rows} == {"float32", "float64"}
    for row in rows:
        assert float(row["wall_ms"]) > 0 and np.isfinite(float(row["rmse"])) and float(row["flip"]) >= 0
    assert "Converged reference: float64 shader" in (out / "report.md").read_text()
    md = (out / "report.md").read_text()  # the OpenGL context the GPU rows ran on (docs/gpu.md)
    assert "OpenGL: backend " in md and "gl_renderer " in md and "glsl_version " in md and "software_rasterizer " in md
    assert (out / "error_vs_time.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_monte_carlo_error_falls_as_one_over_root_spp(render_gpu):
    s = parse_scene(
        {
            "camera": {"position": [0, 2, 3], "pitch": -35},
            "render": {"width": 48, "height": 32, "max_bounces": 1},
            "sphere": [{"position": [0, 0.6, 0], "radius": 0.6}],
            "plane": [{"position": [0, 0, 0]}],
            "light": [{"position": [0.5, 3, 0.5], "radius": 1.2}],
        }
    )
    converged = render_gpu(s, spp=2048, seed=99, jitter=False).astype(float)
    spps = np.array([1, 4, 16, 64])
    rmse = [np.sqrt(np.mean((render_gpu(s, spp=int(n), seed=1, jitter=False) - converged) ** 2)) for n in spps]
    slope = np.polyfit(np.log(spps), np.log(rmse), 1)[0]
    assert -0.6 < slope < -0.4, (slope, rmse)


def test_truncation_error_falls_with_max_bounces_as_the_model_predicts(render_gpu):
    # Clear glass in a uniform sky, seen head-on: the path still inside the sphere at depth m has weight
    # (1 - F) F^(m-1) with F = ((eta - 1)/(eta + 1))^2, and the model drops it: L_m = S (1 - (1 - F) F^(m-1)).
    sky, eta = 0.8, 1.5
    F = ((eta - 1) / (eta + 1)) ** 2
    for m in range(0, 7):
        s = parse_scene(
            {
                "camera": {"position": [0, 0, 4], "fov": 10},
                "sky": {"zenith": [sky] * 3, "horizon": [sky] * 3},
                "render": {"width": 5, "height": 5, "max_bounces": m, "ambient": 0.0},
                "sphere": [{"position": [0, 0, 0], "radius": 1, "transparency": 1, "ior": eta}],
            }
        )
        centre = render_gpu(s, prune=False)[2, 2, 0]
        predicted = 0.0 if m == 0 else sky * (1 - (1 - F) * F ** (m - 1))
        assert centre == pytest.approx(predicted, abs=2e-6), m


def test_shader_converged_reference_is_checked_against_the_cpu_reference(gl):
    """The check the report runs: the float64 shader agrees with the CPU reference at the crop's pixel
    centres, its converged crop agrees with an independent CPU estimate, and a wrong image is refused."""
    from raytracer.tools import bench_scenes as bs
    from raytracer.tools import report

    scene = bs.with_size(bs.full_featured(), 48, 32, 3)
    converged = report.converged_reference(scene, 32, 5, seed=0)
    check = report.check_reference(scene, converged, 32, 5, seed=0)
    assert check["exact_max_abs"] < 1e-6
    rows, cols = check["window"]
    assert (rows.stop - rows.start, cols.stop - cols.start) == (8, 12)
    ladder_rows = [{"crop_rmse": 0.05}]
    assert check["crop_rmse"] < 0.05 and "checked against the float64 CPU reference" in report.validate(
        check, ladder_rows, converged
    )
    with pytest.raises(report.ReferenceCheckError, match="smallest ladder rmse"):
        report.validate({**check, "crop_rmse": 0.06}, ladder_rows, converged)
    with pytest.raises(report.ReferenceCheckError, match="pixel centres"):
        report.validate({**check, "exact_max_abs": 0.01}, ladder_rows, converged)


def test_cpu_converged_reference_option(tmp_path):
    scene = tmp_path / "s.toml"
    scene.write_text("[render]\nmax_bounces = 1\n[[sphere]]\nposition = [0, 1, 0]\nradius = 1\n")
    out = tmp_path / "rep"
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "raytracer.report",
            "--scene",
            str(scene),
            "--out",
            str(out),
            "--width",
            "16",
            "--height",
            "12",
            "--max-spp",
            "1",
            "--reference-spp",
            "4",
            "--frames",
            "1",
            "--cpu-reference",
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr
    assert "Converged reference: float64 CPU reference" in (out / "report.md").read_text()


@pytest.mark.parametrize(
    "flags,problem",
    [
        (["--seed", "-5"], "--seed must be in [0, 4294967295], got -5"),
        (["--frames", "0"], "--reference-spp and --frames must be >= 1"),
        (["--reference-spp", "0"], "--reference-spp and --frames must be >= 1"),
        (["--max-bounces", "-1"], "--max-bounces (default: the scene's max_bounces) must be in [0, 28]"),
        (["--max-bounces", "29"], "the converged reference traces 4 more, got 29"),
        (["--farm", "--cpu-reference"], "--farm: renders the shader's converged reference"),
        (["--address", "auto"], "--address: needs --farm"),
    ],
)
def test_bad_flags_are_one_line_errors_before_anything_runs(tmp_path, capsys, flags, problem):
    """No traceback (a negative seed reached the reference's ValueError), no report of NaN times, no folder."""
    from raytracer.tools import report

    out = tmp_path / "rep"
    assert report.main(["--scene", str(ROOT / "scenes" / "default.toml"), "--out", str(out), *flags]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and problem in err and err.count("\n") == 1, err
    assert not out.exists()
