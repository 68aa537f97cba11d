"""MCAP recordings in rosbag2's layout, shared by the recorder node and the offline simulator.

Both writers hand over CDR bytes: the recorder node the raw bytes of a
``create_subscription(..., raw=True)`` callback, the simulator the output of
``rclpy.serialization.serialize_message``. Files follow rosbag2's MCAP storage so
``ros2 bag``, Foxglove, ``mcap`` and ``rosbags`` read them:

- header profile ``ros2``; one schema per message type, named ``pkg/msg/Name``, encoding
  ``ros2msg``, holding the complete definition (:func:`message_definition`);
- one channel per topic, message encoding ``cdr``, channel metadata
  ``offered_qos_profiles`` (rosbag2's YAML, ``[]`` when unknown) and ``topic_type_hash``
  (the RIHS01 hash shipped with the type, when found);
- chunks of 64 KiB, zstd-compressed with CRCs, plus summary, indexes and statistics.

Crash safety: the file is opened unbuffered, so each chunk reaches the OS as soon as it is
complete; a writer that never finishes (killed process) leaves a file readable up to its last
complete chunk (:func:`read_messages` and :func:`read_run` read such files; ``finished`` tells).
Log times are whatever the caller passes (simulation time); this module never reads a clock.

This module imports no rclpy, so the simulator stays ROS-free.
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass
import functools
import json
import operator
import os
from pathlib import Path
import re
import struct
import sys
import threading
from types import MappingProxyType
from typing import Any, BinaryIO, Callable, Iterable, Iterator, Mapping, NamedTuple

from mcap.exceptions import EndOfFile
from mcap.opcode import Opcode
from mcap.records import Channel, Footer, Header, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, LIBRARY_IDENTIFIER, Writer
from mcap_ros2.decoder import DecoderFactory
import numpy as np
import yaml

from gear_hil import __version__
from gear_hil.base.errors import (MessageDefinitionError, RecordingExistsError, RecordingFormatError,
                             RecordingUsageError)

PROFILE = 'ros2'
SCHEMA_ENCODING = 'ros2msg'
MESSAGE_ENCODING = 'cdr'
LIBRARY = f'gear_hil {__version__}; {LIBRARY_IDENTIFIER}'
DEFAULT_CHUNK_SIZE = 64 * 1024
#: Chunk compressions; both codecs are hard dependencies of the ``mcap`` package.
COMPRESSIONS = {'zstd': CompressionType.ZSTD, 'lz4': CompressionType.LZ4,
                'none': CompressionType.NONE}
#: rosbag2's serialisation of "no offered QoS known": an empty YAML list.
NO_QOS_PROFILES = '[]'

_MAGIC = b'\x89MCAP0\r\n'
_FOOTER_SIZE = 1 + 8 + 20  # opcode, length, summary_start, summary_offset_start, crc
_MAX_TIME_NS = 2**63  # rosbag2 time stamps are int64 nanoseconds
_SEPARATOR = '=' * 80
_PRIMITIVES = frozenset({'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16',
                         'uint16', 'int32', 'uint32', 'int64', 'uint64', 'string', 'wstring'})
_NAME = '[A-Za-z][A-Za-z0-9_]*'
_TYPE_RE = re.compile(rf'^({_NAME})/(?:({_NAME})/)?({_NAME})$')
_ARRAY_RE = re.compile(r'\[[^\]]*\]$')


# --------------------------------------------------------------------------- definitions

def _split_type(type_name: str) -> tuple[str, str, str]:
    match = _TYPE_RE.match(type_name) if isinstance(type_name, str) else None
    if match is None:
        raise MessageDefinitionError(
            f'{type_name!r} is not a ROS message type name (want pkg/msg/Name or pkg/Name)')
    package, namespace, name = match.groups()
    return package, namespace or 'msg', name


def normalize_type_name(type_name: str) -> str:
    """Return ``pkg/msg/Name`` for ``pkg/Name`` or ``pkg/msg/Name``."""
    return '/'.join(_split_type(type_name))


def _prefixes() -> list[Path]:
    """Install prefixes searched for ``share/<pkg>/...``: AMENT_PREFIX_PATH, then sys.prefix."""
    out: list[Path] = []
    for entry in [*os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep), sys.prefix]:
        if entry and Path(entry) not in out:
            out.append(Path(entry))
    return out


def _share_file(package: str, namespace: str, name: str, suffix: str) -> Path | None:
    for prefix in _prefixes():
        path = prefix / 'share' / package / namespace / f'{name}{suffix}'
        if path.is_file():
            return path
    return None


def _msg_text(package: str, namespace: str, name: str, needed_by: str | None) -> str:
    path = _share_file(package, namespace, name, '.msg')
    if path is None:
        where = os.pathsep.join(str(p) for p in _prefixes())
        role = f' (a field type of {needed_by})' if needed_by else ''
        raise MessageDefinitionError(
            f'no definition of {package}/{namespace}/{name}{role}: '
            f'share/{package}/{namespace}/{name}.msg is under none of {where} '
            '(AMENT_PREFIX_PATH, then sys.prefix)')
    try:
        return path.read_bytes().decode('utf-8')
    except (OSError, UnicodeDecodeError) as err:
        raise MessageDefinitionError(f'{path}: cannot read message definition: {err}') from None


def _field_types(text: str, package: str) -> list[str]:
    """Non-primitive field types of a .msg text, as rosbag2 names them, sorted and unique.

    ``Name`` becomes ``package/Name``; array suffixes (``[]``, ``[3]``, ``[<=3]``) and string
    bounds (``string<=8``) are dropped; constants have primitive types, comments are skipped.
    """
    deps = set()
    for line in text.splitlines():
        line = line.strip()
        if not line or line.startswith('#'):
            continue
        base = _ARRAY_RE.sub('', line.split(None, 1)[0]).split('<=', 1)[0]
        if base not in _PRIMITIVES:
            deps.add(base if '/' in base else f'{package}/{base}')
    return sorted(deps)


@functools.lru_cache(maxsize=None)
def message_definition(type_name: str) -> str:
    """Return the complete ``ros2msg`` definition of a message type, as rosbag2 writes it.

    The type's own .msg text comes first; then every field type it depends on, recursively
    (depth first, dependencies of each type in sorted order, each type once), each preceded by
    a line of 80 ``=`` and a line ``MSG: pkg/Name``. Files are looked up as
    ``<prefix>/share/<pkg>/msg/<Name>.msg`` for each prefix in AMENT_PREFIX_PATH, then
    ``sys.prefix`` (where the PyPI ROS wheels install them). Results are cached per name;
    ``message_definition.cache_clear()`` forgets them.

    Parameters
    ----------
    type_name : str
        e.g. ``sensor_msgs/msg/JointState`` (or ``sensor_msgs/JointState``).

    Returns
    -------
    str
        The definition text.

    Raises
    ------
    MessageDefinitionError
        The name is malformed, or the .msg file of the type or of a field type is missing.

    """
    root = _split_type(type_name)
    seen = {root}

    def append(key: tuple[str, str, str], needed_by: str | None) -> str:
        text = _msg_text(*key, needed_by)
        parts = [text]
        for dep in _field_types(text, key[0]):
            dep_key = _split_type(dep)
            if dep_key not in seen:
                seen.add(dep_key)
                parts.append(f'\n{_SEPARATOR}\nMSG: {dep}\n')
                parts.append(append(dep_key, '/'.join(key)))
        return ''.join(parts)

    return append(root, None)


@functools.lru_cache(maxsize=None)
def type_hash(type_name: str) -> str:
    """Return the RIHS01 type hash shipped next to the .msg file (``<Name>.json``), or ''."""
    package, namespace, name = _split_type(type_name)
    path = _share_file(package, namespace, name, '.json')
    if path is None:
        return ''
    try:
        hashes = json.loads(path.read_text(encoding='utf-8'))['type_hashes']
        wanted = f'{package}/{namespace}/{name}'
        return next(h['hash_string'] for h in hashes if h['type_name'] == wanted)
    except (OSError, ValueError, KeyError, TypeError, StopIteration):
        return ''


def qos_profiles_yaml(profiles: Iterable[Any]) -> str:
    """Serialise QoS profiles as rosbag2's ``offered_qos_profiles`` channel metadata.

    Parameters
    ----------
    profiles : iterable
        Objects with the attributes of ``rclpy.qos.QoSProfile`` (e.g. the ``qos_profile`` of
        each ``node.get_publishers_info_by_topic(topic)`` entry): enum policies (``.name``),
        ``depth`` and durations (``.nanoseconds``).

    Returns
    -------
    str
        A YAML list, ``[]`` for no profiles.

    """
    def policy(value: Any) -> str:
        return str(getattr(value, 'name', value)).lower()

    def duration(value: Any) -> dict[str, int]:
        ns = int(getattr(value, 'nanoseconds', value))
        return {'sec': ns // 1_000_000_000, 'nsec': ns % 1_000_000_000}

    items = [{'history': policy(p.history), 'depth': int(p.depth),
              'reliability': policy(p.reliability), 'durability': policy(p.durability),
              'deadline': duration(p.deadline), 'lifespan': duration(p.lifespan),
              'liveliness': policy(p.liveliness),
              'liveliness_lease_duration': duration(p.liveliness_lease_duration),
              'avoid_ros_namespace_conventions': bool(p.avoid_ros_namespace_conventions)}
             for p in profiles]
    if not items:
        return NO_QOS_PROFILES
    return yaml.safe_dump(items, sort_keys=False, default_flow_style=False).rstrip('\n')


# --------------------------------------------------------------------------- writing

def _str_map(what: str, data: Any) -> dict[str, str]:
    if not isinstance(data, Mapping) or not all(
            isinstance(k, str) and isinstance(v, str) for k, v in data.items()):
        raise RecordingUsageError(f'{what}: must be a mapping of str to str')
    return dict(data)


def _time_ns(what: str, value: Any) -> int:
    try:
        ns = operator.index(value)
    except TypeError:
        raise RecordingUsageError(
            f'{what} must be an integer number of nanoseconds, got {value!r}') from None
    if not 0 <= ns < _MAX_TIME_NS:
        raise RecordingUsageError(f'{what} = {ns} is outside [0, 2**63) ns')
    return ns


class _UnbufferedStream:
    """Write side of an unbuffered file: every ``write`` has reached the OS when it returns.

    The mcap writer issues one write per chunk (and one for its message indexes), so each
    complete chunk is in the OS page cache as soon as it is built, and survives the process.
    """

    def __init__(self, raw: BinaryIO):
        self._raw = raw

    def write(self, data: bytes) -> int:
        view = memoryview(data)
        while view:
            view = view[self._raw.write(view):]
        return len(data)

    def tell(self) -> int:
        return self._raw.tell()

    def flush(self) -> None:
        """Do nothing: nothing is buffered."""

    def close(self) -> None:
        self._raw.close()


class McapWriter:
    """Write one MCAP recording in rosbag2's layout; never overwrites a file.

    Use as a context manager (``finish`` on exit, also when the block raises) or call
    :meth:`finish`. Thread-safe: callbacks of several executor threads may share one writer.

    Parameters
    ----------
    path : str or Path
        New file; it must not exist (it is opened with mode ``'xb'``).
    metadata : mapping of str to mapping of str to str, optional
        Metadata records written right after the header (so killed runs keep them).
    chunk_size : int
        Uncompressed bytes per chunk (default 64 KiB: about 65 ms of data at 1 MB/s, which is
        what a killed process can lose).
    compression : {'zstd', 'lz4', 'none'}
        Chunk compression. zstd (the default, as rosbag2's) and lz4 need nothing beyond the
        ``mcap`` package, which depends on both codecs.

    Raises
    ------
    RecordingExistsError
        ``path`` exists.
    RecordingUsageError
        Bad ``metadata``, ``chunk_size`` or ``compression``.

    """

    def __init__(self, path: str | os.PathLike[str], *,
                 metadata: Mapping[str, Mapping[str, str]] | None = None,
                 chunk_size: int = DEFAULT_CHUNK_SIZE, compression: str = 'zstd'):
        if compression not in COMPRESSIONS:
            raise RecordingUsageError(
                f'compression {compression!r}: choose one of {", ".join(COMPRESSIONS)}')
        if isinstance(chunk_size, bool) or not isinstance(chunk_size, int) or chunk_size < 1:
            raise RecordingUsageError(f'chunk_size {chunk_size!r}: must be a positive integer')
        if metadata is not None and not isinstance(metadata, Mapping):
            raise RecordingUsageError('metadata: must map record names to str->str mappings')
        records = {}
        for name, data in (metadata or {}).items():
            records[self._check_metadata_name(name)] = _str_map(f'metadata {name!r}', data)
        self.path = Path(path)
        try:
            raw = open(self.path, 'xb', buffering=0)
        except FileExistsError:
            raise RecordingExistsError(str(self.path)) from None
        self._stream = _UnbufferedStream(raw)
        self._lock = threading.Lock()
        self._finished = False
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, tuple[int, str]] = {}
        self._counts: dict[str, int] = {}
        self._metadata_names: set[str] = set()
        try:
            self._writer = Writer(self._stream, chunk_size=chunk_size,
                                  compression=COMPRESSIONS[compression], enable_data_crcs=True)
            self._writer.start(profile=PROFILE, library=LIBRARY)
            for name, data in records.items():
                self._add_metadata(name, data)
        except BaseException:
            raw.close()
            raise

    @staticmethod
    def _check_metadata_name(name: Any) -> str:
        if not isinstance(name, str) or not name:
            raise RecordingUsageError(f'metadata name {name!r}: must be a non-empty str')
        return name

    def __enter__(self) -> McapWriter:
        """Return the writer."""
        return self

    def __exit__(self, exc_type: Any, exc: Any, tb: Any) -> None:
        """Finish the file; when the block raised, finish quietly and let its error through."""
        if exc_type is None:
            self.finish()
        else:
            with contextlib.suppress(Exception):
                self.finish()

    @property
    def finished(self) -> bool:
        """Whether :meth:`finish` has run."""
        return self._finished

    @property
    def counts(self) -> dict[str, int]:
        """Messages written so far, per topic (a copy)."""
        with self._lock:
            return dict(self._counts)

    def _check_open(self) -> None:
        if self._finished:
            raise RecordingUsageError(f'{self.path}: writer is finished')

    def add_channel(self, topic: str, type_name: str, *,
                    metadata: Mapping[str, str] | None = None) -> int:
        """Register a topic; register its type's schema on first use.

        Parameters
        ----------
        topic : str
            Topic name, e.g. ``/joint_states``.
        type_name : str
            Message type, e.g. ``sensor_msgs/msg/JointState``.
        metadata : mapping of str to str, optional
            Channel metadata over the defaults ``offered_qos_profiles`` = ``[]`` and
            ``topic_type_hash`` (see :func:`qos_profiles_yaml`).

        Returns
        -------
        int
            Channel id; the same id when the topic is registered again with the same type.

        Raises
        ------
        RecordingUsageError
            The topic is registered with another type, or the writer is finished.
        MessageDefinitionError
            The type's definition cannot be found.

        """
        if not isinstance(topic, str) or not topic:
            raise RecordingUsageError(f'topic {topic!r}: must be a non-empty str')
        type_name = normalize_type_name(type_name)
        extra = _str_map(f'channel metadata of {topic}', metadata or {})
        with self._lock:
            self._check_open()
            if topic in self._channels:
                channel_id, known = self._channels[topic]
                if known != type_name:
                    raise RecordingUsageError(
                        f'{topic}: already recorded as {known}, cannot add it as {type_name}')
                return channel_id
            schema_id = self._schemas.get(type_name)
            if schema_id is None:
                text = message_definition(type_name)
                schema_id = self._writer.register_schema(
                    name=type_name, encoding=SCHEMA_ENCODING, data=text.encode('utf-8'))
                self._schemas[type_name] = schema_id
            channel_metadata = {'offered_qos_profiles': NO_QOS_PROFILES}
            if digest := type_hash(type_name):
                channel_metadata['topic_type_hash'] = digest
            channel_metadata.update(extra)
            channel_id = self._writer.register_channel(
                topic=topic, message_encoding=MESSAGE_ENCODING, schema_id=schema_id,
                metadata=channel_metadata)
            self._channels[topic] = (channel_id, type_name)
            self._counts[topic] = 0
            return channel_id

    def write(self, topic: str, data: bytes, log_time_ns: int,
              publish_time_ns: int | None = None) -> None:
        """Append one CDR-serialized message.

        Parameters
        ----------
        topic : str
            A topic registered with :meth:`add_channel`.
        data : bytes
            The CDR bytes (``serialize_message`` output or a raw subscription's message).
        log_time_ns : int
            Log time in nanoseconds, as given (simulation time; no clock is read here).
        publish_time_ns : int, optional
            Publish time in nanoseconds; default ``log_time_ns``.

        Raises
        ------
        RecordingUsageError
            Unknown topic, bad time, data not bytes, or the writer is finished.

        """
        log_time = _time_ns('log_time_ns', log_time_ns)
        publish_time = (log_time if publish_time_ns is None
                        else _time_ns('publish_time_ns', publish_time_ns))
        if not isinstance(data, bytes):
            if not isinstance(data, (bytearray, memoryview)):
                raise RecordingUsageError(
                    f'{topic}: data must be bytes, got {type(data).__name__}')
            data = bytes(data)
        with self._lock:
            self._check_open()
            try:
                channel_id, _ = self._channels[topic]
            except KeyError:
                raise RecordingUsageError(
                    f'{topic}: no such channel; call add_channel(topic, type_name) first'
                ) from None
            count = self._counts[topic] + 1
            self._writer.add_message(channel_id=channel_id, log_time=log_time, data=data,
                                     publish_time=publish_time, sequence=count % 2**32)
            self._counts[topic] = count

    def add_metadata(self, name: str, data: Mapping[str, str]) -> None:
        """Write a metadata record now (between chunks); each name at most once.

        Raises
        ------
        RecordingUsageError
            Name used already, not str->str data, or the writer is finished.

        """
        name = self._check_metadata_name(name)
        data = _str_map(f'metadata {name!r}', data)
        with self._lock:
            self._check_open()
            self._add_metadata(name, data)

    def _add_metadata(self, name: str, data: dict[str, str]) -> None:
        if name in self._metadata_names:
            raise RecordingUsageError(f'metadata {name!r}: written already')
        self._writer.add_metadata(name, data)
        self._metadata_names.add(name)

    def flush(self) -> None:
        """Close the open chunk now and hand it to the OS (e.g. once a second at low rates)."""
        with self._lock:
            self._check_open()
            self._writer.flush()

    def finish(self) -> None:
        """Write the last chunk, the summary and the footer, and close the file (idempotent)."""
        with self._lock:
            if self._finished:
                return
            self._finished = True
            try:
                self._writer.finish()
            finally:
                self._stream.close()


# --------------------------------------------------------------------------- reading

class RecordedMessage(NamedTuple):
    """One message read back: topic, log time in ns and the CDR bytes."""

    topic: str
    log_time_ns: int
    data: bytes


class _Prefix:
    """Read side of a file cut at ``end`` (the end of its last complete record)."""

    def __init__(self, raw: BinaryIO, end: int):
        self._raw = raw
        self.end = end
        self.pos = 0

    def read(self, size: int = -1) -> bytes:
        left = self.end - self.pos
        data = self._raw.read(left if size is None or size < 0 else min(size, left))
        self.pos += len(data)
        return data


def _has_footer(f: BinaryIO, size: int) -> bool:
    if size < 2 * len(_MAGIC) + _FOOTER_SIZE:
        return False
    f.seek(size - len(_MAGIC) - _FOOTER_SIZE)
    tail = f.read(_FOOTER_SIZE + len(_MAGIC))
    return (tail[-len(_MAGIC):] == _MAGIC
            and tail[:9] == struct.pack('<BQ', Opcode.FOOTER, _FOOTER_SIZE - 9))


def _complete_end(f: BinaryIO, size: int) -> int:
    """Offset just past the last top-level record that lies wholly in the file."""
    pos = len(_MAGIC)
    while pos + 9 <= size:
        f.seek(pos)
        _, length = struct.unpack('<BQ', f.read(9))
        if pos + 9 + length > size:
            break
        pos += 9 + length
    return pos


def _one_line(err: BaseException) -> str:
    text = ' '.join(str(err).split())
    return f'{type(err).__name__}: {text}' if text else type(err).__name__


def _records(path: Path, opened: Callable[[Any], None] | None = None) -> Iterator[Any]:
    """MCAP records of a file, CRCs checked; an unfinished file ends at its last whole record.

    ``opened``, if given, is called with the open file first (a caller may ``tell()`` how
    far the reading has come).
    """
    with open(path, 'rb') as f:
        if opened is not None:
            opened(f)
        size = os.fstat(f.fileno()).st_size
        if f.read(len(_MAGIC)) != _MAGIC:
            raise RecordingFormatError(f'{path}: not an MCAP file (no MCAP magic at the start)')
        finished = _has_footer(f, size)
        end = size if finished else _complete_end(f, size)
        f.seek(0)
        source = f if finished else _Prefix(f, end)
        try:
            yield from StreamReader(source, validate_crcs=True).records
        except EndOfFile:
            if finished or source.pos != source.end:
                raise RecordingFormatError(
                    f'{path}: corrupt MCAP file (a record runs past the end of the data)'
                ) from None
        except Exception as err:  # whatever a damaged file makes the parser raise
            raise RecordingFormatError(f'{path}: corrupt MCAP file ({_one_line(err)})') from err


def read_messages(path: str | os.PathLike[str],
                  topics: str | Iterable[str] | None = None) -> Iterator[RecordedMessage]:
    """Iterate over the messages of a recording in file (write) order, CRCs checked.

    Unfinished recordings (writer killed) yield every message of their complete chunks.

    Parameters
    ----------
    path : str or Path
        The MCAP file.
    topics : str or iterable of str, optional
        Only these topics (default all).

    Yields
    ------
    RecordedMessage
        ``(topic, log_time_ns, data)``.

    Raises
    ------
    RecordingFormatError
        Not MCAP, or corrupt (raised while iterating).

    """
    path = Path(path)
    wanted = None if topics is None else {topics} if isinstance(topics, str) else set(topics)
    channels: dict[int, str] = {}
    for record in _records(path):
        if isinstance(record, Channel):
            channels[record.id] = record.topic
        elif isinstance(record, Message):
            topic = channels.get(record.channel_id)
            if topic is None:
                raise RecordingFormatError(
                    f'{path}: corrupt MCAP file (message on unknown channel {record.channel_id})')
            if wanted is None or topic in wanted:
                yield RecordedMessage(topic, record.log_time, record.data)


def _frozen_times(values: list[int]) -> np.ndarray:
    out = np.array(values, dtype=np.int64)
    out.setflags(write=False)
    return out


@dataclass(frozen=True, eq=False)
class TopicRecording:
    """The messages of one topic: times (int64 ns, read-only arrays) and CDR bytes."""

    topic: str
    type_name: str
    schema_encoding: str
    definition: str
    message_encoding: str
    channel_metadata: Mapping[str, str]
    log_time_ns: np.ndarray
    publish_time_ns: np.ndarray
    data: tuple[bytes, ...]

    def __len__(self) -> int:
        """Return the number of messages."""
        return len(self.data)

    def decode(self) -> list[Any]:
        """Decode every message with mcap_ros2 (objects with the message's fields).

        Raises
        ------
        RecordingFormatError
            No ros2msg schema or CDR encoding, or a message does not decode.

        """
        schema = Schema(id=1, name=self.type_name, encoding=self.schema_encoding,
                        data=self.definition.encode('utf-8'))
        try:
            decoder = DecoderFactory().decoder_for(self.message_encoding, schema)
        except Exception as err:
            raise RecordingFormatError(
                f'{self.topic}: schema {self.type_name!r} does not parse ({_one_line(err)})'
            ) from err
        if decoder is None:
            raise RecordingFormatError(
                f'{self.topic}: cannot decode {self.message_encoding!r} messages with a '
                f'{self.schema_encoding!r} schema (need cdr and ros2msg)')
        out = []
        for i, data in enumerate(self.data):
            try:
                out.append(decoder(data))
            except Exception as err:
                raise RecordingFormatError(
                    f'{self.topic}: message {i} is not a valid {self.type_name} '
                    f'({_one_line(err)})') from err
        return out


@dataclass(frozen=True, eq=False)
class RunRecording:
    """A whole recording read back by :func:`read_run`.

    Attributes
    ----------
    path : Path
        The file.
    profile : str
        MCAP header profile (``ros2`` for ours).
    topics : mapping of str to TopicRecording
        Per topic, in order of first registration; topics without messages included.
    metadata : mapping of str to mapping of str to str
        Metadata records by name (a later record of the same name wins).
    schemas : mapping of str to str
        Schema name (message type) -> definition text.
    finished : bool
        Whether the writer finished (footer present); False for a killed writer's file.

    """

    path: Path
    profile: str
    topics: Mapping[str, TopicRecording]
    metadata: Mapping[str, Mapping[str, str]]
    schemas: Mapping[str, str]
    finished: bool

    @property
    def counts(self) -> dict[str, int]:
        """Messages per topic."""
        return {topic: len(rec) for topic, rec in self.topics.items()}

    def __getitem__(self, topic: str) -> TopicRecording:
        """Return the recording of one topic."""
        return self.topics[topic]

    def decode(self, topic: str) -> list[Any]:
        """Decode the messages of one topic with mcap_ros2 (see :meth:`TopicRecording.decode`)."""
        return self.topics[topic].decode()


def read_run(path: str | os.PathLike[str]) -> RunRecording:
    """Read a whole recording (finished or not) into memory, CRCs checked.

    Raises
    ------
    RecordingFormatError
        Not MCAP, corrupt, or a topic recorded with two message types.

    """
    path = Path(path)
    profile = ''
    finished = False
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    metadata: dict[str, Mapping[str, str]] = {}
    columns: dict[str, tuple[list[int], list[int], list[bytes]]] = {}
    for record in _records(path):
        if isinstance(record, Message):
            channel = channels.get(record.channel_id)
            if channel is None:
                raise RecordingFormatError(
                    f'{path}: corrupt MCAP file (message on unknown channel {record.channel_id})')
            log, pub, data = columns[channel.topic]
            log.append(record.log_time)
            pub.append(record.publish_time)
            data.append(record.data)
        elif isinstance(record, Schema):
            schemas[record.id] = record
        elif isinstance(record, Channel):
            if record.schema_id and record.schema_id not in schemas:
                raise RecordingFormatError(
                    f'{path}: corrupt MCAP file (channel {record.topic} has no schema)')
            known = next((c for c in channels.values() if c.topic == record.topic), None)
            if known is not None and known.schema_id and record.schema_id and (
                    schemas[known.schema_id].name != schemas[record.schema_id].name):
                raise RecordingFormatError(
                    f'{path}: topic {record.topic} is recorded with two message types')
            channels.setdefault(record.id, known or record)
            columns.setdefault(record.topic, ([], [], []))
        elif isinstance(record, Metadata):
            metadata[record.name] = MappingProxyType(dict(record.metadata))
        elif isinstance(record, Header):
            profile = record.profile
        elif isinstance(record, Footer):
            finished = True
    topics = {}
    for topic, (log, pub, data) in columns.items():
        channel = next(c for c in channels.values() if c.topic == topic)
        schema = schemas.get(channel.schema_id)
        try:
            log_arr, pub_arr = _frozen_times(log), _frozen_times(pub)
        except OverflowError:
            raise RecordingFormatError(f'{path}: {topic} has time stamps past 2**63 ns') from None
        topics[topic] = TopicRecording(
            topic=topic, type_name=schema.name if schema else '',
            schema_encoding=schema.encoding if schema else '',
            definition=schema.data.decode('utf-8', 'replace') if schema else '',
            message_encoding=channel.message_encoding,
            channel_metadata=MappingProxyType(dict(channel.metadata)),
            log_time_ns=log_arr, publish_time_ns=pub_arr, data=tuple(data))
    return RunRecording(
        path=path, profile=profile, topics=MappingProxyType(topics),
        metadata=MappingProxyType(metadata),
        schemas=MappingProxyType({s.name: s.data.decode('utf-8', 'replace')
                                  for s in schemas.values()}),
        finished=finished)


__all__ = ['COMPRESSIONS', 'DEFAULT_CHUNK_SIZE', 'McapWriter', 'RecordedMessage',
           'RunRecording', 'TopicRecording', 'message_definition', 'normalize_type_name',
           'qos_profiles_yaml', 'read_messages', 'read_run', 'type_hash']
