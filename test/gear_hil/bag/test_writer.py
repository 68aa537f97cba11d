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

"""Tests of gear_hil.bag.writer: rosbag2-style MCAP files, read back by three readers."""

import os
from pathlib import Path
import pickle
import signal
import struct
import subprocess
import sys

from gear_hil.bag.definitions import message_definition, type_hash
from gear_hil.bag.reader import read_messages, read_run
from gear_hil.bag.writer import McapWriter
from gear_hil.base.errors import GearHilError, RecordingExistsError, RecordingUsageError
from mcap.exceptions import EndOfFile
from mcap.reader import make_reader
from mcap.records import Message
from mcap.stream_reader import StreamReader
from mcap_ros2.decoder import DecoderFactory
import numpy as np
import pytest
from rclpy.serialization import serialize_message
from rosbags.highlevel import AnyReader
from rosgraph_msgs.msg import Clock

ROOT = Path(__file__).resolve().parents[3]
MAGIC = b'\x89MCAP0\r\n'


def test_round_trip_through_mcap_ros2_with_crcs(tmp_path, four):
    path = tmp_path / 'run.mcap'
    runs = four.write(path)
    with open(path, 'rb') as f:
        reader = make_reader(f, validate_crcs=True, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == 'ros2'
        summary = reader.get_summary()
        assert summary.statistics.message_count == 160
        assert {s.name: s.encoding for s in summary.schemas.values()} == {
            t: 'ros2msg' for t in four.types.values()}
        for schema in summary.schemas.values():
            assert schema.data.decode() == message_definition(schema.name)
        for channel in summary.channels.values():
            assert channel.message_encoding == 'cdr'
            assert channel.metadata['topic_type_hash'].startswith('RIHS01_')
        seen = {topic: 0 for topic in four.types}
        for schema, channel, message, decoded in reader.iter_decoded_messages(
                log_time_order=False):
            ns, pub, orig, data = runs[channel.topic][seen[channel.topic]]
            assert message.log_time == ns and message.publish_time == (ns if pub is None else pub)
            assert message.data == data
            four.assert_same(orig, decoded)
            seen[channel.topic] += 1
        assert seen == {topic: 40 for topic in four.types}


def test_round_trip_through_rosbags(tmp_path, four):
    path = tmp_path / 'run.mcap'
    runs = four.write(path)
    seen = {topic: 0 for topic in four.types}
    with AnyReader([path]) as reader:  # its type store holds only the bag's own definitions
        for conn in reader.connections:
            assert conn.msgtype == four.types[conn.topic]
            # the schema text parses into the very type ROS hashed: same RIHS01 hash
            assert reader.typestore.hash_rihs01(conn.msgtype) == type_hash(conn.msgtype)
        qos = {c.topic: c.ext.offered_qos_profiles for c in reader.connections}
        assert qos['/clock'] == []
        (accel_qos,) = qos['/accel']
        assert (accel_qos.depth, accel_qos.reliability.name, accel_qos.durability.name) == (
            7, 'BEST_EFFORT', 'TRANSIENT_LOCAL')
        for conn, log_time, raw in reader.messages():
            ns, _, orig, _ = runs[conn.topic][seen[conn.topic]]
            assert log_time == ns
            four.assert_same(orig, reader.deserialize(raw, conn.msgtype))
            seen[conn.topic] += 1
    assert seen == {topic: 40 for topic in four.types}


def test_log_time_is_what_was_passed(tmp_path, four):
    path = tmp_path / 'times.mcap'
    times = [0, 7, 3, 2**63 - 1, np.int64(123456789)]  # unordered, extremes, numpy ints
    with McapWriter(path) as w:
        w.add_channel('/clock', 'rosgraph_msgs/msg/Clock')
        for ns in times:
            w.write('/clock', serialize_message(Clock(clock=four.stamp(int(ns)))), ns)
    assert [m.log_time_ns for m in read_messages(path)] == [int(t) for t in times]
    np.testing.assert_array_equal(read_run(path)['/clock'].publish_time_ns, times)


def test_each_write_says_how_many_its_topic_holds(tmp_path, four):
    with McapWriter(tmp_path / 'counts.mcap') as w:  # the recorder finishes on these counts
        for topic in ('/clock', '/other'):
            w.add_channel(topic, 'rosgraph_msgs/msg/Clock')
        data = serialize_message(Clock(clock=four.stamp(5)))
        written = [w.write(t, data, 5) for t in ('/clock', '/clock', '/other', '/clock')]
        assert written == [1, 2, 1, 3] and w.counts == {'/clock': 3, '/other': 1}


@pytest.mark.parametrize('compression', ['zstd', 'lz4', 'none'])
def test_compressions_and_small_chunks(tmp_path, compression, four):
    path = tmp_path / f'{compression}.mcap'
    payload = serialize_message(four.message('/joint_states', 1, 0))
    with McapWriter(path, compression=compression) as w:
        w.add_channel('/joint_states', 'sensor_msgs/msg/JointState')
        for k in range(4000):  # about 700 kB
            w.write('/joint_states', payload, k * 1_000_000)
    with open(path, 'rb') as f:
        summary = make_reader(f, validate_crcs=True).get_summary()
    sizes = [c.uncompressed_size for c in summary.chunk_indexes]
    assert len(sizes) >= 8 and max(sizes) <= 64 * 1024 + 512  # one record past the limit at most
    assert {c.compression for c in summary.chunk_indexes} == {'' if compression == 'none'
                                                              else compression}
    assert read_run(path).counts == {'/joint_states': 4000}


def test_an_existing_file_is_never_overwritten(tmp_path, four):
    path = tmp_path / 'precious.mcap'
    path.write_bytes(b'precious data')
    with pytest.raises(RecordingExistsError) as err:
        McapWriter(path)
    assert isinstance(err.value, FileExistsError) and isinstance(err.value, GearHilError)
    assert str(path) in str(err.value) and '\n' not in str(err.value)
    assert path.read_bytes() == b'precious data'
    four.write(tmp_path / 'run.mcap')
    before = (tmp_path / 'run.mcap').read_bytes()
    with pytest.raises(FileExistsError):
        four.write(tmp_path / 'run.mcap')
    assert (tmp_path / 'run.mcap').read_bytes() == before


def test_metadata_round_trip(tmp_path):
    path = tmp_path / 'meta.mcap'
    meta = {'gear_hil': {'grade': 'D', 'speed_m_per_s': '18.0', 'empty': ''},
            'config': {'yaml': 'a: 1\nb: [2, 3]\n'}}
    with McapWriter(path, metadata=meta) as w:
        w.add_metadata('result', {'rms': '0.5'})
        with pytest.raises(RecordingUsageError, match='written already'):
            w.add_metadata('result', {'rms': '0.6'})
        with pytest.raises(RecordingUsageError):
            w.add_metadata('bad', {'rms': 0.5})
        with pytest.raises(RecordingUsageError, match='written already'):
            w.add_metadata('rosbag2', {'ROS_DISTRO': 'humble'})  # the writer's own record
    expected = {**meta, 'result': {'rms': '0.5'}}
    own = {k: dict(v) for k, v in read_run(path).metadata.items()}
    assert set(own.pop('rosbag2')) == {'serialized_metadata', 'ROS_DISTRO'}
    assert own == expected
    with open(path, 'rb') as f:
        assert {m.name: m.metadata for m in make_reader(f).iter_metadata()
                if m.name != 'rosbag2'} == expected
    with pytest.raises(RecordingUsageError):
        McapWriter(tmp_path / 'never.mcap', metadata={'x': {'k': 1}})
    assert not (tmp_path / 'never.mcap').exists()


def test_misuse_is_refused(tmp_path):
    w = McapWriter(tmp_path / 'm.mcap')
    cid = w.add_channel('/clock', 'rosgraph_msgs/msg/Clock')
    assert w.add_channel('/clock', 'rosgraph_msgs/Clock') == cid
    with pytest.raises(RecordingUsageError, match='already recorded'):
        w.add_channel('/clock', 'sensor_msgs/msg/JointState')
    data = serialize_message(Clock())
    with pytest.raises(RecordingUsageError, match='add_channel'):
        w.write('/nope', data, 0)
    for bad in (-1, 1.5, 2**63, None):
        with pytest.raises(RecordingUsageError, match='log_time_ns'):
            w.write('/clock', data, bad)
    with pytest.raises(RecordingUsageError):
        w.write('/clock', 'text', 0)
    with pytest.raises(RecordingUsageError):
        McapWriter(tmp_path / 'c.mcap', compression='bz2')
    w.write('/clock', bytearray(data), 1)
    w.finish()
    w.finish()
    with pytest.raises(RecordingUsageError, match='finished'):
        w.write('/clock', data, 2)
    assert read_run(tmp_path / 'm.mcap').counts == {'/clock': 1}


CHILD = r"""
import os, pickle, signal, sys
from gear_hil.bag.writer import McapWriter
with open(sys.argv[2], 'rb') as f:
    items = pickle.load(f)
w = McapWriter(sys.argv[1], metadata={'gear_hil': {'seed': '7'}})
w.add_channel('/joint_states', 'sensor_msgs/msg/JointState')
for ns, data in items:
    w.write('/joint_states', data, ns)
os.kill(os.getpid(), signal.SIGKILL)  # no finish(), no interpreter shutdown
"""


def test_a_killed_writer_leaves_a_file_readable_up_to_its_last_chunk(tmp_path, four):
    items = [(k * 1_000_000, serialize_message(four.message('/joint_states', k, k * 1_000_000)))
             for k in range(3000)]  # about 530 kB: eight chunks and a part
    (tmp_path / 'items.pkl').write_bytes(pickle.dumps(items))
    path = tmp_path / 'killed.mcap'
    proc = subprocess.run([sys.executable, '-c', CHILD, str(path), str(tmp_path / 'items.pkl')],
                          cwd=ROOT, env={**os.environ, 'PYTHONPATH': str(ROOT)},
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == -signal.SIGKILL, proc.stderr
    assert path.read_bytes()[-8:] != MAGIC  # no footer: never finished

    # the mcap library's own reader, in non-summary (streaming) mode, with CRC checks
    got = []
    with open(path, 'rb') as f:
        with pytest.raises(EndOfFile):  # clean stop at a record boundary
            for record in StreamReader(f, validate_crcs=True).records:
                if isinstance(record, Message):
                    got.append((record.log_time, record.data))
    assert 2000 <= len(got) < 3000 and got == items[:len(got)]
    lost = sum(len(d) + 31 for _, d in items[len(got):])  # 31 bytes of record header each
    assert lost <= 64 * 1024 + 512  # less than one chunk: < 0.1 s at 1 MB/s

    run = read_run(path)
    assert not run.finished and dict(run.metadata['gear_hil']) == {'seed': '7'}
    assert run.counts == {'/joint_states': len(got)}
    assert [(m.log_time_ns, m.data) for m in read_messages(path)] == got
    four.assert_same(four.message('/joint_states', 5, 5_000_000), run.decode('/joint_states')[5])

    # a chunk write torn by the kill (the file ends inside it): read up to the chunk before
    data = path.read_bytes()
    pos, chunks = 8, []
    while pos < len(data):
        opcode, length = struct.unpack('<BQ', data[pos:pos + 9])
        if opcode == 0x06:  # chunk
            chunks.append(pos)
        pos += 9 + length
    assert len(chunks) >= 6
    path.write_bytes(data[:chunks[-1] + 100])
    torn = [(m.log_time_ns, m.data) for m in read_messages(path)]
    assert len(got) - 400 < len(torn) < len(got) and torn == items[:len(torn)]
    assert read_run(path).counts == {'/joint_states': len(torn)}
