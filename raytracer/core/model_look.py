"""What a model file says about its look (issue #27; docs/materials.md): per-triangle materials, texture
coordinates, vertex colours and base-colour textures, read beside the triangles of core/mesh.py.

Mapping onto the paper's model (docs/model.md, "Materials from the model file"):

| paper's key | glTF 2.0 | OBJ + MTL |
|---|---|---|
| color rho | baseColorFactor.rgb x baseColorTexture x COLOR_0 | Kd x map_Kd (Kd = 1 with only map_Kd) |
| reflectivity | metallicFactor | (none) |
| transparency | KHR_materials_transmission.transmissionFactor | 1 - d (Tr ignored, one stderr line) |
| ior | KHR_materials_ior.ior (default 1.5) | Ni |
| absorption | KHR_materials_volume: -ln(attenuationColor) / attenuationDistance | (none) |

A value the file does not give is None here (the scene's default applies).  glTF factors, extensions and
sampler wraps are read from the file's JSON (trimesh stores factors as uint8 and drops extensions and
samplers); OBJ materials from the MTL text (trimesh quantises Kd, fills a missing Kd with 0.4 and drops a
map_Kd with options).  Textures are decoded from 8-bit sRGB to linear float32 (IEC 61966-2-1) here, on the
CPU, so the shader and the reference filter the same values; alpha is ignored.
"""

from __future__ import annotations

import hashlib
import io
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import SceneError, one_line
from .image_io import srgb_decode

MAX_TEXTURE_SIZE = 8192  # per side; the GL limit is checked again at upload (gpu/material_upload.py)
MAX_TEXTURE_LAYERS = 256  # GL 3.3's minimum GL_MAX_ARRAY_TEXTURE_LAYERS
MAX_TEXTURE_BYTES = 1 << 30  # all layers of a scene, RGB32F
MAX_IMAGE_FILE_BYTES = 256 * 2**20

# A texture's wrap along one axis, as reference/texture.py and shaders/lib/texture.glsl read it
WRAP_REPEAT = 0  # glTF 10497
WRAP_CLAMP = 1  # glTF 33071, CLAMP_TO_EDGE
WRAP_MIRROR = 2  # glTF 33648, MIRRORED_REPEAT
GLTF_WRAP = {10497: WRAP_REPEAT, 33071: WRAP_CLAMP, 33648: WRAP_MIRROR}


@dataclass(frozen=True)
class FileMaterial:
    """One material as the file gives it; None: the file has no value (the scene's default applies)."""

    name: str
    color: tuple[float, float, float] | None = None  # the factor (Kd, baseColorFactor.rgb)
    reflectivity: float | None = None
    transparency: float | None = None
    ior: float | None = None
    absorption: tuple[float, float, float] | None = None
    thin: bool = False  # transmissive without a volume: thin-walled (glTF without KHR_materials_volume)
    texture: int = -1  # index into ModelLook.textures
    wrap: tuple[int, int] = (WRAP_REPEAT, WRAP_REPEAT)
    uv_transform: tuple[float, float, float, float] = (1.0, 1.0, 0.0, 0.0)  # OBJ map_Kd -s su sv, -o ou ov


class ModelLook:
    """Per-face material index, per-vertex uv (trimesh convention, v up) and linear colours, textures."""

    __slots__ = ("materials", "face_material", "uv", "colors", "textures", "texture_files", "_digest")

    def __init__(self, materials, face_material, uv, colors, textures, texture_files) -> None:
        def frozen(a):
            if a is None:
                return None
            a = np.array(a, copy=True, order="C")
            a.setflags(write=False)
            return a

        object.__setattr__(self, "materials", tuple(materials))
        object.__setattr__(self, "face_material", frozen(np.asarray(face_material, np.int64)))
        object.__setattr__(self, "uv", frozen(None if uv is None else np.asarray(uv, np.float64)))
        object.__setattr__(self, "colors", frozen(None if colors is None else np.asarray(colors, np.float64)))
        object.__setattr__(self, "textures", tuple(frozen(np.asarray(t, np.float32)) for t in textures))
        object.__setattr__(self, "texture_files", tuple(texture_files))
        object.__setattr__(self, "_digest", None)

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError(f"ModelLook is immutable (cannot set {name})")

    def __reduce__(self):
        return (ModelLook, (self.materials, self.face_material, self.uv, self.colors, self.textures,
                            self.texture_files))

    def digest(self) -> bytes:
        if self._digest is None:
            h = hashlib.sha1(repr(self.materials).encode())
            for a in (self.face_material, self.uv, self.colors, *self.textures):
                h.update(b"-" if a is None else str(a.shape).encode() + a.tobytes())
            object.__setattr__(self, "_digest", h.digest())
        return self._digest

    def __eq__(self, other: object) -> bool:
        return isinstance(other, ModelLook) and self.digest() == other.digest()

    def __hash__(self) -> int:
        return hash(self.digest())

    def __repr__(self) -> str:
        return f"ModelLook({len(self.materials)} materials, {len(self.textures)} textures)"


# --- reading ------------------------------------------------------------------------------------------


def _check_uv(uv: np.ndarray, name: str) -> np.ndarray:
    uv = np.asarray(uv, np.float64)
    bad = ~np.isfinite(uv).all(axis=1)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise SceneError(f"{name}: texture coordinates: uv {i} is not finite: {uv[i].tolist()} "
                         f"({int(bad.sum())} such)")
    return uv


def decode_image(data: bytes, what: str) -> np.ndarray:
    """(H, W, 3) float32 linear RGB of an 8-bit image file's bytes, row 0 = the file's top row."""
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(io.BytesIO(data)) as im:
            if im.width > MAX_TEXTURE_SIZE or im.height > MAX_TEXTURE_SIZE:
                raise SceneError(f"{what}: {im.width}x{im.height} is larger than the texture limit "
                                 f"{MAX_TEXTURE_SIZE}x{MAX_TEXTURE_SIZE}")
            if im.mode in ("I;16", "I;16B", "I", "F"):
                raise SceneError(f"{what}: a {im.mode} image; base colour textures must be 8-bit sRGB")
            rgb = np.asarray(im.convert("RGB"))
    except SceneError:
        raise
    except UnidentifiedImageError:  # PIL's message names only the in-memory buffer (an address)
        raise SceneError(f"{what}: not a readable image (no image format PIL knows)") from None
    except (OSError, ValueError, Image.DecompressionBombError) as e:
        raise SceneError(f"{what}: not a readable image ({type(e).__name__}: {one_line(str(e), 120)})") from None
    return srgb_decode(rgb).astype(np.float32)


def _read_file(path: str, what: str) -> bytes:
    from .files import read_capped

    try:
        return read_capped(path, one_line(path, 300), "texture", MAX_IMAGE_FILE_BYTES)
    except SceneError as e:
        raise SceneError(f"{what}: {e}") from None


def _unit(value: Any, key: str, what: str, lo: float = 0.0, hi: float = 1.0) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise SceneError(f"{what}: {key} must be a number, got {one_line(repr(value), 40)}") from None
    if not (math.isfinite(x) and lo <= x <= hi):
        raise SceneError(f"{what}: {key} must be in [{lo:g}, {hi:g}], got {x:g}")
    return x


def _colour3(value: Any, key: str, what: str, hi: float = 1e9) -> tuple[float, float, float]:
    if not isinstance(value, (list, tuple)) or len(value) < 3:
        raise SceneError(f"{what}: {key} must be 3 or 4 numbers, got {one_line(repr(value), 60)}")
    c = tuple(_unit(v, key, what, 0.0, hi) for v in value[:3])
    return (c[0], c[1], c[2])


def common_layer_size(textures: tuple[np.ndarray, ...]) -> tuple[int, int]:
    """The layer size of a scene's texture array: the largest width and height present (no resampling when
    all share one size); textures are already within MAX_TEXTURE_SIZE."""
    return max(t.shape[1] for t in textures), max(t.shape[0] for t in textures)


def array_bytes(textures: tuple[np.ndarray, ...]) -> tuple[int, int, int]:
    """(width, height, bytes) of the texture array holding `textures`: RGB32F layers of the common size."""
    w, h = common_layer_size(textures)
    return w, h, len(textures) * w * h * 3 * 4


def resize_linear(texels: np.ndarray, width: int, height: int) -> np.ndarray:
    """A texture resampled to width x height by bilinear filtering of its linear texels at the new texel
    centres (clamped at the edges); unchanged when it already has that size."""
    h, w, _ = texels.shape
    if (w, h) == (width, height):
        return texels

    def axis(n_out: int, n_in: int):
        s = (np.arange(n_out) + 0.5) * (n_in / n_out) - 0.5
        i0 = np.clip(np.floor(s), 0, n_in - 1).astype(np.int64)
        i1 = np.clip(i0 + 1, 0, n_in - 1)
        f = np.clip(s - np.floor(s), 0.0, 1.0)
        f = np.where(s < 0, 0.0, f)
        return i0, i1, f

    x0, x1, fx = axis(width, w)
    y0, y1, fy = axis(height, h)
    t = texels.astype(np.float64)
    rows = t[y0] * (1 - fy)[:, None, None] + t[y1] * fy[:, None, None]
    out = rows[:, x0] * (1 - fx)[None, :, None] + rows[:, x1] * fx[None, :, None]
    return out.astype(np.float32)
