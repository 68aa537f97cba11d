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

"""Interface contract v1.2: topic names, types, QoS and message <-> array conversion.

This is the one module that knows how the stack talks over DDS (docs/interfaces.md). The
names (topics and types) live in :mod:`gear_hil.contract.topics` so that analysis can use them
without rclpy; this module re-exports them and adds QoS and conversions.
Every node, the recorder and ``gear-hil simulate --out`` build and read messages here.
Stamps are simulation time, t_k = k dt, in integer nanoseconds.
"""

from __future__ import annotations

from array import array
from typing import Sequence

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from gear_hil.base.gears import GEARS
# diagnostic_updater's naming (node: task), re-exported for the shells.
from gear_hil.base.status import (CENTRAL_SAFETY_TASK, FAULT_TASK, NO_HARDWARE,  # noqa: F401
                                  PARAMETERS_TASK, PLANT_HARDWARE, PLANT_TASK, PROCESSES_TASK,
                                  PUBLISHERS_TASK, RECORDING_TASK, RUNWAY_TASK, SAFETY_TASK,
                                  status_name, task_of)
from gear_hil.contract import cdr
from gear_hil.contract.errors import BadSample, LayoutError
# The contract's names, re-exported: shells need this one module (see the docstring).
from gear_hil.contract.topics import (AIRFRAME_ACCEL, AIRFRAME_STATE, check_gear,  # noqa: F401
                                      CLOCK, controller_state_topic, CONTROLLER_STATE_TOPICS,
                                      DIAGNOSTICS, ERROR, imu_accel, imu_frame,
                                      imu_specific_force, imu_topic, IMU_TOPICS, OK,
                                      recorded_topics, ROSOUT, ROSOUT_ARG, ROSOUT_TYPE, RUNWAY,
                                      STANDARD_GRAVITY_M_PER_S2,
                                      step_of, step_time_ns, STEP_TOPICS, step_topics,
                                      strut_topic, TOPICS, valve_topic, VERSION, WARN)
from gear_sim.model import DOF
from geometry_msgs.msg import AccelStamped
import numpy as np
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState

MESSAGE_TYPES = {'rosgraph_msgs/msg/Clock': Clock, 'sensor_msgs/msg/JointState': JointState,
                 'sensor_msgs/msg/Imu': Imu,
                 'geometry_msgs/msg/AccelStamped': AccelStamped,
                 'diagnostic_msgs/msg/DiagnosticArray': DiagnosticArray}

#: Lockstep: nothing may be lost (reliable, deep queues). Volatile: the plant starts only
#: once every peer is matched (the recorder says so on /diagnostics, RECORDER_READY), and
#: transient-local history would cost every publish about 30 us more (docs/performance.md).
LOCKSTEP_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                          reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.VOLATILE)
#: The /diagnostics status task and message with which the recorder reports that it is
#: matched to a publisher on every step topic (status ``recorder_node: publishers``; its
#: counts are the status ``recorder_node: recording``: one name per status, as
#: diagnostic_updater has it).
RECORDER_READY = (PUBLISHERS_TASK, 'ready')
#: Real time: the same reliable, deep queue (the runway's first refill is a burst);
#: the plant takes the newest command and the sample of its own step by stamp.
REALTIME_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                          reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.VOLATILE)
#: A /rosout reader: rcl's rosout publisher QoS (reliable, transient local, depth 1000), so
#: what a node logged before the reader matched it comes too.
ROSOUT_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                        reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.TRANSIENT_LOCAL)
DIAGNOSTICS_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                             reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.VOLATILE)


def qos(realtime: bool) -> QoSProfile:
    """Return the QoS of the step topics in the given timing mode."""
    return REALTIME_QOS if realtime else LOCKSTEP_QOS


AIRFRAME_JOINTS = list(DOF)


def topic_qos(topic: str, realtime: bool) -> QoSProfile:
    """Return the QoS of ``topic``: diagnostics volatile, step topics by timing mode."""
    return DIAGNOSTICS_QOS if topic == DIAGNOSTICS else qos(realtime)


def _warn_incompatible(node, topic: str):
    def warn(status) -> None:
        node.get_logger().warning(f'{topic}: a peer offers/requests an incompatible QoS '
                                  f'(policy {status.last_policy_kind}); no data flows with it')
    return warn


def publisher_factory(node, realtime: bool):
    """Return ``pub(topic, matched=None)`` creating a contract publisher with its type and QoS.

    Only the incompatible-QoS event is watched (a warning in the log), and the matched
    event when ``matched`` is given (gear_hil.nodes.peers): rclpy's other default event
    handlers cost the executor time on every wake-up.
    """
    def pub(topic: str, matched=None):
        events = PublisherEventCallbacks(incompatible_qos=_warn_incompatible(node, topic),
                                         matched=matched, use_default_callbacks=False)
        return node.create_publisher(MESSAGE_TYPES[TOPICS[topic]], topic,
                                     topic_qos(topic, realtime), event_callbacks=events)
    return pub


#: For a reader that wants only the newest sample (the supervisor's view of /clock): it
#: never holds a backlog, whatever the rate. Compatible with the reliable writers.
NEWEST_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                        reliability=ReliabilityPolicy.BEST_EFFORT,
                        durability=DurabilityPolicy.VOLATILE)
#: For a viewer (live_node, the Foxglove stream): best effort, so no writer resends to it or
#: waits for its acknowledgements, and a viewer that falls behind loses samples instead of
#: holding anything up. Compatible with the reliable writers.
VIEWER_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                        reliability=ReliabilityPolicy.BEST_EFFORT,
                        durability=DurabilityPolicy.VOLATILE)


def subscription_factory(node, realtime: bool, raw: bool = False):
    """Return ``sub(topic, callback, as_topic=None, qos=None, matched=None)``: a subscription.

    The type and QoS are those of contract topic ``as_topic`` (default ``topic``), so a
    relay's input (``/fault_injection/in/clock``) is read as the topic it carries; ``qos``
    replaces the contract QoS. Events as for :func:`publisher_factory`.
    """
    def sub(topic: str, callback, as_topic: str | None = None, qos: QoSProfile | None = None,
            matched=None):
        contract = as_topic or topic
        events = SubscriptionEventCallbacks(incompatible_qos=_warn_incompatible(node, topic),
                                            matched=matched, use_default_callbacks=False)
        return node.create_subscription(MESSAGE_TYPES[TOPICS[contract]], topic, callback,
                                        qos or topic_qos(contract, realtime), raw=raw,
                                        event_callbacks=events)
    return sub


def to_stamp(t_ns: int) -> Time:
    """Integer nanoseconds -> builtin_interfaces/Time."""
    sec, nsec = divmod(int(t_ns), 1_000_000_000)
    return Time(sec=sec, nanosec=nsec)


def from_stamp(stamp: Time) -> int:
    """builtin_interfaces/Time -> integer nanoseconds."""
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def _set_stamp(stamp: Time, t_ns: int) -> None:
    stamp.sec, stamp.nanosec = divmod(int(t_ns), 1_000_000_000)


def _joint_state(t_ns: int, names: Sequence[str], position, velocity=(), effort=()
                 ) -> JointState:
    """Build a JointState (the nodes' hot path uses :data:`RAW` instead)."""
    out = JointState()
    out.name = list(names)
    out.position = array('d', position)
    out.velocity = array('d', velocity)
    out.effort = array('d', effort)
    _set_stamp(out.header.stamp, t_ns)
    return out


def _check(msg: JointState, names: Sequence[str], fields: Sequence[str], what: str) -> None:
    if list(msg.name) != list(names):
        raise ValueError(f'{what}: expected joint names {list(names)}, got {list(msg.name)}')
    for f in fields:
        if len(getattr(msg, f)) != len(names):
            raise ValueError(f'{what}: {f} must have {len(names)} values, '
                             f'got {len(getattr(msg, f))}')


def runway_msg(t_ns: int, elevation_m, rate_m_per_s) -> JointState:
    """/runway/excitation: position ug (m), velocity ug_dot (m/s) under each gear."""
    return _joint_state(t_ns, GEARS, elevation_m, rate_m_per_s)


def runway_arrays(msg: JointState) -> tuple[np.ndarray, np.ndarray]:
    """Return (elevation_m, rate_m_per_s), each (3,), from a runway message."""
    _check(msg, GEARS, ('position', 'velocity'), RUNWAY)
    return np.array(msg.position), np.array(msg.velocity)


def strut_msg(gear: str, t_ns: int, deflection_m: float, rate_m_per_s: float,
              force_n: float) -> JointState:
    """/gear/<gear>/strut: position s (m), velocity s_dot (m/s), effort Q (N)."""
    return _joint_state(t_ns, [check_gear(gear)], [deflection_m], [rate_m_per_s], [force_n])


def strut_values(gear: str, msg: JointState) -> tuple[float, float, float]:
    """Return (s, s_dot, Q) from a strut message of ``gear``."""
    _check(msg, [gear], ('position', 'velocity', 'effort'), strut_topic(gear))
    return msg.position[0], msg.velocity[0], msg.effort[0]


def valve_msg(gear: str, t_ns: int, spool_m: float) -> JointState:
    """/gear/<gear>/valve_cmd: position l (m); the stamp is that of the strut sample."""
    return _joint_state(t_ns, [check_gear(gear)], [spool_m])


def valve_value(gear: str, msg: JointState) -> float:
    """Return the commanded spool displacement l (m)."""
    _check(msg, [gear], ('position',), valve_topic(gear))
    return msg.position[0]


def airframe_state_msg(t_ns: int, position, velocity) -> JointState:
    """/airframe/state: the six DOF, position (m or rad) and velocity."""
    return _joint_state(t_ns, AIRFRAME_JOINTS, position, velocity)


def airframe_state_values(msg: JointState) -> tuple[float, ...]:
    """Return the six positions then the six velocities of an /airframe/state message."""
    _check(msg, AIRFRAME_JOINTS, ('position', 'velocity'), AIRFRAME_STATE)
    return (*msg.position, *msg.velocity)


def accel_msg(t_ns: int, bounce_m_per_s2: float, pitch_rad_per_s2: float,
              roll_rad_per_s2: float) -> AccelStamped:
    """/airframe/accel: linear.z bounce, angular.y pitch, angular.x roll (paper signs)."""
    msg = AccelStamped()
    _set_stamp(msg.header.stamp, t_ns)
    msg.header.frame_id = 'fuselage_cg'
    msg.accel.linear.z = float(bounce_m_per_s2)
    msg.accel.angular.y = float(pitch_rad_per_s2)
    msg.accel.angular.x = float(roll_rad_per_s2)
    return msg


def accel_values(msg: AccelStamped) -> tuple[float, float, float]:
    """Return (bounce, pitch, roll) accelerations of an /airframe/accel message."""
    if msg.header.frame_id != 'fuselage_cg':
        raise ValueError(f'{AIRFRAME_ACCEL}: expected frame_id fuselage_cg, got '
                         f'{msg.header.frame_id!r}')
    a = msg.accel
    return a.linear.z, a.angular.y, a.angular.x


def imu_msg(gear: str, t_ns: int, accel_m_per_s2: float) -> Imu:
    """/gear/<gear>/imu: linear_acceleration.z = a + g (specific force, REP 145).

    Frame ``<gear>_attachment``; orientation and angular velocity are marked unknown
    (covariance element 0 = -1; orientation the identity), x and y of the acceleration are
    0 (the model has no surge or sway) and its covariance unknown (zeros).
    """
    msg = Imu()
    _set_stamp(msg.header.stamp, t_ns)
    msg.header.frame_id = imu_frame(gear)
    msg.orientation.w = 1.0
    msg.orientation_covariance[0] = -1.0
    msg.angular_velocity_covariance[0] = -1.0
    msg.linear_acceleration.z = imu_specific_force(float(accel_m_per_s2))
    return msg


def imu_value(gear: str, msg: Imu) -> float:
    """Return the attachment acceleration (m/s^2, up, gravity removed) of an IMU message."""
    if msg.header.frame_id != imu_frame(gear):
        raise ValueError(f'{imu_topic(gear)}: expected frame_id {imu_frame(gear)}, got '
                         f'{msg.header.frame_id!r}')
    return imu_accel(msg.linear_acceleration.z)


def controller_state_msg(gear: str, t_ns: int, names: Sequence[str],
                         values: Sequence[float]) -> JointState:
    """/gear/<gear>/controller_state: name = the law's term names, position = their values.

    The stamp is that of the strut sample answered (the valve command's); the nodes'
    hot path uses :func:`controller_state_raw` instead.
    """
    check_gear(gear)
    if len(values) != len(names):
        raise ValueError(f'{controller_state_topic(gear)}: {len(names)} names, '
                         f'{len(values)} values')
    return _joint_state(t_ns, names, values)


def controller_state_values(gear: str, names: Sequence[str], msg: JointState
                            ) -> tuple[float, ...]:
    """Return the values of a controller state message with these term names."""
    topic = controller_state_topic(gear)
    _check(msg, names, ('position',), topic)
    if len(msg.velocity) or len(msg.effort):
        raise ValueError(f'{topic}: velocity and effort must be empty')
    return tuple(msg.position)


def controller_state_raw(gear: str, names: Sequence[str]) -> RawTopic:
    """Return the raw codec of /gear/<gear>/controller_state with these term names."""
    names = tuple(names)
    return RawTopic(controller_state_topic(gear), cdr.controller_state(gear, names),
                    lambda m: controller_state_values(gear, names, m))


def values_or_none(convert, *args):
    """Return ``convert(*args)`` (a ``*_values`` function), or None for a bad layout."""
    try:
        return convert(*args)
    except ValueError:
        return None


def clock_msg(t_ns: int) -> Clock:
    """/clock at t_ns."""
    msg = Clock()
    _set_stamp(msg.clock, t_ns)
    return msg


def diagnostics_msg(t_ns: int, name: str, level: int, message: str,
                    values: dict[str, object] | None = None,
                    hardware_id: str = NO_HARDWARE) -> DiagnosticArray:
    """Return a one-status /diagnostics message (level: DiagnosticStatus.OK/WARN/ERROR).

    ``name`` is diagnostic_updater's ``'<node>: <task>'`` (:func:`status_name`);
    ``hardware_id`` the device it is about (a gear's name, the airframe), ``'none'`` if none.
    """
    status = DiagnosticStatus(level=bytes([level]), name=name, message=message,
                              hardware_id=hardware_id)
    status.values = [KeyValue(key=k, value=str(v)) for k, v in (values or {}).items()]
    msg = DiagnosticArray(status=[status])
    msg.header.stamp = to_stamp(t_ns)
    return msg


#: The named signals of /airframe/state: positions, then velocities, in AIRFRAME_JOINTS order.
_STATE_SIGNALS = ('bounce_m', 'pitch_rad', 'roll_rad', 'nose_unsprung_m', 'left_main_unsprung_m',
                  'right_main_unsprung_m', 'bounce_velocity_m_per_s', 'pitch_velocity_rad_per_s',
                  'roll_velocity_rad_per_s', 'nose_unsprung_velocity_m_per_s',
                  'left_main_unsprung_velocity_m_per_s', 'right_main_unsprung_velocity_m_per_s')


def airframe_messages(t_ns: int, signals: dict[str, float]) -> tuple[JointState, AccelStamped]:
    """/airframe/state and /airframe/accel of one sample (named signals at t_k)."""
    return (airframe_state_msg(t_ns, [signals[n] for n in _STATE_SIGNALS[:6]],
                               [signals[n] for n in _STATE_SIGNALS[6:]]),
            accel_msg(t_ns, signals['bounce_accel_m_per_s2'], signals['pitch_accel_rad_per_s2'],
                      signals['roll_accel_rad_per_s2']))


# The IMU message's 37 float64 values (cdr.IMU_VALUES order) for one vertical acceleration.
_IMU_UNKNOWN = (-1.0,) + (0.0,) * 8           # REP 145: no estimate of this field
_IMU_HEAD = (0.0, 0.0, 0.0, 1.0) + _IMU_UNKNOWN + (0.0, 0.0, 0.0) + _IMU_UNKNOWN + (0.0, 0.0)
_IMU_TAIL = (0.0,) * 9                        # covariance all zero: not known
_IMU_Z = len(_IMU_HEAD)                       # index of linear_acceleration.z


def _imu_values(accel_m_per_s2: float) -> tuple[float, ...]:
    return _IMU_HEAD + (imu_specific_force(float(accel_m_per_s2)),) + _IMU_TAIL


class RawTopic:
    """One per-step topic as raw CDR bytes: the nodes' hot path, no message objects.

    ``encode`` packs the contract's fixed layout (gear_hil.contract.cdr); ``decode``
    returns ``(stamp_ns, values)``, the layout's float64 values in order. Bytes of another
    valid layout (a frame_id, a big-endian writer) are read by rclpy's deserialiser. A
    message that breaks the contract raises :class:`BadSample`: with its stamp if it is a
    message of the type with wrong names or lengths, without one if it is no message of
    the type at all.
    """

    def __init__(self, topic: str, layout: cdr.FixedLayout, values_of):
        self.topic, self.layout, self._values_of = topic, layout, values_of
        self.msg_type = MESSAGE_TYPES[TOPICS[topic]]

    def encode(self, t_ns: int, values: Sequence[float] = ()) -> bytes:
        """Return the CDR bytes of the message stamped ``t_ns`` carrying ``values``."""
        return self.layout.encode(t_ns, values)

    def decode(self, data: bytes) -> tuple[int, tuple[float, ...]]:
        """Return (stamp in ns, values); raise BadSample for a message off the contract."""
        try:
            return self._from_layout(*self.layout.decode(data))
        except LayoutError:
            pass
        try:
            msg = deserialize_message(bytes(data), self.msg_type)
        except RuntimeError:
            raise BadSample(f'{self.topic}: {len(data)} bytes that are not a '
                            f'{TOPICS[self.topic]}') from None
        t_ns = from_stamp(msg.clock if self.msg_type is Clock else msg.header.stamp)
        try:
            return t_ns, tuple(map(float, self._values_of(msg)))
        except ValueError as exc:
            raise BadSample(str(exc), t_ns) from None

    @staticmethod
    def _from_layout(t_ns: int, values: tuple[float, ...]) -> tuple[int, tuple[float, ...]]:
        return t_ns, values


class ImuRawTopic(RawTopic):
    """/gear/<gear>/imu as raw CDR: one value, the attachment acceleration (gravity removed).

    ``encode(t_ns, (a,))`` writes the 37 float64 fields of :func:`imu_msg`; ``decode``
    returns ``(t_ns, (z - g,))`` of any IMU message in the gear's frame, whatever its
    other fields hold (a rig's IMU fills them).
    """

    def encode(self, t_ns: int, values: Sequence[float] = ()) -> bytes:
        """Return the CDR bytes of the IMU message stamped ``t_ns`` for ``values = (a,)``."""
        if len(values) != 1:
            raise ValueError(f'{self.topic}: expected 1 value, got {len(values)}')
        return self.layout.encode(t_ns, _imu_values(values[0]))

    @staticmethod
    def _from_layout(t_ns: int, values: tuple[float, ...]) -> tuple[int, tuple[float, ...]]:
        return t_ns, (imu_accel(values[_IMU_Z]),)


def _runway_values(msg: JointState) -> tuple[float, ...]:
    elevation, rate = runway_arrays(msg)
    return (*elevation, *rate)


def _accel_layout_values(msg: AccelStamped) -> tuple[float, ...]:
    accel_values(msg)  # checks the frame
    lin, ang = msg.accel.linear, msg.accel.angular
    return lin.x, lin.y, lin.z, ang.x, ang.y, ang.z


#: The raw codec of every per-step topic of fixed names (STEP_TOPICS and IMU_TOPICS; a
#: controller state topic's names are its law's: :func:`controller_state_raw`).
RAW: dict[str, RawTopic] = {
    CLOCK: RawTopic(CLOCK, cdr.CLOCK, lambda m: ()),
    RUNWAY: RawTopic(RUNWAY, cdr.runway(), _runway_values),
    **{strut_topic(g): RawTopic(strut_topic(g), cdr.strut(g),
                                lambda m, g=g: strut_values(g, m)) for g in GEARS},
    **{valve_topic(g): RawTopic(valve_topic(g), cdr.valve(g),
                                lambda m, g=g: (valve_value(g, m),)) for g in GEARS},
    AIRFRAME_STATE: RawTopic(AIRFRAME_STATE, cdr.airframe_state(), airframe_state_values),
    AIRFRAME_ACCEL: RawTopic(AIRFRAME_ACCEL, cdr.ACCEL, _accel_layout_values),
    **{imu_topic(g): ImuRawTopic(imu_topic(g), cdr.imu(g), lambda m, g=g: (imu_value(g, m),))
       for g in GEARS},
}


def raw_or_none(topic: str, data: bytes) -> tuple[int | None, tuple[float, ...] | None]:
    """Return ``RAW[topic].decode(data)``; for a message off the contract (its stamp, None).

    The stamp is None too when the bytes are no message of the topic's type at all.
    """
    try:
        return RAW[topic].decode(data)
    except BadSample as bad:
        return bad.stamp_ns, None


def airframe_raw(t_ns: int, signals: dict[str, float]) -> tuple[bytes, bytes]:
    """/airframe/state and /airframe/accel of one sample as raw CDR (as airframe_messages)."""
    state = RAW[AIRFRAME_STATE].encode(t_ns, [signals[n] for n in _STATE_SIGNALS])
    accel = RAW[AIRFRAME_ACCEL].encode(t_ns, (
        0.0, 0.0, signals['bounce_accel_m_per_s2'], signals['roll_accel_rad_per_s2'],
        signals['pitch_accel_rad_per_s2'], 0.0))
    return state, accel
