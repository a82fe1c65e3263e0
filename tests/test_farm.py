"""raytracer.farm without a cluster: the EGL device a Ray GPU worker picks (faked device lists), typed
errors as strings across the process boundary, and `python -m raytracer.farm` with --shard (no engine)."""

from __future__ import annotations

import json
import pickle
from pathlib import Path

import numpy as np
import pytest

from raytracer import jobs
from raytracer.core.image_io import srgb_decode
from raytracer.errors import GLEnvironmentError, RaytracerError, SceneError, UserError
from raytracer.farm import Summary, _typed, _Worker
from raytracer.farm.cli import main
from raytracer.gl.egl_device import Device, device_for_cuda
from tests.test_jobs import SCENE

NV = ("EGL_NV_device_cuda", "EGL_EXT_device_drm")
SOFTWARE = Device(3, ("EGL_MESA_device_software",))


def test_the_worker_s_gpu_is_the_egl_device_whose_cuda_ordinal_is_0():
    # EGL's order is not CUDA's: CUDA 0 (the one CUDA_VISIBLE_DEVICES leaves visible) is EGL device 2
    devices = [Device(0, NV, cuda=1), Device(1, ("EGL_EXT_device_drm",)), Device(2, NV, cuda=0), SOFTWARE]
    assert device_for_cuda(devices, "5", None) == (2, None)
    assert device_for_cuda(devices, "GPU-3f2a", 1) == (2, None)  # a UUID works as well: the ordinal is relative
    # no variable (a CPU worker, a plain run) or an empty one: --gpu stands, nothing said
    assert device_for_cuda(devices, None, 1) == (1, None)
    assert device_for_cuda(devices, "", None) == (None, None)


def test_without_a_cuda_attribute_gpu_stands_with_a_warning():
    mesa = [Device(0, ("EGL_EXT_device_drm",)), SOFTWARE]
    gpu, warning = device_for_cuda(mesa, "1", 0)
    assert gpu == 0 and "CUDA_VISIBLE_DEVICES=1" in warning and "EGL device 0 (--gpu)" in warning
    gpu, warning = device_for_cuda(mesa, "0", None)
    assert gpu is None and "EGL's default device order" in warning
    # an NVIDIA list whose CUDA ordinals are not relative (no device reports 0) falls back too
    assert device_for_cuda([Device(0, NV, cuda=4)], "4", None)[1] is not None


def test_typed_errors_cross_the_process_boundary_as_strings(tmp_path):
    scene = tmp_path / "s.toml"
    scene.write_text(SCENE)
    (job,) = jobs.plan_sweep(scene, {"sphere[0].ior": [1.5]}, out=tmp_path / "o")
    scene.write_text(SCENE.replace("radius = 1.0", "radius = 2.0"))  # the file changed since the plan
    worker = _Worker("surfaceless", None)  # the actor's body, here in-process
    try:
        result = worker.run(job)
    finally:
        worker.runner.close()
    wire = pickle.loads(pickle.dumps(result))  # what Ray sends: plain data
    assert set(wire["error"]) == {"type", "message", "key", "problem"}
    assert all(isinstance(v, (str, type(None))) for v in wire["error"].values())
    error = _typed(wire["error"])
    assert type(error) is SceneError and "changed since the plan" in str(error)
    assert type(_typed({"type": "GLEnvironmentError", "message": "no EGL"})) is GLEnvironmentError
    assert type(_typed({"type": "os.system", "message": "x"})) is RaytracerError  # only the project's classes


def test_the_summary_line_names_jobs_seconds_rate_and_retries():
    s = Summary(jobs=24, rendered=20, seconds=4.0, retries=1, startup_seconds=9.5, workers=2)
    line = s.line()
    assert "24 jobs" in line and "20 rendered" in line and "6.00 images/s" in line and "1 retries" in line
    assert "start-up 9.50 s" in line and s.images_per_second == 6.0


def test_srgb_decode_inverts_the_png_encoding_exactly():
    from raytracer.core.image_io import to_srgb8

    values = np.arange(256, dtype=np.uint8).reshape(16, 16, 1).repeat(3, axis=2)
    assert np.array_equal(to_srgb8(srgb_decode(values)), values)


@pytest.fixture
def scene(tmp_path):
    path = tmp_path / "scene.toml"
    path.write_text(SCENE)
    return path


@pytest.mark.parametrize(
    "argv, words",
    [
        (["batches", "{s}", "--spp", "8", "--batch", "1", "--out", "{d}/b.npy", "--shard", "0/1"], ["batch: must be"]),
        (["sweep", "{s}", "--param", "sphere[7].ior=1,2", "--out", "{d}/s", "--shard", "0/1"], ["sphere[7].ior"]),
        (["sweep", "{s}", "--param", "sphere[0].ior=1:2", "--out", "{d}/s", "--shard", "0/1"], ["START:STOP:COUNT"]),
        (["turntable", "{s}", "--out", "{d}/f", "--shard", "2/2"], ["--shard: must be I/N"]),
        (["turntable", "{d}/none.toml", "--out", "{d}/f", "--shard", "0/1"], ["none.toml"]),
        (["video", "{d}/none.jsonl", "--out", "{d}/f", "--shard", "0/1"], ["none.jsonl", "no such file"]),
        (["batches", "{s}", "--spp", "8", "--batch", "2", "--out", "{d}/b.gif"], ["--out", "unknown image type"]),
        (["turntable", "{s}", "--out", "{d}/f", "--video", "{d}/v.avi"], ["--video", ".mp4"]),
        (["turntable", "{s}", "--frames", "0", "--out", "{d}/f"], ["--frames"]),
        (["turntable", "{s}", "--out", "{d}/f", "--video", "{d}/v.mp4", "--fps", "nan"], ["--fps"]),
        (["turntable", "{s}", "--out", "{d}/f", "--video", "{d}/v.mp4", "--fps", "0"], ["--fps"]),
        (["turntable", "{s}", "--out", "{s}", "--shard", "0/1"], ["--out", "is a file, not a folder"]),
        (["sweep", "{s}", "--param", "sphere[0].ior=1,2", "--out", "{s}/s", "--shard", "0/1"], ["--out", "is a file"]),
    ],
)
def test_bad_input_is_one_line_and_exit_2(scene, tmp_path, capsys, argv, words):
    argv = [a.format(s=scene, d=tmp_path) for a in argv]
    try:
        code = main(argv)
    except SystemExit as e:  # argparse's own errors
        code = e.code
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and all(w in err for w in words), err


@pytest.mark.gl
def test_shards_on_the_command_line_make_the_serial_set_and_the_video(scene, tmp_path, capsys):
    base = ["turntable", str(scene), "--frames", "5", "--spp", "2", "--no-progress"]
    assert main([*base, "--out", str(tmp_path / "serial"), "--shard", "0/1"]) == 0
    for i in range(3):
        flags = ["--out", str(tmp_path / "sharded"), "--shard", f"{i}/3", "--video", str(tmp_path / "v.mp4")]
        assert main([*base, *flags]) == 0
    out = capsys.readouterr().out
    assert "shard 2/3: 1 jobs" in out and "video " in out.splitlines()[-1]
    serial = {p.name: p.read_bytes() for p in (tmp_path / "serial").iterdir()}
    sharded = {p.name: p.read_bytes() for p in (tmp_path / "sharded").iterdir()}
    assert serial == sharded and len(serial) == 10
    assert (tmp_path / "v.mp4").stat().st_size > 0
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp") or p.name.startswith(".")]


def test_a_video_reads_back_exr_frames_as_the_linear_floats_written(tmp_path):
    from raytracer.core.image_io import write_image
    from raytracer.farm.cli import _frame

    image = np.random.default_rng(3).uniform(0.0, 4.0, (5, 7, 3)).astype(np.float32)  # above 1: no clamp
    write_image(tmp_path / "frame-000000.exr", image, flag="test")
    assert np.array_equal(_frame(str(tmp_path / "frame-000000.exr")), image)
    (tmp_path / "frame-000001.exr").write_bytes(b"not an exr")
    with pytest.raises(UserError, match="frame-000001.exr: cannot read the frame"):
        _frame(str(tmp_path / "frame-000001.exr"))


@pytest.mark.gl
def test_exr_frames_make_the_video_and_hold_the_npy_frames_pixels(scene, tmp_path, capsys):
    base = ["turntable", str(scene), "--frames", "2", "--spp", "2", "--no-progress", "--shard", "0/1"]
    assert main([*base, "--out", str(tmp_path / "npy"), "--suffix", ".npy"]) == 0
    assert main([*base, "--out", str(tmp_path / "exr"), "--suffix", ".exr", "--video", str(tmp_path / "v.mp4")]) == 0
    assert "video " in capsys.readouterr().out.splitlines()[-1] and (tmp_path / "v.mp4").stat().st_size > 0
    from raytracer.farm.cli import _frame

    for i in range(2):
        exr = _frame(str(tmp_path / "exr" / f"frame-{i:06d}.exr"))
        assert np.array_equal(exr, np.load(tmp_path / "npy" / f"frame-{i:06d}.npy"))


@pytest.mark.gl
def test_batches_on_the_command_line_merge_when_the_last_shard_ends(scene, tmp_path, capsys):
    out = tmp_path / "big.pfm"
    for i in range(2):
        argv = ["batches", str(scene), "--spp", "8", "--batch", "2", "--seed", "1", "--out", str(out)]
        assert main([*argv, "--shard", f"{i}/2", "--no-progress"]) == 0
        lines = capsys.readouterr().out.splitlines()
        assert ("2 of 4 batches done" in lines[-1]) if i == 0 else ("merged 4 batches" in lines[-1])
    plan = jobs.plan_batches(scene, spp=8, batch=2, out=out, seed=1)
    from raytracer.core.image_io import read_pfm

    assert np.array_equal(read_pfm(out), jobs.merge_batches([j.output for j in plan]))
    assert read_pfm(jobs.variance_path(out)).shape == (12, 16, 3)
    side = json.loads(Path(plan[3].output + ".json").read_text())
    assert (side["first_sample"], side["spp"]) == (6, 2)


def test_run_refuses_what_is_not_a_plan():
    import raytracer.farm as farm

    with pytest.raises(UserError, match="raytracer.jobs.Job"):
        farm.run(["frame-1"])
    assert farm.run([]).jobs == 0


def test_the_worker_reads_cuda_visible_devices_and_the_egl_list(monkeypatch):
    from raytracer.gl import egl_device

    listed = [Device(0, NV, cuda=1), Device(1, NV, cuda=0)]
    monkeypatch.setattr(egl_device, "enumerate_devices", lambda: listed)
    monkeypatch.setenv("CUDA_VISIBLE_DEVICES", "7")
    assert egl_device.gpu_for_this_process(None) == (1, None)
    monkeypatch.delenv("CUDA_VISIBLE_DEVICES")
    monkeypatch.setattr(egl_device, "enumerate_devices", lambda: pytest.fail("no variable: EGL is not asked"))
    assert egl_device.gpu_for_this_process(0) == (0, None)


def test_a_run_that_fails_still_removes_the_temp_files_its_killed_workers_left(tmp_path, monkeypatch):
    import raytracer.farm as farm

    scene = tmp_path / "s.toml"
    scene.write_text(SCENE)
    plan = jobs.plan_frames(jobs.Turntable(2), tmp_path / "f", scene=scene)
    (tmp_path / "f").mkdir()
    left = tmp_path / "f" / ".frame-000001.png.k3j9.tmp"

    class FakeRay:  # the part of Ray run() touches once the cluster is up
        def kill(self, actor, no_restart=True):
            pass

    def mid_run(*args):  # a worker was SIGKILLed mid-write, then a job's error ends the run
        left.write_bytes(b"half a png")
        raise farm.FarmError("job frame-000000: its worker died 4 times")

    monkeypatch.setattr(farm, "_ray", FakeRay)
    monkeypatch.setattr(farm, "_connect", lambda ray, address, init: False)
    monkeypatch.setattr(farm, "_worker_count", mid_run)
    with pytest.raises(farm.FarmError, match="died 4 times"):
        farm.run(plan, progress=False)
    assert not left.exists()


def test_another_ray_error_while_fetching_a_result_is_one_farm_error(tmp_path):
    import types

    import raytracer.farm as farm

    class RayError(Exception):
        pass

    class ObjectLostError(RayError):  # as Ray raises when a result's node died before it was fetched
        pass

    exceptions = types.SimpleNamespace(
        RayError=RayError,
        ObjectLostError=ObjectLostError,
        RayActorError=type("RayActorError", (RayError,), {}),
        RayTaskError=type("RayTaskError", (RayError,), {}),
    )

    class Actor:
        run = types.SimpleNamespace(remote=lambda job: ("ref", job.key))

    class FakeRay:
        def __init__(self):
            self.exceptions = exceptions

        def wait(self, refs, num_returns=1, timeout=None):
            return refs[:1], refs[1:]

        def get(self, ref, timeout=None):
            raise ObjectLostError("the object was lost: its node died")

        def cancel(self, ref, force=False):
            pass

    scene = tmp_path / "s.toml"
    scene.write_text(SCENE)
    plan = jobs.plan_frames(jobs.Turntable(2), tmp_path / "f", scene=scene)
    actor = Actor()
    with pytest.raises(farm.FarmError, match="frame-000000: ObjectLostError: the object was lost"):
        farm._loop(FakeRay(), [actor], {actor: 1}, plan, Summary(), 3, False, None, 60.0)


def test_an_address_nobody_listens_on_is_one_farm_error_at_once(tmp_path, monkeypatch):
    import socket

    import raytracer.farm as farm

    with socket.socket() as s:  # a port that was free a moment ago: nothing listens on it now
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]

    class FakeRay:
        def is_initialized(self):
            return False

        def init(self, **kwargs):  # the real one retries an unreachable address for minutes
            pytest.fail("ray.init was called")

    scene = tmp_path / "s.toml"
    scene.write_text(SCENE)
    plan = jobs.plan_frames(jobs.Turntable(1), tmp_path / "f", scene=scene)
    monkeypatch.setattr(farm, "_ray", FakeRay)
    for address in (f"127.0.0.1:{port}", f"ray://127.0.0.1:{port}"):
        with pytest.raises(farm.FarmError, match=f"--address {address}: cannot connect"):
            farm.run(plan, address=address, progress=False)
