"""``gear-hil bench``: offline plant steps per second (a benchmark, never a test)."""

from __future__ import annotations

import os
import platform
import time
from typing import Iterator

from gear_hil.params import from_mapping
from gear_hil.simulate import SimConfig, simulate


def _rate(mode: str, steps: int, batch: int | None) -> float:
    dt = 0.001
    cfg = from_mapping(SimConfig, {'mode': mode, 'dt_s': dt, 'duration_s': steps * dt,
                                   'settle_s': 0.0})
    start = time.perf_counter()
    simulate(cfg, batch=batch)
    elapsed = time.perf_counter() - start
    return steps * (batch or 1) / elapsed


def run_bench(steps: int = 200_000, batch: int = 1000) -> Iterator[str]:
    """Yield the lines of a markdown table of plant steps per second."""
    yield (f'gear-hil bench: {steps} steps per run, dt 1 ms, grade D at 18 m/s; '
           f'python {platform.python_version()}, {os.cpu_count()} cores, '
           f'OPENBLAS_NUM_THREADS={os.environ.get("OPENBLAS_NUM_THREADS", "unset")}')
    yield ''
    yield '| run | mode | plant steps/s |'
    yield '| --- | --- | ---: |'
    for mode in ('passive', 'active'):
        yield f'| single run | {mode} | {_rate(mode, steps, None):,.0f} |'
    for mode in ('passive', 'active'):
        n = max(steps // batch, 1000)
        yield f'| batch of {batch} seeds ({n} steps each) | {mode} | {_rate(mode, n, batch):,.0f} |'
