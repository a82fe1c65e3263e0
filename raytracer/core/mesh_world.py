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

from ..errors import SceneError
from . import model_look
from .mesh import Progress
from .mesh_bvh import MeshBVH, build_mesh_bvh
from .mesh_materials import mesh_materials, uses_file
from .model_look import ModelLook, resize_linear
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
    materials: MaterialTable | None = None  # the file materials (issue #27); None: one material per mesh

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


@dataclass(frozen=True, eq=False)
class MaterialTable:
    """Per-triangle materials of all meshes (core/mesh_materials.py), index k over every mesh's materials."""

    face_material: np.ndarray  # (F,) int64 material of each combined face
    color: np.ndarray  # (K, 3) the factor of rho
    kr: np.ndarray  # (K,)
    tau: np.ndarray  # (K,)
    ior: np.ndarray  # (K,)
    sigma: np.ndarray  # (K, 3)
    thin: np.ndarray  # (K,) bool: thin-walled transmission
    layer: np.ndarray  # (K,) int64 texture layer, -1: none
    wrap: np.ndarray  # (K, 2) int64 wrap modes along u and v (reference/texture.py)
    vertex_colors: np.ndarray  # (K,) bool: rho times the interpolated vertex colour
    mesh: np.ndarray  # (K,) int64 the mesh each material belongs to
    names: tuple[str, ...]
    uv: np.ndarray  # (V, 2) float64 per combined vertex, trimesh's convention (v up); 0 where none
    vertex_color: np.ndarray  # (V, 3) float64 linear; 1 where none
    textures: np.ndarray  # (L, H, W, 3) float32 linear texels of one common size (L = 0: (0, 1, 1, 3))
    texture_bytes: int  # what the textures take (RGB32F)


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
        materials=material_table(meshes, geo) if any(uses_file(m) for m in meshes) else None,
    )


@functools.lru_cache(maxsize=1)  # the last array only: one can take 1 GiB
def _texture_array(layers: tuple[tuple[ModelLook, int], ...]) -> np.ndarray:
    """The texture array of the layers (a look, its texture index): cached, so that a material edit which keeps
    the layers gets the very same array, and the GPU keeps its copy (gpu/mesh_upload.set_materials)."""
    sources = tuple(look.textures[t] for look, t in layers)
    w, h = model_look.common_layer_size(sources)
    return _frozen(np.stack([resize_linear(t, w, h) for t in sources]))


def material_table(meshes: tuple[Mesh, ...], geo: MeshGeometryWorld) -> MaterialTable:
    """The per-triangle materials of meshes of which some use their file's (the rest: one material each).
    Textures of differing sizes are resampled to the largest width and height present (model_look)."""
    rows, face_material, names, sources = [], [], [], []
    uv = np.zeros((len(geo.vertices), 2))
    vcolor = np.ones((len(geo.vertices), 3))
    for i, mesh in enumerate(meshes):
        base = len(rows)
        look = mesh.geometry.look if uses_file(mesh) else None
        layer_of = {}
        for m in mesh_materials(mesh):
            layer = -1
            if m.texture >= 0:
                if m.texture not in layer_of:
                    layer_of[m.texture] = len(sources)
                    sources.append((look, m.texture))
                layer = layer_of[m.texture]
            rows.append((m, layer, i))
            names.append(m.name)
        n_faces = geo.face_start[i + 1] - geo.face_start[i]
        local = look.face_material if look is not None else np.zeros(n_faces, np.int64)
        face_material.append(local + base)
        v0, v1 = geo.vertex_start[i], geo.vertex_start[i + 1]
        if look is not None and look.uv is not None:
            uv[v0:v1] = look.uv
        if look is not None and look.colors is not None:
            vcolor[v0:v1] = look.colors
    # the loader checked every texture of the meshes' files (mesh_materials.texture_budget_problem); these are
    # the ones the materials use, read through the module so that a changed budget applies here too
    if len(sources) > model_look.MAX_TEXTURE_LAYERS:
        raise SceneError(f"the scene's meshes have {len(sources)} textures; "
                         f"at most {model_look.MAX_TEXTURE_LAYERS} are supported")
    if sources:
        w, h, nbytes = model_look.array_bytes(tuple(look.textures[t] for look, t in sources))
        if nbytes > model_look.MAX_TEXTURE_BYTES:
            raise SceneError(f"the scene's {len(sources)} textures at {w}x{h} take {nbytes / 2**20:.0f} MiB, "
                             f"over the budget of {model_look.MAX_TEXTURE_BYTES / 2**20:.0f} MiB")
        textures = _texture_array(tuple(sources))
    else:
        nbytes, textures = 0, np.zeros((0, 1, 1, 3), np.float32)
    f = np.array
    return MaterialTable(
        face_material=_frozen(np.concatenate(face_material).astype(np.int64)),
        color=_frozen(f([m.color for m, _, _ in rows], float)),
        kr=_frozen(f([m.reflectivity for m, _, _ in rows], float)),
        tau=_frozen(f([m.transparency for m, _, _ in rows], float)),
        ior=_frozen(f([m.ior for m, _, _ in rows], float)),
        sigma=_frozen(f([m.absorption for m, _, _ in rows], float)),
        thin=_frozen(f([m.thin for m, _, _ in rows], bool)),
        layer=_frozen(f([layer for _, layer, _ in rows], np.int64)),
        wrap=_frozen(f([m.wrap for m, _, _ in rows], np.int64).reshape(-1, 2)),
        vertex_colors=_frozen(f([m.vertex_colors for m, _, _ in rows], bool)),
        mesh=_frozen(f([i for _, _, i in rows], np.int64)),
        names=tuple(names),
        uv=_frozen(uv),
        vertex_color=_frozen(vcolor),
        textures=_frozen(textures),
        texture_bytes=nbytes,
    )
