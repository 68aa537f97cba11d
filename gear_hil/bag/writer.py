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

"""The MCAP writer, rosbag2's layout, shared by the recorder node and the offline simulator.

Both writers hand over CDR bytes: the recorder node the raw bytes of a
``create_subscription(..., raw=True)`` callback, the simulator the output of
``rclpy.serialization.serialize_message``. Files follow rosbag2's MCAP storage so
``ros2 bag``, Foxglove, ``mcap`` and ``rosbags`` read them:

- header profile ``ros2``; one schema per message type, named ``pkg/msg/Name``, encoding
  ``ros2msg``, holding the complete definition
  (:func:`gear_hil.bag.definitions.message_definition`);
- one channel per topic, message encoding ``cdr``, channel metadata
  ``offered_qos_profiles`` (rosbag2's YAML, ``[]`` when unknown,
  :mod:`gear_hil.bag.qos`) and ``topic_type_hash``
  (the RIHS01 hash shipped with the type, when found);
- chunks of 64 KiB, zstd-compressed with CRCs, plus summary, indexes and statistics;
- rosbag2's metadata record ``rosbag2`` (``serialized_metadata``, ``ROS_DISTRO``), written
  first and again, with the final counts, when the writer finishes, as Jazzy's storage
  plugin does (:mod:`gear_hil.bag.rosbag2`).

``bag_folder=True`` writes a rosbag2 bag folder instead of one file: the folder is created
(never an existing one) and holds ``<name>_0.mcap`` and, once finished, ``metadata.yaml``,
so ``ros2 bag info``/``play`` and ``rosbags.rosbag2.Reader`` open the folder.
:func:`new_recording` chooses by the path, as ``ros2 bag record -o`` names a folder.

Crash safety: the file is opened unbuffered, so each chunk reaches the OS as soon as it is
complete; a writer that never finishes (killed process) leaves a file readable up to its last
complete chunk (:mod:`gear_hil.bag.reader` reads such files; ``finished`` tells).
Log times are whatever the caller passes (simulation time); this module never reads a clock.

This module imports no rclpy, so the simulator stays ROS-free.
"""

from __future__ import annotations

import contextlib
import operator
import os
from pathlib import Path
import threading
from typing import Any, BinaryIO, Mapping

from gear_hil import __version__
from gear_hil.bag.definitions import message_definition, normalize_type_name, type_hash
from gear_hil.bag.qos import NO_QOS_PROFILES
from gear_hil.bag.rosbag2 import (bag_file_name, bag_metadata, BagTopic, is_bag_folder,
                                  METADATA_FILE, metadata_yaml, ROSBAG2_RECORD,
                                  serialized_metadata)
from gear_hil.base.errors import RecordingExistsError, RecordingUsageError
from mcap.writer import CompressionType, LIBRARY_IDENTIFIER, Writer
import yaml

__all__ = ['COMPRESSIONS', 'DEFAULT_CHUNK_SIZE', 'LIBRARY', 'McapWriter', 'new_recording']

PROFILE = 'ros2'
SCHEMA_ENCODING = 'ros2msg'
MESSAGE_ENCODING = 'cdr'
LIBRARY = f'gear_hil {__version__}; {LIBRARY_IDENTIFIER}'
DEFAULT_CHUNK_SIZE = 64 * 1024
#: Chunk compressions; both codecs are hard dependencies of the ``mcap`` package.
COMPRESSIONS = {'zstd': CompressionType.ZSTD, 'lz4': CompressionType.LZ4,
                'none': CompressionType.NONE}
_MAX_TIME_NS = 2**63  # rosbag2 time stamps are int64 nanoseconds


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
        New file; it must not exist (it is opened with mode ``'xb'``). With ``bag_folder``,
        the new bag folder (created; it must not exist).
    metadata : mapping of str to mapping of str to str, optional
        Metadata records written right after the header (so killed runs keep them).
        The name ``rosbag2`` is the writer's own.
    chunk_size : int
        Uncompressed bytes per chunk (default 64 KiB: about 65 ms of data at 1 MB/s, which is
        what a killed process can lose).
    compression : {'zstd', 'lz4', 'none'}
        Chunk compression. zstd (the default, as rosbag2's) and lz4 need nothing beyond the
        ``mcap`` package, which depends on both codecs.
    bag_folder : bool
        Write a rosbag2 bag folder at ``path`` (its file is :attr:`path`, the folder
        :attr:`folder`).
    custom_data : mapping of str to str, optional
        rosbag2's ``custom_data`` of the bag metadata (``ros2 bag record --custom-data``).

    Raises
    ------
    RecordingExistsError
        ``path`` exists.
    RecordingUsageError
        Bad ``metadata``, ``chunk_size`` or ``compression``.

    """

    def __init__(self, path: str | os.PathLike[str], *,
                 metadata: Mapping[str, Mapping[str, str]] | None = None,
                 chunk_size: int = DEFAULT_CHUNK_SIZE, compression: str = 'zstd',
                 bag_folder: bool = False, custom_data: Mapping[str, str] | None = None):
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
        self._custom_data = _str_map('custom_data', custom_data or {})
        self.folder = Path(path) if bag_folder else None
        self.path = self.folder / bag_file_name(path) if bag_folder else Path(path)
        try:
            if self.folder is not None:
                self.folder.mkdir()
            raw = open(self.path, 'xb', buffering=0)
        except FileExistsError:
            raise RecordingExistsError(str(self.folder or self.path)) from None
        self._stream = _UnbufferedStream(raw)
        self._lock = threading.Lock()
        self._finished = False
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, tuple[int, str]] = {}
        self._counts: dict[str, int] = {}
        self._metadata_names: set[str] = {ROSBAG2_RECORD}
        self._topics: dict[str, tuple[str, str, str]] = {}  # topic: type, QoS YAML, hash
        self._times: list[int] = []  # first and last log time
        try:
            self._writer = Writer(self._stream, chunk_size=chunk_size,
                                  compression=COMPRESSIONS[compression], enable_data_crcs=True)
            self._writer.start(profile=PROFILE, library=LIBRARY)
            self._writer.add_metadata(ROSBAG2_RECORD, serialized_metadata(self._bag_metadata()))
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

    def bag_metadata(self) -> dict[str, Any]:
        """Return rosbag2's BagMetadata of what is written so far (:mod:`gear_hil.bag.rosbag2`)."""
        with self._lock:
            return self._bag_metadata()

    def _bag_metadata(self) -> dict[str, Any]:
        topics = [BagTopic(topic, type_name, MESSAGE_ENCODING,
                           yaml.safe_load(qos) or [], digest, self._counts[topic])
                  for topic, (type_name, qos, digest) in self._topics.items()]
        start, end = self._times or (0, 0)
        return bag_metadata(self.path.name, topics, start, end, self._custom_data)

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
            ``topic_type_hash`` (see :func:`gear_hil.bag.qos.qos_profiles_yaml`).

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
            self._topics[topic] = (type_name, channel_metadata['offered_qos_profiles'],
                                   channel_metadata.get('topic_type_hash', ''))
            self._counts[topic] = 0
            return channel_id

    def write(self, topic: str, data: bytes, log_time_ns: int,
              publish_time_ns: int | None = None) -> int:
        """Append one CDR-serialized message; return how many ``topic`` now holds.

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

        Returns
        -------
        int
            The messages written on ``topic`` so far, this one included.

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
            times = self._times
            if not times:
                times[:] = [log_time, log_time]
            else:
                times[0], times[1] = min(times[0], log_time), max(times[1], log_time)
            return count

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
        """Write the last chunk, the summary and the footer, and close the file (idempotent).

        The final ``rosbag2`` record goes before the summary; a bag folder gets its
        metadata.yaml once the file is complete.
        """
        with self._lock:
            if self._finished:
                return
            self._finished = True
            metadata = self._bag_metadata()
            try:
                self._writer.add_metadata(ROSBAG2_RECORD, serialized_metadata(metadata))
                self._writer.finish()
            finally:
                self._stream.close()
            if self.folder is not None:
                with open(self.folder / METADATA_FILE, 'x', encoding='utf-8') as f:
                    f.write(metadata_yaml(metadata))


def new_recording(path: str | os.PathLike[str], **kwargs: Any) -> McapWriter:
    """Return a writer of a new recording: a bag folder, or a file for a path ending ``.mcap``.

    ``kwargs`` go to :class:`McapWriter`; the rule is :func:`gear_hil.bag.rosbag2.is_bag_folder`.
    """
    return McapWriter(path, bag_folder=is_bag_folder(path), **kwargs)
