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

"""Tests of gear_hil.contract.messages: QoS, factories and message <-> array conversion."""

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from gear_hil.contract import messages as itf, topics
from geometry_msgs.msg import AccelStamped
import numpy as np
import pytest
from rclpy.qos import DurabilityPolicy, HistoryPolicy, ReliabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState

GEARS = ('nose', 'left_main', 'right_main')
DOF = ['bounce', 'pitch', 'roll', 'nose_unsprung', 'left_main_unsprung',
       'right_main_unsprung']
T_NS = 12_345_678_901_234  # 12345 s and some ns
CLASSES = {'/clock': Clock, '/runway/excitation': JointState, '/airframe/state': JointState,
           '/airframe/accel': AccelStamped, '/diagnostics': DiagnosticArray,
           **{f'/gear/{g}/{kind}': JointState for g in GEARS for kind in ('strut', 'valve_cmd')},
           **{f'/gear/{g}/imu': Imu for g in GEARS},
           **{f'/gear/{g}/controller_state': JointState for g in GEARS}}


def _wire(msg):
    """Serialise and deserialise ``msg`` (what a subscriber gets)."""
    return deserialize_message(serialize_message(msg), type(msg))


def _joint(names, position=(), velocity=(), effort=(), t_ns=0):
    msg = JointState(name=list(names), position=list(position), velocity=list(velocity),
                     effort=list(effort))
    msg.header.stamp = itf.to_stamp(t_ns)
    return msg


# -- names re-exported ----------------------------------------------------------------------

def test_reexports_the_names_of_topics():
    assert itf.TOPICS is topics.TOPICS
    assert itf.STEP_TOPICS is topics.STEP_TOPICS
    assert (itf.RUNWAY, itf.CLOCK, itf.DIAGNOSTICS, itf.AIRFRAME_STATE, itf.AIRFRAME_ACCEL) == (
        '/runway/excitation', '/clock', '/diagnostics', '/airframe/state', '/airframe/accel')
    assert itf.VERSION == '1.2'
    assert itf.IMU_TOPICS is topics.IMU_TOPICS


def test_message_types_cover_every_contract_type():
    assert set(itf.MESSAGE_TYPES) == set(topics.TOPICS.values())
    for topic, type_name in topics.TOPICS.items():
        assert itf.MESSAGE_TYPES[type_name] is CLASSES[topic]


def test_airframe_joints_are_the_six_dof():
    assert itf.AIRFRAME_JOINTS == DOF


# -- stamps -----------------------------------------------------------------------------------

@pytest.mark.parametrize('t_ns', [0, 1, 999_999_999, 1_000_000_000, T_NS,
                                  1_700_000_000_123_456_789,   # a wall-clock epoch time
                                  (2**31 - 1) * 1_000_000_000 + 999_999_999])  # int32 sec max
def test_to_stamp_from_stamp_exact(t_ns):
    stamp = itf.to_stamp(t_ns)
    assert isinstance(stamp, Time)
    assert stamp.sec == t_ns // 1_000_000_000
    assert stamp.nanosec == t_ns % 1_000_000_000
    assert 0 <= stamp.nanosec < 1_000_000_000
    assert itf.from_stamp(stamp) == t_ns
    assert itf.from_stamp(_wire(stamp)) == t_ns
    assert isinstance(itf.from_stamp(stamp), int)


def test_to_stamp_accepts_numpy_integers():
    stamp = itf.to_stamp(np.int64(T_NS))
    assert (stamp.sec, stamp.nanosec) == (12_345, 678_901_234)


def test_negative_time_keeps_nanosec_in_range():
    stamp = itf.to_stamp(-1)
    assert (stamp.sec, stamp.nanosec) == (-1, 999_999_999)
    assert itf.from_stamp(stamp) == -1


def test_step_time_ns_exact_for_1_ms_up_to_10_million_steps():
    # the same IEEE operations as the scalar function, for every k, a million at a time
    for start in range(0, 10_000_001, 1_000_000):
        k = np.arange(start, min(start + 1_000_000, 10_000_001), dtype=np.int64)
        assert np.array_equal(np.rint(k * 0.001 * 1e9).astype(np.int64), k * 1_000_000)
    for kk in [*range(0, 5000), *range(0, 10_000_001, 9973), 9_999_999, 10_000_000]:
        t = itf.step_time_ns(kk, 0.001)
        assert t == kk * 1_000_000
        assert isinstance(t, int)


@pytest.mark.parametrize('dt_s, step_ns', [(0.0005, 500_000), (0.002, 2_000_000),
                                           (1e-4, 100_000), (0.01, 10_000_000)])
def test_step_time_ns_exact_for_other_whole_ns_steps(dt_s, step_ns):
    for k in [0, 1, 2, 3, 7, 29, 43, 1000, 123_457, 1_000_000]:
        assert itf.step_time_ns(k, dt_s) == k * step_ns


# -- QoS --------------------------------------------------------------------------------------

def _policies(q):
    return q.history, q.depth, q.reliability, q.durability


def test_lockstep_qos_is_reliable_volatile_keep_last_1000():
    assert _policies(itf.LOCKSTEP_QOS) == (HistoryPolicy.KEEP_LAST, 1000,
                                           ReliabilityPolicy.RELIABLE,
                                           DurabilityPolicy.VOLATILE)
    assert itf.qos(False) is itf.LOCKSTEP_QOS


def test_realtime_qos_is_reliable_volatile():
    q = itf.REALTIME_QOS
    assert q.reliability == ReliabilityPolicy.RELIABLE
    assert q.durability == DurabilityPolicy.VOLATILE
    assert q.history == HistoryPolicy.KEEP_LAST and q.depth >= 1
    assert itf.qos(True) is itf.REALTIME_QOS


def test_diagnostics_qos_is_reliable_volatile():
    q = itf.DIAGNOSTICS_QOS
    assert q.reliability == ReliabilityPolicy.RELIABLE
    assert q.durability == DurabilityPolicy.VOLATILE
    assert q.history == HistoryPolicy.KEEP_LAST and q.depth >= 1


@pytest.mark.parametrize('realtime', [False, True])
def test_topic_qos(realtime):
    for topic in topics.STEP_TOPICS:
        assert itf.topic_qos(topic, realtime) is itf.qos(realtime)
    assert itf.topic_qos(topics.DIAGNOSTICS, realtime) is itf.DIAGNOSTICS_QOS


# -- factories --------------------------------------------------------------------------------

class FakeNode:
    """A node stand-in that records its create_publisher and create_subscription calls."""

    def __init__(self):
        self.calls = []

    def create_publisher(self, msg_type, topic, qos_profile, **kwargs):
        self.calls.append(('pub', msg_type, topic, qos_profile, kwargs))
        return ('publisher', topic)

    def create_subscription(self, msg_type, topic, callback, qos_profile, **kwargs):
        self.calls.append(('sub', msg_type, topic, qos_profile, {'callback': callback,
                                                                 **kwargs}))
        return ('subscription', topic)


@pytest.mark.parametrize('realtime', [False, True])
def test_publisher_factory_uses_contract_type_and_qos(realtime):
    node = FakeNode()
    pub = itf.publisher_factory(node, realtime)
    for topic in topics.TOPICS:
        assert pub(topic) == ('publisher', topic)
    assert [c[2] for c in node.calls] == list(topics.TOPICS)
    for kind, msg_type, topic, qos, kwargs in node.calls:
        assert kind == 'pub'
        assert msg_type is CLASSES[topic]
        assert qos is itf.topic_qos(topic, realtime)
        events = kwargs['event_callbacks']
        assert events.incompatible_qos is not None and not events.use_default_callbacks


@pytest.mark.parametrize('realtime, raw', [(False, False), (True, False), (False, True)])
def test_subscription_factory_uses_contract_type_qos_and_callback(realtime, raw):
    node = FakeNode()
    sub = itf.subscription_factory(node, realtime, raw=raw)
    callbacks = {t: (lambda m, t=t: t) for t in topics.TOPICS}
    for topic in topics.TOPICS:
        assert sub(topic, callbacks[topic]) == ('subscription', topic)
    assert len(node.calls) == len(topics.TOPICS)
    for kind, msg_type, topic, qos, kwargs in node.calls:
        assert kind == 'sub'
        assert msg_type is CLASSES[topic]
        assert qos is itf.topic_qos(topic, realtime)
        assert kwargs['callback'] is callbacks[topic]
        assert kwargs['raw'] is raw
        assert kwargs['event_callbacks'].incompatible_qos is not None


def test_factories_watch_the_matched_event_only_when_asked():
    node = FakeNode()

    def matched(info):
        return info

    itf.publisher_factory(node, False)(itf.CLOCK)
    itf.publisher_factory(node, False)(itf.CLOCK, matched=matched)
    itf.subscription_factory(node, False)(itf.CLOCK, print)
    itf.subscription_factory(node, False)(itf.CLOCK, print, matched=matched)
    events = [kwargs['event_callbacks'] for *_, kwargs in node.calls]
    assert [e.matched for e in events] == [None, matched, None, matched]
    assert all(e.incompatible_qos is not None and not e.use_default_callbacks for e in events)


def test_factories_refuse_a_topic_outside_the_contract():
    node = FakeNode()
    with pytest.raises(KeyError):
        itf.publisher_factory(node, False)('/gear/tail/strut')
    with pytest.raises(KeyError):
        itf.subscription_factory(node, False)('/chatter', print)
    assert node.calls == []


# -- runway -----------------------------------------------------------------------------------

def test_runway_round_trip():
    elev = np.array([0.0123, -0.00456, 7.5e-5])
    rate = np.array([-0.25, 0.125, 3.0e-3])
    msg = itf.runway_msg(T_NS, elev, rate)
    assert isinstance(msg, JointState)
    assert list(msg.name) == list(GEARS)
    assert itf.from_stamp(msg.header.stamp) == T_NS
    assert len(msg.effort) == 0
    for m in (msg, _wire(msg)):
        e, r = itf.runway_arrays(m)
        assert e.shape == r.shape == (3,)
        assert np.array_equal(e, elev) and np.array_equal(r, rate)


def test_runway_accepts_lists_and_numpy_scalars():
    msg = itf.runway_msg(0, [np.float64(1.0), 2, 3.5], (0, 0, np.float32(0.5)))
    e, r = itf.runway_arrays(msg)
    assert e.tolist() == [1.0, 2.0, 3.5] and r.tolist() == [0.0, 0.0, 0.5]


@pytest.mark.parametrize('names', [['left_main', 'nose', 'right_main'], ['nose', 'left_main'],
                                   [], ['nose', 'left_main', 'right_main', 'tail']])
def test_runway_wrong_joint_names(names):
    msg = _joint(names, [0.0] * len(names), [0.0] * len(names))
    with pytest.raises(ValueError, match='/runway/excitation: expected joint names') as err:
        itf.runway_arrays(msg)
    assert "['nose', 'left_main', 'right_main']" in str(err.value)
    assert str(names) in str(err.value)


@pytest.mark.parametrize('field, n_pos, n_vel', [('position', 2, 3), ('velocity', 3, 0),
                                                 ('velocity', 3, 4)])
def test_runway_wrong_lengths(field, n_pos, n_vel):
    msg = _joint(GEARS, [0.1] * n_pos, [0.2] * n_vel)
    got = n_pos if field == 'position' else n_vel
    with pytest.raises(ValueError, match=f'/runway/excitation: {field} must have 3 values, '
                                         f'got {got}'):
        itf.runway_arrays(msg)


# -- strut and valve --------------------------------------------------------------------------

@pytest.mark.parametrize('gear', GEARS)
def test_strut_round_trip(gear):
    msg = itf.strut_msg(gear, T_NS, -0.0321, 0.456, -12345.678)
    assert list(msg.name) == [gear]
    assert itf.from_stamp(msg.header.stamp) == T_NS
    for m in (msg, _wire(msg)):
        assert itf.strut_values(gear, m) == (-0.0321, 0.456, -12345.678)


@pytest.mark.parametrize('gear', GEARS)
def test_valve_round_trip(gear):
    msg = itf.valve_msg(gear, T_NS, 1.25e-4)
    assert list(msg.name) == [gear]
    assert len(msg.velocity) == len(msg.effort) == 0
    assert itf.from_stamp(msg.header.stamp) == T_NS
    for m in (msg, _wire(msg)):
        assert itf.valve_value(gear, m) == 1.25e-4


def test_strut_and_valve_refuse_an_unknown_gear():
    with pytest.raises(ValueError, match="unknown gear 'tail'"):
        itf.strut_msg('tail', 0, 0.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="unknown gear 'tail'"):
        itf.valve_msg('tail', 0, 0.0)
    with pytest.raises(ValueError, match="unknown gear 'tail'"):
        itf.strut_values('tail', _joint(['tail'], [0.0], [0.0], [0.0]))
    with pytest.raises(ValueError, match="unknown gear 'tail'"):
        itf.valve_value('tail', _joint(['tail'], [0.0]))


def test_strut_message_of_another_gear_is_refused():
    msg = itf.strut_msg('nose', 0, 0.01, 0.02, 3.0)
    with pytest.raises(ValueError, match=r'/gear/left_main/strut: expected joint names '
                                         r"\['left_main'\], got \['nose'\]"):
        itf.strut_values('left_main', msg)


@pytest.mark.parametrize('field', ['position', 'velocity', 'effort'])
def test_strut_wrong_lengths(field):
    values = {'position': [0.01], 'velocity': [0.02], 'effort': [3.0]}
    values[field] = []
    msg = _joint(['right_main'], **values)
    with pytest.raises(ValueError, match=f'/gear/right_main/strut: {field} must have 1 values, '
                                         'got 0'):
        itf.strut_values('right_main', msg)


def test_valve_wrong_names_and_lengths():
    with pytest.raises(ValueError, match=r'/gear/nose/valve_cmd: expected joint names '
                                         r"\['nose'\], got \['nose', 'left_main'\]"):
        itf.valve_value('nose', _joint(['nose', 'left_main'], [0.0, 0.0]))
    with pytest.raises(ValueError, match='/gear/nose/valve_cmd: position must have 1 values, '
                                         'got 2'):
        itf.valve_value('nose', _joint(['nose'], [0.0, 1.0]))


# -- airframe ---------------------------------------------------------------------------------

def test_airframe_state_round_trip():
    pos = [0.01, -0.002, 0.003, 0.0004, -0.0005, 0.0006]
    vel = [-0.1, 0.2, -0.3, 0.4, -0.5, 0.6]
    msg = itf.airframe_state_msg(T_NS, np.array(pos), vel)
    assert list(msg.name) == DOF
    assert itf.from_stamp(msg.header.stamp) == T_NS
    for m in (msg, _wire(msg)):
        assert list(m.position) == pos and list(m.velocity) == vel and len(m.effort) == 0


def test_accel_fields():
    msg = itf.accel_msg(T_NS, 1.5, -0.25, 0.125)
    assert isinstance(msg, AccelStamped)
    for m in (msg, _wire(msg)):
        assert itf.from_stamp(m.header.stamp) == T_NS
        assert m.header.frame_id == 'fuselage_cg'
        a = m.accel
        assert (a.linear.z, a.angular.y, a.angular.x) == (1.5, -0.25, 0.125)
        assert (a.linear.x, a.linear.y, a.angular.z) == (0.0, 0.0, 0.0)


def test_airframe_messages_take_the_named_signals():
    names = ['bounce_m', 'pitch_rad', 'roll_rad', 'nose_unsprung_m', 'left_main_unsprung_m',
             'right_main_unsprung_m', 'bounce_velocity_m_per_s', 'pitch_velocity_rad_per_s',
             'roll_velocity_rad_per_s', 'nose_unsprung_velocity_m_per_s',
             'left_main_unsprung_velocity_m_per_s', 'right_main_unsprung_velocity_m_per_s',
             'bounce_accel_m_per_s2', 'pitch_accel_rad_per_s2', 'roll_accel_rad_per_s2']
    signals = {n: (i + 1) * 0.5 for i, n in enumerate(names)}
    signals['nose_strut_m'] = 99.0  # not part of either message
    state, accel = itf.airframe_messages(T_NS, signals)
    assert list(state.name) == DOF
    assert list(state.position) == [0.5, 1.0, 1.5, 2.0, 2.5, 3.0]
    assert list(state.velocity) == [3.5, 4.0, 4.5, 5.0, 5.5, 6.0]
    assert accel.accel.linear.z == 6.5       # bounce
    assert accel.accel.angular.y == 7.0      # pitch
    assert accel.accel.angular.x == 7.5      # roll
    assert itf.from_stamp(state.header.stamp) == itf.from_stamp(accel.header.stamp) == T_NS


# -- clock and diagnostics --------------------------------------------------------------------

@pytest.mark.parametrize('t_ns', [0, 1_000_000, T_NS])
def test_clock_round_trip(t_ns):
    msg = itf.clock_msg(t_ns)
    assert isinstance(msg, Clock)
    assert itf.from_stamp(msg.clock) == t_ns
    assert itf.from_stamp(_wire(msg).clock) == t_ns


def test_diagnostic_levels_are_the_ros_values():
    assert (itf.OK, itf.WARN, itf.ERROR) == (0, 1, 2)
    assert bytes([itf.OK]) == DiagnosticStatus.OK
    assert bytes([itf.WARN]) == DiagnosticStatus.WARN
    assert bytes([itf.ERROR]) == DiagnosticStatus.ERROR


@pytest.mark.parametrize('level, ros_level', [(itf.OK, DiagnosticStatus.OK),
                                              (itf.WARN, DiagnosticStatus.WARN),
                                              (itf.ERROR, DiagnosticStatus.ERROR)])
def test_diagnostics_round_trip(level, ros_level):
    msg = itf.diagnostics_msg(T_NS, 'plant_node: step loop', level, 'step 1000/2000',
                              {'step': 1000, 'late': 0.25, 'mode': 'lockstep'},
                              itf.PLANT_HARDWARE)
    for m in (msg, _wire(msg)):
        assert itf.from_stamp(m.header.stamp) == T_NS
        (status,) = m.status
        assert status.level == ros_level
        assert int.from_bytes(status.level, 'little') == level
        assert (status.name, status.message, status.hardware_id) == (
            'plant_node: step loop', 'step 1000/2000', itf.PLANT_HARDWARE)
        assert [(kv.key, kv.value) for kv in status.values] == [
            ('step', '1000'), ('late', '0.25'), ('mode', 'lockstep')]


def test_diagnostics_without_values():
    (status,) = itf.diagnostics_msg(0, 'x', itf.OK, 'fine').status
    assert list(status.values) == []


def test_step_of_inverts_step_time_ns():
    for dt in (0.001, 0.002, 1.0 / 3.0, 0.0005):
        for k in (0, 1, 7, 12345, 10 ** 7):
            assert itf.step_of(itf.step_time_ns(k, dt), dt) == k


def test_the_pure_diagnostic_levels_are_the_message_constants():
    from diagnostic_msgs.msg import DiagnosticStatus

    assert (itf.OK, itf.WARN, itf.ERROR) == tuple(
        int.from_bytes(x, 'little') for x in (DiagnosticStatus.OK, DiagnosticStatus.WARN,
                                              DiagnosticStatus.ERROR))


def test_airframe_values_and_bad_layouts():
    msg = itf.airframe_state_msg(5, [1.0, 2, 3, 4, 5, 6], [7.0, 8, 9, 10, 11, 12])
    assert itf.airframe_state_values(msg) == tuple(float(v) for v in range(1, 13))
    msg.name = msg.name[:5]
    assert itf.values_or_none(itf.airframe_state_values, msg) is None
    accel = itf.accel_msg(5, 1.5, -0.25, 0.125)
    assert itf.accel_values(accel) == (1.5, -0.25, 0.125)
    accel.header.frame_id = 'base_link'
    with pytest.raises(ValueError, match="expected frame_id fuselage_cg, got 'base_link'"):
        itf.accel_values(accel)
    assert itf.values_or_none(itf.accel_values, accel) is None


# -- the airframe IMU (contract v1.1) and the raw codec ---------------------------------------

@pytest.mark.parametrize('gear', GEARS)
def test_imu_message_carries_specific_force_and_marks_the_unknown_fields(gear):
    msg = itf.imu_msg(gear, T_NS, -2.5)
    assert itf.from_stamp(msg.header.stamp) == T_NS
    assert msg.header.frame_id == f'{gear}_attachment'
    assert msg.linear_acceleration.z == -2.5 + 9.80665  # REP 145: +g up at rest
    assert (msg.linear_acceleration.x, msg.linear_acceleration.y) == (0.0, 0.0)
    assert msg.orientation_covariance[0] == -1.0 == msg.angular_velocity_covariance[0]
    assert list(msg.linear_acceleration_covariance) == [0.0] * 9
    assert (msg.orientation.x, msg.orientation.y, msg.orientation.z, msg.orientation.w) == (
        0.0, 0.0, 0.0, 1.0)
    for m in (msg, _wire(msg)):
        assert itf.imu_value(gear, m) == (-2.5 + 9.80665) - 9.80665


def test_imu_of_another_frame_is_refused():
    msg = itf.imu_msg('nose', 0, 0.0)
    with pytest.raises(ValueError, match='/gear/left_main/imu: expected frame_id '
                                         "left_main_attachment, got 'nose_attachment'"):
        itf.imu_value('left_main', msg)


def _raw_cases(t_ns):
    v = (0.125, -3.5, 7.0, 1e-3, -2e5, 0.0)
    out = [(itf.CLOCK, itf.clock_msg(t_ns), ()),
           (itf.RUNWAY, itf.runway_msg(t_ns, v[:3], v[3:]), v),
           (itf.AIRFRAME_STATE, itf.airframe_state_msg(t_ns, v, v[::-1]), v + v[::-1]),
           (itf.AIRFRAME_ACCEL, itf.accel_msg(t_ns, 1.0, 2.0, 3.0),
            (0.0, 0.0, 1.0, 3.0, 2.0, 0.0))]
    for g in GEARS:
        out += [(itf.strut_topic(g), itf.strut_msg(g, t_ns, *v[:3]), v[:3]),
                (itf.valve_topic(g), itf.valve_msg(g, t_ns, v[3]), v[3:4]),
                (itf.imu_topic(g), itf.imu_msg(g, t_ns, v[4]), (itf.imu_accel(
                    itf.imu_specific_force(v[4])),))]
    return out


def test_raw_codecs_cover_every_per_step_topic():
    assert set(itf.RAW) == set(itf.STEP_TOPICS) | set(itf.IMU_TOPICS)


@pytest.mark.parametrize('t_ns', [0, T_NS, -1])
def test_raw_codecs_read_rclpys_bytes_and_rclpy_reads_theirs(t_ns):
    for topic, msg, values in _raw_cases(t_ns):
        raw = itf.RAW[topic]
        assert raw.decode(serialize_message(msg)) == (t_ns, values), topic
        mine = raw.encode(t_ns, values if topic not in itf.IMU_TOPICS else (-2e5,))
        assert raw.decode(mine) == (t_ns, values), topic
        # rclpy reads our bytes as the same message (its own bytes carry undefined padding:
        # compared through the decoder, not byte for byte).
        back = deserialize_message(mine, type(msg))
        assert raw.decode(serialize_message(back)) == (t_ns, values), topic


def test_a_rigs_imu_with_its_own_fields_decodes_to_the_attachment_acceleration():
    msg = itf.imu_msg('right_main', T_NS, 0.75)
    msg.angular_velocity.x, msg.orientation_covariance[0] = 0.3, 0.01  # a rig fills them
    assert itf.RAW['/gear/right_main/imu'].decode(serialize_message(msg)) == (
        T_NS, ((0.75 + 9.80665) - 9.80665,))


def test_raw_imu_of_another_frame_is_a_bad_sample_with_its_stamp():
    msg = itf.imu_msg('nose', T_NS, 0.0)
    msg.header.frame_id = 'base_link'
    with pytest.raises(itf.BadSample, match='expected frame_id nose_attachment') as err:
        itf.RAW['/gear/nose/imu'].decode(serialize_message(msg))
    assert err.value.stamp_ns == T_NS
    with pytest.raises(itf.BadSample, match='not a sensor_msgs/msg/Imu') as err:
        itf.RAW['/gear/nose/imu'].decode(b'\x00\x01\x00\x00\x01')
    assert err.value.stamp_ns is None
    with pytest.raises(ValueError, match='expected 1 value, got 2'):
        itf.RAW['/gear/nose/imu'].encode(0, (1.0, 2.0))


def test_raw_or_none_gives_the_stamp_of_a_message_off_the_contract():
    good = itf.RAW[itf.strut_topic('nose')].encode(20_000_000, (0.1, 0.2, 0.3))
    assert itf.raw_or_none(itf.strut_topic('nose'), good) == (20_000_000, (0.1, 0.2, 0.3))
    wrong_gear = serialize_message(itf.strut_msg('left_main', 30_000_000, 0.0, 0.0, 0.0))
    assert itf.raw_or_none(itf.strut_topic('nose'), wrong_gear) == (30_000_000, None)
    assert itf.raw_or_none(itf.strut_topic('nose'), b'\x00\x01') == (None, None)


# -- controller state (contract v1.2) ---------------------------------------------------------

STATE_NAMES = ('reference_m', 'error_m', 'p_term_m', 'saturated', 'command_m', 'safe_position')


@pytest.mark.parametrize('t_ns', [0, T_NS, -1])
@pytest.mark.parametrize('gear', GEARS)
def test_controller_state_raw_reads_rclpys_bytes_and_rclpy_reads_its(gear, t_ns):
    values = (0.0, -3.5e-3, 1.25e-4, 1.0, 1e-3, 0.0)
    msg = itf.controller_state_msg(gear, t_ns, STATE_NAMES, values)
    assert list(msg.name) == list(STATE_NAMES) and tuple(msg.position) == values
    assert len(msg.velocity) == len(msg.effort) == 0 and msg.header.frame_id == ''
    raw = itf.controller_state_raw(gear, STATE_NAMES)
    assert raw.topic == f'/gear/{gear}/controller_state' and raw.msg_type is JointState
    assert raw.decode(serialize_message(msg)) == (t_ns, values)
    mine = raw.encode(t_ns, values)
    back = deserialize_message(mine, JointState)
    assert list(back.name) == list(STATE_NAMES) and tuple(back.position) == values
    assert itf.from_stamp(back.header.stamp) == t_ns
    assert itf.controller_state_values(gear, STATE_NAMES, back) == values


def test_controller_state_of_other_names_is_a_bad_sample_with_its_stamp():
    raw = itf.controller_state_raw('nose', STATE_NAMES)
    other = itf.controller_state_msg('nose', T_NS, ('error_m',), (1.0,))
    with pytest.raises(itf.BadSample, match='expected joint names') as err:
        raw.decode(serialize_message(other))
    assert err.value.stamp_ns == T_NS
    with pytest.raises(ValueError, match='2 names, 1 values'):
        itf.controller_state_msg('nose', 0, ('a', 'b'), (1.0,))
    with pytest.raises(ValueError, match='unknown gear'):
        itf.controller_state_raw('tail', STATE_NAMES)
    moving = _joint(STATE_NAMES, [0.0] * 6, [1.0] * 6)
    with pytest.raises(ValueError, match='velocity and effort must be empty'):
        itf.controller_state_values('nose', STATE_NAMES, moving)


def test_controller_state_topics_have_the_step_qos():
    for topic in topics.CONTROLLER_STATE_TOPICS:
        assert itf.topic_qos(topic, False) is itf.LOCKSTEP_QOS
        assert itf.topic_qos(topic, True) is itf.REALTIME_QOS
