"""raytracer.farm on a real local Ray cluster (marker `cluster`: run apart with `pytest -m cluster`).

One session starts ray.init(num_cpus=2) with its temp and session folders inside pytest's tmp
folder (Ray's start-up, ~8-10 s here, is paid once) and shuts it down at the end.  A 24-frame
turntable runs on 2 CPU workers; one worker is SIGKILLed mid-run: every frame must exist once, no
temp file may be left, the frames must be bit-identical to a serial render, and the summary must
count the retry.

Deselected from the default run; CI runs it as its own step (.ci/run), where RAYTRACER_REQUIRE_RAY=1
turns a missing Ray into a failure instead of a skip.
"""

from __future__ import annotations

import os
import signal

import numpy as np
import pytest

from raytracer import jobs
from raytracer.errors import SceneError
from tests.test_jobs import SCENE

pytestmark = [pytest.mark.cluster, pytest.mark.gl]
FRAMES = 24


@pytest.fixture(scope="session")
def ray_cluster(tmp_path_factory):
    try:
        import ray
    except ImportError:
        message = "the cluster test needs Ray (pip install 'raytracer[ray]')"
        if os.environ.get("RAYTRACER_REQUIRE_RAY") == "1":
            pytest.fail(message)
        pytest.skip(message)
    import raytracer.farm as farm

    folder = tmp_path_factory.mktemp("ray")
    init = {"num_cpus": 2, "_temp_dir": str(folder), "include_dashboard": False, "log_to_driver": False}
    assert farm._connect(ray, None, init)  # retries a start that timed out under load
    node = ray.get_runtime_context().get_node_id()
    assert isinstance(node, str) and node and any(folder.glob("session_*"))
    yield ray
    ray.shutdown()


@pytest.fixture
def scene(tmp_path):
    path = tmp_path / "scene.toml"
    path.write_text(SCENE.replace("width = 16", "width = 32").replace("height = 12", "height = 24"))
    return path


def test_a_worker_killed_mid_run_loses_nothing_and_the_frames_equal_a_serial_render(ray_cluster, scene, tmp_path):
    import raytracer.farm as farm

    def plan(folder: str):
        return jobs.plan_frames(jobs.Turntable(FRAMES), tmp_path / folder, scene=scene, spp=8, suffix=".npy")

    jobs.run_jobs(plan("serial"))
    killed: list[int] = []

    def kill_one(p: farm.Progress) -> None:
        busy = [pid for pid in p.busy_pids if pid not in (-1, os.getpid())]
        if p.done >= 4 and not killed and busy:
            os.kill(busy[0], signal.SIGKILL)  # a worker with a job in flight
            killed.append(busy[0])

    summary = farm.run(plan("farm"), workers=2, progress=False, on_progress=kill_one)
    assert killed, "the test killed no worker"
    with pytest.raises(ProcessLookupError):
        os.kill(killed[0], 0)
    assert summary.jobs == FRAMES and summary.retries >= 1 and f"{summary.retries} retries" in summary.line()
    names = sorted(p.name for p in (tmp_path / "farm").iterdir())
    expected = sorted(
        [f"frame-{i:06d}.npy" for i in range(FRAMES)] + [f"frame-{i:06d}.npy.json" for i in range(FRAMES)]
    )
    assert names == expected, "every frame once, and no temp file"
    for i in range(FRAMES):
        a = np.load(tmp_path / "serial" / f"frame-{i:06d}.npy")
        b = np.load(tmp_path / "farm" / f"frame-{i:06d}.npy")
        assert np.array_equal(a.view(np.uint32), b.view(np.uint32)), f"frame {i} differs from the serial render"
    assert all(jobs.is_done(j) for j in plan("farm"))


def test_a_job_s_error_comes_back_typed_from_the_worker(ray_cluster, scene, tmp_path):
    import raytracer.farm as farm

    plan = jobs.plan_sweep(scene, {"sphere[0].ior": [1.2, 1.4]}, out=tmp_path / "s", suffix=".npy")
    scene.write_text(scene.read_text().replace("radius = 1.0", "radius = 0.5"))
    with pytest.raises(SceneError, match="changed since the plan"):
        farm.run(plan, workers=1, progress=False)


def test_the_report_s_converged_reference_on_the_farm_is_the_serial_merge_bit_for_bit(ray_cluster, scene, tmp_path):
    from raytracer.tools.report_farm import farm_converged_reference

    image = farm_converged_reference(str(scene), 16, 12, 8, 3, 11, tmp_path / "farm", None, 4)
    plan = jobs.plan_batches(
        scene, spp=8, batch=4, out=tmp_path / "serial" / "c.npy", seed=11, width=16, height=12,
        edits=(("render.max_bounces", 3),), double=True, prune=False,
    )  # fmt: skip
    jobs.run_jobs(plan)
    serial = jobs.merge_arrays([jobs.read_batch(j.output) for j in plan]).mean
    assert image.dtype == np.float64 and np.array_equal(image, serial)
    assert len(list((tmp_path / "farm" / "converged.npy.batches").glob("*.npy"))) == 2


def test_the_video_command_renders_a_flight_on_the_farm_and_encodes_it(ray_cluster, scene, tmp_path, capsys):
    import json

    from raytracer.farm.cli import main

    flight = [{"dt": 0.0, "events": [["resize", 32, 24]]}, {"dt": 0.1, "events": [["press", "forward"]]}]
    flight += [{"dt": 0.1}] * 4
    head = {"format": "raytracer-record", "version": 1, "width": 32, "height": 24, "scene": str(scene)}
    (tmp_path / "flight.jsonl").write_text("\n".join(json.dumps(x) for x in [head, *flight]) + "\n")
    argv = ["video", str(tmp_path / "flight.jsonl"), "--out", str(tmp_path / "frames"), "--spp", "2"]
    assert main([*argv, "--video", str(tmp_path / "flight.mp4"), "--workers", "2", "--no-progress"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("6 jobs (6 rendered") and "images/s on 2 workers, 0 retries" in out[0]
    assert out[1] == f"video {tmp_path / 'flight.mp4'}: 6 frames at 30 fps"
    assert sorted(p.name for p in (tmp_path / "frames").glob("*.png")) == [f"frame-{i:06d}.png" for i in range(6)]
    assert (tmp_path / "flight.mp4").stat().st_size > 0
