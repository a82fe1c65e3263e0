"""docs/model.md's "Equations and their code" table names real code on both sides (no OpenGL)."""

from __future__ import annotations

import re
from pathlib import Path

import raytracer.reference as reference

ROOT = Path(__file__).resolve().parent.parent
GLSL_BUILT_INS = {"reflect"}


def _rows() -> list[list[str]]:
    text = (ROOT / "docs" / "model.md").read_text()
    section = text.split("## Equations and their code", 1)[1].split("\n## ", 1)[0]
    rows = [line.split("|")[1:-1] for line in section.splitlines() if line.startswith("| ")]
    return [[cell.strip() for cell in row] for row in rows[1:]]  # without the header


def _names(cell: str) -> list[str]:
    return re.findall(r"`([A-Za-z_][A-Za-z0-9_]*)`", cell)


def _glsl_functions() -> set[str]:
    source = "\n".join(p.read_text() for p in (ROOT / "shaders").rglob("*.glsl"))
    return set(re.findall(r"^\w+\s+(\w+)\s*\(", source, re.MULTILINE))


def _test_functions() -> set[str]:
    source = "\n".join(p.read_text() for p in (ROOT / "tests").glob("test_*.py"))
    return set(re.findall(r"^def (test_\w+)\(", source, re.MULTILINE))


def test_the_table_lists_the_paper_equations() -> None:
    rows = _rows()
    assert len(rows) >= 12
    equations = " ".join(row[0] for row in rows)
    for number in ("(2)", "(7)", "(8)", "(11)", "(12)"):
        assert number in equations


def test_every_glsl_name_is_a_function_in_shaders() -> None:
    defined = _glsl_functions() | GLSL_BUILT_INS
    for row in _rows():
        (name,) = _names(row[1])
        assert name in defined, f"{name} is not defined in shaders/"


def test_every_python_twin_exists_and_is_the_snake_case_of_the_glsl_name() -> None:
    for row in _rows():
        (glsl,), (python,) = _names(row[1]), _names(row[2])
        assert callable(getattr(reference, python, None)), f"raytracer.reference.{python} is missing"
        assert python == re.sub(r"(?<=[a-z0-9])([A-Z])", r"_\1", glsl).lower(), (glsl, python)


def test_every_test_named_exists() -> None:
    tests = _test_functions()
    for row in _rows():
        names = _names(row[3])
        assert names, row
        for name in names:
            assert name in tests, f"{name} is not a test in tests/"
