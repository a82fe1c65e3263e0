"""All of a scene's meshes as one set of world-space triangles (issue #24; docs/model.md, "Meshes"): what the
float64 reference intersects and what the GPU uploads, so the two see the same triangles.

`mesh_world(scene)` concatenates every mesh's `world_vertices()` and `world_faces()` (vertex indices offset
by the meshes before it), records which mesh each face came from, and builds one `MeshBVH` over them all.
The geometric part (vertices, faces, normals, BVH) depends only on the meshes' geometry, transforms and
`smooth`, and is cached on exactly those, so editing a material rebuilds no BVH; the material arrays are
made fresh for each call (cheap).  Every array is read-only.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from .mesh import Progress
from .mesh_bvh import MeshBVH, build_mesh_bvh
from .scene import Mesh, Scene

CACHE_SIZE = 8  # geometry sets kept: a live edit of one transform makes a new one each frame


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.ascontiguousarray(a)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class MeshGeometryWorld:
    """The geometric half of a MeshWorld (cached per geometry key)."""

    vertices: np.ndarray  # (V, 3) float64 world-space vertices of all meshes, mesh after mesh
    faces: np.ndarray  # (F, 3) int64 into vertices: each mesh's world_faces() (outward winding) + its offset
    face_mesh: np.ndarray  # (F,) int64 mesh index of each face
    face_normals: np.ndarray  # (F, 3) float64 n_f = normalize((v1 - v0) x (v2 - v0)); NaN for zero-area faces
    normals: np.ndarray  # (V, 3) float64 world vertex normals of smooth meshes (Mesh.world_normals), 0 elsewhere
    vertex_start: np.ndarray  # (N + 1,) int64: mesh i owns vertices [vertex_start[i], vertex_start[i + 1])
    face_start: np.ndarray  # (N + 1,) int64: mesh i owns faces [face_start[i], face_start[i + 1])
    bvh: MeshBVH  # build_mesh_bvh(vertices, faces): its `order` maps slots to indices into faces


@dataclass(frozen=True, eq=False)
class MeshWorld(MeshGeometryWorld):
    """All meshes of a scene as one triangle set plus per-mesh materials (index = position in Scene.meshes)."""

    color: np.ndarray  # (N, 3) float64 rho
    kr: np.ndarray  # (N,) float64 reflectivity k_r (Schlick F0)
    tau: np.ndarray  # (N,) float64 transparency
    ior: np.ndarray  # (N,) float64 eta
    sigma: np.ndarray  # (N, 3) float64 absorption sigma_a per unit length
    smooth: np.ndarray  # (N,) bool: shade with interpolated vertex normals

    @property
    def n_meshes(self) -> int:
        return len(self.tau)

    @property
    def n_faces(self) -> int:
        return len(self.faces)

    def face_triangle(self, face: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(mesh index, triangle index inside that mesh's world_faces()) of combined face indices."""
        mesh = self.face_mesh[np.asarray(face)]
        return mesh, np.asarray(face) - self.face_start[mesh]


GeometryKey = tuple[tuple[object, tuple[float, ...], tuple[float, ...], tuple[float, ...], bool], ...]


def geometry_key(meshes: tuple[Mesh, ...]) -> GeometryKey:
    """What the geometric half depends on: each mesh's geometry, position, scale, rotation and smooth."""
    return tuple((m.geometry, tuple(m.position), tuple(m.scale), tuple(m.rotation), bool(m.smooth)) for m in meshes)


@functools.lru_cache(maxsize=CACHE_SIZE)
def _geometry(key: GeometryKey) -> MeshGeometryWorld:
    # opaque stand-ins carrying only the key's fields: materials are not part of the cache key
    meshes = [Mesh(geometry=g, position=p, scale=s, rotation=r, smooth=sm) for g, p, s, r, sm in key]
    vertices = [m.world_vertices() for m in meshes]
    counts_v = np.array([len(v) for v in vertices], np.int64)
    vertex_start = np.concatenate([[0], np.cumsum(counts_v)])
    faces = [m.world_faces() + vertex_start[i] for i, m in enumerate(meshes)]
    counts_f = np.array([len(f) for f in faces], np.int64)
    face_start = np.concatenate([[0], np.cumsum(counts_f)])
    normals = [m.world_normals() if m.smooth else np.zeros_like(v) for m, v in zip(meshes, vertices, strict=True)]
    all_v, all_f = np.concatenate(vertices), np.concatenate(faces).astype(np.int64)
    with Progress(f"building the BVH of {len(all_f):,} triangles", "built the BVH"):  # ~4 s for 1M
        bvh = build_mesh_bvh(all_v, all_f)
    return MeshGeometryWorld(
        vertices=_frozen(all_v),
        faces=_frozen(all_f),
        face_mesh=_frozen(np.repeat(np.arange(len(meshes), dtype=np.int64), counts_f)),
        face_normals=_frozen(np.concatenate([m.face_normals() for m in meshes])),
        normals=_frozen(np.concatenate(normals)),
        vertex_start=_frozen(vertex_start),
        face_start=_frozen(face_start),
        bvh=bvh,
    )


def mesh_world(scene: Scene) -> MeshWorld | None:
    """The scene's meshes as one MeshWorld, or None when it has none."""
    meshes = tuple(scene.meshes)
    if not meshes:
        return None
    geo = _geometry(geometry_key(meshes))
    rows = np.array([[*m.color, m.reflectivity, m.transparency, m.ior, *m.absorption] for m in meshes], float)
    return MeshWorld(
        **{name: getattr(geo, name) for name in MeshGeometryWorld.__dataclass_fields__},
        color=_frozen(rows[:, 0:3]),
        kr=_frozen(rows[:, 3]),
        tau=_frozen(rows[:, 4]),
        ior=_frozen(rows[:, 5]),
        sigma=_frozen(rows[:, 6:9]),
        smooth=_frozen(np.array([bool(m.smooth) for m in meshes])),
    )
