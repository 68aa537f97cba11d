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

"""Tests of gear_hil.bag.cdr: the leading stamp of CDR bytes, fixed layouts of Message records."""

import struct

from gear_hil.bag.cdr import cdr_stamp_ns, COLUMNAR_TYPES, message_values, record_layout
from gear_hil.bag.definitions import message_definition
from gear_hil.bag.mcapfile import MESSAGE_HEAD
from gear_hil.contract import messages as itf
from mcap.records import Schema
from mcap_ros2.decoder import DecoderFactory
import numpy as np
from rclpy.serialization import serialize_message


def test_cdr_stamp_ns_reads_the_leading_time_of_every_contract_type():
    t = 12 * 1_000_000_000 + 345_678_901
    for topic in itf.TOPICS:
        data = serialize_message(itf.MESSAGE_TYPES[itf.TOPICS[topic]]())  # zero stamp
        assert cdr_stamp_ns(data) == 0
    for msg in (itf.clock_msg(t), itf.runway_msg(t, [0.0] * 3, [0.0] * 3),
                itf.accel_msg(t, 1.0, 2.0, 3.0), itf.diagnostics_msg(t, 'x', itf.OK, 'ok')):
        assert cdr_stamp_ns(serialize_message(msg)) == t
    big_endian = b'\x00\x00\x00\x00' + struct.pack('>iI', 12, 345_678_901)
    assert cdr_stamp_ns(big_endian) == t


def _decoder(type_name):
    schema = Schema(id=1, name=type_name, encoding='ros2msg',
                    data=message_definition(type_name).encode('utf-8'))
    return DecoderFactory().decoder_for('cdr', schema)


def _record(data, channel=3):
    """Return a Message record around ``data`` (sequence 0, log and publish time 0)."""
    return struct.pack('<BQHIqq', 0x05, MESSAGE_HEAD - 9 + len(data), channel, 0, 0, 0) + data


def test_a_joint_state_records_layout_holds_its_stamp_and_floats():
    t = 7 * 1_000_000_000 + 5
    msg = itf.runway_msg(t, [0.5, -1.0, 2.0], [3.0, 4.0, -5.0])
    record = _record(serialize_message(msg))
    type_name = 'sensor_msgs/msg/JointState'
    lay = record_layout(type_name, record, _decoder(type_name))
    assert lay is not None and lay.size == len(record) and lay.names == tuple(msg.name)
    assert [f for f, _ in lay.arrays] == list(COLUMNAR_TYPES[type_name])
    row = np.frombuffer(record + bytes(8 * lay.words - len(record)), lay.dtype)[0]
    assert int(row['sec']) * 1_000_000_000 + int(row['nanosec']) == t
    stamp, fields, names = message_values(type_name, _decoder(type_name)(record[MESSAGE_HEAD:]))
    assert stamp == t and names == lay.names
    for f, n in lay.arrays:
        assert np.asarray(row[f]).reshape(n).tolist() == fields[f]


def test_types_without_a_layout_and_big_endian_cdr_have_none():
    diag = 'diagnostic_msgs/msg/DiagnosticArray'
    record = _record(serialize_message(itf.diagnostics_msg(0, 'x', itf.OK, 'ok')))
    assert diag not in COLUMNAR_TYPES and record_layout(diag, record, _decoder(diag)) is None
    clock = 'rosgraph_msgs/msg/Clock'
    big = _record(b'\x00\x00\x00\x00' + struct.pack('>iI', 1, 2))
    assert record_layout(clock, big, _decoder(clock)) is None
