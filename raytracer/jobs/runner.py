"""Run jobs on the local Renderer: render, write atomically, record the hash beside the output.

Order of writes: the image (core.image_io.write_image: temp file, fsync, rename), then its sidecar
`<output>.json` (the same way) holding the job's content hash.  A job is done when both exist
and the sidecar's hash is the job's; a run killed between the two renders the image again and
replaces it whole.  So running a plan twice never renders a job twice, and a killed worker leaves
at most a `.NAME.*.tmp` file, which `clean_stale` removes before a run.
"""

from __future__ import annotations

import hashlib
import json
import os
import time as clock
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..core.image_io import write_atomic, write_image
from ..core.scene import Scene
from ..errors import SceneError, UserError, one_line
from .job import Job, scene_hash


@dataclass(frozen=True)
class JobResult:
    """What one job did: rendered (False: its output was already there with the same hash), the
    seconds it took, and the process that ran it."""

    key: str
    output: str
    rendered: bool
    seconds: float
    pid: int


def file_sha256(path: str | os.PathLike[str]) -> str | None:
    """sha256 of a file's bytes; None if it cannot be read."""
    h = hashlib.sha256()
    try:
        with open(path, "rb") as f:
            while chunk := f.read(1 << 20):
                h.update(chunk)
    except OSError:
        return None
    return h.hexdigest()


def is_done(job: Job, check_bytes: bool = True) -> bool:
    """The output exists, its sidecar holds this job's content hash, and the output's size (and with
    `check_bytes` its sha256) is the one the sidecar recorded: a damaged output, or another job's image
    beside this job's sidecar (a run of another plan killed between its two writes), is not done.
    check_bytes=False is for a look over a whole plan that reads the files next anyway (the merge)."""
    try:
        size = os.stat(job.output).st_size
        recorded = json.loads(job.sidecar().read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    if not (isinstance(recorded, dict) and recorded.get("hash") == job.content_hash):
        return False
    if recorded.get("output_bytes") != size or not Path(job.output).is_file():
        return False
    return not check_bytes or recorded.get("output_sha256") == file_sha256(job.output)


def stale_temp_files(jobs: list[Job]) -> list[Path]:
    """Temporary files write_atomic leaves when killed mid-write, for the outputs of `jobs` only (a
    shard never touches another shard's files)."""
    found: list[Path] = []
    for folder, names in _by_folder(jobs).items():
        if not folder.is_dir():
            continue
        for entry in folder.iterdir():
            n = entry.name
            if n.startswith(".") and n.endswith(".tmp") and any(n.startswith(f".{m[:80]}.") for m in names):
                found.append(entry)
    return sorted(found)


def clean_stale(jobs: list[Job]) -> int:
    """Remove stale_temp_files(jobs); the number removed."""
    removed = 0
    for p in stale_temp_files(jobs):
        try:
            p.unlink()
            removed += 1
        except FileNotFoundError:
            pass
    return removed


def _by_folder(jobs: list[Job]) -> dict[Path, set[str]]:
    out: dict[Path, set[str]] = {}
    for job in jobs:
        for p in (Path(job.output), job.sidecar()):
            out.setdefault(p.parent, set()).add(p.name)
    return out


class JobRunner:
    """Renders jobs with long-lived Renderers (one OpenGL context, one per view), the scenes cached by
    content hash: a farm worker holds one for its whole life."""

    def __init__(self, gl_backend: str | None = None, gpu: int | None = None) -> None:
        self.gl_backend, self.gpu = gl_backend, gpu
        self._renderers: dict[tuple, Any] = {}
        self._scenes: dict[tuple, Scene] = {}
        self._bases: dict[tuple[str, str], Scene] = {}
        self.rendered = 0

    def _base_scene(self, job: Job) -> Scene:
        """The scene file as loaded, checked against the plan's hash once per (file, hash)."""
        base = self._bases.get((job.scene, job.scene_hash))
        if base is None:
            from ..core.loader import load_scene

            base = load_scene(job.scene)
            if scene_hash(job.scene, base) != job.scene_hash:
                raise SceneError(
                    f"{one_line(job.scene)}: the scene (or a file it reads) changed since the plan was made; plan again"
                )
            self._bases[(job.scene, job.scene_hash)] = base
        return base

    def scene_of(self, job: Job) -> Scene:
        """The job's scene with its edits and size; the file is loaded and hashed once per content hash (a
        sweep's points share it), and a file changed since the plan was made is a SceneError (the plan's
        images would mix two scenes)."""
        key = (job.scene, job.scene_hash, job.edits, job.width, job.height)
        scene = self._scenes.get(key)
        if scene is None:
            from ..app.panel_model import apply_edits

            scene = apply_edits(self._base_scene(job), job.edits).with_overrides(job.width, job.height, None)
            self._scenes[key] = scene
        return scene

    def renderer_for(self, job: Job, scene: Scene):
        from ..api import Renderer

        key = (job.view, job.renderer, job.double, job.prune)
        r = self._renderers.get(key)
        if r is None:
            switches = {"double": job.double, "prune": job.prune} if job.renderer == "gpu" else {}
            r = Renderer(
                scene, view=job.view, renderer=job.renderer, gl_backend=self.gl_backend, gpu=self.gpu, **switches
            )
            self._renderers[key] = r
        elif r.scene is not scene:
            r.set_scene(scene)
        return r

    def render(self, job: Job) -> np.ndarray:
        """The job's image, float32 (H, W, 3), written nowhere."""
        scene = self.scene_of(job)
        r = self.renderer_for(job, scene)
        return r.render(camera=job.camera, time=job.time, spp=job.spp, seed=job.seed, first_sample=job.first_sample)

    def run(self, job: Job) -> JobResult:
        """Render `job` unless it is done; the image and then its sidecar, each written atomically."""
        if not isinstance(job, Job):
            raise UserError(f"run_job: job: must be a raytracer.jobs.Job, got {type(job).__name__}")
        t0 = clock.perf_counter()
        if is_done(job):
            return JobResult(job.key, job.output, False, clock.perf_counter() - t0, os.getpid())
        folder = Path(job.output).parent
        try:
            folder.mkdir(parents=True, exist_ok=True)
        except OSError as e:  # a file where the folder should be, a read-only file system
            raise UserError(
                f"{one_line(str(folder))}: job {job.key}: cannot make the folder: {e.strerror or e}"
            ) from None
        from ..app.panel_model import to_json  # the edits as the job's hash holds them

        image = self.render(job)
        data = write_image(job.output, image, flag=f"job {job.key}")
        sidecar = {
            "key": job.key,
            "hash": job.content_hash,
            "image_hash": job.image_hash,
            "spp": job.spp,
            "first_sample": job.first_sample,
            "seed": job.seed,
            "edits": [[k, to_json(v)] for k, v in job.edits],
            "output": os.path.basename(job.output),
            "output_bytes": len(data),  # is_done checks the file is still this one
            "output_sha256": hashlib.sha256(data).hexdigest(),
        }
        write_atomic(job.sidecar(), (json.dumps(sidecar, indent=1) + "\n").encode("utf-8"), f"job {job.key}")
        self.rendered += 1
        return JobResult(job.key, job.output, True, clock.perf_counter() - t0, os.getpid())

    def close(self) -> None:
        for r in self._renderers.values():
            r.close()
        self._renderers.clear()
        self._scenes.clear()

    def __enter__(self) -> JobRunner:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


_default: JobRunner | None = None


def run_job(job: Job, runner: JobRunner | None = None) -> JobResult:
    """Run one job on `runner` (default: this process's own JobRunner, made on first use)."""
    global _default
    if runner is None:
        if _default is None:
            _default = JobRunner()
        runner = _default
    return runner.run(job)


def run_jobs(jobs: list[Job], runner: JobRunner | None = None) -> list[JobResult]:
    """Run `jobs` in order in this process (a shard, or the serial baseline), stale temp files removed first."""
    clean_stale(jobs)
    own = runner is None
    runner = runner or JobRunner()
    try:
        return [runner.run(job) for job in jobs]
    finally:
        if own:
            runner.close()
