"""The error-against-time report's converged reference on a Ray cluster (`python -m raytracer.report --farm`)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from ..errors import UserError


def add_farm_arguments(p: argparse.ArgumentParser) -> None:
    """The report's --farm and --address flags."""
    p.add_argument(
        "--farm",
        action="store_true",
        help="render the converged reference as sample batches on Ray (raytracer.farm; docs/distributed.md)",
    )
    p.add_argument("--address", help="with --farm: the Ray cluster (auto, ray://HOST:PORT; default: a local one)")


def check_farm_arguments(args: argparse.Namespace) -> None:
    """--farm and --address together with the report's other flags, before any output folder is made."""
    if args.farm and args.cpu_reference:
        raise UserError("--farm: renders the shader's converged reference; not with --cpu-reference")
    if args.address and not args.farm:
        raise UserError("--address: needs --farm")


def farm_converged_reference(
    scene_file: str,
    width: int,
    height: int,
    spp: int,
    max_bounces: int,
    seed: int,
    out: Path,
    address: str | None,
    chunk: int,
) -> np.ndarray:
    """The converged image as converged_reference makes it (float64 shader, unpruned, jittered), but
    as sample batches of `chunk` on a Ray cluster (raytracer.farm; docs/distributed.md), merged in
    float64.  One seed with sample offsets instead of a seed per chunk; the batches stay in
    out/converged.npy.batches, so a rerun renders only the missing ones."""
    from ..farm import run
    from ..jobs import merge_arrays, plan_batches, read_batch

    batch = min(chunk, spp) if spp > 2 else spp
    plan = plan_batches(
        scene_file, spp=spp, batch=batch, out=out / "converged.npy", seed=seed, width=width,
        height=height, edits=(("render.max_bounces", max_bounces),), double=True, prune=False,
    )  # fmt: skip
    print(run(plan, address=address).line(), file=sys.stderr)
    return merge_arrays([read_batch(j.output) for j in plan]).mean
