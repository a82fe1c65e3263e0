"""Which value wins for each material of a mesh (issue #27; docs/model.md, "Materials from the model file").

A key set in the scene's [[mesh]] table overrides that value for every material of the mesh; a key it leaves
out comes from the file; where the file has no value either, the scene default applies.  A scene `color`
replaces rho whole (factor, texture and vertex colours).  `materials = "scene"` ignores the file's materials
(one material per mesh, as before issue #27), and so does a file with no colour information at all.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass

from .model_look import WRAP_REPEAT

MATERIAL_KEYS = ("color", "reflectivity", "transparency", "ior", "absorption")


@functools.cache
def _defaults(mesh_class: type) -> dict[str, object]:
    """The material keys' defaults as scene.Mesh declares them (its class, passed in: scene imports this module)."""
    return {f.name: f.default for f in dataclasses.fields(mesh_class) if f.name in MATERIAL_KEYS}


@dataclass(frozen=True)
class Material:
    """One resolved material of a mesh: rho = color x texture x vertex colour (those it uses)."""

    name: str
    color: tuple[float, float, float]
    reflectivity: float
    transparency: float
    ior: float
    absorption: tuple[float, float, float]
    thin: bool = False  # thin-walled: the transmitted ray goes straight on, no Beer-Lambert, may be open
    texture: int = -1  # index into the mesh's look.textures; -1: none
    wrap: tuple[int, int] = (WRAP_REPEAT, WRAP_REPEAT)
    vertex_colors: bool = False  # rho is multiplied by the interpolated vertex colour


def overridden(mesh) -> frozenset[str]:
    """The material keys the scene sets for `mesh`: the loader's (mesh.overrides), and any whose value
    differs from the default (a Mesh built in Python or edited with replace)."""
    keys = set(mesh.overrides)
    for key in MATERIAL_KEYS:
        if tuple(_as_tuple(getattr(mesh, key))) != tuple(_as_tuple(_defaults(type(mesh))[key])):
            keys.add(key)
    return frozenset(keys)


def _as_tuple(x):
    return x if isinstance(x, tuple) else (x,)


def uses_file(mesh) -> bool:
    """Whether the mesh's materials come from its file."""
    return mesh.materials == "file" and mesh.geometry is not None and mesh.geometry.look is not None


def mesh_materials(mesh) -> tuple[Material, ...]:
    """The materials of `mesh`, index = the file's material index (look.face_material)."""
    scene = Material("scene", mesh.color, mesh.reflectivity, mesh.transparency, mesh.ior, mesh.absorption)
    if not uses_file(mesh):
        return (scene,)
    look = mesh.geometry.look
    keys = overridden(mesh)
    edits = {name: dict(items) for name, items in mesh.material}  # [mesh.material.NAME]: wins over all
    out = []
    for m in look.materials:
        edit = edits.get(m.name, {})

        def pick(key, file_value, edit=edit):
            if key in edit:  # this material's own value (the panel's edit)
                return edit[key]
            if key in keys or file_value is None:
                return getattr(mesh, key)
            return file_value

        own_colour = "color" not in keys and "color" not in edit  # a scene colour replaces rho whole
        colour = pick("color", m.color)
        tau = pick("transparency", m.transparency)
        out.append(Material(
            name=m.name,
            color=tuple(float(c) for c in colour),
            reflectivity=float(pick("reflectivity", m.reflectivity)),
            transparency=float(tau),
            ior=float(pick("ior", m.ior)),
            absorption=tuple(float(c) for c in pick("absorption", m.absorption)),
            thin=bool(m.thin and tau > 0.0),
            texture=m.texture if own_colour else -1,
            wrap=m.wrap,
            vertex_colors=own_colour and look.colors is not None,
        ))
    return tuple(out)


def check_material(m: Material) -> str | None:
    """Why a resolved material is outside the paper's ranges, or None."""
    if not (0.0 <= m.reflectivity <= 1.0):
        return f"reflectivity must be in [0, 1], got {m.reflectivity:g}"
    if not (0.0 <= m.transparency <= 1.0):
        return f"transparency must be in [0, 1], got {m.transparency:g}"
    if not (m.ior > 0.0 and math.isfinite(m.ior)):
        return f"ior must be > 0, got {m.ior:g}"
    if min(m.color) < 0.0 or min(m.absorption) < 0.0:
        return "colour and absorption must be >= 0"
    return None


def needs_closed(materials) -> bool:
    """A transparent material with a volume needs a closed mesh; thin-walled ones do not."""
    return any(m.transparency > 0.0 and not m.thin for m in materials)


def material_lines(mesh) -> list[str]:
    """The mesh's materials as the panel lists them: index, name and the values in use (what overrides them)."""
    if not uses_file(mesh):
        return []
    keys = sorted(overridden(mesh))
    lines = [f"{len(mesh.geometry.look.materials)} file materials" + (f"; the scene sets {', '.join(keys)}" if keys
                                                                       else "; a key set above overrides all")]
    for i, m in enumerate(mesh_materials(mesh)):
        extra = (" x texture" if m.texture >= 0 else "") + (" x vertex colours" if m.vertex_colors else "")
        glass = f"  tau {m.transparency:.3g} ior {m.ior:.3g}" + (" thin" if m.thin else "") if m.transparency else ""
        colour = ", ".join(f"{c:.3g}" for c in m.color)
        lines.append(f"  {i} {m.name!r}: rho [{colour}]{extra}  k_r {m.reflectivity:.3g}{glass}")
    return lines


def texture_budget_problem(meshes) -> str | None:
    """Why the meshes' textures do not fit one texture array (layers, bytes at the common size), or None."""
    from . import model_look

    files = [(m.file or "arrays", t) for m in meshes if uses_file(m) for t in m.geometry.look.textures]
    if not files:
        return None
    names = ", ".join(sorted({f for f, _ in files}))  # every problem names the model files
    if len(files) > model_look.MAX_TEXTURE_LAYERS:
        return f"{len(files)} textures in {names}, at most {model_look.MAX_TEXTURE_LAYERS} are supported"
    w, h, nbytes = model_look.array_bytes(tuple(t for _, t in files))
    if nbytes > model_look.MAX_TEXTURE_BYTES:
        return (f"the textures of {names} take {nbytes / 2**20:.0f} MiB at {w}x{h}, over the budget of "
                f"{model_look.MAX_TEXTURE_BYTES / 2**20:.0f} MiB")
    return None


def _material_field(mesh, name: str) -> tuple[str, str]:
    """'material[k].color' -> (the k-th file material's name, 'color'); a one-line SceneError if there is none."""
    from ..errors import SceneError

    head, _, key = name.partition(".")
    k = int(head[len("material[") : -1])
    mats = mesh.geometry.look.materials if uses_file(mesh) else ()
    if not 0 <= k < len(mats) or key not in MATERIAL_KEYS:
        problem = f"the mesh has no file material {k} with a key {key!r}"
        raise SceneError(problem, key=name, problem=problem)
    return mats[k].name, key


def material_value(mesh, name: str):
    """The value in use of 'material[k].key' (the panel's widget)."""
    _, key = _material_field(mesh, name)
    k = int(name[len("material[") : name.index("]")])
    return getattr(mesh_materials(mesh)[k], key)


def with_material_value(mesh, name: str, value):
    """The mesh with file material k's `key` set (a [mesh.material.NAME] value, which wins over the rest)."""
    from dataclasses import replace

    material, key = _material_field(mesh, name)
    edits = {n: dict(kv) for n, kv in mesh.material}
    edits.setdefault(material, {})[key] = value
    return replace(mesh, material=edits)

