"""`python -m raytracer.farm video|turntable|batches|sweep ...`: plan, run on Ray (or a --shard of the
plan serially, with no engine), finish (the video, the merged image), print a summary.

    python -m raytracer.farm video flight.jsonl --out frames/ --video flight.mp4 --spp 16 --address auto
    python -m raytracer.farm batches scene.toml --spp 16384 --batch 256 --out big.exr
    python -m raytracer.farm sweep scene.toml --param sphere[0].ior=1.0:2.0:11 --out sweep/
    python -m raytracer.farm turntable scene.toml --frames 96 --out frames/ --shard 0/4

Without --address a local Ray cluster is started with ray.init(); --shard I/N runs every N-th job
here, in order, with no Ray at all (SLURM arrays, Kubernetes indexed jobs).  Bad input is one line
on stderr and exit 2.
"""

from __future__ import annotations

import argparse
import os
import sys
import time as clock
from pathlib import Path

import numpy as np

from .. import jobs as J
from ..core.flags import OneLineParser, int_in
from ..core.image_io import srgb_decode
from ..core.rules import MAX_PIXELS, MAX_SEED, MAX_SPP
from ..errors import RaytracerError, ShaderCompileError, UserError, one_line, report


def _fps(text: str) -> float:
    from ..app.video import parse_fps  # the range --replay --video accepts (nan, 0 or -1 would reach ffmpeg)

    return parse_fps(text)


def build_parser() -> argparse.ArgumentParser:
    p = OneLineParser(
        prog="python -m raytracer.farm", description="Render plans of jobs on a Ray cluster, or one shard."
    )
    sub = p.add_subparsers(dest="command", required=True, parser_class=OneLineParser)
    common = OneLineParser(add_help=False)
    common.add_argument("--address", help="Ray cluster: auto (ray start --head ran), ray://HOST:PORT; absent: local")
    common.add_argument("--shard", metavar="I/N", help="run every N-th job from I here, serially, without Ray")
    common.add_argument("--gpus-per-worker", type=float, default=1.0, help="GPUs per Ray actor (default 1)")
    common.add_argument("--workers", type=int_in(1, 4096), help="Ray actors (default: one per GPU, else per CPU)")
    common.add_argument("--seed", type=int_in(0, MAX_SEED), default=0, help="Monte Carlo seed (default 0)")
    common.add_argument("--spp", type=int_in(1, MAX_SPP), default=1, help="samples per pixel (default 1)")
    common.add_argument("--width", type=int_in(1, MAX_PIXELS), help="image width (default: the scene's)")
    common.add_argument("--height", type=int_in(1, MAX_PIXELS), help="image height (default: the scene's)")
    common.add_argument("--no-progress", action="store_true", help="no progress bar")
    frames = OneLineParser(add_help=False)
    frames.add_argument("--out", required=True, metavar="DIR", help="folder of frame-NNNNNN images")
    frames.add_argument("--suffix", default=".png", help="frame format: .png (default), .npy, .pfm")
    frames.add_argument("--video", metavar="FILE.mp4", help="also encode the frames, in order, into an MP4")
    frames.add_argument("--fps", type=_fps, default=30.0, help="with --video: frames per second (default 30)")

    v = sub.add_parser("video", parents=[common, frames], help="the frames of a recorded flight (--record FILE)")
    v.add_argument("recording", help="a --record FILE (JSON lines)")
    v.add_argument("--scene", help="scene file (default: the one the recording names)")
    v.add_argument("--every", type=int_in(1, 10**9), default=1, help="every N-th drawn frame (default 1)")
    t = sub.add_parser("turntable", parents=[common, frames], help="frames on a circle around the scene")
    t.add_argument("scene")
    t.add_argument("--frames", type=int_in(1, 10**6), default=96, help="frames (default 96)")
    t.add_argument("--time", type=float, default=0.0, help="light time in seconds (default 0)")
    b = sub.add_parser("batches", parents=[common], help="one image in sample batches, merged")
    b.add_argument("scene")
    b.add_argument("--batch", type=int_in(1, MAX_SPP), required=True, help="samples per batch")
    b.add_argument("--out", required=True, metavar="FILE", help="the merged image (.npy, .pfm, .png, .exr)")
    s = sub.add_parser("sweep", parents=[common], help="one image per point of a grid of scene values")
    s.add_argument("scene")
    s.add_argument("--param", action="append", required=True, metavar="KEY=A:B:N", help="KEY=START:STOP:COUNT or V1,V2")
    s.add_argument("--out", required=True, metavar="DIR", help="folder of sweep-NNNN images")
    s.add_argument("--suffix", default=".png", help="image format: .png (default), .npy, .pfm")
    return p


def plan(args: argparse.Namespace) -> list[J.Job]:
    size = {"width": args.width, "height": args.height}
    if args.command == "video":
        return J.plan_frames(args.recording, args.out, scene=args.scene, spp=args.spp, seed=args.seed,
                             every=args.every, suffix=args.suffix, **size)  # fmt: skip
    if args.command == "turntable":
        return J.plan_frames(J.Turntable(args.frames), args.out, scene=args.scene, spp=args.spp, seed=args.seed,
                             time=args.time, suffix=args.suffix, **size)  # fmt: skip
    if args.command == "batches":
        return J.plan_batches(args.scene, spp=args.spp, batch=args.batch, out=args.out, seed=args.seed, **size)
    grid = dict(J.parse_param(text) for text in args.param)
    if len(grid) != len(args.param):
        raise UserError("--param: a key is given twice")
    return J.plan_sweep(args.scene, grid, out=args.out, spp=args.spp, seed=args.seed, suffix=args.suffix, **size)


def _check_outputs(args: argparse.Namespace) -> None:
    """Output paths checked before anything renders."""
    from ..core.image_io import check_output_path

    if args.command == "batches":
        check_output_path(args.out, "--out")  # core.image_io's formats: the merge writes through write_image
        check_output_folder(J.batch_folder(args.out), "--out")
    else:
        check_output_folder(args.out, "--out")
    if getattr(args, "video", None):
        from ..app.video import check_video_path

        check_video_path(args.video)


def check_output_folder(path: str | os.PathLike[str], flag: str) -> None:
    """A folder of outputs that exists or can be made, before anything renders (a file in its place
    or in its path, or a read-only ancestor, would fail after the first render)."""
    p = Path(path)
    shown = one_line(str(p))
    try:
        if p.exists() and not p.is_dir():
            raise UserError(f"{shown}: {flag}: is a file, not a folder")
        ancestor = p
        while not ancestor.exists():
            ancestor = ancestor.parent
        if not ancestor.is_dir():
            raise UserError(f"{shown}: {flag}: '{one_line(str(ancestor))}' is a file, not a folder")
        if not os.access(ancestor, os.W_OK | os.X_OK):
            raise UserError(f"{shown}: {flag}: folder '{one_line(str(ancestor))}' is not writable")
    except OSError as e:
        raise UserError(f"{shown}: {flag}: cannot use this path: {e.strerror or e}") from None


def run_serial(plan_jobs: list[J.Job], progress: bool):
    """A shard, here, in order: the same Summary as the farm's, with no engine."""
    from . import Summary, _bar

    summary = Summary(jobs=len(plan_jobs), workers=1)
    t0 = clock.perf_counter()
    J.clean_stale(plan_jobs)
    bar = _bar(len(plan_jobs)) if progress else None  # None without tqdm (not in the base install)
    with J.JobRunner() as runner:
        for i, job in enumerate(plan_jobs):
            result = runner.run(job)
            summary.rendered += result.rendered
            if i == 0:
                summary.startup_seconds = clock.perf_counter() - t0  # the context and the first compile
                t0 = clock.perf_counter()
            if bar is not None:
                bar.update(1)
    if bar is not None:
        bar.close()
    summary.seconds = clock.perf_counter() - t0
    return summary


def _frame(path: str) -> np.ndarray:
    """A finished frame as linear float32 (H, W, 3), in any format plan_frames writes (core.image_io's)."""
    from PIL import Image

    from ..jobs.merge import read_image

    suffix = Path(path).suffix.lower()
    if suffix == ".png":
        return srgb_decode(np.asarray(Image.open(path).convert("RGB")))
    if suffix == ".exr":  # read_image takes the merge's batches only (.npy, .pfm)
        from ..core.hdr_io import HdrError, read_exr

        try:
            return read_exr(path)
        except (HdrError, OSError) as e:
            raise UserError(f"{one_line(path)}: cannot read the frame: {one_line(str(e), 200)}") from None
    return read_image(path)


def finish(args: argparse.Namespace, plan_jobs: list[J.Job]) -> str | None:
    """The video or the merged image, once every job of the plan is done; a line saying what happened."""
    if args.command != "batches" and not getattr(args, "video", None):
        return None  # nothing to make: no output needs looking at
    missing = [j for j in plan_jobs if not J.is_done(j, check_bytes=False)]  # each shard looks: no full reads
    if args.command == "batches":
        if missing:
            return f"{len(plan_jobs) - len(missing)} of {len(plan_jobs)} batches done: merged when all are"
        J.merge_batches([j.output for j in plan_jobs], args.out)
        return f"merged {len(plan_jobs)} batches ({args.spp} samples) into {args.out} and {J.variance_path(args.out)}"
    if getattr(args, "video", None):
        if missing:
            return f"{len(plan_jobs) - len(missing)} of {len(plan_jobs)} frames done: the video is made when all are"
        from ..app.video import VideoWriter

        first = _frame(plan_jobs[0].output)  # decoded once: its size opens the writer, then it is written
        size = (first.shape[1], first.shape[0])
        writer = VideoWriter(Path(args.video), size, args.fps, len(plan_jobs), progress=not args.no_progress)
        try:
            writer.write(first)
            del first  # one decoded frame held at a time
            for job in plan_jobs[1:]:
                writer.write(_frame(job.output))
            writer.finish()
        finally:
            writer.abort()
        return f"video {args.video}: {len(plan_jobs)} frames at {args.fps:g} fps"
    return None


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        shard = J.parse_shard(args.shard) if args.shard else None
        _check_outputs(args)
        plan_jobs = plan(args)
        mine = J.shard(plan_jobs, *shard) if shard else plan_jobs
        progress = not args.no_progress
        if shard is not None:
            summary = run_serial(mine, progress)
        else:
            from . import run

            summary = run(mine, address=args.address, gpus_per_worker=args.gpus_per_worker, workers=args.workers,
                          progress=progress)  # fmt: skip
        where = f"shard {shard[0]}/{shard[1]}: " if shard else ""
        print(where + summary.line())
        line = finish(args, plan_jobs)
        if line:
            print(line)
    except ShaderCompileError as e:
        print(f"error: {e}", file=sys.stderr)
        return e.exit_code
    except RaytracerError as e:
        return report(e)
    except KeyboardInterrupt:
        return 130
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
