"""Plans: deterministic job lists for frames (a recorded flight or a turntable), sample batches of
one image, and sweeps of scene values; and shards of them (every N-th job) for array schedulers.

The same arguments give the same list, in the same order, on every machine: a SLURM array task or
a Kubernetes indexed job computes the plan and runs `shard(plan, I, N)` alone (docs/distributed.md).
"""

from __future__ import annotations

import itertools
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..core.image_io import SUFFIXES
from ..core.scene import Camera, Scene
from ..errors import UserError, one_line
from .job import Job, check_int, scene_hash

FRAME_NAME = "frame-{:06d}"  # as --replay --output-dir names its frames
BATCH_NAME = "batch-{:06d}"  # by the batch's first sample: the merge order is the name order
SWEEP_NAME = "sweep-{:04d}"


@dataclass(frozen=True)
class Turntable:
    """`frames` cameras on a circle about the vertical axis through `center`, at the scene camera's
    height and horizontal distance from it (or `radius`), each facing the axis."""

    frames: int = 96
    radius: float | None = None
    center: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def cameras(self, scene: Scene) -> list[Camera]:
        x, y, z = scene.camera.position
        cx, _, cz = self.center
        r = self.radius if self.radius is not None else math.hypot(x - cx, z - cz)
        cams = []
        for i in range(self.frames):
            a = 2.0 * math.pi * i / self.frames
            px, pz = cx + r * math.sin(a), cz + r * math.cos(a)
            yaw = math.degrees(math.atan2(cz - pz, cx - px))  # forward = (cos yaw, 0, sin yaw) toward the axis
            cams.append(Camera(position=(px, y, pz), yaw=yaw, pitch=scene.camera.pitch, fov=scene.camera.fov))
        return cams


def _load(scene: str | os.PathLike[str]) -> tuple[str, Scene, str]:
    """(absolute path, loaded scene, content hash) of a scene file."""
    from ..core.loader import load_scene

    path = os.path.abspath(os.fspath(scene))
    loaded = load_scene(path)
    return path, loaded, scene_hash(path, loaded)


def _suffix(suffix: str, where: str) -> str:
    """An image format core.image_io writes (.exr where its EXR writer is there)."""
    if suffix.lower() not in SUFFIXES:
        raise UserError(f"{where}: suffix: must be one of {', '.join(SUFFIXES)}, got {one_line(suffix)}")
    return suffix


def _frozen(value: Any) -> Any:
    """A scene value as a Job holds it: lists and arrays (a colour as JSON writes it) become tuples, so
    the job stays hashable (the runner caches scenes by their edits), and NumPy scalars (np.arange's
    int64) become Python numbers, which the content hash's JSON can hold."""
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, (list, tuple)):
        return tuple(_frozen(v) for v in value)
    return value.item() if isinstance(value, np.generic) else value


def _edits(pairs: Any) -> tuple[tuple[str, Any], ...]:
    return tuple((k, _frozen(v)) for k, v in pairs)


def plan_frames(
    source: Turntable | str | os.PathLike[str],
    out: str | os.PathLike[str],
    *,
    scene: str | os.PathLike[str] | None = None,
    spp: int = 1,
    seed: int = 0,
    width: int | None = None,
    height: int | None = None,
    time: float = 0.0,
    every: int = 1,
    suffix: str = ".png",
    view: str | None = None,
) -> list[Job]:
    """One job per frame into `out`/frame-NNNNNN`suffix`: a Turntable of `scene` (light time `time`),
    or a --record file (its scene unless `scene` is given; each frame at its recorded camera, light
    time, size and view, every `every`-th drawn frame; width/height: every frame at that size)."""
    where = "plan_frames"
    check_int(f"{where}: every", every, 1)
    suffix = _suffix(suffix, where)
    folder = Path(out)
    jobs: list[Job] = []
    if isinstance(source, Turntable):
        if scene is None:
            raise UserError(f"{where}: scene: a turntable needs the scene file")
        check_int(f"{where}: frames", source.frames, 1)
        path, loaded, digest = _load(scene)
        for i, cam in enumerate(source.cameras(loaded)):
            if i % every == 0:
                name = str(folder / (FRAME_NAME.format(i) + suffix))
                jobs.append(
                    Job(FRAME_NAME.format(i), "frame", path, digest, name, cam, time, width, height, spp, 0, seed,
                        view or "shaded", index=len(jobs))
                )  # fmt: skip
        return jobs
    from ..app.record_file import read_record
    from .flight import flight_frames

    record = read_record(source)
    recorded = record.header.get("scene")
    if scene is None and not isinstance(recorded, str):
        raise UserError(f"{one_line(os.fspath(source))}: the recording names no scene; give the scene file")
    path, loaded, digest = _load(scene if scene is not None else recorded)
    size = (width or loaded.render.width, height or loaded.render.height) if (width or height) else None
    drawn = flight_frames(record, loaded, os.fspath(source), size)
    for n, f in enumerate(drawn):
        if n % every == 0:
            name = str(folder / (FRAME_NAME.format(f.index) + suffix))
            jobs.append(
                Job(FRAME_NAME.format(f.index), "frame", path, digest, name, f.camera, f.time, f.size[0], f.size[1],
                    spp, 0, seed, view or f.view, index=len(jobs))
            )  # fmt: skip
    if not jobs:
        raise UserError(f"{one_line(os.fspath(source))}: the recording draws no frame")
    return jobs


def batch_folder(out: str | os.PathLike[str]) -> Path:
    """Where the batches of the merged image `out` go: big.exr -> big.exr.batches/."""
    p = Path(out)
    return p.with_name(p.name + ".batches")


def plan_batches(
    scene: str | os.PathLike[str],
    *,
    spp: int,
    batch: int,
    out: str | os.PathLike[str],
    seed: int = 0,
    camera: Camera | None = None,
    time: float = 0.0,
    width: int | None = None,
    height: int | None = None,
    view: str = "shaded",
    renderer: str = "gpu",
    edits: tuple[tuple[str, Any], ...] = (),
    double: bool = False,
    prune: bool = True,
) -> list[Job]:
    """The samples 0..spp-1 of one image in batches of `batch` (the last may be smaller), each a
    float32 .npy in batch_folder(out) named by its first sample; merge_batches makes `out` of them.
    A batch of 1 sample is refused when spp > 1: sample 0 alone is the unjittered pixel-centre
    image of --spp 1, not sample 0 of the jittered sequence."""
    where = "plan_batches"
    check_int(f"{where}: spp", spp, 1)
    check_int(f"{where}: batch", batch, 1)
    if batch > spp:
        raise UserError(f"{where}: batch: {batch} is more than spp {spp}")
    if batch == 1 and spp > 1:
        raise UserError(f"{where}: batch: must be >= 2 when spp > 1 (sample 0 alone is not jittered)")
    path, loaded, digest = _load(scene)
    from ..app.panel_model import apply_edits

    edits = _edits(edits)
    apply_edits(loaded, edits)  # a bad key or value fails now, before any render
    folder = batch_folder(out)
    jobs = []
    for first in range(0, spp, batch):
        k = min(batch, spp - first)
        name = str(folder / (BATCH_NAME.format(first) + ".npy"))
        jobs.append(
            Job(BATCH_NAME.format(first), "batch", path, digest, name, camera, time, width, height, k, first, seed,
                view, tuple(edits), renderer, double, prune, index=len(jobs))
        )  # fmt: skip
    return jobs


def parse_param(text: str) -> tuple[str, list[Any]]:
    """--param KEY=START:STOP:COUNT (COUNT values evenly spaced, both ends included; integers if
    START and STOP are) or KEY=V1,V2,... (numbers, true/false) -> (key, values)."""
    key, sep, spec = text.partition("=")
    if not sep or not key or not spec:
        raise UserError(f"--param: must be KEY=START:STOP:COUNT or KEY=V1,V2,..., got '{one_line(text, 80)}'")
    if ":" in spec:
        parts = spec.split(":")
        if len(parts) != 3:
            raise UserError(f"--param {one_line(key, 60)}: a range is START:STOP:COUNT, got '{one_line(spec, 60)}'")
        start, stop = (_number(key, p) for p in parts[:2])
        count = _number(key, parts[2])
        if not isinstance(count, int) or count < 1:
            raise UserError(f"--param {one_line(key, 60)}: COUNT must be an integer >= 1, got '{parts[2]}'")
        values = [start + (stop - start) * i / (count - 1) for i in range(count)] if count > 1 else [start]
        if isinstance(start, int) and isinstance(stop, int) and all(float(v).is_integer() for v in values):
            values = [int(v) for v in values]
        return key, values
    return key, [_number(key, p) for p in spec.split(",")]


def _number(key: str, text: str) -> Any:
    t = text.strip()
    if t in ("true", "false"):
        return t == "true"
    try:
        return int(t)
    except ValueError:
        pass
    try:
        v = float(t)
    except ValueError:
        raise UserError(f"--param {one_line(key, 60)}: '{one_line(t, 40)}' is not a number") from None
    if not math.isfinite(v):
        raise UserError(f"--param {one_line(key, 60)}: '{one_line(t, 40)}' is not finite")
    return v


def plan_sweep(
    scene: str | os.PathLike[str],
    grid: Mapping[str, Sequence[Any]],
    *,
    out: str | os.PathLike[str],
    spp: int = 1,
    seed: int = 0,
    camera: Camera | None = None,
    time: float = 0.0,
    width: int | None = None,
    height: int | None = None,
    view: str = "shaded",
    suffix: str = ".png",
) -> list[Job]:
    """One job per point of the grid's Cartesian product (the first key varies slowest), into
    `out`/sweep-NNNN`suffix`.  Keys are the scene's (`sphere[0].ior`, `render.max_bounces`); every
    point is applied to the scene now, so a bad key or value is a SceneError/UserError before any render."""
    from ..app.panel_model import apply_edits

    where = "plan_sweep"
    check_int(f"{where}: spp", spp, 1)
    suffix = _suffix(suffix, where)
    if not grid or any(len(v) == 0 for v in grid.values()):
        raise UserError(f"{where}: grid: needs at least one key with at least one value")
    path, loaded, digest = _load(scene)
    keys = list(grid)
    jobs = []
    for point in itertools.product(*(list(grid[k]) for k in keys)):
        edits = _edits(zip(keys, point, strict=False))
        apply_edits(loaded, edits)  # checked now, applied again when the job runs
        n = len(jobs)
        name = str(Path(out) / (SWEEP_NAME.format(n) + suffix))
        jobs.append(
            Job(SWEEP_NAME.format(n), "sweep", path, digest, name, camera, time, width, height, spp, 0, seed, view,
                edits, index=n)
        )  # fmt: skip
    return jobs


def parse_shard(text: str) -> tuple[int, int]:
    """--shard I/N -> (I, N) with 0 <= I < N."""
    i, sep, n = text.partition("/")
    try:
        index, count = int(i), int(n)
    except ValueError:
        index = count = -1
    if not sep or count < 1 or not 0 <= index < count:
        raise UserError(f"--shard: must be I/N with 0 <= I < N, got '{one_line(text, 40)}'")
    return index, count


def shard(jobs: Sequence[Job], index: int, count: int) -> list[Job]:
    """Every `count`-th job from `index` on: the shards 0..count-1 together are the plan, each job once."""
    if isinstance(count, bool) or not isinstance(count, int) or count < 1 or not 0 <= index < count:
        raise UserError(f"shard: must be 0 <= index < count, got {index}/{count}")
    return list(jobs[index::count])
