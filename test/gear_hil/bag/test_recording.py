"""Tests of gear_hil.bag.recording: rosbag2-style MCAP files, read back by three readers."""

import array
import os
from pathlib import Path
import pickle
import signal
import struct
import subprocess
import sys

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Accel, AccelStamped, Vector3
from mcap.exceptions import EndOfFile
from mcap.reader import make_reader
from mcap.records import Message
from mcap.stream_reader import StreamReader
from mcap_ros2.decoder import DecoderFactory
import numpy as np
import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message
from rosbags.highlevel import AnyReader
from rosbags.typesys import get_types_from_msg, get_typestore, Stores
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Header

from gear_hil.base.errors import (GearHilError, MessageDefinitionError, RecordingExistsError,
                             RecordingFormatError, RecordingUsageError)
from gear_hil.bag.recording import (McapWriter, message_definition, qos_profiles_yaml,
                                read_messages, read_run, type_hash)

ROOT = Path(__file__).resolve().parents[3]
SHARE = Path(sys.prefix) / 'share'
SEP = '\n' + '=' * 80 + '\n'
MAGIC = b'\x89MCAP0\r\n'
TYPES = {'/joint_states': 'sensor_msgs/msg/JointState',
         '/accel': 'geometry_msgs/msg/AccelStamped',
         '/clock': 'rosgraph_msgs/msg/Clock',
         '/diagnostics': 'diagnostic_msgs/msg/DiagnosticArray'}
TIME = 'MSG: builtin_interfaces/Time\n'


def _msg_file(type_name):
    pkg, _, name = type_name.split('/')
    return (SHARE / pkg / 'msg' / f'{name}.msg').read_text(encoding='utf-8')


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


# --------------------------------------------------------------------------- definitions

def test_joint_state_definition_is_rosbag2s_concatenation():
    text = message_definition('sensor_msgs/msg/JointState')
    expected = (_msg_file('sensor_msgs/msg/JointState')
                + SEP + 'MSG: std_msgs/Header\n' + _msg_file('std_msgs/msg/Header')
                + SEP + TIME + _msg_file('builtin_interfaces/msg/Time'))
    assert text == expected
    assert message_definition('sensor_msgs/JointState') == text


def test_each_dependency_once_depth_first():
    text = message_definition('diagnostic_msgs/msg/DiagnosticArray')
    heads = [ln for ln in text.splitlines() if ln.startswith('MSG: ')]
    assert heads == ['MSG: diagnostic_msgs/DiagnosticStatus', 'MSG: diagnostic_msgs/KeyValue',
                     'MSG: std_msgs/Header', 'MSG: builtin_interfaces/Time']
    assert message_definition('rosgraph_msgs/msg/Clock').count('MSG: ') == 1


def test_arrays_bounds_constants_and_the_sys_prefix_fallback(tmp_path, monkeypatch):
    msg = tmp_path / 'share' / 'fake_msgs' / 'msg'
    msg.mkdir(parents=True)
    (msg / 'Thing.msg').write_text(
        '# a comment, Inner Ignored\nuint8 MODE_A=1  # constant\nfake_msgs/Inner[<=4] bounded\n'
        'Inner[] relative   # same type, package-relative\nwstring w\nstring<=8 s\n'
        'string<=5[3] names\nint32[3] fixed\nbuiltin_interfaces/Time stamp\n')
    (msg / 'Inner.msg').write_text('float64[<=3] v\n')
    monkeypatch.setenv('AMENT_PREFIX_PATH', str(tmp_path))
    message_definition.cache_clear()
    try:
        text = message_definition('fake_msgs/msg/Thing')
    finally:
        message_definition.cache_clear()
    # builtin_interfaces is not under tmp_path: found through sys.prefix
    assert text == ((msg / 'Thing.msg').read_text()
                    + SEP + TIME + _msg_file('builtin_interfaces/msg/Time')
                    + SEP + 'MSG: fake_msgs/Inner\n' + 'float64[<=3] v\n')
    types = get_types_from_msg(text, 'fake_msgs/msg/Thing')  # valid ros2msg for rosbags
    assert set(types) >= {'fake_msgs/msg/Thing', 'fake_msgs/msg/Inner',
                          'builtin_interfaces/msg/Time'}


def test_definitions_come_from_sys_prefix_without_ament_prefix_path(monkeypatch):
    monkeypatch.delenv('AMENT_PREFIX_PATH', raising=False)
    message_definition.cache_clear()
    try:
        assert message_definition('shape_msgs/msg/SolidPrimitive').startswith(
            _msg_file('shape_msgs/msg/SolidPrimitive'))
    finally:
        message_definition.cache_clear()


@pytest.mark.parametrize('name', ['nope_msgs/msg/Missing', 'JointState', 'a/b/c/d'])
def test_missing_or_malformed_type_is_a_one_line_error(name):
    with pytest.raises(MessageDefinitionError) as err:
        message_definition(name)
    assert name in str(err.value) and '\n' not in str(err.value)
    assert isinstance(err.value, (GearHilError, LookupError))


def test_missing_field_type_names_the_needing_type(tmp_path, monkeypatch):
    msg = tmp_path / 'share' / 'fake_msgs' / 'msg'
    msg.mkdir(parents=True)
    (msg / 'Outer.msg').write_text('gone_msgs/Gone g\n')
    monkeypatch.setenv('AMENT_PREFIX_PATH', str(tmp_path))
    message_definition.cache_clear()
    try:
        with pytest.raises(MessageDefinitionError, match='gone_msgs/msg/Gone.*fake_msgs/msg/Out'):
            message_definition('fake_msgs/msg/Outer')
    finally:
        message_definition.cache_clear()


# --------------------------------------------------------------------------- round trip

def test_round_trip_through_mcap_ros2_with_crcs(tmp_path):
    path = tmp_path / 'run.mcap'
    runs = _write_four_types(path)
    with open(path, 'rb') as f:
        reader = make_reader(f, validate_crcs=True, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == 'ros2'
        summary = reader.get_summary()
        assert summary.statistics.message_count == 160
        assert {s.name: s.encoding for s in summary.schemas.values()} == {
            t: 'ros2msg' for t in TYPES.values()}
        for schema in summary.schemas.values():
            assert schema.data.decode() == message_definition(schema.name)
        for channel in summary.channels.values():
            assert channel.message_encoding == 'cdr'
            assert channel.metadata['topic_type_hash'].startswith('RIHS01_')
        seen = {topic: 0 for topic in TYPES}
        for schema, channel, message, decoded in reader.iter_decoded_messages(
                log_time_order=False):
            ns, pub, orig, data = runs[channel.topic][seen[channel.topic]]
            assert message.log_time == ns and message.publish_time == (ns if pub is None else pub)
            assert message.data == data
            _assert_same(orig, decoded)
            seen[channel.topic] += 1
        assert seen == {topic: 40 for topic in TYPES}


def test_round_trip_through_rosbags(tmp_path):
    path = tmp_path / 'run.mcap'
    runs = _write_four_types(path)
    seen = {topic: 0 for topic in TYPES}
    with AnyReader([path]) as reader:  # its type store holds only the bag's own definitions
        for conn in reader.connections:
            assert conn.msgtype == TYPES[conn.topic]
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
            _assert_same(orig, reader.deserialize(raw, conn.msgtype))
            seen[conn.topic] += 1
    assert seen == {topic: 40 for topic in TYPES}


def test_rosbags_decodes_raw_bytes_with_the_schema_text(tmp_path):
    path = tmp_path / 'run.mcap'
    runs = _write_four_types(path)
    run = read_run(path)
    store = get_typestore(Stores.EMPTY)
    for text_type, text in run.schemas.items():
        store.register(get_types_from_msg(text, text_type))
    for topic, rec in run.topics.items():
        for (_, _, orig, _), data in zip(runs[topic], rec.data):
            _assert_same(orig, store.deserialize_cdr(data, rec.type_name))


def test_read_run_and_read_messages(tmp_path):
    path = tmp_path / 'run.mcap'
    runs = _write_four_types(path)
    run = read_run(path)
    assert run.finished and run.profile == 'ros2'
    assert run.counts == {topic: 40 for topic in TYPES}
    assert set(run.schemas) == set(TYPES.values())
    assert 'MSG: builtin_interfaces/Time' in run.schemas['sensor_msgs/msg/JointState']
    assert 'MSG: std_msgs/Header' in run.schemas['sensor_msgs/msg/JointState']
    for topic, rec in run.topics.items():
        assert rec.type_name == TYPES[topic] and len(rec) == 40
        np.testing.assert_array_equal(rec.log_time_ns, [r[0] for r in runs[topic]])
        np.testing.assert_array_equal(rec.publish_time_ns,
                                      [r[0] if r[1] is None else r[1] for r in runs[topic]])
        assert rec.data == tuple(r[3] for r in runs[topic])
        for (_, _, orig, _), dec in zip(runs[topic], run.decode(topic)):
            _assert_same(orig, dec)
    assert not run['/clock'].log_time_ns.flags.writeable
    got = list(read_messages(path, topics='/clock'))
    assert [(m.topic, m.log_time_ns) for m in got] == [('/clock', r[0]) for r in runs['/clock']]
    assert len(list(read_messages(path))) == 160


def test_log_time_is_what_was_passed(tmp_path):
    path = tmp_path / 'times.mcap'
    times = [0, 7, 3, 2**63 - 1, np.int64(123456789)]  # unordered, extremes, numpy ints
    with McapWriter(path) as w:
        w.add_channel('/clock', 'rosgraph_msgs/msg/Clock')
        for ns in times:
            w.write('/clock', serialize_message(Clock(clock=_stamp(int(ns)))), ns)
    assert [m.log_time_ns for m in read_messages(path)] == [int(t) for t in times]
    np.testing.assert_array_equal(read_run(path)['/clock'].publish_time_ns, times)


@pytest.mark.parametrize('compression', ['zstd', 'lz4', 'none'])
def test_compressions_and_small_chunks(tmp_path, compression):
    path = tmp_path / f'{compression}.mcap'
    payload = serialize_message(_message('/joint_states', 1, 0))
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


# --------------------------------------------------------------------------- safety

def test_an_existing_file_is_never_overwritten(tmp_path):
    path = tmp_path / 'precious.mcap'
    path.write_bytes(b'precious data')
    with pytest.raises(RecordingExistsError) as err:
        McapWriter(path)
    assert isinstance(err.value, FileExistsError) and isinstance(err.value, GearHilError)
    assert str(path) in str(err.value) and '\n' not in str(err.value)
    assert path.read_bytes() == b'precious data'
    _write_four_types(tmp_path / 'run.mcap')
    before = (tmp_path / 'run.mcap').read_bytes()
    with pytest.raises(FileExistsError):
        _write_four_types(tmp_path / 'run.mcap')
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
    expected = {**meta, 'result': {'rms': '0.5'}}
    assert {k: dict(v) for k, v in read_run(path).metadata.items()} == expected
    with open(path, 'rb') as f:
        assert {m.name: m.metadata for m in make_reader(f).iter_metadata()} == expected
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
from gear_hil.bag.recording import McapWriter
with open(sys.argv[2], 'rb') as f:
    items = pickle.load(f)
w = McapWriter(sys.argv[1], metadata={'gear_hil': {'seed': '7'}})
w.add_channel('/joint_states', 'sensor_msgs/msg/JointState')
for ns, data in items:
    w.write('/joint_states', data, ns)
os.kill(os.getpid(), signal.SIGKILL)  # no finish(), no interpreter shutdown
"""


def test_a_killed_writer_leaves_a_file_readable_up_to_its_last_chunk(tmp_path):
    items = [(k * 1_000_000, serialize_message(_message('/joint_states', k, k * 1_000_000)))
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
    _assert_same(_message('/joint_states', 5, 5_000_000), run.decode('/joint_states')[5])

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


def test_not_mcap_or_corrupt_is_a_one_line_error(tmp_path):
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
    _write_four_types(path, compression='none')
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
