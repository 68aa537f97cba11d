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

"""Columnar MCAP reading: each topic's messages decoded at once into numpy arrays (pure).

The messages come from :class:`gear_hil.bag.framing.Framer`: a file's Message records
located with numpy, a block at a time, not one Python object per message as the mcap
library's reader makes (a killed writer's file is read up to its last complete record).

Decoding. The contract's messages (sensor_msgs/JointState with fixed names,
geometry_msgs/AccelStamped, rosgraph_msgs/Clock) have one CDR layout per topic. The layout
(stamp, float64 arrays) is computed once from the first message by walking its CDR and
checked against mcap_ros2's decoding of it (:mod:`gear_hil.bag.cdr`); then each Message
record of the topic is read as one row of a numpy structured array (one fancy-indexing copy
per block). A row is used only if the record's opcode, length and channel and every byte of
CDR content outside the stamp and the floats (encapsulation, frame_id, names, sequence
lengths; not alignment padding, which rclpy leaves undefined) equal the first message's.
Any other message (other names or lengths, big-endian CDR, another type) is decoded by
mcap_ros2, in its place; :attr:`TopicColumns.decoders` counts both paths.
"""

from __future__ import annotations

from dataclasses import dataclass
import os
from pathlib import Path
import struct
from types import MappingProxyType
from typing import Callable, Iterable, Mapping

from gear_hil.bag.cdr import COLUMNAR_TYPES, Layout, message_values, record_layout
from gear_hil.bag.framing import Framer, gather
from gear_hil.bag.mcapfile import MESSAGE_HEAD, one_line, OP_LEN
from gear_hil.base.errors import RecordingFormatError
from mcap.opcode import Opcode
from mcap.records import Channel, Schema
from mcap_ros2.decoder import DecoderFactory
import numpy as np

__all__ = ['BLOCK_BYTES', 'ColumnarRun', 'TopicColumns', 'read_columns']

#: Uncompressed bytes of chunks decompressed and decoded together.
BLOCK_BYTES = 4 * 1024 * 1024


@dataclass(frozen=True, eq=False)
class TopicColumns:
    """One topic's messages as columns, in file order.

    Attributes
    ----------
    topic, type_name : str
        Channel topic and schema name (``pkg/msg/Name``).
    log_time_ns : ndarray of int64, shape (n,), or None
        MCAP log times (None if not read).
    stamp_ns : ndarray of int64, shape (n,)
        ``header.stamp`` (``clock`` for Clock; the log time for a type without either).
    fields : mapping of str to ndarray
        JointState: ``position``, ``velocity``, ``effort``, each (n, k); AccelStamped:
        ``linear`` and ``angular``, each (n, 3) as (x, y, z); Clock and other types: none
        (other types are decoded by the library for their stamps only).
    names : tuple of str or None
        JointState joint names, when every message has the same; else None.
    decoders : mapping of str to int
        Messages decoded per path: ``columnar`` and ``library``.

    """

    topic: str
    type_name: str
    log_time_ns: np.ndarray | None
    stamp_ns: np.ndarray
    fields: Mapping[str, np.ndarray]
    names: tuple[str, ...] | None
    decoders: Mapping[str, int]

    def __len__(self) -> int:
        """Return the number of messages."""
        return len(self.stamp_ns)

    def __getitem__(self, field: str) -> np.ndarray:
        """Return one field's array."""
        return self.fields[field]


@dataclass(frozen=True, eq=False)
class ColumnarRun:
    """A recording read by :func:`read_columns`.

    Attributes
    ----------
    path : Path
    profile : str
        MCAP header profile.
    finished : bool
        Whether the file has its footer (False: a killed writer's file).
    metadata : mapping of str to mapping of str to str
        Metadata records by name (a later record of the same name wins).
    topics : mapping of str to TopicColumns
        The selected topics that are registered in the file, in order of registration
        (topics without messages included).

    """

    path: Path
    profile: str
    finished: bool
    metadata: Mapping[str, Mapping[str, str]]
    topics: Mapping[str, TopicColumns]

    @property
    def counts(self) -> dict[str, int]:
        """Messages per topic."""
        return {t: len(c) for t, c in self.topics.items()}

    def __getitem__(self, topic: str) -> TopicColumns:
        """Return the columns of one topic."""
        return self.topics[topic]


# --------------------------------------------------------------------------- per topic

class _Topic:
    """Accumulates one channel's decoded messages, part by part, in file order."""

    def __init__(self, topic: str, type_name: str, schema: Schema | None, encoding: str,
                 keep: frozenset[str] | None, keep_log: bool):
        self.topic, self.type_name = topic, type_name
        self.schema, self.encoding = schema, encoding
        self.keep, self.keep_log = keep, keep_log
        self.layout: Layout | None = None
        self.layout_known = False
        self._decoder = None
        self.parts: list[tuple] = []  # (file position keys, {column: array})
        self.last_key = -1
        self.sorted = True
        self.capacity: int | None = None  # messages announced by the summary's statistics
        self.out: dict[str, np.ndarray] | None = None  # arrays of that length, filled in turn
        self.filled = 0
        self.names: set[tuple | None] = set()
        self.decoders = {'columnar': 0, 'library': 0}

    def decoder(self):
        """Return the mcap_ros2 decoder of this topic's schema."""
        if self._decoder is None:
            if self.schema is None:
                raise RecordingFormatError(f'{self.topic}: no schema, cannot decode')
            try:
                dec = DecoderFactory().decoder_for(self.encoding, self.schema)
            except Exception as err:
                raise RecordingFormatError(
                    f'{self.topic}: schema {self.type_name!r} does not parse '
                    f'({one_line(err)})') from err
            if dec is None:
                raise RecordingFormatError(
                    f'{self.topic}: cannot decode {self.encoding!r} messages with a '
                    f'{self.schema.encoding!r} schema (need cdr and ros2msg)')
            self._decoder = dec
        return self._decoder

    def add(self, buf: np.ndarray, starts: np.ndarray, limit: np.ndarray, log: np.ndarray,
            key: np.ndarray, channel: np.ndarray) -> None:
        """Decode the Message records at ``buf[starts]`` (of channels ``channel``), in file order.

        Record i must end by ``limit[i]`` (the end of its chunk in ``buf``); ``buf`` has at
        least 8 bytes after its last record (rows are read in 8-byte words). ``key`` orders
        parts in the file (the file offset of the record or of its chunk).
        """
        n = len(starts)
        if not n:
            return
        if not self.layout_known:
            first = self._record(buf, int(starts[0]), int(limit[0]), int(channel[0]))
            self.layout = (record_layout(self.type_name, first, self.decoder())
                           if self.encoding == 'cdr' else None)
            self.layout_known = True
        if key[0] < self.last_key:
            self.sorted = False
        self.last_key = int(key[-1])
        lay = self.layout
        ok = np.zeros(n, bool)
        if lay is not None and starts[-1] + 8 * lay.words <= len(buf):
            rows = gather(buf, starts, lay.dtype)
            diff = np.bitwise_xor(rows.view('<u8').reshape(n, lay.words), lay.template)
            diff &= lay.mask
            ok = (rows['channel'] == channel) & (starts + lay.size <= limit)
            if ok.all() and not diff.any():  # every message has the template's layout
                self._rows(rows, self._reserve(n, self._widths(), key, log))
                return
            ok &= ~diff.any(axis=1)
        stamp, other = self._library(buf, starts[~ok], limit[~ok], channel[~ok])
        widths = {f: v.shape[1] for f, v in other.items()}
        if ok.any():
            for f, w in self._widths().items():
                if f in widths and widths[f] != w:
                    raise self._ragged(f, {w, widths[f]})
                widths[f] = w
        dest = self._reserve(n, widths, key, log)
        if ok.any():
            good = {f: np.empty((int(ok.sum()), w)) for f, w in widths.items()}
            good['stamp'] = np.empty(int(ok.sum()), np.int64)
            self._rows(rows[ok], good)
            for f, v in good.items():
                dest[f][ok] = v
        dest['stamp'][~ok] = stamp
        for f, v in other.items():
            dest[f][~ok] = v

    def _widths(self) -> dict[str, int]:
        return {f: n for f, n in self.layout.arrays if self.keep is None or f in self.keep}

    def _record(self, buf: np.ndarray, start: int, limit: int, channel: int) -> bytes:
        """Return the bytes of one Message record, checked against what the index says."""
        if start + 9 > limit:
            raise RecordingFormatError(f'{self.topic}: a message index entry points past its '
                                       'chunk (corrupt MCAP file)')
        op, length = OP_LEN.unpack_from(buf, start)
        if op != Opcode.MESSAGE or length < 22 or start + 9 + length > limit or int.from_bytes(
                buf[start + 9:start + 11].tobytes(), 'little') != channel:
            raise RecordingFormatError(f'{self.topic}: a message index entry does not point '
                                       'at a message of its channel (corrupt MCAP file)')
        return buf[start:start + 9 + length].tobytes()

    def _reserve(self, n: int, widths: dict[str, int], key: np.ndarray,
                 log: np.ndarray) -> dict[str, np.ndarray]:
        """Arrays for the next ``n`` messages, log times filled in.

        Views of the preallocated arrays while they have room, else a new part.
        """
        dest = self._arrays_for(n, widths, key)
        if 'log' in dest:
            dest['log'][:] = log
        return dest

    def _new(self, n: int, widths: dict[str, int]) -> dict[str, np.ndarray]:
        out = {'stamp': np.empty(n, np.int64), **{f: np.empty((n, w)) for f, w in widths.items()}}
        if self.keep_log:
            out['log'] = np.empty(n, np.int64)
        return out

    def _arrays_for(self, n: int, widths: dict[str, int], key: np.ndarray) -> dict:
        if self.out is None and self.capacity is not None and not self.parts:
            self.out = self._new(self.capacity, widths)
        if self.out is not None:
            fits = self.filled + n <= self.capacity and all(
                f in self.out and self.out[f].shape[1] == w for f, w in widths.items())
            if fits:
                a, self.filled = self.filled, self.filled + n
                return {f: v[a:self.filled] for f, v in self.out.items()}
            # more messages than announced, or other widths: go on part by part
            spilled = {f: v[:self.filled] for f, v in self.out.items()}
            self.parts.append((np.full(self.filled, key[0]), spilled))
            self.out = None
        part = self._new(n, widths)
        self.parts.append((key, part))
        return part

    def _rows(self, rows: np.ndarray, dest: dict[str, np.ndarray]) -> None:
        """Copy stamps and float fields of template-layout rows into ``dest``."""
        lay = self.layout
        np.multiply(rows['sec'], 1_000_000_000, out=dest['stamp'], dtype=np.int64)
        dest['stamp'] += rows['nanosec']
        for f, n in lay.arrays:
            if f in dest:
                dest[f][:] = rows[f].reshape(len(rows), n)
        self.names.add(lay.names)
        self.decoders['columnar'] += len(rows)

    def _ragged(self, field: str, widths) -> RecordingFormatError:
        return RecordingFormatError(
            f'{self.topic}: {field} has {sorted(widths)} elements in different messages; '
            'cannot make one array of it')

    def _library(self, buf, starts, limit, channels) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """Decode records one by one with mcap_ros2: stamps and the kept float fields."""
        dec = self.decoder()
        stamps, cols = [], {f: [] for f in COLUMNAR_TYPES.get(self.type_name, ())
                            if self.keep is None or f in self.keep}
        for start, end, channel in zip(starts.tolist(), limit.tolist(), channels.tolist()):
            record = self._record(buf, start, end, channel)
            try:
                msg = dec(record[MESSAGE_HEAD:])
            except Exception as err:
                raise RecordingFormatError(
                    f'{self.topic}: a message is not a valid {self.type_name} '
                    f'({one_line(err)})') from err
            if self.type_name not in COLUMNAR_TYPES:  # only the stamp
                st = getattr(getattr(msg, 'header', None), 'stamp', None)
                if st is None:
                    (st_ns,) = struct.unpack_from('<q', record, 15)  # the log time
                else:
                    st_ns = st.sec * 1_000_000_000 + st.nanosec
                stamps.append(st_ns)
                continue
            stamp, fields, names = message_values(self.type_name, msg)
            stamps.append(stamp)
            self.names.add(names)
            for f in cols:
                cols[f].append(fields[f])
        out = {}
        for f, rows in cols.items():
            widths = {len(r) for r in rows}
            if len(widths) > 1:
                raise self._ragged(f, widths)
            out[f] = np.array(rows, np.float64).reshape(len(rows), widths.pop())
        self.decoders['library'] += len(starts)
        return np.array(stamps, np.int64), out

    def result(self) -> TopicColumns:
        """Return the columns of every message added."""
        fields_of = COLUMNAR_TYPES.get(self.type_name, ())
        names = next(iter(self.names)) if len(self.names) == 1 else None
        decoders = MappingProxyType(dict(self.decoders))
        if self.out is not None:
            cols = {f: v[:self.filled] for f, v in self.out.items()}
        elif self.parts:
            for f in {f for _, part in self.parts for f in part} - {'log', 'stamp'}:
                widths = {part[f].shape[1] for _, part in self.parts if f in part}
                if len(widths) > 1 or any(f not in part for _, part in self.parts):
                    raise self._ragged(f, widths)
            cols = {f: (self.parts[0][1][f] if len(self.parts) == 1 else
                        np.concatenate([part[f] for _, part in self.parts]))
                    for f in self.parts[0][1]}
            if not self.sorted:  # messages outside chunks: merge by file position
                order = np.argsort(np.concatenate([k for k, _ in self.parts]), kind='stable')
                cols = {f: v[order] for f, v in cols.items()}
        else:
            empty = np.zeros(0, np.int64)
            return TopicColumns(self.topic, self.type_name,
                                empty.copy() if self.keep_log else None, empty,
                                MappingProxyType({}), None, decoders)
        fields = {f: cols[f] for f in fields_of if f in cols}
        return TopicColumns(self.topic, self.type_name, cols.get('log'), cols['stamp'],
                            MappingProxyType(fields), names, decoders)


# --------------------------------------------------------------------------- reading

class _Reader(Framer):
    """One pass over a file: the framer's messages decoded, topic by topic, into columns."""

    def __init__(self, path: Path, wanted: set[str] | None, check_crc: bool, block_bytes: int,
                 progress: Callable[[int, int], None] | None,
                 fields: Mapping[str, Iterable[str]] | None, log_times: bool):
        super().__init__(path, check_crc, block_bytes, progress, log_times)
        self.wanted, self.fields = wanted, fields
        self.topics: dict[str, _Topic] = {}

    def consumer(self, channel: Channel, schema: Schema | None) -> _Topic | None:
        """Return the topic that decodes the messages of a new channel (None: not wanted)."""
        type_name = schema.name if schema else ''
        known = self.topics.get(channel.topic)
        if known is not None and known.type_name != type_name:
            raise RecordingFormatError(
                f'{self.path}: topic {channel.topic} is recorded with two message types')
        if known is None:
            keep = None if self.fields is None or channel.topic not in self.fields else (
                frozenset(self.fields[channel.topic]))
            known = _Topic(channel.topic, type_name, schema, channel.message_encoding, keep,
                           self.log_times)
            self.topics[channel.topic] = known
        wanted = self.wanted is None or channel.topic in self.wanted
        return known if wanted else None

    def reset(self) -> None:
        """Forget what a partial read registered, topics included."""
        super().reset()
        self.topics.clear()

    def read(self) -> ColumnarRun:
        """Read the file into columns."""
        finished = self.frame()
        topics = {t: top.result() for t, top in self.topics.items()
                  if self.wanted is None or t in self.wanted}
        return ColumnarRun(path=self.path, profile=self.profile, finished=finished,
                           metadata=MappingProxyType(self.metadata),
                           topics=MappingProxyType(topics))


def read_columns(path: str | os.PathLike[str], topics: Iterable[str] | None = None, *,
                 fields: Mapping[str, Iterable[str]] | None = None, log_times: bool = True,
                 check_crc: bool = True, block_bytes: int = BLOCK_BYTES,
                 progress: Callable[[int, int], None] | None = None) -> ColumnarRun:
    """Read the messages of a recording into columns (finished or not).

    Parameters
    ----------
    path : str or Path
        The MCAP file.
    topics : iterable of str, optional
        Decode only these topics (default all); others are framed but not decoded.
    fields : mapping of str to iterable of str, optional
        Per topic, the float fields to keep (default all of
        :data:`gear_hil.bag.cdr.COLUMNAR_TYPES`); the whole message is still checked. Less
        kept is less memory and time.
    log_times : bool
        Keep the MCAP log times (default True; else ``log_time_ns`` is None).
    check_crc : bool
        Check each chunk's CRC-32 (default True; costs about 0.7 ns per byte here).
    block_bytes : int
        Uncompressed bytes decoded together (memory in use is a few times this).
    progress : callable, optional
        Called as ``progress(bytes_read, file_size)`` after each block.

    Returns
    -------
    ColumnarRun

    Raises
    ------
    RecordingFormatError
        Not MCAP, corrupt (bad CRC, broken record, message on an unknown channel), a topic
        with two types, a message that does not decode, or a float64 field whose length
        varies between messages.

    """
    if not isinstance(block_bytes, int) or block_bytes < 1:
        raise ValueError(f'block_bytes must be a positive int, got {block_bytes!r}')
    wanted = None if topics is None else {topics} if isinstance(topics, str) else set(topics)
    return _Reader(Path(path), wanted, check_crc, block_bytes, progress, fields,
                   log_times).read()
