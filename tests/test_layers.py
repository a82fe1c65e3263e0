"""The layer table in README.md ("Layout") is the package's map, and the imports follow it (no OpenGL)."""

from __future__ import annotations

import ast
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "raytracer"
GL_MODULES = {"OpenGL", "glfw"}
GL_LAYERS = {"GPU path", "window"}  # the only rows that may import OpenGL or glfw at module level
GL_FREE_LAYERS = ("scene", "CPU reference", "application")


def _layers() -> list[tuple[str, list[str]]]:
    """(layer, modules) per row of the table, top row first."""
    layout = (ROOT / "README.md").read_text().split("## Layout", 1)[1]
    rows = [line.split("|")[1:-1] for line in layout.splitlines() if line.startswith("| ")][1:]
    return [(cells[0].strip(), re.findall(r"`([\w.]+)`", cells[1])) for cells in rows]


def _module(path: Path) -> str:
    """The table's name for a file: its module, or the subpackage it is in."""
    return path.relative_to(PACKAGE).with_suffix("").parts[0]


def _layer_of() -> dict[str, int]:
    return {module: index for index, (_, modules) in enumerate(_layers()) for module in modules}


def _runtime_imports(path: Path) -> list[str]:
    """What a file imports when it is imported (not inside functions, not under TYPE_CHECKING): raytracer
    modules as the table names them, other packages by their top-level name."""
    parts = path.relative_to(PACKAGE).with_suffix("").parts
    found: list[str] = []

    def visit(nodes: list[ast.stmt]) -> None:
        for node in nodes:
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                continue
            if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
                visit(node.orelse)
                continue
            if isinstance(node, ast.Import):
                found.extend(alias.name.split(".")[0] for alias in node.names)
            elif isinstance(node, ast.ImportFrom):
                if node.level == 0:
                    found.append((node.module or "").split(".")[0])
                else:
                    base = list(parts[: len(parts) - node.level])  # the package the dots name
                    target = base + (node.module.split(".") if node.module else [])
                    if target:
                        found.append(target[0])
                    else:  # from . import x, y: the modules x, y of raytracer
                        found.extend(alias.name for alias in node.names)
            for field in ("body", "orelse", "finalbody", "handlers"):
                visit([n for n in getattr(node, field, []) if isinstance(n, ast.AST)])

    visit(ast.parse(path.read_text()).body)
    return found


def _files() -> list[Path]:
    return sorted(p for p in PACKAGE.rglob("*.py") if "__pycache__" not in p.parts)


def test_every_module_is_in_exactly_one_row():
    listed = [module for _, modules in _layers() for module in modules]
    assert len(listed) == len(set(listed)), "a module is in two rows"
    missing = sorted({_module(p) for p in _files()} - set(listed))
    assert not missing, f"add {missing} to the layer table in README.md"
    stale = sorted(set(listed) - {_module(p) for p in _files()})
    assert not stale, f"{stale} are in the layer table but not in raytracer/"


def test_each_module_imports_only_its_own_row_and_the_rows_above():
    layer = _layer_of()
    names = [name for name, _ in _layers()]
    own = {_module(p) for p in _files()}
    for path in _files():
        mine = layer[_module(path)]
        for imported in _runtime_imports(path):
            if imported in own and imported != "__init__":
                assert layer[imported] <= mine, (
                    f"{path.relative_to(ROOT)} ({names[mine]}) imports {imported} ({names[layer[imported]]}), "
                    "a row below it"
                )


def test_only_the_gpu_path_and_the_window_import_opengl_or_glfw_at_module_level():
    layer, names = _layer_of(), [name for name, _ in _layers()]
    for path in _files():
        if names[layer[_module(path)]] not in GL_LAYERS:
            gl = GL_MODULES & set(_runtime_imports(path))
            assert not gl, f"{path.relative_to(ROOT)} imports {sorted(gl)} at module level"


def test_importing_the_gl_free_layers_loads_no_opengl_and_no_glfw():
    modules = []
    for name, row in _layers():
        if name in GL_FREE_LAYERS:
            for module in row:
                modules += [f"raytracer.{m}" for m in _submodules(module)]
    code = (
        "import importlib, sys\n"
        f"for m in {modules!r}: importlib.import_module(m)\n"
        "print(sorted({m.split('.')[0] for m in sys.modules} & {'OpenGL', 'glfw'}))"
    )
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]", f"importing {modules} loaded {out.stdout.strip()}"


def _submodules(module: str) -> list[str]:
    folder = PACKAGE / module
    if not folder.is_dir():
        return [module]
    return [module] + [f"{module}.{p.stem}" for p in sorted(folder.glob("*.py")) if p.stem != "__init__"]
