"""`python main.py ARGS` as the tests run it, without a display: `run_cli` inside the test process
(raytracer.cli.main's exit code and what it printed, returned as subprocess.run returns them), and
`run_process` in a process of its own.

The tests that use it check flags, exit codes, the one-line messages and the files left behind, none of
which needs a process of its own; an interpreter start and the package's import cost about 0.4 s each,
and the suite made some hundred of them (docs/development.md, "Where the time goes"). What does need a
process stays a subprocess: the window, a GL backend chosen by flag, a file that could hang a read (a
FIFO), a patched module (tests/test_robust_output.py), the installed console script.

An exception that escapes main() is given back as Python would print it, exit 1, so "one line, never a
traceback" fails here exactly as it fails for the process.
"""

from __future__ import annotations

import contextlib
import io
import os
import subprocess
import sys
import traceback
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
NO_DISPLAY = ("DISPLAY", "WAYLAND_DISPLAY")  # the headless runs, as CI's: no window can open


class _Stream(io.TextIOWrapper):
    """A text stream with a .buffer, as sys.stdout and sys.stderr are (the CLI writes bytes to some)."""

    def __init__(self) -> None:
        super().__init__(io.BytesIO(), encoding="utf-8", errors="backslashreplace", write_through=True)

    def text(self) -> str:
        self.flush()
        return self.buffer.getvalue().decode("utf-8", errors="replace")


@contextlib.contextmanager
def _environment(cwd: Path, env: dict[str, str] | None):
    saved_env, saved_cwd = dict(os.environ), os.getcwd()
    for name in NO_DISPLAY:
        os.environ.pop(name, None)
    os.environ.update(env or {})
    os.chdir(cwd)
    try:
        yield
    finally:
        os.chdir(saved_cwd)
        os.environ.clear()
        os.environ.update(saved_env)


def run_cli(*args: str, cwd: Path = ROOT, env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
    """main(list(args)) with cwd, the environment (less DISPLAY, plus env) and stdout/stderr captured."""
    from raytracer.cli import main

    out, err = _Stream(), _Stream()
    argv = [str(ROOT / "main.py"), *args]
    saved_argv = sys.argv
    with _environment(cwd, env), contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        sys.argv = argv
        try:
            code = main(list(args))
        except SystemExit as e:  # argparse, and sys.exit inside main (a message is printed, exit 1)
            code = e.code
            if code is not None and not isinstance(code, int):
                print(code, file=sys.stderr)
                code = 1
        except BaseException:  # noqa: BLE001  (what the interpreter would print, then exit 1)
            traceback.print_exc()
            code = 1
        finally:
            sys.argv = saved_argv
    return subprocess.CompletedProcess(argv, 0 if code is None else code, out.text(), err.text())


def run_process(
    *args: str, env: dict[str, str] | None = None, code: str | None = None, timeout: float = 120
) -> subprocess.CompletedProcess:
    """`python main.py ARGS` (or `python -c CODE ARGS`) in a process of its own, from the checkout, with the
    environment less the display plus `env`; killed after `timeout` s."""
    base = {k: v for k, v in os.environ.items() if k not in NO_DISPLAY}
    cmd = [sys.executable, "-c", code, *args] if code else [sys.executable, str(ROOT / "main.py"), *args]
    return subprocess.run(cmd, cwd=ROOT, env={**base, **(env or {})}, capture_output=True, text=True, timeout=timeout)
