"""``gear-hil run``: the six processes of the distributed HIL, started and stopped cleanly.

runway_node, plant_node, three pid_node (one per gear) and recorder_node run as separate OS
processes on an isolated ROS domain with discovery on localhost. Each is stopped by its own
pid (SIGINT, then SIGKILL after a grace period); none is left behind.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import json
import os
from pathlib import Path
import random
import signal
import subprocess
import sys
import tempfile
import time
from typing import Callable

import yaml

from gear_hil import __version__
from gear_hil.simulate import SimConfig
from gear_sim import GEARS

MODULES = {'runway_node': 'runway_gen.node', 'plant_node': 'gear_sim.node',
           'pid_node': 'gear_control.node', 'recorder_node': 'gear_hil.recorder_node'}
GRACE_S = 10.0
#: Processes no step waits for: the recorder only has to keep up on average, and the runway
#: runs ahead. Running them at a lower CPU priority leaves the plant -> pid -> plant round
#: trip the cores when it needs them (docs/performance.md).
OFF_CRITICAL_PATH = ('recorder_node', 'runway_node')
NICE = 10


@dataclass
class Child:
    """One started process and its log."""

    name: str
    popen: subprocess.Popen
    log_path: Path

    def stop(self, grace_s: float = GRACE_S) -> int:
        """SIGINT by pid, wait, SIGKILL if still running; return the exit code."""
        if self.popen.poll() is None:
            self.popen.send_signal(signal.SIGINT)
            try:
                self.popen.wait(grace_s)
            except subprocess.TimeoutExpired:
                self.popen.kill()
                self.popen.wait()
        return self.popen.returncode


@dataclass
class RunOutcome:
    """What happened: exit codes per process, the recording and its message counts."""

    out_path: Path
    exit_codes: dict[str, int]
    counts: dict[str, int]
    expected_steps: int
    log_dir: Path
    interrupted: bool = False
    lost: dict[str, int] = field(default_factory=dict)
    extra: dict[str, int] = field(default_factory=dict)
    plant_finished: bool = False

    @property
    def ok(self) -> bool:
        """The plant ran every step, every process exited 0, nothing lost or doubled."""
        return (self.plant_finished and not self.interrupted and not self.lost
                and not self.extra and all(c == 0 for c in self.exit_codes.values()))


def versions() -> dict[str, str]:
    """Return the versions of the packages a run depends on."""
    from importlib import metadata

    out = {'gear_hil': __version__, 'python': sys.version.split()[0]}
    for dist in ('ros-jazzy-rclpy', 'ros-rmw-fastrtps-cpp', 'numpy', 'scipy', 'mcap'):
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            out[dist] = 'not installed'
    return out


def git_commit() -> str:
    """Return the commit of the source tree, or '' outside a git checkout."""
    try:
        return subprocess.run(['git', 'rev-parse', 'HEAD'], cwd=Path(__file__).parent,
                              capture_output=True, text=True, timeout=5).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return ''


def node_parameters(config: SimConfig, realtime: bool, out_path: Path,
                    run_config: dict, plant_options: dict | None = None) -> dict:
    """Return the ROS params file of every node, built from one run configuration.

    ``plant_options``: more PlantNodeParams fields (e.g. ``controller_timeout_s``,
    ``on_controller_loss``).
    """
    from gear_hil.node_params import (PidNodeParams, PlantNodeParams, RecorderParams,
                                      RunwayNodeParams)
    from gear_hil.params import from_mapping

    common = {'dt_s': config.dt_s, 'realtime': realtime}
    params = {
        'plant_node': from_mapping(PlantNodeParams, plant_options, base=PlantNodeParams(
            plant=config.plant, duration_s=config.duration_s, recorders=1, **common)),
        'runway_node': RunwayNodeParams(runway=config.runway, duration_s=config.duration_s,
                                        wheelbase_m=config.plant.airframe.wheelbase_m,
                                        **common),
        'recorder_node': RecorderParams(output_path=str(out_path), realtime=realtime,
                                        expected_steps=0 if realtime else config.n_steps,
                                        run_config_json=json.dumps(run_config)),
    }
    for g in GEARS:
        params[f'pid_{g}'] = PidNodeParams(pid=getattr(config.controller, g),
                                           passive=config.mode == 'passive', **common)
    out = {name: {'ros__parameters': p.to_dict()} for name, p in params.items()}
    for g in GEARS:
        out[f'pid_{g}']['ros__parameters'] = {'gear': g, **out[f'pid_{g}']['ros__parameters']}
    return out


def isolated_env(domain_id: int | None) -> dict[str, str]:
    """Return the environment of the children: own domain, localhost discovery, unbuffered.

    The nodes' numpy work is a few values per step, so OpenBLAS gets one thread (unless the
    caller chose otherwise): no idle worker threads per process, none under SCHED_FIFO.
    """
    env = dict(os.environ)
    env['ROS_DOMAIN_ID'] = str(random.SystemRandom().randint(1, 101) if domain_id is None
                               else domain_id)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env['PYTHONUNBUFFERED'] = '1'
    env.setdefault('OPENBLAS_NUM_THREADS', '1')
    return env


def run_distributed(config: SimConfig, out_path: Path, *, realtime: bool = False,
                    domain_id: int | None = None, timeout_s: float | None = None,
                    progress: Callable[[int, int], None] | None = None,
                    profile=None, runway_source: dict | None = None,
                    plant_options: dict | None = None) -> RunOutcome:
    """Start the six processes, run the scenario, stop everything; never raises on a child.

    ``profile`` (a runway_gen.Profile) replaces the random runway: it is written to the
    run's folder and played by runway_node. ``runway_source`` describes the runway in the
    recording's metadata, as ``simulate --json`` does.
    """
    out_path = Path(out_path)
    run_config = {**config.to_dict(), 'n_steps': config.n_steps, 'realtime': realtime,
                  'versions': versions(), 'git_commit': git_commit()}
    if runway_source is not None:
        run_config['runway_source'] = runway_source
    log_dir = Path(tempfile.mkdtemp(prefix='gear-hil-run-'))
    params = node_parameters(config, realtime, out_path, run_config, plant_options)
    if profile is not None:
        from runway_gen import write_profile_csv

        csv = write_profile_csv(profile, log_dir / 'runway_profile.csv')
        params['runway_node']['ros__parameters']['profile_csv'] = str(csv)
    params_file = log_dir / 'params.yaml'
    params_file.write_text(yaml.safe_dump(params, sort_keys=False))
    env = isolated_env(domain_id)
    children: list[Child] = []

    def start(name: str, module: str, *extra: str) -> Child:
        log = log_dir / f'{name}.log'
        cmd = [sys.executable, '-m', module, '--ros-args', '--params-file', str(params_file),
               '-r', f'__node:={name}', *extra]
        if name in OFF_CRITICAL_PATH:
            cmd = ['nice', '-n', str(NICE), *cmd]
        with open(log, 'wb') as fh:
            p = subprocess.Popen(cmd, env=env, stdout=fh, stderr=subprocess.STDOUT,
                                 stdin=subprocess.DEVNULL, start_new_session=True)
        child = Child(name, p, log)
        children.append(child)
        return child

    interrupted = False
    plant_finished = False
    codes: dict[str, int] = {}
    limit = timeout_s if timeout_s is not None else 60.0 + 0.02 * config.n_steps
    previous = _terminate_as_interrupt()
    try:
        recorder = start('recorder_node', MODULES['recorder_node'])
        start('runway_node', MODULES['runway_node'])
        for g in GEARS:
            start(f'pid_{g}', MODULES['pid_node'])
        plant = start('plant_node', MODULES['plant_node'])
        deadline = time.monotonic() + limit
        while plant.popen.poll() is None and time.monotonic() < deadline:
            if any(c.popen.poll() not in (None, 0) for c in children):
                break
            if progress is not None:
                progress(_progress_of(plant.log_path), config.n_steps)
            time.sleep(0.1)
        plant_finished = plant.popen.poll() == 0  # ran all its steps and exited by itself
        if plant_finished and not realtime:
            try:
                recorder.popen.wait(GRACE_S)
            except subprocess.TimeoutExpired:
                pass
    except KeyboardInterrupt:
        interrupted = True
    finally:
        # No second Ctrl-C (or SIGTERM) may cut the clean-up short: block them meanwhile.
        signal.pthread_sigmask(signal.SIG_BLOCK, _STOP_SIGNALS)
        try:
            # The plant first (no new data), the recorder last (it finishes the file).
            order = sorted(children, key=lambda c: (c.name == 'recorder_node',
                                                    c.name != 'plant_node'))
            for c in order:
                try:
                    codes[c.name] = c.stop()
                except OSError:
                    codes[c.name] = c.popen.wait()
        finally:
            signal.pthread_sigmask(signal.SIG_UNBLOCK, _STOP_SIGNALS)
            _restore(previous)
    counts, lost, extra = _check_counts(out_path, config.n_steps, realtime)
    return RunOutcome(out_path, codes, counts, config.n_steps, log_dir, interrupted, lost,
                      extra, plant_finished)


_STOP_SIGNALS = {signal.SIGINT, signal.SIGTERM, signal.SIGHUP}


def _terminate_as_interrupt() -> dict:
    """Make SIGTERM and SIGHUP stop a run like Ctrl-C; return the handlers replaced."""
    def interrupt(signum, frame):
        raise KeyboardInterrupt
    previous = {}
    for sig in (signal.SIGTERM, signal.SIGHUP):
        try:
            previous[sig] = signal.signal(sig, interrupt)
        except ValueError:  # not the main thread: leave the handlers alone
            pass
    return previous


def _restore(previous: dict) -> None:
    for sig, handler in previous.items():
        signal.signal(sig, handler)


def _progress_of(log_path: Path) -> int:
    try:
        lines = log_path.read_text(errors='replace').splitlines()
    except OSError:
        return 0
    for line in reversed(lines):
        if 'progress ' in line:
            return int(line.rsplit('progress ', 1)[1].split('/')[0])
    return 0


def last_error_line(log_path: Path) -> str:
    """Return the last ERROR line of a node's log (without rclpy's prefix), or ''."""
    try:
        lines = Path(log_path).read_text(errors='replace').splitlines()
    except OSError:
        return ''
    for line in reversed(lines):
        if '[ERROR]' in line:
            return line.split(']: ', 1)[-1].strip()
    return ''


def _check_counts(out_path: Path, n_steps: int, realtime: bool):
    """Return (counts, missing per step topic, surplus per step topic) of a recording."""
    from gear_hil.errors import RecordingError
    from gear_hil.recording import read_run
    from gear_hil.topics import STEP_TOPICS

    try:
        counts = dict(read_run(out_path).counts)
    except (RecordingError, OSError):
        return {}, {t: n_steps for t in STEP_TOPICS}, {}
    got = {t: counts.get(t, 0) for t in STEP_TOPICS}
    # Real time drops nothing by design but must have run every step of the plant.
    lost = {t: n_steps - g for t, g in got.items() if g < n_steps
            and (not realtime or t == '/clock')}
    extra = {t: g - n_steps for t, g in got.items() if g > n_steps and not realtime}
    return counts, lost, extra
