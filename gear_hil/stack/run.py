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

"""``gear-hil run``: the six processes of the distributed HIL, started and stopped cleanly.

runway_node, plant_node, three pid_node (one per gear; with a centralised law one
central_controller node in their place) and recorder_node run as separate OS processes on
an isolated ROS domain with discovery on localhost (gear_hil.stack.fastdds). Each is
started and stopped by its own pid (SIGINT, then SIGKILL after a grace period;
gear_hil.stack.processes); none is left behind. :class:`DistributedRun` is one run (start,
poll, stop; a context manager), :func:`run_distributed` the whole run in one call. With
``live`` (``gear-hil run --live``) live_node streams the run to Foxglove over WebSocket
(gear_hil.nodes.live): started first, niced, and waited for by nothing.

With a fault scenario (gear_hil.stack.faults.Scenario, ``gear-hil run --scenario``) it also starts
fault_node for the topic faults, remaps the faulted publishers to it, and applies the node
faults itself (gear_hil.stack.supervision): at a simulation time it SIGKILLs a process by
pid (kill) or starts the same command again (restart). Simulation time comes from
gear_hil.nodes.supervisor, a child process that reads /clock on the run's domain and
publishes the supervisor's own statuses (``gear-hil run``) on /diagnostics, so every kill
and restart is in the recording. docs/faults.md, "Process faults and recovery", has the
rules.

Across two machines (``gear-hil run --part``, :data:`PARTS`) each side starts its share of
the same node table, :func:`part_nodes`: the rig PC the plant and the runway, the
controller PC the controllers and the recorder, on the domain both were given and with the
discovery of the user's shell (gear_hil.stack.fastdds.network_env; docs/security.md,
"Running across machines").
"""

from __future__ import annotations

from dataclasses import dataclass, field
import json
import os
from pathlib import Path
import signal
import subprocess
import sys
import tempfile
import time
from typing import Callable

from gear_control.laws import law_summary, LawSetup
from gear_hil import __version__
from gear_hil.base.cpus import layout, LOOP_NODES
from gear_hil.base.gears import GEARS
from gear_hil.contract.topics import ROSOUT_ARG
from gear_hil.sim.simulate import SimConfig
from gear_hil.stack import processes
from gear_hil.stack.fastdds import (fastdds_env, isolated_env, network_env,
                                    restart_participant_id)
from gear_hil.stack.processes import (Child, restore_handlers, signals_blocked,
                                      stop_together, terminate_as_interrupt)
from gear_hil.stack.supervision import (FaultPlan, last_error_line, ProcessEvent, recording,
                                        Supervisor)
import yaml

MODULES = {'runway_node': 'runway_gen.node', 'plant_node': 'gear_sim.node',
           'pid_node': 'gear_control.node', 'recorder_node': 'gear_hil.nodes.recorder',
           'central_controller': 'gear_hil.nodes.central',
           'fault_node': 'gear_hil.nodes.fault', 'supervisor': 'gear_hil.nodes.supervisor',
           'live_node': 'gear_hil.nodes.live'}
GRACE_S = 10.0
#: How long the supervisor node may take to be matched by the recorder before the plant
#: starts anyway (wall seconds).
SUPERVISOR_MATCH_S = 10.0
#: Processes no step waits for: the recorder only has to keep up on average, and the runway
#: runs ahead. Running them at a lower CPU priority leaves the plant -> pid -> plant round
#: trip the cores when it needs them (docs/performance.md). live_node (``--live``) only
#: watches: nothing waits for it at all.
OFF_CRITICAL_PATH = ('recorder_node', 'runway_node', 'live_node')
NICE = 10
#: Real time, the plant killed for good: wall seconds the others run on, reporting the loss.
PLANT_LOSS_GRACE_S = 2.0
#: A restarted plant starts this far past the newest /clock the supervisor saw, which lags
#: the plant by up to its 5 ms period plus the run loop's 10 ms: no step is published twice.
PLANT_RESTART_MARGIN_S = 0.05
#: Wall seconds the run waits for live_node's WebSocket server before it starts the plant
#: anyway (so that a client can connect before step 0).
LIVE_START_S = 30.0
#: The sides of a run across two machines (``gear-hil run --part``): the rig PC steps the
#: plant (or holds the bridge) and plays the runway under it; the controller PC runs the
#: controllers and the recorder.
PARTS = ('rig', 'controllers')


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
    #: live_node's exit code (``--live``; None without it). It never fails the run.
    live_exit: int | None = None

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
            where = ('on the rig PC' if any(e.kind == 'left' for e in self.events)
                     and name == 'plant_node' else self.log_dir / (name + '.log'))
            lines.append(f'gear-hil run: {name} ' + '; '.join(parts) + f' (log: {where})')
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


def controller_names(params: dict) -> list[str]:
    """Return the controller processes of a run's params: three pid_<gear> or one central."""
    return [name for name in params if name.startswith('pid_') or name == 'central_controller']


#: The console script (lib/gear_hil, ``ros2 run gear_hil <executable>``) of each kind of node.
EXECUTABLES = {'runway_node': 'runway_node', 'plant_node': 'plant_node',
               'pid_node': 'pid_node', 'recorder_node': 'recorder_node',
               'central_controller': 'central_controller_node', 'fault_node': 'fault_node',
               'live_node': 'live_node'}


@dataclass(frozen=True)
class StackNode:
    """One process of a run: what ``gear-hil run`` and launch/gear_hil.launch.py start.

    ``name`` is the ROS node name (``-r __node:=name``, the section of the params file),
    ``executable`` its console script, ``module`` the same program for ``python -m``,
    ``parameters`` its ``ros__parameters``, ``remaps`` its topic remappings (from, to) and
    ``nice`` its CPU niceness (:data:`OFF_CRITICAL_PATH`).
    """

    name: str
    executable: str
    module: str
    parameters: dict
    remaps: tuple[tuple[str, str], ...] = ()
    nice: int = 0
    rosout: bool = False

    def ros_args(self) -> list[str]:
        """Return the ROS arguments: the node's name, the remappings, /rosout when on."""
        out = ['-r', f'__node:={self.name}']
        for src, dst in self.remaps:
            out += ['-r', f'{src}:={dst}']
        return out + ([ROSOUT_ARG] if self.rosout else [])


def stack_nodes(params: dict, remaps: dict[str, list[str]] | None = None,
                rosout: bool = False) -> list[StackNode]:
    """Return the processes of a run's params file, in start order (pure).

    live_node when the params have it, the recorder, the runway, the controllers
    (:func:`controller_names`), fault_node when the params have it, and the plant last.
    ``remaps``: each process's ROS arguments of :func:`gear_hil.stack.faults.remaps_for`
    (``['-r', 'from:=to', ...]``). ``rosout``: every node logs to /rosout.
    """
    out = []
    for name in [*(['live_node'] if 'live_node' in params else []), *part_nodes(params, None)]:
        kind = 'pid_node' if name.startswith('pid_') else name
        args = (remaps or {}).get(name, [])
        pairs = tuple(tuple(a.split(':=', 1)) for a in args[1::2])
        out.append(StackNode(name, EXECUTABLES[kind], MODULES[kind],
                             params[name]['ros__parameters'], pairs,
                             NICE if name in OFF_CRITICAL_PATH else 0, rosout))
    return out


@dataclass
class RunPlan:
    """A run's processes, before any starts: the params file written in ``log_dir``."""

    params: dict
    remaps: dict[str, list[str]]
    log_dir: Path
    params_file: Path
    rosout: bool = False

    @property
    def nodes(self) -> list[StackNode]:
        """The processes, in start order (:func:`stack_nodes`)."""
        return stack_nodes(self.params, self.remaps, self.rosout)


def plan_run(config: SimConfig, out_path: Path, *, realtime: bool = False, profile=None,
             runway_source: dict | None = None, scenario=None,
             plant_options: dict | None = None, cpu_layout: str = 'none',
             cpu_dma_latency_us: int = -1, law: LawSetup | None = None,
             live: tuple[str, int] | None = None, rosout: bool = False,
             part: str | None = None, controller_state: bool = True,
             log_dir: Path | None = None) -> RunPlan:
    """Return the plan of one run: every node's parameters and remappings, and its files.

    The arguments are :func:`run_distributed`'s. ``log_dir`` (default: a new temporary
    folder) receives the params file, and the runway profile or scenario file a node reads.
    :class:`DistributedRun` and launch/gear_hil.launch.py start what this returns.
    """
    out_path = Path(out_path)
    run_config = {**config.to_dict(), 'n_steps': config.n_steps, 'realtime': realtime,
                  'versions': versions(), 'git_commit': git_commit()}
    run_config.update(law_summary(law))
    if runway_source is not None:
        run_config['runway_source'] = runway_source
    if part is not None:
        run_config['part'] = part  # a run across two machines: this is one side
    if scenario is not None:
        run_config['scenario'] = scenario.to_dict()
    cpus = layout(os.sched_getaffinity(0), cpu_layout)
    run_config.update(cpu_layout=cpu_layout, cpus=cpus, cpu_dma_latency_us=cpu_dma_latency_us)
    plant_options = {**(plant_options or {}), 'cpu_dma_latency_us': cpu_dma_latency_us}
    log_dir = Path(tempfile.mkdtemp(prefix='gear-hil-run-') if log_dir is None else log_dir)
    params = node_parameters(config, realtime, out_path, run_config, plant_options, cpus, law,
                             live, controller_state)
    if part == 'controllers':  # the recorder ends by itself once it holds every step
        params['recorder_node']['ros__parameters']['expected_steps'] = config.n_steps
    if profile is not None:
        from runway_gen import write_profile_csv

        csv = write_profile_csv(profile, log_dir / 'runway_profile.csv')
        params['runway_node']['ros__parameters']['profile_csv'] = str(csv)
    remaps: dict[str, list[str]] = {}
    if scenario is not None:
        from gear_hil.stack.faults import remaps_for, run_problem

        shape = run_shape(config, law)
        problem = run_problem(scenario, *shape)
        if problem is not None:  # gear-hil run says so first, in one line
            raise ValueError(f'scenario: {problem}')
        remaps = remaps_for(scenario, central=shape[0])
        if scenario.topic_faults:
            params['fault_node'] = fault_node_parameters(scenario, realtime, config.dt_s,
                                                         log_dir, cpus)
    if rosout:  # every node logs to /rosout (StackNode.ros_args); the recorder keeps it
        params['recorder_node']['ros__parameters']['rosout'] = True
    params_file = log_dir / 'params.yaml'
    params_file.write_text(yaml.safe_dump(params, sort_keys=False))
    return RunPlan(params, remaps, log_dir, params_file, rosout)


def part_nodes(params: dict, part: str | None) -> list[str]:
    """Return the processes one side of a run starts, in start order (the plant last).

    ``part``: None (the whole run on this machine), ``'rig'`` (runway_node and plant_node)
    or ``'controllers'`` (recorder_node and the controllers of :func:`controller_names`).
    fault_node, with topic faults, is only in a whole run.
    """
    rig = ['runway_node', 'plant_node']
    controllers = ['recorder_node', *controller_names(params)]
    if part is None:  # the order of stack_nodes, which adds live_node first
        return [controllers[0], rig[0], *controllers[1:],
                *(['fault_node'] if 'fault_node' in params else []), rig[1]]
    if part not in PARTS:
        raise ValueError(f'part: must be one of {", ".join(PARTS)}, got {part!r}')
    return rig if part == 'rig' else controllers


def node_parameters(config: SimConfig, realtime: bool, out_path: Path,
                    run_config: dict, plant_options: dict | None = None,
                    cpus: dict[str, str] | None = None, law: LawSetup | None = None,
                    live: tuple[str, int] | None = None,
                    controller_state: bool = True) -> dict:
    """Return the ROS params file of every node, built from one run configuration.

    ``plant_options``: more PlantNodeParams fields (e.g. ``controller_timeout_s``,
    ``on_controller_loss``, ``cpu_dma_latency_us``). ``cpus``: a layout of
    :func:`gear_hil.base.cpus.layout` (each node's ``cpu_affinity``); None or ``{}`` pins nothing.
    ``law``: the controllers' law (None: the PID of ``config.controller``), its name as
    ``controller`` and each gear's parameters under ``law`` (gear_hil.nodes.law_params).
    ``live``: (host, port) of live_node's WebSocket server (``--live``; None: no live_node).
    ``controller_state``: the controllers publish their state (contract v1.2, their
    ``publish_state``) and the recorder records it; False turns both off.
    """
    from gear_hil.base.params import from_mapping
    from gear_hil.contract.node_params import (ControllerNodeParams, LiveParams, PidNodeParams,
                                               PlantNodeParams, RecorderParams,
                                               RunwayNodeParams)

    common = {'dt_s': config.dt_s, 'realtime': realtime}
    params = {
        'plant_node': from_mapping(PlantNodeParams, plant_options, base=PlantNodeParams(
            plant=config.plant, duration_s=config.duration_s, recorders=1, **common)),
        'runway_node': RunwayNodeParams(runway=config.runway, duration_s=config.duration_s,
                                        wheelbase_m=config.plant.airframe.wheelbase_m,
                                        **common),
        'recorder_node': RecorderParams(output_path=str(out_path), realtime=realtime,
                                        expected_steps=0 if realtime else config.n_steps,
                                        run_config_json=json.dumps(run_config),
                                        controller_state=controller_state),
    }
    central, imu, _ = run_shape(config, law)
    if imu:  # contract v1.1: a law that needs the airframe IMU
        params['plant_node'] = params['plant_node'].replace(publish_imu=True)
        params['recorder_node'] = params['recorder_node'].replace(imu=True)
    if live is not None:  # it streams what the recorder records
        params['plant_node'] = params['plant_node'].replace(viewers=1)  # its readers count
        params['live_node'] = LiveParams(host=live[0], port=live[1], realtime=realtime,
                                         imu=imu, controller_state=controller_state)
    passive = config.mode == 'passive'
    # A law's commands are clipped to the valve's travel, as offline (the PID's to its own
    # output limit).
    limit = config.plant.actuator.spool_limit_m
    own = {'passive': passive, 'publish_state': controller_state, **common}
    if central:  # one node for the three gears (gear_hil.nodes.central)
        params['central_controller'] = ControllerNodeParams(command_limit_m=limit, **own)
    for g in GEARS if not central else ():
        params[f'pid_{g}'] = (PidNodeParams(pid=getattr(config.controller, g), **own)
                              if law is None else
                              ControllerNodeParams(command_limit_m=limit, **own))
    if cpus:
        params = {name: p.replace(cpu_affinity=cpus['loop' if name in LOOP_NODES else 'other'])
                  for name, p in params.items()}
    out = {name: {'ros__parameters': p.to_dict()} for name, p in params.items()}
    if central:
        own = {'controller': law.name}
        if law.params.to_dict():
            own['law'] = law.params.to_dict()
        out['central_controller']['ros__parameters'] = {
            **own, **out['central_controller']['ros__parameters']}
        return out
    for g in GEARS:
        own = {'controller': 'pid' if law is None else law.name}
        if law is not None and getattr(law.params, g).to_dict():  # rcl refuses an empty map
            own['law'] = getattr(law.params, g).to_dict()
        out[f'pid_{g}']['ros__parameters'] = {'gear': g, **own,
                                              **out[f'pid_{g}']['ros__parameters']}
    return out


class DistributedRun:
    """One ``gear-hil run``: its processes started, watched, and each stopped by its pid.

    Built with :func:`run_distributed`'s arguments, it prepares the run (its folder of logs
    and params files, :attr:`log_dir`; the children's environment) and starts nothing.
    :meth:`start` starts the processes, :meth:`poll` looks at them once (applies the node
    faults that are due, notes the ends) and says whether the run goes on, :meth:`stop`
    stops every process and returns the :class:`RunOutcome`. As a context manager::

        with DistributedRun(config, out_path, realtime=True) as run:  # start()
            run.wait()                                                # poll() until over
        outcome = run.outcome                                         # stop() ran

    leaving the block in any way stops every child. A Ctrl-C (or SIGTERM or SIGHUP, which
    raise KeyboardInterrupt from :meth:`start` on) ends the block quietly, the outcome
    ``interrupted``; any other exception goes on once every child has stopped.
    """

    def __init__(self, config: SimConfig, out_path: Path, *, realtime: bool = False,
                 domain_id: int | None = None, timeout_s: float | None = None,
                 progress: Callable[[int, int], None] | None = None,
                 profile=None, runway_source: dict | None = None,
                 scenario=None, plant_options: dict | None = None,
                 cpu_layout: str = 'none', cpu_dma_latency_us: int = -1,
                 law: LawSetup | None = None, live: tuple[str, int] | None = None,
                 rosout: bool = False, part: str | None = None,
                 controller_state: bool = True):
        if part is not None and (scenario is not None or domain_id is None):
            raise ValueError('part: a run across machines takes a domain id and no scenario')
        out_path = Path(out_path)
        plan = plan_run(config, out_path, realtime=realtime, profile=profile,
                        runway_source=runway_source, scenario=scenario,
                        plant_options=plant_options, cpu_layout=cpu_layout,
                        cpu_dma_latency_us=cpu_dma_latency_us, law=law, live=live,
                        rosout=rosout, part=part,
                        controller_state=controller_state)
        log_dir, params, params_file, remaps = (plan.log_dir, plan.params, plan.params_file,
                                                plan.remaps)
        #: The run's processes (:func:`stack_nodes`), by name; this side starts ``order``.
        self.nodes = {node.name: node for node in plan.nodes}
        self.order = part_nodes(params, part)
        self.config, self.out_path, self.realtime = config, out_path, realtime
        self.scenario, self.progress = scenario, progress
        self.log_dir, self.params, self.params_file, self.remaps = (log_dir, params,
                                                                    params_file, remaps)
        #: The plant publishes the airframe IMU (a law that needs it).
        self.imu = bool(params['plant_node']['ros__parameters']['publish_imu'])
        #: The side of a run across machines this run is (:data:`PARTS`), or None: all of it.
        self.part = part
        #: The controllers publish their state and the recorder records it.
        self.state = bool(params['recorder_node']['ros__parameters']['controller_state'])
        self.env = isolated_env(domain_id) if part is None else network_env(domain_id)
        #: Every process started, in start order (restarts too); ``current``: the newest
        #: instance of each.
        self.children: list[Child] = []
        self.current: dict[str, Child] = {}
        self.supervisor: Supervisor | None = None
        #: live_node (``live``): started first, never in ``current`` (no run waits for it).
        self.live: Child | None = None
        self.faults = FaultPlan(scenario, config.dt_s, out_path)
        self.interrupted = False
        self.plant_finished = False
        self.timed_out = False
        #: The run's result, once :meth:`stop` ran.
        self.outcome: RunOutcome | None = None
        self._starts: dict[str, int] = {}
        self._limit = timeout_s if timeout_s is not None else 60.0 + 0.02 * config.n_steps
        self._previous: dict | None = None  # the signal handlers start() replaced
        self._deadline: float | None = None
        self._over = False
        self._readers = 0  # the most /diagnostics readers the supervisor had (the plant's too)
        self._plant_left: float | None = None  # wall time the plant left (controller PC)
        self._left_at_s: float | None = None  # the simulation time it left at

    def command(self, name: str, file: Path | None = None) -> list[str]:
        """Return the command of the run's process ``name``, with params ``file``."""
        node = self.nodes[name]
        return [sys.executable, '-m', node.module, '--ros-args', '--params-file',
                str(self.params_file if file is None else file), *node.ros_args()]

    def _start(self, name: str, cmd: list[str], pipes: bool = False) -> Child:
        self._starts[name] = self._starts.get(name, 0) + 1
        n = self._starts[name]
        log = self.log_dir / (f'{name}.log' if n == 1 else f'{name}-{n}.log')
        participant_id = None
        if n > 1:  # a restart: a DDS participant id no process of this run has used
            participant_id = restart_participant_id(sum(self._starts.values())
                                                    - len(self._starts))
        child = processes.start(name, cmd, log,
                                fastdds_env(self.env, self.log_dir, participant_id),
                                nice=self.nodes[name].nice if name in self.nodes else 0,
                                pipes=pipes)
        self.children.append(child)
        return child

    def start(self) -> None:
        """Start the processes; the plant last, once the others are up.

        With ``live``, live_node comes first, and the plant only once its WebSocket server
        listens (up to :data:`LIVE_START_S`; GearHilError if it exits before). With node
        faults the supervisor comes next (and the plant waits up to
        :data:`SUPERVISOR_MATCH_S` for the recorder to match it); then the recorder, the
        runway, the three pids, fault_node with topic faults, and the plant. One side of a
        run across machines starts its share in that order (:func:`part_nodes`), the
        controller PC's after a supervisor node that watches the plant. From here
        until :meth:`stop`, SIGTERM and SIGHUP raise KeyboardInterrupt, like Ctrl-C.
        """
        if self._previous is not None or self.outcome is not None:
            raise RuntimeError('a DistributedRun starts once')
        self._previous = terminate_as_interrupt()
        if 'live_node' in self.nodes and self.part != 'rig':
            self.live = self._start('live_node', self.command('live_node'))
        if self.faults.pending or self.part == 'controllers':
            # Node faults; or, on the controller PC, the plant's /clock and its presence.
            self.supervisor = Supervisor(self._start(
                'supervisor', supervisor_command(self.scenario, self.realtime), pipes=True))
        for name in self.order:  # the plant last (part_nodes)
            if name != 'plant_node':
                self.current[name] = self._start(name, self.command(name))
        if self.live is not None:  # started with the others, listening before step 0
            _wait_listening(self.live, LIVE_START_S)
        if 'plant_node' in self.order:
            if self.faults.pending:
                self.supervisor.wait_matched(SUPERVISOR_MATCH_S)
            self.current['plant_node'] = self._start('plant_node', self.command('plant_node'))
        self._deadline = time.monotonic() + self._limit

    @property
    def poll_interval_s(self) -> float:
        """Wall seconds between two polls: 10 ms while node faults are to come, else 100 ms."""
        return 0.01 if self.faults.pending else 0.1

    def poll(self) -> bool:
        """Look at the processes once; return whether the run goes on.

        Applies the node faults that are due (SIGKILL by pid, restart), sends the due
        statuses, and records processes that ended. False once the run is over: the plant
        ran every step, failed, or was killed for good (in real time, after
        :data:`PLANT_LOSS_GRACE_S` more for the others to report the loss), another process
        ended a run that cannot go on without it, the time limit passed (``timed_out``), or
        :meth:`stop` ran.
        """
        if self._over or self.outcome is not None:
            return False
        if self._deadline is None:
            raise RuntimeError('DistributedRun.poll() before start()')
        if time.monotonic() >= self._deadline:
            self.timed_out = True
            self._over = True
            return False
        if self.part == 'controllers':
            return self._poll_controllers()
        faults, supervisor, current = self.faults, self.supervisor, self.current
        now = time.monotonic()
        t_s = supervisor.time.now(now) if supervisor is not None else None
        for fault in faults.due(t_s):
            child = current[fault.node]
            if fault.node == 'plant_node':
                supervisor.time.master_lost(now)
            if child.poll() is None:
                child.kill()  # SIGKILL, by pid
                faults.accounted.add(child.pid)
                faults.record(ProcessEvent(fault.node, 'killed', t_s, -signal.SIGKILL),
                              supervisor)
            elif fault.action == 'kill':
                faults.record(ProcessEvent(fault.node, 'skipped', t_s), supervisor)
            if fault.action == 'restart':
                cmd = self.command(fault.node)
                if fault.node == 'plant_node':  # it continues the timeline
                    start_s = faults.plant_start_s(t_s + PLANT_RESTART_MARGIN_S)
                    cmd += ['-p', f'start_time_s:={start_s!r}']
                    supervisor.time.master_restarted(start_s)
                elif fault.node == 'recorder_node':
                    cmd = self.command(fault.node, faults.recorder_restart_params(
                        self.params, self.log_dir, t_s))
                child = current[fault.node] = self._start(fault.node, cmd)
                # A restarted recorder's restart is reported once it records: loading may
                # take seconds under the real-time stack (docs/faults.md).
                faults.record(ProcessEvent(fault.node, 'restarted', t_s), supervisor,
                              when=((lambda c=child: recording(c))
                                    if fault.node == 'recorder_node' else None))
        if supervisor is not None:
            supervisor.flush()
        plant = current['plant_node']
        code = plant.poll()
        if code == 0:
            self._over = True  # ran every step
            return False
        if code is not None and plant.pid not in faults.accounted:
            faults.accounted.add(plant.pid)
            faults.record(ProcessEvent('plant_node', 'exited', t_s, code,
                                       last_error_line(plant.log_path)), supervisor)
            self._over = True  # the time master failed: nothing can go on
            return False
        if code is not None and not faults.will_restart('plant_node'):
            # Killed by the scenario for good: the run is over, once the others have had
            # time to notice and report the loss (the pids' stale ERROR, recorded).
            time.sleep(PLANT_LOSS_GRACE_S if self.realtime else 0.0)
            self._over = True
            return False
        if faults.check_deaths(current, t_s, supervisor, self.realtime):
            self._over = True
            return False
        if self.progress is not None:
            self.progress(_progress_of(plant.log_path), self.config.n_steps)
        return True

    def _poll_controllers(self) -> bool:
        """Look at the controller PC's side once; return whether it goes on.

        The plant is on the other machine: the run is over once the recorder ended by
        itself, holding every step (in real time too: here it is told the number of steps),
        or when a process of this side ended. The supervisor node watches the plant: its
        /clock, and its /diagnostics reader (the plant leaving is one reader fewer). The
        plant gone before its last step (a reader fewer and no /clock for
        :data:`PLANT_LOSS_GRACE_S`) ends the run (event ``left``); after it (the plant ends
        once its readers acknowledged its last messages, or after 3 s), the recorder has
        :data:`GRACE_S` more to catch up, and is then stopped with what it holds.
        """
        if self._poll_children():
            return False
        last_s = (self.config.n_steps - 1) * self.config.dt_s
        now = time.monotonic()
        t_s, readers = self.supervisor.time.now(now), self.supervisor.matched
        last = t_s is not None and t_s >= last_s - 1e-9
        self.plant_finished = self.plant_finished or last
        if self._plant_left is None:
            if readers < self._readers:  # one reader fewer: the plant's, or another's
                self._plant_left, self._left_at_s = now, t_s
            self._readers = max(self._readers, readers)
        elif not last and t_s != self._left_at_s:  # still stepping: another reader left
            self._plant_left, self._readers = None, readers
        waited = None if self._plant_left is None else now - self._plant_left
        if waited is not None and not last and waited >= PLANT_LOSS_GRACE_S:
            # gone mid-run (failed, or stopped on the rig PC): no /clock since
            self.faults.record(ProcessEvent('plant_node', 'left', t_s), None)
            self._over = True
            return False
        if waited is not None and last and waited >= GRACE_S:
            self._over = True
            return False
        if self.progress is not None and t_s is not None:
            self.progress(int(round(t_s / self.config.dt_s)) + 1, self.config.n_steps)
        return True

    def _poll_children(self) -> bool:
        """Note the controller PC's processes that ended; return whether the run is over."""
        for name, child in self.current.items():
            code = child.poll()
            if code is None:
                continue
            if name == 'recorder_node' and code == 0:
                self.plant_finished = True  # it ends by itself once it holds every step
            elif child.pid not in self.faults.accounted:
                self.faults.accounted.add(child.pid)
                self.faults.record(ProcessEvent(name, 'exited', None, code,
                                                last_error_line(child.log_path)), None)
            self._over = True
        return self._over

    def wait(self) -> None:
        """Poll until the run is over, every :attr:`poll_interval_s`."""
        while self.poll():
            time.sleep(self.poll_interval_s)

    def stop(self) -> RunOutcome:
        """Stop every process and return the outcome (the same one when called again).

        First, unless interrupted: whether the plant ran every step by itself, and, if it
        did in lockstep, up to :data:`GRACE_S` for the recorder to end by itself once it
        holds every step. Then each process is stopped by its pid (SIGINT, SIGKILL after
        :data:`GRACE_S`; the supervisor first by the end of its input): the plant first (no
        new data), the recorder last (it finishes the file), the supervisor after it. No
        Ctrl-C, SIGTERM or SIGHUP cuts that short: they wait until every process stopped.
        """
        return self._stop(finish=True)

    def _stop(self, finish: bool) -> RunOutcome:
        if self.outcome is not None:
            return self.outcome
        codes: dict[str, int] = {}
        if self.supervisor is not None:
            self.supervisor.flush()  # a restarted recorder may have begun since the last poll
        recorder = self.current.get('recorder_node')
        if (len(self.faults.recordings) > 1 and recorder is not None
                and recorder.poll() is None and not recording(recorder)):
            # Restarted but not recording yet (still loading, or no plant): said, not unsaid.
            self.faults.record(ProcessEvent('recorder_node', 'not_recording',
                                            self.supervisor.time.now(time.monotonic())),
                               self.supervisor)
        try:
            if finish and not self.interrupted and 'plant_node' in self.current:
                # all steps, by itself
                self.plant_finished = self.current['plant_node'].poll() == 0
                if (self.plant_finished and not self.realtime and self.part is None
                        and len(self.faults.recordings) == 1):
                    # lockstep: the recorder ends by itself once it holds every step
                    self.current['recorder_node'].wait(GRACE_S)
        except KeyboardInterrupt:
            self.interrupted = True
        finally:
            try:
                with signals_blocked():
                    # The plant first (no new data), the recorder last (it finishes the
                    # file), the supervisor after it (it ends when its input closes).
                    # The ones between stop together: their shutdowns overlap.
                    stages = [[c for c in self.children if _stop_stage(c.name) == r]
                              for r in range(4)]
                    for stage in stages:
                        try:
                            for c in stage:
                                if c.popen.stdin is not None:  # ends on end of input
                                    c.end_input(GRACE_S / 2)
                            stop_together(stage, GRACE_S)
                        except OSError:
                            for c in stage:
                                c.popen.wait()
                    # The newest instance of each process counts; earlier ones are events.
                    codes = {name: c.popen.returncode for name, c in self.current.items()}
            finally:
                if self._previous is not None:
                    restore_handlers(self._previous)
        # On the rig PC there is no recording: the controller PC's side checks it.
        counts, lost, extra = ({}, {}, {}) if self.part == 'rig' else _check_counts(
            self.out_path, self.config.n_steps, self.realtime, self.imu, self.state)
        self.outcome = RunOutcome(self.out_path, codes, counts, self.config.n_steps,
                                  self.log_dir, self.interrupted, lost, extra,
                                  self.plant_finished, self.faults.events,
                                  self.faults.recordings, self.timed_out,
                                  None if self.live is None else self.live.popen.returncode)
        return self.outcome

    def __enter__(self) -> DistributedRun:
        """Start the run (:meth:`start`); a failed start stops what it had started."""
        try:
            self.start()
        except BaseException as exc:
            if not self.__exit__(type(exc), exc, exc.__traceback__):
                raise
        return self

    def __exit__(self, exc_type, exc, tb) -> bool:
        """Stop every process; swallow a KeyboardInterrupt (the outcome says interrupted)."""
        interrupt = exc_type is not None and issubclass(exc_type, KeyboardInterrupt)
        if interrupt:
            self.interrupted = True
        self._stop(finish=exc_type is None)
        return interrupt


def run_distributed(config: SimConfig, out_path: Path, *, realtime: bool = False,
                    domain_id: int | None = None, timeout_s: float | None = None,
                    progress: Callable[[int, int], None] | None = None,
                    profile=None, runway_source: dict | None = None,
                    scenario=None, plant_options: dict | None = None,
                    cpu_layout: str = 'none', cpu_dma_latency_us: int = -1,
                    law: LawSetup | None = None,
                    live: tuple[str, int] | None = None,
                    rosout: bool = False,
                    part: str | None = None,
                    controller_state: bool = True) -> RunOutcome:
    """Start the six processes, run the scenario, stop everything; never raises on a child.

    ``profile`` (a runway_gen.Profile) replaces the random runway: it is written to the
    run's folder and played by runway_node. ``runway_source`` describes the runway in the
    recording's metadata, as ``simulate --json`` does. ``scenario`` (a
    gear_hil.stack.faults.Scenario) adds fault injection (module docstring). ``plant_options``
    are extra plant_node parameters (e.g. ``controller_timeout_s``). ``cpu_layout`` places
    the processes on the CPUs this process may use (gear_hil.base.cpus: ``none``, or ``split``,
    the control loop on a CPU of its own); the plant holds ``cpu_dma_latency_us`` (PM QoS; -1,
    the default: none) while it runs. ``law`` replaces the controllers' PID by another law
    (gear_control.laws). ``live`` (host, port) streams the run to Foxglove (gear_hil.nodes.live).
    ``rosout``: the nodes publish their logs on /rosout and the
    recorder records it. ``part``: one side of a run across two machines (:data:`PARTS`,
    :func:`part_nodes`; it needs ``domain_id``). ``controller_state`` False: no controller
    state is published or recorded (contract v1.2, on by default). One
    :class:`DistributedRun`, from start to stop.
    """
    with DistributedRun(config, out_path, realtime=realtime, domain_id=domain_id,
                        timeout_s=timeout_s, progress=progress, profile=profile,
                        runway_source=runway_source, scenario=scenario,
                        plant_options=plant_options, cpu_layout=cpu_layout,
                        cpu_dma_latency_us=cpu_dma_latency_us, law=law, live=live,
                        rosout=rosout, part=part,
                        controller_state=controller_state) as run:
        run.wait()
    return run.outcome


def run_shape(config: SimConfig, law: LawSetup | None) -> tuple[bool, bool, str]:
    """Return (centralised, plant publishes the IMU, law name) of a run of ``law``."""
    if law is None:
        return False, False, 'pid'
    return (bool(law.spec.centralised), bool(law.spec.needs_imu(law.params, config.dt_s)),
            law.name)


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
    """Return the command of the supervisor node (it reads the true /clock).

    ``scenario``: the run's, or None (the controller PC's side of a real-time run).
    """
    from gear_hil.stack.faults import in_topic

    faulted = scenario is not None and '/clock' in scenario.faulted_topics()
    clock = in_topic('/clock') if faulted else '/clock'
    return [sys.executable, '-m', MODULES['supervisor'], *(['--realtime'] if realtime else []),
            '--clock-topic', clock, '--ros-args', '-r', '__node:=gear_hil_supervisor']


def _wait_listening(live: Child, timeout_s: float) -> None:
    """Wait until live_node listens (its log gives the URL), for up to ``timeout_s``.

    Raises GearHilError with the node's last line if it exited first (a port in use).
    """
    from gear_hil.base.errors import GearHilError

    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        code = live.poll()
        text = live.log_path.read_text(errors='replace') if live.log_path.exists() else ''
        if 'live view on ' in text:
            return
        if code is not None:
            last = next((ln for ln in reversed(text.splitlines()) if ln.strip()), '')
            raise GearHilError(f'live_node exited with code {code}: '
                               f'{last.split("] ", 1)[-1] or "no output"}')
        time.sleep(0.05)


def _progress_of(log_path: Path) -> int:
    try:
        lines = log_path.read_text(errors='replace').splitlines()
    except OSError:
        return 0
    for line in reversed(lines):
        if 'progress ' in line:
            return int(line.rsplit('progress ', 1)[1].split('/')[0])
    return 0


def _stop_stage(name: str) -> int:
    """Return when a run's process ``name`` stops: plant 0, recorder 2, supervisor 3, else 1."""
    return {'plant_node': 0, 'recorder_node': 2, 'supervisor': 3}.get(name, 1)


def _check_counts(out_path: Path, n_steps: int, realtime: bool, imu: bool = False,
                  state: bool = False):
    """Return (counts, missing per step topic, surplus per step topic) of a recording.

    ``imu``: the plant published the IMU topics, which are step topics then; ``state``:
    the controllers published their state, likewise.
    """
    from gear_hil.bag.reader import read_run
    from gear_hil.base.errors import RecordingError
    from gear_hil.contract.topics import step_topics

    topics = step_topics(imu, state)
    try:
        counts = dict(read_run(out_path).counts)
    except (RecordingError, OSError):
        return {}, {t: n_steps for t in topics}, {}
    got = {t: counts.get(t, 0) for t in topics}
    # Real time drops nothing by design but must have run every step of the plant.
    lost = {t: n_steps - g for t, g in got.items() if g < n_steps
            and (not realtime or t == '/clock')}
    extra = {t: g - n_steps for t, g in got.items() if g > n_steps and not realtime}
    return counts, lost, extra
