"""Regenerate the measured figures of docs/performance.md: run the benchmark suites into docs/data/*.json
and rewrite the tables between `<!-- table:NAME -->` and `<!-- /table -->` from those files.

    python -m tests.perf_figures --run      every suite but the crossover (about 3 minutes on a quiet
                                            2-core machine), then the tables
    python -m tests.perf_figures            only rewrite the tables from the committed JSON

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

from raytracer.core.image_io import write_atomic
from raytracer.errors import UserError, report

ROOT = Path(__file__).resolve().parent.parent  # a checkout: docs/ is not in the wheel
DATA = ROOT / "docs" / "data"
DOC = ROOT / "docs" / "performance.md"

# table name -> the command that measures it (its JSON lands in docs/data/NAME.json). The crossover
# suite is left out: its JSON is the measurement behind shader_source.BVH_MIN_SPHERES, which
# tests/test_bench.py holds it to; measure it again when that threshold is revisited.
SUITES = {
    "bench": [sys.executable, "-m", "raytracer.bench"],
    "profile": [sys.executable, "-m", "raytracer.bench", "--suite", "profile", "--frames", "60"],
    "probes": [sys.executable, "-m", "raytracer.bench", "--suite", "probes", "--frames", "30"],
    "specialisation": [sys.executable, "-m", "raytracer.bench", "--suite", "specialisation"],
    "window": [sys.executable, "-m", "tests.window_frame_times"],
}


def _ms(x: float) -> str:
    return f"{x:.1f}"


def probes_table(rows: list[dict]) -> list[str]:
    out = ["| stage | probe | probe ms | our ms | ratio | probe rays | our rays |", "|---|---|---|---|---|---|---|"]
    for r in rows:
        out.append(
            f"| {r['stage']} | {r['probe']} | {_ms(r['probe_ms'])} | {_ms(r['ours_ms'])} | "
            f"{r['ratio']:.2f} | {r['probe_rays']:,} | {r['rays']:,} |"
        )
    return out


def bench_table(rows: list[dict]) -> list[str]:
    out = [
        "| scene | size | max_bounces | spheres | median ms | p10 ms | p90 ms | rays | Mrays/s | GL query ms |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        out.append(
            f"| {r['scene']} | {r['width']}×{r['height']} | {r['max_bounces']} | {r['spheres']} | "
            f"{_ms(r['median_ms'])} | {_ms(r['p10_ms'])} | {_ms(r['p90_ms'])} | {r['rays']:,} | "
            f"{r['mrays_per_s']:.1f} | {_ms(r['gpu_query_ms'])} |"
        )
    return out


def profile_table(rows: list[dict]) -> list[str]:
    out = ["| stage (default scene, 1200×800) | median ms | p10 ms | p90 ms | rays |", "|---|---|---|---|---|"]
    for r in rows:
        out.append(
            f"| {r['scene']} | {_ms(r['median_ms'])} | {_ms(r['p10_ms'])} | {_ms(r['p90_ms'])} | {r['rays']:,} |"
        )
    return out


def specialisation_table(rows: list[dict]) -> list[str]:
    out = [
        "| scene (600×400) | spheres | max_bounces | specialised ms | general ms | speedup | rays | max_abs_diff |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        out.append(
            f"| {r['scene']} | {r['spheres']} | {r['max_bounces']} | {_ms(r['median_ms'])} | "
            f"{_ms(r['general_median_ms'])} | {r['speedup']:.2f}× | {r['rays']:,} | {r['max_abs_diff']:.0e} |"
        )
    return out


def scaling_table(rows: list[dict]) -> list[str]:
    out = ["| spheres | median ms | rays | ms per million rays |", "|---|---|---|---|"]
    for r in rows:
        if r["scene"].endswith(" spheres"):
            out.append(
                f"| {r['spheres']} | {_ms(r['median_ms'])} | {r['rays']:,} | {r['median_ms'] / r['rays'] * 1e6:.0f} |"
            )
    return out


def crossover_table(rows: list[dict]) -> list[str]:
    out = ["| spheres | arrays ms | BVH ms | faster |", "|---|---|---|---|"]
    for r in rows:
        out.append(f"| {r['spheres']} | {_ms(r['arrays_ms'])} | {_ms(r['bvh_ms'])} | {r['faster']} |")
    return out


def window_table(figures: dict) -> list[str]:
    out = [
        "| window (default scene) | frames | median ms | p90 ms | worst ms | median fps | traced at (most frames) |",
        "|---|---|---|---|---|---|---|",
    ]
    for key, label in (("w_held", "W held: the camera moves"), ("still", "camera still, the light orbiting")):
        f = figures[key]
        if f.get("frames"):
            sizes = sorted(f.get("render_sizes", {}).items(), key=lambda kv: -kv[1])[:2]
            traced = ", ".join(f"{size.replace('x', '×')} ({n})" for size, n in sizes) or "—"
            out.append(
                f"| {label} | {f['frames']} | {_ms(f['median_ms'])} | {_ms(f['p90_ms'])} | "
                f"{_ms(f['max_ms'])} | {1000.0 / f['median_ms']:.0f} | {traced} |"
            )
    return out


# table name -> (the JSON in docs/data it is built from, the builder)
TABLES = {
    "bench": ("bench", bench_table),
    "scaling": ("bench", scaling_table),
    "profile": ("profile", profile_table),
    "probes": ("probes", probes_table),
    "specialisation": ("specialisation", specialisation_table),
    "crossover": ("crossover", crossover_table),
    "window": ("window", window_table),
}


def render_tables(text: str) -> str:
    """`text` with every known table between its markers rewritten from docs/data/NAME.json."""
    for name, (data, build) in TABLES.items():
        pattern = re.compile(rf"(<!-- table:{name} -->\n)(.*?)(<!-- /table -->)", re.S)
        if not pattern.search(text):
            raise UserError(f"{DOC}: no '<!-- table:{name} -->' ... '<!-- /table -->' block")
        rows = json.loads((DATA / f"{data}.json").read_text())
        text = pattern.sub(lambda m, rows=rows, build=build: m[1] + "\n".join(build(rows)) + "\n" + m[3], text)
    return text


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m tests.perf_figures", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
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
