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

"""Interface contract v1, the names: topics and their ROS types (pure: no rclpy).

:mod:`gear_hil.contract.messages` adds QoS and message conversion; docs/interfaces.md documents it.
"""

from __future__ import annotations

from gear_hil.base.gears import check_gear, GEARS, SAFE_VALVE_M
from gear_hil.base.steps import step_of, step_time_ns

# The gear names and the step clock belong to the contract too (every topic and stamp uses
# them); they are defined in gear_hil.base, where the cores read them.
__all__ = ['AIRFRAME_ACCEL', 'AIRFRAME_STATE', 'CLOCK', 'DIAGNOSTICS', 'ERROR', 'GEARS', 'OK',
           'RUNWAY', 'SAFE_VALVE_M', 'STEP_TOPICS', 'TOPICS', 'VERSION', 'WARN', 'check_gear',
           'step_of', 'step_time_ns', 'strut_topic', 'valve_topic']

VERSION = 1
RUNWAY = '/runway/excitation'
AIRFRAME_STATE = '/airframe/state'
AIRFRAME_ACCEL = '/airframe/accel'
CLOCK = '/clock'
DIAGNOSTICS = '/diagnostics'


def strut_topic(gear: str) -> str:
    """Return ``/gear/<gear>/strut``."""
    return f'/gear/{check_gear(gear)}/strut'


def valve_topic(gear: str) -> str:
    """Return ``/gear/<gear>/valve_cmd``."""
    return f'/gear/{check_gear(gear)}/valve_cmd'


#: topic -> ROS type name, for every contract topic.
TOPICS: dict[str, str] = {
    CLOCK: 'rosgraph_msgs/msg/Clock',
    RUNWAY: 'sensor_msgs/msg/JointState',
    **{strut_topic(g): 'sensor_msgs/msg/JointState' for g in GEARS},
    **{valve_topic(g): 'sensor_msgs/msg/JointState' for g in GEARS},
    AIRFRAME_STATE: 'sensor_msgs/msg/JointState',
    AIRFRAME_ACCEL: 'geometry_msgs/msg/AccelStamped',
    DIAGNOSTICS: 'diagnostic_msgs/msg/DiagnosticArray',
}
#: Topics with exactly one message per step in lockstep.
STEP_TOPICS = tuple(t for t in TOPICS if t != DIAGNOSTICS)

#: /diagnostics levels (diagnostic_msgs/DiagnosticStatus OK, WARN, ERROR), for the pure
#: modules; gear_hil.contract.messages re-exports them (a test checks them against the message).
OK, WARN, ERROR = 0, 1, 2
