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

"""The three gears' samples of one stamp, gathered for a centralised controller (pure).

A law that controls the three valves at once answers step k only with every gear's sample
of t_k. They arrive one topic at a time, in any order; :class:`StepSamples` holds each
until its step is complete. A step still incomplete when a newer one completes is given
out first with NaN for what is missing (real time: a sample was lost), as are steps beyond
:data:`KEEP` waiting; lockstep never loses one. A sample of a step given out already (late,
or again) is dropped; one older than every step given out lately starts a new timeline (a
restarted plant): the steps still waiting from the old one are dropped.
"""

from __future__ import annotations

from collections import deque
import math
from typing import Sequence

#: Steps kept waiting for their last samples.
KEEP = 16


class StepSamples:
    """Gathers ``(t_ns, [values of gear 0, 1, 2])`` from per-gear samples of one width.

    :meth:`add` returns the steps now ready, oldest first; a gear's missing sample is a
    tuple of NaN of ``width``.
    """

    def __init__(self, n_gears: int = 3, width: int = 4):
        self.n_gears, self.width = n_gears, width
        self._steps: dict[int, list] = {}
        self._given: deque[int] = deque(maxlen=KEEP)  # stamps given out lately, newest last
        self.incomplete = 0  # steps given out with a gear's sample missing
        self.late = 0        # samples of a step given out already, dropped

    def add(self, gear: int, t_ns: int, values: Sequence[float]
            ) -> list[tuple[int, list[tuple[float, ...]]]]:
        """Take gear ``gear``'s sample of ``t_ns``; return the steps ready."""
        if len(values) != self.width:
            raise ValueError(f'expected {self.width} values, got {len(values)}')
        if self._given and t_ns <= self._given[-1]:
            if t_ns in self._given or t_ns > self._given[0]:
                self.late += 1  # its step went out already
                return []
            self._steps.clear()  # older than all of them: a new timeline
            self._given.clear()
        step = self._steps.setdefault(t_ns, [None] * self.n_gears)
        if step[gear] is None:  # a duplicate keeps the first
            step[gear] = tuple(values)
        out = []
        if all(v is not None for v in step):
            for old in sorted(t for t in self._steps if t < t_ns):
                out.append(self._give(old))
            out.append(self._give(t_ns))
        while len(self._steps) > KEEP:
            out.append(self._give(min(self._steps)))
        return out

    def _give(self, t_ns: int) -> tuple[int, list[tuple[float, ...]]]:
        step = self._steps.pop(t_ns)
        self._given.append(t_ns)
        missing = (math.nan,) * self.width
        if any(v is None for v in step):
            self.incomplete += 1
        return t_ns, [missing if v is None else v for v in step]
