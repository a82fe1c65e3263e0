"""Test models with materials, textures and vertex colours (issue #27), written into a tmp folder: GLB by hand
(raytracer/tools/glb.py: exact factors, extensions and samplers, which trimesh's exporter cannot write), OBJ + MTL
+ PNG as text."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image

from raytracer.tools.glb import write_glb  # noqa: F401  (the tests import it from here)

# A unit quad in z = 0 facing +z, corners (-1, -1), (1, -1), (1, 1), (-1, 1).
QUAD_V = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], np.float32)
QUAD_F = np.array([[0, 1, 2], [0, 2, 3]], np.uint32)


def png(path: Path, texels: np.ndarray) -> Path:
    """An 8-bit RGB PNG of (H, W, 3) uint8 texels, row 0 the top row."""
    Image.fromarray(np.asarray(texels, np.uint8), "RGB").save(path)
    return path


def png_bytes(texels: np.ndarray) -> bytes:
    import io

    buf = io.BytesIO()
    Image.fromarray(np.asarray(texels, np.uint8), "RGB").save(buf, format="PNG")
    return buf.getvalue()


def write_obj_quad(folder: Path, mtl: str, faces_materials: tuple[str, str] = ("a", "a"), name: str = "quad") -> Path:
    """An OBJ quad (uv (0,0) at the bottom-left corner, OBJ's convention) with its MTL text."""
    (folder / f"{name}.mtl").write_text(mtl)
    lines = [f"mtllib {name}.mtl"]
    lines += [f"v {x} {y} {z}" for x, y, z in QUAD_V.tolist()]
    lines += ["vt 0 0", "vt 1 0", "vt 1 1", "vt 0 1"]
    for (a, b, c), m in zip(QUAD_F.tolist(), faces_materials, strict=True):
        lines += [f"usemtl {m}", f"f {a + 1}/{a + 1} {b + 1}/{b + 1} {c + 1}/{c + 1}"]
    path = folder / f"{name}.obj"
    path.write_text("\n".join(lines) + "\n")
    return path
