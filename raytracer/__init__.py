"""An interactive GPU raytracer after the term paper in shared/seed (see docs/model.md).

From Python (README, "From Python"; raytracer/api.py):

    import raytracer
    scene = raytracer.load_scene("scenes/default.toml")
    img = raytracer.render(scene, width=320, height=200)    # float32 (H, W, 3) linear radiance
    raytracer.save_image(img, "out.png")

Importing the package imports no OpenGL: the context (and PyOpenGL's platform) is chosen when the
first GPU render asks for one.
"""

from . import platform as _platform  # noqa: F401  (must run before any OpenGL import)
from . import resources  # noqa: F401  (resources.DEFAULT_SCENE: the bundled default scene)
from .api import Renderer, inspect, render, save_image, to_srgb8
from .errors import GLEnvironmentError, RaytracerError, SceneError, UserError
from .inspector import RayTree
from .scene import Camera, Light, Plane, Render, Scene, Sky, Sphere
from .scene_loader import load_scene, parse_scene
from .scene_writer import save_scene, scene_to_dict

__all__ = [
    "Camera",
    "GLEnvironmentError",
    "Light",
    "Plane",
    "RayTree",
    "RaytracerError",
    "Render",
    "Renderer",
    "Scene",
    "SceneError",
    "Sky",
    "Sphere",
    "UserError",
    "inspect",
    "load_scene",
    "parse_scene",
    "render",
    "save_image",
    "save_scene",
    "scene_to_dict",
    "to_srgb8",
]
