"""A textured, multi-material model made here (issue #27): Newell's teapot (tools/models.py) with a procedural
label texture in spherical uv on its body and a second, untextured material on its lid, written as a GLB with
its texture embedded (`python -m raytracer.tools.textured_model out.glb`).  Made by this project, no third-party
content: free to ship (see docs/materials.md).  The mesh benchmark's textured row uses the same look."""

from __future__ import annotations

import io
import sys
from pathlib import Path

import numpy as np

from ..core.image_io import srgb_decode
from ..core.mesh import MeshGeometry
from ..core.model_look import FileMaterial, ModelLook
from .glb import GlbBuffer, glb_bytes
from .models import teapot


def label_texture(size: int = 512) -> np.ndarray:
    """(size, size, 3) uint8 sRGB: stripes, a checker band and a gradient, so orientation and filtering show."""
    y, x = np.mgrid[0:size, 0:size] / size
    r = 0.5 + 0.5 * np.cos(2 * np.pi * 6 * x)
    g = np.where((np.floor(x * 16) + np.floor(y * 8)) % 2 == 0, 0.85, 0.25)
    b = 1.0 - y
    band = (y > 0.4) & (y < 0.6)
    rgb = np.stack([np.where(band, 0.95, r * 0.9), np.where(band, g, 0.3 + 0.4 * y), np.where(band, 0.2, b)], -1)
    return np.round(np.clip(rgb, 0, 1) * 255).astype(np.uint8)


def spherical_uv(vertices: np.ndarray) -> np.ndarray:
    """uv (trimesh's convention, v up) of each vertex by its direction from the centre: u = azimuth / 2 pi."""
    c = vertices - vertices.mean(axis=0)
    u = (np.arctan2(c[:, 0], c[:, 1]) / (2 * np.pi)) % 1.0
    v = 0.5 + np.arctan2(c[:, 2], np.hypot(c[:, 0], c[:, 1])) / np.pi
    return np.stack([u, v], -1)


def textured_teapot(n: int = 12, size: int = 512) -> MeshGeometry:
    """The teapot with its label texture on every face below the lid's height, a plain red glaze above."""
    vertices, faces = teapot(n)
    z = vertices[faces].mean(axis=1)[:, 2]
    material = np.where(z > np.quantile(vertices[:, 2], 0.9), 1, 0)
    texels = srgb_decode(label_texture(size)).astype(np.float32)
    mats = (FileMaterial("label", (1.0, 1.0, 1.0), 0.0, texture=0), FileMaterial("glaze", (0.7, 0.08, 0.05), 0.2))
    look = ModelLook(mats, material, spherical_uv(vertices), None, (texels,), ("label (procedural)",))
    return MeshGeometry(vertices, faces, look=look)


def write_glb(geometry: MeshGeometry, path: Path) -> None:
    """The textured teapot as a GLB: two primitives (one per material), uv as glTF's (origin top left), the
    label texture at the size of the geometry's own."""
    from PIL import Image

    from ..core.image_io import write_atomic

    look = geometry.look
    buffer, prims = GlbBuffer(), []
    for k in range(len(look.materials)):
        f = geometry.faces[look.face_material == k]
        used, inverse = np.unique(f, return_inverse=True)
        uv = look.uv[used].copy()
        uv[:, 1] = 1.0 - uv[:, 1]  # glTF's v runs down from the top row
        position = geometry.vertices[used].astype(np.float32)
        attributes = {"POSITION": buffer.accessor(position, "VEC3", 5126, 34962),
                      "TEXCOORD_0": buffer.accessor(uv.astype(np.float32), "VEC2", 5126, 34962)}
        indices = buffer.accessor(inverse.reshape(-1).astype(np.uint32), "SCALAR", 5125, 34963)
        prims.append({"attributes": attributes, "indices": indices, "material": k})
    png = io.BytesIO()
    # the geometry holds the decoded floats
    Image.fromarray(label_texture(look.textures[0].shape[0])).save(png, format="PNG")
    image = buffer.view(png.getvalue())
    materials = [{"name": "label", "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}, "metallicFactor": 0.0}},
                 {"name": "glaze", "pbrMetallicRoughness": {"baseColorFactor": [0.7, 0.08, 0.05, 1.0],
                                                             "metallicFactor": 0.2}}]
    doc = {"asset": {"version": "2.0", "generator": "raytracer.tools.textured_model"}, "scene": 0,
           "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}], "meshes": [{"name": "teapot", "primitives": prims}],
           "materials": materials, "images": [{"bufferView": image, "mimeType": "image/png"}],
           "textures": [{"source": 0}]}
    write_atomic(str(path), glb_bytes(doc, buffer), "write_glb")


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 1:
        print("usage: python -m raytracer.tools.textured_model OUT.glb", file=sys.stderr)
        return 2
    write_glb(textured_teapot(12, 512), Path(args[0]))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
