"""An interactive GPU raytracer after the term paper in shared/seed (see docs/model.md).

From Python (README, "From Python"):

    import raytracer
    scene = raytracer.load_scene("scenes/default.toml")
    raytracer.save_scene(dataclasses.replace(scene, spheres=scene.spheres[:1]), "one.toml")
"""

from . import platform as _platform  # noqa: F401  (must run before any OpenGL import)
from .errors import GLEnvironmentError, RaytracerError, SceneError, UserError
from .scene import Camera, Light, Plane, Render, Scene, Sky, Sphere
from .scene_loader import load_scene, parse_scene
from .scene_writer import save_scene, scene_to_dict

__all__ = [
    "Camera", "GLEnvironmentError", "Light", "Plane", "RaytracerError", "Render", "Scene", "SceneError", "Sky",
    "Sphere", "UserError", "load_scene", "parse_scene", "save_scene", "scene_to_dict",
]  # fmt: skip
