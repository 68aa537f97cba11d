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

"""Fast MCAP framing: a file's Message records located with numpy, a block at a time (pure).

Why not the mcap library's reader: it makes one Python object per message. Measured on a
600 s, 1 kHz recording (6,000,000 messages, 282 MB, ``gear-hil simulate --duration 600
--out``): mcap's ``StreamReader`` with mcap_ros2 decoding reads 83,000 messages/s; the
StreamReader alone takes 27 s to frame the messages (222,000 messages/s) and 5.7 s just to
parse the message indexes into tuples. One hour (36 million messages) would take over 2
minutes in the library's framing alone, against an aim of 10 s for loading and the whole
statistics table. So this module frames records itself, for :mod:`gear_hil.bag.columnar`
to decode them; the mcap library still parses the few records that are not messages
(Header, Schema, Channel, Metadata, via ``mcap.records``).

Framing:

- a finished file's summary (chunk indexes, statistics) lists the chunks and their message
  indexes. It is trusted only if its statistics count as many schemas, channels, chunks and
  metadata records as it holds or indexes, and as many messages as the indexes hold
  (checked at the end; otherwise the file is read again the long way). Without it (a
  killed writer's file, or no summary)
  the data section is walked record by record, and the indexed messages must tile each
  chunk: a chunk they do not cover (schemas, channels, messages left out of the index, or
  no index) is walked record by record too, so no message is lost, only read slower;
- chunks are decompressed (zstandard, lz4: the codecs mcap uses) about ``block_bytes`` at
  a time (:data:`gear_hil.bag.columnar.BLOCK_BYTES`) into one reused buffer (fresh memory
  is slow to fault in on the development VM), with each chunk's size and CRC-32 checked
  (``check_crc``);
- a file without a footer is read up to its last complete record, as
  :func:`gear_hil.bag.reader.read_run` does.
"""

from __future__ import annotations

from dataclasses import dataclass
import io
import mmap
import os
from pathlib import Path
import struct
from types import MappingProxyType
from typing import Any, Callable, Iterable, Mapping
import zlib

from gear_hil.bag.mcapfile import FOOTER_SIZE, has_footer, MAGIC, MESSAGE_HEAD, one_line, OP_LEN
from gear_hil.base.errors import RecordingFormatError
import lz4.frame
from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import Channel, Header, Metadata, Schema
import numpy as np
import zstandard

__all__ = ['Framer', 'gather']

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


def gather(buf: np.ndarray, offsets: np.ndarray, dtype: np.dtype) -> np.ndarray:
    """Copy the items of ``dtype`` that start at ``offsets`` in the bytes ``buf``, at once.

    ``buf`` is viewed as overlapping items, one starting at every byte; fancy indexing then
    copies whole items (about twice as fast as rows of a 2-D sliding window of bytes).
    """
    items = np.ndarray((len(buf) - dtype.itemsize + 1,), np.dtype((np.void, dtype.itemsize)),
                       buf, 0, (1,))
    return items[offsets].view(dtype)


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


class Framer:
    """One pass over a file: top-level walk, then chunks framed a block at a time.

    A subclass says which consumer takes the Message records of each channel
    (:meth:`consumer`) and forgets its own state too in :meth:`reset`. A consumer has a
    ``capacity`` (messages the summary's statistics announce for it, or None) and a method
    ``add(buf, starts, limit, log, key, channel)``, given the records of its channels in
    file order, a block at a time.
    """

    def __init__(self, path: Path, check_crc: bool, block_bytes: int,
                 progress: Callable[[int, int], None] | None, log_times: bool):
        self.path, self.check_crc = path, check_crc
        self.log_times = log_times
        self.progress = progress
        self.size = 0
        self.block_bytes = block_bytes
        self.profile = ''
        self.metadata: dict[str, Mapping[str, str]] = {}
        self.schemas: dict[int, Schema] = {}
        self.by_channel: dict[int, Any | None] = {}
        self.loose: list[tuple[int, int, int, bytes]] = []  # top-level message records
        self._zstd = zstandard.ZstdDecompressor()
        self._buf: np.ndarray | None = None  # reused: fresh memory is slow to fault in
        self._view = memoryview(b'')  # of the mapped file, while reading
        self.messages = 0  # messages found, on every channel
        self.expected_messages: int | None = None  # the summary's statistics
        self.trusted = False  # reading the chunks a summary lists, its statistics to check
        self.decoded = np.zeros(0, np.int64)  # channels decoded

    def corrupt(self, what: str) -> RecordingFormatError:
        """Return the error that says the file is corrupt, and how."""
        return RecordingFormatError(f'{self.path}: corrupt MCAP file ({what})')

    # ---- records other than messages, parsed by mcap.records

    def register(self, op: int, body: bytes) -> None:
        """Register a Schema or Channel record (its body); a new channel gets its consumer."""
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
        self.by_channel[channel.id] = self.consumer(channel, self.schemas.get(channel.schema_id))

    def consumer(self, channel: Channel, schema: Schema | None) -> Any | None:
        """Return the consumer of a new channel's messages, or None to skip them."""
        raise NotImplementedError

    # ---- walk

    def frame(self) -> bool:
        """Hand every message to its channel's consumer; return whether the file is finished."""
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
        return finished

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
            self.reset()  # messages outside the chunks the summary lists: the long way
            self.trusted = False
        self._read_chunks(file, mm, self._data_section(mm, size, finished))

    def reset(self) -> None:
        """Forget what a partial read registered."""
        self.schemas.clear()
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
            self.reset()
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
        head = gather(file, offset, _CHUNK_DTYPE)
        clen = head['clen'].astype(np.int64)
        dlen_at = offset + _CHUNK_FIXED + clen
        ok = (head['op'] == Opcode.CHUNK) & (dlen_at + 8 <= data_end)
        if not ok.all():
            raise self.corrupt(f'the chunk index points at byte {int(offset[~ok][0])}, '
                               'no chunk')
        dlen = gather(file, dlen_at, np.dtype('<i8'))
        start = dlen_at + 8
        if not np.all((dlen >= 0) & (start + dlen <= offset + 9 + head['length'])):
            raise self.corrupt('a chunk runs past its record')
        compression = np.empty(len(offset), object)
        for n in np.unique(clen).tolist():  # 'zstd' everywhere, as a rule
            sel = clen == n
            raw = gather(file, offset[sel] + _CHUNK_FIXED, np.dtype((np.void, n))) if n else (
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
            rec = gather(file, at[:, 1], _INDEX_HEAD)
            nbytes = rec['nbytes'].astype(np.int64)
            fine = ((rec['op'] == Opcode.MESSAGE_INDEX) & (nbytes % 16 == 0)
                    & (nbytes + 6 <= rec['length']))
            counts = np.where(fine, nbytes // 16, 0)
            wrong = np.bincount(at[:, 0], weights=~fine, minlength=len(chunks))
            if self.trusted:
                # The summary's statistics are checked against every message indexed, and
                # each decoded record against its index entry (in the consumer's add): only the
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
                off = gather(file, pos + 8, _I64)
                log = np.zeros(len(off), np.int64)
            else:
                entries = gather(file, pos, _ENTRY_DTYPE)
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
                head = gather(buf, start, _HEAD_DTYPE)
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
            at[:, 1] = gather(file, pos, _INDEX_OFFSET)['offset']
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
        spans: dict[Any, list[tuple[int, int]]] = {}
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
