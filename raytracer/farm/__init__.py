"""Run raytracer.jobs plans on a Ray cluster (`pip install 'raytracer[ray]'`; docs/distributed.md).

    import raytracer.farm, raytracer.jobs as jobs
    summary = raytracer.farm.run(jobs.plan_frames(jobs.Turntable(96), "frames/", scene="s.toml"))

One long-lived actor per GPU (or per CPU where the cluster has no GPU) holds one JobRunner: one
OpenGL context, programs compiled once, scenes cached by content hash.  Jobs are handed out with a
`ray.wait` loop, two in flight per actor.  A worker that dies (SIGKILL, OOM, a lost node) is
restarted by Ray (`max_restarts`) and the jobs it held are sent again by this loop (counted as
retries in the summary; a job retried more than `max_retries` times is an error).  Outputs are
written atomically under names the plan fixes and skipped when done, so a job that ran twice
writes one file, and temp files a killed worker left are removed at the start and at the end.
Errors come back as the project's typed errors (strings only; a GL handle never crosses a process).
Every Ray call has a timeout.
"""

from __future__ import annotations

import os
import socket
import sys
import time as clock
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from .. import errors
from ..errors import RaytracerError, UserError
from ..jobs import Job, clean_stale

__all__ = ["FarmError", "Progress", "Summary", "run"]

CONNECT_TIMEOUT_S = 10.0  # a cluster's HOST:PORT must answer a TCP connection in this time (before ray.init)
START_TIMEOUT_S = 120.0  # ray.init / connecting, and each actor's start (its context and first compile)
STALL_TIMEOUT_S = 900.0  # no job finished for this long: the cluster cannot run them (e.g. no GPU free)
IN_FLIGHT = 2  # jobs queued per actor: the next starts while the last result travels


class FarmError(RaytracerError):
    """The cluster could not run the plan: no Ray, no resources, a job that kept killing its worker."""


@dataclass
class Summary:
    """What a run did: jobs, rendered (the rest were done already), seconds of the run (after start-up),
    images a second, retries (jobs sent again after their worker died), start-up seconds, workers."""

    jobs: int = 0
    rendered: int = 0
    seconds: float = 0.0
    retries: int = 0
    startup_seconds: float = 0.0
    workers: int = 0

    @property
    def images_per_second(self) -> float:
        return self.jobs / self.seconds if self.seconds > 0 else 0.0

    def line(self) -> str:
        return (
            f"{self.jobs} jobs ({self.rendered} rendered, {self.jobs - self.rendered} already done) in "
            f"{self.seconds:.2f} s: {self.images_per_second:.2f} images/s on {self.workers} workers, "
            f"{self.retries} retries; start-up {self.startup_seconds:.2f} s"
        )


@dataclass(frozen=True)
class Progress:
    """Passed to run's `on_progress` after each finished job: the count so far and the process ids
    of the workers that hold jobs now (a test kills one of them)."""

    done: int
    total: int
    busy_pids: tuple[int, ...]


def _typed(error: dict[str, Any]) -> RaytracerError:
    """The project's typed error from a worker's (class name, message, key, problem) strings."""
    cls = getattr(errors, error.get("type", ""), None)
    if not (isinstance(cls, type) and issubclass(cls, RaytracerError)):
        cls = RaytracerError
    if cls is errors.SceneError:
        return cls(error["message"], key=error.get("key"), problem=error.get("problem"))
    return cls(error["message"])


class _Worker:
    """The actor's body (ray.remote wraps it in _actor_class): one JobRunner for its whole life."""

    def __init__(self, gl_backend: str | None, gpu: int | None) -> None:
        from ..gl.egl_device import gpu_for_this_process
        from ..jobs import JobRunner

        self.warning = None
        if gl_backend in (None, "auto", "egl-device"):
            gpu, self.warning = gpu_for_this_process(gpu)  # the EGL device of Ray's CUDA_VISIBLE_DEVICES
            if self.warning:
                print(self.warning, file=sys.stderr)
        self.runner = JobRunner(gl_backend, gpu)

    def ready(self, job: Job | None = None) -> dict[str, Any]:
        """This process; with `job`, its context opened and its scene's program compiled first (start-up)."""
        if job is not None:
            try:
                self.runner.renderer_for(job, self.runner.scene_of(job))
            except RaytracerError:
                pass  # the job itself reports it, typed
        return {"pid": os.getpid(), "warning": self.warning, "cuda": os.environ.get("CUDA_VISIBLE_DEVICES")}

    def run(self, job: Job) -> dict[str, Any]:
        """One job; a RaytracerError comes back as strings (the driver raises it typed)."""
        try:
            r = self.runner.run(job)
        except RaytracerError as e:
            err = {"type": type(e).__name__, "message": str(e)}
            if isinstance(e, errors.SceneError):
                err.update(key=e.key, problem=e.problem)
            return {"key": job.key, "error": err, "pid": os.getpid()}
        return {"key": r.key, "rendered": r.rendered, "seconds": r.seconds, "pid": r.pid}


def _ray():
    try:
        import ray
    except ImportError:
        raise UserError("raytracer.farm: needs Ray (pip install 'raytracer[ray]')") from None
    return ray


def _connect(ray, address: str | None, init: dict[str, Any], attempts: int = 2) -> bool:
    """Connect (address) or start a local cluster (None); True if this call started Ray (and shuts it
    down).  A start that times out (Ray waits 30 s for its raylet, too short on a loaded machine) is
    tried once more."""
    if ray.is_initialized():
        return False
    _check_reachable(address)
    kwargs = {"include_dashboard": False, "log_to_driver": True, **init}
    problem = ""
    for _ in range(attempts):
        try:
            ray.init(address=address, **kwargs)
            return True
        except Exception as e:  # ConnectionError, RuntimeError, and a bare Exception for a slow raylet
            problem = errors.one_line(str(e), 300)
            ray.shutdown()
    where = f"--address {address}" if address else "a local Ray"
    raise FarmError(f"raytracer.farm: cannot start or reach {where}: {problem}")


def _check_reachable(address: str | None, timeout: float = CONNECT_TIMEOUT_S) -> None:
    """A HOST:PORT (or ray://HOST:PORT) address must accept a TCP connection: ray.init has no timeout
    and retries an unreachable one for minutes, printing a warning every few seconds."""
    if not address or address in ("auto", "local"):
        return
    host, sep, port = address.removeprefix("ray://").rpartition(":")
    if not sep or not host or not port.isdigit():
        return  # not HOST:PORT: Ray's own message
    try:
        socket.create_connection((host.strip("[]"), int(port)), timeout=timeout).close()
    except (OSError, ValueError) as e:
        raise FarmError(f"raytracer.farm: --address {errors.one_line(address, 100)}: cannot connect: {e}") from None


def _worker_count(ray, gpus_per_worker: float, workers: int | None) -> tuple[int, float]:
    """(actors, GPUs each): one per GPU group if the cluster has GPUs, else one per CPU."""
    resources = ray.cluster_resources()
    gpus, cpus = resources.get("GPU", 0.0), resources.get("CPU", 0.0)
    if gpus >= gpus_per_worker > 0:
        n, each = int(gpus // gpus_per_worker), gpus_per_worker
    else:
        n, each = int(cpus), 0.0
    if workers is not None:
        n = workers
    if n < 1:
        raise FarmError(f"raytracer.farm: the cluster has no worker slot (CPU {cpus:g}, GPU {gpus:g})")
    return n, each


def run(
    jobs: Sequence[Job],
    address: str | None = None,
    gpus_per_worker: float = 1,
    *,
    workers: int | None = None,
    max_restarts: int = -1,
    max_retries: int = 3,
    gl_backend: str | None = None,
    gpu: int | None = None,
    progress: bool = True,
    on_progress: Callable[[Progress], None] | None = None,
    ray_init: dict[str, Any] | None = None,
    stall_timeout: float = STALL_TIMEOUT_S,
) -> Summary:
    """Run `jobs` on Ray: `address` "auto" (a running cluster, `ray start --head`), "ray://host:port",
    or None (a local cluster started here with ray.init(**ray_init)).  If Ray is already initialised
    it is used as it is and left running.  Returns the Summary; a job's error is raised typed."""
    jobs = list(jobs)
    if not jobs:
        return Summary()
    if not all(isinstance(j, Job) for j in jobs):
        raise UserError("raytracer.farm.run: jobs: must be raytracer.jobs.Job objects (a plan_* list)")
    if len({j.output for j in jobs}) != len(jobs):
        raise UserError("raytracer.farm.run: two jobs of the plan write the same output")
    summary = Summary(jobs=len(jobs))
    t0 = clock.perf_counter()
    clean_stale(jobs)
    ray = _ray()
    started = _connect(ray, address, dict(ray_init or {}))
    actors: list[Any] = []
    try:
        n, each = _worker_count(ray, gpus_per_worker, workers)
        actor_class = ray.remote(_Worker).options(
            num_cpus=1, num_gpus=each, max_restarts=max_restarts, max_task_retries=0
        )
        actors += [actor_class.remote(gl_backend, gpu) for _ in range(min(n, len(jobs)))]
        infos = _get(ray, [a.ready.remote(jobs[0]) for a in actors])  # jobs[0]: each compiles its program
        pids = {a: info["pid"] for a, info in zip(actors, infos, strict=True)}
        summary.workers = len(actors)
        summary.startup_seconds = clock.perf_counter() - t0
        t1 = clock.perf_counter()
        _loop(ray, actors, pids, jobs, summary, max_retries, progress, on_progress, stall_timeout)
        summary.seconds = clock.perf_counter() - t1
    finally:
        for a in actors:  # also after a job's error: no actor outlives the run
            try:
                ray.kill(a, no_restart=True)
            except Exception:
                pass
        if started:
            ray.shutdown()
        # a worker killed mid-write (SIGKILL, or killed above after a job's error or Ctrl-C) left its temp file
        clean_stale(jobs)
    return summary


def _get(ray, refs, timeout: float = START_TIMEOUT_S):
    try:
        return ray.get(refs, timeout=timeout)
    except ray.exceptions.GetTimeoutError:
        raise FarmError(f"raytracer.farm: the workers did not start in {timeout:g} s (resources free?)") from None
    except ray.exceptions.RayError as e:
        raise FarmError(f"raytracer.farm: a worker failed to start: {errors.one_line(str(e), 400)}") from None


class _Pool:
    """The actors, each healthy (takes jobs) or recovering (Ray restarts it; probed with ready() until
    it answers): a restarting actor fails every call sent to it meanwhile, so none is."""

    def __init__(self, ray, actors, pids) -> None:
        self.ray, self.pids = ray, pids
        self.healthy = list(actors)
        self.load = {a: 0 for a in actors}
        self.probes: dict[Any, tuple[Any, float]] = {}  # ready() ref -> (actor, when recovery began)

    def lost(self, actor) -> None:
        if actor in self.healthy:
            self.healthy.remove(actor)
            self.probes[actor.ready.remote()] = (actor, clock.perf_counter())

    def probed(self, ref) -> None:
        """A probe answered: the actor is back (a new process), or still restarting (probe again)."""
        actor, since = self.probes.pop(ref)
        try:
            self.pids[actor] = self.ray.get(ref, timeout=60.0)["pid"]
            self.healthy.append(actor)
        except self.ray.exceptions.RayError:
            if clock.perf_counter() - since > START_TIMEOUT_S:
                return  # gone for good: the others carry on
            clock.sleep(0.2)
            self.probes[actor.ready.remote()] = (actor, since)


def _loop(ray, actors, pids, jobs, summary, max_retries, progress, on_progress, stall_timeout) -> None:
    """Hand out jobs, IN_FLIGHT per healthy actor; a job whose worker died goes back to the queue's front."""
    queue = deque(jobs)
    tries = {j.key: 0 for j in jobs}
    pending: dict[Any, tuple[Job, Any]] = {}
    pool = _Pool(ray, actors, pids)
    done = 0
    bar = _bar(len(jobs)) if progress else None
    last = clock.perf_counter()
    try:
        while queue or pending:
            if not pool.healthy and not pool.probes:
                raise FarmError("raytracer.farm: every worker died and none came back")
            for a in pool.healthy:
                while queue and pool.load[a] < IN_FLIGHT:
                    job = queue.popleft()
                    pending[a.run.remote(job)] = (job, a)
                    pool.load[a] += 1
            ready, _ = ray.wait([*pending, *pool.probes], num_returns=1, timeout=10.0)
            if not ready:
                if clock.perf_counter() - last > stall_timeout:
                    raise FarmError(f"raytracer.farm: no job finished in {stall_timeout:g} s")
                continue
            ref = ready[0]
            if ref in pool.probes:
                pool.probed(ref)
                continue
            job, actor = pending.pop(ref)
            pool.load[actor] -= 1
            try:
                result = ray.get(ref, timeout=60.0)
            except ray.exceptions.RayActorError:  # the worker died with the job: Ray restarts it
                pool.lost(actor)
                tries[job.key] += 1
                summary.retries += 1
                if tries[job.key] > max_retries:
                    raise FarmError(f"job {job.key}: its worker died {tries[job.key]} times") from None
                queue.appendleft(job)
                continue
            except ray.exceptions.RayTaskError as e:
                raise FarmError(f"job {job.key}: {errors.one_line(str(e), 400)}") from None
            except ray.exceptions.RayError as e:  # a lost object, a full object store: one line, no traceback
                raise FarmError(f"job {job.key}: {type(e).__name__}: {errors.one_line(str(e), 400)}") from None
            if "error" in result:
                raise _typed(result["error"])
            done += 1
            last = clock.perf_counter()
            summary.rendered += bool(result["rendered"])
            if bar is not None:
                bar.update(1)
            if on_progress is not None:
                busy = tuple(sorted({pids.get(a, -1) for _, a in pending.values()}))
                on_progress(Progress(done, len(jobs), busy))
    finally:
        if bar is not None:
            bar.close()
        for ref in pending:
            ray.cancel(ref, force=False)


def _bar(total: int):
    try:
        from tqdm import tqdm
    except ImportError:
        return None
    return tqdm(total=total, unit="img", file=sys.stderr, dynamic_ncols=True)
