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

"""Tests of gear_hil.bag.reader: read_run and read_messages, on good and on damaged files."""

import struct

from gear_hil.bag.reader import read_messages, read_run
from gear_hil.base.errors import RecordingFormatError
import numpy as np
import pytest
from rosbags.typesys import get_types_from_msg, get_typestore, Stores


def test_rosbags_decodes_raw_bytes_with_the_schema_text(tmp_path, four):
    path = tmp_path / 'run.mcap'
    runs = four.write(path)
    run = read_run(path)
    store = get_typestore(Stores.EMPTY)
    for text_type, text in run.schemas.items():
        store.register(get_types_from_msg(text, text_type))
    for topic, rec in run.topics.items():
        for (_, _, orig, _), data in zip(runs[topic], rec.data):
            four.assert_same(orig, store.deserialize_cdr(data, rec.type_name))


def test_read_run_and_read_messages(tmp_path, four):
    path = tmp_path / 'run.mcap'
    runs = four.write(path)
    run = read_run(path)
    assert run.finished and run.profile == 'ros2'
    assert run.counts == {topic: 40 for topic in four.types}
    assert set(run.schemas) == set(four.types.values())
    assert 'MSG: builtin_interfaces/Time' in run.schemas['sensor_msgs/msg/JointState']
    assert 'MSG: std_msgs/Header' in run.schemas['sensor_msgs/msg/JointState']
    for topic, rec in run.topics.items():
        assert rec.type_name == four.types[topic] and len(rec) == 40
        np.testing.assert_array_equal(rec.log_time_ns, [r[0] for r in runs[topic]])
        np.testing.assert_array_equal(rec.publish_time_ns,
                                      [r[0] if r[1] is None else r[1] for r in runs[topic]])
        assert rec.data == tuple(r[3] for r in runs[topic])
        for (_, _, orig, _), dec in zip(runs[topic], run.decode(topic)):
            four.assert_same(orig, dec)
    assert not run['/clock'].log_time_ns.flags.writeable
    got = list(read_messages(path, topics='/clock'))
    assert [(m.topic, m.log_time_ns) for m in got] == [('/clock', r[0]) for r in runs['/clock']]
    assert len(list(read_messages(path))) == 160


def test_not_mcap_or_corrupt_is_a_one_line_error(tmp_path, four):
    junk = tmp_path / 'junk.mcap'
    junk.write_bytes(b'this is not an mcap file at all' * 10)
    empty = tmp_path / 'empty.mcap'
    empty.write_bytes(b'')
    for bad in (junk, empty):
        with pytest.raises(RecordingFormatError) as err:
            read_run(bad)
        assert str(bad) in str(err.value) and '\n' not in str(err.value)
        with pytest.raises(RecordingFormatError):
            list(read_messages(bad))

    path = tmp_path / 'flip.mcap'
    four.write(path, compression='none')
    data = bytearray(path.read_bytes())
    data[data.index(b'right_main') + 3] ^= 0xFF  # inside a chunk: its CRC no longer matches
    (tmp_path / 'flipped.mcap').write_bytes(bytes(data))
    with pytest.raises(RecordingFormatError, match='corrupt.*crc') as err:
        read_run(tmp_path / 'flipped.mcap')
    assert '\n' not in str(err.value)

    data = bytearray(path.read_bytes())
    second = 17 + struct.unpack('<Q', data[9:17])[0]  # the record after the header
    data[second + 1:second + 9] = struct.pack('<Q', 2**40)  # its length: far past the end
    (tmp_path / 'length.mcap').write_bytes(bytes(data))
    with pytest.raises(RecordingFormatError, match='corrupt'):
        read_run(tmp_path / 'length.mcap')
