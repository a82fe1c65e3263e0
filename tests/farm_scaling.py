"""What the farm costs and gains: a turntable rendered serially (one JobRunner) and on a local Ray
cluster of W CPU workers, start-up apart from the frames (docs/performance.md, "The render farm").

    python -m tests.farm_scaling [--frames 96] [--width 600 --height 400] [--workers 2] [--rounds 1] [--json P]

Per round, serial then farm into fresh folders: serial start-up is the context and first compile
(the first job's time less a later job's), farm start-up is ray.init plus the actors' start (each
opens its context and compiles).  Images/s count the frames after start-up.  Also printed: the
bytes each job moves (the pickled Job out, the result back; the image goes to the shared disk, not
through Ray), the cost of handing out a job (the same plan run again: every job is skipped), and the
worker seconds per job beyond the serial render's, (W x farm seconds - frames x serial s/frame) / frames.
"""

from __future__ import annotations

import argparse
import json
import os
import pickle
import shutil
import tempfile
import time
from pathlib import Path

from raytracer import jobs
from raytracer.resources import DEFAULT_SCENE


def serial(plan: list[jobs.Job]) -> dict[str, float]:
    t0 = time.perf_counter()
    with jobs.JobRunner() as runner:
        first = runner.run(plan[0]).seconds
        t1 = time.perf_counter()
        for job in plan[1:]:
            runner.run(job)
        rest = time.perf_counter() - t1
    per_frame = rest / (len(plan) - 1)
    startup = first - per_frame
    return {"startup_s": startup, "seconds": time.perf_counter() - t0 - startup, "per_frame_s": per_frame}


def farm(plan: list[jobs.Job], workers: int, tmp: str) -> dict[str, float]:
    """ray.init, the plan on `workers` actors, then the same plan again (every job done: what is left
    is the cost of handing a job out and getting its result back), then shutdown."""
    import ray

    import raytracer.farm as rf

    t0 = time.perf_counter()
    ray.init(num_cpus=workers, _temp_dir=tmp, include_dashboard=False, log_to_driver=False)
    ray_start = time.perf_counter() - t0
    try:
        s = rf.run(plan, workers=workers, progress=False)
        again = rf.run(plan, workers=workers, progress=False)
    finally:
        ray.shutdown()
    return {
        "ray_init_s": ray_start,
        "actors_start_s": s.startup_seconds,
        "startup_s": ray_start + s.startup_seconds,
        "seconds": s.seconds,
        "retries": s.retries,
        "rendered": s.rendered,
        "rerun_rendered": again.rendered,
        "dispatch_s_per_job": again.seconds / len(plan),
    }


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--frames", type=int, default=96)
    ap.add_argument("--width", type=int, default=600)
    ap.add_argument("--height", type=int, default=400)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--rounds", type=int, default=1)
    ap.add_argument("--scene", default=str(DEFAULT_SCENE))
    ap.add_argument("--json")
    a = ap.parse_args()
    rounds = []
    for r in range(a.rounds):
        folder = Path(tempfile.mkdtemp(prefix="farm-scaling-"))
        try:
            size = {"width": a.width, "height": a.height}
            plan_s = jobs.plan_frames(jobs.Turntable(a.frames), folder / "s", scene=a.scene, suffix=".png", **size)
            plan_f = jobs.plan_frames(jobs.Turntable(a.frames), folder / "f", scene=a.scene, suffix=".png", **size)
            load0 = os.getloadavg()
            one = serial(plan_s)
            many = farm(plan_f, a.workers, str(folder / "ray"))
            out = {
                "round": r,
                "serial": one,
                "farm": many,
                "serial_images_per_s": a.frames / one["seconds"],
                "farm_images_per_s": a.frames / many["seconds"],
                "worker_s_per_job_beyond_serial": (a.workers * many["seconds"] - a.frames * one["per_frame_s"])
                / a.frames,
                "job_bytes": len(pickle.dumps(plan_f[0])),
                "result_bytes": len(pickle.dumps({"key": "frame-000000", "rendered": True, "seconds": 0.1, "pid": 1})),
                "image_bytes": Path(plan_f[0].output).stat().st_size,
                "loadavg_before": load0,
                "loadavg_after": os.getloadavg(),
            }
            rounds.append(out)
            print(json.dumps(out))
        finally:
            shutil.rmtree(folder, ignore_errors=True)
    if a.json:
        Path(a.json).write_text(json.dumps({"args": vars(a), "rounds": rounds}, indent=1) + "\n")


if __name__ == "__main__":
    main()
