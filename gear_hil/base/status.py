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

"""/diagnostics status names and values as diagnostic_updater makes them (pure).

diagnostic_updater names each status ``<node name>: <task>`` (``plant_node: step loop``,
``pid_nose: safety``) and gives it the hardware it is about (``hardware_id``; ``none`` for
a process that drives none). gear_hil's nodes name theirs with their own node name, so a
node started under another name (``-r __node:=...``) reports under that name; readers that
look for a task match it with :func:`task_of`. Rates are reported with the keys of
diagnostic_updater's FrequencyStatus (:func:`frequency_values`).
"""

from __future__ import annotations

__all__ = ['CENTRAL_SAFETY_TASK', 'FAULT_TASK', 'NO_HARDWARE', 'PARAMETERS_TASK',
           'PLANT_HARDWARE', 'PLANT_TASK', 'PROCESSES_TASK', 'PUBLISHERS_TASK', 'RECORDING_TASK',
           'RUNWAY_TASK', 'SAFETY_TASK', 'frequency_values', 'node_of', 'status_name', 'task_of']

#: The plant's periodic status: steps, command guard, real-time timing.
PLANT_TASK = 'step loop'
#: A controller's input checks, faults and recovery (pid_node: one gear).
SAFETY_TASK = 'safety'
#: The central controller's status of one gear: ``'<gear> safety'``.
CENTRAL_SAFETY_TASK = '{gear} safety'
#: runway_node: the excitation samples it has published.
RUNWAY_TASK = 'excitation'
#: recorder_node: what is recorded (counts per topic).
RECORDING_TASK = 'recording'
#: recorder_node: whether every step topic has a publisher (message ``ready``).
PUBLISHERS_TASK = 'publishers'
#: fault_node: the faults it injects.
FAULT_TASK = 'fault injection'
#: A controller's live parameter changes (``ros2 param set``; gear_hil.nodes.live_params).
PARAMETERS_TASK = 'parameters'
#: gear-hil run's supervisor: process starts, kills, restarts and exits.
PROCESSES_TASK = 'processes'
#: diagnostic_updater's hardware_id for a status about no hardware.
NO_HARDWARE = 'none'
#: The plant_node's hardware: the simulated airframe (a rig bridge names its rig).
PLANT_HARDWARE = 'gear_sim simulated airframe'

_SEP = ': '


def status_name(node: str, task: str) -> str:
    """Return diagnostic_updater's status name ``'<node>: <task>'``."""
    return f'{node}{_SEP}{task}'


def task_of(name: str) -> str:
    """Return the task of a status name (``''`` for a name not in ``node: task`` form)."""
    _, sep, task = name.partition(_SEP)
    return task if sep else ''


def node_of(name: str) -> str:
    """Return the node of a status name (the whole name if not in ``node: task`` form)."""
    return name.partition(_SEP)[0]


def frequency_values(events_in_window: int, events_since_startup: int, window_s: float,
                     target_hz: float | None = None) -> dict[str, str]:
    """Return diagnostic_updater FrequencyStatus's key/value pairs of a measured rate.

    The keys and number formats are FrequencyStatus's (``%d``, ``%f``): events in the
    window, since start-up, the window's duration (s), the actual frequency (Hz, 0 for an
    empty window) and, when given, the target frequency (Hz; FrequencyStatus shows it when
    its minimum and maximum are one value).
    """
    freq = events_in_window / window_s if window_s > 0 else 0.0
    out = {'Events in window': '%d' % events_in_window,
           'Events since startup': '%d' % events_since_startup,
           'Duration of window (s)': '%f' % window_s,
           'Actual frequency (Hz)': '%f' % freq}
    if target_hz is not None:
        out['Target frequency (Hz)'] = '%f' % target_hz
    return out
