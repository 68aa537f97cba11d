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

"""Tests of gear_hil.bag.columnar: columns equal the library decoder, on every topic and path."""

import os

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from gear_hil.bag.cdr import COLUMNAR_TYPES
from gear_hil.bag.columnar import read_columns
from gear_hil.bag.definitions import message_definition
from gear_hil.bag.reader import read_run
from gear_hil.bag.writer import McapWriter
from gear_hil.base.errors import RecordingFormatError
from gear_hil.base.params import from_mapping
from gear_hil.contract import messages as itf, topics as names
from gear_hil.nodes.export import write_offline_mcap
from gear_hil.sim.simulate import SimConfig, simulate
from mcap.writer import CompressionType, IndexType, Writer
import numpy as np
import pytest
from rclpy.serialization import serialize_message

JOINT = 'sensor_msgs/msg/JointState'


@pytest.fixture(scope='module')
def recording(tmp_path_factory):
    """Return a 1.2 s active run written by the offline exporter (about 20 chunks)."""
    cfg = from_mapping(SimConfig, {'mode': 'active', 'duration_s': 1.2, 'settle_s': 0.2,
                                   'runway': {'seed': 5}})
    path = tmp_path_factory.mktemp('columnar') / 'run.mcap'
    write_offline_mcap(path, cfg, simulate(cfg, keep=True))
    return path


def _library_columns(rec):
    """Return what mcap_ros2 decodes, as the columns read_columns gives."""
    msgs = rec.decode()
    if rec.type_name == 'rosgraph_msgs/msg/Clock':
        return [m.clock.sec * 10**9 + m.clock.nanosec for m in msgs], {}, None
    stamps = [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in msgs]
    if rec.type_name == 'geometry_msgs/msg/AccelStamped':
        return stamps, {
            'linear': [[m.accel.linear.x, m.accel.linear.y, m.accel.linear.z] for m in msgs],
            'angular': [[m.accel.angular.x, m.accel.angular.y, m.accel.angular.z]
                        for m in msgs]}, None
    if rec.type_name == JOINT:
        names_ = {tuple(m.name) for m in msgs}
        return stamps, {f: [list(getattr(m, f)) for m in msgs]
                        for f in ('position', 'velocity', 'effort')}, (
                            names_.pop() if len(names_) == 1 else None)
    return stamps, {}, None


def _assert_equals_library(path, cols, topics=None):
    lib = read_run(path)
    assert set(cols.topics) == set(topics or lib.topics)
    for topic, c in cols.topics.items():
        rec = lib[topic]
        stamps, fields, joint_names = _library_columns(rec)
        assert c.type_name == rec.type_name
        assert np.array_equal(c.log_time_ns, rec.log_time_ns), topic
        assert c.stamp_ns.dtype == np.int64 and c.stamp_ns.tolist() == stamps, topic
        assert set(c.fields) == set(fields), topic
        for f, rows in fields.items():
            expected = np.array(rows, float).reshape(len(rows), -1 if rows else 0)
            assert c[f].shape == expected.shape, (topic, f)
            # bit for bit: the same doubles
            assert c[f].tobytes() == expected.tobytes(), (topic, f)
        assert c.names == joint_names, topic


def test_every_topic_equals_the_library_decoder(recording):
    cols = read_columns(recording)
    # In order of registration, the controller state (v1.2) too.
    assert list(cols.topics) == list(itf.recorded_topics(state=True))
    _assert_equals_library(recording, cols)
    assert cols.finished and cols.profile == 'ros2'
    assert set(cols.metadata) == {'gear_hil', 'gear_hil.counts', 'rosbag2'}


def test_the_contract_topics_take_the_columnar_path(recording):
    cols = read_columns(recording)
    n = 1200
    for topic, c in cols.topics.items():
        if topic == names.DIAGNOSTICS:
            assert len(c) == 0
            continue
        assert dict(c.decoders) == {'columnar': n, 'library': 0}, topic
    assert cols[names.RUNWAY].names == ('nose', 'left_main', 'right_main')
    assert cols[names.RUNWAY]['effort'].shape == (n, 0)
    assert cols[names.valve_topic('nose')]['velocity'].shape == (n, 0)


def test_blocks_of_one_chunk_give_the_same_columns(recording):
    whole, small = read_columns(recording), read_columns(recording, block_bytes=1)
    for topic, c in whole.topics.items():
        assert np.array_equal(small[topic].stamp_ns, c.stamp_ns)
        for f, v in c.fields.items():
            assert np.array_equal(small[topic][f], v)


def test_topics_fields_and_log_times_can_be_left_out(recording):
    full = read_columns(recording)
    some = read_columns(recording, [names.AIRFRAME_STATE, '/not/there'],
                        fields={names.AIRFRAME_STATE: ['position']}, log_times=False)
    assert list(some.topics) == [names.AIRFRAME_STATE]
    st = some[names.AIRFRAME_STATE]
    assert set(st.fields) == {'position'} and st.log_time_ns is None
    assert np.array_equal(st['position'], full[names.AIRFRAME_STATE]['position'])
    assert np.array_equal(st.stamp_ns, full[names.AIRFRAME_STATE].stamp_ns)
    assert read_columns(recording, ['/not/there']).topics == {}


def _joint(k, joint_names, position):
    msg = itf.runway_msg(k * 1_000_000, [0.0] * len(joint_names), [0.0] * len(joint_names))
    msg.name = list(joint_names)
    msg.position = [float(v) for v in position]
    msg.velocity = [float(k)] * len(position)
    msg.effort = []
    return msg


def _write_joints(path, messages, **kwargs):
    with McapWriter(path, **kwargs) as w:
        w.add_channel('/j', JOINT)
        for k, msg in enumerate(messages):
            w.write('/j', serialize_message(msg), k * 1_000_000)


def test_names_of_another_length_fall_back_to_the_library(tmp_path):
    path = tmp_path / 'names.mcap'
    msgs = [_joint(k, ['a'] if k % 3 else ['left_main'], [k + 0.5]) for k in range(30)]
    _write_joints(path, msgs)
    cols = read_columns(path)
    _assert_equals_library(path, cols)
    j = cols['/j']
    assert j.names is None  # they vary
    assert j.decoders['columnar'] + j.decoders['library'] == 30
    assert j.decoders['library'] >= 20  # every size differing from the first message's


def test_one_odd_message_keeps_its_place(tmp_path):
    path = tmp_path / 'odd.mcap'
    msgs = [_joint(k, ['tail'] if k == 17 else ['nose'], [k]) for k in range(40)]
    _write_joints(path, msgs)
    cols = read_columns(path)
    _assert_equals_library(path, cols)
    assert dict(cols['/j'].decoders) == {'columnar': 39, 'library': 1}
    assert cols['/j']['position'][:, 0].tolist() == list(range(40))


def test_arrays_of_varying_length_cannot_be_one_column(tmp_path):
    path = tmp_path / 'ragged.mcap'
    _write_joints(path, [_joint(k, ['a', 'b'], [1.0] * (1 + k % 2)) for k in range(6)])
    with pytest.raises(RecordingFormatError, match='elements in different messages'):
        read_columns(path)


def _raw_writer(path, **kwargs):
    """Return an mcap Writer with our schemas, for layouts McapWriter does not write."""
    stream = open(path, 'wb')
    w = Writer(stream, compression=kwargs.pop('compression', CompressionType.ZSTD), **kwargs)
    w.start(profile='ros2')
    ids = {}
    for topic in (names.AIRFRAME_ACCEL, names.strut_topic('nose')):
        type_name = itf.TOPICS[topic]
        sid = w.register_schema(type_name, 'ros2msg',
                                message_definition(type_name).encode('utf-8'))
        ids[topic] = w.register_channel(topic, 'cdr', sid)
    return stream, w, ids


def _fill(w, ids, n):
    for k in range(n):
        t = k * 1_000_000
        w.add_message(ids[names.AIRFRAME_ACCEL], t, serialize_message(
            itf.accel_msg(t, 0.1 * k, -0.2 * k, 0.3)), t)
        w.add_message(ids[names.strut_topic('nose')], t, serialize_message(
            itf.strut_msg('nose', t, 1e-3 * k, 2e-3, 5.0 * k)), t)


@pytest.mark.parametrize('how', ['no indexes', 'no chunks', 'small chunks, no summary'])
def test_files_without_indexes_or_chunks_read_alike(tmp_path, how):
    path = tmp_path / 'raw.mcap'
    kwargs = {'no indexes': {'index_types': IndexType.NONE},
              'no chunks': {'use_chunking': False},
              'small chunks, no summary': {'chunk_size': 2000, 'use_summary_offsets': False,
                                           'use_statistics': False}}[how]
    stream, w, ids = _raw_writer(path, **kwargs)
    _fill(w, ids, 300)
    w.finish()
    stream.close()
    cols = read_columns(path)
    _assert_equals_library(path, cols)
    assert cols[names.AIRFRAME_ACCEL]['linear'][:, 2].tolist() == pytest.approx(
        [0.1 * k for k in range(300)])
    assert cols[names.AIRFRAME_ACCEL].decoders['columnar'] == 300


@pytest.mark.parametrize('repeat', [{'repeat_channels': False, 'repeat_schemas': False},
                                    {'repeat_schemas': False}, {'repeat_channels': False}])
def test_a_summary_without_channels_or_schemas_is_not_trusted(tmp_path, repeat):
    """Channels and schemas left to the chunks: the data section is walked for them."""
    path = tmp_path / 'raw.mcap'
    stream, w, ids = _raw_writer(path, chunk_size=4000, **repeat)
    _fill(w, ids, 300)
    w.finish()
    stream.close()
    cols = read_columns(path)
    _assert_equals_library(path, cols)
    assert cols[names.AIRFRAME_ACCEL].decoders['columnar'] == 300


def test_a_topic_on_two_channels_keeps_file_order(tmp_path):
    path = tmp_path / 'two.mcap'
    stream = open(path, 'wb')
    w = Writer(stream)
    w.start(profile='ros2')
    type_name = itf.TOPICS[names.AIRFRAME_ACCEL]
    sid = w.register_schema(type_name, 'ros2msg',
                            message_definition(type_name).encode('utf-8'))
    two = [w.register_channel(names.AIRFRAME_ACCEL, 'cdr', sid) for _ in range(2)]
    for k in range(100):
        w.add_message(two[k % 2], k, serialize_message(itf.accel_msg(k, float(k), 0.0, 0.0)), k)
    w.finish()
    stream.close()
    acc = read_columns(path)[names.AIRFRAME_ACCEL]
    assert acc.stamp_ns.tolist() == list(range(100))
    assert acc['linear'][:, 2].tolist() == list(range(100))  # bounce
    assert acc.decoders['columnar'] == 100


def test_a_killed_writers_file_reads_to_its_last_whole_chunk(tmp_path, recording):
    path = tmp_path / 'cut.mcap'
    data = recording.read_bytes()
    path.write_bytes(data[:int(len(data) * 0.6)])
    cut, full = read_columns(path), read_columns(recording)
    assert not cut.finished
    n = len(cut[names.AIRFRAME_ACCEL])
    assert 100 < n < 1200
    _assert_equals_library(path, cut)  # read_run reads such files the same way
    assert np.array_equal(cut[names.AIRFRAME_ACCEL]['angular'],
                          full[names.AIRFRAME_ACCEL]['angular'][:n])


def test_a_damaged_chunk_is_an_error(tmp_path):
    path = tmp_path / 'plain.mcap'
    _write_joints(path, [_joint(k, ['nose'], [k]) for k in range(50)], compression='none')
    data = bytearray(path.read_bytes())
    at = data.index(b'nose\x00', len(data) // 3)  # a message inside the (plain) chunk
    data[at] = ord('N')
    bad = tmp_path / 'bad.mcap'
    bad.write_bytes(bytes(data))
    with pytest.raises(RecordingFormatError, match='CRC mismatch'):
        read_columns(bad)
    cols = read_columns(bad, check_crc=False)  # then the odd name goes to the library
    assert cols['/j'].decoders['library'] == 1 and cols['/j'].names is None


@pytest.mark.parametrize('content, match', [
    (b'', 'not an MCAP file'), (b'hello world, no mcap here', 'not an MCAP file'),
    (b'\x89MCAP0\r\n' + b'\x01' + (10**9).to_bytes(8, 'little'), None)])
def test_not_mcap(tmp_path, content, match):
    path = tmp_path / 'x.mcap'
    path.write_bytes(content)
    if match:
        with pytest.raises(RecordingFormatError, match=match):
            read_columns(path)
    else:  # a header that runs past the end: an unfinished file holding nothing
        cols = read_columns(path)
        assert not cols.finished and cols.topics == {}


def test_other_types_give_their_stamps(tmp_path):
    path = tmp_path / 'diag.mcap'
    with McapWriter(path) as w:
        w.add_channel(names.DIAGNOSTICS, itf.TOPICS[names.DIAGNOSTICS])
        for k in range(3):
            msg = DiagnosticArray(status=[DiagnosticStatus(name='x', message=f'm{k}')])
            msg.header.stamp = itf.to_stamp(7_000_000_000 + k)
            w.write(names.DIAGNOSTICS, serialize_message(msg), 10 + k)
    cols = read_columns(path)
    d = cols[names.DIAGNOSTICS]
    assert d.stamp_ns.tolist() == [7_000_000_000, 7_000_000_001, 7_000_000_002]
    assert d.fields == {} and dict(d.decoders) == {'columnar': 0, 'library': 3}
    assert names.DIAGNOSTICS not in COLUMNAR_TYPES.get(d.type_name, ())


def test_block_bytes_must_be_positive(recording):
    with pytest.raises(ValueError, match='block_bytes'):
        read_columns(recording, block_bytes=0)


def test_file_size_is_what_is_reported_as_progress(recording):
    seen = []
    read_columns(recording, block_bytes=50_000, progress=lambda n, total: seen.append((n, total)))
    assert len(seen) > 2 and all(t == os.path.getsize(recording) for _, t in seen)
    assert [n for n, _ in seen] == sorted(n for n, _ in seen)


def test_a_summary_that_miscounts_is_not_trusted(tmp_path, recording):
    """Statistics that do not match the indexed messages: the data section is walked."""
    data = bytearray(recording.read_bytes())
    (summary_start,) = np.frombuffer(bytes(data[-8 - 20:-8 - 12]), '<u8')
    pos = int(summary_start)
    while data[pos] != 0x0B:  # the Statistics record
        pos += 9 + int.from_bytes(data[pos + 1:pos + 9], 'little')
    count = int.from_bytes(data[pos + 9:pos + 17], 'little')
    data[pos + 9:pos + 17] = (count + 5).to_bytes(8, 'little')
    path = tmp_path / 'miscount.mcap'
    path.write_bytes(bytes(data))
    cols, ref = read_columns(path), read_columns(recording)
    for topic, c in ref.topics.items():
        assert np.array_equal(cols[topic].stamp_ns, c.stamp_ns), topic
        for f, v in c.fields.items():
            assert np.array_equal(cols[topic][f], v)
