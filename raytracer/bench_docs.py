"""Regenerate the measured figures of docs/performance.md: run the benchmark suites into docs/data/*.json
and rewrite the tables between `<!-- table:NAME -->` and `<!-- /table -->` from those files.

    python -m raytracer.bench_docs --run      run every suite (about 10 minutes on a quiet 2-core machine), then the tables
    python -m raytracer.bench_docs            only rewrite the tables from the committed JSON

Run it on a quiet machine: every figure is a median of interleaved or repeated frames, but a second
job on the same cores still inflates them.
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
from pathlib import Path

from .errors import UserError, report
from .image_io import write_atomic

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT / "docs" / "data"
DOC = ROOT / "docs" / "performance.md"

# table name -> the command that measures it (its JSON lands in docs/data/NAME.json)
SUITES = {
    "bench": [sys.executable, "-m", "raytracer.bench"],
    "profile": [sys.executable, "-m", "raytracer.bench", "--suite", "profile", "--frames", "60"],
    "probes": [sys.executable, "-m", "raytracer.bench", "--suite", "probes", "--frames", "30"],
    "specialisation": [sys.executable, "-m", "raytracer.bench", "--suite", "specialisation"],
    "crossover": [sys.executable, "-m", "raytracer.bench", "--suite", "crossover"],
    "window": [sys.executable, "-m", "tests.window_frame_times"],
}


def _ms(x: float) -> str:
    return f"{x:.1f}"


def probes_table(rows: list[dict]) -> list[str]:
    out = ["| stage | probe | probe ms | our ms | ratio | probe rays | our rays |", "|---|---|---|---|---|---|---|"]
    for r in rows:
        out.append(f"| {r['stage']} | {r['probe']} | {_ms(r['probe_ms'])} | {_ms(r['ours_ms'])} | "
                   f"{r['ratio']:.2f} | {r['probe_rays']:,} | {r['rays']:,} |")  # fmt: skip
    return out


TABLES = {"probes": probes_table}


def render_tables(text: str) -> str:
    """`text` with every known table between its markers rewritten from docs/data/NAME.json."""
    for name, build in TABLES.items():
        pattern = re.compile(rf"(<!-- table:{name} -->\n)(.*?)(<!-- /table -->)", re.S)
        if not pattern.search(text):
            raise UserError(f"{DOC}: no '<!-- table:{name} -->' ... '<!-- /table -->' block")
        rows = json.loads((DATA / f"{name}.json").read_text())
        text = pattern.sub(lambda m, rows=rows, build=build: m[1] + "\n".join(build(rows)) + "\n" + m[3], text)
    return text


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m raytracer.bench_docs", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    p.add_argument("--run", action="store_true", help="measure every suite first (writes docs/data/*.json)")
    args = p.parse_args(argv)
    try:
        if args.run:
            for name, cmd in SUITES.items():
                print(f"== {name}", file=sys.stderr, flush=True)
                subprocess.run([*cmd, "--json", str(DATA / f"{name}.json")], cwd=ROOT, check=True)
        write_atomic(DOC, render_tables(DOC.read_text(encoding="utf-8")).encode(), "docs/performance.md")
        print(f"rewrote the tables of {DOC.relative_to(ROOT)}")
    except UserError as e:
        return report(e)
    except subprocess.CalledProcessError as e:
        print(f"error: {' '.join(e.cmd[1:])} exited with {e.returncode}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
