# Copyright 2026 gear_hil maintainers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""``gear-hil bench``: offline plant steps per second (a benchmark, never a test)."""

from __future__ import annotations

import argparse
import math
import os
from pathlib import Path
import platform
import re
import sys
import tempfile
import time
from typing import Iterator

from gear_hil.base.errors import CommandLineError
from gear_hil.base.gears import GEARS
from gear_hil.base.params import from_mapping
from gear_hil.cli.api import add_controller_options, analyse, law_from_args
from gear_hil.sim.simulate import SimConfig, simulate

HELP = 'measure plant steps per second'


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``gear-hil bench`` to ``parser``."""
    parser.add_argument('--steps', type=int, default=200_000, help='steps per measurement')
    parser.add_argument('--batch', type=int, default=1000, help='seeds in the batched run')
    parser.add_argument('--offline-only', action='store_true',
                        help='skip the DDS measurements')
    parser.add_argument('--lockstep-seconds', type=float, default=10.0,
                        help='simulated seconds of the lockstep run (default 10)')
    parser.add_argument('--realtime-seconds', type=float, default=60.0,
                        help='length of the 500 Hz real-time run, s (0 skips it; default 60)')
    parser.add_argument('--analysis', metavar='FILE.mcap',
                        help='instead: time loading and analysing this recording')
    parser.add_argument('--pairs', type=int, default=3,
                        help='with --controller: real-time runs of the PID and of the law, '
                        'alternated, this many each (default 3); with --imu or --fastdds: '
                        'lockstep runs of each')
    parser.add_argument('--imu', action='store_true',
                        help='instead: what the airframe IMU costs in lockstep: '
                        'compensated-skyhook with and without it, --pairs runs of '
                        '--lockstep-seconds each, alternated')
    parser.add_argument('--fastdds', action='store_true',
                        help="instead: what the run's Fast DDS writer times buy in lockstep: "
                        "Fast DDS's defaults, then each setting added, --pairs rounds of "
                        '--lockstep-seconds runs, alternated')
    add_controller_options(parser)


def main(args: argparse.Namespace) -> int:
    """Measure offline plant steps per second."""
    if args.analysis:
        return analysis_bench(args.analysis)
    if args.imu and args.fastdds:
        raise CommandLineError('--imu and --fastdds are two benches: give one')
    if args.imu:
        return imu_bench(args)
    if args.fastdds:
        return fastdds_bench(args)
    if args.controller is not None:
        return law_bench(args)
    for flag, value in (('--steps', args.steps), ('--batch', args.batch)):
        if value < 1:
            raise CommandLineError(f'{flag}: must be >= 1, got {value}')

    for line in run_bench(args.steps, args.batch):
        print(line, flush=True)
    if not args.offline_only:
        for line in run_dds_bench(args.lockstep_seconds, args.realtime_seconds):
            print(line, flush=True)
    return 0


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
    from gear_hil.stack import processes
    from gear_hil.stack.fastdds import fastdds_env, isolated_env

    cmd = [sys.executable, '-m', 'gear_hil.nodes.pingpong']
    with tempfile.TemporaryDirectory(prefix='gear_hil_pingpong_') as tmp:
        env = fastdds_env(isolated_env(None), Path(tmp))  # the run's Fast DDS profile
        log = Path(tmp) / 'ping.log'
        pong = processes.start('pong', cmd + ['pong', '0', executor], None, env)
        ping = None
        try:
            ping = processes.start('ping', cmd + ['ping', str(n), executor], log, env)
            code = ping.wait(120.0)
        finally:
            if ping is not None:
                ping.stop(10.0)
            pong.stop(10.0)
        out = log.read_text().split()
    if code != 0 or len(out) != 3:
        raise RuntimeError(f'ping-pong failed (exit {code}): {" ".join(out)[-200:]}')
    rate, p50, p99 = (float(v) for v in out)
    return rate, p50, p99


def wakeup_round_trip_us(cpus: tuple[int, int], n: int = 20_000) -> float:
    """Mean round trip (us) of one byte between two processes over pipes, each on a CPU.

    What waking a process on another CPU costs on this machine, without DDS or Python
    callbacks in the way; ``(c, c)`` gives the same CPU, for comparison.
    """
    r1, w1 = os.pipe()
    r2, w2 = os.pipe()
    pid = os.fork()
    if pid == 0:  # the echo side: ends when the parent closes its end
        try:
            os.close(w1)
            os.close(r2)
            os.sched_setaffinity(0, {cpus[1]})
            while os.read(r1, 1):
                os.write(w2, b'x')
        finally:
            os._exit(0)
    os.close(r1)
    os.close(w2)
    mine = os.sched_getaffinity(0)
    try:
        os.sched_setaffinity(0, {cpus[0]})
        start = time.perf_counter()
        for _ in range(n):
            os.write(w1, b'x')
            os.read(r2, 1)
        return (time.perf_counter() - start) / n * 1e6
    finally:
        os.sched_setaffinity(0, mine)
        os.close(w1)  # the echo side reads end-of-file and exits
        os.waitpid(pid, 0)
        os.close(r2)


def _fifo_loop(seconds: float, rate_hz: float, priority: int, latency_us: int,
               queue) -> None:
    from gear_hil.nodes.deadlines import Deadlines
    from gear_hil.nodes.runner import hold_cpu_dma_latency, realtime_priority
    from gear_hil.nodes.telemetry import TimingTelemetry

    reasons = [realtime_priority(priority)]
    if latency_us >= 0:  # as plant_node holds it (cpu_dma_latency_us); closed at exit
        reasons.append(hold_cpu_dma_latency(latency_us)[1])
    refused = '; '.join(r for r in reasons if r)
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


def fifo_baseline(seconds: float, rate_hz: float = 500.0, priority: int = 50,
                  latency_us: int = -1) -> dict:
    """Late steps of a bare loop on the plant's deadlines and priority, without ROS.

    What this machine's scheduler alone allows: the floor under the real-time run. With
    ``latency_us`` >= 0 the loop holds that PM QoS request, as plant_node can.
    """
    import multiprocessing
    from queue import Empty

    ctx = multiprocessing.get_context('spawn')
    queue = ctx.Queue()
    proc = ctx.Process(target=_fifo_loop,
                       args=(seconds, rate_hz, priority, latency_us, queue))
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


#: The node processes of a run whose CPU the bench reports (gear_hil.stack.run.MODULES).
CPU_NODES = ('plant_node', 'pid_node', 'central_controller', 'runway_node', 'recorder_node')


class ChildCpu:
    """CPU seconds (user + system) of this process's node children, sampled from /proc.

    A thread lists this process's descendants once a second and reads the ``stat`` of each
    every ``period_s``: a child's last reading before it ends is its total, short by at
    most its CPU use in one period (a bench error of a few microseconds per step over a
    long run). Each round of readings is kept with its wall time, so that :meth:`window`
    gives the CPU spent between two instants (the steady part of a run, start-up and
    shutdown left out); with ``threads`` also per kind of thread (:func:`thread_kind`).
    """

    def __init__(self, period_s: float = 0.1, threads: bool = False):
        import threading

        self.period_s, self.cpu_s, self._stop = period_s, {}, threading.Event()
        self.threads = threads
        self.series: list[tuple[float, dict]] = []  # (time.time(), {pid or (pid, kind): s})
        self._names: dict[int, str | None] = {}  # pid -> node name (None: no node), once exec'd
        self._own = _cmdline(os.getpid())  # a child's command line until it execs
        self._thread = threading.Thread(target=self._sample, daemon=True)
        self._tick = os.sysconf('SC_CLK_TCK')

    def __enter__(self) -> 'ChildCpu':
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        self._thread.join()

    def _sample(self) -> None:
        known: dict[int, str] = {}
        listed = -math.inf
        while not self._stop.wait(self.period_s):
            if time.monotonic() - listed >= 1.0:
                known.update(_descendants(os.getpid()))
                listed = time.monotonic()
            now, reading = time.time(), {}
            for pid, cmdline in list(known.items()):
                if pid not in self._names:  # listed between fork and exec: read it again
                    cmdline = known[pid] = _cmdline(pid) or cmdline
                    if cmdline != self._own:  # exec'd: a node or not, for good
                        self._names[pid] = node_of(cmdline)
                seconds = _cpu_s(pid, self._tick)
                if seconds is None:
                    del known[pid]  # ended: its last reading stays
                    continue
                self.cpu_s[pid] = (cmdline, seconds)
                reading[pid] = seconds
                if self.threads:
                    for kind, spent in _threads_cpu_s(pid, self._tick).items():
                        reading[(pid, kind)] = spent
            self.series.append((now, reading))

    def by_node(self) -> dict[str, float]:
        """CPU seconds per node (of :data:`CPU_NODES`; the pid_nodes' mean, as 'pid_node')."""
        out: dict[str, list[float]] = {}
        for pid, (_, seconds) in self.cpu_s.items():
            if (name := self._names.get(pid)) is not None:
                out.setdefault(name, []).append(seconds)
        return {name: sum(v) / len(v) for name, v in out.items()}

    def window(self, t0: float, t1: float) -> tuple[float, float, dict] | None:
        """Return (ta, tb, CPU seconds per node) between the first and last reading in [t0, t1].

        The keys are node names (the pid_nodes' mean, as 'pid_node') and, with ``threads``,
        (node name, thread kind) pairs; None if fewer than two readings fall inside.
        """
        inside = [(t, r) for t, r in self.series if t0 <= t <= t1]
        if len(inside) < 2:
            return None
        (ta, first), (tb, last) = inside[0], inside[-1]
        out: dict = {}
        for key, end in last.items():
            pid = key if isinstance(key, int) else key[0]
            if key in first and (name := self._names.get(pid)) is not None:
                label = name if isinstance(key, int) else (name, key[1])
                out.setdefault(label, []).append(end - first[key])
        return ta, tb, {label: sum(v) / len(v) for label, v in out.items()}


def node_of(cmdline: str) -> str | None:
    """Return which of :data:`CPU_NODES` a command line runs, or None."""
    from gear_hil.stack.run import MODULES

    return next((name for name in CPU_NODES if f'-m {MODULES[name]} ' in cmdline + ' '), None)


def _cmdline(pid: int) -> str | None:
    try:
        with open(f'/proc/{pid}/cmdline', 'rb') as fh:
            return fh.read().replace(b'\0', b' ').decode(errors='replace')
    except OSError:
        return None


def thread_kind(comm: str) -> str:
    """Return a thread's kind from its name: ``dds.ev.12`` -> ``dds.ev``, ``python``."""
    return re.sub(r'\.\d+$', '', comm)


def _threads_cpu_s(pid: int, tick: int) -> dict[str, float]:
    """CPU seconds of process ``pid``'s threads, summed by :func:`thread_kind`."""
    out: dict[str, float] = {}
    try:
        tids = os.listdir(f'/proc/{pid}/task')
    except OSError:
        return out
    for tid in tids:
        if (got := _stat_cpu_s(f'/proc/{pid}/task/{tid}/stat', tick)) is not None:
            kind = thread_kind(got[0])
            out[kind] = out.get(kind, 0.0) + got[1]
    return out


def _stat_cpu_s(path: str, tick: int) -> tuple[str, float] | None:
    """Return (comm, utime + stime in s) of a ``/proc/.../stat`` file, or None if gone."""
    try:
        with open(path) as fh:
            stat = fh.read()
    except OSError:
        return None
    comm, fields = stat[stat.index('(') + 1:stat.rindex(')')], stat[stat.rindex(')') + 2:].split()
    return comm, (int(fields[11]) + int(fields[12])) / tick  # utime + stime


def _cpu_s(pid: int, tick: int) -> float | None:
    got = _stat_cpu_s(f'/proc/{pid}/stat', tick)
    return None if got is None else got[1]


def _descendants(root: int) -> dict[int, str]:
    """{pid: command line} of every live descendant of ``root``."""
    parent, cmd = {}, {}
    for entry in os.listdir('/proc'):
        if not entry.isdigit():
            continue
        try:
            with open(f'/proc/{entry}/stat') as fh:
                stat = fh.read()
        except OSError:
            continue
        if (cmdline := _cmdline(int(entry))) is None:
            continue
        cmd[int(entry)] = cmdline
        parent[int(entry)] = int(stat[stat.rindex(')') + 2:].split()[1])
    out = {}
    for pid in cmd:
        p = parent.get(pid)
        while p is not None and p != root:
            p = parent.get(p)
        if p == root:
            out[pid] = cmd[pid]
    return out


#: The steady part of a run's stepping, as fractions of its wall time: CPU per step is
#: measured between these (start-up, discovery, the first steps and the shutdown left out).
STEADY = (0.2, 0.8)


def dds_run(duration_s: float, realtime: bool, rate_hz: float = 1000.0,
            cpu_layout: str = 'none', cpu_dma_latency_us: int = -1, law=None,
            threads: bool = False) -> dict:
    """One ``gear-hil run`` (six processes); lockstep speed or real-time telemetry.

    The placement defaults are ``gear-hil run``'s; ``'none', -1`` runs without any.
    ``cpu_s`` holds each node's CPU seconds over the whole run (:class:`ChildCpu`), and
    ``cpu_per_step_s`` its CPU seconds per step in the steady part (:data:`STEADY` of the
    plant's stepping, which ends at the time of its "finished" log line), with ``threads``
    also per (node, thread kind). ``law``: the controllers' law (a gear_control.laws.LawSetup;
    None: the PID).
    """
    from gear_hil.bag.reader import read_run
    from gear_hil.base.status import PLANT_TASK, task_of
    from gear_hil.stack.run import run_distributed

    cfg = from_mapping(SimConfig, {'dt_s': 1.0 / rate_hz, 'duration_s': duration_s,
                                   'settle_s': 0.0})
    with tempfile.TemporaryDirectory() as d:
        out = Path(d) / 'bench.mcap'
        with ChildCpu(threads=threads) as cpu:
            outcome = run_distributed(cfg, out, realtime=realtime, cpu_layout=cpu_layout,
                                      cpu_dma_latency_us=cpu_dma_latency_us, law=law)
        log = (outcome.log_dir / 'plant_node.log').read_text()
        result = {'ok': outcome.ok, 'steps': cfg.n_steps, 'cpu_s': cpu.by_node()}
        finish = plant_finish(log)
        result.update({k: v for k, v in finish.items() if k != 'end_s'})
        if 'end_s' in finish and finish['wall_s'] > 0:
            end, wall = finish['end_s'], finish['wall_s']
            steady = cpu.window(end - (1.0 - STEADY[0]) * wall, end - (1.0 - STEADY[1]) * wall)
            if steady is not None:
                ta, tb, spent = steady
                steps = steps_between(log, ta, tb)
                if steps is None:  # too few progress lines: the stepping's mean rate
                    steps = (tb - ta) * finish['steps_done'] / wall
                result['cpu_per_step_s'] = {k: v / steps for k, v in spent.items()}
        if realtime:
            for msg in reversed(read_run(out).decode('/diagnostics')):
                plant = [s for s in msg.status if task_of(s.name) == PLANT_TASK]
                if plant:
                    result.update({kv.key: float(kv.value) for kv in plant[0].values
                                   if kv.key not in ('step', 'steps_total')})
                    break
    return result


def plant_finish(log: str) -> dict:
    """Read the plant's last log line (gear_hil.nodes.telemetry.finish_message) from its log.

    Returns ``end_s`` (the line's wall time, s since the epoch), ``steps_done``, ``wall_s``,
    and in lockstep ``steps_per_s``, ``rt_p50_us`` and ``rt_p99_us``; empty without the line.
    """
    m = re.search(r'\[(\d+\.\d+)\] \[[^]]*\]: finished (\d+) steps in ([\d.]+) s '
                  r'\((?:(\d+) steps/s; round trip p50 (\d+) us, p99 (\d+) us|real time)\)', log)
    if not m:
        return {}
    out = {'end_s': float(m[1]), 'steps_done': int(m[2]), 'wall_s': float(m[3])}
    if m[4] is not None:
        out.update(steps_per_s=float(m[4]), rt_p50_us=float(m[5]), rt_p99_us=float(m[6]))
    return out


def steps_between(log: str, ta: float, tb: float) -> float | None:
    """Return the steps the plant took between wall times ``ta`` and ``tb`` (its log).

    The plant logs ``progress k/n`` about once a simulated second; the step at ``ta`` and
    at ``tb`` is interpolated between those lines. None unless both lie between two of them.
    """
    import numpy as np

    marks = [(float(m[1]), int(m[2])) for m in re.finditer(
        r'\[(\d+\.\d+)\] \[[^]]*\]: progress (\d+)/\d+', log)]
    if len(marks) < 2 or not marks[0][0] <= ta < tb <= marks[-1][0]:
        return None
    t, k = np.array(marks).T
    return float(np.interp(tb, t, k) - np.interp(ta, t, k))


def all_processes(per_node: dict | None) -> float:
    """Sum a node -> value-per-process mapping over the run's processes (three pid_nodes).

    NaN when there is nothing to sum (no steady window was measured).
    """
    if not per_node:
        return math.nan
    return sum(v * (len(GEARS) if name == 'pid_node' else 1)
               for name, v in per_node.items() if isinstance(name, str))


def run_dds_bench(lockstep_s: float = 10.0, realtime_s: float = 60.0) -> Iterator[str]:
    """Yield markdown lines: lockstep speed and CPU, real-time lateness, ping-pong floors.

    The runs are ``gear-hil run``'s defaults; lockstep and real time are measured once more
    with idle CPUs held to 0 us (``--cpu-dma-latency-us 0``), and lockstep with the
    ``split`` CPU layout too. CPU per step is per process, over the steady part of the
    lockstep run's stepping (:data:`STEADY`). Real time runs at 500 Hz and at 1 kHz, each
    beside the bare SCHED_FIFO loop on the same deadlines.
    """
    from gear_hil.nodes.runner import hold_cpu_dma_latency

    nan = float('nan')
    cpus = sorted(os.sched_getaffinity(0))
    wake = {}
    if len(cpus) >= 2:
        wake['one CPU'] = wakeup_round_trip_us((cpus[0], cpus[0]))
        wake['two CPUs'] = wakeup_round_trip_us((cpus[0], cpus[1]))
    events = pingpong(3000, 'events')
    single = pingpong(3000, 'single')
    raw = pingpong(3000, 'raw')
    fd, refused = hold_cpu_dma_latency(0)  # as plant_node can (cpu_dma_latency_us)
    try:
        if len(cpus) >= 2:
            wake['two CPUs, idle CPUs held to 0 us'] = wakeup_round_trip_us((cpus[0], cpus[1]))
        events_held = pingpong(3000, 'events')
    finally:
        if fd is not None:
            os.close(fd)
    lock = dds_run(lockstep_s, realtime=False)
    variants = [(dds_run(lockstep_s, realtime=False, cpu_dma_latency_us=0),
                 '--cpu-dma-latency-us 0'),
                (dds_run(lockstep_s, realtime=False, cpu_layout='split'), '--cpu-layout split')]
    yield ''
    yield f'Distributed (six processes, this machine, {os.cpu_count()} cores):'
    yield ''
    yield '| measurement | value |'
    yield '| --- | ---: |'
    for run, how in ((lock, 'as gear-hil run starts them'), *variants):
        yield (f'| lockstep, {run["steps"]} steps, all six processes, {how} | '
               f'{run.get("steps_per_s", nan):,.0f} steps/s'
               f'{"" if run["ok"] else " (run FAILED: see its logs)"} |')
    yield (f'| lockstep round trip (strut sample out -> all three commands in), p50 / p99 | '
           f'{lock.get("rt_p50_us", nan):,.0f} / {lock.get("rt_p99_us", nan):,.0f} us |')
    per_step = lock.get('cpu_per_step_s', {})
    for name in CPU_NODES:
        if name in per_step:
            yield (f'| lockstep CPU per step, {name}{" (each)" if name == "pid_node" else ""}'
                   f' | {1e3 * per_step[name]:.3f} ms |')
    yield (f'| lockstep CPU per step, all six processes | '
           f'{1e3 * all_processes(per_step):.3f} ms |')
    yield (f'| bare rclpy ping-pong, EventsExecutor, raw CDR (as the nodes) | '
           f'{raw[0]:,.0f} round trips/s (p50 {raw[1]:.0f} us, p99 {raw[2]:.0f} us) |')
    yield (f'| bare rclpy ping-pong, EventsExecutor, message objects | '
           f'{events[0]:,.0f} round trips/s '
           f'(p50 {events[1]:.0f} us, p99 {events[2]:.0f} us) |')
    yield (f'| bare rclpy ping-pong, SingleThreadedExecutor | {single[0]:,.0f} round trips/s '
           f'(p50 {single[1]:.0f} us, p99 {single[2]:.0f} us) |')
    yield (f'| bare rclpy ping-pong, EventsExecutor, idle CPUs held to 0 us | '
           f'{events_held[0]:,.0f} round trips/s (p50 {events_held[1]:.0f} us, '
           f'p99 {events_held[2]:.0f} us){" (refused: " + refused + ")" if refused else ""} |')
    for where, us in wake.items():
        yield f'| pipe round trip between two processes, {where} | {us:.1f} us |'
    if 'steps_per_s' in lock:
        yield (f'| lockstep / ping-pong (EventsExecutor, raw CDR) | '
               f'{lock["steps_per_s"] / raw[0]:.2f} |')
    if realtime_s <= 0:
        return
    floor = fifo_baseline(realtime_s, latency_us=0)
    floor_bare = fifo_baseline(realtime_s)
    floor_1k = fifo_baseline(realtime_s, rate_hz=1000.0)
    rt = dds_run(realtime_s, realtime=True, rate_hz=500.0)
    rt_held = dds_run(realtime_s, realtime=True, rate_hz=500.0, cpu_dma_latency_us=0)
    rt_1k = dds_run(realtime_s, realtime=True, rate_hz=1000.0)
    for run, how in ((rt, '500 Hz, as gear-hil run starts them'),
                     (rt_held, '500 Hz, --cpu-dma-latency-us 0'),
                     (rt_1k, '1 kHz, as gear-hil run starts them')):
        yield (f'| real time {how}, {realtime_s:g} s: late steps (> 1.5 periods) | '
               f'{run.get("late_steps", nan):.0f} of {run["steps"]:.0f} '
               f'({100 * run.get("late_fraction", nan):.2f} %)'
               f'{"" if run["ok"] else " (run FAILED: see its logs)"} |')
    for base, how in ((floor, '500 Hz, idle CPUs held to 0 us'),
                      (floor_bare, '500 Hz, no PM QoS request'),
                      (floor_1k, '1 kHz, no PM QoS request')):
        yield (f'| bare SCHED_FIFO sleep loop, same deadlines, no ROS, {how}, {realtime_s:g} s: '
               f'late steps | {base["late_steps"]:.0f} of {base["steps"]:.0f} '
               f'({100 * base["late_fraction"]:.2f} %)'
               f'{" (refused: " + base["refused"] + ")" if base["refused"] else ""} |')
    for run, how in ((rt, '500 Hz'), (rt_1k, '1 kHz')):
        spent = run.get('cpu_per_step_s')
        yield (f'| real time {how}, CPU per step, all six processes (steady part) | '
               f'{1e3 * all_processes(spent):.3f} ms |')
    yield (f'| real time 500 Hz: missed steps / period jitter p99 / command age p99 | '
           f'{rt.get("missed_steps", nan):.0f} / {1e6 * rt.get("jitter_p99_s", nan):.0f} us / '
           f'{rt.get("command_age_p99_steps", nan):.0f} steps |')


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


def _library_rate(path: str, n: int) -> tuple[int, float]:
    """Messages/s of the mcap library framing and mcap_ros2 decoding the first ``n`` messages.

    mcap's StreamReader (framing, decompression, CRCs) and one mcap_ros2 decoder per
    channel: the per-message path this project's readers used before ``gear_hil.bag.columnar``.
    """
    from mcap.records import Channel, Message, Schema
    from mcap.stream_reader import StreamReader
    from mcap_ros2.decoder import DecoderFactory

    schemas, decoders, count = {}, {}, 0
    with open(path, 'rb') as f:
        start = time.perf_counter()
        for record in StreamReader(f, validate_crcs=True).records:
            if isinstance(record, Schema):
                schemas[record.id] = record
            elif isinstance(record, Channel):
                decoders[record.id] = DecoderFactory().decoder_for(
                    record.message_encoding, schemas[record.schema_id])
            elif isinstance(record, Message):
                decoders[record.channel_id](record.data)
                count += 1
                if count >= n:
                    break
        return count, count / (time.perf_counter() - start)


def bench_lines(path: str, repeats: int = 3, library_messages: int = 200_000
                ) -> Iterator[str]:
    """Yield markdown lines: analysis throughput on one recording (a benchmark, not a test).

    Per repeat: decoding every message of every topic (messages/s), loading the table's
    signals, and the table (statistics and ISO 2631-1); then, once, the mcap library
    reading and decoding the first ``library_messages`` messages, for comparison.
    """
    from gear_hil.analysis.signals import analyze, load, RESPONSES
    from gear_hil.bag.columnar import read_columns

    size = os.path.getsize(path)
    yield (f'gear-hil bench --analysis {path}: {size / 1e6:,.0f} MB; python '
           f'{platform.python_version()}, {os.cpu_count()} cores; {repeats} repeats in one '
           'process (the first also faults in fresh memory)')
    yield ''
    every, table_load, table_calc, messages, duration = [], [], [], 0, 0.0
    for _ in range(repeats):
        start = time.perf_counter()
        cols = read_columns(path, log_times=False)
        every.append(time.perf_counter() - start)
        messages = sum(cols.counts.values())
        del cols
        start = time.perf_counter()
        loaded = load(path, signals=RESPONSES.values())
        mid = time.perf_counter()
        analyze(loaded)
        table_load.append(mid - start)
        table_calc.append(time.perf_counter() - mid)
        sig = loaded.signals.get('bounce_accel')
        duration = (sig.stamp_ns[-1] - sig.stamp_ns[0]) * 1e-9 if sig is not None and len(
            sig) else 0.0
        del loaded

    def each(values):
        return ', '.join(f'{v:.2f}' for v in values) + ' s'

    yield '| measurement | each repeat | best |'
    yield '| --- | ---: | ---: |'
    yield (f'| decode all {messages:,} messages, every topic | {each(every)} | '
           f'{messages / min(every):,.0f} msg/s |')
    totals = [a + b for a, b in zip(table_load, table_calc)]
    for label, values in ((f"load the table's signals ({duration:,.0f} s of run)", table_load),
                          ('statistics table and ISO 2631-1', table_calc),
                          ('load + table', totals)):
        yield f'| {label} | {each(values)} | {min(values):.2f} s |'
    if library_messages > 0:
        count, rate = _library_rate(path, library_messages)
        yield (f'| mcap library (StreamReader, mcap_ros2 decoder), first {count:,} messages '
               f'| | {rate:,.0f} msg/s |')


def analysis_bench(path: str) -> int:
    """Print :func:`bench_lines` (for ``gear-hil bench --analysis``)."""
    if not Path(path).is_file():
        raise CommandLineError(f'--analysis: {path} is not a file (give an .mcap recording)')
    analyse(path, None, False)  # not MCAP, corrupt or no contract topic: one line, exit 2
    for line in bench_lines(path):
        print(line, flush=True)
    return 0


def _check_pairs(pairs: int, flag: str, seconds: float, bench: str) -> None:
    """Refuse fewer than one pair, or runs of no length, of a paired bench (one line)."""
    if pairs < 1:
        raise CommandLineError(f'--pairs: must be >= 1, got {pairs}')
    if not seconds > 0:
        raise CommandLineError(f'{flag}: must be > 0 with {bench}')


def law_bench(args: argparse.Namespace) -> int:
    """Real time at 500 Hz, the PID against ``--controller``: runs alternated, one table."""
    _check_pairs(args.pairs, '--realtime-seconds', args.realtime_seconds, '--controller')
    rate = 500.0
    config = from_mapping(SimConfig, {'mode': 'active', 'dt_s': 1.0 / rate,
                                      'duration_s': args.realtime_seconds, 'settle_s': 0.0})
    config, law = law_from_args(args, config)
    name = 'pid' if law is None else law.name
    for line in law_bench_lines(args.pairs, args.realtime_seconds, law, name):
        print(line, flush=True)
    return 0


def imu_bench(args: argparse.Namespace) -> int:
    """Lockstep steps/s and CPU per step with and without the airframe IMU, alternated."""
    _check_pairs(args.pairs, '--lockstep-seconds', args.lockstep_seconds, '--imu')
    if args.controller is not None:
        raise CommandLineError('--imu compares compensated-skyhook with and without the IMU; '
                               'it takes no --controller')
    for line in imu_bench_lines(args.pairs, args.lockstep_seconds):
        print(line, flush=True)
    return 0


def fastdds_bench(args: argparse.Namespace) -> int:
    """Lockstep steps/s and CPU per step under each Fast DDS writer profile, alternated."""
    _check_pairs(args.pairs, '--lockstep-seconds', args.lockstep_seconds, '--fastdds')
    if args.controller is not None:
        raise CommandLineError('--fastdds compares Fast DDS profiles on the PID stack; it '
                               'takes no --controller')
    if os.environ.get('FASTRTPS_DEFAULT_PROFILES_FILE'):
        raise CommandLineError('--fastdds compares the profiles gear-hil run writes, and '
                               'FASTRTPS_DEFAULT_PROFILES_FILE (set) would replace them: '
                               'unset it')
    for line in fastdds_bench_lines(args.pairs, args.lockstep_seconds):
        print(line, flush=True)
    return 0


def fastdds_variants() -> dict[str, tuple[tuple[str, float], ...]]:
    """Return the writer times compared: none (Fast DDS's), then the run's added one by one."""
    from gear_hil.stack.fastdds import WRITER_TIMES

    out, times = {"Fast DDS's writer times": ()}, ()
    for tag, seconds in WRITER_TIMES:  # cumulative: each adds one to those before
        times = times + ((tag, seconds),)
        out[f'+ {tag} {1e3 * seconds:g} ms'] = times
    return out


def fastdds_bench_lines(pairs: int, seconds: float) -> Iterator[str]:
    """Yield the markdown table of lockstep runs under each writer profile, alternated.

    Every variant is the run's profile (the lease) with some of its writer times
    (:func:`fastdds_variants`), given to the children as ``FASTRTPS_DEFAULT_PROFILES_FILE``.
    Per run: steps/s, CPU per step of all six processes and of their Fast DDS event threads
    (``dds.ev``), over the steady part of the run (:data:`STEADY`).
    """
    from gear_hil.stack.fastdds import profile_xml

    nan = float('nan')
    variants = fastdds_variants()
    yield (f'Lockstep at dt 1 ms, {seconds:g} s PID runs as gear-hil run starts them, under '
           f'each Fast DDS writer profile in turn ({pairs} rounds, {os.cpu_count()} cores): '
           'steps/s; CPU per step of all six processes, and of their event threads (dds.ev)')
    yield ''
    yield f'| round | {" | ".join(variants)} |'
    yield f'| --- |{" ---: |" * len(variants)}'
    rates: dict[str, list[float]] = {name: [] for name in variants}
    cpus: dict[str, list[float]] = {name: [] for name in variants}
    with tempfile.TemporaryDirectory(prefix='gear_hil_fastdds_') as tmp:
        paths = {}
        for j, (name, times) in enumerate(variants.items()):
            paths[name] = Path(tmp) / f'variant{j}.xml'
            paths[name].write_text(profile_xml(writer_times=times))
        for i in range(pairs):
            cells = []
            for name, path in paths.items():
                before = os.environ.get('FASTRTPS_DEFAULT_PROFILES_FILE')
                os.environ['FASTRTPS_DEFAULT_PROFILES_FILE'] = str(path)
                try:
                    run = dds_run(seconds, realtime=False, threads=True)
                finally:
                    if before is None:
                        del os.environ['FASTRTPS_DEFAULT_PROFILES_FILE']
                    else:
                        os.environ['FASTRTPS_DEFAULT_PROFILES_FILE'] = before
                spent = run.get('cpu_per_step_s') or {}
                events = {k[0]: v for k, v in spent.items()
                          if isinstance(k, tuple) and k[1] == 'dds.ev'}
                rate, cpu = run.get('steps_per_s', nan), all_processes(spent)
                rates[name].append(rate)
                cpus[name].append(cpu)
                cells.append(f'{rate:,.0f} steps/s, {1e3 * cpu:.2f} ms '
                             f'(dds.ev {1e6 * all_processes(events):.0f} us)'
                             f'{"" if run["ok"] else " (run FAILED: see its logs)"}')
            yield f'| {i + 1} | {" | ".join(cells)} |'
    means = [f'{sum(rates[n]) / pairs:,.0f} steps/s, {1e3 * sum(cpus[n]) / pairs:.2f} ms'
             for n in variants]
    yield f'| mean | {" | ".join(means)} |'


def imu_bench_lines(pairs: int, seconds: float) -> Iterator[str]:
    """Yield the markdown table of paired lockstep runs without, then with, the IMU.

    The same law both times, compensated-skyhook: without its skyhook term it needs no IMU
    (no IMU topic: the plant publishes three messages fewer per step, the controllers pair
    nothing); with its defaults it needs it. CPU per step is all six processes', over the
    steady part of each run (:data:`STEADY`).
    """
    from gear_control.laws import LawSetup, load_law

    nan = float('nan')
    spec = load_law('compensated-skyhook')
    forms = {'without the IMU': LawSetup(spec, spec.params(
        {'all_gears': {'skyhook_damping_n_s_per_m': 0.0}})),
        'with the IMU': LawSetup(spec, spec.params())}
    yield (f'Lockstep at dt 1 ms, {seconds:g} s runs as gear-hil run starts them, '
           f'compensated-skyhook without and with the airframe IMU alternated ({pairs} '
           f'pairs, {os.cpu_count()} cores): steps/s, and CPU per step of all six processes')
    yield ''
    yield f'| pair | {" | ".join(forms)} |'
    yield '| --- | ---: | ---: |'
    rates: dict[str, list[float]] = {name: [] for name in forms}
    for i in range(pairs):
        cells = []
        for name, law in forms.items():
            run = dds_run(seconds, realtime=False, law=law)
            rate = run.get('steps_per_s', nan)
            rates[name].append(rate)
            cpu = all_processes(run.get('cpu_per_step_s'))
            cells.append(f'{rate:,.0f} steps/s, {1e3 * cpu:.2f} ms'
                         f'{"" if run["ok"] else " (run FAILED: see its logs)"}')
        yield f'| {i + 1} | {" | ".join(cells)} |'
    means = {name: sum(v) / pairs for name, v in rates.items()}
    yield f'| mean | {" | ".join(f"{m:,.0f} steps/s" for m in means.values())} |'
    without, with_imu = means.values()
    yield ''
    yield f'The IMU costs {100 * (1 - with_imu / without):.1f} % of the lockstep rate here.'


def law_bench_lines(pairs: int, seconds: float, law, name: str) -> Iterator[str]:
    """Yield the markdown table of paired real-time runs: the PID, then the law, each pair."""
    nan = float('nan')
    yield (f'Real time at 500 Hz, {seconds:g} s runs as gear-hil run starts them, the PID and '
           f'{name} alternated ({pairs} pairs, {os.cpu_count()} cores): late steps '
           '(> 1.5 periods)')
    yield ''
    yield f'| pair | pid | {name} |'
    yield '| --- | ---: | ---: |'
    late = {'pid': [], name: []}
    for i in range(pairs):
        cells = []
        for who, setup in (('pid', None), (name, law)):
            run = dds_run(seconds, realtime=True, rate_hz=500.0, law=setup)
            fraction = run.get('late_fraction', nan)
            late[who].append(fraction)
            cells.append(f'{run.get("late_steps", nan):.0f} of {run["steps"]:.0f} '
                         f'({100 * fraction:.2f} %)'
                         f'{"" if run["ok"] else " (run FAILED: see its logs)"}')
        yield f'| {i + 1} | {cells[0]} | {cells[1]} |'
    yield (f'| mean | {100 * sum(late["pid"]) / pairs:.2f} % | '
           f'{100 * sum(late[name]) / pairs:.2f} % |')
