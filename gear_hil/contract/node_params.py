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

"""Parameters of the four nodes, declared once (pure: no rclpy).

Each node declares its class as ROS parameters (gear_hil.contract.ros_params); ``gear-hil run`` and
config/nodes.yaml build the same classes, so a node and its launcher cannot disagree.
"""

from __future__ import annotations

from dataclasses import dataclass
import re
from typing import Any

from gear_control.params import PidParams
from gear_control.safety import SafetyParams
from gear_hil.base.cpus import cpu_list_text, parse_cpu_list
from gear_hil.base.errors import ParameterError
from gear_hil.base.params import param, Params
from gear_hil.contract.conformance_plan import Plan
from gear_sim.emulator import EmulatorParams
from gear_sim.params import AirframeParams, PlantParams
from runway_gen.params import RunwayParams


def cpu_affinity_param() -> Any:
    """Return the ``cpu_affinity`` field every node has (node_util.place applies it)."""
    return param('', 'CPUs every thread of the node runs on, a Linux CPU list such as "0" or '
                 '"0-1,3", or a CPU number, or a list of them (empty: any CPU)',
                 check=parse_cpu_list, coerce=cpu_list_text)


@dataclass(frozen=True)
class PlantNodeParams(Params):
    """plant_node parameters (all read-only)."""

    plant: PlantParams = param(PlantParams(), 'airframe and actuator')
    realtime: bool = param(False, 'step on the wall clock instead of in lockstep')
    dt_s: float = param(0.001, 'fixed step', unit='s', min=1e-6, max=0.1)
    duration_s: float = param(30.0, 'simulated time; the node exits after it', unit='s',
                              min=0.0, min_exclusive=True)
    recorders: int = param(0, 'recorders that must be connected before step 0', min=0)
    viewers: int = param(0, 'other readers of every published topic that must be connected '
                         'before step 0 (live_node of gear-hil run --live)', min=0)
    realtime_priority: int = param(50, 'real time: SCHED_FIFO priority of every thread, the '
                                   'stepping thread one above (at 99, the same; 0: normal '
                                   'scheduling)', min=0, max=99)
    cpu_affinity: str = cpu_affinity_param()
    cpu_dma_latency_us: int = param(-1, 'while the node runs, hold a PM QoS request on '
                                    '/dev/cpu_dma_latency: idle CPUs wake within this '
                                    'latency (0: they poll instead of halting); -1: leave '
                                    "the system's setting", unit='us', min=-1,
                                    max=2_000_000_000)
    start_time_s: float = param(0.0, 'time of the first step (a restarted plant goes on '
                                'from there; rounded to whole steps)', unit='s', min=0.0)
    command_timeout_s: float = param(0.02, 'real time: a valve command stamped longer than '
                                     'this before the step is stale (safe position)',
                                     unit='s', min=0.0, max=10.0)
    controller_timeout_s: float = param(2.0, 'lockstep: wall time a step waits for its runway '
                                        'sample and every valve command', unit='s', min=0.0,
                                        min_exclusive=True, max=3600.0)
    on_controller_loss: str = param('fail', 'lockstep, a controller timed out: fail (exit 1) '
                                    'or passive (that gear at the safe position, go on)',
                                    choices=('fail', 'passive'))
    emulator: EmulatorParams = param(EmulatorParams(), 'hardware emulator: sensor noise, '
                                     'quantisation, latency, dropouts')
    publish_imu: bool = param(False, 'publish the airframe IMU, /gear/<gear>/imu, with each '
                              'strut sample (for a law that needs it: gear-hil run sets it); '
                              "step 0 then waits for each gear's controller and the "
                              'recorders to subscribe to it too')

    def __post_init__(self) -> None:
        super().__post_init__()
        if not round(self.start_time_s / self.dt_s) < round(self.duration_s / self.dt_s):
            raise ParameterError('start_time_s', f'must be a step before duration_s '
                                 f'({self.duration_s:g} s), got {self.start_time_s!r}')


@dataclass(frozen=True)
class ControllerNodeParams(Params):
    """A controller node's parameters besides ``gear``, ``controller`` and the law's own.

    All read-only. The paper's PID adds ``pid`` (:class:`PidNodeParams`); another law
    declares its parameters under ``law.`` (gear_hil.nodes.law_params).
    """

    passive: bool = param(False, 'command the neutral valve (passive gear) at every sample')
    realtime: bool = param(False, 'real-time QoS instead of lockstep')
    dt_s: float = param(0.001, 'control period, equal to the plant step', unit='s',
                        min=1e-6, max=0.1)
    realtime_priority: int = param(50, 'real time: SCHED_FIFO priority of every thread '
                                   '(0: normal scheduling)', min=0, max=99)
    cpu_affinity: str = cpu_affinity_param()
    safety: SafetyParams = param(SafetyParams(), 'input checks and fault recovery '
                                 '(docs/interfaces.md, "Controller safety")')
    command_limit_m: float = param(0.001, "a law's valve commands are clipped to +/- this "
                                   "(gear-hil run sets the plant's spool travel); the PID "
                                   'clips to its own pid.output_limit_m', unit='m',
                                   min=0.0, min_exclusive=True)
    publish_state: bool = param(True, "publish the law's terms on "
                                '/gear/<gear>/controller_state with every valve command '
                                '(contract v1.2; off: one message less per gear and step)')

    def __post_init__(self) -> None:
        super().__post_init__()
        self.safety.check(self.dt_s, 'safety.')


@dataclass(frozen=True)
class PidNodeParams(ControllerNodeParams):
    """pid_node parameters with the paper's PID (``controller`` pid, the default).

    ``pid``'s gains and ``output_limit_m`` are live: writable while the node runs
    (gear_control.live); the rest is read-only.
    """

    pid: PidParams = param(PidParams(), "the gear's PID (defaults: the paper's gains)")


@dataclass(frozen=True)
class RunwayNodeParams(Params):
    """runway_node parameters (all read-only)."""

    runway: RunwayParams = param(RunwayParams(), 'grade, speed, tracks, coherence, seed')
    realtime: bool = param(False, 'real-time QoS instead of lockstep')
    dt_s: float = param(0.001, 'sample time, equal to the plant step', unit='s',
                        min=1e-6, max=0.1)
    duration_s: float = param(30.0, 'samples are published up to this time', unit='s',
                              min=0.0, min_exclusive=True)
    wheelbase_m: float = param(AirframeParams().wheelbase_m, 'a + b, nose to main gears',
                               unit='m', min=0.0, min_exclusive=True)
    lookahead_steps: int = param(200, 'steps published ahead of /clock', min=1, max=900)
    profile_csv: str = param('', 'runway profile CSV (distance_m; elevation_m or nose_m, '
                             'left_main_m, right_main_m) replacing the random runway; '
                             'empty: the random runway. A relative path is taken from the '
                             "node's working directory")
    cpu_affinity: str = cpu_affinity_param()


@dataclass(frozen=True)
class RecorderParams(Params):
    """recorder_node parameters (all read-only)."""

    output_path: str = param('', 'recording to create: FILE.mcap, else a rosbag2 bag folder '
                             '(never overwritten)')
    expected_steps: int = param(0, 'lockstep: finish once every step topic has this many '
                                'messages (0: record until stopped)', min=0)
    imu: bool = param(False, 'record the airframe IMU topics too (the plant publishes them): '
                      'step topics then, waited for before step 0 and counted to the end')
    controller_state: bool = param(False, 'record the controller state topics too (the '
                                   'controllers publish them): step topics then, waited '
                                   'for before step 0 and counted to the end')
    realtime: bool = param(False, 'real-time QoS instead of lockstep')
    rosout: bool = param(False, 'record /rosout (rcl_interfaces/msg/Log) too, logged at the '
                         'simulation time of the newest /clock; nodes publish their logs '
                         'there when started with --ros-args --enable-rosout-logs')
    run_config_json: str = param('{}', 'run configuration, embedded as MCAP metadata')
    flush_period_s: float = param(0.5, 'close the open chunk at least this often (wall)',
                                  unit='s', min=0.01, max=10.0)
    cpu_affinity: str = cpu_affinity_param()


@dataclass(frozen=True)
class LiveParams(Params):
    """live_node parameters (all read-only): the run streamed to Foxglove over WebSocket."""

    host: str = param('127.0.0.1', 'address the WebSocket server listens on (127.0.0.1: this '
                      'machine only; 0.0.0.0: every interface)')
    port: int = param(8765, 'TCP port of the WebSocket server (0: any free port)', min=0,
                      max=65535)
    imu: bool = param(False, 'stream the airframe IMU topics too (the plant publishes them)')
    controller_state: bool = param(True, 'stream the controller state topics too (the '
                                   'controllers publish them, contract v1.2)')
    realtime: bool = param(False, 'real-time run (the subscriptions are best effort either way)')
    backlog_messages: int = param(1024, 'messages queued per client before the oldest are '
                                  'dropped (a slow client loses messages, never slows the run)',
                                  min=1, max=1_000_000)
    cpu_affinity: str = cpu_affinity_param()


def live_url(host: str, port: int) -> str:
    """Return the URL a Foxglove client opens for live_node's server (``ws://host:port``)."""
    host = '127.0.0.1' if host in ('', '0.0.0.0') else host
    return f'ws://[{host}]:{port}' if ':' in host else f'ws://{host}:{port}'


@dataclass(frozen=True)
class FaultNodeParams(Params):
    """fault_node parameters (all read-only)."""

    scenario_yaml: str = param('', 'fault-injection scenario YAML (docs/faults.md); a '
                               "relative path is taken from the node's working directory")
    realtime: bool = param(False, 'real-time QoS instead of lockstep')
    dt_s: float = param(0.001, 'resolution of the delay queue (wall clock), normally the '
                        'plant step', unit='s', min=1e-5, max=0.1)
    cpu_affinity: str = cpu_affinity_param()


def check_node_name(name: str) -> None:
    """Raise ValueError unless ``name`` is empty or a ROS node name (an optional namespace)."""
    if name and not re.fullmatch(r'/?([A-Za-z_][A-Za-z0-9_]*/)*[A-Za-z_][A-Za-z0-9_]*', name):
        raise ValueError(f'not a ROS node name: {name!r} (letters, digits, _ and /)')


@dataclass(frozen=True)
class ConformanceNodeParams(Params):
    """conformance node (the kit of ``gear-hil conformance``) parameters (all read-only)."""

    plan: Plan = param(Plan(), 'timeline, tested gear, valve step and pass/fail limits')
    output_path: str = param('', 'file the collected record is written to at exit (.npz)')
    startup_timeout_s: float = param(30.0, 'give up if no strut sample came by then (wall)',
                                     unit='s', min=0.0, min_exclusive=True)
    lifecycle_node: str = param('', 'a managed (lifecycle) plant: the node the kit configures '
                                'and activates through its change_state service before the '
                                'test, as ros2 lifecycle set does; empty: none',
                                check=check_node_name)
    realtime_priority: int = param(50, 'SCHED_FIFO priority of every thread of the kit, as the '
                                   "controllers' (the kit relays their commands: at normal "
                                   'scheduling a loaded machine delays them); 0: normal '
                                   'scheduling', min=0, max=99)
