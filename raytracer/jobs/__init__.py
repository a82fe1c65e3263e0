"""Jobs without an engine: plans of frames, sample batches and sweeps as plain frozen data, a
runner that renders them on the local Renderer with atomic, skip-if-done outputs, the merge of
sample batches, and shards of a plan for array schedulers (docs/distributed.md).

    jobs = plan_batches("scene.toml", spp=1024, batch=128, out="big.npy")
    run_jobs(shard(jobs, 0, 1))                      # or raytracer.farm.run(jobs) on Ray
    merge_batches([j.output for j in jobs], "big.npy")
"""

from .job import Job, scene_hash
from .merge import Batch, Merged, merge_arrays, merge_batches, read_batch, variance_path
from .plans import Turntable, batch_folder, parse_param, parse_shard, plan_batches, plan_frames, plan_sweep, shard
from .runner import JobResult, JobRunner, clean_stale, is_done, run_job, run_jobs, stale_temp_files

__all__ = [
    "Batch",
    "Job",
    "JobResult",
    "JobRunner",
    "Merged",
    "Turntable",
    "batch_folder",
    "clean_stale",
    "is_done",
    "merge_arrays",
    "merge_batches",
    "parse_param",
    "parse_shard",
    "plan_batches",
    "plan_frames",
    "plan_sweep",
    "read_batch",
    "run_job",
    "run_jobs",
    "scene_hash",
    "shard",
    "stale_temp_files",
    "variance_path",
]
