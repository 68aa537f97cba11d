"""``gear-hil bench``: offline plant steps per second (a benchmark, never a test)."""

from __future__ import annotations

import os
from pathlib import Path
import platform
import re
import signal
import subprocess
import sys
import tempfile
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


def pingpong(n: int = 3000, executor: str = 'events') -> tuple[float, float, float]:
    """Round trips/s, p50 and p99 (us) of a bare two-process rclpy ping-pong."""
    from gear_hil.run import isolated_env

    env = isolated_env(None)
    cmd = [sys.executable, '-m', 'gear_hil.pingpong']
    pong = subprocess.Popen(cmd + ['pong', '0', executor], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        out = subprocess.run(cmd + ['ping', str(n), executor], env=env, capture_output=True,
                             text=True, timeout=120).stdout.split()
    finally:
        pong.send_signal(signal.SIGINT)
        try:
            pong.wait(10)
        except subprocess.TimeoutExpired:
            pong.kill()
            pong.wait()
    rate, p50, p99 = (float(v) for v in out)
    return rate, p50, p99


def _fifo_loop(seconds: float, rate_hz: float, priority: int, queue) -> None:
    from gear_hil.deadlines import Deadlines
    from gear_hil.node_util import realtime_priority
    from gear_hil.telemetry import TimingTelemetry

    refused = realtime_priority(priority)
    dt = 1.0 / rate_hz
    tel = TimingTelemetry(dt)
    deadlines = Deadlines(dt, time.perf_counter() + dt)
    last = None
    for _ in range(int(round(seconds * rate_hz))):
        wait = deadlines.wait_s(time.perf_counter())
        if wait > 0.0:
            time.sleep(wait)
        now = time.perf_counter()
        deadlines.advance(now)
        if last is not None:
            tel.add_period(now - last)
        last = now
    tel.overrun_steps = deadlines.overrun_steps
    queue.put({**tel.summary(), 'refused': refused or ''})


def fifo_baseline(seconds: float, rate_hz: float = 500.0, priority: int = 50) -> dict:
    """Late steps of a bare loop on the plant's deadlines and priority, without ROS.

    What this machine's scheduler alone allows: the floor under the real-time run.
    """
    import multiprocessing
    from queue import Empty

    ctx = multiprocessing.get_context('spawn')
    queue = ctx.Queue()
    proc = ctx.Process(target=_fifo_loop, args=(seconds, rate_hz, priority, queue))
    proc.start()
    try:
        return queue.get(timeout=seconds + 60.0)
    except Empty:
        nan = float('nan')
        return {'steps': 0.0, 'late_steps': nan, 'late_fraction': nan,
                'refused': f'the baseline process ended with code {proc.exitcode}'}
    finally:
        proc.join(10.0)
        if proc.is_alive():
            proc.kill()
            proc.join()


def dds_run(duration_s: float, realtime: bool, rate_hz: float = 1000.0) -> dict:
    """One ``gear-hil run`` (six processes); lockstep speed or real-time telemetry."""
    from gear_hil.recording import read_run
    from gear_hil.run import run_distributed

    cfg = from_mapping(SimConfig, {'dt_s': 1.0 / rate_hz, 'duration_s': duration_s,
                                   'settle_s': 0.0})
    with tempfile.TemporaryDirectory() as d:
        out = Path(d) / 'bench.mcap'
        outcome = run_distributed(cfg, out, realtime=realtime)
        log = (outcome.log_dir / 'plant_node.log').read_text()
        result = {'ok': outcome.ok, 'steps': cfg.n_steps}
        m = re.search(r'finished (\d+) steps in ([\d.]+) s \((\d+) steps/s; round trip p50 '
                      r'(\d+) us, p99 (\d+) us\)', log)
        if m:
            result.update(wall_s=float(m[2]), steps_per_s=float(m[3]), rt_p50_us=float(m[4]),
                          rt_p99_us=float(m[5]))
        if realtime:
            for msg in reversed(read_run(out).decode('/diagnostics')):
                plant = [s for s in msg.status if s.name == 'plant_node']
                if plant:
                    result.update({kv.key: float(kv.value) for kv in plant[0].values
                                   if kv.key not in ('step', 'steps_total')})
                    break
    return result


def run_dds_bench(lockstep_s: float = 10.0, realtime_s: float = 60.0) -> Iterator[str]:
    """Yield markdown lines: lockstep speed, real-time lateness, ping-pong baseline."""
    events = pingpong(3000, 'events')
    single = pingpong(3000, 'single')
    lock = dds_run(lockstep_s, realtime=False)
    yield ''
    yield f'Distributed (six processes, this machine, {os.cpu_count()} cores):'
    yield ''
    yield '| measurement | value |'
    yield '| --- | ---: |'
    yield (f'| lockstep, {lock["steps"]} steps, all six processes | '
           f'{lock.get("steps_per_s", float("nan")):,.0f} steps/s'
           f'{"" if lock["ok"] else " (run FAILED: see its logs)"} |')
    yield (f'| lockstep round trip (strut sample out -> all three commands in), p50 / p99 | '
           f'{lock.get("rt_p50_us", float("nan")):,.0f} / '
           f'{lock.get("rt_p99_us", float("nan")):,.0f} us |')
    yield (f'| bare rclpy ping-pong, EventsExecutor (as the nodes) | '
           f'{events[0]:,.0f} round trips/s '
           f'(p50 {events[1]:.0f} us, p99 {events[2]:.0f} us) |')
    yield (f'| bare rclpy ping-pong, SingleThreadedExecutor | {single[0]:,.0f} round trips/s '
           f'(p50 {single[1]:.0f} us, p99 {single[2]:.0f} us) |')
    if 'steps_per_s' in lock:
        yield (f'| lockstep / ping-pong (EventsExecutor) | '
               f'{lock["steps_per_s"] / events[0]:.2f} |')
    if realtime_s > 0:
        base = fifo_baseline(realtime_s)
        rt = dds_run(realtime_s, realtime=True, rate_hz=500.0)
        yield (f'| real time 500 Hz, {realtime_s:g} s: late steps (> 1.5 periods) | '
               f'{rt.get("late_steps", float("nan")):.0f} of {rt["steps"]:.0f} '
               f'({100 * rt.get("late_fraction", float("nan")):.2f} %)'
               f'{"" if rt["ok"] else " (run FAILED: see its logs)"} |')
        yield (f'| bare SCHED_FIFO sleep loop, same deadlines, no ROS, {realtime_s:g} s: '
               f'late steps | {base["late_steps"]:.0f} of {base["steps"]:.0f} '
               f'({100 * base["late_fraction"]:.2f} %)'
               f'{" (FIFO refused: " + base["refused"] + ")" if base["refused"] else ""} |')
        yield (f'| real time 500 Hz: missed steps / period jitter p99 / command age p99 | '
               f'{rt.get("missed_steps", float("nan")):.0f} / '
               f'{1e6 * rt.get("jitter_p99_s", float("nan")):.0f} us / '
               f'{rt.get("command_age_p99_steps", float("nan")):.0f} steps |')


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
        rate = _rate(mode, n, batch)
        yield f'| batch of {batch} seeds ({n} steps each) | {mode} | {rate:,.0f} |'
