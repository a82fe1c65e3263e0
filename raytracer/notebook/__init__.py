"""Notebooks: the live viewer widget (viewer.Viewer, the `notebook` extra) and the static image (image).

    from raytracer.notebook import Viewer
    v = Viewer("scenes/default.toml", width=800, height=500)
    v            # shows it: fly or orbit, right click to inspect, sliders beside it

`Image` and `show` need only Pillow; `Viewer` needs jupyter_rfb and ipywidgets
(pip install 'raytracer[notebook]'), imported when it is first asked for, so a missing extra is one
line saying what to install (docs/notebook.md).
"""

from __future__ import annotations

from typing import Any

from .image import Image, show

__all__ = ["Image", "MissingExtraError", "Viewer", "show"]

INSTALL = "pip install 'raytracer[notebook]'"
_NEEDS = ("jupyter_rfb", "ipywidgets")


class MissingExtraError(ImportError):
    """The notebook extra is not installed; the message is one line naming what to install."""


def require_extra() -> None:
    """Raise MissingExtraError unless jupyter_rfb and ipywidgets import."""
    import importlib

    for name in _NEEDS:
        try:
            importlib.import_module(name)
        except ImportError as e:
            raise MissingExtraError(
                f"raytracer.notebook.Viewer needs the notebook extra ({name} is missing: {e}); {INSTALL}"
            ) from None


def __getattr__(name: str) -> Any:
    if name == "Viewer":
        require_extra()
        from .viewer import Viewer

        return Viewer
    raise AttributeError(f"module 'raytracer.notebook' has no attribute {name!r}")
