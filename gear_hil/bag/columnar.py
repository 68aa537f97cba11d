"""Columnar MCAP reading: each topic's messages decoded at once into numpy arrays (pure).

Why not the mcap library's reader: it makes one Python object per message. Measured on a
600 s, 1 kHz recording (6,000,000 messages, 282 MB, ``gear-hil simulate --duration 600
--out``): mcap's ``StreamReader`` with mcap_ros2 decoding reads 83,000 messages/s; the
StreamReader alone takes 27 s to frame the messages (222,000 messages/s) and 5.7 s just to
parse the message indexes into tuples. One hour (36 million messages) would take over 2
minutes in the library's framing alone, against an aim of 10 s for loading and the whole
statistics table. So this module frames records itself; the mcap library still parses the
few records that are not messages (Header, Schema, Channel, Metadata, via
``mcap.records``), and mcap_ros2 is the reference and the fallback decoder.

Framing:

- a finished file's summary (chunk indexes, statistics) lists the chunks and their message
  indexes. It is trusted only if its statistics count as many schemas, channels, chunks and
  metadata records as it holds or indexes, and as many messages as the indexes hold
  (checked at the end; otherwise the file is read again the long way). Without it (a
  killed writer's file, or no summary)
  the data section is walked record by record, and the indexed messages must tile each
  chunk: a chunk they do not cover (schemas, channels, messages left out of the index, or
  no index) is walked record by record too, so no message is lost, only read slower;
- chunks are decompressed (zstandard, lz4: the codecs mcap uses) about ``BLOCK_BYTES`` at
  a time into one reused buffer (fresh memory is slow to fault in on the development VM),
  with each chunk's size and CRC-32 checked (``check_crc``);
- a file without a footer is read up to its last complete record, as
  :func:`gear_hil.bag.reader.read_run` does.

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
import io
import mmap
import os
from pathlib import Path
import struct
from types import MappingProxyType
from typing import Callable, Iterable, Mapping
import zlib

import lz4.frame
from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import Channel, Header, Metadata, Schema
from mcap_ros2.decoder import DecoderFactory
import numpy as np
import zstandard

from gear_hil.bag.cdr import COLUMNAR_TYPES, Layout, message_values, record_layout
from gear_hil.bag.mcapfile import (FOOTER_SIZE, MAGIC, MESSAGE_HEAD, OP_LEN, has_footer,
                                   one_line)
from gear_hil.base.errors import RecordingFormatError

__all__ = ['BLOCK_BYTES', 'ColumnarRun', 'TopicColumns', 'read_columns']

#: Uncompressed bytes of chunks decompressed and decoded together.
BLOCK_BYTES = 4 * 1024 * 1024

_CHUNK_HEAD = struct.Struct('<QQQII')  # start, end, uncompressed size, crc, len(compression)
_CHUNK_FIXED = 9 + 32  # a Chunk record up to its compression string
_CHUNK_DTYPE = np.dtype({'names': ['op', 'length', 'size', 'crc', 'clen'],
                         'formats': ['u1', '<i8', '<i8', '<u4', '<u4'],
                         'offsets': [0, 1, 25, 33, 37], 'itemsize': _CHUNK_FIXED})
_CHUNK_INDEX = struct.Struct('<Q8xI')  # chunk offset, (chunk length), map byte length
_U64 = struct.Struct('<Q')
_HEAD_DTYPE = np.dtype({'names': ['op', 'length', 'channel', 'log_time'],
                        'formats': ['u1', '<i8', '<u2', '<i8'],
                        'offsets': [0, 1, 9, 15], 'itemsize': 32})  # read as 4 words
_ENTRY_DTYPE = np.dtype([('log_time', '<i8'), ('offset', '<i8')])  # int64: fewer casts
_I64 = np.dtype('<i8')
_INDEX_OFFSET = np.dtype({'names': ['channel', 'offset'], 'formats': ['<u2', '<i8'],
                          'offsets': [0, 2], 'itemsize': 10})
_INDEX_HEAD = np.dtype({'names': ['op', 'length', 'channel', 'nbytes'],
                        'formats': ['u1', '<i8', '<u2', '<u4'], 'offsets': [0, 1, 9, 11],
                        'itemsize': 15})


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


def _gather(buf: np.ndarray, offsets: np.ndarray, dtype: np.dtype) -> np.ndarray:
    """Copy the items of ``dtype`` that start at ``offsets`` in the bytes ``buf``, at once.

    ``buf`` is viewed as overlapping items, one starting at every byte; fancy indexing then
    copies whole items (about twice as fast as rows of a 2-D sliding window of bytes).
    """
    items = np.ndarray((len(buf) - dtype.itemsize + 1,), np.dtype((np.void, dtype.itemsize)),
                       buf, 0, (1,))
    return items[offsets].view(dtype)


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
            rows = _gather(buf, starts, lay.dtype)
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


# --------------------------------------------------------------------------- framing

@dataclass
class _ChunkRef:
    offset: int  # file offset of the Chunk record
    compression: str
    data_start: int
    data_len: int
    size: int  # uncompressed
    crc: int
    index: list  # file offsets of its MessageIndex records (read while walking), or
    index_map: tuple[int, int] = (0, 0)  # where the summary's map of them is: (offset, n)

class _Reader:
    """One pass over a file: top-level walk, then chunks decoded a block at a time."""

    def __init__(self, path: Path, wanted: set[str] | None, check_crc: bool, block_bytes: int,
                 progress: Callable[[int, int], None] | None,
                 fields: Mapping[str, Iterable[str]] | None, log_times: bool):
        self.path, self.wanted, self.check_crc = path, wanted, check_crc
        self.fields, self.log_times = fields, log_times
        self.progress = progress
        self.size = 0
        self.block_bytes = block_bytes
        self.profile = ''
        self.metadata: dict[str, Mapping[str, str]] = {}
        self.schemas: dict[int, Schema] = {}
        self.topics: dict[str, _Topic] = {}
        self.by_channel: dict[int, _Topic | None] = {}
        self.loose: list[tuple[int, int, int, bytes]] = []  # top-level message records
        self._zstd = zstandard.ZstdDecompressor()
        self._buf: np.ndarray | None = None  # reused: fresh memory is slow to fault in
        self._view = memoryview(b"")  # of the mapped file, while reading
        self.messages = 0  # messages found, on every channel
        self.expected_messages: int | None = None  # the summary's statistics
        self.trusted = False  # reading the chunks a summary lists, its statistics to check
        self.decoded = np.zeros(0, np.int64)  # channels decoded

    def corrupt(self, what: str) -> RecordingFormatError:
        return RecordingFormatError(f'{self.path}: corrupt MCAP file ({what})')

    # ---- records other than messages, parsed by mcap.records

    def register(self, op: int, body: bytes) -> None:
        stream = ReadDataStream(io.BytesIO(body))
        if op == Opcode.SCHEMA:
            schema = Schema.read(stream)
            self.schemas[schema.id] = schema
            return
        channel = Channel.read(stream)
        if channel.id in self.by_channel:
            return
        if channel.schema_id and channel.schema_id not in self.schemas:
            raise self.corrupt(f'channel {channel.topic} has no schema')
        schema = self.schemas.get(channel.schema_id)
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
        self.by_channel[channel.id] = known if wanted else None

    # ---- walk

    def read(self) -> ColumnarRun:
        with open(self.path, 'rb') as f:
            size = os.fstat(f.fileno()).st_size
            if f.read(len(MAGIC)) != MAGIC:
                raise RecordingFormatError(
                    f'{self.path}: not an MCAP file (no MCAP magic at the start)')
            mm = mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ)
        self._view = memoryview(mm)
        self.size = size
        finished = has_footer(mm, size)
        try:
            self._walk(mm, size, finished)
        except RecordingFormatError:
            raise
        except Exception as err:  # whatever a damaged file makes the parsers raise
            raise self.corrupt(one_line(err)) from err
        topics = {t: top.result() for t, top in self.topics.items()
                  if self.wanted is None or t in self.wanted}
        return ColumnarRun(path=self.path, profile=self.profile, finished=finished,
                           metadata=MappingProxyType(self.metadata),
                           topics=MappingProxyType(topics))

    def _walk(self, mm, size: int, finished: bool) -> None:
        file = np.frombuffer(mm, np.uint8)
        chunks = self._summary(mm, size) if finished else None
        if chunks is not None:
            self.trusted = True
            self.decoded = np.array([c for c, t in self.by_channel.items() if t is not None],
                                    np.int64)
            self._read_chunks(file, mm, chunks)
            if self.messages == self.expected_messages:
                return
            self._reset()  # messages outside the chunks the summary lists: the long way
            self.trusted = False
        self._read_chunks(file, mm, self._data_section(mm, size, finished))

    def _reset(self) -> None:
        """Forget what a partial read registered."""
        self.schemas.clear()
        self.topics.clear()
        self.by_channel.clear()
        self.metadata.clear()
        self.loose.clear()
        self.messages = 0
        self.profile = ''
        self.expected_messages = None

    def _read_chunks(self, file: np.ndarray, mm, chunks: Iterable[_ChunkRef]) -> None:
        """Decode the chunks a block at a time, then the messages outside chunks."""
        for block in self._blocks(chunks):
            self._block(file, block, self._inflate(mm, block))
            if self.progress is not None:
                self.progress(block[-1].data_start + block[-1].data_len, self.size)
        if self.loose:
            self._loose()

    def _blocks(self, chunks: Iterable[_ChunkRef]):
        """Group chunks into blocks of about ``block_bytes`` uncompressed bytes."""
        block, size = [], 0
        for chunk in chunks:
            block.append(chunk)
            size += chunk.size
            if size >= self.block_bytes:
                yield block
                block, size = [], 0
        if block:
            yield block

    def _inflate(self, mm, chunks: list[_ChunkRef]) -> np.ndarray:
        """Decompress ``chunks`` one after the other into the reused block buffer."""
        total = sum(c.size for c in chunks)
        buf = self._buf
        if buf is None or len(buf) < total + 8:
            buf = self._buf = np.zeros(max(total, self.block_bytes) * 5 // 4 + 8, np.uint8)
        view, base = memoryview(buf), 0
        for c in chunks:
            self._decompress(mm, c, view[base:base + c.size])
            base += c.size
        buf[total:total + 8] = 0
        return buf

    def _data_section(self, mm, size: int, finished: bool):
        """Yield the chunks of the data section in order; register everything else."""
        chunk: _ChunkRef | None = None
        pos = len(MAGIC)
        unpack = OP_LEN.unpack_from
        while pos + 9 <= size:
            op, length = unpack(mm, pos)
            body, end = pos + 9, pos + 9 + length
            if end > size:
                if finished:
                    raise self.corrupt('a record runs past the end of the file')
                break  # a killed writer's last, incomplete record
            if op == Opcode.MESSAGE_INDEX:
                if chunk is not None:
                    chunk.index.append(pos)
                pos = end
                continue
            if chunk is not None:
                yield chunk
                chunk = None
            if op == Opcode.CHUNK:
                chunk = self._chunk(mm, pos, body, end)
            elif op == Opcode.MESSAGE:
                if length < 22:
                    raise self.corrupt(f'the message at byte {pos} is too short')
                cid, _, log = struct.unpack_from('<HIq', mm, body)
                self.loose.append((pos, cid, log, mm[pos:end]))
            elif op in (Opcode.SCHEMA, Opcode.CHANNEL):
                self.register(op, mm[body:end])
            elif op == Opcode.METADATA:
                self._metadata(mm[body:end])
            elif op == Opcode.HEADER:
                self.profile = Header.read(ReadDataStream(io.BytesIO(mm[body:end]))).profile
            elif op in (Opcode.DATA_END, Opcode.FOOTER):
                break  # the summary repeats what the data section holds
            pos = end
        if chunk is not None:
            yield chunk

    def _metadata(self, body: bytes) -> None:
        meta = Metadata.read(ReadDataStream(io.BytesIO(body)))
        self.metadata[meta.name] = MappingProxyType(dict(meta.metadata))

    def _summary(self, mm, size: int) -> list[_ChunkRef] | None:
        """Return the chunks a finished file's summary lists, or None to walk the data section.

        A summary with chunk and metadata indexes (what mcap and rosbag2 write) saves the
        walk over every top-level record; anything less and the data section is walked.
        """
        footer = size - len(MAGIC) - FOOTER_SIZE
        (start,) = _U64.unpack_from(mm, footer + 9)
        if not len(MAGIC) <= start < footer:
            return None
        op, length = OP_LEN.unpack_from(mm, len(MAGIC))
        if op != Opcode.HEADER:
            raise self.corrupt('the first record is not a header')
        header = mm[len(MAGIC) + 9:len(MAGIC) + 9 + length]
        chunks, metadata, channels, stats, pos = [], [], [], None, start
        while pos + 9 <= footer:
            op, length = OP_LEN.unpack_from(mm, pos)
            body, end = pos + 9, pos + 9 + length
            if end > footer:
                raise self.corrupt('a summary record runs past the footer')
            if op == Opcode.CHUNK_INDEX:
                offset, map_len = _CHUNK_INDEX.unpack_from(mm, body + 16)
                chunks.append((offset, body + 36, map_len // 10))
            elif op == Opcode.SCHEMA:
                self.register(op, mm[body:end])
            elif op == Opcode.CHANNEL:  # registered once the schemas are known complete
                channels.append(mm[body:end])
            elif op == Opcode.METADATA_INDEX:
                (offset, _) = struct.unpack_from('<QQ', mm, body)
                metadata.append(offset)
            elif op == Opcode.STATISTICS:
                stats = struct.unpack_from('<QHIIII', mm, body)
                (map_len,) = struct.unpack_from('<I', mm, body + 42)
                counts = np.frombuffer(mm, _INDEX_OFFSET, map_len // 10, body + 46)
                per_channel = dict(zip(counts['channel'].tolist(), counts['offset'].tolist()))
            pos = end
        # Trust the summary only if its statistics say it lists every schema, channel, chunk
        # and metadata record (a writer may leave schemas and channels to the chunks); the
        # message count is checked once the chunks are read.
        if not chunks or stats is None or (stats[1], stats[2], stats[4], stats[5]) != (
                len(self.schemas), len(channels), len(metadata), len(chunks)):
            self._reset()
            return None
        for body in channels:
            self.register(Opcode.CHANNEL, body)
        self.expected_messages = stats[0]
        for channel, topic in self.by_channel.items():
            if topic is not None:
                topic.capacity = (topic.capacity or 0) + per_channel.get(channel, 0)
        self.profile = Header.read(ReadDataStream(io.BytesIO(header))).profile
        for offset in metadata:
            op, length = OP_LEN.unpack_from(mm, offset)
            if op != Opcode.METADATA or offset + 9 + length > start:
                raise self.corrupt(f'the metadata index points at byte {offset}, no metadata')
            self._metadata(mm[offset + 9:offset + 9 + length])
        return self._indexed_chunks(mm, start, np.array(sorted(chunks), np.int64))

    def _indexed_chunks(self, mm, data_end: int, chunks: np.ndarray) -> list[_ChunkRef]:
        """Read the chunk records the summary's chunk indexes point at, all at once."""
        offset = chunks[:, 0]
        if not np.all((offset >= len(MAGIC)) & (offset + _CHUNK_FIXED <= data_end)):
            raise self.corrupt('a chunk index points outside the data section')
        file = np.frombuffer(mm, np.uint8)
        head = _gather(file, offset, _CHUNK_DTYPE)
        clen = head['clen'].astype(np.int64)
        dlen_at = offset + _CHUNK_FIXED + clen
        ok = (head['op'] == Opcode.CHUNK) & (dlen_at + 8 <= data_end)
        if not ok.all():
            raise self.corrupt(f'the chunk index points at byte {int(offset[~ok][0])}, '
                               'no chunk')
        dlen = _gather(file, dlen_at, np.dtype('<i8'))
        start = dlen_at + 8
        if not np.all((dlen >= 0) & (start + dlen <= offset + 9 + head['length'])):
            raise self.corrupt('a chunk runs past its record')
        compression = np.empty(len(offset), object)
        for n in np.unique(clen).tolist():  # 'zstd' everywhere, as a rule
            sel = clen == n
            raw = _gather(file, offset[sel] + _CHUNK_FIXED, np.dtype((np.void, n))) if n else (
                np.full(int(sel.sum()), b'', object))
            for value in np.unique(raw):
                compression[sel & (raw == value) if n else sel] = bytes(value).decode('utf-8')
        return [_ChunkRef(o, c, st, dl, sz, crc, [], (at, k)) for o, c, st, dl, sz, crc, at, k in
                zip(offset.tolist(), compression.tolist(), start.tolist(), dlen.tolist(),
                    head['size'].tolist(), head['crc'].tolist(), chunks[:, 1].tolist(),
                    chunks[:, 2].tolist())]

    def _chunk(self, mm, pos: int, body: int, end: int) -> _ChunkRef:
        _, _, size, crc, clen = _CHUNK_HEAD.unpack_from(mm, body)
        compression = mm[body + 32:body + 32 + clen].decode('utf-8')
        (dlen,) = _U64.unpack_from(mm, body + 32 + clen)
        start = body + 40 + clen
        if start + dlen > end:
            raise self.corrupt(f'chunk at byte {pos} runs past its record')
        return _ChunkRef(pos, compression, start, dlen, size, crc, [])

    def _decompress(self, mm, c: _ChunkRef, out: memoryview) -> None:
        """Decompress one chunk into ``out`` (exactly its uncompressed size), checked."""
        raw = self._view[c.data_start:c.data_start + c.data_len]  # no copy
        try:
            if c.compression == 'zstd':
                reader = self._zstd.stream_reader(raw)
                got = reader.readinto(out)
                while 0 < got < c.size:
                    n = reader.readinto(out[got:])
                    if not n:
                        break
                    got += n
                extra = reader.read(1)
            elif c.compression in ('lz4', ''):
                data = lz4.frame.decompress(raw) if c.compression else raw
                got = min(len(data), c.size)
                out[:got] = data[:got]
                extra = data[got:got + 1]
            else:
                raise RecordingFormatError(
                    f'{self.path}: chunk compression {c.compression!r} is not supported '
                    '(zstd, lz4 or none)')
        except (zstandard.ZstdError, RuntimeError) as err:
            raise self.corrupt(f'chunk at byte {c.offset} does not decompress: '
                               f'{one_line(err)}') from err
        if got != c.size or extra:
            raise self.corrupt(f'chunk at byte {c.offset} does not hold the {c.size} bytes '
                               'its header says')
        if self.check_crc and c.crc and zlib.crc32(out) != c.crc:
            raise self.corrupt(f'chunk at byte {c.offset}: CRC mismatch')

    # ---- a block of chunks

    def _block(self, file: np.ndarray, chunks: list[_ChunkRef], buf: np.ndarray) -> None:
        """Locate, check and decode the messages of chunks decompressed into ``buf``."""
        sizes = np.array([c.size for c in chunks], np.int64)
        bases = np.concatenate([[0], np.cumsum(sizes)[:-1]])
        ends = bases + sizes
        raw = memoryview(buf)[:int(sizes.sum())]
        parts = []  # (record start in buf, channel, log time, chunk number)
        walk = np.ones(len(chunks), bool)
        at = self._index_records(file, chunks)
        if len(at):
            rec = _gather(file, at[:, 1], _INDEX_HEAD)
            nbytes = rec['nbytes'].astype(np.int64)
            fine = ((rec['op'] == Opcode.MESSAGE_INDEX) & (nbytes % 16 == 0)
                    & (nbytes + 6 <= rec['length']))
            counts = np.where(fine, nbytes // 16, 0)
            wrong = np.bincount(at[:, 0], weights=~fine, minlength=len(chunks))
            if self.trusted:
                # The summary's statistics are checked against every message indexed, and
                # each decoded record against its index entry (in _Topic.add): only the
                # messages to decode are located.
                wanted = np.isin(rec['channel'], self.decoded)
                self.messages += int(counts[~wanted].sum())
                at, rec, counts = at[wanted], rec[wanted], counts[wanted]
            by_channel = np.lexsort((at[:, 1], at[:, 0], rec['channel']))  # then file order
            at, rec, counts = at[by_channel], rec[by_channel], counts[by_channel]
            n_entries = int(counts.sum())
            first = np.repeat(np.cumsum(counts) - counts, counts)
            pos = np.repeat(at[:, 1] + 15, counts) + 16 * (np.arange(n_entries) - first)
            if self.trusted and not self.log_times:  # the offsets are all that is needed
                off = _gather(file, pos + 8, _I64)
                log = np.zeros(len(off), np.int64)
            else:
                entries = _gather(file, pos, _ENTRY_DTYPE)
                off, log = entries['offset'], entries['log_time']
            which = np.repeat(at[:, 0], counts)
            cid = np.repeat(rec['channel'], counts)
            room = sizes[which]
            inside = (off >= 0) & (off + MESSAGE_HEAD <= room)
            if self.trusted:
                if not inside.all():
                    raise self.corrupt('a message index entry points past its chunk')
                walk = wrong > 0
            else:  # check every record and that the indexed ones tile each chunk
                start = np.where(inside, off, 0) + bases[which]
                head = _gather(buf, start, _HEAD_DTYPE)
                length = head['length']
                good = (inside & (head['op'] == Opcode.MESSAGE) & (head['channel'] == cid)
                        & (head['log_time'] == log) & (length >= 22)
                        & (length <= room - off - 9))
                wrong += np.bincount(which, weights=~good, minlength=len(chunks))
                covered = np.bincount(which, weights=np.where(good, 9 + length, 0),
                                      minlength=len(chunks))
                walk = (covered != sizes) | (wrong > 0)  # incomplete or wrong: walk it
            start = off + bases[which]
            if walk.any():
                use = ~walk[which]
                start, cid, log, which = start[use], cid[use], log[use], which[use]
            parts.append((start, cid, log, which))
        for i in np.flatnonzero(walk).tolist():
            parts.append(self._walk_chunk(raw, int(bases[i]), i, chunks[i]))
        start, cid, log, which = (np.concatenate(a) if len(a) > 1 else a[0]
                                  for a in zip(*parts))
        self._decode(buf, cid, start, ends[which], log, which,
                     np.array([c.offset for c in chunks], np.int64))

    @staticmethod
    def _index_records(file: np.ndarray, chunks: list[_ChunkRef]) -> np.ndarray:
        """(chunk number, file offset) of every MessageIndex record of ``chunks``."""
        parts = []
        walked = [(i, c.index) for i, c in enumerate(chunks) if c.index]
        if walked:
            parts.append(np.array([(i, pos) for i, index in walked for pos in index], np.int64))
        maps = np.array([(i, *c.index_map) for i, c in enumerate(chunks) if c.index_map[1]],
                        np.int64).reshape(-1, 3)
        if len(maps):  # the summary's maps, channel -> record offset, 10 bytes an entry
            counts = maps[:, 2]
            first = np.repeat(np.cumsum(counts) - counts, counts)
            pos = np.repeat(maps[:, 1], counts) + 10 * (np.arange(int(counts.sum())) - first)
            at = np.empty((len(pos), 2), np.int64)
            at[:, 0] = np.repeat(maps[:, 0], counts)
            at[:, 1] = _gather(file, pos, _INDEX_OFFSET)['offset']
            parts.append(at)
        at = np.concatenate(parts) if parts else np.zeros((0, 2), np.int64)
        return at[(at[:, 1] >= 0) & (at[:, 1] + 15 <= len(file))]

    def _walk_chunk(self, raw: memoryview, base: int, i: int, c: _ChunkRef):
        """Every record of one chunk, the slow way (schemas, channels, all messages)."""
        out = ([], [], [])
        pos, end = base, base + c.size
        while pos < end:
            if pos + 9 > end:
                raise self.corrupt(f'chunk at byte {c.offset}: a record runs past its end')
            op, length = OP_LEN.unpack_from(raw, pos)
            if pos + 9 + length > end:
                raise self.corrupt(f'chunk at byte {c.offset}: a record runs past its end')
            if op == Opcode.MESSAGE:
                if length < 22:
                    raise self.corrupt(f'chunk at byte {c.offset}: a message is too short')
                cid, _, log = struct.unpack_from('<HIq', raw, pos + 9)
                for column, value in zip(out, (pos, cid, log)):
                    column.append(value)
            elif op in (Opcode.SCHEMA, Opcode.CHANNEL):
                self.register(op, bytes(raw[pos + 9:pos + 9 + length]))
            pos += 9 + length
        start, cid, log = (np.array(v, np.uint16 if k == 1 else np.int64)
                           for k, v in enumerate(out))
        return start, cid, log, np.full(len(start), i, np.int64)

    def _decode(self, buf, cid, start, limit, log, which, keys) -> None:
        """Hand each channel's records (at ``buf[start]``, ending by ``limit``) to its topic.

        ``keys[which[i]]`` orders message i in the file (the offset of its chunk or record).
        """
        self.messages += len(cid)
        if not len(cid):
            return
        if np.any(cid[1:] < cid[:-1]):  # not grouped by channel (chunks walked record by record)
            order = np.argsort(cid, kind='stable')
            cid, start, limit, log, which = (a[order] for a in (cid, start, limit, log, which))
        edges = np.flatnonzero(cid[1:] != cid[:-1]) + 1
        firsts = np.concatenate([[0], edges]).tolist()
        lasts = np.concatenate([edges, [len(cid)]]).tolist()
        spans: dict[_Topic, list[tuple[int, int]]] = {}
        for a, b in zip(firsts, lasts):
            channel = int(cid[a])
            if channel not in self.by_channel:
                raise self.corrupt(f'message on unknown channel {channel}')
            topic = self.by_channel[channel]
            if topic is not None:  # a topic may have several channels: one group
                spans.setdefault(topic, []).append((a, b))
        for topic, ab in spans.items():
            sel = slice(*ab[0]) if len(ab) == 1 else np.concatenate(
                [np.arange(a, b) for a, b in ab])
            s = start[sel]
            if np.any(s[1:] <= s[:-1]):  # not in file order
                sel = np.arange(len(cid))[sel][np.argsort(s, kind='stable')]
                s = start[sel]
            topic.add(buf, s, limit[sel], log[sel], keys[which[sel]], cid[sel])

    def _loose(self) -> None:
        """Messages written outside chunks, as one more block of whole records."""
        records = [p[3] for p in self.loose]
        sizes = np.array([len(r) for r in records], np.int64)
        ends = np.cumsum(sizes)
        buf = np.frombuffer(b''.join(records) + bytes(8), np.uint8)
        cid = np.array([p[1] for p in self.loose], np.uint16)
        log = np.array([p[2] for p in self.loose], np.int64)
        keys = np.array([p[0] for p in self.loose], np.int64)
        self._decode(buf, cid, ends - sizes, ends, log, np.arange(len(keys)), keys)
        self.loose = []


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

