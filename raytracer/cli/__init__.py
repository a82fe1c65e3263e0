"""Command line: `python main.py` opens the window; `--output FILE` renders one frame headless;
`--record FILE` / `--replay FILE` record a flight and replay it (in the window, or headless into
`--output-dir` as an image sequence).

Exit codes: 0 success, 2 bad input (scene, flags, output path), 1 no usable OpenGL (or any other
failure that is not the input's fault).  Every error is one line on stderr, never a traceback
(RAYTRACER_DEBUG=1 re-raises unexpected exceptions); only a shader compile error prints more:
the driver's log mapped to shaders/ file:line.

Nothing here imports OpenGL at module level, so `--help`, flag and scene errors work even where
libEGL is missing, and a missing libEGL is reported as such (exit 1).  The flags and their rules
are in options.py, what each kind of run composes in run.py.
"""

from __future__ import annotations

import os
import sys

from ..errors import GLEnvironmentError, ShaderCompileError, UserError, one_line, report
from ..gl.failure import gl_failure
from . import inspect
from .options import build_parser, check_combinations, check_inspect, parse_options
from .run import load, print_info, render_headless, replay_headless, run_window

__all__ = ["build_parser", "main", "parse_options"]


def main(argv: list[str] | None = None) -> int:
    opts = parse_options(argv)
    try:
        if opts.inspect is not None or opts.json is not None:  # the ray inspector, headless (inspect.py)
            opts = check_inspect(opts)
            inspect.run(opts, load(opts))
            return 0
        opts = check_combinations(opts)
        if opts.info:
            print_info(opts)
            return 0
        scene = load(opts)
        if opts.output:
            render_headless(opts, scene)
        elif opts.output_dir or opts.video:
            replay_headless(opts, scene)
        else:
            run_window(opts, scene)
    except ShaderCompileError as e:
        print(f"error: {e}", file=sys.stderr)  # the mapped driver log keeps its lines
        return e.exit_code
    except (UserError, GLEnvironmentError) as e:
        return report(e)
    except KeyboardInterrupt:
        return 130
    except MemoryError:
        print("error: out of memory (try a smaller --width/--height)", file=sys.stderr)
        return 1
    except Exception as e:
        message = gl_failure(e)
        if message is None:
            if os.environ.get("RAYTRACER_DEBUG"):
                raise
            message = one_line(f"internal error: {type(e).__name__}: {e} (RAYTRACER_DEBUG=1 shows the traceback)")
        print(f"error: {message}", file=sys.stderr)
        return 1
    return 0
