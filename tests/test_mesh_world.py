"""raytracer.core.mesh_world: the scene's meshes as one triangle set (docs/model.md, "Meshes")."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from raytracer.core.mesh_world import mesh_world
from raytracer.core.scene import Mesh, Scene

CUBE_V = np.array([[x, y, z] for x in (0.0, 1.0) for y in (0.0, 1.0) for z in (0.0, 1.0)])
CUBE_F = np.array(
    [[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1], [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4],
     [1, 5, 7], [1, 7, 3]]
)  # fmt: skip


def test_no_meshes_is_none():
    assert mesh_world(Scene()) is None


def test_faces_concatenate_with_offsets_and_keep_their_mesh_and_world_positions():
    tri = Mesh.from_arrays([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]], position=(5, 0, 0), color=(1, 0, 0))
    cube = Mesh.from_arrays(CUBE_V, CUBE_F, scale=(2, -1, 1), rotation=(0, 90, 0), transparency=0.5, smooth=True)
    w = mesh_world(Scene(meshes=(tri, cube)))
    assert w.n_meshes == 2 and w.n_faces == 13
    assert w.face_mesh.tolist() == [0] + [1] * 12
    # every combined triangle is its mesh's world triangle, corner for corner
    for face in range(13):
        mesh, k = w.face_triangle(np.array(face))
        m = (tri, cube)[int(mesh)]
        assert np.array_equal(w.vertices[w.faces[face]], m.world_vertices()[m.world_faces()[k]])
    # the translated triangle's corners, by hand: p + v
    assert np.array_equal(w.vertices[w.faces[0]], [[5, 0, 0], [6, 0, 0], [5, 1, 0]])
    # mirrored cube (det < 0): world_faces keep n_f outward, so the signed volume stays +2 (|det M| * 1)
    v = w.vertices[w.faces[1:]]
    volume = np.einsum("ij,ij->i", v[:, 0], np.cross(v[:, 1], v[:, 2])).sum() / 6.0
    assert np.isclose(volume, 2.0, rtol=1e-12)
    # flat mesh: zero normals; smooth mesh: unit normals
    assert not w.normals[:3].any()
    assert np.allclose(np.linalg.norm(w.normals[3:], axis=1), 1.0)
    assert np.array_equal(w.color, [[1, 0, 0], [0.8, 0.8, 0.8]]) and w.tau.tolist() == [0.0, 0.5]
    assert w.smooth.tolist() == [False, True]
    # the BVH covers exactly the combined faces
    assert sorted(w.bvh.order.tolist()) == list(range(13))


def test_a_material_edit_reuses_the_geometry_and_a_transform_edit_does_not():
    cube = Mesh.from_arrays(CUBE_V, CUBE_F)
    a = mesh_world(Scene(meshes=(cube,)))
    b = mesh_world(Scene(meshes=(replace(cube, color=(0.1, 0.2, 0.3), reflectivity=0.5),)))
    c = mesh_world(Scene(meshes=(replace(cube, position=(0, 0, 1)),)))
    assert b.bvh is a.bvh and b.vertices is a.vertices
    assert b.color.tolist() == [[0.1, 0.2, 0.3]] and b.kr.tolist() == [0.5]
    assert c.bvh is not a.bvh and np.array_equal(c.vertices, a.vertices + [0, 0, 1])
    assert not a.vertices.flags.writeable and not a.color.flags.writeable
