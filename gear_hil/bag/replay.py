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

"""The schedule of ``gear-hil replay`` (pure: no rclpy, no clock).

A recording's messages on the chosen topics, merged in log-time order (the stamps our
writers log), become a :class:`Schedule` of offsets from the first message, divided by the
speed factor. :mod:`gear_hil.nodes.replay` publishes them on the monotonic clock.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Mapping, Sequence

from gear_hil.base.errors import ReplayError
import numpy as np


@dataclass(frozen=True, eq=False)
class Schedule:
    """Messages to publish, in order: topic, offset from the start (s) and CDR bytes."""

    topics: tuple[str, ...]
    offsets_s: np.ndarray
    data: tuple[bytes, ...]
    types: Mapping[str, str]

    def __post_init__(self):
        if not len(self.topics) == len(self.offsets_s) == len(self.data):
            raise ValueError(f'topics, offsets_s and data must have one entry per message, '
                             f'got {len(self.topics)}, {len(self.offsets_s)}, '
                             f'{len(self.data)}')
        if len(self.offsets_s) and np.any(np.diff(self.offsets_s) < 0):
            raise ValueError('offsets_s must be non-decreasing')

    def __len__(self) -> int:
        """Return the number of messages."""
        return len(self.topics)

    @property
    def duration_s(self) -> float:
        """Offset of the last message (s), 0 if empty."""
        return float(self.offsets_s[-1]) if len(self.offsets_s) else 0.0

    def due(self, start: int, elapsed_s: float) -> int:
        """Index just past the last message due at ``elapsed_s`` (>= ``start``)."""
        return max(start, int(np.searchsorted(self.offsets_s, elapsed_s, side='right')))

    def counts(self) -> dict[str, int]:
        """Messages per topic."""
        out: dict[str, int] = {}
        for t in self.topics:
            out[t] = out.get(t, 0) + 1
        return out


def select_topics(available: Mapping[str, int], requested: Sequence[str] | None
                  ) -> tuple[str, ...]:
    """Return the topics to replay: ``requested`` (checked), or every one with messages.

    ``available`` maps each recorded topic to its message count.

    Raises
    ------
    ReplayError
        A requested topic is not in the recording (the message lists those that are), or
        there is nothing to replay.

    """
    listing = ', '.join(sorted(available)) or 'none'
    if requested:
        for topic in requested:
            if topic not in available:
                raise ReplayError(f'unknown topic {topic}; the recording has: {listing}')
        chosen = tuple(dict.fromkeys(requested))
    else:
        chosen = tuple(t for t, n in available.items() if n)
    if not chosen or not any(available[t] for t in chosen):
        raise ReplayError(f'no messages to replay on {", ".join(chosen) or "any topic"} '
                          f'(topics: {listing})')
    return chosen


def check_speed(speed: float) -> float:
    """Return ``speed`` if it is a finite number > 0, else raise ReplayError."""
    if not (isinstance(speed, (int, float)) and math.isfinite(speed) and speed > 0):
        raise ReplayError(f'--speed: must be a finite number > 0, got {speed!r}')
    return float(speed)


def build_schedule(log_time_ns: Mapping[str, np.ndarray], data: Mapping[str, Sequence[bytes]],
                   types: Mapping[str, str], topics: Sequence[str], speed: float = 1.0
                   ) -> Schedule:
    """Merge the topics' messages by log time (ties keep ``topics`` order, then file order).

    Offsets are (log time - first log time) / speed, in seconds.
    """
    speed = check_speed(speed)
    times, names, blobs, order = [], [], [], []
    for rank, topic in enumerate(topics):
        t = np.asarray(log_time_ns[topic], np.int64)
        if len(t) != len(data[topic]):
            raise ValueError(f'{topic}: {len(t)} log times for {len(data[topic])} messages')
        times.append(t)
        order.append(np.full(len(t), rank))
        names.extend([topic] * len(t))
        blobs.extend(data[topic])
    if not names:
        return Schedule((), np.zeros(0), (), dict(types))
    t_all = np.concatenate(times)
    idx = np.lexsort((np.arange(len(t_all)), np.concatenate(order), t_all))
    offsets = (t_all[idx] - t_all[idx[0]]) * 1e-9 / speed
    return Schedule(tuple(names[i] for i in idx), offsets, tuple(blobs[i] for i in idx),
                    {t: types[t] for t in topics})
