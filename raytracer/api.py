"""The Python API: scenes in, NumPy images out (README, "From Python"; docs/python-api.md).

After Mitsuba's `mi.load_file` / `mi.render(scene)` and pyrender's `OffscreenRenderer`:

    scene = raytracer.load_scene("scenes/default.toml")
    img = raytracer.render(scene, width=320, height=200)          # float32 (H, W, 3), linear radiance
    with raytracer.Renderer(scene, width=320, height=200) as r:   # one context, programs compiled once
        frames = [r.render(camera=c) for c in cameras]
    raytracer.save_image(img, "out.png")                          # the CLI's formats, written atomically

`render` equals the command line's `--output x.npy` bit for bit for the same arguments: both draw
with the same GpuRenderer and read back the same float32 target.  `renderer="reference"` runs the
float64 CPU ground truth instead (slow: seconds for 320x200; the result is cast to float32 as the
CLI's .npy is).  Nothing here prints or exits: every failure is a `raytracer.RaytracerError` --
`UserError` for a bad argument, `SceneError` for a bad scene value, `GLEnvironmentError` when no
OpenGL context or program can be had.  The headless context comes from RAYTRACER_GL_BACKEND (else
auto) unless `gl_backend=` says otherwise; see docs/gpu.md.
"""

from __future__ import annotations

import contextlib
import dataclasses
import os
from typing import TYPE_CHECKING, Any

import numpy as np

from .core import rules
from .core.rules import MAX_FIRST_SAMPLE, MAX_SEED, MAX_SPP, VIEWS
from .core.scene import Camera, Scene
from .errors import GLEnvironmentError, RaytracerError, UserError, path_argument
from .gl.failure import gl_failure

if TYPE_CHECKING:
    from .inspector import RayTree

__all__ = ["RENDERERS", "VIEWS", "Renderer", "inspect", "render", "save_image", "to_srgb8"]

RENDERERS = ("gpu", "reference")


def _check(where: str, key: str, rule: rules.Rule, value: Any) -> Any:
    """`value` through a scene rule; a broken rule is a UserError naming the function and the argument."""
    try:
        return rule(key, value)
    except rules.Invalid as e:
        raise UserError(f"{where}: {e.key}: {e.problem}") from None


def _choice(where: str, key: str, value: Any, allowed: tuple[str, ...]) -> str:
    """One of `allowed`, or a UserError naming the function and the argument."""
    if value not in allowed:
        raise UserError(f"{where}: {key}: must be one of {', '.join(allowed)}, got {value!r}")
    return value


def _scene(where: str, scene: Any, width: Any, height: Any, max_bounces: Any) -> Scene:
    """The scene with the [render] overrides (None: the scene's own), as --width/--height/--max-bounces."""
    if not isinstance(scene, Scene):
        raise UserError(
            f"{where}: scene: must be a raytracer.Scene (raytracer.load_scene(path)), got {type(scene).__name__}"
        )
    if width is not None:
        width = _check(where, "width", rules.pixels, width)
    if height is not None:
        height = _check(where, "height", rules.pixels, height)
    if max_bounces is not None:
        max_bounces = _check(where, "max_bounces", rules.bounces, max_bounces)
    return scene.with_overrides(width, height, max_bounces)


def _setup(where: str, scene: Any, width: Any, height: Any, max_bounces: Any, view: Any, renderer: Any):
    """(scene with overrides, view, renderer), checked; errors name `where` and the argument."""
    sized = _scene(where, scene, width, height, max_bounces)
    view = _choice(where, "view", view, VIEWS)
    renderer = _choice(where, "renderer", renderer, RENDERERS)
    if renderer == "reference" and view != "shaded":
        raise UserError(f"{where}: renderer='reference' draws the shaded view only (the debug views are GPU-only)")
    return sized, view, renderer


def _frame(where: str, scene: Scene, camera: Any, time: Any, spp: Any, seed: Any):
    """(camera, time, spp, seed) of one image, checked; camera None is the scene's."""
    if camera is None:
        camera = scene.camera
    elif not isinstance(camera, Camera):
        raise UserError(f"{where}: camera: must be a raytracer.Camera, got {type(camera).__name__}")
    time = _check(where, "time", rules.number, time)
    spp = _check(where, "spp", rules.int_range(1, MAX_SPP), spp)
    seed = _check(where, "seed", rules.int_range(0, MAX_SEED), seed)
    return camera, time, spp, seed


def _first_sample(where: str, first_sample: Any) -> int:
    """The index of a render's first sample (0: the image from its start), checked."""
    return _check(where, "first_sample", rules.int_range(0, MAX_FIRST_SAMPLE), first_sample)


@contextlib.contextmanager
def _typed_gl_errors():
    """A GL failure inside (a shader the driver rejects, a GL error such as out of memory, an OpenGL
    library that did not load) becomes a GLEnvironmentError with the command line's text."""
    try:
        yield
    except RaytracerError:
        raise  # typed already (a ShaderCompileError keeps its mapped log)
    except Exception as e:
        message = gl_failure(e)
        if message is None:
            raise
        raise GLEnvironmentError(message) from None


class Renderer:
    """Renders one scene many times with one OpenGL context and its compiled shader programs.

        with raytracer.Renderer(scene, width=320, height=200) as r:
            img = r.render(camera=raytracer.Camera(position=(0, 1, 5)), time=0.5)

    width, height and max_bounces override the scene's [render] values; `view` is a debug view
    (shaded, normals, id, distance, bounces, fresnel, albedo); `renderer` is "gpu" (the shader) or
    "reference" (the float64 CPU renderer, no context).  `gl_backend` and `gpu` choose the headless
    context as --gl-backend and --gpu do (default: RAYTRACER_GL_BACKEND / RAYTRACER_EGL_DEVICE, else
    auto).  `general_shader`, `naive_intersect` and `double` are the shader switches of the flags of
    the same names (GPU only).  Use it as a context manager, or call close().

    The command line's headless render (--output) is this class: one headless path.  It lives in
    api.py, not beside gpu/renderer.GpuRenderer, because it is more than the GPU path: it owns the
    context, checks arguments into typed errors, and runs the float64 reference too; GpuRenderer is
    the GL object it draws with (one context's programs and targets, no argument checking).
    """

    def __init__(
        self,
        scene: Scene,
        *,
        width: int | None = None,
        height: int | None = None,
        max_bounces: int | None = None,
        view: str = "shaded",
        renderer: str = "gpu",
        gl_backend: str | None = None,
        gpu: int | None = None,
        general_shader: bool = False,
        naive_intersect: bool = False,
        double: bool = False,
        prune: bool = True,
    ) -> None:
        """Check the arguments, open the context and compile the scene's program (GPU only).
        prune=False traces every branch of the ray tree, however small its weight (the error report's
        converged reference; GPU only, the reference never prunes)."""
        self._context = self._gpu = None
        self._overrides = (width, height, max_bounces)
        self.scene, self.view, self.renderer = _setup("Renderer", scene, width, height, max_bounces, view, renderer)
        self._switches = {"general": general_shader, "naive_intersect": naive_intersect, "double": double}
        if renderer == "reference" and any(self._switches.values()):
            raise UserError("Renderer: general_shader, naive_intersect and double are switches of the GPU shader")
        if not prune:
            self._switches["prune"] = False
        if renderer == "gpu":
            self._open(gl_backend, gpu)

    def _open(self, gl_backend: str | None, gpu: int | None) -> None:
        """Open the headless context and compile the scene's program; a GL failure is typed."""
        from .gl import load_gl, open_context

        load_gl(gl_backend, gpu)  # PyOpenGL's platform before gpu/renderer.py imports OpenGL.GL
        self._context = open_context(gl_backend, gpu)
        try:
            from .gpu.renderer import GpuRenderer

            with _typed_gl_errors():
                self._gpu = GpuRenderer(self.scene, view=self.view, **self._switches)
        except Exception:
            self._context.close()
            self._context = None
            raise

    @property
    def info(self) -> dict | None:
        """The OpenGL context's backend, device, GL_VENDOR, GL_RENDERER, GL_VERSION, GLSL version and
        whether it is a software rasteriser (the fields of `--info`); None for the reference renderer."""
        if self._context is None:
            return None
        self._context.make_current()
        return self._context.info()

    def software_warning(self) -> str | None:
        """The line saying a GPU was listed but this context is a software rasteriser, or None."""
        return self._context.software_warning() if self._context is not None else None

    def set_scene(self, scene: Scene) -> None:
        """Render `scene` from now on, with this renderer's width, height and max_bounces arguments
        applied to it as well; a scene with the same features reuses the compiled program."""
        new = _scene("Renderer.set_scene", scene, *self._overrides)
        if self._gpu is not None:
            self._context.make_current()
            with _typed_gl_errors():
                self._gpu.set_scene(new)
        self.scene = new

    def render(
        self,
        *,
        camera: Camera | None = None,
        time: float = 0.0,
        spp: int = 1,
        seed: int = 0,
        progressive: bool = False,
        first_sample: int = 0,
    ) -> np.ndarray:
        """One image: float32 (H, W, 3), linear radiance, row 0 at the top.

        camera: a raytracer.Camera (default: the scene's); time: seconds of light orbiting;
        spp: samples per pixel (jittered inside the pixel when > 1, as the CLI's --spp); seed: the
        Monte Carlo seed (--seed); progressive: sample as the window does (--progressive: sample 0
        through the pixel centres, the rest jittered; GPU only); first_sample: S renders samples
        S..S+spp-1 of the sequence spp=S+spp draws, averaged (--first-sample; a batch of a longer
        render: docs/distributed.md).
        """
        camera, time, spp, seed = _frame("Renderer.render", self.scene, camera, time, spp, seed)
        first_sample = _first_sample("Renderer.render", first_sample)
        if self.renderer == "reference":
            from .reference import render_reference

            if progressive:
                raise UserError("Renderer.render: progressive is the window's sampling, a GPU-only switch")
            scene = dataclasses.replace(self.scene, camera=camera)
            image = render_reference(scene, time=time, spp=spp, seed=seed, first_sample=first_sample)
            return np.asarray(image, dtype=np.float32)
        if self._gpu is None:
            raise UserError("Renderer.render: the renderer is closed")
        from .core.fly_camera import FlyCamera

        self._context.make_current()
        w, h = self.scene.render.width, self.scene.render.height
        with _typed_gl_errors():
            lights = self.scene.lights_at(time)
            image = self._gpu.render(
                FlyCamera.from_scene(camera),
                lights,
                w,
                h,
                spp=spp,
                seed=seed,
                progressive=progressive,
                first_sample=first_sample,
            )
        return np.asarray(image, dtype=np.float32)

    def frame_renderer(self):
        """This renderer's context made current, and its gpu.renderer.GpuRenderer, for a loop that draws
        frame by frame into targets of its own (raytracer.notebook.Viewer); a UserError once closed."""
        if self._gpu is None:
            raise UserError("Renderer.frame_renderer: the renderer is closed (or is the reference renderer)")
        self._context.make_current()
        return self._gpu

    def close(self) -> None:
        """Delete the programs and release the context (the one current before it is current again)."""
        if self._gpu is not None:
            try:
                self._context.make_current()
                self._gpu.delete()
            except Exception:
                pass
            self._gpu = None
        if self._context is not None:
            self._context.close()
            self._context = None

    def __enter__(self) -> Renderer:
        """The renderer itself, closed when the block ends."""
        return self

    def __exit__(self, *exc: object) -> None:
        """Close the renderer (the context and its programs)."""
        self.close()

    def __del__(self) -> None:
        """Release the context if the renderer was never closed."""
        if getattr(self, "_context", None) is not None:
            self.close()


def render(
    scene: Scene,
    *,
    width: int | None = None,
    height: int | None = None,
    max_bounces: int | None = None,
    spp: int = 1,
    seed: int = 0,
    time: float = 0.0,
    camera: Camera | None = None,
    view: str = "shaded",
    renderer: str = "gpu",
    first_sample: int = 0,
) -> np.ndarray:
    """One image of `scene`: float32 (H, W, 3), linear radiance, row 0 at the top.

    The same as `raytracer --scene S --output x.npy` with --width, --height, --max-bounces, --spp,
    --seed, --time, --view, --renderer and --first-sample set alike (camera: --camera-position, --yaw,
    --pitch), bit for bit.  Opens and closes a context each call: for many images use `Renderer`.
    """
    sized, _, _ = _setup("render", scene, width, height, max_bounces, view, renderer)  # named "render" in errors
    _frame("render", sized, camera, time, spp, seed)
    _first_sample("render", first_sample)
    with Renderer(scene, width=width, height=height, max_bounces=max_bounces, view=view, renderer=renderer) as r:
        return r.render(camera=camera, time=time, spp=spp, seed=seed, first_sample=first_sample)


def inspect(
    scene: Scene,
    x: int,
    y: int,
    *,
    width: int | None = None,
    height: int | None = None,
    max_bounces: int | None = None,
    time: float = 0.0,
    camera: Camera | None = None,
    renderer: str = "gpu",
) -> RayTree:
    """The ray tree of pixel (x, y), row 0 at the top, from the float64 reference (raytracer/inspector/).

    The same as `raytracer --scene S --inspect X,Y` with --width, --height, --max-bounces, --time and
    the camera flags alike: `.to_dict()` is its --json document, `str()` its text, `.radiance` the
    reference's pixel.  renderer="gpu" also renders the image on the GPU for `.gpu_radiance` (a
    context, as `render`); "reference" leaves it None.  A pixel outside the image is a UserError.
    """
    from .inspector import inspect_scene

    sized = _scene("inspect", scene, width, height, max_bounces)
    renderer = _choice("inspect", "renderer", renderer, RENDERERS)
    camera, time, _, _ = _frame("inspect", sized, camera, time, 1, 0)
    sized = dataclasses.replace(sized, camera=camera)
    tree = inspect_scene(sized, x, y, time)  # the pixel is checked before a context is opened
    if renderer == "gpu":
        with Renderer(sized) as r:
            tree = tree.with_gpu_radiance(r.render(time=time)[y, x])
    return tree


def _image(where: str, img: Any) -> np.ndarray:
    """`img` as an (H, W, 3) float array, or a UserError naming the function."""
    a = np.asarray(img)
    if a.ndim != 3 or a.shape[2] != 3 or a.shape[0] < 1 or a.shape[1] < 1:
        raise UserError(f"{where}: img: must be an (H, W, 3) array, got shape {a.shape}")
    if not np.issubdtype(a.dtype, np.floating):
        raise UserError(f"{where}: img: must hold linear radiance as floats, got {a.dtype}")
    return a


def _display(where: str, exposure: Any, tone_map: Any) -> tuple[float, str]:
    """exposure (EV in [-20, 20]) and tone_map (rules.TONE_MAPS), checked as [render]'s keys are."""
    return _check(where, "exposure", rules.exposure, exposure), _check(where, "tone_map", rules.tone_map, tone_map)


def to_srgb8(img: np.ndarray, exposure: float = 0.0, tone_map: str = "clamp") -> np.ndarray:
    """Linear radiance (H, W, 3) as 8-bit sRGB (H, W, 3) uint8: times 2^exposure, the tone curve `tone_map`
    (clamp, reinhard, aces, agx, neutral; docs/model.md), clamped to [0, 1], IEC 61966-2-1 curve, rounded;
    the pixels of a .png the CLI writes (NaN becomes 0)."""
    from .core.image_io import to_srgb8 as encode

    exposure, tone_map = _display("to_srgb8", exposure, tone_map)
    return encode(_image("to_srgb8", img), exposure, tone_map)


def save_image(img: np.ndarray, path: str | os.PathLike[str], exposure: float = 0.0, tone_map: str = "clamp") -> None:
    """Write linear radiance (H, W, 3) by suffix, as --output does: .png (8-bit sRGB after `exposure` and
    `tone_map`, as to_srgb8), .npy (float32), .pfm or .exr (float32 RGB; linear, no exposure); atomically
    (a reader sees the old file or the whole new one, never a part)."""
    from .core.image_io import write_image

    exposure, tone_map = _display("save_image", exposure, tone_map)
    write_image(path_argument("save_image", path), _image("save_image", img), "save_image", exposure, tone_map)
