"""Error against run time: render a ladder of settings and compare each with a converged reference.

    python -m raytracer.report --scene scenes/default.toml --out DIR

writes DIR/report.csv (one row per setting), DIR/report.md and DIR/error_vs_time.png (log-log,
one curve per knob). The knobs: max_bounces 0..N, samples per pixel 1..M, float32 against float64
arithmetic in the shader, and the CPU reference itself. The converged reference has many samples per
pixel and more bounces than the ladder reaches, unpruned (named in the report). It is computed by the
float64 shader and checked against the float64 CPU reference on a crop (`check_reference`: at the
pixel centres to rounding where the scene draws no random numbers but the jitter, and as two
converged estimates that must agree far inside the ladder's errors); `--cpu-reference` computes it
with the CPU reference over the whole image instead. How to read the plot: docs/report.md.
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

from ..core.environment import STRATEGY_COSINE, STRATEGY_MAP, STRATEGY_MIS
from ..core.image_io import write_atomic
from ..core.rules import MAX_BOUNCES, MAX_SEED
from ..core.scene import Scene
from ..errors import GLEnvironmentError, UserError, report
from ..gl import add_gl_flags
from .compare import image_metrics
from .report_farm import add_farm_arguments, check_farm_arguments

COLUMNS = ("knob", "renderer", "precision", "max_bounces", "spp", "gpu_ms", "wall_ms", "rmse", "p99_abs", "flip")


@dataclass(frozen=True)
class Setting:
    knob: str
    renderer: str  # "gpu" or "reference"
    precision: str  # "float32" or "float64"
    max_bounces: int
    spp: int
    env_strategy: int = STRATEGY_MIS  # image-based lighting's samples (ShaderConfig.env_strategy)


ENV_KNOBS = {"env map sampling": STRATEGY_MAP, "env cosine sampling": STRATEGY_COSINE}  # with light = true


def ladder(scene: Scene, max_bounces: int, max_spp: int, reference_spp: int) -> list[Setting]:
    """The settings to measure; each knob varies one thing from the scene's own settings."""
    base_b = scene.render.max_bounces
    spps = [2**k for k in range(int(math.log2(max_spp)) + 1)]
    rows = [Setting("max_bounces", "gpu", "float32", b, 1) for b in range(max_bounces + 1)]
    rows += [Setting("spp", "gpu", "float32", base_b, s) for s in spps]
    rows += [Setting("precision", "gpu", p, base_b, s) for p in ("float32", "float64") for s in (1, max_spp)]
    rows += [Setting("cpu reference", "reference", "float64", base_b, s) for s in spps if s <= reference_spp]
    if scene.sky.environment is not None and scene.sky.light:  # the IBL strategies' ladders (spp: MIS)
        rows += [Setting(k, "gpu", "float32", base_b, s, env_strategy=v) for k, v in ENV_KNOBS.items() for s in spps]
    return rows


def _with(scene: Scene, max_bounces: int) -> Scene:
    return replace(scene, render=replace(scene.render, max_bounces=max_bounces))


REFERENCE_EXTRA_BOUNCES = 4  # the converged reference's bounces past the ladder's top (unpruned: the tree
# doubles with every bounce through glass)
REFERENCE_CHUNK = 16  # samples averaged in the float32 target before the float64 sum on the host
CHECK_FRACTION = 4  # the check crop: the central 1/4 x 1/4 of the image
CPU_BATCH_RAYS = 65536  # rays the CPU reference traces together in the check (reference.CHUNK)


class ReferenceCheckError(Exception):
    """The shader's converged image disagrees with the CPU reference: no report is written."""

    exit_code = 1


def _chunk_seed(seed: int, chunk: int) -> int:
    """Seed of the converged image's chunk `chunk`: distinct from every ladder seed (seed + 1)."""
    return (seed + (chunk + 1) * 2**20) & 0xFFFFFFFF


def converged_reference(scene: Scene, spp: int, max_bounces: int, seed: int, progress=None) -> np.ndarray:
    """The float64 shader, unpruned, `spp` jittered samples per pixel: chunks of REFERENCE_CHUNK samples
    are averaged on the GPU and summed in float64 here. Needs a current GL context."""
    from ..core.fly_camera import FlyCamera
    from ..gpu.renderer import GpuRenderer

    s = _with(scene, max_bounces)
    w, h = s.render.width, s.render.height
    renderer = GpuRenderer(s, double=True, prune=False)
    camera, lights = FlyCamera.from_scene(s.camera), s.lights_at(0.0)
    total, done = np.zeros((h, w, 3)), 0
    try:
        for chunk in range(math.ceil(spp / REFERENCE_CHUNK)):
            n = min(REFERENCE_CHUNK, spp - done)
            image = renderer.render(camera, lights, w, h, spp=n, seed=_chunk_seed(seed, chunk), jitter=spp > 1)
            total += n * image.astype(np.float64)
            done += n
            if progress is not None:
                progress.update(n)
    finally:
        renderer.delete()
    return total / spp


def cpu_converged_reference(scene: Scene, spp: int, max_bounces: int, seed: int, progress=None) -> np.ndarray:
    """The float64 CPU reference over the whole image (`--cpu-reference`), one sample at a time."""
    from ..reference import render_reference

    s = _with(scene, max_bounces)
    total = np.zeros((s.render.height, s.render.width, 3))
    for index in range(spp):
        total += render_reference(s, spp=1, seed=seed + index) if spp == 1 else _cpu_sample(s, index, seed)
        if progress is not None:
            progress.update(1)
    return total / spp


def _cpu_sample(scene: Scene, index: int, seed: int, pixels: np.ndarray | None = None, count: int = 1) -> np.ndarray:
    """Sum of `count` jittered samples (index, index + 1, ...) of the CPU reference, at every pixel or at
    the flat indices `pixels`; the samples are traced as one batch (numpy's cost is per batch)."""
    from ..reference import jittered_rays, trace_rays

    w, h = scene.render.width, scene.render.height
    d = []
    for k in range(index, index + count):
        xi = np.random.default_rng([seed, k, 7]).random((h * w, 2))
        rays = jittered_rays(scene.camera, w, h, xi)
        d.append(rays if pixels is None else rays[pixels])
    out = trace_rays(scene, np.asarray(scene.camera.position, float), np.concatenate(d), seed=seed + index)
    out = out.reshape(count, -1, 3).sum(axis=0)
    return out.reshape(h, w, 3) if pixels is None else out


def check_window(width: int, height: int) -> tuple[slice, slice]:
    """Rows and columns of the check crop: the central 1/CHECK_FRACTION of each side (at least 1 pixel)."""
    cw, ch = max(1, width // CHECK_FRACTION), max(1, height // CHECK_FRACTION)
    x0, y0 = (width - cw) // 2, (height - ch) // 2
    return slice(y0, y0 + ch), slice(x0, x0 + cw)


def check_reference(scene: Scene, converged: np.ndarray, spp: int, max_bounces: int, seed: int, progress=None) -> dict:
    """The converged image against the float64 CPU reference on the check crop.

    exact_max_abs: the float64 shader's single unjittered sample against the CPU's at the same pixel
    centres (None where lights or indirect light draw random numbers: then there is no common sample);
    crop_rmse: the converged crop against an independent CPU estimate with as many samples. Needs a
    current GL context.
    """
    from ..core.fly_camera import FlyCamera
    from ..gpu.renderer import GpuRenderer
    from ..reference import primary_rays, trace_rays

    s = _with(scene, max_bounces)
    w, h = s.render.width, s.render.height
    rows, cols = check_window(w, h)
    pixels = (np.arange(h)[rows, None] * w + np.arange(w)[None, cols]).ravel()
    crop_shape = (rows.stop - rows.start, cols.stop - cols.start, 3)
    stochastic = s.render.indirect or any(light.radius > 0.0 for light in s.lights)
    stochastic = stochastic or (s.sky.environment is not None and s.sky.light)  # image-based lighting samples
    exact = None
    if not stochastic:
        renderer = GpuRenderer(s, double=True, prune=False)
        try:
            gpu = renderer.render(FlyCamera.from_scene(s.camera), s.lights_at(0.0), w, h, spp=1, jitter=False)
        finally:
            renderer.delete()
        cpu = trace_rays(s, np.asarray(s.camera.position, float), primary_rays(s.camera, w, h)[pixels])
        exact = float(np.abs(gpu[rows, cols].astype(np.float64) - cpu.reshape(crop_shape)).max())
    cpu_sum = np.zeros(crop_shape)
    batch = max(1, CPU_BATCH_RAYS // len(pixels))  # samples per trace
    for index in range(0, spp, batch):
        n = min(batch, spp - index)
        cpu_sum += _cpu_sample(s, index, seed + 2**31, pixels, n).reshape(crop_shape)
        if progress is not None:
            progress.update(n)
    rmse = float(np.sqrt(np.mean((converged[rows, cols] - cpu_sum / spp) ** 2)))
    return {"window": (rows, cols), "exact_max_abs": exact, "crop_rmse": rmse}


def validate(check: dict, rows: list[dict], reference: np.ndarray) -> str:
    """Raise ReferenceCheckError unless the check holds; else the sentence the report prints.

    Holds: the exact comparison agrees to 1e-4 (float32 exp in Beer-Lambert is the only difference),
    and the two converged crops differ by less than the smallest error any ladder row has on it (the
    report's errors then measure the ladder, not the reference)."""
    exact, rmse = check["exact_max_abs"], check["crop_rmse"]
    if exact is not None and not exact <= 1e-4:
        raise ReferenceCheckError(
            f"converged reference: the float64 shader differs from the CPU reference by "
            f"{exact:.3g} at the check crop's pixel centres (allowed 1e-4)"
        )
    smallest = min(r["crop_rmse"] for r in rows)
    if not rmse < smallest:
        raise ReferenceCheckError(
            f"converged reference: on the check crop it differs from an independent CPU "
            f"estimate by rmse {rmse:.3g}, not below the smallest ladder rmse "
            f"{smallest:.3g} there; raise --reference-spp or use --cpu-reference"
        )
    rows_, cols = check["window"]
    where = f"pixels [{cols.start}, {cols.stop}) x [{rows_.start}, {rows_.stop})"
    text = f"checked against the float64 CPU reference on {where}: "
    if exact is not None:
        text += f"one unjittered sample agrees to {exact:.2g} (max abs), and "
    return text + (
        f"an independent CPU estimate with as many samples differs by rmse {rmse:.2g}, "
        f"{smallest / rmse:.1f}x below the smallest ladder rmse on that crop ({smallest:.2g})"
    )


def _gpu(scene: Scene, setting: Setting, frames: int, seed: int) -> tuple[np.ndarray, float, float]:
    """Image, median GPU-query ms and median wall ms of rendering one whole image at `setting`."""
    from ..core.fly_camera import FlyCamera
    from ..core.schedule import passes
    from ..gpu.objects import RenderTarget
    from ..gpu.renderer import GpuRenderer
    from ..gpu.timer import time_frames

    s = _with(scene, setting.max_bounces)
    renderer = GpuRenderer(s, double=setting.precision == "float64")
    if setting.env_strategy:  # the full tracer with one IBL strategy; its tile programs inherit it
        renderer.active = renderer._compiled(s, replace(renderer.active.config, env_strategy=setting.env_strategy))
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
    from ..reference import render_reference

    t0 = time.perf_counter()
    image = render_reference(_with(scene, setting.max_bounces), spp=setting.spp, seed=seed)
    return image, (time.perf_counter() - t0) * 1e3


def measure(
    scene: Scene,
    settings: list[Setting],
    reference: np.ndarray,
    frames: int,
    seed: int,
    progress=None,
    window: tuple[slice, slice] | None = None,
) -> list[dict]:
    """One row per setting; with `window`, each row also carries its rmse on that crop (crop_rmse)."""
    rows = []
    for setting in settings:
        if setting.renderer == "gpu":
            image, gpu_ms, wall_ms = _gpu(scene, setting, frames, seed + 1)
        else:
            image, wall_ms = _cpu(scene, setting, seed + 1)
            gpu_ms = float("nan")
        m = image_metrics(image, reference)
        rows.append(
            {
                **setting.__dict__,
                "gpu_ms": gpu_ms,
                "wall_ms": wall_ms,
                "rmse": m["rmse"],
                "p99_abs": m["p99_abs"],
                "flip": m["flip"],
            }
        )
        if window is not None:
            rows[-1]["crop_rmse"] = float(np.sqrt(np.mean((image[window] - reference[window]) ** 2)))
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
    lines = [
        f"# Error against run time: {title}",
        "",
        f"Converged reference: {converged}.",
        "",
        *context,
        "| " + " | ".join(COLUMNS) + " |",
        "|" + "---|" * len(COLUMNS),
    ]
    for r in rows:
        lines.append("| " + " | ".join(f"{r[k]:.3g}" if isinstance(r[k], float) else str(r[k]) for k in COLUMNS) + " |")
    lines += [
        "",
        "gpu_ms: median GL_TIME_ELAPSED of one whole image; wall_ms: median wall time of drawing it",
        "with glFinish (on Mesa's llvmpipe the query misses the rasteriser threads, so wall_ms is the cost).",
        "rmse and p99_abs in linear radiance; flip: mean LDR-FLIP of the sRGB images.",
        "",
    ]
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
    p = argparse.ArgumentParser(
        prog="python -m raytracer.report", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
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
    p.add_argument(
        "--cpu-reference",
        action="store_true",
        help="converged reference from the float64 CPU reference over the whole image (slow)",
    )
    add_farm_arguments(p)
    args = p.parse_args(argv)
    from ..farm import FarmError  # Ray is imported only when --farm runs

    try:
        from tqdm import tqdm

        from ..core.loader import load_scene
        from ..gl import open_context

        if args.width < 1 or args.height < 1 or args.max_spp < 1 or args.max_spp & (args.max_spp - 1):
            raise UserError("--width/--height must be >= 1 and --max-spp a power of two")
        if args.reference_spp < 1 or args.frames < 1:
            raise UserError("--reference-spp and --frames must be >= 1")
        if not 0 <= args.seed <= MAX_SEED:
            raise UserError(f"--seed must be in [0, {MAX_SEED}], got {args.seed}")
        check_farm_arguments(args)
        scene = load_scene(args.scene).with_overrides(args.width, args.height)
        top = scene.render.max_bounces if args.max_bounces is None else args.max_bounces
        if not 0 <= top <= MAX_BOUNCES - REFERENCE_EXTRA_BOUNCES:
            raise UserError(
                f"--max-bounces (default: the scene's max_bounces) must be in [0, "
                f"{MAX_BOUNCES - REFERENCE_EXTRA_BOUNCES}]: the converged reference traces "
                f"{REFERENCE_EXTRA_BOUNCES} more, got {top}"
            )
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        ref_bounces = top + REFERENCE_EXTRA_BOUNCES
        farmed = None
        if args.farm:
            from .report_farm import farm_converged_reference

            farmed = farm_converged_reference(
                args.scene, args.width, args.height, args.reference_spp, top + REFERENCE_EXTRA_BOUNCES,
                _chunk_seed(args.seed, 0), out, args.address, REFERENCE_CHUNK,
            )  # fmt: skip
        engine = "CPU reference" if args.cpu_reference else "shader (GLSL doubles)"
        engine += ", sample batches on Ray" if args.farm else ""
        converged = (
            f"float64 {engine}, unpruned, {args.reference_spp} jittered samples per pixel, "
            f"max_bounces {ref_bounces}, {args.width}x{args.height}"
        )
        settings = ladder(scene, top, args.max_spp, args.reference_spp // 4)
        with (
            open_context(args.gl_backend, args.gpu) as ctx,
            tqdm(total=len(settings), desc="report", unit="setting", file=sys.stderr) as bar,
        ):
            gl = ctx.info()
            if warning := ctx.software_warning():  # a GPU listed, llvmpipe drawing
                print(warning, file=sys.stderr)
            with tqdm(
                total=args.reference_spp, desc="converged reference", unit="spp", leave=False, file=sys.stderr
            ) as inner:
                build = cpu_converged_reference if args.cpu_reference else converged_reference
                if farmed is not None:
                    reference = farmed
                else:
                    reference = build(scene, args.reference_spp, ref_bounces, args.seed, progress=inner)
            check = None
            if not args.cpu_reference:
                with tqdm(
                    total=args.reference_spp, desc="check on a crop (CPU)", unit="spp", leave=False, file=sys.stderr
                ) as inner:
                    check = check_reference(scene, reference, args.reference_spp, ref_bounces, args.seed, inner)
            window = None if check is None else check["window"]
            rows = measure(scene, settings, reference, args.frames, args.seed, progress=bar, window=window)
        if check is not None:
            converged += "; " + validate(check, rows, reference)
        title = f"{Path(args.scene).name}, {args.width}x{args.height}"
        write_csv(out / "report.csv", rows)
        write_markdown(out / "report.md", rows, title, converged, gl)
        plot(out / "error_vs_time.png", rows, title)
        print(f"wrote {out / 'report.csv'}, {out / 'report.md'}, {out / 'error_vs_time.png'}")
    except (UserError, GLEnvironmentError, ReferenceCheckError, FarmError) as e:
        return report(e)
    return 0


if __name__ == "__main__":
    sys.exit(main())
