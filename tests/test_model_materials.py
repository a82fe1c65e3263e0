"""Materials, textures and vertex colours from model files (issue #27): the texture lookup against closed forms
(known texels on a known quad, seams and wrap modes, glTF's and OBJ's v orientation, glTF's worked sRGB example),
vertex colours, per-primitive materials, the scene keys that override the file, thin-walled transmission against
its closed form, bad input, and the GPU (shaded and `albedo` view) against the float64 reference."""

from __future__ import annotations

import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from raytracer.core.loader import load_scene
from raytracer.core.scene import Camera, Light, Mesh, Plane, Render, Scene, Sky, Sphere
from raytracer.errors import SceneError
from raytracer.reference import primary_rays, render_reference
from raytracer.reference.views import albedo_reference
from raytracer.tools.compare import image_metrics
from tests.model_files import QUAD_F, QUAD_V, png, png_bytes, write_glb, write_obj_quad

ROOT = Path(__file__).resolve().parent.parent
W, H = 48, 36
# The camera sees the quad [-1, 1]^2 (z = 0) from z = 2.2 and fills most of the image with it.
CAMERA = Camera(position=(0.0, 0.0, 2.2), yaw=-90.0, pitch=0.0, fov=60.0)
SKY = Sky(zenith=(0.3, 0.5, 0.9), horizon=(0.8, 0.85, 0.9))


def srgb(c8) -> np.ndarray:
    """IEC 61966-2-1 decode, written out again here (independent of image_io.srgb_decode)."""
    c = np.asarray(c8, float) / 255.0
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def scene_of(*meshes: Mesh, w: int = W, h: int = H, **kw) -> Scene:
    values = dict(camera=CAMERA, render=Render(width=w, height=h, max_bounces=2, ambient=(0.1, 0.1, 0.1)), sky=SKY,
                  meshes=meshes, lights=(Light(position=(1.0, 2.0, 4.0)),))
    return Scene(**{**values, **kw})


def quad_hits(scene: Scene) -> tuple[np.ndarray, np.ndarray]:
    """(x, y) where each pixel centre's primary ray meets z = 0, and whether that is on the quad, (H*W,)."""
    d = primary_rays(scene.camera, scene.render.width, scene.render.height)
    o = np.asarray(scene.camera.position, float)
    t = -o[2] / d[:, 2]
    p = o + t[:, None] * d
    inside = (np.abs(p[:, 0]) < 0.98) & (np.abs(p[:, 1]) < 0.98)
    return p[:, :2], inside


def wrap(i: np.ndarray, n: int, mode: str) -> np.ndarray:
    if mode == "clamp":
        return np.clip(i, 0, n - 1)
    if mode == "mirror":
        k = np.mod(i, 2 * n)
        return np.where(k < n, k, 2 * n - 1 - k)
    return np.mod(i, n)


def bilinear_truth(texels: np.ndarray, s: np.ndarray, t: np.ndarray, modes=("repeat", "repeat")) -> np.ndarray:
    """Bilinear filtering of (H, W, 3) texels at (s, t), s right, t down from the top row, texel centres at
    (i + 1/2) / size: the closed form the shader and the reference must give."""
    h, w, _ = texels.shape
    x, y = s * w - 0.5, t * h - 0.5
    x0, y0 = np.floor(x).astype(int), np.floor(y).astype(int)
    fx, fy = (x - x0)[:, None], (y - y0)[:, None]
    xa, xb = wrap(x0, w, modes[0]), wrap(x0 + 1, w, modes[0])
    ya, yb = wrap(y0, h, modes[1]), wrap(y0 + 1, h, modes[1])
    return ((1 - fy) * ((1 - fx) * texels[ya, xa] + fx * texels[ya, xb])
            + fy * ((1 - fx) * texels[yb, xa] + fx * texels[yb, xb]))


TEXELS8 = np.array([[[250, 10, 10], [10, 240, 10], [10, 10, 230], [200, 200, 30]],
                    [[30, 200, 200], [200, 30, 200], [128, 128, 128], [255, 255, 255]],
                    [[0, 0, 0], [60, 120, 180], [180, 120, 60], [90, 20, 160]]], np.uint8)  # 4 wide, 3 high


def textured_quad_glb(folder: Path, uv_lo: float = 0.0, uv_hi: float = 1.0, sampler: dict | None = None,
                      factor=(1.0, 1.0, 1.0, 1.0), texels=TEXELS8, name="quad.glb") -> Path:
    """The quad with glTF uv (origin top left): corner (-1, 1) at (uv_lo, uv_lo), (1, -1) at (uv_hi, uv_hi)."""
    uv = np.array([[uv_lo, uv_hi], [uv_hi, uv_hi], [uv_hi, uv_lo], [uv_lo, uv_lo]])
    mat = {"pbrMetallicRoughness": {"baseColorFactor": list(factor), "metallicFactor": 0.0,
                                    "baseColorTexture": {"index": 0}}, "name": "label"}
    return write_glb(folder / name, [{"v": QUAD_V, "f": QUAD_F, "uv": uv, "material": 0}], [mat],
                     [png_bytes(texels)], [sampler] if sampler else None)


# --- the lookup against closed forms ------------------------------------------------------------------


@pytest.mark.parametrize("modes,sampler", [
    (("repeat", "repeat"), None),
    (("clamp", "mirror"), {"wrapS": 33071, "wrapT": 33648}),
    (("mirror", "repeat"), {"wrapS": 33648, "wrapT": 10497}),
])
def test_known_texels_on_a_known_quad_give_the_exact_bilinear_value(tmp_path, modes, sampler):
    """uv from -0.3 to 1.3 across the quad crosses both seams (u, v = 0 and 1) of each wrap mode."""
    scene = scene_of(Mesh(file=str(textured_quad_glb(tmp_path, -0.3, 1.3, sampler))))
    albedo = albedo_reference(scene).reshape(-1, 3)
    p, inside = quad_hits(scene)
    s = -0.3 + 1.6 * (p[:, 0] + 1.0) / 2.0  # glTF's s runs right, t down from the top edge (y = 1)
    t = -0.3 + 1.6 * (1.0 - p[:, 1]) / 2.0
    truth = bilinear_truth(srgb(TEXELS8), s, t, modes)
    assert inside.sum() > 0.4 * W * H
    np.testing.assert_allclose(albedo[inside], truth[inside], atol=1e-6)  # texels are float32
    seam = inside & (np.abs(s) < 0.05)
    assert seam.any()  # pixels beside u = 0, whose value mixes column 0 with the wrapped column


def test_gltf_worked_example(tmp_path):
    """glTF 2.0, 3.9.2: texel [64, 124, 231] x baseColorFactor [0.2, 1, 0.7] = [0.0102, 0.202, 0.5593] linear."""
    texels = np.array([[[64, 124, 231]]], np.uint8)
    path = textured_quad_glb(tmp_path, factor=(0.2, 1.0, 0.7, 1.0), texels=texels)
    albedo = albedo_reference(scene_of(Mesh(file=str(path)))).reshape(-1, 3)
    _, inside = quad_hits(scene_of())
    # the spec prints 3 to 4 digits, cut rather than rounded (0.05127 x 0.2 = 0.010254): one unit of the last
    assert np.all(np.abs(albedo[inside] - [0.0102, 0.202, 0.5593]) < [1e-4, 1e-3, 1e-4])
    exact = srgb([64, 124, 231]) * [0.2, 1.0, 0.7]
    np.testing.assert_allclose(albedo[inside], np.broadcast_to(exact, (inside.sum(), 3)), rtol=1e-7)  # float32


ORIENT8 = np.array([[[255, 0, 0], [0, 255, 0]], [[0, 0, 255], [255, 255, 255]]], np.uint8)  # top left: red


def _corner_colours(mesh: Mesh) -> tuple[np.ndarray, np.ndarray]:
    """The albedo seen at the texel centres of the top-left and bottom-right quarters of the quad."""
    scene = scene_of(mesh, w=64, h=64, camera=Camera(position=(0.0, 0.0, 1.8), fov=60.0))
    albedo = albedo_reference(scene).reshape(-1, 3)
    p, _ = quad_hits(scene)
    top_left = np.argmin(np.linalg.norm(p - [-0.5, 0.5], axis=1))
    bottom_right = np.argmin(np.linalg.norm(p - [0.5, -0.5], axis=1))
    return albedo[top_left], albedo[bottom_right]


def test_gltf_uv_origin_is_the_top_left(tmp_path):
    """glTF uv (0, 0) is the image's top-left corner: the quad's top-left quarter shows texel (0, 0), red."""
    tl, br = _corner_colours(Mesh(file=str(textured_quad_glb(tmp_path, 0.0, 1.0, texels=ORIENT8))))
    np.testing.assert_allclose(tl, [1.0, 0.0, 0.0], atol=0.02)
    np.testing.assert_allclose(br, [1.0, 1.0, 1.0], atol=0.02)


def test_obj_uv_origin_is_the_bottom_left(tmp_path):
    """OBJ vt (0, 0) is the image's bottom-left corner: the quad's top-left corner (vt (0, 1)) shows the red
    texel of row 0, and map_Kd with options (which trimesh drops silently) is read."""
    png(tmp_path / "tex.png", ORIENT8)
    obj = write_obj_quad(tmp_path, "newmtl a\nmap_Kd -s 1 1 1 tex.png\n")
    tl, br = _corner_colours(Mesh(file=str(obj)))
    np.testing.assert_allclose(tl, [1.0, 0.0, 0.0], atol=0.02)  # Kd = 1 with only map_Kd
    np.testing.assert_allclose(br, [1.0, 1.0, 1.0], atol=0.02)


def test_obj_map_kd_offset_and_scale_move_the_texture(tmp_path, capsys):
    """`map_Kd -o ou ov -s su sv` looks up at (u su + ou, v sv + ov) in OBJ's uv (Blender's OBJ importer's
    mapping: scale, then offset), REPEAT-wrapped; -t (turbulence) alone is reported as ignored."""
    png(tmp_path / "tex.png", TEXELS8)
    obj = write_obj_quad(tmp_path, "newmtl a\nmap_Kd -o 0.25 0.1 -s 1.5 -0.75 1 -t 0.2 0 0 tex.png\n")
    scene = scene_of(Mesh(file=str(obj)))
    err = capsys.readouterr().err
    assert "option -t 0.2 is ignored" in err and "option -o" not in err and "option -s" not in err
    albedo = albedo_reference(scene).reshape(-1, 3)
    p, inside = quad_hits(scene)
    u, v = (p[:, 0] + 1.0) / 2.0, (p[:, 1] + 1.0) / 2.0  # OBJ vt: (0, 0) at the bottom-left corner
    truth = bilinear_truth(srgb(TEXELS8), u * 1.5 + 0.25, 1.0 - (v * -0.75 + 0.1))
    assert inside.sum() > 0.4 * W * H
    np.testing.assert_allclose(albedo[inside], truth[inside], atol=1e-6)


def test_gltf_texture_settings_trimesh_drops_are_reported(tmp_path, capsys):
    """trimesh reads only TEXCOORD_0 and drops KHR_texture_transform: a texture using either is not shown
    as the file means it, so each gets one line on stderr naming the file and material."""
    uv = np.array([[0, 1], [1, 1], [1, 0], [0, 0]], float)
    mat = [{"name": "label", "pbrMetallicRoughness": {"metallicFactor": 0.0, "baseColorTexture": {
        "index": 0, "texCoord": 1, "extensions": {"KHR_texture_transform": {"scale": [2, 2]}}}}}]
    path = write_glb(tmp_path / "tc.glb", [{"v": QUAD_V, "f": QUAD_F, "uv": uv, "material": 0}], mat,
                     [png_bytes(ORIENT8)])
    Mesh(file=str(path))
    err = capsys.readouterr().err.splitlines()
    assert any("tc.glb" in e and "label" in e and "texCoord 1" in e for e in err), err
    assert any("tc.glb" in e and "KHR_texture_transform" in e for e in err), err


def test_mtl_kd_with_one_number_is_grey(tmp_path):
    """MTL: `Kd r [g b]`, g and b equal to r when left out (Wavefront MTL, "Kd r g b")."""
    from raytracer.core.mesh_materials import mesh_materials

    (m,) = mesh_materials(Mesh(file=str(write_obj_quad(tmp_path, "newmtl a\nKd 0.25\n"))))
    assert m.color == (0.25, 0.25, 0.25)


@pytest.mark.parametrize("line,want", [("Kd abc 1 1", "Kd must be a number, got 'abc'"),
                                       ("Kd xyz 0.5 0.5 0.5", "Kd xyz is not supported"),
                                       ("Kd 0.5 0.5", "Kd must be 1 or 3 numbers"),
                                       ("d", "d needs a number"), ("Ni", "Ni needs a number")])
def test_bad_mtl_lines_name_the_material_and_key(tmp_path, line, want):
    path = write_obj_quad(tmp_path, f"newmtl lab\n{line}\n")
    with pytest.raises(SceneError) as e:
        Mesh(file=str(path))
    message = str(e.value)
    assert "\n" not in message and "quad.obj" in message and "material lab" in message and want in message, message


def test_obj_kd_multiplies_map_kd_and_d_gives_transparency(tmp_path, capsys):
    png(tmp_path / "tex.png", np.full((2, 2, 3), 200, np.uint8))
    obj = write_obj_quad(tmp_path, "newmtl a\nKd 0.5 0.25 1\nNi 1.33\nTr 1\nmap_Kd tex.png\n")
    mesh = Mesh(file=str(obj))
    assert "Tr is ignored" in capsys.readouterr().err
    albedo = albedo_reference(scene_of(mesh)).reshape(-1, 3)
    _, inside = quad_hits(scene_of())
    np.testing.assert_allclose(albedo[inside], np.broadcast_to(srgb(200) * np.array([0.5, 0.25, 1.0]),
                                                               (inside.sum(), 3)), rtol=1e-6)
    from raytracer.core.mesh_materials import mesh_materials

    (m,) = mesh_materials(mesh)
    assert m.ior == 1.33 and m.transparency == 0.0 and m.reflectivity == 0.0
    # d: tau = 1 - d, Tr beside it ignored; the geometry itself, as Mesh refuses an open quad that is transparent
    from raytracer.core.mesh import read_geometry

    (glass,) = read_geometry(write_obj_quad(tmp_path, "newmtl a\nd 0.25\nTr 1\n", name="glass")).look.materials
    assert glass.transparency == 0.75


# --- vertex colours, per-primitive materials, overrides ---------------------------------------------


COLOURS = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 1.0, 1.0]])


def _barycentric_truth(p: np.ndarray, colours: np.ndarray = COLOURS) -> np.ndarray:
    """The colour interpolated with barycentrics over faces (0, 1, 2) and (0, 2, 3) at points p (x, y), `colours`
    at the quad's corners."""
    out = np.zeros((len(p), 3))
    v = QUAD_V[:, :2].astype(float)
    for face in QUAD_F:
        a, b, c = v[face]
        m = np.array([[b[0] - a[0], c[0] - a[0]], [b[1] - a[1], c[1] - a[1]]])
        lam = np.linalg.solve(m, (p - a).T).T
        b1, b2 = lam[:, 0], lam[:, 1]
        b0 = 1 - b1 - b2
        on = (b0 >= -1e-9) & (b1 >= -1e-9) & (b2 >= -1e-9)
        col = b0[:, None] * colours[face[0]] + b1[:, None] * colours[face[1]] + b2[:, None] * colours[face[2]]
        out[on] = col[on]
    return out


def test_gltf_vertex_colours_multiply_rho_with_barycentric_interpolation(tmp_path):
    """COLOR_0 without a material: glTF's default material (factor 1) times the interpolated colours."""
    path = write_glb(tmp_path / "vc.glb", [{"v": QUAD_V, "f": QUAD_F, "color": COLOURS}])
    scene = scene_of(Mesh(file=str(path)))
    albedo = albedo_reference(scene).reshape(-1, 3)
    p, inside = quad_hits(scene)
    np.testing.assert_allclose(albedo[inside], _barycentric_truth(p[inside]), atol=1e-6)
    from raytracer.core.mesh_materials import mesh_materials

    assert mesh_materials(scene.meshes[0])[0].reflectivity == 1.0  # glTF's default metallicFactor


@pytest.mark.parametrize("with_material", [False, True], ids=["no material", "textured material"])
def test_gltf_vertex_colours_are_the_files_floats_with_or_without_a_material(tmp_path, with_material):
    """COLOR_0 is linear float in the file: kept exactly (float32), not quantised to 8 bits (0.001 is not 0),
    and kept when the primitive also has a material and a texture (rho = factor x texel x COLOR_0)."""
    c = np.array([[0.01, 0.2, 0.7], [0.001, 0.5, 0.3], [0.9, 0.0123, 0.05], [0.3, 0.3, 0.3]])
    prim = {"v": QUAD_V, "f": QUAD_F, "color": c}
    args: tuple = ()
    if with_material:
        prim |= {"uv": np.zeros((4, 2)), "material": 0}
        args = ([{"pbrMetallicRoughness": {"metallicFactor": 0.0, "baseColorTexture": {"index": 0}}}],
                [png_bytes(np.full((2, 2, 3), 255, np.uint8))])
    mesh = Mesh(file=str(write_glb(tmp_path / "vc.glb", [prim], *args)))
    assert mesh.geometry.look.colors is not None
    np.testing.assert_allclose(mesh.geometry.look.colors, c.astype(np.float32), rtol=1e-7)


def test_ply_vertex_colours_are_srgb(tmp_path):
    c8 = (COLOURS * 255).astype(np.uint8)
    c8[3] = (128, 64, 32)
    header = ["ply", "format ascii 1.0", "element vertex 4", "property float x", "property float y",
              "property float z", "property uchar red", "property uchar green", "property uchar blue",
              "element face 2", "property list uchar int vertex_indices", "end_header"]
    rows = [f"{x} {y} {z} {r} {g} {b}" for (x, y, z), (r, g, b) in zip(QUAD_V.tolist(), c8.tolist(), strict=True)]
    rows += [f"3 {a} {b} {c}" for a, b, c in QUAD_F.tolist()]
    (tmp_path / "vc.ply").write_text("\n".join(header + rows) + "\n")
    scene = scene_of(Mesh(file=str(tmp_path / "vc.ply")))
    albedo = albedo_reference(scene).reshape(-1, 3)
    p, inside = quad_hits(scene)
    np.testing.assert_allclose(albedo[inside], _barycentric_truth(p[inside], srgb(c8)), atol=1e-6)


def two_material_glb(folder: Path) -> Path:
    """Left half (x < 0) material 0 red and shiny, right half material 1 blue; one mesh, two primitives."""
    left = np.array([[-1, -1, 0], [0, -1, 0], [0, 1, 0], [-1, 1, 0]], np.float32)
    mats = [{"name": "paint", "pbrMetallicRoughness": {"baseColorFactor": [0.9, 0.1, 0.1, 1], "metallicFactor": 0.25}},
            {"name": "tyre", "pbrMetallicRoughness": {"baseColorFactor": [0.1, 0.2, 0.8, 1], "metallicFactor": 0.0}}]
    return write_glb(folder / "two.glb", [{"v": left, "f": QUAD_F, "material": 0},
                                          {"v": left + [1, 0, 0], "f": QUAD_F, "material": 1}], mats)


def test_each_gltf_primitive_keeps_its_material(tmp_path):
    scene = scene_of(Mesh(file=str(two_material_glb(tmp_path))))
    albedo = albedo_reference(scene).reshape(-1, 3)
    p, inside = quad_hits(scene)
    left, right = inside & (p[:, 0] < -0.05), inside & (p[:, 0] > 0.05)
    np.testing.assert_allclose(albedo[left], np.broadcast_to([0.9, 0.1, 0.1], (left.sum(), 3)), rtol=1e-12)
    np.testing.assert_allclose(albedo[right], np.broadcast_to([0.1, 0.2, 0.8], (right.sum(), 3)), rtol=1e-12)
    from raytracer.core.mesh_materials import mesh_materials

    assert [(m.name, m.reflectivity) for m in mesh_materials(scene.meshes[0])] == [("paint", 0.25), ("tyre", 0.0)]


@pytest.mark.parametrize("names", [(None, None), ("m", "m")], ids=["unnamed", "duplicate"])
def test_gltf_materials_follow_the_primitive_not_the_name(tmp_path, names):
    """Unnamed or duplicate material names: each primitive still gets its own material (matched by order)."""
    mats = [{"pbrMetallicRoughness": {"baseColorFactor": c, "metallicFactor": 0.0}}
            for c in ([0.9, 0.1, 0.1, 1], [0.1, 0.2, 0.8, 1])]
    for m, n in zip(mats, names, strict=True):
        if n is not None:
            m["name"] = n
    left = QUAD_V * [0.5, 1, 1] + [-0.5, 0, 0]
    path = write_glb(tmp_path / "anon.glb", [{"v": left, "f": QUAD_F, "material": 1},
                                             {"v": left + [1, 0, 0], "f": QUAD_F, "material": 0}], mats)
    scene = scene_of(Mesh(file=str(path)))
    albedo = albedo_reference(scene).reshape(-1, 3)
    p, inside = quad_hits(scene)
    left_px, right_px = inside & (p[:, 0] < -0.05), inside & (p[:, 0] > 0.05)
    np.testing.assert_allclose(albedo[left_px], np.broadcast_to([0.1, 0.2, 0.8], (left_px.sum(), 3)), rtol=1e-12)
    np.testing.assert_allclose(albedo[right_px], np.broadcast_to([0.9, 0.1, 0.1], (right_px.sum(), 3)), rtol=1e-12)


def test_scene_keys_override_every_material_of_the_mesh(tmp_path):
    textured_quad_glb(tmp_path)
    two_material_glb(tmp_path)
    (tmp_path / "s.toml").write_text(
        '[[mesh]]\nfile = "quad.glb"\ncolor = [0.3, 0.6, 0.9]\n\n'
        '[[mesh]]\nfile = "two.glb"\nreflectivity = 0.5\nposition = [0, 0, -3]\n\n'
        '[[mesh]]\nfile = "two.glb"\nmaterials = "scene"\nposition = [0, 0, -6]\n'
        '[[mesh]]\nfile = "two.glb"\ncolor = [0.8, 0.8, 0.8]\nposition = [0, 0, -9]\n')
    scene = load_scene(tmp_path / "s.toml")
    from raytracer.core.mesh_materials import mesh_materials

    (painted,) = mesh_materials(scene.meshes[0])
    assert painted.color == (0.3, 0.6, 0.9) and painted.texture == -1 and not painted.vertex_colors
    a, b = mesh_materials(scene.meshes[1])
    assert (a.reflectivity, b.reflectivity) == (0.5, 0.5) and a.color == (0.9, 0.1, 0.1)  # the rest: the file's
    (plain,) = mesh_materials(scene.meshes[2])
    assert plain.color == (0.8, 0.8, 0.8) and plain.reflectivity == 0.0
    # a key set in the file to its default value still wins (the scene's color = 0.8)
    assert [m.color for m in mesh_materials(scene.meshes[3])] == [(0.8, 0.8, 0.8)] * 2
    albedo = albedo_reference(scene_of(scene.meshes[0])).reshape(-1, 3)
    _, inside = quad_hits(scene_of())
    np.testing.assert_allclose(albedo[inside], np.broadcast_to([0.3, 0.6, 0.9], (inside.sum(), 3)))
    # Save as writes the overrides only, so the file's materials come back
    from raytracer.core.writer import scene_to_toml

    (tmp_path / "back.toml").write_text(scene_to_toml(scene, tmp_path))
    again = load_scene(tmp_path / "back.toml")
    for m0, m1 in zip(scene.meshes, again.meshes, strict=True):
        assert mesh_materials(m0) == mesh_materials(m1)


def test_a_file_without_colour_information_keeps_the_scene_default():
    mesh = Mesh(file=str(ROOT / "scenes" / "models" / "icosphere.obj"))
    assert mesh.geometry.look is None


# --- bad input ----------------------------------------------------------------------------------------


def _scene_file(folder: Path, mesh_lines: str) -> Path:
    path = folder / "bad.toml"
    path.write_text(f"[[mesh]]\n{mesh_lines}\n")
    return path


@pytest.mark.parametrize("case", ["missing", "not an image", "nan uv", "metallic 2", "materials value"])
def test_bad_input_is_one_line_naming_scene_key_and_model(tmp_path, case):
    uv_ok = np.array([[0, 1], [1, 1], [1, 0], [0, 0]], float)
    mat = [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}, "metallicFactor": 0.0}}]
    extra = ""
    if case == "missing":
        path = write_obj_quad(tmp_path, "newmtl a\nmap_Kd gone.png\n")
        want = "gone.png"
    elif case == "not an image":
        (tmp_path / "fake.png").write_text("hello")
        path = write_obj_quad(tmp_path, "newmtl a\nmap_Kd fake.png\n")
        want = "not a readable image"
    elif case == "nan uv":
        uv = uv_ok.copy()
        uv[2, 0] = np.nan
        path = write_glb(tmp_path / "m.glb", [{"v": QUAD_V, "f": QUAD_F, "uv": uv, "material": 0}], mat,
                         [png_bytes(ORIENT8)])
        want = "not finite"
    elif case == "metallic 2":
        bad = [{"pbrMetallicRoughness": {"metallicFactor": 2.0}}]
        path = write_glb(tmp_path / "m.glb", [{"v": QUAD_V, "f": QUAD_F, "material": 0}], bad)
        want = "metallicFactor must be in [0, 1]"
    else:
        path = write_glb(tmp_path / "m.glb", [{"v": QUAD_V, "f": QUAD_F, "color": COLOURS}])
        extra = 'materials = "paint"'
        want = "must be one of 'file', 'scene'"
    scene_file = _scene_file(tmp_path, f'file = "{path.name}"\n{extra}')
    with pytest.raises(SceneError) as e:
        load_scene(scene_file)
    message = str(e.value)
    assert "\n" not in message and want in message and "object at 0x" not in message, message
    assert "bad.toml" in message and "mesh[0]" in message, message
    assert path.name in message, message
    if case == "missing":  # the CLI: exit 2, one line, no output file
        out = tmp_path / "out.png"
        run = subprocess.run([sys.executable, "-m", "raytracer", str(scene_file), "-o", str(out), "--cpu"],
                             capture_output=True, text=True, cwd=ROOT)
        assert run.returncode == 2 and len(run.stderr.strip().splitlines()) == 1, run.stderr
        assert not out.exists()


# --- thin-walled transmission ---------------------------------------------------------------------------


def fresnel_truth(cos_i: np.ndarray, eta: float) -> np.ndarray:
    """Unpolarised Fresnel reflectance of a dielectric entered from outside (Hecht), written out here."""
    sin_t = np.sqrt(np.maximum(0.0, 1.0 - cos_i**2)) / eta
    cos_t = np.sqrt(1.0 - sin_t**2)
    rs = (cos_i - eta * cos_t) / (cos_i + eta * cos_t)
    rp = (eta * cos_i - cos_t) / (eta * cos_i + cos_t)
    return 0.5 * (rs**2 + rp**2)


def thin_pane(tmp_path: Path) -> Mesh:
    mat = [{"name": "window", "pbrMetallicRoughness": {"baseColorFactor": [1, 1, 1, 1], "metallicFactor": 0.0},
            "extensions": {"KHR_materials_transmission": {"transmissionFactor": 1.0},
                           "KHR_materials_ior": {"ior": 1.5}}}]
    path = write_glb(tmp_path / "pane.glb", [{"v": QUAD_V * 3, "f": QUAD_F, "material": 0}], mat)
    return Mesh(file=str(path), rotation=PANE_ROTATION)  # open: a thin wall needs no closed surface


PANE_ROTATION = (25.0, 35.0, 0.0)


def thin_scene(tmp_path: Path, **kw) -> Scene:
    return scene_of(thin_pane(tmp_path), lights=(), sky=Sky(zenith=(0.1, 0.3, 0.9), horizon=(0.9, 0.6, 0.3)),
                    camera=Camera(position=(0.0, 0.4, 2.2), pitch=-12.0, fov=50.0), **kw)


def test_a_thin_pane_passes_the_sky_behind_unchanged_in_direction_times_1_minus_f(tmp_path):
    """L = F sky(r) + (1 - F) sky(d): the transmitted ray is not bent, and no Beer-Lambert; tau = 1, no light."""
    from raytracer.reference.sky import sky

    scene = thin_scene(tmp_path)
    image = render_reference(scene).reshape(-1, 3)
    d = primary_rays(scene.camera, W, H)
    d = d / np.linalg.norm(d, axis=1, keepdims=True)
    from raytracer.core.mesh import rotation_matrix

    rot = rotation_matrix(PANE_ROTATION)
    n = rot @ np.array([0.0, 0.0, 1.0])
    cos = np.abs(d @ n)
    f = fresnel_truth(cos, 1.5)[:, None]
    r = d - 2.0 * (d @ n)[:, None] * n
    from raytracer.reference.world import world_at

    sky_params = world_at(scene, 0.0).sky
    truth = f * sky(r, sky_params) + (1.0 - f) * sky(d, sky_params)
    o = np.asarray(scene.camera.position)
    t = -(o @ n) / (d @ n)
    p = o + t[:, None] * d
    local = p @ rot  # rows: R^T p, the pane's own coordinates
    on = (t > 0) & (np.abs(local[:, 0]) < 2.9) & (np.abs(local[:, 1]) < 2.9)
    assert on.sum() > 0.5 * W * H
    np.testing.assert_allclose(image[on], truth[on], rtol=1e-9, atol=1e-12)
    assert np.abs(truth[on] - sky(d[on], sky_params)).max() > 1e-3  # the pane is visible: F matters


def test_gltf_volume_attenuation_is_the_absorption_minus_ln_colour_over_distance(tmp_path):
    """KHR_materials_volume: light keeps attenuationColor after attenuationDistance, so sigma = -ln(c) / d per
    channel (Beer-Lambert), and thicknessFactor > 0 makes the material a volume, not thin-walled."""
    from raytracer.core.mesh import read_geometry

    colour, distance = [0.5, 0.25, 1.0], 2.0
    mat = [{"name": "glass", "pbrMetallicRoughness": {"metallicFactor": 0.0},
            "extensions": {"KHR_materials_transmission": {"transmissionFactor": 1.0},
                           "KHR_materials_volume": {"thicknessFactor": 1.0, "attenuationColor": colour,
                                                    "attenuationDistance": distance}}}]
    path = write_glb(tmp_path / "volume.glb", [{"v": QUAD_V, "f": QUAD_F, "material": 0}], mat)
    (glass,) = read_geometry(path).look.materials  # the geometry: Mesh refuses an open quad with a volume
    np.testing.assert_allclose(glass.absorption, -np.log(colour) / distance, rtol=1e-15, atol=0.0)
    assert not glass.thin and glass.transparency == 1.0


# --- GPU against the reference ---------------------------------------------------------------------------


def gpu_image(scene: Scene, view: str = "shaded", **options) -> np.ndarray:
    from tests.test_mesh_gpu import gpu_image as draw

    return draw(scene, view=view, **options)


def gpu_scene(tmp_path: Path) -> Scene:
    """A textured quad (two wrap modes), a multi-material glTF, a vertex-coloured glTF, a thin pane and a sphere
    and checker floor: one scene whose GPU image is held to docs/accuracy.md's mesh bounds."""
    glass = thin_pane(tmp_path)
    meshes = (
        Mesh(file=str(textured_quad_glb(tmp_path, -0.3, 1.3, {"wrapS": 33648, "wrapT": 33071})),
             position=(-1.2, 1.0, -0.5), scale=0.7, rotation=(0.0, 20.0, 0.0)),
        Mesh(file=str(two_material_glb(tmp_path)), position=(1.2, 1.0, -0.8), scale=0.7, rotation=(0.0, -25.0, 0.0)),
        Mesh(file=str(write_glb(tmp_path / "vc.glb", [{"v": QUAD_V, "f": QUAD_F, "color": COLOURS}])),
             position=(0.0, 0.4, -1.5), scale=0.5, rotation=(-60.0, 0.0, 0.0), reflectivity=0.0),
        replace(glass, position=(0.3, 0.8, 0.8), scale=(0.2, 0.25, 1.0)),
    )
    ground = Plane(position=(0.0, 0.0, 0.0), checker_color=(0.2, 0.2, 0.25))
    return Scene(camera=Camera(position=(0.0, 1.4, 3.5), pitch=-12.0, fov=60.0),
                 render=Render(width=64, height=48, max_bounces=3, ambient=(0.08, 0.08, 0.08)), sky=SKY,
                 meshes=meshes, planes=(ground,), spheres=(Sphere(position=(0.0, 0.4, 0.0), radius=0.35),),
                 lights=(Light(position=(3.0, 6.0, 4.0), color=(0.8, 0.75, 0.7)), Light(position=(-4.0, 5.0, 2.0))))


def test_gpu_matches_the_reference_on_file_materials(gl, tmp_path):
    """docs/accuracy.md's mesh bounds (p99 <= 2e-3, mean <= 5e-4), specialised, general and --double shader."""
    scene = gpu_scene(tmp_path)
    ref = render_reference(scene)
    for options in ({}, {"general": True}, {"double": True}):
        image = gpu_image(scene, **options)
        assert np.isfinite(image).all()
        m = image_metrics(image, ref)
        assert m["p99_abs"] <= 2e-3 and m["mean_abs"] <= 5e-4, f"{options}: {m}"


def test_the_albedo_view_matches_the_reference(gl, tmp_path):
    scene = gpu_scene(tmp_path)
    ref = albedo_reference(scene)
    image = gpu_image(scene, view="albedo")
    m = image_metrics(image, ref)
    assert m["p99_abs"] <= 2e-3 and m["mean_abs"] <= 5e-4, m
    assert np.ptp(ref.reshape(-1, 3), axis=0).min() > 0.5  # textures, vertex colours and paint are seen


def test_the_thin_pane_on_the_gpu_is_the_closed_form(gl, tmp_path):
    scene = thin_scene(tmp_path)
    m = image_metrics(gpu_image(scene), render_reference(scene))
    assert m["p99_abs"] <= 2e-3 and m["mean_abs"] <= 5e-4, m


def test_scenes_without_file_materials_compile_without_them():
    from raytracer.gpu.shader_source import ShaderConfig

    scene = Scene(meshes=(Mesh(file=str(ROOT / "scenes" / "models" / "icosphere.ply")),))
    assert ShaderConfig.for_scene(scene).defines()["HAS_MESH_MATERIALS"] == 0
    assert ShaderConfig.for_scene(replace(scene, meshes=(Mesh.from_arrays(QUAD_V, QUAD_F),))).mesh_materials is False


def test_the_inspector_names_the_material_uv_texel_and_rho(tmp_path):
    from raytracer.inspector.trace import inspect_scene

    scene = scene_of(Mesh(file=str(textured_quad_glb(tmp_path, -0.3, 1.3))), w=W, h=H)
    albedo = albedo_reference(scene)
    p, _ = quad_hits(scene)
    x, y = W // 2 + 5, H // 2 - 4
    hit = inspect_scene(scene, x, y).root.hit
    m = hit.material
    assert (m.name, m.index) == ("label", 0)
    s = -0.3 + 1.6 * (p[y * W + x, 0] + 1.0) / 2.0
    t = -0.3 + 1.6 * (1.0 - p[y * W + x, 1]) / 2.0
    np.testing.assert_allclose(m.uv, (s, 1.0 - t), atol=1e-9)  # trimesh's v = 1 - glTF's t
    np.testing.assert_allclose(m.texel, bilinear_truth(srgb(TEXELS8), np.array([s]), np.array([t]))[0], atol=1e-6)
    np.testing.assert_allclose(m.rho, albedo[y, x], rtol=1e-12)
    from raytracer.inspector.tree import hit_lines

    assert any("material 0 'label'" in line for line in hit_lines(hit))


def test_the_panel_lists_a_meshs_file_materials(tmp_path):
    from raytracer.core.mesh_materials import material_lines

    mesh = Mesh(file=str(two_material_glb(tmp_path)))
    lines = material_lines(mesh)
    assert lines[1].startswith("  0 'paint': rho [0.9, 0.1, 0.1]") and "k_r 0.25" in lines[1]
    assert lines[2].startswith("  1 'tyre'")
    assert "the scene sets reflectivity" in material_lines(replace(mesh, reflectivity=0.5))[0]
    assert material_lines(replace(mesh, materials="scene")) == []


def test_a_scene_with_file_materials_reads_back_equal(tmp_path):
    from raytracer.core.loader import parse_scene
    from raytracer.core.writer import scene_to_dict

    path = two_material_glb(tmp_path)
    for mesh in (Mesh(file=str(path)), Mesh(file=str(path), color=(0.2, 0.3, 0.4)), Mesh(file=str(path), ior=1.3),
                 Mesh(file=str(path), materials="scene", color=(0.5, 0.5, 0.5))):
        scene = scene_of(mesh)
        assert parse_scene(scene_to_dict(scene, tmp_path), str(tmp_path / "s.toml")) == scene


def test_textures_over_the_memory_budget_are_one_line(tmp_path, monkeypatch):
    from raytracer.core import model_look

    textured_quad_glb(tmp_path)
    scene_file = _scene_file(tmp_path, 'file = "quad.glb"')
    load_scene(scene_file)
    monkeypatch.setattr(model_look, "MAX_TEXTURE_BYTES", 4 * 3 * 12 - 1)  # one byte short of the 4x3 texture
    with pytest.raises(SceneError) as e:
        load_scene(scene_file)
    message = str(e.value)
    assert "bad.toml: mesh:" in message and "quad.glb" in message and "over the budget" in message, message


def test_more_textures_than_the_layer_limit_are_one_line_naming_the_models(tmp_path, monkeypatch):
    from raytracer.core import model_look

    textured_quad_glb(tmp_path)
    textured_quad_glb(tmp_path, name="other.glb")
    scene_file = _scene_file(tmp_path, 'file = "quad.glb"\n[[mesh]]\nfile = "other.glb"')
    load_scene(scene_file)
    monkeypatch.setattr(model_look, "MAX_TEXTURE_LAYERS", 1)  # two textures, one layer allowed
    with pytest.raises(SceneError) as e:
        load_scene(scene_file)
    message = str(e.value)
    assert "\n" not in message and "bad.toml: mesh:" in message and "at most 1 " in message, message
    assert "quad.glb" in message and "other.glb" in message, message


def test_one_file_material_is_edited_and_saved_as_its_own_table(tmp_path):
    """The panel's edit of material k (mesh[i].material[k].key) wins over the mesh's keys and the file, touches
    no other material, and Save as writes it as [mesh.material.NAME], which reads back the same."""
    from raytracer.app.panel_model import apply_edit, value_of
    from raytracer.core.mesh_materials import mesh_materials
    from raytracer.core.writer import scene_to_toml

    scene = scene_of(Mesh(file=str(two_material_glb(tmp_path)), reflectivity=0.5))
    edited = apply_edit(scene, "mesh[0].material[1].color", [0.05, 0.05, 0.05])
    edited = apply_edit(edited, "mesh[0].material[1].reflectivity", 0.0)
    paint, tyre = mesh_materials(edited.meshes[0])
    assert (tyre.color, tyre.reflectivity) == ((0.05, 0.05, 0.05), 0.0)
    assert (paint.color, paint.reflectivity) == ((0.9, 0.1, 0.1), 0.5)  # the file's colour, the mesh's k_r
    assert value_of(edited, "mesh[0].material[1].reflectivity") == 0.0
    with pytest.raises(SceneError, match="reflectivity"):
        apply_edit(edited, "mesh[0].material[0].reflectivity", 3.0)
    with pytest.raises(SceneError, match="no file material 7"):
        apply_edit(edited, "mesh[0].material[7].color", [1, 1, 1])
    text = scene_to_toml(edited, tmp_path)
    assert "[mesh.material.tyre]" in text
    (tmp_path / "saved.toml").write_text(text)
    again = load_scene(tmp_path / "saved.toml")
    assert mesh_materials(again.meshes[0]) == mesh_materials(edited.meshes[0])
    albedo = albedo_reference(scene_of(again.meshes[0])).reshape(-1, 3)
    p, inside = quad_hits(scene_of())
    right = inside & (p[:, 0] > 0.05)
    np.testing.assert_allclose(albedo[right], np.broadcast_to([0.05, 0.05, 0.05], (right.sum(), 3)))


def test_a_material_edit_reaches_the_gpu_without_a_new_upload_of_the_geometry(gl, tmp_path):
    """One renderer: the file materials' scene, then the same with material 1 painted: the albedo view follows
    the reference both times (the material buffers are written again, the BVH is kept)."""
    from raytracer.app.panel_model import apply_edit
    from raytracer.core.fly_camera import FlyCamera
    from raytracer.gpu.renderer import GpuRenderer

    scene = scene_of(Mesh(file=str(two_material_glb(tmp_path))), w=32, h=24)
    edited = apply_edit(scene, "mesh[0].material[1].color", [0.0, 1.0, 0.0])
    renderer = GpuRenderer(scene, view="albedo")
    target = renderer.new_target(32, 24)
    try:
        nodes = None
        for s in (scene, edited):
            renderer.set_scene(s)
            renderer.active.draw(FlyCamera.from_scene(s.camera), s.lights_at(0.0), target)
            np.testing.assert_allclose(target.read(3), albedo_reference(s), atol=1e-6)
            buffers = renderer.active.meshes
            nodes = buffers.textures["uMeshNodes"] if nodes is None else nodes
            assert buffers.textures["uMeshNodes"] is nodes  # the geometry stayed
    finally:
        target.delete()
        renderer.delete()


def test_the_fresnel_plot_lists_glass_meshes_beside_glass_spheres(tmp_path):
    """The panel's Fresnel plot rows: each glass sphere, each transparent file material (with its own ior) and
    each transparent mesh without file materials; opaque materials are not listed."""
    from raytracer.window.panel import glass_list

    mats = [{"name": "paint", "pbrMetallicRoughness": {"metallicFactor": 0.0}},
            {"name": "pane", "pbrMetallicRoughness": {"metallicFactor": 0.0},
             "extensions": {"KHR_materials_transmission": {"transmissionFactor": 0.9},
                            "KHR_materials_ior": {"ior": 1.4}}}]
    path = write_glb(tmp_path / "g.glb", [{"v": QUAD_V, "f": QUAD_F, "material": 0},
                                          {"v": QUAD_V + [0, 0, 1], "f": QUAD_F, "material": 1}], mats)
    scene = scene_of(Mesh(file=str(path)), Mesh(file=str(ROOT / "scenes" / "models" / "icosphere.obj"),
                                                 transparency=1.0, ior=1.2),
                     spheres=(Sphere(position=(0.0, 0.0, -3.0), radius=0.5, transparency=1.0, ior=1.3),
                              Sphere(position=(2.0, 0.0, -3.0), radius=0.5)))
    rows = glass_list(scene)
    assert [(kind, i, ior) for kind, i, _, ior in rows] == [("sphere", 0, 1.3), ("mesh", 0, 1.4), ("mesh", 1, 1.2)]
    assert "pane" in rows[1][2]
