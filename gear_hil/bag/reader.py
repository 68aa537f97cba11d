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

"""Reading recordings back with the mcap library: message by message, or a whole run.

:func:`read_messages` iterates over ``(topic, log_time_ns, data)``; :func:`read_run` reads a
whole recording into a :class:`RunRecording` (per topic, times as arrays and the CDR bytes,
decoded on demand with mcap_ros2). Both check CRCs and read an unfinished recording (writer
killed) up to its last complete record (:func:`gear_hil.bag.mcapfile.records`). Either takes
an MCAP file or a rosbag2 bag folder of one file (:func:`gear_hil.bag.rosbag2.recording_file`).

This module imports no rclpy.
"""

from __future__ import annotations

from dataclasses import dataclass
import os
from pathlib import Path
from types import MappingProxyType
from typing import Any, Iterable, Iterator, Mapping, NamedTuple

from gear_hil.bag.mcapfile import one_line, records
from gear_hil.bag.rosbag2 import recording_file
from gear_hil.base.errors import RecordingFormatError
from mcap.records import Channel, Footer, Header, Message, Metadata, Schema
from mcap_ros2.decoder import DecoderFactory
import numpy as np

__all__ = ['RecordedMessage', 'RunRecording', 'TopicRecording', 'read_messages', 'read_run']


class RecordedMessage(NamedTuple):
    """One message read back: topic, log time in ns and the CDR bytes."""

    topic: str
    log_time_ns: int
    data: bytes


def read_messages(path: str | os.PathLike[str],
                  topics: str | Iterable[str] | None = None) -> Iterator[RecordedMessage]:
    """Iterate over the messages of a recording in file (write) order, CRCs checked.

    Unfinished recordings (writer killed) yield every message of their complete chunks.

    Parameters
    ----------
    path : str or Path
        The MCAP file, or a bag folder of one.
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
    path = recording_file(path)
    wanted = None if topics is None else {topics} if isinstance(topics, str) else set(topics)
    channels: dict[int, str] = {}
    for record in records(path):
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
                f'{self.topic}: schema {self.type_name!r} does not parse ({one_line(err)})'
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
                    f'({one_line(err)})') from err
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
    path = recording_file(path)
    profile = ''
    finished = False
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    metadata: dict[str, Mapping[str, str]] = {}
    columns: dict[str, tuple[list[int], list[int], list[bytes]]] = {}
    for record in records(path):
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
