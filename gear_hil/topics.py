"""Interface contract v1, the names: topics and their ROS types (pure: no rclpy).

:mod:`gear_hil.interfaces` adds QoS and message conversion; docs/interfaces.md documents it.
"""

from __future__ import annotations

from gear_sim.params import GEARS

__all__ = ['AIRFRAME_ACCEL', 'AIRFRAME_STATE', 'CLOCK', 'DIAGNOSTICS', 'GEARS', 'RUNWAY',
           'SAFE_VALVE_M', 'STEP_TOPICS', 'TOPICS', 'VERSION', 'check_gear', 'strut_topic',
           'valve_topic']

VERSION = 1
RUNWAY = '/runway/excitation'
AIRFRAME_STATE = '/airframe/state'
AIRFRAME_ACCEL = '/airframe/accel'
CLOCK = '/clock'
DIAGNOSTICS = '/diagnostics'

#: The valve's safe position (m): the neutral spool, i.e. no active force, the passive
#: gear. A controller that loses or distrusts its strut data commands it, and a plant
#: drives a gear at it when that gear's command is missing, stale or non-finite.
SAFE_VALVE_M = 0.0


def strut_topic(gear: str) -> str:
    """Return ``/gear/<gear>/strut``."""
    return f'/gear/{check_gear(gear)}/strut'


def valve_topic(gear: str) -> str:
    """Return ``/gear/<gear>/valve_cmd``."""
    return f'/gear/{check_gear(gear)}/valve_cmd'


def check_gear(gear: str) -> str:
    """Return ``gear`` if it is one of GEARS, else raise ValueError."""
    if gear not in GEARS:
        raise ValueError(f'unknown gear {gear!r} (expected one of {", ".join(GEARS)})')
    return gear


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
#: modules; gear_hil.interfaces re-exports them (a test checks them against the message).
OK, WARN, ERROR = 0, 1, 2


def step_time_ns(k: int, dt_s: float) -> int:
    """Stamp of step k: round(k dt) in nanoseconds (exact for dt a whole number of ns)."""
    return int(round(k * dt_s * 1e9))


def step_of(t_ns: int, dt_s: float) -> int:
    """Step index of a stamp: the inverse of :func:`step_time_ns`."""
    return int(round(t_ns / (dt_s * 1e9)))
