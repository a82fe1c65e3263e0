"""The tree in docs/development.md ("Layout") is the package's map, and the imports follow it.

Each line of the tree is one layer; a module may import only from its own line and the lines above
it, at module level and inside functions alike, and no two modules import each other round a cycle.
Only the GPU path, the window and the tools import OpenGL or glfw at module level.
"""

from __future__ import annotations

import ast
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "raytracer"
GL_MODULES = {"OpenGL", "glfw"}
GL_LAYERS = {"gpu", "window", "tools"}  # may import OpenGL or glfw at module level (tools: never by the runtime)
GL_FREE_LAYERS = ("errors", "core", "reference", "app")  # importing them loads neither
MAX_FLAT_MODULES = 10
MAX_LINES = 450
_ENTRY = re.compile(r"^[├└]── ((?:[\w.]+(?:\.py|/))(?: [\w.]+(?:\.py|/))*)")


def _layers() -> list[tuple[str, list[str]]]:
    """(layer, members) per line of docs/development.md's tree of raytracer/, top line first; a member is a
    module or a subpackage of raytracer, as `_member` names files."""
    layout = (ROOT / "docs" / "development.md").read_text().split("## Layout", 1)[1].split("\n## ", 1)[0]
    rows = []
    for line in layout.splitlines():
        m = _ENTRY.match(line.strip())
        if m:
            members = [token.removesuffix(".py").removesuffix("/") for token in m.group(1).split()]
            rows.append((members[0], members))
    return rows


def _member(path: Path) -> str:
    """The tree's name for a file: its module, or the subpackage it is in."""
    return path.relative_to(PACKAGE).with_suffix("").parts[0]


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(["raytracer", *parts])


def _files() -> list[Path]:
    return sorted(p for p in PACKAGE.rglob("*.py") if "__pycache__" not in p.parts)


MODULES = {_module_name(p): p for p in _files()}


def _imports(path: Path, module_level_only: bool = False, source: str | None = None) -> list[str]:
    """Every import of a file, inside functions and under TYPE_CHECKING too (or only what runs at
    import, with `module_level_only`): raytracer modules by their full name, others by their top name."""
    package = _module_name(path) if path.name == "__init__.py" else _module_name(path).rsplit(".", 1)[0]
    found: list[str] = []

    def visit(nodes: list[ast.AST]) -> None:
        for node in nodes:
            if module_level_only and isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
                continue
            if module_level_only and isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
                visit(node.orelse)
                continue
            if isinstance(node, ast.Import):
                for alias in node.names:
                    found.append(alias.name if alias.name.startswith("raytracer") else alias.name.split(".")[0])
            elif isinstance(node, ast.ImportFrom):
                if node.level == 0:
                    base = node.module or ""
                else:
                    up = package.split(".")
                    up = up[: len(up) - (node.level - 1)]
                    base = ".".join(up + ([node.module] if node.module else []))
                if not base.startswith("raytracer"):
                    found.append(base.split(".")[0])
                    continue
                for alias in node.names:  # `from pkg import module` imports the module
                    sub = f"{base}.{alias.name}"
                    found.append(sub if sub in MODULES else base)
            visit(list(ast.iter_child_nodes(node)))

    visit(ast.parse(path.read_text() if source is None else source).body)
    return found


def _layer_of() -> dict[str, int]:
    return {member: index for index, (_, members) in enumerate(_layers()) for member in members}


def _member_of_module(name: str) -> str:
    return name.split(".")[1] if name.count(".") else "__init__"


def test_the_tree_has_the_layer_packages_and_few_flat_modules():
    packages = sorted(p.name for p in PACKAGE.iterdir() if (p / "__init__.py").is_file())
    assert len(packages) >= 6, f"at least six layer packages, found {packages}"
    flat = sorted(p.name for p in PACKAGE.glob("*.py"))
    assert len(flat) <= MAX_FLAT_MODULES, f"{len(flat)} modules sit flat in raytracer/: {flat}"
    assert len(_layers()) >= 6, "docs/development.md's tree of raytracer/ is missing"


def test_every_module_is_in_exactly_one_line_of_the_tree():
    listed = [member for _, members in _layers() for member in members]
    assert len(listed) == len(set(listed)), "a module is on two lines"
    members = {_member(p) for p in _files()}
    missing = sorted(members - set(listed))
    assert not missing, f"add {missing} to the tree in docs/development.md"
    stale = sorted(set(listed) - members)
    assert not stale, f"{stale} are in the tree but not in raytracer/"


def test_each_module_imports_only_its_own_layer_and_the_layers_above_inside_functions_too():
    layer = _layer_of()
    names = [name for name, _ in _layers()]
    for path in _files():
        mine = layer[_member(path)]
        for imported in _imports(path):
            if imported.startswith("raytracer") and imported != "raytracer":
                theirs = layer[_member_of_module(imported)]
                assert theirs <= mine, (
                    f"{path.relative_to(ROOT)} ({names[mine]}) imports {imported} ({names[theirs]}), a layer below it"
                )


def test_no_import_cycles():
    graph = {name: sorted({i for i in _imports(path) if i in MODULES and i != name}) for name, path in MODULES.items()}
    state: dict[str, int] = {}  # 1: on the current path, 2: done

    def walk(node: str, path: list[str]) -> None:
        state[node] = 1
        for nxt in graph[node]:
            if state.get(nxt) == 1:
                cycle = path[path.index(nxt) :] + [nxt]
                raise AssertionError("import cycle: " + " -> ".join(cycle))
            if nxt not in state:
                walk(nxt, path + [nxt])
        state[node] = 2

    for name in graph:
        if name not in state:
            walk(name, [name])


def test_the_layer_test_sees_imports_inside_functions():
    code = "def f():\n    from ..gpu.renderer import GpuRenderer\n"
    probe = PACKAGE / "core" / "probe.py"  # a module of core/ with an upward import in a function
    assert "raytracer.gpu.renderer" in _imports(probe, source=code)
    assert "raytracer.gpu.renderer" not in _imports(probe, module_level_only=True, source=code)


def test_only_the_gpu_path_and_the_window_import_opengl_or_glfw_at_module_level():
    layer, names = _layer_of(), [name for name, _ in _layers()]
    for path in _files():
        if names[layer[_member(path)]] not in GL_LAYERS:
            gl = GL_MODULES & set(_imports(path, module_level_only=True))
            assert not gl, f"{path.relative_to(ROOT)} imports {sorted(gl)} at module level"


def test_importing_the_gl_free_layers_raytracer_or_raytracer_app_loads_no_opengl_and_no_glfw():
    modules = ["raytracer", "raytracer.app"]
    for name, members in _layers():
        if name in GL_FREE_LAYERS:
            modules += [m for m in MODULES if _member_of_module(m) in members]
    code = (
        "import importlib, sys\n"
        f"for m in {sorted(modules)!r}: importlib.import_module(m)\n"
        "print(sorted({m.split('.')[0] for m in sys.modules} & {'OpenGL', 'glfw'}))"
    )
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]", f"importing {modules} loaded {out.stdout.strip()}"


def test_no_module_is_over_450_lines():
    long = {str(p.relative_to(ROOT)): n for p in _files() if (n := len(p.read_text().splitlines())) > MAX_LINES}
    assert not long, f"split these modules: {long}"
