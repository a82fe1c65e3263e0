"""Where the shaders and the bundled scenes are: inside the package when installed, beside it in a checkout.

The top-level folders shaders/ and scenes/ are the source; the wheel maps them to raytracer/shaders
and raytracer/scenes (pyproject.toml, [tool.hatch.build.targets.wheel.force-include]).
"""

from __future__ import annotations

from pathlib import Path

PACKAGE = Path(__file__).resolve().parent
INSTALLED = (PACKAGE / "shaders").is_dir()  # a wheel's layout; a checkout has shaders/ beside the package
_ROOT = PACKAGE if INSTALLED else PACKAGE.parent
SHADER_DIR = _ROOT / "shaders"
SCENE_DIR = _ROOT / "scenes"
DEFAULT_SCENE = SCENE_DIR / "default.toml"
