"""The command line's ray inspector: `--inspect X,Y` prints the pixel's ray tree as text, `--json FILE`
writes it as the "raytracer-inspect" document (raytracer/inspector/).  options.py only adds the two
flags and main calls `check` and `run`; everything else is here."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from ..errors import UserError, one_line

# Flags that make no sense for one pixel's tree (with the reason in the message).
_NOT_WITH = {
    "output": "a headless render",
    "record": "the window",
    "replay": "a replay",
    "output_dir": "a replay",
    "video": "a replay",
    "every": "a replay",
    "fps": "a video",
    "frames": "the window",
    "max_samples": "the window",
    "motion_frame_ms": "the window",
    "screenshot_dir": "the window",
    "no_reload": "the window",
    "light_motion": "the window",
    "headless": "a headless render",
    "log_state": "the window",
    "info": "--info",
    "progressive": "a headless render",
    "general_shader": "the GPU's shader choice",
    "double": "the GPU's shader choice",
    "naive_intersect": "the GPU's shader choice",
}


def parse_pixel(text: str) -> tuple[int, int]:
    """X,Y as two non-negative integers (argparse type of --inspect)."""
    parts = text.split(",")
    try:
        x, y = (int(p.strip()) for p in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be X,Y (two integers, row 0 at the top), got '{text}'") from None
    if x < 0 or y < 0:
        raise argparse.ArgumentTypeError(f"must be X,Y with X, Y >= 0, got '{text}'")
    return x, y


def add_flags(parser: argparse.ArgumentParser) -> None:
    """--inspect and --json, in their own group of --help."""
    g = parser.add_argument_group("ray inspector (the float64 reference's ray tree of one pixel)")
    g.add_argument(
        "--inspect",
        type=parse_pixel,
        metavar="X,Y",
        help="print the ray tree of pixel X,Y (row 0 at the top, as in .npy) with every term, and exit",
    )
    g.add_argument("--json", metavar="FILE", help="with --inspect: write the tree as JSON to FILE (- for stdout)")


def check(opts: Any) -> Any:
    """Reject the flags that do not go with --inspect / --json (one-line UserError, exit 2); returns
    the options with the headless GL backend resolved (as for --output)."""
    import dataclasses

    from ..gl import resolve

    if opts.inspect is None:
        raise UserError("--json: needs --inspect X,Y")
    for name, what in _NOT_WITH.items():
        if getattr(opts, name) not in (None, False):
            flag = "--" + name.replace("_", "-")
            raise UserError(f"{flag}: not for --inspect (that is for {what})")
    if opts.view not in (None, "shaded"):
        raise UserError("--view: not for --inspect (the tree is the shaded view's)")
    if opts.spp != 1 or opts.seed not in (None, 0):
        raise UserError("--spp/--seed: not for --inspect (the tree is sample 0's, seed 0)")
    if opts.json not in (None, "-"):
        from ..core.image_io import check_output_path

        check_output_path(opts.json, "--json", (".json",), "file")
    choice = resolve(opts.gl_backend, opts.gpu)
    return dataclasses.replace(opts, gl_backend=choice.backend, gpu=choice.gpu)


def run(opts: Any, scene: Any) -> None:
    """Trace the tree, add the GPU's pixel unless --renderer reference, print or write it."""
    from ..api import Renderer
    from ..inspector import inspect_scene

    x, y = opts.inspect
    time = opts.time or 0.0
    tree = inspect_scene(scene, x, y, time)  # a pixel outside the image fails before a context opens
    if opts.renderer == "gpu":
        with Renderer(scene, gl_backend=opts.gl_backend, gpu=opts.gpu) as r:
            tree = tree.with_gpu_radiance(r.render(time=time)[y, x])
    if opts.json is None:
        print(tree)
        return
    text = tree.to_json() + "\n"
    for note in tree.notes[:-1]:  # the Monte Carlo note; the format itself has no place for it
        print(f"note: {one_line(note)}", file=sys.stderr)
    if opts.json == "-":
        sys.stdout.write(text)
    else:
        from ..core.image_io import write_atomic

        write_atomic(opts.json, text.encode("utf-8"), "--json")
