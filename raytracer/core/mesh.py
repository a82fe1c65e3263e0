"""Triangle-mesh geometry for [[mesh]] (issue #24): the arrays a `Mesh` holds, read from a model file, and
the closedness check a transparent mesh must pass (docs/model.md, "Meshes"; format: docs/scene-format.md).

`MeshGeometry` is immutable and compares by content: its arrays are private read-only copies, so two
scenes read from the same files compare equal and a Scene stays a value.  Files are read by trimesh
(OBJ, PLY, STL, glTF/GLB; a glTF scene is concatenated with its node transforms) with `process=False`:
the faces and vertices stay as the file has them, nothing merged or reordered (trimesh's OBJ reader
leaves out vertices that no face uses; PLY keeps them).

Every problem is a one-line `SceneError` naming the model file (`Mesh` adds the key, the loader the scene).
"""

from __future__ import annotations

import hashlib
import io
import logging
import os
import sys
import threading
import time
from typing import Any

import numpy as np

from ..errors import SceneError, one_line
from . import rules
from .files import read_capped

FORMATS = {".obj": "obj", ".ply": "ply", ".stl": "stl", ".glb": "glb", ".gltf": "gltf"}  # suffix -> trimesh type
MAX_MESH_BYTES = 512 * 2**20  # a million triangles is ~25 MB as binary PLY, ~60 MB as OBJ
MAX_TRIANGLES = 10_000_000
PROGRESS_AFTER_S = 1.0  # a load that takes longer says so on stderr


def _fail(key: str, problem: str) -> SceneError:
    return SceneError(f"MeshGeometry.{key}: {problem}", key=key, problem=problem)


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.array(a, copy=True, order="C")
    a.setflags(write=False)
    return a


class MeshGeometry:
    """Model-space triangles: vertices float64 (n, 3), faces int64 (m, 3) indexing them, optional
    vertex normals float64 (n, 3).  `source` is the file they came from (None: arrays); it is not
    part of the comparison."""

    __slots__ = ("vertices", "faces", "normals", "source", "look", "_digest", "_defect")

    def __init__(
        self, vertices: Any, faces: Any, normals: Any = None, source: str | None = None, look: Any = None
    ) -> None:
        v = _vectors("vertices", vertices)
        if len(v) < 3:
            raise _fail("vertices", f"a mesh needs at least 3 vertices, got {len(v)}")
        f = _faces(faces, len(v))
        n = None if normals is None else _vectors("normals", normals)
        if n is not None:
            if len(n) != len(v):
                raise _fail("normals", f"must be one per vertex ({len(v)}), got {len(n)}")
            zero = np.flatnonzero(np.einsum("ij,ij->i", n, n) == 0.0)
            if len(zero):
                raise _fail("normals", f"normal {zero[0]} is zero ({len(zero)} zero normals)")
        for name, value in (("vertices", v), ("faces", f), ("normals", n)):
            object.__setattr__(self, name, None if value is None else _frozen(value))
        object.__setattr__(self, "source", source)
        if look is not None:  # the file's materials, uv and vertex colours (core/model_look.py)
            if len(look.face_material) != len(f) or (look.uv is not None and len(look.uv) != len(v)):
                raise _fail("look", "materials and texture coordinates must match the faces and vertices")
        object.__setattr__(self, "look", look)
        object.__setattr__(self, "_digest", None)
        object.__setattr__(self, "_defect", ...)

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError(f"MeshGeometry is immutable (cannot set {name})")

    def __reduce__(self):
        return (MeshGeometry, (self.vertices, self.faces, self.normals, self.source, self.look))

    def __deepcopy__(self, memo: dict) -> MeshGeometry:
        return self  # immutable: a copy would be the same value

    def __copy__(self) -> MeshGeometry:
        return self

    def digest(self) -> bytes:
        """SHA-1 of the arrays: what __hash__ uses (computed once)."""
        if self._digest is None:
            h = hashlib.sha1()
            for a in (self.vertices, self.faces, self.normals):
                h.update(b"-" if a is None else str(a.shape).encode() + a.tobytes())
            if self.look is not None:
                h.update(self.look.digest())
            object.__setattr__(self, "_digest", h.digest())
        return self._digest

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, MeshGeometry):
            return NotImplemented
        if self is other:
            return True
        if (self.normals is None) != (other.normals is None) or self.look != other.look:
            return False
        return (
            np.array_equal(self.vertices, other.vertices)
            and np.array_equal(self.faces, other.faces)
            and (self.normals is None or np.array_equal(self.normals, other.normals))
        )

    def __hash__(self) -> int:
        return hash(self.digest())

    def __repr__(self) -> str:
        normals = ", with normals" if self.normals is not None else ""
        return f"MeshGeometry({len(self.vertices)} vertices, {len(self.faces)} faces{normals}, source={self.source!r})"

    def closed_defect(self) -> str | None:
        """None if the mesh is closed, consistently wound and outward; else why not (computed once)."""
        if self._defect is ...:
            object.__setattr__(self, "_defect", closed_defect(self.vertices, self.faces))
        return self._defect


def _vectors(key: str, value: Any) -> np.ndarray:
    """(n, 3) finite float64 within MAX_MAGNITUDE."""
    if np.iscomplexobj(value):  # numpy would drop the imaginary part with only a warning
        raise _fail(key, "must be an (n, 3) array of real numbers, got complex ones")
    try:
        a = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise _fail(key, f"must be an (n, 3) array of numbers ({one_line(str(e), 120)})") from None
    if a.ndim != 2 or a.shape[1] != 3:
        raise _fail(key, f"must be an (n, 3) array of numbers, got shape {a.shape}")
    bad = ~np.isfinite(a).all(axis=1)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise _fail(key, f"row {i} is not finite: {a[i].tolist()} ({int(bad.sum())} such rows)")
    big = (np.abs(a) > rules.MAX_MAGNITUDE).any(axis=1)
    if big.any():
        i = int(np.flatnonzero(big)[0])
        raise _fail(key, f"row {i} is beyond {rules.MAX_MAGNITUDE:g} in magnitude: {a[i].tolist()}")
    return a


def _faces(value: Any, n: int) -> np.ndarray:
    """(m, 3) int64 indices into n vertices, 1 <= m <= MAX_TRIANGLES."""
    a = np.asarray(value)
    if a.dtype == bool or not np.issubdtype(a.dtype, np.integer):
        raise _fail("faces", f"must be an (m, 3) array of integer vertex indices, got dtype {a.dtype}")
    if a.ndim != 2 or a.shape[1] != 3:
        raise _fail("faces", f"must be an (m, 3) array of integer vertex indices, got shape {a.shape}")
    if len(a) == 0:
        raise _fail("faces", "the mesh has no triangles")
    if len(a) > MAX_TRIANGLES:
        raise _fail("faces", f"at most {MAX_TRIANGLES} triangles are supported, got {len(a)}")
    lo, hi = int(a.min()), int(a.max())
    if lo < 0 or hi >= n:
        raise _fail("faces", f"vertex indices must be in [0, {n - 1}], got {lo if lo < 0 else hi}")
    return a.astype(np.int64)


def _weld(vertices: np.ndarray) -> np.ndarray:
    """Index of each vertex's position among the distinct positions (exact equality; -0.0 is 0.0).
    A lexsort of the columns: ~8x faster than np.unique(axis=0) on a million rows."""
    order = np.lexsort(vertices.T[::-1])
    s = vertices[order]
    first = np.ones(len(s), dtype=bool)
    first[1:] = (s[1:] != s[:-1]).any(axis=1)
    weld = np.empty(len(s), dtype=np.int64)
    weld[order] = np.cumsum(first) - 1
    return weld


def closed_defect(vertices: np.ndarray, faces: np.ndarray) -> str | None:
    """Why (vertices, faces) is not the closed, consistently wound, outward surface a transparent mesh
    must be, or None.  Our own edge check, not trimesh's: corners are welded by exact position (no
    tolerance: the watertight intersector leaves no crack only where triangles share bit-identical
    vertices), so an unwelded STL counts as closed but a mesh with a 1e-7 gap does not.  Then every
    undirected edge must lie in exactly two faces, once in each direction; faces with two corners at
    one position have no area and are left out.  Outward: the signed volume sum(v0 . (v1 x v2)) / 6
    is > 0 (a shell inside another may face inward: a cavity)."""
    weld = _weld(vertices)
    f = weld[faces]
    f = f[(f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 2] != f[:, 0])]
    if len(f) == 0:
        return "it has no triangle of non-zero area"
    a, b = f.reshape(-1), f[:, [1, 2, 0]].reshape(-1)  # directed edges v0->v1, v1->v2, v2->v0
    n = np.int64(weld.max() + 1)
    undirected, counts = np.unique(np.minimum(a, b) * n + np.maximum(a, b), return_counts=True)
    open_edges = int((counts == 1).sum())
    if open_edges:
        return f"it is open: {open_edges} edges belong to one face only"
    if (counts > 2).any():
        return f"it is not a manifold: {int((counts > 2).sum())} edges are shared by more than two faces"
    directed = np.sort(a * n + b)
    same_way = int((directed[1:] == directed[:-1]).sum())
    if same_way:
        return f"it is not consistently wound: {same_way} edges run the same way in both their faces"
    v = vertices[faces]
    volume = float(np.einsum("ij,ij->i", v[:, 0], np.cross(v[:, 1], v[:, 2])).sum()) / 6.0
    if not volume > 0.0:
        return f"its faces point inward (signed volume {volume:.6g} <= 0): reverse their winding"
    return None


# --- files --------------------------------------------------------------------------------------------


class Progress:
    """Prints `DOING ...` on stderr if the work is still running after PROGRESS_AFTER_S, and then how long
    it took; silent for fast work (a model's load, a BVH's build)."""

    def __init__(self, doing: str, done: str) -> None:
        self.doing, self.done, self.shown, self.start = doing, done, False, time.perf_counter()
        self.timer = threading.Timer(PROGRESS_AFTER_S, self._show)
        self.timer.daemon = True

    def _show(self) -> None:
        self.shown = True
        print(f"{self.doing} ...", file=sys.stderr, flush=True)

    def __enter__(self) -> Progress:
        self.timer.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.timer.cancel()
        if self.shown and exc[0] is None:
            print(f"{self.done} in {time.perf_counter() - self.start:.1f} s", file=sys.stderr, flush=True)


def read_geometry(path: str | os.PathLike[str]) -> MeshGeometry:
    """The triangles of an OBJ, PLY, STL, glTF or GLB file; any problem is a one-line SceneError that
    starts with the file's name."""
    path = os.fsdecode(path)
    name = one_line(path, 300)
    suffix = os.path.splitext(path)[1].lower()
    if os.path.isdir(path):  # before the suffix: "d" is a folder, not a file of unknown format
        raise SceneError(f"{name}: is a directory, not a mesh file")
    if suffix not in FORMATS:
        allowed = ", ".join(FORMATS)
        raise SceneError(f"{name}: unknown mesh format {one_line(repr(suffix), 40)} (allowed: {allowed})")
    data = read_capped(path, name, "mesh", MAX_MESH_BYTES)
    _trimesh(name)  # imported before the clock starts: the first import alone can take a second
    with Progress(f"loading {name} ({len(data) / 1e6:.1f} MB)", f"loaded {name}"):
        vertices, faces, normals, look = _parse(data, FORMATS[suffix], os.path.dirname(path), name)
        try:
            return MeshGeometry(vertices, faces, normals, source=path, look=look)
        except SceneError as e:
            raise SceneError(f"{name}: {e.key}: {e.problem}") from None


def _trimesh(name: str) -> Any:
    """The trimesh module, its log kept off stderr (its warnings would break the one-line promise)."""
    try:
        import trimesh
    except ImportError:
        raise SceneError(f"{name}: reading meshes needs trimesh: pip install trimesh") from None
    logger = logging.getLogger("trimesh")
    if not any(isinstance(h, logging.NullHandler) for h in logger.handlers):
        logger.addHandler(logging.NullHandler())  # a handler: Python's last-resort stderr printer stays out
    return trimesh


def _as_utf8(data: bytes) -> bytes:
    """`data` as UTF-8 without a byte-order mark: unchanged if it is UTF-8 already, else read as Latin-1
    (every byte a character)."""
    data = data.removeprefix(b"\xef\xbb\xbf")  # a BOM glued to the first 'v' line lost that vertex
    try:
        data.decode("utf-8")
        return data
    except UnicodeDecodeError:
        return data.decode("latin-1").encode("utf-8")


def _parse(
    data: bytes, file_type: str, folder: str, name: str
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, Any]:
    from .material_files import read_look

    trimesh = _trimesh(name)
    # OBJ: the resolver lets trimesh split faces by usemtl and keep uv (material_files reads the MTL itself)
    resolver = trimesh.resolvers.FilePathResolver(folder or ".") if file_type in ("gltf", "obj") else None
    mtl_texts = None
    if file_type == "obj":  # trimesh sees only the material names (material_files.mtl_materials reads the rest)
        from .material_files import names_only_resolver, read_mtllibs

        obj_text = _as_utf8(data).decode("utf-8", errors="replace")
        mtl_texts = read_mtllibs(folder, obj_text, name)  # each MTL read once, for the resolver and read_look
        resolver = names_only_resolver(folder, obj_text, mtl_texts)
    try:
        if file_type == "obj":  # text: as UTF-8, else byte for byte (its numbers are ASCII), so trimesh
            data = _as_utf8(data)  # never guesses the encoding (charset_normalizer, absent from a plain venv)
        loaded = trimesh.load(io.BytesIO(data), file_type=file_type, resolver=resolver, process=False)
        if isinstance(loaded, trimesh.Scene):
            if not any(isinstance(g, trimesh.Trimesh) and len(g.faces) for g in loaded.geometry.values()):
                raise SceneError(f"{name}: contains no triangles (an empty or unreadable {file_type.upper()} file)")
            parts = [g for g in loaded.dump() if isinstance(g, trimesh.Trimesh)]  # each with its node transform
        else:
            parts = [loaded]
        if not parts or not all(isinstance(g, trimesh.Trimesh) for g in parts) or not sum(len(g.faces) for g in parts):
            raise SceneError(f"{name}: contains no triangles (an empty or unreadable {file_type.upper()} file)")
        # what Scene.to_mesh does, without merging the visuals (trimesh would pack textures into an atlas)
        offsets = np.cumsum([0] + [len(g.vertices) for g in parts])
        vertices = np.concatenate([np.asarray(g.vertices) for g in parts])
        faces = np.concatenate([np.asarray(g.faces) + offsets[i] for i, g in enumerate(parts)])
        # Only normals the file gave (trimesh keeps them in its cache); never trimesh's computed ones.
        normals = None
        if any(getattr(getattr(g, "_cache", None), "cache", {}).get("vertex_normals") is not None for g in parts):
            normals = np.concatenate([np.asarray(g.vertex_normals) for g in parts])
        names = list(loaded.geometry) if isinstance(loaded, trimesh.Scene) else None  # trimesh's primitive order
        look = read_look(parts, file_type, data, folder, name, names, mtl_texts)
        return vertices, faces, normals, look
    except SceneError:
        raise
    except Exception as e:  # trimesh's parsers raise anything (ValueError, KeyError, struct.error, ...)
        why = f"{type(e).__name__}: {one_line(str(e), 160)}"
        raise SceneError(f"{name}: not a readable {file_type.upper()} file ({why})") from None


def ply_bytes(geometry: MeshGeometry) -> bytes:
    """Binary little-endian PLY with double vertices (and normals): reads back bit for bit (trimesh's
    own PLY export writes float32)."""
    props = ["x", "y", "z"] + (["nx", "ny", "nz"] if geometry.normals is not None else [])
    header = ["ply", "format binary_little_endian 1.0", f"element vertex {len(geometry.vertices)}"]
    header += [f"property double {p}" for p in props]
    header += [f"element face {len(geometry.faces)}", "property list uchar int vertex_indices", "end_header"]
    columns = [geometry.vertices] + ([geometry.normals] if geometry.normals is not None else [])
    vertices = np.ascontiguousarray(np.hstack(columns), dtype="<f8")
    faces = np.zeros(len(geometry.faces), dtype=[("n", "u1"), ("i", "<i4", (3,))])
    faces["n"], faces["i"] = 3, geometry.faces
    return ("\n".join(header) + "\n").encode("ascii") + vertices.tobytes() + faces.tobytes()


def obj_text(geometry: MeshGeometry) -> str:
    """Wavefront OBJ: `v` (and `vn`) lines by repr, which reads back to the same doubles; 1-based faces."""
    lines = ["# written by raytracer.core.mesh"]
    lines += [f"v {x!r} {y!r} {z!r}" for x, y, z in geometry.vertices.tolist()]
    faces = (geometry.faces + 1).tolist()
    if geometry.normals is None:
        lines += [f"f {a} {b} {c}" for a, b, c in faces]
    else:
        lines += [f"vn {x!r} {y!r} {z!r}" for x, y, z in geometry.normals.tolist()]
        lines += [f"f {a}//{a} {b}//{b} {c}//{c}" for a, b, c in faces]
    return "\n".join(lines) + "\n"


def write_geometry(geometry: MeshGeometry, path: str | os.PathLike[str]) -> None:
    """Write the model-space triangles as .ply or .obj, atomically; either reads back bit for bit."""
    from .image_io import write_atomic

    path = os.fsdecode(path)
    suffix = os.path.splitext(path)[1].lower()
    if suffix not in (".ply", ".obj"):
        raise SceneError(f"{one_line(path)}: meshes are written as .ply or .obj, not {one_line(repr(suffix), 40)}")
    data = ply_bytes(geometry) if suffix == ".ply" else obj_text(geometry).encode("ascii")
    write_atomic(path, data, "write_geometry")


# --- transforms ---------------------------------------------------------------------------------------


def rotation_matrix(degrees: tuple[float, float, float]) -> np.ndarray:
    """Rz(rz) Ry(ry) Rx(rx): x first, then y, then z, each counter-clockwise about its axis (right-handed)."""
    cx, cy, cz = np.cos(np.radians(degrees))
    sx, sy, sz = np.sin(np.radians(degrees))
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cx, -sx], [0.0, sx, cx]])
    ry = np.array([[cy, 0.0, sy], [0.0, 1.0, 0.0], [-sy, 0.0, cy]])
    rz = np.array([[cz, -sz, 0.0], [sz, cz, 0.0], [0.0, 0.0, 1.0]])
    return rz @ ry @ rx


def vertex_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Area-weighted vertex normals: the sum of (v1 - v0) x (v2 - v0) over a vertex's faces, normalised
    (a vertex in no face, or whose faces cancel, gets (0, 0, 0))."""
    v = vertices[faces]
    cross = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    out = np.zeros_like(vertices)
    for k in range(3):
        np.add.at(out, faces[:, k], cross)
    length = np.linalg.norm(out, axis=1, keepdims=True)
    return np.divide(out, length, out=np.zeros_like(out), where=length > 0)
