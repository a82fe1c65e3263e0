"""raytracer.jobs without an engine: plans, hashes, skip-if-done, atomic writes, merges, shards."""

from __future__ import annotations

import itertools
import json
import os
import random
from pathlib import Path

import numpy as np
import pytest

import raytracer
from raytracer import jobs
from raytracer.errors import SceneError, UserError
from raytracer.jobs import Batch, Job, JobRunner

ROOT = Path(__file__).resolve().parent.parent
SCENE = """\
[camera]
position = [0.0, 1.6, 6.0]
yaw = -90.0
pitch = -8.0
[render]
width = 16
height = 12
max_bounces = 2
[[sphere]]
position = [0.0, 1.0, 0.0]
radius = 1.0
transparency = 0.5
ior = 1.5
[[plane]]
position = [0.0, 0.0, 0.0]
checker_color = [0.2, 0.2, 0.2]
[[light]]
position = [4.0, 5.0, 3.0]
radius = 0.5
"""
U = 2.0**-24


@pytest.fixture
def scene(tmp_path):
    path = tmp_path / "scene.toml"
    path.write_text(SCENE)
    return path


def files(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def test_a_job_is_plain_frozen_picklable_data_and_its_hash_covers_the_pixels(scene):
    import pickle

    (job,) = jobs.plan_sweep(scene, {"sphere[0].ior": [1.25]}, out=scene.parent / "o")
    assert pickle.loads(pickle.dumps(job)) == job
    with pytest.raises(AttributeError):
        job.spp = 2  # frozen
    import dataclasses

    for change in ({"spp": 2}, {"seed": 1}, {"first_sample": 3}, {"time": 0.5}, {"width": 8}, {"view": "normals"}):
        assert dataclasses.replace(job, **change).content_hash != job.content_hash, change
    assert dataclasses.replace(job, edits=(("sphere[0].ior", 1.3),)).content_hash != job.content_hash
    assert dataclasses.replace(job, output="elsewhere.png").content_hash == job.content_hash  # the path is not content
    # the image hash ignores the sample range (batches of one image share it), not the seed
    assert dataclasses.replace(job, spp=4, first_sample=8).image_hash == job.image_hash
    assert dataclasses.replace(job, seed=9).image_hash != job.image_hash


def test_the_scene_hash_changes_with_the_file_and_a_changed_scene_is_refused(scene):
    (job,) = jobs.plan_batches(scene, spp=2, batch=2, out=scene.parent / "big.npy")
    assert job.scene_hash == jobs.scene_hash(scene)
    scene.write_text(SCENE.replace("radius = 1.0", "radius = 0.9"))
    assert jobs.scene_hash(scene) != job.scene_hash
    with pytest.raises(SceneError, match="changed since the plan"):
        JobRunner().scene_of(job)


def test_plans_are_deterministic_and_typed_errors_name_the_problem(scene, tmp_path):
    a = jobs.plan_batches(scene, spp=10, batch=4, out=tmp_path / "big.npy")
    assert a == jobs.plan_batches(scene, spp=10, batch=4, out=tmp_path / "big.npy")
    assert [(j.first_sample, j.spp) for j in a] == [(0, 4), (4, 4), (8, 2)]
    assert len({j.output for j in a}) == 3 and all(Path(j.output).parent.name == "big.npy.batches" for j in a)
    sweep = jobs.plan_sweep(scene, {"sphere[0].ior": [1.0, 1.5, 2.0], "render.max_bounces": [1, 3]}, out=tmp_path)
    assert [j.edits for j in sweep[:3]] == [
        (("sphere[0].ior", 1.0), ("render.max_bounces", 1)),
        (("sphere[0].ior", 1.0), ("render.max_bounces", 3)),
        (("sphere[0].ior", 1.5), ("render.max_bounces", 1)),
    ]
    assert len(sweep) == 6 and len({j.content_hash for j in sweep}) == 6
    for bad, match in (
        (lambda: jobs.plan_batches(scene, spp=8, batch=1, out="x.npy"), "batch: must be >= 2"),
        (lambda: jobs.plan_batches(scene, spp=8, batch=9, out="x.npy"), "more than spp"),
        (lambda: jobs.plan_batches(scene, spp=0, batch=1, out="x.npy"), "spp: must be an integer >= 1"),
        (lambda: jobs.plan_sweep(scene, {"sphere[3].ior": [1.0]}, out="s"), "sphere\\[3\\].ior"),
        (lambda: jobs.plan_sweep(scene, {"sphere[0].ior": [-1.0]}, out="s"), "sphere\\[0\\].ior"),
        (lambda: jobs.plan_sweep(scene, {}, out="s"), "grid"),
        (lambda: jobs.plan_frames(jobs.Turntable(4), "f"), "turntable needs the scene"),
        (lambda: jobs.plan_frames(jobs.Turntable(4), "f", scene=scene, suffix=".gif"), "suffix"),
        (lambda: jobs.parse_shard("3/3"), "--shard: must be I/N"),
        (lambda: jobs.parse_shard("a/b"), "--shard"),
        (lambda: jobs.parse_param("sphere[0].ior=1:2"), "START:STOP:COUNT"),
        (lambda: jobs.parse_param("sphere[0].ior=1:x:3"), "'x' is not a number"),
    ):
        with pytest.raises(UserError, match=match):
            bad()


def test_parse_param_spaces_values_evenly_with_both_ends():
    key, values = jobs.parse_param("sphere[0].ior=1.0:2.0:11")
    assert key == "sphere[0].ior" and len(values) == 11 and values[0] == 1.0 and values[-1] == 2.0
    assert np.allclose(np.diff(values), 0.1, rtol=0, atol=1e-15)
    assert jobs.parse_param("render.max_bounces=1:5:5") == ("render.max_bounces", [1, 2, 3, 4, 5])
    assert jobs.parse_param("render.indirect=true,false") == ("render.indirect", [True, False])


def test_turntable_cameras_sit_on_the_circle_and_face_the_axis(scene):
    cams = jobs.Turntable(8).cameras(raytracer.load_scene(scene))
    for cam in cams:
        x, y, z = cam.position
        assert np.hypot(x, z) == pytest.approx(6.0) and y == 1.6
        yaw = np.radians(cam.yaw)
        forward = np.array([np.cos(yaw), np.sin(yaw)])  # (x, z) of forward at pitch 0
        assert forward @ (-np.array([x, z]) / 6.0) == pytest.approx(1.0)


@pytest.mark.gl
def test_running_twice_never_renders_twice_and_leaves_no_temp_file(scene, tmp_path):
    plan = jobs.plan_frames(jobs.Turntable(3), tmp_path / "f", scene=scene, suffix=".npy", spp=2)
    with JobRunner() as runner:
        first = jobs.run_jobs(plan, runner)
        before = {p: os.stat(p).st_mtime_ns for p in (tmp_path / "f").iterdir()}
        second = jobs.run_jobs(plan, runner)
        assert runner.rendered == 3
    assert [r.rendered for r in first] == [True] * 3 and [r.rendered for r in second] == [False] * 3
    assert {p: os.stat(p).st_mtime_ns for p in (tmp_path / "f").iterdir()} == before
    assert sorted(files(tmp_path / "f")) == sorted(
        [f"frame-{i:06d}.npy" for i in range(3)] + [f"frame-{i:06d}.npy.json" for i in range(3)]
    )
    side = json.loads((tmp_path / "f" / "frame-000001.npy.json").read_text())
    assert side["hash"] == plan[1].content_hash and side["spp"] == 2
    # a job whose sidecar is missing (killed between the two writes) or holds another hash runs again
    (tmp_path / "f" / "frame-000001.npy.json").unlink()
    (tmp_path / "f" / "frame-000002.npy.json").write_text('{"hash": "other"}')
    assert [r.rendered for r in jobs.run_jobs(plan)] == [False, True, True]
    # and the frames are the API's renders bit for bit
    s = raytracer.load_scene(scene)
    with raytracer.Renderer(s) as r:
        for job in plan:
            assert np.array_equal(np.load(job.output), r.render(camera=job.camera, spp=2))


def test_stale_temp_files_of_the_plan_go_and_others_stay(scene, tmp_path):
    plan = jobs.plan_frames(jobs.Turntable(2), tmp_path, scene=scene, suffix=".npy")
    stale = [tmp_path / ".frame-000000.npy.x1y2.tmp", tmp_path / ".frame-000001.npy.json.abc.tmp"]
    other = [tmp_path / ".frame-000009.npy.q.tmp", tmp_path / "keep.tmp", tmp_path / "frame-000000.npy"]
    for p in stale + other:
        p.write_bytes(b"x")
    assert jobs.stale_temp_files(plan) == sorted(stale)
    assert jobs.clean_stale(plan) == 2
    assert all(not p.exists() for p in stale) and all(p.exists() for p in other)


def test_a_failed_write_leaves_nothing_and_is_a_user_error(scene, tmp_path, monkeypatch):
    (job,) = jobs.plan_sweep(scene, {"sphere[0].ior": [1.2]}, out=tmp_path / "s", suffix=".npy")
    job = Job(**{**job.__dict__, "renderer": "reference"})

    def full(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "replace", full)
    with pytest.raises(UserError, match="No space left"):
        jobs.run_job(job, JobRunner())
    assert list((tmp_path / "s").iterdir()) == []


def synthetic_batches(rng, counts, shape=(5, 4, 3)):
    """Batches of per-sample uniform [0, 1) values: (Batch list, every sample by batch)."""
    samples = [rng.random((n, *shape)) for n in counts]
    firsts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    batches = [
        Batch(s.mean(axis=0).astype(np.float32), n, int(f), "h")
        for s, n, f in zip(samples, counts, firsts, strict=False)
    ]
    return batches, samples


def test_merge_is_the_weighted_float64_mean_in_job_order_whatever_the_order_given():
    rng = np.random.default_rng(4)
    batches, _ = synthetic_batches(rng, [4, 4, 4, 4, 4, 4, 4, 3])
    reference = jobs.merge_arrays(batches)
    means = np.stack([b.mean.astype(np.float64) for b in batches])
    counts = np.array([b.count for b in batches], float)
    np.testing.assert_allclose(reference.mean, (counts[:, None, None, None] * means).sum(0) / counts.sum(), rtol=1e-15)
    for order in random.Random(1).sample(list(itertools.permutations(batches)), 20):
        m = jobs.merge_arrays(list(order))
        assert np.array_equal(m.mean, reference.mean) and np.array_equal(m.variance, reference.variance)
    assert reference.count == 31 and reference.batches == 8


def test_merge_variance_is_chan_s_between_batch_spread_and_estimates_the_error_of_the_mean():
    rng = np.random.default_rng(7)
    counts = [16] * 8
    batches, samples = synthetic_batches(rng, counts, shape=(64, 64, 3))
    merged = jobs.merge_arrays(batches)
    means = np.stack([b.mean.astype(np.float64) for b in batches])
    two_pass = (16 * (means - means.mean(0)) ** 2).sum(0) / (7 * 128)  # textbook two-pass sum
    np.testing.assert_allclose(merged.variance, two_pass, rtol=1e-9, atol=1e-18)
    # uniform [0, 1) samples: variance 1/12, so the variance of a 128-sample mean is 1/(12 * 128)
    assert merged.variance.mean() == pytest.approx(1 / (12 * 128), rel=0.03)
    exact = np.concatenate(samples).mean(0)
    z = (merged.mean - exact) / np.sqrt(1 / (12 * 128))
    assert np.abs(z).max() < 1e-4  # the merge is the mean of all samples (float32 batch files aside)
    single = jobs.merge_arrays(batches[:1])
    assert np.array_equal(single.variance, np.zeros_like(single.variance))


def test_merge_refuses_overlaps_and_other_images():
    rng = np.random.default_rng(1)
    (a, b), _ = synthetic_batches(rng, [4, 4])
    with pytest.raises(UserError, match="overlap"):
        jobs.merge_arrays([a, Batch(b.mean, 4, 2, "h")])
    with pytest.raises(UserError, match="different images"):
        jobs.merge_arrays([a, Batch(b.mean, 4, 4, "other")])
    with pytest.raises(UserError, match="no batches"):
        jobs.merge_arrays([])


@pytest.mark.gl
def test_8_batches_in_any_completion_order_merge_to_the_single_run(scene, tmp_path):
    plan = jobs.plan_batches(scene, spp=16, batch=2, out=tmp_path / "big.npy", seed=3)
    assert len(plan) == 8
    with JobRunner() as runner:
        for job in reversed(plan):  # completion order: last batch first
            runner.run(job)
    paths = [j.output for j in plan]
    merged = jobs.merge_batches(paths, tmp_path / "big.npy")
    for order in (paths[::-1], random.Random(2).sample(paths, 8)):
        assert np.array_equal(jobs.merge_batches(order), merged)
    assert np.array_equal(np.load(tmp_path / "big.npy"), merged)
    variance = np.load(tmp_path / "big.variance.npy")
    assert variance.shape == merged.shape and (variance >= 0).all() and variance.max() > 0
    single = raytracer.render(raytracer.load_scene(scene), spp=16, seed=3)
    # the bound of tests/test_first_sample.py with K = 2, N = 16; radiance is >= 0, so no sample of a
    # pixel exceeds twice the mean of the 2-sample batch it is in
    m_bound = np.stack([np.load(p) for p in paths]).max(axis=0) * 2
    bound = 4 * U * m_bound * ((2 + 1) / 2 + (16 + 1) / 2) + U * np.abs(single)
    assert np.all(np.abs(merged.astype(np.float64) - single) <= bound)
    assert not np.array_equal(np.load(paths[0]), np.load(paths[1]))


@pytest.mark.gl
def test_shards_0_1_2_of_3_together_are_the_serial_set(scene, tmp_path):
    def plan(folder):
        return jobs.plan_frames(jobs.Turntable(7), tmp_path / folder, scene=scene, suffix=".npy")

    jobs.run_jobs(plan("serial"))
    seen = []
    with JobRunner() as runner:
        for i in range(3):
            part = jobs.shard(plan("sharded"), i, 3)
            seen += [j.key for j in part]
            jobs.run_jobs(part, runner)
    assert sorted(seen) == sorted(j.key for j in plan("x")) and len(seen) == len(set(seen)) == 7
    serial, sharded = files(tmp_path / "serial"), files(tmp_path / "sharded")
    assert sorted(serial) == sorted(sharded)
    assert all(serial[n] == sharded[n] for n in serial if n.endswith(".npy"))


def record_lines(frames: list[dict], **header) -> str:
    head = {"format": "raytracer-record", "version": 1, "width": 16, "height": 12, **header}
    return "\n".join(json.dumps(x) for x in [head, *frames]) + "\n"


FLIGHT = [{"dt": 0.0, "events": [["resize", 16, 12]]}, {"dt": 0.1, "events": [["press", "forward"]]}]
FLIGHT += [{"dt": 0.1}] * 3 + [{"dt": 0.1, "events": [["release", "forward"], ["mouse", 30.0, -10.0]]}]
FLIGHT += [{"dt": 0.0, "events": [["resize", 0, 0]]}, {"dt": 0.1, "events": [["resize", 16, 12]]}]


@pytest.mark.gl
def test_the_frames_of_a_flight_are_the_cameras_of_its_replay(scene, tmp_path):
    from tests.cli_runs import run_process

    (tmp_path / "r.jsonl").write_text(record_lines(FLIGHT, time=0.5))
    plan = jobs.plan_frames(tmp_path / "r.jsonl", tmp_path / "f", scene=scene, spp=4, every=2)
    argv = ["--scene", str(scene), "--replay", str(tmp_path / "r.jsonl"), "--output-dir", str(tmp_path / "o")]
    r = run_process(*argv, "--log-state")
    assert r.returncode == 0, r.stderr
    drawn = [s for s in map(json.loads, r.stdout.splitlines()) if s["render_size"] != [0, 0]]  # 6: minimised
    assert [s["frame"] for s in drawn] == [0, 1, 2, 3, 4, 5, 7]
    assert [j.key for j in plan] == ["frame-000000", "frame-000002", "frame-000004", "frame-000007"]
    by_frame = {s["frame"]: s for s in drawn}
    for job in plan:
        s = by_frame[int(job.key.split("-")[1])]
        assert list(job.camera.position) == s["position"] and (job.camera.yaw, job.camera.pitch) == (
            s["yaw"],
            s["pitch"],
        )
        assert job.time == s["light_time"] and (job.width, job.height) == (16, 12) and job.spp == 4
    assert plan[1].camera.position[2] == pytest.approx(6.0 - 2 * 0.3)  # forward is -Z, 3 units/s, 2 x 0.1 s


def test_a_flight_with_panel_edits_is_refused_with_its_line(scene, tmp_path):
    frames = [{"dt": 0.1, "events": [["edit", "sphere[0].radius", 0.5]]}]
    (tmp_path / "r.jsonl").write_text(record_lines(frames, version=2))
    with pytest.raises(UserError, match="r.jsonl:2: a recording with control-panel events"):
        jobs.plan_frames(tmp_path / "r.jsonl", tmp_path / "f", scene=scene)


@pytest.mark.gl
def test_a_float64_unpruned_job_is_the_gpu_renderer_s_image_bit_for_bit(scene, tmp_path, render_gpu):
    from raytracer.core.fly_camera import FlyCamera
    from raytracer.gpu.renderer import GpuRenderer

    (job,) = jobs.plan_batches(scene, spp=4, batch=4, out=tmp_path / "c.npy", seed=2, double=True, prune=False)
    jobs.run_job(job, JobRunner())
    s = raytracer.load_scene(scene)
    r = GpuRenderer(s, double=True, prune=False)
    try:
        direct = r.render(FlyCamera.from_scene(s.camera), s.lights_at(0.0), 16, 12, spp=4, seed=2)
    finally:
        r.delete()
    assert np.array_equal(np.load(job.output), direct)
    with raytracer.Renderer(s) as pruned:  # and the switch reaches the shader: float32, pruned differs
        assert not np.array_equal(pruned.render(spp=4, seed=2), direct)


def test_a_damaged_output_or_another_job_s_image_beside_the_sidecar_is_rendered_again(scene, tmp_path):
    plan = jobs.plan_sweep(scene, {"sphere[0].ior": [1.2, 1.6]}, out=tmp_path / "s", suffix=".npy")
    plan = [Job(**{**j.__dict__, "renderer": "reference"}) for j in plan]
    a, b = plan
    with JobRunner() as runner:
        jobs.run_jobs(plan, runner)
        good = Path(a.output).read_bytes()
        Path(a.output).write_bytes(b"garbage")  # damaged on disk; its sidecar still says done
        assert not jobs.is_done(a)
        assert runner.run(a).rendered and Path(a.output).read_bytes() == good
        # another plan wrote b's image over a's output and died before its sidecar: a's sidecar remains
        Path(a.output).write_bytes(Path(b.output).read_bytes())
        assert not jobs.is_done(a)
        assert runner.run(a).rendered and Path(a.output).read_bytes() == good
        assert not runner.run(a).rendered and jobs.is_done(b)


def test_an_output_folder_that_cannot_be_made_is_one_user_error_and_writes_nothing(scene, tmp_path):
    (tmp_path / "taken").write_text("a file")
    (job,) = jobs.plan_sweep(scene, {"sphere[0].ior": [1.2]}, out=tmp_path / "taken" / "s", suffix=".npy")
    job = Job(**{**job.__dict__, "renderer": "reference"})
    with pytest.raises(UserError, match="taken.*cannot make the folder"):
        jobs.run_job(job, JobRunner())
    assert sorted(p.name for p in tmp_path.iterdir()) == ["scene.toml", "taken"]


def test_the_scene_hash_covers_a_gltf_s_external_buffer(tmp_path):
    trimesh = pytest.importorskip("trimesh")
    ico = trimesh.creation.icosahedron()
    bigger = ico.copy()
    bigger.vertices = bigger.vertices * 2.0
    first = trimesh.exchange.gltf.export_gltf(trimesh.Scene(ico))  # model.gltf and its .bin buffers
    second = trimesh.exchange.gltf.export_gltf(trimesh.Scene(bigger))
    for name, data in first.items():
        (tmp_path / name).write_bytes(data)
    path = tmp_path / "scene.toml"
    path.write_text(SCENE + '[[mesh]]\nfile = "model.gltf"\n')
    plan = jobs.plan_batches(path, spp=2, batch=2, out=tmp_path / "big.npy")
    changed = [n for n in first if n.endswith(".bin") and first[n] != second[n]]
    assert changed and (tmp_path / "model.gltf").read_bytes() == first["model.gltf"]
    for name in changed:  # the vertices move; the .gltf the scene names is the same file
        (tmp_path / name).write_bytes(second[name])
    assert raytracer.load_scene(path).meshes[0].geometry.vertices.max() > 1.5
    assert jobs.scene_hash(path) != plan[0].scene_hash
    with pytest.raises(SceneError, match="changed since the plan"):
        JobRunner().scene_of(plan[0])


def test_batches_of_two_package_versions_are_not_one_image(scene, tmp_path, monkeypatch):
    a, b = jobs.plan_batches(scene, spp=4, batch=2, out=tmp_path / "big.npy")
    before = a.image_hash
    monkeypatch.setattr(raytracer.jobs.job, "_version", lambda: "99.0-other")
    assert b.image_hash != before  # the renderer changed: its batches must not merge with the old ones
    old, new = Batch(np.zeros((2, 2, 3)), 2, 0, before), Batch(np.ones((2, 2, 3)), 2, 2, b.image_hash)
    with pytest.raises(UserError, match="different images"):
        jobs.merge_arrays([old, new])


@pytest.mark.parametrize("meta", [{"spp": 0, "first_sample": 0}, {"spp": -4, "first_sample": 0},
                                  {"spp": 2, "first_sample": -2}, {"spp": 2.5, "first_sample": 0},
                                  {"spp": True, "first_sample": 0}])  # fmt: skip
def test_a_batch_sidecar_with_an_impossible_count_is_refused(tmp_path, meta):
    path = tmp_path / "batch-000000.npy"
    np.save(path, np.ones((2, 2, 3), np.float32))
    (tmp_path / "batch-000000.npy.json").write_text(json.dumps(meta))
    with pytest.raises(UserError, match="batch-000000.npy.json"):  # not a NaN image or a truncated count
        jobs.merge_batches([path])


def test_the_quick_look_over_a_plan_checks_sizes_and_reads_no_output(scene, tmp_path, monkeypatch):
    (job,) = jobs.plan_sweep(scene, {"sphere[0].ior": [1.2]}, out=tmp_path / "s", suffix=".npy")
    job = Job(**{**job.__dict__, "renderer": "reference"})
    jobs.run_job(job, JobRunner())
    data = bytearray(Path(job.output).read_bytes())
    data[-1] ^= 0xFF  # one flipped byte: the same size
    Path(job.output).write_bytes(bytes(data))
    assert not jobs.is_done(job)
    monkeypatch.setattr(raytracer.jobs.runner, "file_sha256", lambda path: pytest.fail("read the output"))
    assert jobs.is_done(job, check_bytes=False)
    Path(job.output).write_bytes(bytes(data[:-4]))  # truncated
    assert not jobs.is_done(job, check_bytes=False)


def test_a_sweep_of_colours_given_as_lists_runs_like_tuples(scene, tmp_path):
    grid = {"sphere[0].color": [[1.0, 0.0, 0.0], (0.0, 1.0, 0.0)]}  # lists: how JSON or a user writes a colour
    plan = jobs.plan_sweep(scene, grid, out=tmp_path / "s", suffix=".npy")
    plan = [Job(**{**j.__dict__, "renderer": "reference"}) for j in plan]
    for j in plan:
        hash(j)  # raises TypeError if a list had stayed in the job's edits
    assert plan[0].edits == (("sphere[0].color", (1.0, 0.0, 0.0)),)
    with JobRunner() as runner:
        assert [r.rendered for r in jobs.run_jobs(plan, runner)] == [True, True]
        (batch,) = jobs.plan_batches(
            scene, spp=1, batch=1, out=tmp_path / "b.npy", edits=(("sphere[0].color", [1, 0, 0]),)
        )
        assert batch.edits == (("sphere[0].color", (1, 0, 0)),)
    assert not np.array_equal(np.load(plan[0].output), np.load(plan[1].output))


def test_a_sweep_over_numpy_values_has_a_content_hash(scene, tmp_path):
    plan = jobs.plan_sweep(scene, {"render.max_bounces": np.arange(1, 3)}, out=tmp_path / "s")  # int64 values
    python = jobs.plan_sweep(scene, {"render.max_bounces": [1, 2]}, out=tmp_path / "s")
    assert [j.content_hash for j in plan] == [j.content_hash for j in python]
    assert type(plan[0].edits[0][1]) is int


def test_the_scene_hash_covers_a_model_s_texture(tmp_path):
    """A texture the MTL names (issue 27) is part of the look the scene was planned with: repainting it
    must not let old images count as done."""
    from tests.model_files import png, write_obj_quad

    png(tmp_path / "tex.png", np.full((2, 2, 3), 200, np.uint8))
    write_obj_quad(tmp_path, "newmtl a\nmap_Kd tex.png\n")
    path = tmp_path / "scene.toml"
    path.write_text(SCENE + '[[mesh]]\nfile = "quad.obj"\n')
    plan = jobs.plan_batches(path, spp=2, batch=2, out=tmp_path / "big.npy")
    png(tmp_path / "tex.png", np.full((2, 2, 3), 10, np.uint8))  # same OBJ and MTL bytes, another texture
    assert jobs.scene_hash(path) != plan[0].scene_hash
    with pytest.raises(SceneError, match="changed since the plan"):
        JobRunner().scene_of(plan[0])
