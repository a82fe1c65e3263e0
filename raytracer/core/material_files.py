"""The material parts of model files (issue #27): glTF 2.0 materials from the file's JSON (exact factors,
KHR_materials_transmission / _ior / _volume, samplers) and Wavefront MTL materials from their text; each
becomes a core.model_look.FileMaterial, its base-colour texture decoded into `textures`."""

from __future__ import annotations

import json
import math
import os
import shlex
import struct
import sys
from dataclasses import replace

import numpy as np

from ..errors import SceneError, one_line
from .image_io import srgb_decode
from .model_look import (
    GLTF_WRAP,
    WRAP_REPEAT,
    FileMaterial,
    ModelLook,
    _check_uv,
    _colour3,
    _read_file,
    _unit,
    decode_image,
)

# MTL texture options and how many numbers each takes (Wavefront MTL, "Options for texture map statements").
_MTL_OPTIONS = {"-blendu": 1, "-blendv": 1, "-bm": 1, "-boost": 1, "-cc": 1, "-clamp": 1, "-imfchan": 1,
                "-mm": 2, "-o": 3, "-s": 3, "-t": 3, "-texres": 1}


# glTF --------------------------------------------------------------------------------------------------


def gltf_json(data: bytes, file_type: str) -> tuple[dict, bytes | None]:
    """The JSON of a .gltf, or the JSON and BIN chunk of a .glb (glTF 2.0, "GLB File Format Specification")."""
    if file_type == "gltf":
        return json.loads(data.decode("utf-8")), None
    length = struct.unpack_from("<I", data, 12)[0]
    doc = json.loads(data[20 : 20 + length].decode("utf-8"))
    rest = 20 + length
    binary = None
    if len(data) >= rest + 8 and struct.unpack_from("<I", data, rest + 4)[0] == 0x004E4942:  # "BIN"
        n = struct.unpack_from("<I", data, rest)[0]
        binary = data[rest + 8 : rest + 8 + n]
    return doc, binary


def _gltf_image(doc: dict, binary: bytes | None, folder: str, index: int, what: str,
                buffers: dict) -> tuple[bytes, str]:
    images = doc.get("images", [])
    if not 0 <= index < len(images):
        raise SceneError(f"{what}: texture image {index} does not exist")
    img = images[index]
    if "bufferView" in img:
        view = doc["bufferViews"][img["bufferView"]]
        raw = _gltf_buffer(doc, binary, folder, view.get("buffer", 0), what, buffers)
        start = view.get("byteOffset", 0)
        return raw[start : start + view["byteLength"]], f"image {index}"
    uri = img.get("uri", "")
    return _uri_bytes(uri, folder, what), f"image {index}" if uri.startswith("data:") else uri


def _gltf_buffer(doc: dict, binary: bytes | None, folder: str, buf: int, what: str, buffers: dict) -> bytes:
    """The bytes of buffer `buf` (a GLB's own BIN chunk is buffer 0), read once into `buffers` for every image
    and accessor that uses it."""
    if buf not in buffers:
        buffers[buf] = binary if buf == 0 and binary is not None else _uri_bytes(
            doc["buffers"][buf].get("uri", ""), folder, what)
    return buffers[buf]


def _uri_bytes(uri: str, folder: str, what: str) -> bytes:
    import base64
    from urllib.parse import unquote

    if uri.startswith("data:"):
        return base64.b64decode(uri.split(",", 1)[1])
    path = os.path.join(folder, unquote(uri))
    return _read_file(path, f"{what}: texture {one_line(uri, 200)}")


def gltf_materials(doc: dict, binary: bytes | None, folder: str, name: str, textures: list, files: list,
                   buffers: dict | None = None) -> list:
    """Every glTF material as a FileMaterial (its texture decoded into `textures`); `buffers`: the buffers read
    so far (gltf_accessor's cache)."""
    buffers = {} if buffers is None else buffers
    out = []
    image_layer: dict[int, int] = {}
    for i, m in enumerate(doc.get("materials", [])):
        what = f"{name}: material {i} ({one_line(str(m.get('name', '')), 60)})"
        pbr = m.get("pbrMetallicRoughness", {})
        factor = _colour3(pbr.get("baseColorFactor", [1.0, 1.0, 1.0, 1.0]), "baseColorFactor", what, 1.0)
        metallic = _unit(pbr.get("metallicFactor", 1.0), "metallicFactor", what)
        ext = m.get("extensions", {})
        tau = None
        if "KHR_materials_transmission" in ext:
            tau = _unit(ext["KHR_materials_transmission"].get("transmissionFactor", 0.0), "transmissionFactor", what)
        ior = None
        if "KHR_materials_ior" in ext:
            ior = _unit(ext["KHR_materials_ior"].get("ior", 1.5), "ior", what, 1e-9, 1e9)
        volume = ext.get("KHR_materials_volume")
        sigma = None
        thin = True
        if volume is not None and float(volume.get("thicknessFactor", 0.0)) > 0.0:
            thin = False  # thicknessFactor 0 is thin-walled (KHR_materials_volume)
            att = _colour3(volume.get("attenuationColor", [1.0, 1.0, 1.0]), "attenuationColor", what, 1.0)
            dist = float(volume.get("attenuationDistance", math.inf))
            if not dist > 0.0:
                raise SceneError(f"{what}: attenuationDistance must be > 0, got {dist:g}")
            sigma = tuple(0.0 if math.isinf(dist) else (math.inf if a == 0 else -math.log(a) / dist) for a in att)
            if not all(math.isfinite(s) for s in sigma):
                raise SceneError(f"{what}: attenuationColor 0 gives an infinite absorption")
        texture, wrap = -1, (WRAP_REPEAT, WRAP_REPEAT)
        if "baseColorTexture" in pbr:
            tex_index = pbr["baseColorTexture"].get("index", -1)
            texs = doc.get("textures", [])
            if not 0 <= tex_index < len(texs):
                raise SceneError(f"{what}: baseColorTexture {tex_index} does not exist")
            tex = texs[tex_index]
            info = pbr["baseColorTexture"]
            if info.get("texCoord", 0) != 0:  # trimesh reads TEXCOORD_0 only
                print(f"{what}: baseColorTexture texCoord {info['texCoord']} is not read; TEXCOORD_0 is used",
                      file=sys.stderr)
            if "KHR_texture_transform" in info.get("extensions", {}):  # trimesh drops it; not applied here
                print(f"{what}: baseColorTexture KHR_texture_transform is ignored", file=sys.stderr)
            sampler = doc.get("samplers", [])[tex["sampler"]] if "sampler" in tex else {}
            wrap = (GLTF_WRAP.get(sampler.get("wrapS", 10497), 0), GLTF_WRAP.get(sampler.get("wrapT", 10497), 0))
            source = tex.get("source", -1)
            if source not in image_layer:
                raw, label = _gltf_image(doc, binary, folder, source, what, buffers)
                textures.append(decode_image(raw, f"{what}: texture {one_line(label, 200)}"))
                files.append(label)
                image_layer[source] = len(textures) - 1
            texture = image_layer[source]
        out.append(FileMaterial(str(m.get("name", f"material {i}")), factor, metallic, tau, ior, sigma,
                                thin=thin and (tau or 0.0) > 0.0, texture=texture, wrap=wrap))
    return out


def _gltf_primitives(doc: dict) -> list[dict]:
    """Each primitive trimesh makes a geometry of, in the order it adds them (meshes, then primitives, modes
    POINTS, LINES, TRIANGLES, TRIANGLE_STRIP; trimesh/exchange/gltf.py)."""
    return [p for m in doc.get("meshes", []) for p in m.get("primitives", []) if p.get("mode", 4) in (0, 1, 4, 5)]


_COMPONENTS = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4}
_COMPONENT_TYPES = {5126: ("<f4", 1.0), 5121: ("u1", 255.0), 5123: ("<u2", 65535.0)}  # COLOR_0's (glTF 3.7.2.1)


def gltf_accessor(doc: dict, binary: bytes | None, folder: str, index: int, what: str,
                  buffers: dict) -> np.ndarray | None:
    """A float/normalized accessor's values as (count, components) float64 (glTF 2.0, 3.6 "Buffers and
    Buffer Views", byteStride honoured), or None for a sparse or other component type (trimesh's values stay)."""
    acc = doc["accessors"][index]
    if "sparse" in acc or "bufferView" not in acc or acc.get("componentType") not in _COMPONENT_TYPES:
        return None
    dtype, scale = _COMPONENT_TYPES[acc["componentType"]]
    comps = _COMPONENTS[acc["type"]]
    view = doc["bufferViews"][acc["bufferView"]]
    raw = _gltf_buffer(doc, binary, folder, view.get("buffer", 0), what, buffers)
    size = np.dtype(dtype).itemsize
    stride = view.get("byteStride", size * comps)
    start = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
    count = acc["count"]
    if count and start + stride * (count - 1) + size * comps > len(raw):
        raise SceneError(f"{what}: accessor {index} runs past the end of its buffer")
    a = np.ndarray((count, comps), dtype, buffer=raw, offset=start, strides=(stride, size))
    return a.astype(np.float64) / scale


# OBJ + MTL ----------------------------------------------------------------------------------------------


def _mtl_texture(tokens: list[str], what: str) -> tuple[str, tuple[float, float, float, float]]:
    """The file of a `map_Kd [options] file` line and its uv transform (su, sv, ou, ov) from `-s` and `-o`
    (the lookup is at (u su + ou, v sv + ov), scale then offset, as Blender's OBJ importer maps them); other
    options and their numbers are skipped (trimesh takes the whole rest of the line as the name and drops
    the texture silently), `-t` other than 0 with one line on stderr."""
    i = 0
    given = {"-o": [0.0, 0.0, 0.0], "-s": [1.0, 1.0, 1.0]}
    while i < len(tokens) and tokens[i].startswith("-") and tokens[i] in _MTL_OPTIONS:
        opt = tokens[i]
        i += 1
        taken = 0
        while taken < _MTL_OPTIONS[opt] and i < len(tokens) - 1:
            if opt in ("-o", "-s", "-t"):
                try:
                    x = float(tokens[i])
                except ValueError:
                    if taken == 0:
                        raise SceneError(f"{what}: map_Kd option {opt} needs a number, got "
                                         f"{one_line(tokens[i], 40)}") from None
                    break
                if not math.isfinite(x):
                    raise SceneError(f"{what}: map_Kd option {opt} must be finite, got {x:g}")
                if opt in given:
                    given[opt][taken] = x
                elif x != 0.0:
                    print(f"{what}: map_Kd option {opt} {tokens[i]} is ignored", file=sys.stderr)
            i += 1
            taken += 1
    if i >= len(tokens):
        raise SceneError(f"{what}: map_Kd names no file")
    (su, sv, _), (ou, ov, _) = given["-s"], given["-o"]
    return " ".join(tokens[i:]), (su, sv, ou, ov)


def _mtl_number(tokens: list[str], key: str, what: str) -> str:
    if not tokens:
        raise SceneError(f"{what}: {key} needs a number")
    return tokens[0]


def _mtl_colour(tokens: list[str], key: str, what: str) -> tuple[float, float, float]:
    """`Kd r [g b]`: g and b equal r when left out (Wavefront MTL); the xyz and spectral forms are refused."""
    if tokens and tokens[0].lower() in ("xyz", "spectral"):
        raise SceneError(f"{what}: {key} {tokens[0].lower()} is not supported (give r g b)")
    if len(tokens) not in (1, 3):
        raise SceneError(f"{what}: {key} must be 1 or 3 numbers, got {one_line(' '.join(tokens), 60) or 'none'}")
    c = [_unit(t, key, what, 0.0, 1e9) for t in tokens]
    return (c[0], c[0], c[0]) if len(c) == 1 else (c[0], c[1], c[2])


def mtl_materials(text: str, folder: str, name: str, textures: list, files: list) -> dict[str, FileMaterial]:
    """The materials of an MTL file by name."""
    mats: dict[str, dict] = {}
    current: dict | None = None
    for line in text.splitlines():
        parts = line.strip().split()
        if not parts or parts[0].startswith("#"):
            continue
        key = parts[0].lower()
        if key == "newmtl":
            current = mats.setdefault(" ".join(parts[1:]), {})
        elif current is not None and key in ("kd", "d", "tr", "ni", "map_kd"):
            current[key] = parts[1:]
    out = {}
    for mname, m in mats.items():
        what = f"{name}: material {one_line(mname, 60)}"
        kd = _mtl_colour(m["kd"], "Kd", what) if "kd" in m else None
        tau = 1.0 - _unit(_mtl_number(m["d"], "d", what), "d", what) if "d" in m else None
        if "tr" in m:
            print(f"{what}: Tr is ignored (exporters disagree on it; d is used)", file=sys.stderr)
        ior = _unit(_mtl_number(m["ni"], "Ni", what), "Ni", what, 1e-9, 1e9) if "ni" in m else None
        texture, transform = -1, (1.0, 1.0, 0.0, 0.0)
        if "map_kd" in m:
            file, transform = _mtl_texture(m["map_kd"], what)
            path = os.path.join(folder, file.replace("\\", "/"))
            label = f"{what}: texture {one_line(file, 200)}"
            textures.append(decode_image(_read_file(path, label), label))
            files.append(path)
            texture = len(textures) - 1
            kd = kd if kd is not None else (1.0, 1.0, 1.0)  # Kd = 1 when only map_Kd is given
        out[mname] = FileMaterial(mname, kd, None, tau, ior, None, thin=False, texture=texture,
                                  uv_transform=transform)
    return out


def mtllib(obj_text: str) -> list[str]:
    names = []
    for line in obj_text.splitlines():
        if line.startswith("mtllib"):
            try:
                names += shlex.split(line[6:])
            except ValueError:
                names += line[6:].split()
    return names


def read_mtllibs(folder: str, obj_text: str, name: str) -> dict[str, str | SceneError]:
    """The text of each mtllib of an OBJ by its name, each file read once (capped) for both trimesh's resolver
    and read_look; one that cannot be read keeps its SceneError, which read_look raises (after trimesh's own)."""
    texts: dict[str, str | SceneError] = {}
    for lib in mtllib(obj_text):
        if lib not in texts:
            try:
                mtl = _read_file(os.path.join(folder, lib), f"{name}: mtllib {one_line(lib, 200)}")
                texts[lib] = mtl.decode("utf-8", errors="replace")
            except SceneError as e:
                texts[lib] = e
    return texts


def names_only_resolver(folder: str, obj_text: str, texts: dict[str, str | SceneError]):
    """A trimesh resolver for an OBJ that serves its first mtllib as the `newmtl` lines of all its mtllibs
    alone (`texts`: read_mtllibs'): trimesh then only splits the faces by usemtl, keeping every material's name
    (its own MTL parser drops all of a file's materials when one value does not parse, `Kd 0.5` for one), and
    decodes no texture (mtl_materials reads the MTL and its textures itself)."""
    import trimesh

    libs = mtllib(obj_text)

    class NamesOnly(trimesh.resolvers.FilePathResolver):
        def get(self, name: str) -> bytes:
            if not libs or name.strip() != obj_text[obj_text.find("mtllib") + 6 :].split("\n", 1)[0].strip():
                return super().get(name)
            lines = []
            for lib in libs:
                text = texts[lib]
                if isinstance(text, SceneError):
                    continue  # mtllib's own error comes from read_look
                lines += [ln.strip() for ln in text.splitlines() if ln.strip().lower().startswith("newmtl ")]
            return ("\n".join(lines) + "\n").encode()

    return NamesOnly(folder or ".")


# --- assembling ----------------------------------------------------------------------------------------


def read_look(parts: list, file_type: str, data: bytes, folder: str, name: str,
              geometry_names: list[str] | None = None,
              mtl_texts: dict[str, str | SceneError] | None = None) -> ModelLook | None:
    """The look of the trimesh geometries `parts` (in the order their triangles are concatenated), or None
    when the file has no colour information at all (no material, texture or vertex colour).
    `geometry_names`: the trimesh scene's geometry names in insertion order, so that a glTF part finds its
    primitive (and material) by position, not by the material's name (unnamed or duplicate names).
    `mtl_texts`: an OBJ's MTL files as read_mtllibs read them for the resolver (None: read here)."""
    textures: list[np.ndarray] = []
    files: list[str] = []
    materials: list[FileMaterial] = []
    face_material: list[np.ndarray] = []
    n_vertices = sum(len(p.vertices) for p in parts)
    uv = np.zeros((n_vertices, 2))
    colors = np.ones((n_vertices, 3))
    has_uv = has_colors = False
    start = 0

    def add_part(p, index: int) -> int:
        """Part p's faces as material `index`, its uv and colours copied in; the first of its vertices."""
        nonlocal start, has_uv, has_colors
        face_material.append(np.full(len(p.faces), index))
        first = start
        start, part_uv, part_colors = _attributes(p, uv, colors, start, name, file_type == "ply")
        has_uv |= part_uv
        has_colors |= part_colors
        return first

    if file_type in ("gltf", "glb"):
        doc, binary = gltf_json(data, file_type)
        buffers: dict = {}  # each buffer read once, for the images and COLOR_0 alike
        file_mats = gltf_materials(doc, binary, folder, name, textures, files, buffers)
        used_by_name = {m.name: i for i, m in reversed(list(enumerate(file_mats)))}
        prims = _gltf_primitives(doc)
        prim_mats = [prim.get("material", -1) for prim in prims]  # -1: none
        matched = geometry_names is not None and len(geometry_names) == len(prims)
        by_geometry = dict(zip(geometry_names, prim_mats, strict=True)) if matched else {}
        prim_of = dict(zip(geometry_names, prims, strict=True)) if matched else {}
        default = None
        for p in parts:
            mat = getattr(getattr(p, "visual", None), "material", None)
            index = -1
            geometry = getattr(p, "metadata", {}).get("name")
            if geometry in by_geometry:  # the primitive's own material index (the file's order)
                index = by_geometry[geometry] if 0 <= by_geometry[geometry] < len(file_mats) else -1
            elif mat is not None and getattr(mat, "name", None) in used_by_name:
                index = used_by_name[mat.name]
            elif mat is not None and file_mats:
                index = 0 if len(file_mats) == 1 else -1
            if index < 0:  # glTF's default material: baseColorFactor 1, metallicFactor 1 (glTF 2.0, 3.9.2)
                if default is None:
                    default = len(file_mats) + len(materials)
                    materials.append(FileMaterial("glTF default", (1.0, 1.0, 1.0), 1.0))
                index = default
            first = add_part(p, index)
            colour_0 = prim_of.get(geometry, {}).get("attributes", {}).get("COLOR_0")
            if colour_0 is not None:  # the file's linear floats: trimesh quantises them to 8 bits, or drops
                c = gltf_accessor(doc, binary, folder, colour_0, name, buffers)  # them beside a material
                if c is not None and len(c) == start - first:
                    colors[first:start] = c[:, :3]
                    has_colors = True
        materials = file_mats + materials
        if not doc.get("materials") and not has_colors:
            return None  # no colour information at all: the scene's defaults
    else:
        if file_type == "obj":
            text = data.decode("utf-8", errors="replace")
            texts = read_mtllibs(folder, text, name) if mtl_texts is None else mtl_texts
            lib: dict[str, FileMaterial] = {}
            for lib_name in mtllib(text):
                mtl = texts[lib_name]
                if isinstance(mtl, SceneError):
                    raise mtl
                lib.update(mtl_materials(mtl, folder, name, textures, files))
        else:
            lib = {}
        index_of: dict[str, int] = {}
        for p in parts:
            mat = getattr(getattr(p, "visual", None), "material", None)
            mname = getattr(mat, "name", None)
            if mname in lib:
                if mname not in index_of:
                    index_of[mname] = len(materials)
                    materials.append(lib[mname])
                index = index_of[mname]
            else:  # no material: the scene's values (vertex colours multiply the factor 1)
                key = "\0none"
                if key not in index_of:
                    index_of[key] = len(materials)
                    materials.append(FileMaterial("(none)", None))
                index = index_of[key]
            first = add_part(p, index)
            su, sv, ou, ov = materials[index].uv_transform  # a part's vertices are its material's alone
            uv[first:start] = uv[first:start] * (su, sv) + (ou, ov)
        if not lib and not has_colors:
            return None
        if has_colors:  # vertex colours: rho = factor x colour, the factor 1 where the file has none
            materials = [m if m.color is not None else replace(m, color=(1.0, 1.0, 1.0)) for m in materials]
    if any(m.texture >= 0 for m in materials) and not has_uv:
        raise SceneError(f"{name}: a material has a texture but the mesh has no texture coordinates")
    return ModelLook(materials, np.concatenate(face_material), uv if has_uv else None,
                     colors if has_colors else None, textures, files)


def _has_uv(p) -> bool:
    return getattr(p.visual, "uv", None) is not None and len(p.visual.uv) == len(p.vertices)


def _has_colors(p) -> bool:
    visual = p.visual
    if getattr(visual, "kind", None) == "vertex":
        return True
    c = getattr(visual, "vertex_attributes", {}).get("color") if hasattr(visual, "vertex_attributes") else None
    return c is not None and len(c) == len(p.vertices)


def _attributes(p, uv: np.ndarray, colors: np.ndarray, start: int, name: str, srgb: bool) -> tuple[int, bool, bool]:
    """Copy part p's uv and linear vertex colours into the combined arrays at `start`; the end of its
    vertices, and whether it has uv and colours."""
    n = len(p.vertices)
    has_uv, has_colors = _has_uv(p), _has_colors(p)
    if has_uv:
        uv[start : start + n] = _check_uv(p.visual.uv, name)
    if has_colors:
        visual = p.visual
        c = visual.vertex_colors if visual.kind == "vertex" else visual.vertex_attributes["color"]
        c = np.asarray(c)
        # glTF COLOR_0 is linear (glTF 2.0, 3.9.2); trimesh holds it as uint8 / 255. PLY colours have no
        # spec; they are read as 8-bit sRGB display values, the de-facto convention.
        c = c[:, :3].astype(np.float64) / (255.0 if c.dtype == np.uint8 else 1.0)
        colors[start : start + n] = srgb_decode(c * 255.0) if srgb else c
    return start + n, has_uv, has_colors
