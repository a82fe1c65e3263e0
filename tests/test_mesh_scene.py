"""[[mesh]] scenes (issue #24): loading, the glass closedness check, transforms, writing, example models.

Truth here is independent of the code under test: hand-made tetrahedra and cubes whose topology is
known, rotations worked out by hand, and the teapot's Bezier patches against their control points and
Newell's symmetries.
"""

from __future__ import annotations

import dataclasses
import math
import os
import struct
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import raytracer
from raytracer import Mesh, MeshGeometry, Scene, SceneError, load_scene, parse_scene, save_scene, scene_to_dict
from raytracer.core import mesh as mesh_module
from raytracer.core.mesh import closed_defect, read_geometry, write_geometry
from raytracer.tools import models
from tests.fuzz_support import examples, mesh, to_toml
from tests.test_fuzz_scenes import assert_clear, run_main
from tests.util import assert_one_line_error

ROOT = Path(__file__).resolve().parent.parent
MODELS = ROOT / "scenes" / "models"

# A regular tetrahedron wound counter-clockwise seen from outside: closed and outward.
TET_V = np.array([[1.0, 1.0, 1.0], [1.0, -1.0, -1.0], [-1.0, 1.0, -1.0], [-1.0, -1.0, 1.0]])
TET_F = np.array([[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]])


def cube(lo: float = -1.0, hi: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """An axis-aligned cube, 12 triangles wound outward."""
    v = np.array([[x, y, z] for x in (lo, hi) for y in (lo, hi) for z in (lo, hi)])  # index = 4x + 2y + z
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    return v, np.array([t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))])


def test_hand_made_meshes_and_their_defects():
    assert closed_defect(TET_V, TET_F) is None
    assert closed_defect(*cube()) is None
    assert "open: 3 edges" in closed_defect(TET_V, TET_F[:3])
    one_flipped = TET_F.copy()
    one_flipped[0] = one_flipped[0, ::-1]
    assert "not consistently wound: 3 edges" in closed_defect(TET_V, one_flipped)
    assert "point inward" in closed_defect(TET_V, TET_F[:, ::-1])
    # Two tetrahedra sharing edge 0-1: that edge lies in four faces.
    apex = np.array([[3.0, 0.0, 0.0], [3.0, 0.5, 0.5]])
    v2 = np.concatenate([TET_V, apex])
    f2 = np.concatenate([TET_F, [[0, 1, 4], [1, 0, 5], [4, 1, 5], [0, 4, 5]]])
    assert "more than two faces" in closed_defect(v2, f2)


def test_welding_is_by_exact_position():
    soup_v = TET_V[TET_F].reshape(-1, 3)  # every face with its own three corners, as STL stores it
    soup_f = np.arange(12).reshape(4, 3)
    assert closed_defect(soup_v, soup_f) is None
    gap = soup_v.copy()
    gap[0] += 1e-7  # one corner of one face moved: its two edges no longer meet their neighbours'
    assert "open" in closed_defect(gap, soup_f)
    v, f = cube(0.0, 1.0)
    soup_v, soup_f = v[f].reshape(-1, 3), np.arange(36).reshape(12, 3)
    soup_v[::2] *= -1.0 * (soup_v[::2] == 0.0) + (soup_v[::2] != 0.0)  # every other corner's zeros as -0.0
    assert np.signbit(soup_v).any() and closed_defect(soup_v, soup_f) is None  # -0.0 is 0.0's position


def test_a_cavity_faces_inward_and_is_allowed():
    outer_v, outer_f = cube(-2.0, 2.0)
    inner_v, inner_f = cube(-1.0, 1.0)
    v = np.concatenate([outer_v, inner_v])
    f = np.concatenate([outer_f, inner_f[:, ::-1] + 8])  # the bubble's faces point into it
    assert closed_defect(v, f) is None
    assert "point inward" in closed_defect(v, np.concatenate([outer_f[:, ::-1], inner_f + 8]))


# --- transforms against closed forms ------------------------------------------------------------------


def _point(**values) -> np.ndarray:
    """Where model point (1, 2, 3) lands (a degenerate triangle carries it: no glass check applies)."""
    m = Mesh.from_arrays([[1.0, 2.0, 3.0], [0.0, 0.0, 0.0], [0.0, 0.0, 1.0]], [[0, 1, 2]], **values)
    return m.world_vertices()[0]


@pytest.mark.parametrize(
    "values,expected",
    [
        ({}, (1, 2, 3)),
        ({"position": (10, 20, 30)}, (11, 22, 33)),
        ({"scale": 2}, (2, 4, 6)),
        ({"scale": (2, 3, -1)}, (2, 6, -3)),
        ({"rotation": (90, 0, 0)}, (1, -3, 2)),  # Rx(90): (x, y, z) -> (x, -z, y)
        ({"rotation": (0, 90, 0)}, (3, 2, -1)),  # Ry(90): (x, y, z) -> (z, y, -x)
        ({"rotation": (0, 0, 90)}, (-2, 1, 3)),  # Rz(90): (x, y, z) -> (-y, x, z)
        ({"rotation": (90, 90, 0)}, (2, -3, -1)),  # x first: (1,-3,2), then y: (2,-3,-1)
        ({"rotation": (90, 0, 90)}, (3, 1, 2)),  # x first: (1,-3,2), then z: (3,1,2)
        ({"scale": (2, 1, 1), "rotation": (0, 0, 90)}, (-2, 2, 3)),  # scale first: (2,2,3), then Rz
        ({"scale": 2, "rotation": (0, 0, 180), "position": (1, 1, 1)}, (-1, -3, 7)),
    ],
)
def test_world_transform_is_scale_then_x_y_z_rotations_then_position(values, expected):
    np.testing.assert_allclose(_point(**values), expected, atol=1e-12)


def test_normals_follow_the_inverse_transpose_and_mirroring_flips_faces():
    v, f = TET_V * [1.0, 2.0, 0.5], TET_F
    faces_n = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    for values in ({"scale": (3.0, 0.5, 2.0), "rotation": (30, -40, 75)}, {"scale": (-1.0, 2.0, 1.0)}, {"scale": -2}):
        # Each face with its own corners, each corner with the face's model normal: transformed, that
        # normal must be the world face normal computed from the world corners.
        soup_v, soup_f = v[f].reshape(-1, 3), np.arange(12).reshape(4, 3)
        soup_n = np.repeat(faces_n / np.linalg.norm(faces_n, axis=1, keepdims=True), 3, axis=0)
        m = Mesh.from_arrays(soup_v, soup_f, soup_n, **values)
        world_face = m.face_normals()
        np.testing.assert_allclose(m.world_normals()[::3], world_face, atol=1e-12)
        centroid = m.world_vertices()[m.world_faces()].mean(axis=1) - m.world_vertices().mean(axis=0)
        assert (np.einsum("ij,ij->i", world_face, centroid) > 0).all(), "outward after the transform"
        assert closed_defect(m.world_vertices(), m.world_faces()) is None
        assert m.mirrored == (np.linalg.det(m.matrix()) < 0)


def test_a_mirrored_glass_mesh_stays_valid():
    m = Mesh.from_arrays(TET_V, TET_F, transparency=1.0, scale=(-1.0, 1.0, 1.0))
    assert m.mirrored and closed_defect(m.world_vertices(), m.world_faces()) is None
    assert closed_defect(m.world_vertices(), m.geometry.faces) is not None  # without the flip: inward


# --- the Python API ------------------------------------------------------------------------------------


def test_geometry_is_read_only_compared_by_content_and_kept_by_replace():
    src = TET_V.copy()
    m = Mesh.from_arrays(src, TET_F, color=(1, 0, 0))
    src[0] = 99.0  # the mesh holds its own copy
    assert m.geometry.vertices[0].tolist() == [1.0, 1.0, 1.0]
    with pytest.raises(ValueError):
        m.geometry.vertices[0, 0] = 5.0
    with pytest.raises(AttributeError):
        m.geometry.faces = TET_F
    twin = Mesh.from_arrays(TET_V.tolist(), TET_F.astype(np.int32), color=[1, 0, 0])
    assert twin == m and hash(twin) == hash(m) and Scene(meshes=(m,)) == Scene(meshes=(twin,))
    green = dataclasses.replace(m, color=(0, 1, 0))
    assert green.geometry is m.geometry and green != m
    assert Mesh.from_arrays(TET_V * 2, TET_F) != Mesh.from_arrays(TET_V, TET_F)
    import copy
    import pickle

    assert pickle.loads(pickle.dumps(m)) == m and not pickle.loads(pickle.dumps(m)).geometry.vertices.flags.writeable
    assert copy.deepcopy(m) == m


def test_replace_checks_the_glass_rule_and_reads_a_new_file(tmp_path):
    opened = Mesh.from_arrays(TET_V, TET_F[:3])
    with pytest.raises(SceneError) as e:
        dataclasses.replace(opened, transparency=0.5)
    assert e.value.key == "transparency" and "open: 3 edges" in str(e.value)
    a = Mesh(file=str(MODELS / "icosphere.ply"), reflectivity=0.5)
    b = dataclasses.replace(a, file=str(MODELS / "torus.ply"))
    assert b.geometry == read_geometry(MODELS / "torus.ply") and b.reflectivity == 0.5


@pytest.mark.parametrize(
    "args,key,problem",
    [
        (([[0, 0, 0], [1, 0, 0]], [[0, 1, 1]]), "vertices", "at least 3 vertices"),
        (([[0, 0, math.nan], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]]), "vertices", "row 0 is not finite"),
        (([[0, 0, 0], [1, 0, math.inf], [0, 1, 0]], [[0, 1, 2]]), "vertices", "row 1 is not finite"),
        (([[0, 0, 0], [1, 0, 0], [0, 1e10, 0]], [[0, 1, 2]]), "vertices", "beyond 1e+09"),
        ((np.zeros((3, 2)), [[0, 1, 2]]), "vertices", "shape (3, 2)"),
        ((TET_V, np.zeros((0, 3), int)), "faces", "no triangles"),
        ((TET_V, [[0, 1, 4]]), "faces", "in [0, 3], got 4"),
        ((TET_V, [[0, 1, -1]]), "faces", "got -1"),
        ((TET_V, [[0.0, 1.0, 2.0]]), "faces", "dtype float64"),
        ((TET_V, TET_F, np.zeros((4, 3))), "normals", "is zero"),
        ((TET_V, TET_F, np.ones((3, 3))), "normals", "one per vertex"),
    ],
)
def test_bad_arrays_are_typed_errors(args, key, problem):
    with pytest.raises(SceneError) as e:
        Mesh.from_arrays(*args)
    assert e.value.key == key and problem in str(e.value) and "\n" not in str(e.value)


def test_a_mesh_needs_geometry_and_valid_values():
    with pytest.raises(SceneError, match="Mesh.geometry: a mesh needs a file or geometry"):
        Mesh()
    with pytest.raises(SceneError, match=r"Mesh.scale\[1\]: must be non-zero"):
        Mesh.from_arrays(TET_V, TET_F, scale=(1, 0, 1))
    with pytest.raises(SceneError, match="Mesh.smooth: must be true or false"):
        Mesh.from_arrays(TET_V, TET_F, smooth=1)
    assert "Mesh" in raytracer.__all__ and "MeshGeometry" in raytracer.__all__


# --- files: formats and round trips ------------------------------------------------------------------


@pytest.mark.parametrize("suffix", [".obj", ".ply"])
def test_written_models_read_back_bit_for_bit(tmp_path, suffix):
    rng = np.random.default_rng(7)
    v = rng.normal(size=(50, 3)) * 10.0 ** rng.integers(-8, 8, size=(50, 1))  # digits a %g would lose
    f = rng.integers(0, 50, size=(80, 3))
    n = rng.normal(size=(50, 3))
    for g in (MeshGeometry(v, f), MeshGeometry(v, f, n)):
        write_geometry(g, tmp_path / f"m{suffix}")
        back = read_geometry(tmp_path / f"m{suffix}")
        assert back == g and back.source == str(tmp_path / f"m{suffix}")
        assert (back.normals is None) == (g.normals is None)


def test_stl_and_a_gltf_scene_with_node_transforms(tmp_path):
    import trimesh

    box = trimesh.Trimesh(*cube(), process=False)
    box.export(tmp_path / "box.stl")
    g = read_geometry(tmp_path / "box.stl")
    assert len(g.faces) == 12 and closed_defect(g.vertices, g.faces) is None  # 36 unshared corners, welded
    scene = trimesh.Scene()
    scene.add_geometry(box, node_name="a", transform=trimesh.transformations.translation_matrix([5.0, 0.0, 0.0]))
    scene.add_geometry(box, node_name="b", transform=trimesh.transformations.scale_matrix(2.0))
    for suffix in (".glb", ".gltf"):
        scene.export(tmp_path / f"two{suffix}")
        g = read_geometry(tmp_path / f"two{suffix}")
        assert len(g.faces) == 24
        np.testing.assert_allclose(g.vertices.min(axis=0), [-2.0, -2.0, -2.0])
        np.testing.assert_allclose(g.vertices.max(axis=0), [6.0, 2.0, 2.0])


def test_scene_file_paths_are_relative_to_the_scene(tmp_path):
    (tmp_path / "sub" / "models").mkdir(parents=True)
    write_geometry(MeshGeometry(TET_V, TET_F), tmp_path / "sub" / "models" / "tet.ply")
    (tmp_path / "sub" / "s.toml").write_text('[[mesh]]\nfile = "models/tet.ply"\ntransparency = 1.0\n')
    old = os.getcwd()
    try:
        os.chdir(tmp_path)  # not the scene's folder
        s = load_scene("sub/s.toml")
    finally:
        os.chdir(old)
    assert s.meshes[0].geometry == MeshGeometry(TET_V, TET_F) and s.meshes[0].file == "sub/models/tet.ply"


def test_save_scene_round_trip_and_relative_files(tmp_path):
    s = load_scene(ROOT / "scenes" / "meshes.toml")
    assert len(s.meshes) == 2 and s.meshes[0].transparency > 0 and s.meshes[1].reflectivity >= 0.9
    out = tmp_path / "deeper" / "copy.toml"
    out.parent.mkdir()
    save_scene(s, out)
    text = out.read_text()
    rel = os.path.relpath(MODELS / "teapot_closed.obj", out.parent).replace(os.sep, "/")
    assert f'file = "{rel}"' in text
    assert load_scene(out) == s
    assert parse_scene(scene_to_dict(s)) == s  # no folder: absolute paths
    assert all(os.path.isabs(t["file"]) for t in scene_to_dict(s)["mesh"])


def test_array_meshes_are_refused_by_save_scene_until_written(tmp_path):
    m = Mesh.from_arrays(TET_V, TET_F, transparency=0.5)
    with pytest.raises(raytracer.UserError, match=r"mesh\[0\]: it was made from arrays") as e:
        save_scene(Scene(meshes=(m,)), tmp_path / "s.toml")
    assert "\n" not in str(e.value) and not (tmp_path / "s.toml").exists()
    filed = m.with_file(tmp_path / "tet.obj")
    assert filed == m and filed.file == str(tmp_path / "tet.obj")
    save_scene(Scene(meshes=(filed,)), tmp_path / "s.toml")
    assert load_scene(tmp_path / "s.toml") == Scene(meshes=(m,))


# --- bad input: one line naming the scene file, the key and the model file ------------------------------


def _bad_models(folder: Path) -> dict[str, tuple[bytes | None, str, str]]:
    """name -> (content or None for no file, key, problem)."""
    open_tet = "".join(f"v {x} {y} {z}\n" for x, y, z in TET_V) + "f 1 2 3\nf 1 4 2\nf 1 3 4\n"
    flipped = open_tet + "f 2 3 4\n"  # should be 2 4 3
    inward = "".join(f"v {x} {y} {z}\n" for x, y, z in TET_V) + "f 3 2 1\nf 2 4 1\nf 4 3 1\nf 3 4 2\n"
    garbage = bytes(range(256)) * 4
    return {
        "missing.obj": (None, "file", "no such file"),
        "garbage.ply": (garbage, "file", "not a readable PLY file"),
        "garbage.glb": (garbage, "file", "not a readable GLB file"),
        "garbage.obj": (garbage, "file", "contains no triangles"),
        "garbage.stl": (garbage, "file", "STL"),
        "empty.obj": (b"", "file", "contains no triangles"),
        "points.obj": (b"v 0 0 0\nv 1 0 0\nv 0 1 0\n", "file", "contains no triangles"),
        "nan.obj": (b"v 0 0 nan\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "file", "vertices: row 0 is not finite"),
        "inf.obj": (b"v 0 0 0\nv inf 0 0\nv 0 1 0\nf 1 2 3\n", "file", "vertices: row 1 is not finite"),
        "open.obj": (open_tet.encode(), "transparency", "must be closed and consistently wound"),
        "flipped.obj": (flipped.encode(), "transparency", "not consistently wound"),
        "inward.obj": (inward.encode(), "transparency", "point inward"),
        "model.fbx": (b"whatever", "file", "unknown mesh format '.fbx'"),
        "dir.obj": (None, "file", "is a directory"),
    }


def _write_bad(folder: Path) -> dict[str, tuple[str, str]]:
    cases = {}
    for name, (content, key, problem) in _bad_models(folder).items():
        if name == "dir.obj":
            (folder / name).mkdir()
        elif content is not None:
            (folder / name).write_bytes(content)
        scene = folder / f"{name}.toml"
        scene.write_text(f'[[mesh]]\nfile = "{name}"\ntransparency = 0.5\n')
        cases[name] = (key, problem)
    return cases


def test_bad_models_are_one_line_naming_scene_key_and_model(tmp_path):
    for name, (key, problem) in _write_bad(tmp_path).items():
        scene = tmp_path / f"{name}.toml"
        with pytest.raises(SceneError) as e:
            load_scene(scene)
        msg = assert_clear(e.value, f"{scene}: mesh[0].{key}: ")
        assert problem in msg and name in msg, msg


def test_a_fifo_does_not_hang(tmp_path):
    os.mkfifo(tmp_path / "pipe.obj")
    (tmp_path / "s.toml").write_text('[[mesh]]\nfile = "pipe.obj"\n')
    with pytest.raises(SceneError, match="not a regular file"):
        load_scene(tmp_path / "s.toml")


def test_opaque_meshes_may_be_open_and_the_open_teapot_is_refused_as_glass():
    open_tet = Mesh.from_arrays(TET_V, TET_F[:3], reflectivity=0.9)
    assert open_tet.transparency == 0.0
    doc = {"mesh": [{"file": str(MODELS / "teapot.obj"), "transparency": 1.0}]}
    with pytest.raises(SceneError) as e:
        parse_scene(doc, "s.toml")
    assert "s.toml: mesh[0].transparency:" in str(e.value) and "teapot.obj: it is open" in str(e.value)
    doc["mesh"][0]["transparency"] = 0.0
    assert parse_scene(doc, "s.toml").meshes[0].geometry.closed_defect() is not None


def test_main_exits_2_with_one_line_and_no_output(tmp_path):
    cases = _write_bad(tmp_path)
    out = tmp_path / "out.png"
    for name, (key, problem) in cases.items():
        scene = tmp_path / f"{name}.toml"
        r = run_main("--scene", str(scene), "--output", str(out), timeout=60)
        assert_one_line_error(r, 2, f"{scene}: mesh[0].{key}: ", problem)
        assert not out.exists()


# --- big meshes ------------------------------------------------------------------------------------------


def _grid_ply(path: Path, k: int) -> int:
    """A k x k height field of 2 k^2 triangles as binary PLY; returns the triangle count."""
    x, y = np.meshgrid(np.arange(k + 1, dtype=float), np.arange(k + 1, dtype=float))
    v = np.stack([x.ravel(), y.ravel(), np.sin(x.ravel() * 0.1)], axis=1)
    faces = models._grid(np.arange((k + 1) ** 2).reshape(k + 1, k + 1))
    path.write_bytes(mesh_module.ply_bytes(MeshGeometry(v, faces)))
    return len(faces)


def test_a_million_triangles_load_in_seconds(tmp_path):
    n = _grid_ply(tmp_path / "big.ply", 708)  # 1,002,528 triangles
    (tmp_path / "s.toml").write_text('[[mesh]]\nfile = "big.ply"\n')
    t = time.perf_counter()
    s = load_scene(tmp_path / "s.toml")
    elapsed = time.perf_counter() - t
    assert len(s.meshes[0].geometry.faces) == n >= 1_000_000
    assert elapsed < 10.0, elapsed
    t = time.perf_counter()
    assert "open" in s.meshes[0].geometry.closed_defect()  # the glass check of a million faces
    assert time.perf_counter() - t < 10.0


def test_a_slow_load_says_so_on_stderr(tmp_path, monkeypatch, capsys):
    _grid_ply(tmp_path / "m.ply", 100)
    monkeypatch.setattr(mesh_module, "PROGRESS_AFTER_S", 0.0)
    slow = mesh_module._parse

    def parse(*args):
        time.sleep(0.2)  # longer than the (patched) threshold
        return slow(*args)

    monkeypatch.setattr(mesh_module, "_parse", parse)
    read_geometry(tmp_path / "m.ply")
    err = capsys.readouterr().err.splitlines()
    assert err[0].startswith(f"loading {tmp_path / 'm.ply'} (") and err[1].startswith(f"loaded {tmp_path / 'm.ply'} in")
    monkeypatch.setattr(mesh_module, "_parse", slow)
    monkeypatch.setattr(mesh_module, "PROGRESS_AFTER_S", 1.0)
    read_geometry(tmp_path / "m.ply")
    assert capsys.readouterr().err == ""  # a fast load is silent


# --- fuzzing: valid [[mesh]] tables load, keep their values and survive save_scene --------------------


def _by_hand(m: Mesh) -> np.ndarray:
    """position + Rz Ry Rx (scale * v), one axis at a time with the textbook 2-d rotations."""
    x, y, z = (m.geometry.vertices * m.scale).T
    for axis, deg in zip("xyz", m.rotation, strict=True):
        c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
        if axis == "x":
            y, z = c * y - s * z, s * y + c * z
        elif axis == "y":
            z, x = c * z - s * x, s * z + c * x
        else:
            x, y = c * x - s * y, s * x + c * y
    return np.stack([x, y, z], axis=1) + m.position


def _size(m: Mesh) -> float:
    return max(abs(c) for c in m.position) + max(abs(c) for c in m.scale) * np.abs(m.geometry.vertices).max()


@examples(40)
@given(tables=st.lists(mesh(), min_size=1, max_size=3))
def test_fuzzed_mesh_tables_load_and_round_trip(tmp_path, tables):
    doc = {"mesh": tables}
    s = parse_scene(doc, "ok.toml")
    for m, t in zip(s.meshes, tables, strict=True):
        assert m.geometry == read_geometry(t["file"])
        scale = t.get("scale", 1.0)
        assert m.scale == (tuple(float(c) for c in scale) if isinstance(scale, list) else (float(scale),) * 3)
        assert m.mirrored == (m.scale[0] * m.scale[1] * m.scale[2] < 0)
        np.testing.assert_allclose(m.world_vertices(), _by_hand(m), rtol=1e-9, atol=1e-9 * _size(m))
    save_scene(s, tmp_path / "fuzz.toml")
    assert load_scene(tmp_path / "fuzz.toml") == s
    (tmp_path / "hand.toml").write_text(to_toml(doc))
    assert load_scene(tmp_path / "hand.toml") == s


# --- the example models and the teapot --------------------------------------------------------------------


def test_teapot_patch_corners_are_their_control_points():
    assert len(models.TEAPOT_PATCHES) == 32 and len(models.TEAPOT_POINTS) == 306
    t = np.array([0.0, 1.0])
    for p in range(32):
        corners = models.evaluate_patch(p, t, t)
        net = models.control_points(p)
        np.testing.assert_array_equal(corners, net[[0, 3]][:, [0, 3]])
    # the body's first patch at its middle: the Bernstein sum by hand (weights 1/8, 3/8, 3/8, 1/8)
    w = np.array([1, 3, 3, 1]) / 8.0
    np.testing.assert_allclose(
        models.evaluate_patch(4, [0.5], [0.5])[0, 0], np.einsum("i,j,ijk", w, w, models.control_points(4))
    )


def test_teapot_table_has_newells_symmetries():
    """A typo in one of the 306 points or 512 indices breaks one of these."""
    quarter = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # row p @ quarter: (x, y) -> (-y, x)
    for first in (0, 4, 8, 20, 24):  # rim, body (two rows), lid (two rows): (x, y) -> (y, -x) patch to patch
        for k in range(1, 4):
            np.testing.assert_allclose(
                models.control_points(first + k), models.control_points(first + k - 1) @ quarter.T, atol=1e-12
            )
    for k in range(29, 32):  # the bottom turns the other way: (x, y) -> (-y, x)
        np.testing.assert_allclose(models.control_points(k), models.control_points(k - 1) @ quarter, atol=1e-12)
    mirror = np.array([1.0, -1.0, 1.0])
    for a in (12, 14, 16, 18):  # handle and spout: each pair mirrors in y, columns reversed
        np.testing.assert_array_equal(models.control_points(a + 1), models.control_points(a)[:, ::-1] * mirror)
    used = {k for p in models.TEAPOT_PATCHES for k in p}
    assert used == set(range(1, 307)) - {205, 206, 216, 223}


def test_teapot_shape_and_closedness():
    v, f = models.teapot(8)
    np.testing.assert_allclose(v.min(axis=0), [-3.0, -2.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(v.max(axis=0), [3.434, 2.0, 3.15], atol=1e-3)
    assert "open" in closed_defect(v, f)
    loops = sorted(len(loop) for loop in models._loops(f))
    # rim inside and lid edge (4 patches x 8 cells each); spout and handle ends (2 x 8)
    assert loops == [16, 16, 16, 16, 32, 32]
    vc, fc = models.teapot_closed(8)
    assert closed_defect(vc, fc) is None


def test_shipped_models_are_the_generator_output_and_small():
    made = models.models()
    for name, geometry in made.items():
        for suffix in (".obj", ".ply"):
            path = MODELS / f"{name}{suffix}"
            assert path.stat().st_size < 1_000_000, path
            assert read_geometry(path) == geometry, f"{path} is stale: python -m raytracer.tools.models"
        assert (geometry.closed_defect() is None) == (name in models.CLOSED)


def test_ply_header_is_what_it_says():
    data = mesh_module.ply_bytes(MeshGeometry(TET_V, TET_F))
    header, body = data.split(b"end_header\n")
    assert b"property double x" in header and len(body) == 4 * 3 * 8 + 4 * (1 + 3 * 4)
    assert struct.unpack("<3d", body[:24]) == (1.0, 1.0, 1.0)


def test_an_obj_in_latin1_loads_as_its_ascii_twin(tmp_path):
    # trimesh guesses a non-UTF-8 text's encoding with charset_normalizer, which a plain venv lacks
    body = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"
    (tmp_path / "ascii.obj").write_bytes(b"# plain\n" + body)
    (tmp_path / "latin1.obj").write_bytes("# Würfel, café\n".encode("latin-1") + body)
    ascii_geometry = read_geometry(tmp_path / "ascii.obj")
    assert read_geometry(tmp_path / "latin1.obj") == ascii_geometry
    assert ascii_geometry.faces.tolist() == [[0, 1, 2]]


def test_a_utf8_byte_order_mark_does_not_hide_the_first_vertex(tmp_path):
    body = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"
    (tmp_path / "plain.obj").write_bytes(body)
    (tmp_path / "bom.obj").write_bytes(b"\xef\xbb\xbf" + body)
    assert read_geometry(tmp_path / "bom.obj") == read_geometry(tmp_path / "plain.obj")


def test_a_folder_is_named_as_one_whatever_its_name(tmp_path):
    (tmp_path / "d").mkdir()
    with pytest.raises(SceneError, match=r"d: is a directory, not a mesh file$"):
        read_geometry(tmp_path / "d")


def test_complex_vertices_and_path_objects(tmp_path):
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], float)
    with pytest.raises(SceneError, match="real numbers"):
        Mesh.from_arrays(v.astype(complex), [[0, 1, 2]])
    Mesh.from_arrays(v, [[0, 1, 2]]).with_file(str(tmp_path / "t.ply"))
    assert Mesh(file=tmp_path / "t.ply") == Mesh(file=str(tmp_path / "t.ply")), "a path is a file name"
