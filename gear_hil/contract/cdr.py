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

"""The CDR bytes of the contract's per-step messages, without message objects (pure).

Each per-step topic has one fixed layout (docs/interfaces.md): its joint names, frame_id
and array lengths never change, so a message is one ``struct`` format whose only varying
fields are the stamp and the float64 values. :class:`FixedLayout` packs and unpacks it
in one call: this is the hot path of the nodes (docs/performance.md measures what it
saves against message objects).

The bytes are those Fast DDS puts on the wire for the same message objects (little-endian
CDR, XCDR1; a lockstep recording before and after the nodes used this module is the same
bytes), with alignment padding zero. rclpy's ``serialize_message`` differs where Fast-CDR
leaves bytes undefined: its padding holds whatever was in memory, and a message ending in
empty float64 sequences gets up to 8 undefined bytes after its content (its buffer is
sized as if those sequences were aligned), which rosbags' decoder refuses. Decoding
ignores padding and reads that longer length too; bytes of another layout (another
frame_id, a big-endian writer, other names or lengths) raise
:class:`~gear_hil.contract.errors.LayoutError`, and the caller falls back on the general
decoder (gear_hil.contract.messages).
"""

from __future__ import annotations

from operator import itemgetter
import struct
from typing import Sequence

from gear_hil.base.gears import GEARS
from gear_hil.contract.errors import LayoutError
from gear_sim.model import DOF

__all__ = ['ACCEL', 'CLOCK', 'ENCAPSULATION', 'FixedLayout', 'IMU_VALUES', 'airframe_state',
           'controller_state', 'imu', 'joint_state', 'runway', 'strut', 'valve']

#: CDR_LE, options 0: what Fast DDS puts before every message of these types.
ENCAPSULATION = b'\x00\x01\x00\x00'
_NS = 1_000_000_000


class _Format:
    """Builds a little-endian struct format with CDR alignment (counted after byte 4).

    It tracks the two ends gear_hil.bag.cdr's reader knows too: the content, where an
    empty float64 sequence is not aligned (the CDR rule), and the length Fast-CDR sizes,
    as if it were.
    """

    def __init__(self):
        self.fmt = ['<4siI']  # the encapsulation, then the stamp
        self.pos = self.sized = 8  # from the end of the encapsulation, as CDR aligns
        self.consts: list[tuple[int, object]] = []          # (field index, value)
        self.doubles: list[int] = []                        # field indexes of the float64s
        self.n = 3

    def _pad(self, align: int, sized_only: bool = False) -> None:
        gap = -self.sized % align
        self.sized += gap
        if not sized_only:
            real = -self.pos % align
            if real:
                self.fmt.append(f'{real}x')
            self.pos += real

    def _const(self, code: str, value, size: int) -> None:
        self.fmt.append(code)
        self.consts.append((self.n, value))
        self.n += 1
        self.pos += size
        self.sized += size

    def u32(self, value: int) -> None:
        self._pad(4)
        self._const('I', value, 4)

    def string(self, text: str) -> None:
        raw = text.encode() + b'\x00'
        self.u32(len(raw))
        self._const(f'{len(raw)}s', raw, len(raw))

    def f64s(self, count: int) -> None:
        if count:
            self._pad(8)
            self.fmt.append(f'{count}d')
            self.doubles.extend(range(self.n, self.n + count))
            self.n += count
            self.pos += 8 * count
            self.sized += 8 * count
        else:
            self._pad(8, sized_only=True)  # Fast-CDR sizes it aligned; nothing is written

    def u32s(self, count: int) -> None:
        self.u32(count)

    def end(self) -> str:
        return ''.join(self.fmt)


class FixedLayout:
    """One message type with fixed names, frame_id and lengths: stamp + float64 values.

    ``encode(t_ns, values)`` returns the CDR bytes; ``decode(data)`` returns
    ``(t_ns, values)`` (a tuple of floats) or raises :class:`LayoutError`.
    """

    def __init__(self, name: str, build):
        self.name = name
        f = _Format()
        build(f)
        self._struct = struct.Struct(f.end())
        self.size = self._struct.size
        #: The length rclpy gives the same message: Fast-CDR sizes empty float64 sequences
        #: as if aligned and leaves the difference as undefined bytes at the end.
        self.rclpy_size = f.sized + 4  # (f counts from the end of the encapsulation)
        self.count = len(f.doubles)
        template: list[object] = [ENCAPSULATION, 0, 0] + [0.0] * (f.n - 3)
        for i, value in f.consts:
            template[i] = value
        self._template = template
        self._first = f.doubles[0] if f.doubles else f.n
        # The doubles are one run or several separated by constants: keep their slices.
        self._runs = _runs(f.doubles)
        idx = [i for i, _ in f.consts]
        # The constant fields (lengths, counts, names) as one tuple, to compare at once.
        self._consts = (itemgetter(*idx) if len(idx) > 1 else
                        (lambda fields, i=idx[0]: (fields[i],)) if idx else None)
        self._expected = tuple(v for _, v in f.consts)
        self._values = itemgetter(*f.doubles) if len(f.doubles) > 1 else None

    def encode(self, t_ns: int, values: Sequence[float] = ()) -> bytes:
        """Return the CDR bytes of the message stamped ``t_ns`` with these float64 values."""
        if len(values) != self.count:
            raise ValueError(f'{self.name}: expected {self.count} values, got {len(values)}')
        args = self._template.copy()
        args[1], args[2] = divmod(int(t_ns), _NS)
        k = 0
        for start, stop in self._runs:
            args[start:stop] = values[k:k + stop - start]
            k += stop - start
        try:
            return self._struct.pack(*args)
        except struct.error as exc:  # a stamp out of int32 seconds, a non-number
            raise ValueError(f'{self.name}: {exc}') from None

    def decode(self, data: bytes) -> tuple[int, tuple[float, ...]]:
        """Return (stamp in ns, float64 values) of bytes in this layout."""
        if len(data) != self.size and len(data) != self.rclpy_size:
            raise LayoutError(f'{self.name}: {len(data)} bytes, the layout has {self.size}')
        fields = self._struct.unpack_from(data)
        if fields[0] != ENCAPSULATION:
            raise LayoutError(f'{self.name}: not little-endian CDR (header {fields[0].hex()})')
        if self._consts is not None and self._consts(fields) != self._expected:
            raise LayoutError(f'{self.name}: names, frame_id or lengths differ from the layout')
        if self._values is not None:
            values = self._values(fields)
        else:
            values = fields[self._first:self._first + self.count]
        return fields[1] * _NS + fields[2], values


def _runs(indexes: list[int]) -> list[tuple[int, int]]:
    runs: list[tuple[int, int]] = []
    for i in indexes:
        if runs and runs[-1][1] == i:
            runs[-1] = (runs[-1][0], i + 1)
        else:
            runs.append((i, i + 1))
    return runs


def joint_state(name: str, joints: Sequence[str], position: int, velocity: int, effort: int,
                frame_id: str = '') -> FixedLayout:
    """Return the layout of a sensor_msgs/JointState with these joints and lengths."""
    def build(f: _Format) -> None:
        f.string(frame_id)
        f.u32s(len(joints))
        for j in joints:
            f.string(j)
        for n in (position, velocity, effort):
            f.u32(n)
            f.f64s(n)
    return FixedLayout(name, build)


def _clock(f: _Format) -> None:
    pass


def _accel(f: _Format) -> None:
    f.string('fuselage_cg')
    f.f64s(6)  # linear x y z, angular x y z


#: rosgraph_msgs/Clock: the stamp only.
CLOCK = FixedLayout('/clock', _clock)
#: geometry_msgs/AccelStamped of /airframe/accel: linear (x, y, z), angular (x, y, z).
ACCEL = FixedLayout('/airframe/accel', _accel)


#: The float64 fields of a sensor_msgs/Imu, in wire order (37 values after the frame_id).
IMU_VALUES = (('orientation', 4), ('orientation_covariance', 9), ('angular_velocity', 3),
              ('angular_velocity_covariance', 9), ('linear_acceleration', 3),
              ('linear_acceleration_covariance', 9))


def imu(gear: str) -> FixedLayout:
    """/gear/<gear>/imu: sensor_msgs/Imu in frame ``<gear>_attachment`` (37 float64 values).

    The values are the message's fixed-size fields in :data:`IMU_VALUES` order; which of
    them the contract fills, and how, is gear_hil.contract.messages' business.
    """
    def build(f: _Format) -> None:
        f.string(f'{gear}_attachment')
        f.f64s(sum(n for _, n in IMU_VALUES))
    return FixedLayout(f'/gear/{gear}/imu', build)


def runway() -> FixedLayout:
    """/runway/excitation: position ug (3), velocity ug_dot (3), no effort."""
    return joint_state('/runway/excitation', GEARS, 3, 3, 0)


def strut(gear: str) -> FixedLayout:
    """/gear/<gear>/strut: position s, velocity s_dot, effort Q."""
    return joint_state(f'/gear/{gear}/strut', [gear], 1, 1, 1)


def valve(gear: str) -> FixedLayout:
    """/gear/<gear>/valve_cmd: position l only."""
    return joint_state(f'/gear/{gear}/valve_cmd', [gear], 1, 0, 0)


def controller_state(gear: str, names: Sequence[str]) -> FixedLayout:
    """/gear/<gear>/controller_state: one position per term name, no velocity or effort.

    The names are the controller's (fixed per law, gear_control.state), so each controller
    builds its layout once when it starts.
    """
    return joint_state(f'/gear/{gear}/controller_state', names, len(names), 0, 0)


def airframe_state() -> FixedLayout:
    """/airframe/state: the six DOF, position (6) and velocity (6)."""
    return joint_state('/airframe/state', list(DOF), 6, 6, 0)
