"""Frame timing with GL timer queries (GL_TIME_ELAPSED) next to wall-clock time."""

from __future__ import annotations

import ctypes
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from OpenGL import GL


@dataclass(frozen=True)
class Timing:
    gpu_ms: np.ndarray  # one entry per timed frame
    wall_ms: np.ndarray

    @property
    def median_ms(self) -> float:
        return float(np.median(self.gpu_ms))


def time_frames(draw: Callable[[], None], frames: int = 20, warmup: int = 3) -> Timing:
    """Run `draw` warmup + frames times; each timed frame is bracketed by a GL_TIME_ELAPSED query."""
    query = int(GL.glGenQueries(1)[0])
    gpu, wall = [], []
    try:
        for i in range(warmup + frames):
            t0 = time.perf_counter()
            GL.glBeginQuery(GL.GL_TIME_ELAPSED, query)
            draw()
            GL.glFinish()  # llvmpipe rasterises at flush time: without this the query sees almost nothing
            GL.glEndQuery(GL.GL_TIME_ELAPSED)
            ns = ctypes.c_uint64(0)  # PyOpenGL cannot size a uint64 output itself
            GL.glGetQueryObjectui64v(query, GL.GL_QUERY_RESULT, ctypes.byref(ns))  # waits for the frame
            if i >= warmup:
                gpu.append(ns.value / 1e6)
                wall.append((time.perf_counter() - t0) * 1e3)
    finally:
        GL.glDeleteQueries(1, [query])
    return Timing(np.array(gpu), np.array(wall))


def time_interleaved(draws: list[Callable[[], None]], frames: int = 20, warmup: int = 3) -> list[np.ndarray]:
    """Wall ms of each of `draws` (+ glFinish), taken in turn frame by frame, so that a slow phase of
    the machine hits every candidate alike (an interleaved A/B; docs/performance.md)."""
    wall: list[list[float]] = [[] for _ in draws]
    for i in range(warmup + frames):
        for k, draw in enumerate(draws):
            t0 = time.perf_counter()
            draw()
            GL.glFinish()
            if i >= warmup:
                wall[k].append((time.perf_counter() - t0) * 1e3)
    return [np.array(w) for w in wall]


def paired_ratio(times: np.ndarray, base: np.ndarray) -> tuple[float, float, float]:
    """(median, first quartile, third quartile) of times[i] / base[i], frame by frame: the frames of two
    interleaved series were taken in turn, so a slow phase of the machine that hits both cancels in each
    ratio, where it would not in the ratio of the two medians."""
    times, base = np.asarray(times, float), np.asarray(base, float)
    if times.shape != base.shape or times.size == 0:
        raise ValueError(f"paired_ratio: two series of the same nonzero length, not {times.shape} and {base.shape}")
    q25, q50, q75 = np.quantile(times / base, [0.25, 0.5, 0.75])
    return float(q50), float(q25), float(q75)
