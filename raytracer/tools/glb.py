"""Writing GLB files by hand (glTF 2.0, "GLB File Format Specification"): exact factors, extensions and samplers,
which trimesh's exporter cannot write.  Used by tools/textured_model.py and the tests' model files."""

from __future__ import annotations

import json
import struct
from pathlib import Path

import numpy as np


def _pad(b: bytes, fill: bytes = b"\0") -> bytes:
    return b + fill * (-len(b) % 4)  # GLB chunks and buffer views start on 4-byte boundaries


class GlbBuffer:
    """The BIN chunk being built: its bytes, buffer views and accessors (all in buffer 0)."""

    def __init__(self) -> None:
        self.blob = b""
        self.views: list[dict] = []
        self.accessors: list[dict] = []

    def view(self, data: bytes, target: int | None = None) -> int:
        """A buffer view of `data` (an image, or an accessor's values); its index."""
        view = {"buffer": 0, "byteOffset": len(self.blob), "byteLength": len(data)}
        if target:
            view["target"] = target
        self.views.append(view)
        self.blob = _pad(self.blob + data)
        return len(self.views) - 1

    def accessor(self, array: np.ndarray, kind: str, component: int, target: int | None = None) -> int:
        """An accessor of `array` (already of the component type) in a view of its own; its index."""
        view = self.view(np.ascontiguousarray(array).tobytes(), target)
        acc = {"bufferView": view, "componentType": component, "count": len(array), "type": kind}
        if kind == "VEC3" and component == 5126 and target == 34962:  # POSITION needs min and max (glTF 3.7.2.1)
            acc["min"], acc["max"] = np.min(array, 0).tolist(), np.max(array, 0).tolist()
        self.accessors.append(acc)
        return len(self.accessors) - 1


def glb_bytes(doc: dict, buffer: GlbBuffer) -> bytes:
    """The GLB of `doc` (its keys kept in order) with `buffer` as its BIN chunk and buffer 0."""
    doc["accessors"], doc["bufferViews"], doc["buffers"] = buffer.accessors, buffer.views, [
        {"byteLength": len(buffer.blob)}]
    js = _pad(json.dumps(doc).encode(), b" ")  # the JSON chunk is padded with spaces
    body = struct.pack("<II", len(js), 0x4E4F534A) + js + struct.pack("<II", len(buffer.blob), 0x004E4942)
    body += buffer.blob
    return struct.pack("<III", 0x46546C67, 2, 12 + len(body)) + body


def write_glb(path: Path, primitives: list[dict], materials: list[dict] | None = None,
              images: list[bytes] | None = None, samplers: list[dict] | None = None) -> Path:
    """A GLB with one mesh of `primitives`, each {"v": (n, 3), "f": (m, 3), "uv": (n, 2) glTF uv (origin top
    left), "color": (n, 3) linear, "material": index}; `images` are PNG bytes, texture i = image i."""
    buffer = GlbBuffer()
    prims = []
    for p in primitives:
        attributes = {"POSITION": buffer.accessor(np.asarray(p["v"], np.float32), "VEC3", 5126, 34962)}
        if "uv" in p:
            attributes["TEXCOORD_0"] = buffer.accessor(np.asarray(p["uv"], np.float32), "VEC2", 5126, 34962)
        if "color" in p:
            attributes["COLOR_0"] = buffer.accessor(np.asarray(p["color"], np.float32), "VEC3", 5126, 34962)
        indices = buffer.accessor(np.asarray(p["f"], np.uint32).reshape(-1), "SCALAR", 5125, 34963)
        prim = {"attributes": attributes, "indices": indices}
        if "material" in p:
            prim["material"] = p["material"]
        prims.append(prim)
    doc: dict = {"asset": {"version": "2.0"}, "scenes": [{"nodes": [0]}], "scene": 0, "nodes": [{"mesh": 0}],
                 "meshes": [{"primitives": prims}]}
    if materials:
        doc["materials"] = materials
    if images:
        doc["images"] = [{"bufferView": buffer.view(im), "mimeType": "image/png"} for im in images]
        doc["textures"] = [{"source": i, **({"sampler": i} if samplers else {})} for i in range(len(images))]
        if samplers:
            doc["samplers"] = samplers
    path.write_bytes(glb_bytes(doc, buffer))
    return path
