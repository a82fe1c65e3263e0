"""A job: one output image described by plain, frozen, picklable data, and the hashes that name it.

A job is a pure function of its fields: the scene file (and its content hash), the camera, the
light time, the size, spp, first sample, seed, view and the sweep's scene values.  Its
`content_hash` covers all of them (not the output path) and the package version, so a finished
output whose sidecar holds the same hash is the same image and is not rendered again
(docs/distributed.md).
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..core.rules import MAX_FIRST_SAMPLE, MAX_PIXELS, MAX_SEED, MAX_SPP, VIEWS
from ..core.scene import Camera, Scene
from ..errors import UserError, one_line

FORMAT = "raytracer-job/1"  # bumped when the meaning of a job's fields changes
KINDS = ("frame", "batch", "sweep", "image")
Edit = tuple[str, Any]  # ("sphere[0].ior", 1.5): a scene value as panel_model.apply_edit names it


@dataclass(frozen=True)
class Job:
    """One output image.  `camera` None is the scene's; `width`/`height` None are the scene's
    [render] size; `edits` are scene values set before rendering (a sweep's point)."""

    key: str  # unique in its plan: frame-000042, batch-000256, sweep-0003
    kind: str  # one of KINDS
    scene: str  # the scene file, absolute
    scene_hash: str  # scene_hash(scene) when the plan was made
    output: str  # the image file this job writes (suffix: core.image_io's formats)
    camera: Camera | None = None
    time: float = 0.0
    width: int | None = None
    height: int | None = None
    spp: int = 1
    first_sample: int = 0
    seed: int = 0
    view: str = "shaded"
    edits: tuple[Edit, ...] = ()
    renderer: str = "gpu"  # or "reference" (the float64 CPU renderer)
    double: bool = False  # the float64 shader (--double)
    prune: bool = True  # False: every branch of the ray tree traced (the error report's converged image)
    index: int = field(default=0)  # position in its plan (job order)

    def __post_init__(self) -> None:
        check_int("Job.spp", self.spp, 1, MAX_SPP)
        check_int("Job.first_sample", self.first_sample, 0, MAX_FIRST_SAMPLE)
        check_int("Job.seed", self.seed, 0, MAX_SEED)
        for name in ("width", "height"):
            if getattr(self, name) is not None:
                check_int(f"Job.{name}", getattr(self, name), 1, MAX_PIXELS)
        if self.kind not in KINDS:
            raise UserError(f"Job.kind: must be one of {', '.join(KINDS)}, got {self.kind!r}")
        if self.view not in VIEWS:
            raise UserError(f"Job.view: must be one of {', '.join(VIEWS)}, got {self.view!r}")
        if self.renderer not in ("gpu", "reference"):
            raise UserError(f"Job.renderer: must be gpu or reference, got {self.renderer!r}")
        if not (isinstance(self.time, (int, float)) and math.isfinite(self.time)):
            raise UserError(f"Job.time: must be a finite number, got {self.time!r}")
        if self.camera is not None and not isinstance(self.camera, Camera):
            raise UserError(f"Job.camera: must be a raytracer.Camera, got {type(self.camera).__name__}")

    def pixels(self) -> dict[str, Any]:
        """Every field that decides the pixels, as JSON-ready data (what content_hash hashes)."""
        from ..app.panel_model import to_json  # lazily: the app package is not needed to import jobs

        cam = None if self.camera is None else dataclasses.asdict(self.camera)
        return {
            "format": FORMAT,
            "scene_hash": self.scene_hash,
            "camera": cam,
            "time": float(self.time),
            "width": self.width,
            "height": self.height,
            "spp": self.spp,
            "first_sample": self.first_sample,
            "seed": self.seed,
            "view": self.view,
            "edits": [[k, to_json(v)] for k, v in self.edits],
            "renderer": self.renderer,
            "double": self.double,
            "prune": self.prune,
        }

    @property
    def content_hash(self) -> str:
        """sha256 of the pixel-deciding fields and the package version (not the output path)."""
        return _sha256_json({**self.pixels(), "version": _version()})

    @property
    def image_hash(self) -> str:
        """The hash of the image a batch belongs to: its fields less spp and first_sample, and the package
        version (batches of two renderers are not one image's samples; merge checks it)."""
        d = {**self.pixels(), "version": _version()}
        del d["spp"], d["first_sample"]
        return _sha256_json(d)

    def sidecar(self) -> Path:
        """The JSON file beside the output that records the finished job's hash and counts."""
        return sidecar_of(self.output)


@functools.cache
def _version() -> str:
    from ..version import version

    return version()


def sidecar_of(output: str | os.PathLike[str]) -> Path:
    p = Path(output)
    return p.with_name(p.name + ".json")


def check_int(where: str, value: Any, lo: int, hi: int | None = None) -> int:
    """`value` if it is an int (a bool is not) in [lo, hi], or >= lo without `hi`; else a UserError
    `<where>: must be an integer in [lo, hi]` (or `>= lo`) naming the value."""
    if isinstance(value, bool) or not isinstance(value, int) or value < lo or (hi is not None and value > hi):
        bound = f">= {lo}" if hi is None else f"in [{lo}, {hi}]"
        raise UserError(f"{where}: must be an integer {bound}, got {value!r}")
    return value


def _sha256_json(data: Any) -> str:
    text = json.dumps(data, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _referenced_files(obj: Any) -> list[str]:
    """Paths a loaded scene reads besides its own file: every dataclass field named `file` or ending
    in `_file` (mesh models; an environment map), depth first, in field order."""
    found: list[str] = []
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        for f in dataclasses.fields(obj):
            value = getattr(obj, f.name)
            if (f.name == "file" or f.name.endswith("_file")) and isinstance(value, str):
                found.append(value)
            elif isinstance(value, tuple):
                for item in value:
                    found += _referenced_files(item)
            elif dataclasses.is_dataclass(value):
                found += _referenced_files(value)
    return found


def _loaded_geometry(obj: Any) -> list[bytes]:
    """The digests of every MeshGeometry the loaded scene holds, in field order: the triangles as
    read, which also cover what a model file pulls in by itself (a glTF's external .bin buffers)."""
    from ..core.mesh import MeshGeometry

    found: list[bytes] = []
    if isinstance(obj, MeshGeometry):
        found.append(obj.digest())
    elif dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        for f in dataclasses.fields(obj):
            value = getattr(obj, f.name)
            for item in value if isinstance(value, tuple) else (value,):
                found += _loaded_geometry(item)
    return found


def scene_hash(path: str | os.PathLike[str], scene: Scene | None = None) -> str:
    """sha256 of the scene file's bytes, of every file the loaded scene names (models, maps), in
    order, and of the triangles the models gave: an edit of any of them changes every job's hash."""
    if scene is None:
        from ..core.loader import load_scene

        scene = load_scene(path)
    h = hashlib.sha256()
    for name in (os.fspath(path), *_referenced_files(scene)):
        try:
            data = Path(name).read_bytes()
        except OSError as e:
            raise UserError(f"{one_line(str(name))}: cannot read for the job hash: {e.strerror or e}") from None
        h.update(hashlib.sha256(data).digest())
    for digest in _loaded_geometry(scene):
        h.update(digest)
    return h.hexdigest()
