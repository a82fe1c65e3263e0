"""An interactive GPU raytracer after the term paper in shared/seed (see docs/model.md)."""

from . import platform as _platform  # noqa: F401  (must run before any OpenGL import)
