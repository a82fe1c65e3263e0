"""An interactive GPU raytracer after the term paper in shared/seed (see docs/model.md).

From Python (README, "From Python"; docs/python-api.md; raytracer/api.py):

    import raytracer
    scene = raytracer.load_scene("scenes/default.toml")
    img = raytracer.render(scene, width=320, height=200)    # float32 (H, W, 3) linear radiance
    raytracer.save_image(img, "out.png")

Importing the package imports no OpenGL: the context (and PyOpenGL's platform) is chosen when the
first GPU render asks for one.
"""

from .gl import platform as _platform  # noqa: F401, I001  (first: PyOpenGL's platform before any OpenGL import)
from . import resources  # noqa: F401  (resources.DEFAULT_SCENE: the bundled default scene)
from .api import Renderer, inspect, render, save_image, to_srgb8
from .core.loader import load_scene, parse_scene
from .core.mesh import MeshGeometry
from .core.scene import Camera, Light, Mesh, Plane, Render, Scene, Sky, Sphere
from .core.writer import save_scene, scene_to_dict
from .errors import GLEnvironmentError, RaytracerError, SceneError, UserError
from .inspector import RayTree
from .notebook.image import Image, show  # a notebook cell shows Image; raytracer.Viewer: raytracer.notebook

__all__ = [
    "Camera",
    "GLEnvironmentError",
    "Image",
    "Light",
    "Mesh",
    "MeshGeometry",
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
    "show",
    "to_srgb8",
]
