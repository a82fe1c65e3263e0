"""Command line: `python main.py` opens the window; `--output FILE` renders one frame headless.

Exit codes: 0 success, 2 bad input (scene, flags, output path), 1 no usable OpenGL (or any other
failure that is not the input's fault).  Every error is one line on stderr, never a traceback
(RAYTRACER_DEBUG=1 re-raises unexpected exceptions); only a shader compile error prints more:
the driver's log mapped to shaders/ file:line.

Nothing here imports OpenGL at module level, so `--help`, flag and scene errors work even where
libEGL is missing, and a missing libEGL is reported as such (exit 1).
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path

from .errors import GLEnvironmentError, UserError, one_line
from .input_map import help_text
from .scene_loader import MAX_BOUNCES, MAX_MAGNITUDE, MAX_PIXELS
from .shader_source import VIEWS

DEFAULT_SCENE = Path(__file__).resolve().parent.parent / "scenes" / "default.toml"


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2 (argparse prints usage too)
        self.exit(2, f"{self.prog}: error: {one_line(message)}\n")


def _int_in(lo: int, hi: int):
    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be an integer, got '{text}'") from None
        if not lo <= v <= hi:
            raise argparse.ArgumentTypeError(f"must be in [{lo}, {hi}], got {v}")
        return v

    return parse


def _finite(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number, got '{text}'") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"must be finite, got '{text}'")
    if abs(v) > MAX_MAGNITUDE:  # orbit_speed * time must stay a finite angle
        raise argparse.ArgumentTypeError(f"must be at most {MAX_MAGNITUDE:g} in magnitude, got '{text}'")
    return v


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="main.py",
        description="Interactive GPU raytracer (fragment-shader ray tracing on a fullscreen quad).",
        epilog="keys in the window:\n" + help_text(),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--scene", default=str(DEFAULT_SCENE), help="scene file (TOML); default: scenes/default.toml")
    p.add_argument("--output", metavar="FILE", help="render one frame headless to FILE (.png, .npy or .pfm)")
    p.add_argument("--headless", action="store_true", help="render offscreen (needs --output)")
    p.add_argument("--width", type=_int_in(1, MAX_PIXELS), help="image width, overrides [render] width")
    p.add_argument("--height", type=_int_in(1, MAX_PIXELS), help="image height, overrides [render] height")
    p.add_argument("--max-bounces", type=_int_in(0, MAX_BOUNCES), help="overrides [render] max_bounces")
    p.add_argument("--time", type=_finite, default=0.0, help="animation time in seconds for orbiting lights")
    p.add_argument("--renderer", choices=("gpu", "reference"), default="gpu",
                   help="gpu: the GLSL shader (default); reference: the float64 CPU renderer")  # fmt: skip
    p.add_argument("--general-shader", action="store_true", help="use the shader with every feature on")
    p.add_argument("--view", choices=VIEWS, default="shaded",
                   help="debug view: shaded (default), normals, id, distance, bounces, fresnel")  # fmt: skip
    p.add_argument("--double", action="store_true",
                   help="float64 arithmetic in the shader (GLSL 4.00 doubles; up to 256 spheres)")  # fmt: skip
    p.add_argument("--naive-intersect", action="store_true",
                   help="debug: the textbook ray/sphere quadratic instead of the stable form (docs/stability.md)")  # fmt: skip
    p.add_argument("--spp", type=_int_in(1, 1 << 16), default=1,
                   help="headless: samples per pixel (jittered when > 1; docs/model.md, 'Sampling')")  # fmt: skip
    p.add_argument("--seed", type=_int_in(0, 2**32 - 1), default=0, help="seed of the Monte Carlo samples")
    p.add_argument("--frames", type=_int_in(1, 10**9), help="window: quit after this many frames")
    return p


def render_headless(args: argparse.Namespace, scene) -> None:
    import numpy as np

    from .image_io import check_output_path, write_image

    check_output_path(args.output)  # fail before spending time on the render
    if args.renderer == "reference":
        from .reference import render_reference

        if args.view != "shaded" or args.naive_intersect or args.general_shader or args.double:
            raise UserError("--renderer reference: --view, --naive-intersect, --double and --general-shader are GPU-only")

        image = render_reference(scene, time=args.time, spp=args.spp, seed=args.seed)
    else:
        from .camera import FlyCamera
        from .gl_context import HeadlessContext, load_gl

        load_gl()
        from .renderer import Renderer

        with HeadlessContext():
            renderer = Renderer(scene, general=args.general_shader, naive_intersect=args.naive_intersect,
                                view=args.view, double=args.double)  # fmt: skip
            camera = FlyCamera.from_scene(scene.camera)
            image = renderer.render(camera, scene.lights_at(args.time), scene.render.width, scene.render.height,
                                    spp=args.spp, seed=args.seed)  # fmt: skip
            renderer.delete()
    write_image(args.output, np.asarray(image, dtype=np.float32))


def run_window(args: argparse.Namespace, scene) -> None:
    from .gl_context import load_gl

    load_gl()
    try:
        import glfw  # noqa: F401
    except Exception as e:  # the wheel bundles libglfw; a broken install raises ImportError
        raise GLEnvironmentError(f"cannot load GLFW ({one_line(str(e), 300)}); pip install glfw") from None
    from .app import TITLE, Application
    from .renderer import Renderer
    from .window import Window

    window = Window(scene.render.width, scene.render.height, TITLE)
    renderer = Renderer(scene, general=args.general_shader, naive_intersect=args.naive_intersect, view=args.view,
                        double=args.double)  # fmt: skip
    app = Application(scene, window, renderer, start_time=args.time)
    try:
        app.run(max_frames=args.frames)
    finally:
        app.close()


_GL_ERRORS = {0x500: "GL_INVALID_ENUM", 0x501: "GL_INVALID_VALUE", 0x502: "GL_INVALID_OPERATION",
              0x505: "GL_OUT_OF_MEMORY", 0x506: "GL_INVALID_FRAMEBUFFER_OPERATION"}  # fmt: skip


def _gl_failure(e: BaseException) -> str | None:
    """A one-line message for an error raised by PyOpenGL or the GL code, or None if it is not one."""
    gl_program = sys.modules.get("raytracer.gl_program")  # imported only once GL is loaded
    if gl_program is not None and isinstance(e, gl_program.ShaderCompileError):
        return str(e)  # the mapped driver log: several lines on purpose
    platform = getattr(sys.modules.get("OpenGL.platform"), "PLATFORM", None)
    if platform is not None and (getattr(platform, "EGL", 0) is None or getattr(platform, "GL", 0) is None):
        # PyOpenGL could not load libEGL/libGL and failed later, wherever OpenGL was first imported.
        from .gl_context import INSTALL_HINT

        return one_line(f"cannot load the EGL or OpenGL library ({type(e).__name__}: {e}); {INSTALL_HINT}")
    gl_error = getattr(sys.modules.get("OpenGL.error"), "Error", None)
    if gl_error is not None and isinstance(e, gl_error):
        op = getattr(getattr(e, "baseOperation", None), "__name__", "a GL call")
        err = getattr(e, "err", None)
        what = _GL_ERRORS.get(err, repr(err)) if isinstance(err, int) else str(err or type(e).__name__)
        hint = " (the image is too large for this driver: use a smaller --width/--height)" if err == 0x505 else ""
        return one_line(f"OpenGL error in {op}: {what}{hint}")
    return None


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        if args.headless and not args.output:
            raise UserError("--headless: needs --output FILE")
        from .scene_loader import load_scene

        scene = load_scene(args.scene).with_overrides(args.width, args.height, args.max_bounces)
        if args.output:
            render_headless(args, scene)
        else:
            if args.renderer != "gpu":
                raise UserError("--renderer reference: only for headless renders (add --output FILE)")
            run_window(args, scene)
    except (UserError, GLEnvironmentError) as e:
        print(f"error: {one_line(str(e))}", file=sys.stderr)
        return e.exit_code
    except KeyboardInterrupt:
        return 130
    except MemoryError:
        print("error: out of memory (try a smaller --width/--height)", file=sys.stderr)
        return 1
    except Exception as e:
        message = _gl_failure(e)
        if message is None:
            if os.environ.get("RAYTRACER_DEBUG"):
                raise
            message = one_line(f"internal error: {type(e).__name__}: {e} (RAYTRACER_DEBUG=1 shows the traceback)")
        print(f"error: {message}", file=sys.stderr)
        return 1
    return 0
