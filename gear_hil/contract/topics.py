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

"""Interface contract v1.2, the names: topics and their ROS types (pure: no rclpy).

:mod:`gear_hil.contract.messages` adds QoS and message conversion; docs/interfaces.md documents it.
"""

from __future__ import annotations

from gear_hil.base.gears import check_gear, GEARS, SAFE_VALVE_M
from gear_hil.base.steps import step_of, step_time_ns

# The gear names and the step clock belong to the contract too (every topic and stamp uses
# them); they are defined in gear_hil.base, where the cores read them.
__all__ = ['AIRFRAME_ACCEL', 'AIRFRAME_STATE', 'CLOCK', 'CONTROLLER_STATE_TOPICS',
           'DIAGNOSTICS', 'ERROR', 'GEARS', 'IMU_TOPICS', 'OK', 'ROSOUT', 'ROSOUT_ARG',
           'ROSOUT_TYPE', 'RUNWAY', 'SAFE_VALVE_M', 'STANDARD_GRAVITY_M_PER_S2', 'STEP_TOPICS',
           'TOPICS', 'VERSION', 'WARN', 'check_gear', 'imu_accel', 'recorded_topics',
           'step_topics',
           'imu_frame', 'imu_specific_force', 'imu_topic', 'step_of', 'step_time_ns',
           'controller_state_topic', 'strut_topic', 'valve_topic']

#: The contract's version: 1.1 added the optional airframe IMU topics (/gear/<gear>/imu),
#: 1.2 the optional controller state topics (/gear/<gear>/controller_state).
VERSION = '1.2'
RUNWAY = '/runway/excitation'
AIRFRAME_STATE = '/airframe/state'
AIRFRAME_ACCEL = '/airframe/accel'
CLOCK = '/clock'
DIAGNOSTICS = '/diagnostics'
#: ROS 2's log topic: not a contract topic; recorded when a run turns it on (``--rosout``).
ROSOUT = '/rosout'
ROSOUT_TYPE = 'rcl_interfaces/msg/Log'
#: The ROS argument (after ``--ros-args``) that turns a gear_hil node's /rosout publisher on.
ROSOUT_ARG = '--enable-rosout-logs'


def strut_topic(gear: str) -> str:
    """Return ``/gear/<gear>/strut``."""
    return f'/gear/{check_gear(gear)}/strut'


def valve_topic(gear: str) -> str:
    """Return ``/gear/<gear>/valve_cmd``."""
    return f'/gear/{check_gear(gear)}/valve_cmd'


def imu_topic(gear: str) -> str:
    """Return ``/gear/<gear>/imu`` (contract v1.1, published only when asked)."""
    return f'/gear/{check_gear(gear)}/imu'


def controller_state_topic(gear: str) -> str:
    """Return ``/gear/<gear>/controller_state`` (contract v1.2: the law's internal terms)."""
    return f'/gear/{check_gear(gear)}/controller_state'


def imu_frame(gear: str) -> str:
    """Return the IMU's frame_id, ``<gear>_attachment``: the gear's attachment point."""
    return f'{check_gear(gear)}_attachment'


#: g0 (m/s^2). The IMU reports specific force, as REP 145 says an accelerometer does: at
#: rest its z axis (up) reads +g. The contract's attachment acceleration is the departure
#: from static equilibrium (the model's), so z = a + g on the wire and a = z - g read back.
STANDARD_GRAVITY_M_PER_S2 = 9.80665


def imu_specific_force(accel_m_per_s2):
    """Return linear_acceleration.z for the attachment acceleration (m/s^2, up): a + g."""
    return accel_m_per_s2 + STANDARD_GRAVITY_M_PER_S2


def imu_accel(specific_force_m_per_s2):
    """Return the attachment acceleration (m/s^2, up) of an IMU's z reading: z - g.

    The offline simulator gives a law ``imu_accel(imu_specific_force(a))``, what a
    controller reads over DDS, so both see the same bits.
    """
    return specific_force_m_per_s2 - STANDARD_GRAVITY_M_PER_S2


#: topic -> ROS type name, for every contract topic.
TOPICS: dict[str, str] = {
    CLOCK: 'rosgraph_msgs/msg/Clock',
    RUNWAY: 'sensor_msgs/msg/JointState',
    **{strut_topic(g): 'sensor_msgs/msg/JointState' for g in GEARS},
    **{valve_topic(g): 'sensor_msgs/msg/JointState' for g in GEARS},
    **{imu_topic(g): 'sensor_msgs/msg/Imu' for g in GEARS},
    **{controller_state_topic(g): 'sensor_msgs/msg/JointState' for g in GEARS},
    AIRFRAME_STATE: 'sensor_msgs/msg/JointState',
    AIRFRAME_ACCEL: 'geometry_msgs/msg/AccelStamped',
    DIAGNOSTICS: 'diagnostic_msgs/msg/DiagnosticArray',
}
#: The airframe IMU topics: one message per step when the plant publishes them (a law
#: that needs the IMU; plant_node's ``publish_imu``), none otherwise.
IMU_TOPICS = tuple(imu_topic(g) for g in GEARS)
#: The controller state topics (v1.2): one message per answered strut sample when the
#: controllers publish them (their ``publish_state``, on by default), none otherwise.
CONTROLLER_STATE_TOPICS = tuple(controller_state_topic(g) for g in GEARS)
_OPTIONAL = IMU_TOPICS + CONTROLLER_STATE_TOPICS
#: Topics with exactly one message per step in lockstep (the optional ones when published).
STEP_TOPICS = tuple(t for t in TOPICS if t != DIAGNOSTICS and t not in _OPTIONAL)


def step_topics(imu: bool = False, state: bool = False) -> tuple[str, ...]:
    """Return the topics with one message per step: the IMU topics too with ``imu``.

    ``state``: the controller state topics too.
    """
    return STEP_TOPICS + (IMU_TOPICS if imu else ()) + (CONTROLLER_STATE_TOPICS if state else ())


def recorded_topics(imu: bool = False, state: bool = False) -> tuple[str, ...]:
    """Return the topics a recording holds, in table order.

    The IMU topics only with ``imu``, the controller state topics only with ``state``.
    """
    return tuple(t for t in TOPICS if (imu or t not in IMU_TOPICS)
                 and (state or t not in CONTROLLER_STATE_TOPICS))


#: /diagnostics levels (diagnostic_msgs/DiagnosticStatus OK, WARN, ERROR), for the pure
#: modules; gear_hil.contract.messages re-exports them (a test checks them against the message).
OK, WARN, ERROR = 0, 1, 2
