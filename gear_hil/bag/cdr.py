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

"""CDR bytes of the contract's messages: their leading stamp, and fixed record layouts (pure).

:func:`cdr_stamp_ns` reads the builtin_interfaces/Time every contract type starts with
(Clock.clock or Header.stamp). :func:`record_layout` finds where the varying values (stamp,
float64 arrays) sit in a Message record of one of :data:`COLUMNAR_TYPES`, by walking its
little-endian CDR and checking the walk against mcap_ros2's decoding of it; every message of
the topic that has the same bytes outside those values (but for alignment padding, which
rclpy leaves undefined) can then be read as one row of a numpy structured array
(:mod:`gear_hil.bag.columnar` does).
"""

from __future__ import annotations

from dataclasses import dataclass
import struct
from typing import Any

from gear_hil.bag.mcapfile import MESSAGE_HEAD
import numpy as np

__all__ = ['COLUMNAR_TYPES', 'Layout', 'cdr_stamp_ns', 'message_values', 'record_layout']

#: Message types with a columnar layout; their fields in
#: :attr:`gear_hil.bag.columnar.TopicColumns.fields`.
COLUMNAR_TYPES = {
    'sensor_msgs/msg/JointState': ('position', 'velocity', 'effort'),
    'geometry_msgs/msg/AccelStamped': ('linear', 'angular'),
    'sensor_msgs/msg/Imu': ('orientation', 'angular_velocity', 'linear_acceleration'),
    'rosgraph_msgs/msg/Clock': (),
}
#: sensor_msgs/Imu's float64 fields in wire order, with their lengths (the covariances are
#: walked, not read).
_IMU = (('orientation', 4), ('orientation_covariance', 9), ('angular_velocity', 3),
        ('angular_velocity_covariance', 9), ('linear_acceleration', 3),
        ('linear_acceleration_covariance', 9))
_CDR_LE = b'\x00\x01'


def cdr_stamp_ns(data: bytes) -> int:
    """Return the leading builtin_interfaces/Time of a CDR message, in nanoseconds."""
    endian = '<' if data[1] & 1 else '>'
    sec, nsec = struct.unpack_from(endian + 'iI', data, 4)
    return sec * 1_000_000_000 + nsec


@dataclass(frozen=True)
class Layout:
    """Where the varying values sit in every message of a fixed-layout topic."""

    size: int  # of the whole Message record
    dtype: np.dtype
    arrays: tuple[tuple[str, int], ...]  # (field, count)
    names: tuple[str, ...] | None
    words: int  # the record size rounded up to 8-byte words
    template: np.ndarray  # the first record in words, zero-padded
    mask: np.ndarray  # bits that must equal the template's: all but stamp, floats, padding


class _Cdr:
    """Little-endian CDR walk of one message (alignment counted from byte 4).

    It records the byte ranges that carry content other than float64 values (lengths,
    counts, characters): alignment padding is not content (serialisers leave whatever was
    in memory there), so only these ranges must repeat from message to message.

    Two ends are tracked. The content follows the CDR rules (as mcap_ros2 reads them): an
    empty float64 sequence is not aligned. Fast-CDR, rclpy's serialiser, sizes its buffer
    as if it were (8-byte padding after every sequence length) and leaves the difference
    as undefined bytes at the end: a valve command of rclpy is 68 bytes, 60 of content.
    """

    def __init__(self, data: bytes):
        self.data = data
        self.pos = 12  # after the encapsulation header (4) and header.stamp (int32, uint32)
        self.sized = 12  # the same walk as Fast-CDR sizes it
        self.content = [(0, 4)]

    @staticmethod
    def _aligned(pos: int, n: int) -> int:
        return pos + -(pos - 4) % n

    def u32(self) -> int:
        self.pos = self._aligned(self.pos, 4)
        self.sized = self._aligned(self.sized, 4) + 4
        (value,) = struct.unpack_from('<I', self.data, self.pos)
        self.content.append((self.pos, self.pos + 4))
        self.pos += 4
        return value

    def string(self) -> str:
        n = self.u32()
        raw = self.data[self.pos:self.pos + n]
        if len(raw) != n or (n and raw[-1:] != b'\x00'):
            raise ValueError('bad string')
        self.content.append((self.pos, self.pos + n))
        self.pos += n
        self.sized += n
        return raw[:-1].decode('utf-8') if n else ''

    def f64s(self, n: int) -> int:
        if n:
            self.pos = self._aligned(self.pos, 8)
        self.sized = self._aligned(self.sized, 8) + 8 * n
        off = self.pos
        self.pos += 8 * n
        if self.pos > len(self.data):
            raise ValueError('past the end')
        return off


def _walk_layout(type_name: str, data: bytes):
    """Return ([(field, offset, count)], names, content ranges) of one message."""
    cdr = _Cdr(data)
    arrays, names = [], None
    if type_name != 'rosgraph_msgs/msg/Clock':
        cdr.string()  # header.frame_id
        if type_name == 'geometry_msgs/msg/AccelStamped':
            arrays = [('linear', cdr.f64s(3), 3), ('angular', cdr.f64s(3), 3)]
        elif type_name == 'sensor_msgs/msg/Imu':
            for field, n in _IMU:
                offset = cdr.f64s(n)
                if field in COLUMNAR_TYPES[type_name]:
                    arrays.append((field, offset, n))
        else:
            names = tuple(cdr.string() for _ in range(cdr.u32()))
            for field in ('position', 'velocity', 'effort'):
                n = cdr.u32()
                arrays.append((field, cdr.f64s(n), n))
    if len(data) not in (cdr.pos, cdr.sized):
        raise ValueError('size does not fit the layout')
    return arrays, names, cdr.content


def message_values(type_name: str,
                   msg: Any) -> tuple[int, dict[str, list[float]], tuple | None]:
    """Stamp (ns), float fields and names of a library-decoded message."""
    if type_name == 'rosgraph_msgs/msg/Clock':
        return msg.clock.sec * 1_000_000_000 + msg.clock.nanosec, {}, None
    stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
    if type_name == 'geometry_msgs/msg/AccelStamped':
        lin, ang = msg.accel.linear, msg.accel.angular
        return stamp, {'linear': [lin.x, lin.y, lin.z], 'angular': [ang.x, ang.y, ang.z]}, None
    if type_name == 'sensor_msgs/msg/Imu':
        o, w, a = msg.orientation, msg.angular_velocity, msg.linear_acceleration
        return stamp, {'orientation': [o.x, o.y, o.z, o.w], 'angular_velocity': [w.x, w.y, w.z],
                       'linear_acceleration': [a.x, a.y, a.z]}, None
    return stamp, {f: list(getattr(msg, f)) for f in ('position', 'velocity', 'effort')}, tuple(
        msg.name)


def record_layout(type_name: str, record: bytes, decoder) -> Layout | None:
    """Return the fixed layout of one Message record (header, CDR), checked by the library.

    The row read per message is the whole record, so the record header is checked with the
    CDR: opcode and length are part of the template, the channel is compared on its own.
    Returns None when the message is not of a layout this module can view.
    """
    data = record[MESSAGE_HEAD:]
    if type_name not in COLUMNAR_TYPES or data[:2] != _CDR_LE or len(data) < 12:
        return None
    try:
        arrays, names, content = _walk_layout(type_name, data)
        ref_stamp, ref_fields, ref_names = message_values(type_name, decoder(data))
    except Exception:  # not a layout we can view: leave it to the library
        return None
    head = MESSAGE_HEAD
    words = -(-len(record) // 8)
    dtype = np.dtype({
        'names': ['op', 'length', 'channel', 'sec', 'nanosec', *[f for f, _, _ in arrays]],
        'formats': ['u1', '<i8', '<u2', '<i4', '<u4', *[('<f8', (n,)) for _, _, n in arrays]],
        'offsets': [0, 1, 9, head + 4, head + 8, *[head + off for _, off, _ in arrays]],
        'itemsize': 8 * words})
    padded = record + bytes(8 * words - len(record))
    row = np.frombuffer(padded, dtype)[0]
    if int(row['sec']) * 1_000_000_000 + int(row['nanosec']) != ref_stamp or names != ref_names:
        return None
    for field, _, _ in arrays:
        if np.asarray(row[field]).tobytes() != np.asarray(ref_fields[field], '<f8').tobytes():
            return None
    mask = np.zeros(8 * words, np.uint8)
    mask[:9] = 0xFF  # opcode and record length
    for start, stop in content:
        mask[head + start:head + stop] = 0xFF
    return Layout(size=len(record), dtype=dtype, arrays=tuple((f, n) for f, _, n in arrays),
                  names=names, words=words, template=np.frombuffer(padded, '<u8'),
                  mask=mask.view('<u8'))
