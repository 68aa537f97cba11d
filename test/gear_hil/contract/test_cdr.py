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

"""Tests of gear_hil.contract.cdr: the fixed CDR layouts against rclpy's and rosbags' CDR."""

import math
import re
import struct

from gear_hil.contract import cdr, messages as itf
from gear_hil.contract.errors import LayoutError
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from rosbags.typesys import get_typestore, Stores

GEARS = ('nose', 'left_main', 'right_main')
EDGE_STAMPS = (0, 1, 999_999_999, 12_345_678_901_234, (2**31 - 1) * 10**9 + 999_999_999,
               -1, -(2**31) * 10**9)
EDGE_VALUES = (0.0, -0.0, 1e-308, -1.5e300, math.inf, -math.inf, math.nan, 5e-324)


def _cases(t_ns, v):
    """(layout, rclpy message, values in layout order) of every per-step topic."""
    out = [(cdr.CLOCK, itf.clock_msg(t_ns), ()),
           (cdr.runway(), itf.runway_msg(t_ns, v[:3], v[3:6]), v[:6]),
           (cdr.airframe_state(), itf.airframe_state_msg(t_ns, v[:6], v[6:12]), v[:12]),
           (cdr.ACCEL, itf.accel_msg(t_ns, v[2], v[4], v[3]), (0.0, 0.0, v[2], v[3], v[4], 0.0))]
    for g in GEARS:
        out.append((cdr.strut(g), itf.strut_msg(g, t_ns, *v[:3]), v[:3]))
        out.append((cdr.valve(g), itf.valve_msg(g, t_ns, v[0]), v[:1]))
    # Controller state (v1.2): each law's names, of every length mod 4 and 8 (alignment).
    for names in STATE_NAMES:
        n = len(names)
        out.append((cdr.controller_state('left_main', names),
                    itf.controller_state_msg('left_main', t_ns, names, v[:n]), v[:n]))
    return out


#: Controller state names: the PID's, lqr's, a user's law without terms(), odd lengths.
STATE_NAMES = (('reference_m', 'error_m', 'p_term_m', 'i_term_m', 'd_term_m', 'unsaturated_m',
                'output_m', 'saturated', 'integral_m', 'command_m', 'safe_position'),
               ('force_demand_n', 'spool_unsaturated_m', 'saturated', 'lagged_force_n',
                'stroke_estimate_m', 'tyre_deflection_estimate_m',
                'attachment_velocity_estimate_m_per_s', 'unsprung_velocity_estimate_m_per_s',
                'command_m', 'safe_position'),
               ('command_m', 'safe_position', 'saturated'), ('x',), ('ab', 'abcdefg'))


def _padding(layout):
    """Byte offsets the layout's struct format leaves as padding (``x``)."""
    pads, pos = set(), 0
    for count, code in re.findall(r'(\d*)([a-zA-Z])', layout._struct.format[1:]):
        n = int(count or 1)
        size = n if code in 'sx' else n * struct.calcsize('<' + code)
        if code == 'x':
            pads.update(range(pos, pos + size))
        pos += size
    return pads


def _same(a, b):
    return all(x == y or (math.isnan(x) and math.isnan(y)) for x, y in zip(a, b, strict=True))


@pytest.mark.parametrize('t_ns', EDGE_STAMPS)
def test_every_layout_is_rclpys_bytes_but_for_padding_which_is_zero(t_ns):
    values = [EDGE_VALUES[i % len(EDGE_VALUES)] for i in range(12)]
    for layout, msg, v in _cases(t_ns, values):
        ref = serialize_message(msg)
        mine = layout.encode(t_ns, v)
        # rclpy's is longer by the undefined bytes Fast-CDR leaves after the content of a
        # message that ends in empty float64 sequences (runway, valve, airframe state).
        assert len(mine) == layout.size and len(ref) == layout.rclpy_size, layout.name
        assert 0 <= len(ref) - len(mine) <= 8
        pads = _padding(layout)
        assert [i for i in range(len(mine)) if ref[i] != mine[i] and i not in pads] == [], \
            layout.name
        assert all(mine[i] == 0 for i in pads)
        # Each reads the other's bytes: rclpy ours, the layout rclpy's (garbage padding).
        assert _fields(deserialize_message(mine, type(msg))) == _fields(msg), layout.name
        got_t, got_v = layout.decode(ref)
        assert got_t == t_ns and _same(got_v, v), layout.name


def _fields(msg):
    """Every field of a contract message, NaN made comparable."""
    def f(x):
        return 'nan' if isinstance(x, float) and math.isnan(x) else x
    if hasattr(msg, 'clock'):
        return (msg.clock.sec, msg.clock.nanosec)
    head = (msg.header.stamp.sec, msg.header.stamp.nanosec, msg.header.frame_id)
    if hasattr(msg, 'accel'):
        a = msg.accel
        return head + tuple(map(f, (a.linear.x, a.linear.y, a.linear.z, a.angular.x,
                                    a.angular.y, a.angular.z)))
    return head + (tuple(msg.name), *(tuple(map(f, getattr(msg, k)))
                                      for k in ('position', 'velocity', 'effort')))


@pytest.mark.parametrize('lengths', [(0, 1, 0), (0, 0, 2), (2, 0, 1), (1, 1, 1), (0, 0, 0)])
def test_empty_sequences_before_others_align_as_fast_cdr_writes_them(lengths):
    from sensor_msgs.msg import JointState

    layout = cdr.joint_state('/test', ['a', 'bc'][:max(lengths) or 1], *lengths)
    values = [0.25 * (i + 1) for i in range(sum(lengths))]
    msg = JointState(name=['a', 'bc'][:max(lengths) or 1])
    msg.header.stamp.sec, msg.header.stamp.nanosec = 7, 8
    k = 0
    for field, n in zip(('position', 'velocity', 'effort'), lengths):
        setattr(msg, field, values[k:k + n])
        k += n
    mine = layout.encode(7_000_000_008, values)
    assert _fields(deserialize_message(mine, JointState)) == _fields(msg)
    ref = serialize_message(msg)
    pads = _padding(layout)
    assert [i for i in range(len(mine)) if ref[i] != mine[i] and i not in pads] == []
    assert len(ref) == layout.rclpy_size and layout.decode(ref) == (7_000_000_008,
                                                                    tuple(values))


def test_rosbags_decodes_every_layout():
    # (rclpy's bytes of runway, valve and airframe state it refuses: "size mismatch".)
    store = get_typestore(Stores.ROS2_JAZZY)
    values = [0.5 * i - 1.0 for i in range(12)]
    for layout, msg, v in _cases(12_345_678_901_234, values):
        dec = store.deserialize_cdr(layout.encode(12_345_678_901_234, v),
                                    itf.TOPICS[layout.name])
        stamp = dec.clock if layout is cdr.CLOCK else dec.header.stamp
        assert (stamp.sec, stamp.nanosec) == (12_345, 678_901_234)
        if layout is cdr.ACCEL:
            a = dec.accel
            assert (a.linear.z, a.angular.x, a.angular.y) == (v[2], v[3], v[4])
            assert dec.header.frame_id == 'fuselage_cg'
        elif layout is not cdr.CLOCK:
            assert dec.header.frame_id == ''
            assert list(dec.name) == list(msg.name)
            assert [*dec.position, *dec.velocity, *dec.effort] == list(v)


@pytest.mark.parametrize('data, why', [
    (b'', '0 bytes'),
    (cdr.strut('nose').encode(0, (1.0, 2.0, 3.0))[:-1], '83 bytes'),
    (cdr.strut('left_main').encode(0, (1.0, 2.0, 3.0)), 'names'),  # the same length
    (b'\x00\x00' + cdr.strut('nose').encode(0, (1.0, 2.0, 3.0))[2:], 'not little-endian'),
])
def test_other_bytes_are_a_layout_error(data, why):
    with pytest.raises(LayoutError, match=why):
        cdr.strut('nose').decode(data)


def test_other_names_of_the_same_length_are_a_layout_error():
    msg = itf.strut_msg('nose', 5, 1.0, 2.0, 3.0)
    msg.name = ['tail']
    with pytest.raises(LayoutError, match='names, frame_id or lengths'):
        cdr.strut('nose').decode(serialize_message(msg))


def test_encode_refuses_the_wrong_count_and_a_stamp_past_int32_seconds():
    with pytest.raises(ValueError, match='expected 3 values, got 2'):
        cdr.strut('nose').encode(0, (1.0, 2.0))
    with pytest.raises(ValueError, match='/clock'):
        cdr.CLOCK.encode(2**31 * 10**9)
    with pytest.raises(ValueError, match='/gear/nose/valve_cmd'):
        cdr.valve('nose').encode(0, ('fast',))


def _imu_msg(t_ns, v):
    """Return a sensor_msgs/Imu with its 37 float64 fields from ``v`` in wire order."""
    from sensor_msgs.msg import Imu

    msg = Imu()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(t_ns, 10**9)
    msg.header.frame_id = 'left_main_attachment'
    it = iter(v)
    for name, n in cdr.IMU_VALUES:
        field = getattr(msg, name)
        if n in (3, 4):
            for axis in 'xyzw'[:n]:
                setattr(field, axis, next(it))
        else:
            setattr(msg, name, [next(it) for _ in range(n)])
    return msg


@pytest.mark.parametrize('t_ns', EDGE_STAMPS)
def test_the_imu_layout_is_rclpys_bytes_but_for_padding_both_ways(t_ns):
    v = tuple(EDGE_VALUES[i % len(EDGE_VALUES)] * (i + 1) for i in range(37))
    layout = cdr.imu('left_main')
    msg = _imu_msg(t_ns, v)
    ref, mine = serialize_message(msg), layout.encode(t_ns, v)
    assert len(mine) == len(ref) == layout.size == layout.rclpy_size
    pads = _padding(layout)
    assert pads and all(mine[i] == 0 for i in pads)
    assert [i for i in range(len(mine)) if ref[i] != mine[i] and i not in pads] == []
    back = deserialize_message(mine, type(msg))
    assert back.header.frame_id == 'left_main_attachment'
    assert _same((back.orientation.x, back.orientation.w, back.linear_acceleration.z,
                  back.linear_acceleration_covariance[8]), (v[0], v[3], v[27], v[36]))
    got_t, got_v = layout.decode(ref)
    assert got_t == t_ns and _same(got_v, v)


def test_rosbags_decodes_the_imu_layout_and_another_frame_is_a_layout_error():
    store = get_typestore(Stores.ROS2_JAZZY)
    v = tuple(0.25 * i for i in range(37))
    dec = store.deserialize_cdr(cdr.imu('nose').encode(12_345_678_901_234, v),
                                'sensor_msgs/msg/Imu')
    assert (dec.header.stamp.sec, dec.header.stamp.nanosec) == (12_345, 678_901_234)
    assert dec.header.frame_id == 'nose_attachment'
    assert (dec.orientation.w, dec.angular_velocity.x, dec.linear_acceleration.z) == (
        v[3], v[13], v[27])
    assert list(dec.linear_acceleration_covariance) == list(v[28:])
    with pytest.raises(LayoutError, match='names, frame_id or lengths'):
        cdr.imu('nose').decode(cdr.imu('tail').encode(0, v))
