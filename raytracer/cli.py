"""Command line: `python main.py` opens the window; `--output FILE` renders one frame headless.

Exit codes: 0 success, 2 bad input (scene, flags, output path), 1 no usable OpenGL.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from .errors import GLEnvironmentError, UserError
from .gl_program import ShaderCompileError
from .input_map import help_text
from .scene_loader import MAX_BOUNCES, MAX_PIXELS

DEFAULT_SCENE = Path(__file__).resolve().parent.parent / "scenes" / "default.toml"


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2 (argparse prints usage too)
        self.exit(2, f"{self.prog}: error: {message}\n")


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
    p.add_argument("--frames", type=_int_in(1, 10**9), help="window: quit after this many frames")
    return p


def render_headless(args: argparse.Namespace, scene) -> None:
    import numpy as np

    from .image_io import check_output_path, write_image

    check_output_path(args.output)  # fail before spending time on the render
    if args.renderer == "reference":
        from .reference import render_reference

        image = render_reference(scene, time=args.time)
    else:
        from .camera import FlyCamera
        from .gl_context import HeadlessContext
        from .renderer import Renderer

        with HeadlessContext():
            renderer = Renderer(scene, general=args.general_shader)
            camera = FlyCamera.from_scene(scene.camera)
            image = renderer.render(camera, scene.lights_at(args.time), scene.render.width, scene.render.height)
            renderer.delete()
    write_image(args.output, np.asarray(image, dtype=np.float32))


def run_window(args: argparse.Namespace, scene) -> None:
    from .app import TITLE, Application
    from .renderer import Renderer
    from .window import Window

    window = Window(scene.render.width, scene.render.height, TITLE)
    app = Application(scene, window, Renderer(scene, general=args.general_shader), start_time=args.time)
    try:
        app.run(max_frames=args.frames)
    finally:
        app.close()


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
    except UserError as e:
        print(f"error: {e}", file=sys.stderr)
        return e.exit_code
    except GLEnvironmentError as e:
        print(f"error: {e}", file=sys.stderr)
        return e.exit_code
    except ShaderCompileError as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 130
    return 0
