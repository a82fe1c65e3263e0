"""Error against run time: render a ladder of settings and compare each with a converged reference.

    python -m raytracer.report --scene scenes/default.toml --out DIR

writes DIR/report.csv (one row per setting), DIR/report.md and DIR/error_vs_time.png (log-log,
one curve per knob). The knobs: max_bounces 0..N, samples per pixel 1..M, float32 against float64
arithmetic in the shader, and the CPU reference itself. The converged reference is the float64 CPU
reference with many samples per pixel and more bounces than the ladder reaches (named in the
report). How to read the plot: README.md, "Error against run time".
"""

from __future__ import annotations

import argparse
import csv
import io
import math
import sys
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from .compare import image_metrics
from .errors import GLEnvironmentError, UserError, report
from .gl_backends import add_gl_flags
from .image_io import write_atomic
from .scene import Scene

COLUMNS = ("knob", "renderer", "precision", "max_bounces", "spp", "gpu_ms", "wall_ms", "rmse", "p99_abs", "flip")


@dataclass(frozen=True)
class Setting:
    knob: str
    renderer: str  # "gpu" or "reference"
    precision: str  # "float32" or "float64"
    max_bounces: int
    spp: int


def ladder(scene: Scene, max_bounces: int, max_spp: int, reference_spp: int) -> list[Setting]:
    """The settings to measure; each knob varies one thing from the scene's own settings."""
    base_b = scene.render.max_bounces
    spps = [2**k for k in range(int(math.log2(max_spp)) + 1)]
    rows = [Setting("max_bounces", "gpu", "float32", b, 1) for b in range(max_bounces + 1)]
    rows += [Setting("spp", "gpu", "float32", base_b, s) for s in spps]
    rows += [Setting("precision", "gpu", p, base_b, s) for p in ("float32", "float64") for s in (1, max_spp)]
    rows += [Setting("cpu reference", "reference", "float64", base_b, s) for s in spps if s <= reference_spp]
    return rows


def _with(scene: Scene, max_bounces: int) -> Scene:
    return replace(scene, render=replace(scene.render, max_bounces=max_bounces))


def converged_reference(scene: Scene, spp: int, max_bounces: int, seed: int) -> np.ndarray:
    from .reference import render_reference

    return render_reference(_with(scene, max_bounces), spp=spp, seed=seed)


def _gpu(scene: Scene, setting: Setting, frames: int, seed: int) -> tuple[np.ndarray, float, float]:
    """Image, median GPU-query ms and median wall ms of rendering one whole image at `setting`."""
    from .camera import FlyCamera
    from .gl_objects import RenderTarget
    from .gpu_timer import time_frames
    from .renderer import GpuRenderer
    from .sampling import passes

    s = _with(scene, setting.max_bounces)
    renderer = GpuRenderer(s, double=setting.precision == "float64")
    target = RenderTarget(s.render.width, s.render.height)
    camera, lights = FlyCamera.from_scene(s.camera), s.lights_at(0.0)

    samplings = passes(setting.spp, seed)

    def draw() -> None:
        renderer.accumulate(camera, lights, target, samplings)

    try:
        timing = time_frames(draw, frames=frames, warmup=1)
        image = target.read()
    finally:
        target.delete()
        renderer.delete()
    return image, timing.median_ms, float(np.median(timing.wall_ms))


def _cpu(scene: Scene, setting: Setting, seed: int) -> tuple[np.ndarray, float]:
    from .reference import render_reference

    t0 = time.perf_counter()
    image = render_reference(_with(scene, setting.max_bounces), spp=setting.spp, seed=seed)
    return image, (time.perf_counter() - t0) * 1e3


def measure(scene: Scene, settings: list[Setting], reference: np.ndarray, frames: int, seed: int,
            progress=None) -> list[dict]:  # fmt: skip
    rows = []
    for setting in settings:
        if setting.renderer == "gpu":
            image, gpu_ms, wall_ms = _gpu(scene, setting, frames, seed + 1)
        else:
            image, wall_ms = _cpu(scene, setting, seed + 1)
            gpu_ms = float("nan")
        m = image_metrics(image, reference)
        rows.append({**setting.__dict__, "gpu_ms": gpu_ms, "wall_ms": wall_ms, "rmse": m["rmse"],
                     "p99_abs": m["p99_abs"], "flip": m["flip"]})  # fmt: skip
        if progress is not None:
            progress.update(1)
    return rows


def write_csv(path: Path, rows: list[dict]) -> None:
    text = io.StringIO(newline="")
    w = csv.DictWriter(text, fieldnames=COLUMNS)
    w.writeheader()
    for r in rows:
        w.writerow({k: (f"{r[k]:.6g}" if isinstance(r[k], float) else r[k]) for k in COLUMNS})
    write_atomic(path, text.getvalue().encode(), "--out")


def write_markdown(path: Path, rows: list[dict], title: str, converged: str, gl: dict | None = None) -> None:
    """report.md: the table, what each column means, and the OpenGL context the GPU rows ran on."""
    context = [f"OpenGL: {', '.join(f'{k} {v}' for k, v in gl.items())}.", ""] if gl else []
    lines = [f"# Error against run time: {title}", "", f"Converged reference: {converged}.", "", *context,
             "| " + " | ".join(COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]  # fmt: skip
    for r in rows:
        lines.append("| " + " | ".join(f"{r[k]:.3g}" if isinstance(r[k], float) else str(r[k]) for k in COLUMNS) + " |")
    lines += ["", "gpu_ms: median GL_TIME_ELAPSED of one whole image; wall_ms: median wall time of drawing it",
              "with glFinish (on Mesa's llvmpipe the query misses the rasteriser threads, so wall_ms is the cost).",
              "rmse and p99_abs in linear radiance; flip: mean LDR-FLIP of the sRGB images.", ""]  # fmt: skip
    write_atomic(path, "\n".join(lines).encode(), "--out")


def plot(path: Path, rows: list[dict], title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5), dpi=110)
    curves: dict[str, list[dict]] = {}
    for r in rows:
        key = r["knob"] if r["knob"] != "precision" else f"precision {r['precision']}"
        curves.setdefault(key, []).append(r)
    for key, pts in curves.items():
        x = [max(p["wall_ms"], 1e-3) for p in pts]
        y = [max(p["rmse"], 1e-9) for p in pts]
        ax.loglog(x, y, marker="o", label=key)
        for p, xi, yi in zip(pts, x, y, strict=False):
            tag = f"b{p['max_bounces']}" if key == "max_bounces" else f"{p['spp']}spp"
            ax.annotate(tag, (xi, yi), textcoords="offset points", xytext=(3, 3), fontsize=7)
    ax.set_xlabel("time per image (ms, wall)")
    ax.set_ylabel("RMSE against the converged reference")
    ax.set_title(title, fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    png = io.BytesIO()
    fig.savefig(png, format="png")
    plt.close(fig)
    write_atomic(path, png.getvalue(), "--out")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m raytracer.report", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    p.add_argument("--scene", required=True)
    p.add_argument("--out", required=True, help="folder for report.csv, report.md and error_vs_time.png")
    p.add_argument("--width", type=int, default=320)
    p.add_argument("--height", type=int, default=213)
    p.add_argument("--max-bounces", type=int, default=None, help="ladder top (default: the scene's)")
    p.add_argument("--max-spp", type=int, default=16, help="ladder top, a power of two")
    p.add_argument("--reference-spp", type=int, default=256, help="samples of the converged reference")
    p.add_argument("--frames", type=int, default=5, help="timed repeats per GPU setting (median)")
    p.add_argument("--seed", type=int, default=0)
    add_gl_flags(p)
    args = p.parse_args(argv)
    try:
        from tqdm import tqdm

        from .gl_context import HeadlessContext
        from .scene_loader import load_scene

        if args.width < 1 or args.height < 1 or args.max_spp < 1 or args.max_spp & (args.max_spp - 1):
            raise UserError("--width/--height must be >= 1 and --max-spp a power of two")
        scene = load_scene(args.scene).with_overrides(args.width, args.height)
        top = scene.render.max_bounces if args.max_bounces is None else args.max_bounces
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        ref_bounces = top + 4  # the unpruned reference tree doubles with every bounce through glass
        converged = (f"float64 CPU reference, {args.reference_spp} jittered samples per pixel, "
                     f"max_bounces {ref_bounces}, {args.width}x{args.height}")  # fmt: skip
        settings = ladder(scene, top, args.max_spp, args.reference_spp // 4)
        with tqdm(total=len(settings) + 1, desc="report", unit="setting", file=sys.stderr) as bar:
            bar.set_postfix_str("converged reference")
            reference = converged_reference(scene, args.reference_spp, ref_bounces, args.seed)
            bar.update(1)
            bar.set_postfix_str("ladder")
            with HeadlessContext(args.gl_backend, args.gpu) as ctx:
                gl = ctx.info()
                rows = measure(scene, settings, reference, args.frames, args.seed, progress=bar)
        title = f"{Path(args.scene).name}, {args.width}x{args.height}"
        write_csv(out / "report.csv", rows)
        write_markdown(out / "report.md", rows, title, converged, gl)
        plot(out / "error_vs_time.png", rows, title)
        print(f"wrote {out / 'report.csv'}, {out / 'report.md'}, {out / 'error_vs_time.png'}")
    except (UserError, GLEnvironmentError) as e:
        return report(e)
    return 0


if __name__ == "__main__":
    sys.exit(main())
