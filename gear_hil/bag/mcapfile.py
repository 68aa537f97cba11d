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

"""The MCAP file format as both readers frame it: magic, footer, record heads, whole records.

One place for what :mod:`gear_hil.bag.reader`, :mod:`gear_hil.bag.columnar` and
:mod:`gear_hil.bag.recover` need of the file itself: the magic, the footer at the end of a
finished file (:func:`has_footer`), the 9-byte head of every record (``opcode``, ``length``)
and :func:`records`, the records of a file read with the mcap library, CRCs checked, a file
without its footer (a killed writer's) ending at its last complete record.
"""

from __future__ import annotations

import os
from pathlib import Path
import struct
from typing import Any, BinaryIO, Callable, Iterator

from gear_hil.base.errors import RecordingFormatError, single_line
from mcap.exceptions import EndOfFile
from mcap.opcode import Opcode
from mcap.stream_reader import StreamReader

__all__ = ['FOOTER_SIZE', 'MAGIC', 'MESSAGE_HEAD', 'OP_LEN', 'has_footer', 'one_line', 'records']

MAGIC = b'\x89MCAP0\r\n'
FOOTER_SIZE = 1 + 8 + 20  # opcode, length, summary_start, summary_offset_start, crc
#: The head of every record: opcode (uint8) and length of the rest (uint64).
OP_LEN = struct.Struct('<BQ')
#: Bytes of a Message record before its data.
MESSAGE_HEAD = 1 + 8 + 2 + 4 + 8 + 8  # opcode, length, channel, sequence, log and publish time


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


def has_footer(f: Any, size: int) -> bool:
    """Return whether the file of ``size`` bytes ends with a footer and the magic.

    ``f`` is seekable and readable: an open binary file or an ``mmap`` of it.
    """
    if size < 2 * len(MAGIC) + FOOTER_SIZE:
        return False
    f.seek(size - len(MAGIC) - FOOTER_SIZE)
    tail = f.read(FOOTER_SIZE + len(MAGIC))
    return (tail[-len(MAGIC):] == MAGIC
            and tail[:9] == OP_LEN.pack(Opcode.FOOTER, FOOTER_SIZE - 9))


def _complete_end(f: BinaryIO, size: int) -> int:
    """Offset just past the last top-level record that lies wholly in the file."""
    pos = len(MAGIC)
    while pos + 9 <= size:
        f.seek(pos)
        _, length = OP_LEN.unpack(f.read(9))
        if pos + 9 + length > size:
            break
        pos += 9 + length
    return pos


def one_line(err: BaseException) -> str:
    """Return ``Type: message`` of an exception on one line (``Type`` alone if it says nothing)."""
    text = single_line(err)
    return f'{type(err).__name__}: {text}' if text else type(err).__name__


def records(path: Path, opened: Callable[[Any], None] | None = None) -> Iterator[Any]:
    """MCAP records of a file, CRCs checked; an unfinished file ends at its last whole record.

    ``opened``, if given, is called with the open file first (a caller may ``tell()`` how
    far the reading has come).
    """
    with open(path, 'rb') as f:
        if opened is not None:
            opened(f)
        size = os.fstat(f.fileno()).st_size
        if f.read(len(MAGIC)) != MAGIC:
            raise RecordingFormatError(f'{path}: not an MCAP file (no MCAP magic at the start)')
        finished = has_footer(f, size)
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
            raise RecordingFormatError(f'{path}: corrupt MCAP file ({one_line(err)})') from err
