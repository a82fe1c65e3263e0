"""Which object a click on the image hits: the primary ray through that pixel, eq. (1), against every
sphere and plane with the float64 reference's intersectors (eqs. (2)-(7)) and its nearest-hit rule
(a sphere's near root if positive, else its far root; the smallest t > 0 wins), then every mesh triangle
with the reference's watertight test (reference/mesh_scene.py), which wins only if strictly nearer.  The debug view
'id' shows the same object in the same pixel (tests/test_panel_model.py checks both).  No GL.
"""

from __future__ import annotations

import math

import numpy as np

from ..core.mesh_world import mesh_world
from ..core.scene import Camera, Scene
from ..reference import camera_basis, pla_intersect, sph_intersect
from ..reference.mesh_scene import MeshTriangles, mesh_scene_hit


def pixel_ray(camera: Camera, width: int, height: int, x: float, y: float) -> np.ndarray:
    """The unit direction through the centre of pixel (x, y) of a width x height image, row 0 = top
    (reference.primary_rays' formula for one pixel)."""
    f, r, u = camera_basis(camera)
    focal = math.tan(math.radians(camera.fov) / 2.0)
    px = (2.0 * (math.floor(x) + 0.5) / width - 1.0) * (width / height) * focal
    py = (1.0 - 2.0 * (math.floor(y) + 0.5) / height) * focal
    d = f + px * r + py * u
    return d / np.linalg.norm(d)


def pick(scene: Scene, camera: Camera, width: int, height: int, x: float, y: float) -> tuple[str, int] | None:
    """('sphere', i), ('plane', i) or ('mesh', i) under pixel (x, y), or None for the sky."""
    if not (0 <= x < width and 0 <= y < height):
        return None
    d = pixel_ray(camera, width, height, x, y)[None, :]
    o = np.asarray(camera.position, float)[None, :]
    best, hit = math.inf, None
    for i, s in enumerate(scene.spheres):
        near, far = (float(v[0]) for v in sph_intersect(o, d, np.asarray(s.position, float), s.radius))
        t = near if near > 0.0 else far
        if t > 0.0 and t < best:
            best, hit = t, ("sphere", i)
    for i, p in enumerate(scene.planes):
        t = float(pla_intersect(o, d, np.asarray(p.position, float), np.asarray(p.unit_normal, float))[0])
        if t > 0.0 and t < best:
            best, hit = t, ("plane", i)
    meshes = mesh_world(scene)
    if meshes is not None:
        t, face = mesh_scene_hit(MeshTriangles.of(meshes), o, d, np.array([best]))
        if face[0] >= 0:
            hit = ("mesh", int(meshes.face_mesh[face[0]]))
    return hit
