"""pyproject's dependency ranges for CI: `lowest` prints the runtime lower bounds as pins, `newest`
fails when the newest release of a dependency lies outside its range (a new major: test it, then
widen the range).  Runs in CI's fresh venv, which has `packaging` (hatchling, the test extra, needs it).
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import tomllib
from pathlib import Path

from packaging.requirements import Requirement

ROOT = Path(__file__).resolve().parent.parent


def declared() -> tuple[list[Requirement], list[Requirement]]:
    """(runtime requirements, every requirement: runtime, extras, build backend)."""
    data = tomllib.loads((ROOT / "pyproject.toml").read_text())
    runtime = [Requirement(r) for r in data["project"]["dependencies"]]
    extras = [Requirement(r) for names in data["project"]["optional-dependencies"].values() for r in names]
    return runtime, [*runtime, *extras, *(Requirement(r) for r in data["build-system"]["requires"])]


def lowest() -> int:
    runtime, _ = declared()
    for req in runtime:
        (low,) = [s.version for s in req.specifier if s.operator == ">="]
        print(f"{req.name}=={low}")
    return 0


def newest() -> int:
    """One pip resolve, no dependencies followed, no ranges: the newest release of each name for this Python."""
    _, every = declared()
    names = sorted({r.name for r in every})
    with tempfile.TemporaryDirectory() as tmp:
        report = Path(tmp) / "report.json"
        cmd = [sys.executable, "-m", "pip", "install", "-q", "--dry-run", "--ignore-installed", "--no-deps"]
        cmd += ["--disable-pip-version-check", "--report", str(report), *names]
        subprocess.run(cmd, check=True)
        found = {
            i["metadata"]["name"].lower().replace("_", "-"): i["metadata"]["version"]
            for i in json.loads(report.read_text())["install"]
        }
    outside = []
    for req in every:
        version = found[req.name.lower().replace("_", "-")]
        if not req.specifier.contains(version, prereleases=False):
            outside.append(
                f"{req.name} {version} is out, outside {req} (pyproject.toml): test it, then widen the range"
            )
    for line in dict.fromkeys(outside):
        print(f"error: {line}", file=sys.stderr)
    print(f"newest releases: {', '.join(f'{n} {v}' for n, v in sorted(found.items()))}")
    return 1 if outside else 0


if __name__ == "__main__":
    sys.exit({"lowest": lowest, "newest": newest}[sys.argv[1]]())
