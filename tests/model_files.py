"""Test models with materials, textures and vertex colours (issue #27), written into a tmp folder: glTF/GLB by
hand (exact factors, extensions and samplers, which trimesh's exporter cannot write), OBJ + MTL + PNG as text."""

from __future__ import annotations

import json
import struct
from pathlib import Path

import numpy as np
from PIL import Image

# A unit quad in z = 0 facing +z, corners (-1, -1), (1, -1), (1, 1), (-1, 1).
QUAD_V = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], np.float32)
QUAD_F = np.array([[0, 1, 2], [0, 2, 3]], np.uint32)


def png(path: Path, texels: np.ndarray) -> Path:
    """An 8-bit RGB PNG of (H, W, 3) uint8 texels, row 0 the top row."""
    Image.fromarray(np.asarray(texels, np.uint8), "RGB").save(path)
    return path


def _pad(b: bytes, fill: bytes = b"\0") -> bytes:
    return b + fill * (-len(b) % 4)


def write_glb(path: Path, primitives: list[dict], materials: list[dict] | None = None,
              images: list[bytes] | None = None, samplers: list[dict] | None = None) -> Path:
    """A GLB with one mesh of `primitives`, each {"v": (n, 3), "f": (m, 3), "uv": (n, 2) glTF uv (origin top
    left), "color": (n, 3) linear, "material": index}; `images` are PNG bytes, texture i = image i."""
    blob = b""
    views: list[dict] = []
    accessors: list[dict] = []

    def add(array: np.ndarray, kind: str, component: int, target: int | None = None) -> int:
        nonlocal blob
        data = np.ascontiguousarray(array).tobytes()
        view = {"buffer": 0, "byteOffset": len(blob), "byteLength": len(data)}
        if target:
            view["target"] = target
        views.append(view)
        blob = _pad(blob + data)
        acc = {"bufferView": len(views) - 1, "componentType": component, "count": len(array), "type": kind}
        if kind == "VEC3" and component == 5126 and target == 34962:
            acc["min"], acc["max"] = np.min(array, 0).tolist(), np.max(array, 0).tolist()
        accessors.append(acc)
        return len(accessors) - 1

    prims = []
    for p in primitives:
        attributes = {"POSITION": add(np.asarray(p["v"], np.float32), "VEC3", 5126, 34962)}
        if "uv" in p:
            attributes["TEXCOORD_0"] = add(np.asarray(p["uv"], np.float32), "VEC2", 5126, 34962)
        if "color" in p:
            attributes["COLOR_0"] = add(np.asarray(p["color"], np.float32), "VEC3", 5126, 34962)
        indices = add(np.asarray(p["f"], np.uint32).reshape(-1), "SCALAR", 5125, 34963)
        prim = {"attributes": attributes, "indices": indices}
        if "material" in p:
            prim["material"] = p["material"]
        prims.append(prim)
    doc: dict = {"asset": {"version": "2.0"}, "scenes": [{"nodes": [0]}], "scene": 0, "nodes": [{"mesh": 0}],
                 "meshes": [{"primitives": prims}]}
    if materials:
        doc["materials"] = materials
    if images:
        doc["images"] = []
        for im in images:
            views.append({"buffer": 0, "byteOffset": len(blob), "byteLength": len(im)})
            blob = _pad(blob + im)
            doc["images"].append({"bufferView": len(views) - 1, "mimeType": "image/png"})
        doc["textures"] = [{"source": i, **({"sampler": i} if samplers else {})} for i in range(len(images))]
        if samplers:
            doc["samplers"] = samplers
    doc["accessors"], doc["bufferViews"], doc["buffers"] = accessors, views, [{"byteLength": len(blob)}]
    js = _pad(json.dumps(doc).encode(), b" ")
    body = struct.pack("<II", len(js), 0x4E4F534A) + js + struct.pack("<II", len(blob), 0x004E4942) + blob
    path.write_bytes(struct.pack("<III", 0x46546C67, 2, 12 + len(body)) + body)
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
