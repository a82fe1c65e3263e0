"""The package's version: the installed distribution's metadata, else pyproject.toml of the checkout it runs from."""

from __future__ import annotations

import tomllib
from importlib import metadata
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent


def _installed() -> str | None:
    """The version pip recorded, if this very package is the installed distribution (not a checkout beside it)."""
    try:
        dist = metadata.distribution("raytracer")
    except metadata.PackageNotFoundError:
        return None
    files = Path(str(dist.locate_file("raytracer/__init__.py")))
    return dist.version if files.resolve() == PACKAGE / "__init__.py" else None


def _checkout() -> str | None:
    """pyproject.toml's [project] version where the package runs from a checkout."""
    pyproject = PACKAGE.parent / "pyproject.toml"
    try:
        project = tomllib.loads(pyproject.read_text()).get("project", {})
    except (OSError, tomllib.TOMLDecodeError):
        return None
    return project.get("version") if project.get("name") == "raytracer" else None


def version() -> str:
    """Like '0.1.0': pip's record where this package is installed, else its checkout's pyproject.toml."""
    return _installed() or _checkout() or "unknown (neither installed nor in a checkout)"
