"""The command line's ray inspector: `--inspect X,Y` prints the pixel's ray tree as text, `--json FILE`
writes it as the "raytracer-inspect" document (raytracer/inspector/).  Its flags and the rules of what
goes with them are in options.py, like every other flag's."""

from __future__ import annotations

import sys
from typing import Any

from ..errors import one_line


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
