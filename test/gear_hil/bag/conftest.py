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

"""Shared by the bag tests: a recording of four message types, compared field by field."""

import array

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from gear_hil.bag.qos import qos_profiles_yaml
from gear_hil.bag.writer import McapWriter
from geometry_msgs.msg import Accel, AccelStamped, Vector3
import numpy as np
import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Header

TYPES = {'/joint_states': 'sensor_msgs/msg/JointState',
         '/accel': 'geometry_msgs/msg/AccelStamped',
         '/clock': 'rosgraph_msgs/msg/Clock',
         '/diagnostics': 'diagnostic_msgs/msg/DiagnosticArray'}


def _stamp(ns):
    return Time(sec=ns // 10**9, nanosec=ns % 10**9)


def _message(topic, k, ns):
    header = Header(stamp=_stamp(ns), frame_id='base_link')
    if topic == '/joint_states':
        return JointState(header=header, name=['nose', 'left_main', 'right_main'],
                          position=[0.01 * k, -0.02 * k, 0.5 + k], velocity=[1.5, -2.25, k / 3],
                          effort=[1e3 * k, 2e3, -3e3])
    if topic == '/accel':
        return AccelStamped(header=header, accel=Accel(
            linear=Vector3(x=0.1 * k, y=-0.2, z=9.81 + k / 7),
            angular=Vector3(x=1e-3 * k, y=2e-3, z=-3e-3 * k)))
    if topic == '/clock':
        return Clock(clock=_stamp(ns))
    return DiagnosticArray(header=header, status=[
        DiagnosticStatus(level=bytes([k % 3]), name='gear_hil/plant', message=f'step {k}',
                         hardware_id='sim', values=[KeyValue(key='missed_steps', value=str(k)),
                                                    KeyValue(key='mode', value='active')])])


def _runs():
    """Per topic: [(log_time_ns, publish_time_ns or None, message, CDR bytes)]."""
    out = {topic: [] for topic in TYPES}
    for k in range(40):
        ns = 5_000_000_000 + k * 1_000_000  # simulation time, 1 kHz, from t = 5 s
        for topic in TYPES:
            msg = _message(topic, k, ns)
            # keep the bytes: serialize_message leaves CDR padding bytes undefined
            out[topic].append((ns, ns - 250 if topic == '/accel' else None, msg,
                               serialize_message(msg)))
    return out


def _as_int(value):
    return int.from_bytes(value, 'little') if isinstance(value, bytes) else int(value)


def _assert_same(orig, dec, where='msg'):
    """Field-by-field equality of an rclpy message and a decoded one (any decoder)."""
    if hasattr(orig, 'get_fields_and_field_types'):
        for name in orig.get_fields_and_field_types():
            _assert_same(getattr(orig, name), getattr(dec, name), f'{where}.{name}')
    elif isinstance(orig, (list, tuple, array.array, np.ndarray)):
        orig, dec = list(orig), list(dec)
        assert len(orig) == len(dec), where
        for i, (a, b) in enumerate(zip(orig, dec)):
            _assert_same(a, b, f'{where}[{i}]')
    elif isinstance(orig, bytes):
        assert _as_int(orig) == _as_int(dec), where
    else:
        assert orig == dec, f'{where}: {orig!r} != {dec!r}'


QOS = QoSProfile(depth=7, reliability=ReliabilityPolicy.BEST_EFFORT,
                 durability=DurabilityPolicy.TRANSIENT_LOCAL)


def _write_four_types(path, **kwargs):
    runs = _runs()
    with McapWriter(path, metadata={'gear_hil': {'seed': '3', 'mode': 'active'}},
                    **kwargs) as w:
        for topic, type_name in TYPES.items():
            qos = qos_profiles_yaml([QOS] if topic == '/accel' else [])
            w.add_channel(topic, type_name, metadata={'offered_qos_profiles': qos})
        for k in range(40):
            for topic in TYPES:
                ns, pub, _, data = runs[topic][k]
                w.write(topic, data, ns, pub)
        w.add_metadata('result', {'rms_bounce_accel': '0.123'})
        assert w.counts == {topic: 40 for topic in TYPES}
    assert w.finished
    return runs


class FourTypes:
    """The four-type recording: topics and types, messages, writing it, comparing messages."""

    types = TYPES
    stamp = staticmethod(_stamp)
    message = staticmethod(_message)
    write = staticmethod(_write_four_types)
    assert_same = staticmethod(_assert_same)


@pytest.fixture
def four():
    """Return the helpers of the four-type recording (:class:`FourTypes`)."""
    return FourTypes
