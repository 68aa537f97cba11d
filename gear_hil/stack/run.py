"""``gear-hil run``: the six processes of the distributed HIL, started and stopped cleanly.

runway_node, plant_node, three pid_node (one per gear) and recorder_node run as separate OS
processes on an isolated ROS domain with discovery on localhost. Each is stopped by its own
pid (SIGINT, then SIGKILL after a grace period); none is left behind.

With a fault scenario (gear_hil.stack.faults.Scenario, ``gear-hil run --scenario``) it also starts
fault_node for the topic faults, remaps the faulted publishers to it, and applies the node
faults itself: at a simulation time it SIGKILLs a process by pid (kill) or starts the same
command again (restart). Simulation time comes from gear_hil.nodes.supervisor, a child
process that reads /clock on the run's domain and publishes the supervisor's own statuses
(``gear-hil run``) on /diagnostics, so every kill and restart is in the recording.
docs/faults.md, "Process faults and recovery", has the rules.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import json
import math
import os
from pathlib import Path
import random
import signal
import subprocess
import sys
import tempfile
import threading
import time
from typing import Callable

import yaml

from gear_hil import __version__
from gear_hil.base.cpus import LOOP_NODES, layout
from gear_hil.sim.simulate import SimConfig
from gear_hil.contract.topics import ERROR as ERROR_LEVEL, WARN as WARN_LEVEL
from gear_hil.base.gears import GEARS

MODULES = {'runway_node': 'runway_gen.node', 'plant_node': 'gear_sim.node',
           'pid_node': 'gear_control.node', 'recorder_node': 'gear_hil.nodes.recorder',
           'fault_node': 'gear_hil.nodes.fault', 'supervisor': 'gear_hil.nodes.supervisor'}
GRACE_S = 10.0
#: How long the supervisor node may take to be matched by the recorder before the plant
#: starts anyway (wall seconds).
SUPERVISOR_MATCH_S = 10.0
#: A restarted recorder's first status is sent this long after its start (wall seconds),
#: so that it is matched by then; its file's metadata has the restart in any case.
RECORDER_ANNOUNCE_S = 2.0
#: Processes no step waits for: the recorder only has to keep up on average, and the runway
#: runs ahead. Running them at a lower CPU priority leaves the plant -> pid -> plant round
#: trip the cores when it needs them (docs/performance.md).
OFF_CRITICAL_PATH = ('recorder_node', 'runway_node')
NICE = 10
#: Real time, the plant killed for good: wall seconds the others run on, reporting the loss.
PLANT_LOSS_GRACE_S = 2.0
#: A restarted plant starts this far past the newest /clock the supervisor saw, which lags
#: the plant by up to its 5 ms period plus the run loop's 10 ms: no step is published twice.
PLANT_RESTART_MARGIN_S = 0.05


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


@dataclass(frozen=True)
class ProcessEvent:
    """Something that happened to one process during a run.

    ``kind``: ``killed`` (SIGKILL by the scenario), ``restarted`` (started again by the
    scenario), ``skipped`` (a kill of a process that was not running) or ``exited`` (it
    ended by itself with a non-zero code, or was killed from outside: ``code`` < 0 is the
    signal). ``t_s`` is the simulation time (None before the first /clock).
    """

    name: str
    kind: str
    t_s: float | None
    code: int | None = None
    detail: str = ''

    @property
    def expected(self) -> bool:
        """Whether the scenario asked for it."""
        return self.kind in ('killed', 'restarted', 'skipped')

    def text(self) -> str:
        """Return the event as a phrase, e.g. ``killed (SIGKILL) at t = 4.000 s``."""
        at = '' if self.t_s is None else f' at t = {self.t_s:.3f} s'
        if self.kind == 'killed':
            return f'was killed (SIGKILL){at} by the scenario'
        if self.kind == 'restarted':
            return f'restarted{at}'
        if self.kind == 'skipped':
            return f'was not running{at}: nothing to kill'
        how = (f'was killed by signal {signal.Signals(-self.code).name}' if self.code < 0
               else f'exited with code {self.code}')
        return how + at + (f': {self.detail}' if self.detail else '')


class SimTime:
    """Simulation time as the supervisor knows it.

    The newest /clock, or, while the time master (the plant) is down, the last one plus the
    wall time since it went down.
    """

    def __init__(self):
        self.t_s: float | None = None
        self._lost: tuple[float, float] | None = None  # (t_s, wall) when the plant went down
        self._resume_s: float | None = None  # the restarted plant's first step time

    def on_clock(self, t_s: float) -> None:
        """Take a /clock reading.

        While the plant is down, readings still in flight from it are ignored (they may be
        newer than the last one seen); the first reading of the restarted plant, at or after
        its start time, ends the outage.
        """
        if self._lost is not None:
            if self._resume_s is None or t_s < self._resume_s - 1e-9:
                return
            self._lost = self._resume_s = None
        self.t_s = t_s if self.t_s is None else max(self.t_s, t_s)

    def master_lost(self, wall_s: float) -> None:
        """Note that the plant went down at wall time ``wall_s``."""
        if self._lost is None and self.t_s is not None:
            self._lost = (self.t_s, wall_s)
            self._resume_s = None

    def master_restarted(self, start_s: float) -> None:
        """Note that a plant was started again, its first step at ``start_s``."""
        if self._lost is not None:
            self._resume_s = start_s

    def now(self, wall_s: float) -> float | None:
        """Return the simulation time at wall time ``wall_s``."""
        lost = self._lost  # read once: the supervisor's reader thread may clear it
        if lost is None:
            return self.t_s
        t_s, since = lost
        return t_s + max(0.0, wall_s - since)


def recording_segment_path(out_path: Path, segment: int) -> Path:
    """Return the file of a restarted recorder: ``run.mcap`` -> ``run-2.mcap``, ``run-3``...

    A taken name moves on to the next free one (``run-2-1.mcap``...): nothing is overwritten.
    """
    path = out_path.with_name(f'{out_path.stem}-{segment}{out_path.suffix}')
    n = 1
    while path.exists():
        path = out_path.with_name(f'{out_path.stem}-{segment}-{n}{out_path.suffix}')
        n += 1
    return path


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
    events: list[ProcessEvent] = field(default_factory=list)
    recordings: list[Path] = field(default_factory=list)
    timed_out: bool = False

    @property
    def ok(self) -> bool:
        """The plant ran every step, every process exited 0, nothing lost, doubled or killed."""
        return (self.plant_finished and not self.interrupted and not self.lost
                and not self.extra and not self.events
                and all(c == 0 for c in self.exit_codes.values()))

    def failures(self) -> list[str]:
        """Return one line per process that failed, saying how (and where its log is)."""
        names = list(dict.fromkeys([e.name for e in self.events]
                                   + [n for n, c in self.exit_codes.items() if c != 0]))
        lines = []
        for name in names:
            parts = [e.text() for e in self.events if e.name == name]
            code = self.exit_codes.get(name, 0)
            last = next((e for e in reversed(self.events) if e.name == name), None)
            if code != 0 and (last is None or last.kind == 'restarted'):
                detail = last_error_line(self.log_dir / f'{name}.log') if last is None else ''
                parts.append(ProcessEvent(name, 'exited', None, code, detail).text())
            lines.append(f'gear-hil run: {name} ' + '; '.join(parts)
                         + f' (log: {self.log_dir / (name + ".log")})')
        return lines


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
                    run_config: dict, plant_options: dict | None = None,
                    cpus: dict[str, str] | None = None) -> dict:
    """Return the ROS params file of every node, built from one run configuration.

    ``plant_options``: more PlantNodeParams fields (e.g. ``controller_timeout_s``,
    ``on_controller_loss``, ``cpu_dma_latency_us``). ``cpus``: a layout of
    :func:`gear_hil.base.cpus.layout` (each node's ``cpu_affinity``); None or ``{}`` pins nothing.
    """
    from gear_hil.contract.node_params import (PidNodeParams, PlantNodeParams, RecorderParams,
                                      RunwayNodeParams)
    from gear_hil.base.params import from_mapping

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
    if cpus:
        params = {name: p.replace(cpu_affinity=cpus['loop' if name in LOOP_NODES else 'other'])
                  for name, p in params.items()}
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


#: Participant ids of restarted processes: above those Fast DDS hands out to the run's
#: first processes (0, 1, ... in start order; at most 9) and inside the range of ids
#: that localhost discovery probes (measured: ids 20 and 21, 30 and 31 find each other;
#: 40 and 41, 101 and 102 never do). After 12 restarts the ids are used again.
RESTART_PARTICIPANT_IDS = range(20, 32)
#: Participant lease (what each process announces): a process that dies without saying so
#: is dropped by the others after this long, not after Fast DDS's 20 s, so that it no longer
#: holds their writers' history for a reader that will never acknowledge it.
LEASE_S = 2.0
LEASE_ANNOUNCEMENT_S = 0.5
_PROFILE_XML = """<?xml version="1.0" encoding="UTF-8" ?>
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="gear_hil_run" is_default_profile="true">
    <rtps>{participant_id}
      <builtin>
        <discovery_config>
          <leaseDuration><sec>{lease_s}</sec><nanosec>{lease_ns}</nanosec></leaseDuration>
          <leaseAnnouncement><sec>{ann_s}</sec><nanosec>{ann_ns}</nanosec></leaseAnnouncement>
        </discovery_config>
      </builtin>
    </rtps>
  </participant>
</profiles>
"""


def _sec_ns(t_s: float) -> tuple[int, int]:
    ns = int(round(t_s * 1e9))
    return ns // 1_000_000_000, ns % 1_000_000_000


def fastdds_env(env: dict[str, str], log_dir: Path,
                participant_id: int | None = None) -> dict[str, str]:
    """Return a child's environment with the run's Fast DDS profile (lease, and an id).

    Every process announces a short lease (:data:`LEASE_S`). A restarted process also gets
    a participant id of its own: Fast DDS gives a new participant the lowest free id, which
    after a SIGKILL is the dead process's, and the others match a newcomer at the dead one's
    locators only seconds later (docs/faults.md, "Rejoining after a restart", measured). A
    profiles file the user set is kept as it is (and with it Fast DDS's 20 s lease).
    """
    if env.get('FASTRTPS_DEFAULT_PROFILES_FILE'):  # the variable Fast DDS 2.x reads
        return env
    name = 'fastdds.xml' if participant_id is None else f'fastdds-{participant_id}.xml'
    path = log_dir / name
    if not path.exists():
        (lease_s, lease_ns), (ann_s, ann_ns) = _sec_ns(LEASE_S), _sec_ns(LEASE_ANNOUNCEMENT_S)
        pid = ('' if participant_id is None else
               f'\n      <participantID>{participant_id}</participantID>')
        path.write_text(_PROFILE_XML.format(participant_id=pid, lease_s=lease_s,
                                            lease_ns=lease_ns, ann_s=ann_s, ann_ns=ann_ns))
    return {**env, 'FASTRTPS_DEFAULT_PROFILES_FILE': str(path)}


def run_distributed(config: SimConfig, out_path: Path, *, realtime: bool = False,
                    domain_id: int | None = None, timeout_s: float | None = None,
                    progress: Callable[[int, int], None] | None = None,
                    profile=None, runway_source: dict | None = None,
                    scenario=None, plant_options: dict | None = None,
                    cpu_layout: str = 'none', cpu_dma_latency_us: int = -1) -> RunOutcome:
    """Start the six processes, run the scenario, stop everything; never raises on a child.

    ``profile`` (a runway_gen.Profile) replaces the random runway: it is written to the
    run's folder and played by runway_node. ``runway_source`` describes the runway in the
    recording's metadata, as ``simulate --json`` does. ``scenario`` (a
    gear_hil.stack.faults.Scenario) adds fault injection (module docstring). ``plant_options``
    are extra plant_node parameters (e.g. ``controller_timeout_s``). ``cpu_layout`` places
    the processes on the CPUs this process may use (gear_hil.base.cpus: ``none``, or ``split``,
    the control loop on a CPU of its own); the plant holds ``cpu_dma_latency_us`` (PM QoS; -1,
    the default: none) while it runs.
    """
    out_path = Path(out_path)
    run_config = {**config.to_dict(), 'n_steps': config.n_steps, 'realtime': realtime,
                  'versions': versions(), 'git_commit': git_commit()}
    if runway_source is not None:
        run_config['runway_source'] = runway_source
    if scenario is not None:
        run_config['scenario'] = scenario.to_dict()
    cpus = layout(os.sched_getaffinity(0), cpu_layout)
    run_config.update(cpu_layout=cpu_layout, cpus=cpus, cpu_dma_latency_us=cpu_dma_latency_us)
    plant_options = {**(plant_options or {}), 'cpu_dma_latency_us': cpu_dma_latency_us}
    log_dir = Path(tempfile.mkdtemp(prefix='gear-hil-run-'))
    params = node_parameters(config, realtime, out_path, run_config, plant_options, cpus)
    if profile is not None:
        from runway_gen import write_profile_csv

        csv = write_profile_csv(profile, log_dir / 'runway_profile.csv')
        params['runway_node']['ros__parameters']['profile_csv'] = str(csv)
    remaps: dict[str, list[str]] = {}
    if scenario is not None:
        from gear_hil.stack.faults import remaps_for

        remaps = remaps_for(scenario)
        if scenario.topic_faults:
            params['fault_node'] = fault_node_parameters(scenario, realtime, config.dt_s,
                                                         log_dir, cpus)
    params_file = log_dir / 'params.yaml'
    params_file.write_text(yaml.safe_dump(params, sort_keys=False))
    env = isolated_env(domain_id)
    children: list[Child] = []
    starts: dict[str, int] = {}

    def command(name: str, file: Path = params_file) -> list[str]:
        module = MODULES['pid_node' if name.startswith('pid_') else name]
        cmd = [sys.executable, '-m', module, '--ros-args', '--params-file', str(file),
               '-r', f'__node:={name}', *remaps.get(name, ())]
        return ['nice', '-n', str(NICE), *cmd] if name in OFF_CRITICAL_PATH else cmd

    def start(name: str, cmd: list[str], pipes: bool = False) -> Child:
        starts[name] = starts.get(name, 0) + 1
        n = starts[name]
        log = log_dir / (f'{name}.log' if n == 1 else f'{name}-{n}.log')
        participant_id = None
        if n > 1:  # a restart: a DDS participant id no process of this run has used
            restarts = sum(starts.values()) - len(starts)
            participant_id = RESTART_PARTICIPANT_IDS[(restarts - 1) % len(RESTART_PARTICIPANT_IDS)]
        child_env = fastdds_env(env, log_dir, participant_id)
        with open(log, 'wb') as fh:
            if pipes:  # the supervisor: JSON lines in, clock lines out, log on stderr
                p = subprocess.Popen(cmd, env=child_env, stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, stderr=fh, text=True,
                                     bufsize=1, start_new_session=True)
            else:
                p = subprocess.Popen(cmd, env=child_env, stdout=fh,
                                     stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                     start_new_session=True)
        child = Child(name, p, log)
        children.append(child)
        return child

    interrupted = False
    plant_finished = False
    timed_out = False
    codes: dict[str, int] = {}
    current: dict[str, Child] = {}
    supervisor: Supervisor | None = None
    faults = FaultPlan(scenario, config.dt_s, out_path)
    limit = timeout_s if timeout_s is not None else 60.0 + 0.02 * config.n_steps
    previous = terminate_as_interrupt()
    try:
        if faults.pending:
            supervisor = Supervisor(start('supervisor', supervisor_command(scenario, realtime),
                                          pipes=True))
        for name in ('recorder_node', 'runway_node', *(f'pid_{g}' for g in GEARS)):
            current[name] = start(name, command(name))
        if 'fault_node' in params:
            current['fault_node'] = start('fault_node', command('fault_node'))
        if supervisor is not None:
            supervisor.wait_matched(SUPERVISOR_MATCH_S)
        current['plant_node'] = start('plant_node', command('plant_node'))
        deadline = time.monotonic() + limit
        while time.monotonic() < deadline:
            now = time.monotonic()
            t_s = supervisor.time.now(now) if supervisor is not None else None
            for fault in faults.due(t_s):
                child = current[fault.node]
                if fault.node == 'plant_node':
                    supervisor.time.master_lost(now)
                if child.popen.poll() is None:
                    child.popen.kill()  # SIGKILL, by pid
                    child.popen.wait()
                    faults.accounted.add(child.popen.pid)
                    faults.record(ProcessEvent(fault.node, 'killed', t_s, -signal.SIGKILL),
                                  supervisor)
                elif fault.action == 'kill':
                    faults.record(ProcessEvent(fault.node, 'skipped', t_s), supervisor)
                if fault.action == 'restart':
                    cmd = command(fault.node)
                    if fault.node == 'plant_node':  # it continues the timeline
                        start_s = faults.plant_start_s(t_s + PLANT_RESTART_MARGIN_S)
                        cmd += ['-p', f'start_time_s:={start_s!r}']
                        supervisor.time.master_restarted(start_s)
                    elif fault.node == 'recorder_node':
                        cmd = command(fault.node, faults.recorder_restart_params(
                            params, log_dir, t_s))
                    current[fault.node] = start(fault.node, cmd)
                    faults.record(ProcessEvent(fault.node, 'restarted', t_s), supervisor)
            if supervisor is not None:
                supervisor.flush(now)
            plant = current['plant_node']
            code = plant.popen.poll()
            if code == 0:
                break  # ran every step
            if code is not None and plant.popen.pid not in faults.accounted:
                faults.accounted.add(plant.popen.pid)
                faults.record(ProcessEvent('plant_node', 'exited', t_s, code,
                                           last_error_line(plant.log_path)), supervisor)
                break  # the time master failed: nothing can go on
            if code is not None and not faults.will_restart('plant_node'):
                # Killed by the scenario for good: the run is over, once the others have had
                # time to notice and report the loss (the pids' stale ERROR, recorded).
                time.sleep(PLANT_LOSS_GRACE_S if realtime else 0.0)
                break
            if faults.check_deaths(current, t_s, supervisor, realtime):
                break
            if progress is not None:
                progress(_progress_of(plant.log_path), config.n_steps)
            time.sleep(0.01 if faults.pending else 0.1)
        else:
            timed_out = True
        plant_finished = current['plant_node'].popen.poll() == 0  # all steps, by itself
        if plant_finished and not realtime and len(faults.recordings) == 1:
            try:  # lockstep: the recorder ends by itself once it holds every step
                current['recorder_node'].popen.wait(GRACE_S)
            except subprocess.TimeoutExpired:
                pass
    except KeyboardInterrupt:
        interrupted = True
    finally:
        # No second Ctrl-C (or SIGTERM) may cut the clean-up short: block them meanwhile.
        signal.pthread_sigmask(signal.SIG_BLOCK, _STOP_SIGNALS)
        try:
            # The plant first (no new data), the recorder last (it finishes the file), the
            # supervisor after it (it ends when its input closes).
            order = sorted(children, key=lambda c: (c.name == 'supervisor',
                                                    c.name == 'recorder_node',
                                                    c.name != 'plant_node'))
            for c in order:
                try:
                    if c.popen.stdin is not None:  # the supervisor ends on end of input
                        c.popen.stdin.close()
                        try:
                            c.popen.wait(GRACE_S / 2)
                        except subprocess.TimeoutExpired:
                            pass
                    c.stop()
                except OSError:
                    c.popen.wait()
            # The newest instance of each process counts; earlier ones are events.
            codes = {name: c.popen.returncode for name, c in current.items()}
        finally:
            signal.pthread_sigmask(signal.SIG_UNBLOCK, _STOP_SIGNALS)
            restore_handlers(previous)
    counts, lost, extra = _check_counts(out_path, config.n_steps, realtime)
    return RunOutcome(out_path, codes, counts, config.n_steps, log_dir, interrupted, lost,
                      extra, plant_finished, faults.events, faults.recordings, timed_out)


def fault_node_parameters(scenario, realtime: bool, dt_s: float, log_dir: Path,
                          cpus: dict[str, str] | None = None) -> dict:
    """Return fault_node's section of the run's params file.

    The scenario is the user's file (resolved), or, for a scenario built in Python, its
    ``to_dict()`` written to the run's folder. ``cpus``: the run's layout (the relay is
    off the control loop).
    """
    if scenario.path:
        path = Path(scenario.path).resolve()
    else:
        path = log_dir / 'scenario.yaml'
        path.write_text(yaml.safe_dump(scenario.to_dict(), sort_keys=False))
    section = {'scenario_yaml': str(path), 'realtime': realtime, 'dt_s': dt_s}
    if cpus:
        section['cpu_affinity'] = cpus['other']
    return {'ros__parameters': section}


def supervisor_command(scenario, realtime: bool) -> list[str]:
    """Return the command of the supervisor node (it reads the true /clock)."""
    from gear_hil.stack.faults import in_topic

    clock = in_topic('/clock') if '/clock' in scenario.faulted_topics() else '/clock'
    return [sys.executable, '-m', MODULES['supervisor'], *(['--realtime'] if realtime else []),
            '--clock-topic', clock, '--ros-args', '-r', '__node:=gear_hil_supervisor']


def _stepping(plant: Child) -> bool:
    """Whether the plant has started stepping (its log says its peers are connected)."""
    try:
        return 'peers connected' in plant.log_path.read_text(errors='replace')
    except OSError:
        return False


class FaultPlan:
    """The node faults still to apply, what happened so far, and the run's recordings."""

    def __init__(self, scenario, dt_s: float, out_path: Path):
        self.faults = sorted(scenario.node_faults, key=lambda f: f.at_s) if scenario else []
        self.dt_s = dt_s
        self.out_path = out_path
        self.events: list[ProcessEvent] = []
        self.recordings: list[Path] = [out_path]
        self.accounted: set[int] = set()  # pids whose end is an event already

    @property
    def pending(self) -> bool:
        """Whether node faults are still to come."""
        return bool(self.faults)

    def due(self, t_s: float | None) -> list:
        """Pop and return the faults whose time has come (none before the first /clock)."""
        out = []
        while self.faults and t_s is not None and t_s >= self.faults[0].at_s:
            out.append(self.faults.pop(0))
        return out

    def will_restart(self, node: str) -> bool:
        """Whether a restart of ``node`` is still to come."""
        return any(f.node == node and f.action == 'restart' for f in self.faults)

    def record(self, event: ProcessEvent, supervisor) -> None:
        """Keep ``event`` and report it on /diagnostics (WARN if planned, else ERROR)."""
        self.events.append(event)
        if supervisor is not None:
            delay = (RECORDER_ANNOUNCE_S if (event.name, event.kind) ==
                     ('recorder_node', 'restarted') else 0.0)
            values = {'node': event.name, 'event': event.kind,
                      't_s': '' if event.t_s is None else f'{event.t_s:.6f}'}
            if event.code is not None:
                values['exit_code'] = event.code
            supervisor.report(WARN_LEVEL if event.expected else ERROR_LEVEL,
                              f'{event.name} {event.text()}', values, delay_s=delay)

    def plant_start_s(self, t_s: float) -> float:
        """Return the first step time of a plant restarted at ``t_s``: the next whole step."""
        return math.ceil(t_s / self.dt_s - 1e-9) * self.dt_s

    def recorder_restart_params(self, params: dict, log_dir: Path, t_s: float) -> Path:
        """Write the params file of a restarted recorder: a new file, the story so far."""
        segment = len(self.recordings) + 1
        path = recording_segment_path(self.out_path, segment)
        self.recordings.append(path)
        own = dict(params['recorder_node']['ros__parameters'])
        config = json.loads(own['run_config_json'])
        config['recording'] = {
            'segment': segment, 'restarted_at_s': t_s,
            'previous': [str(p) for p in self.recordings[:-1]],
            'events': [{'node': e.name, 'event': e.kind, 't_s': e.t_s, 'code': e.code}
                       for e in self.events]}
        own.update(output_path=str(path), expected_steps=0, run_config_json=json.dumps(config))
        file = log_dir / f'params-recorder-{segment}.yaml'
        file.write_text(yaml.safe_dump({**params, 'recorder_node': {'ros__parameters': own}},
                                       sort_keys=False))
        return file

    def check_deaths(self, current: dict, t_s: float | None, supervisor,
                     realtime: bool) -> bool:
        """Record processes other than the plant that ended; return whether the run is over.

        Real time goes on without them once the plant steps (the others report the loss);
        in lockstep, or before the first step, an unplanned end is the end of the run.
        """
        over = False
        for name, child in current.items():
            code = child.popen.poll()
            if name == 'plant_node' or code is None or child.popen.pid in self.accounted:
                continue
            self.accounted.add(child.popen.pid)
            if code == 0:
                continue  # a clean end by itself (the lockstep recorder holds every step)
            self.record(ProcessEvent(name, 'exited', t_s, code,
                                     last_error_line(child.log_path)), supervisor)
            over = over or not realtime or not _stepping(current['plant_node'])
        return over


class Supervisor:
    """The supervisor node's pipes: simulation time in, /diagnostics statuses out."""

    def __init__(self, child: Child):
        self.child = child
        self.time = SimTime()
        self.matched = 0
        self._queue: list[tuple[float, str]] = []  # (not before, JSON line)
        self._lock = threading.Lock()
        threading.Thread(target=self._read, name='supervisor-stdout', daemon=True).start()

    def _read(self) -> None:
        for line in self.child.popen.stdout:
            word, _, value = line.strip().partition(' ')
            with self._lock:
                if word == 'clock' and int(value) >= 0:
                    self.time.on_clock(int(value) / 1e9)
                elif word == 'matched':
                    self.matched = int(value)

    def wait_matched(self, timeout_s: float) -> bool:
        """Wait until a /diagnostics reader (the recorder) is matched, up to ``timeout_s``."""
        end = time.monotonic() + timeout_s
        while self.matched < 1 and time.monotonic() < end and self.child.popen.poll() is None:
            time.sleep(0.02)
        return self.matched >= 1

    def report(self, level: int, message: str, values: dict | None = None,
               delay_s: float = 0.0) -> None:
        """Queue one ``gear-hil run`` status for /diagnostics, sent ``delay_s`` from now."""
        line = json.dumps({'level': level, 'message': message, 'values': values or {}})
        self._queue.append((time.monotonic() + delay_s, line))
        self.flush(time.monotonic())

    def flush(self, now: float) -> None:
        """Send the statuses that are due."""
        due = [q for q in self._queue if q[0] <= now]
        self._queue = [q for q in self._queue if q[0] > now]
        for _, line in due:
            try:
                self.child.popen.stdin.write(line + '\n')
                self.child.popen.stdin.flush()
            except (OSError, ValueError):
                return  # the supervisor is gone; the run's summary still says it all


_STOP_SIGNALS = {signal.SIGINT, signal.SIGTERM, signal.SIGHUP}


def terminate_as_interrupt() -> dict:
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


def restore_handlers(previous: dict) -> None:
    """Put back the signal handlers :func:`terminate_as_interrupt` replaced."""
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
    from gear_hil.base.errors import RecordingError
    from gear_hil.bag.reader import read_run
    from gear_hil.contract.topics import STEP_TOPICS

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
