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

"""Real-time timing telemetry (pure): step-period jitter, command age, late steps."""

from __future__ import annotations

import bisect
import math

import numpy as np

#: Jitter percentiles are read from a histogram of whole microseconds (bin i holds the
#: jitters in [i, i + 1) us), so that a status costs the same at step 10 as at step
#: 10 million; a jitter of JITTER_BINS us or more is kept exactly.
JITTER_BIN_S = 1e-6
JITTER_BINS = 20_000
_EDGES_S = np.arange(JITTER_BINS) * JITTER_BIN_S


class TimingTelemetry:
    """Collect step periods (s) and command ages (steps) of a real-time run.

    A step is *late* when its period exceeds 1.5 nominal periods; the whole periods beyond
    the first in such a gap count as *missed* steps. A stepper on absolute deadlines runs
    missed steps late, back to back, and counts them in ``overrun_steps`` as well.

    Every figure covers the whole run so far. Each sample costs O(1) and a
    :meth:`summary` O(number of bins), whatever the run's length: the real-time plant
    sends one every simulated second from its stepping thread. Counts, the mean, the
    maxima and the command-age percentiles are exact; jitter percentiles are exact to
    the microsecond below (interpolated between order statistics as ``numpy.percentile``
    does, each order statistic taken at its bin's lower edge).
    """

    def __init__(self, dt_s: float):
        self.dt_s = dt_s
        self.n_periods = 0
        self.late_steps = 0
        self.missed_steps = 0
        self.period_sum_s = 0.0
        self.jitter_max_s = 0.0
        self.jitter_counts = np.zeros(JITTER_BINS, dtype=np.int64)
        self.jitter_beyond_s: list[float] = []  # jitters of JITTER_BINS us or more, sorted
        self.age_counts: dict[int, int] = {}
        self.stale_runway = 0
        self.overrun_steps = 0
        self._last_tick_s: float | None = None

    def tick(self, now_s: float) -> None:
        """Record a step started at ``now_s`` (s): the period since the previous one."""
        if self._last_tick_s is not None:
            self.add_period(now_s - self._last_tick_s)
        self._last_tick_s = now_s

    def add_period(self, period_s: float) -> None:
        """Record the wall time between two successive steps."""
        self.n_periods += 1
        self.period_sum_s += period_s
        if period_s > 1.5 * self.dt_s:
            self.late_steps += 1
            self.missed_steps += max(math.floor(period_s / self.dt_s) - 1, 0)
        jitter = abs(period_s - self.dt_s)
        self.jitter_max_s = max(self.jitter_max_s, jitter)
        if jitter < JITTER_BINS * JITTER_BIN_S:
            self.jitter_counts[int(jitter / JITTER_BIN_S)] += 1
        else:  # kept exactly, in order
            bisect.insort(self.jitter_beyond_s, jitter)

    def add_inputs(self, command_age_steps: int, runway_held: bool) -> None:
        """Record a step's command age (steps) and whether its runway sample was held."""
        self.add_command_age(command_age_steps)
        self.stale_runway += bool(runway_held)

    def add_command_age(self, age_steps: int) -> None:
        """Record how many steps old the newest valve command was when applied."""
        age = int(age_steps)
        self.age_counts[age] = self.age_counts.get(age, 0) + 1

    def summary(self) -> dict[str, float]:
        """Jitter percentiles (s), late and missed counts, command age percentiles."""
        ages = sorted(self.age_counts.items()) or [(0, 1)]
        values = np.array([a for a, _ in ages], dtype=float)
        ends = np.cumsum([c for _, c in ages])
        out = {'steps': float(self.n_periods + 1 if self.n_periods else 0), 'late_steps': 0.0,
               'missed_steps': 0.0, 'late_fraction': 0.0,
               'command_age_p50_steps': _percentile(values, ends, 50),
               'command_age_p99_steps': _percentile(values, ends, 99),
               'command_age_max_steps': float(values[-1]),
               'stale_runway_steps': float(self.stale_runway),
               'overrun_steps': float(self.overrun_steps)}
        if self.n_periods:
            ends = np.cumsum(self.jitter_counts)
            edges = _EDGES_S
            if self.jitter_beyond_s:  # each exact value is a bin of its own
                ends = np.append(ends, ends[-1] + np.arange(1, len(self.jitter_beyond_s) + 1))
                edges = np.append(edges, self.jitter_beyond_s)
            out.update({'period_mean_s': self.period_sum_s / self.n_periods,
                        'jitter_p50_s': _percentile(edges, ends, 50),
                        'jitter_p99_s': _percentile(edges, ends, 99),
                        'jitter_max_s': self.jitter_max_s,
                        'late_steps': float(self.late_steps),
                        'missed_steps': float(self.missed_steps),
                        'late_fraction': self.late_steps / self.n_periods})
        return out


def _percentile(values: np.ndarray, ends: np.ndarray, q: float) -> float:
    """``numpy.percentile`` (linear) of the sorted data ``values[i]`` repeated up to ``ends[i]``.

    ``values`` ascending; ``ends`` the cumulative counts (the last is the sample size).
    """
    rank = q / 100.0 * (ends[-1] - 1)
    lo = math.floor(rank)
    at = np.searchsorted(ends, [lo, min(lo + 1, ends[-1] - 1)], side='right')
    below, above = float(values[at[0]]), float(values[at[1]])
    return float(below + (above - below) * (rank - lo)) if above != below else below


def finish_message(steps: int, wall_s: float, round_trip_s=None) -> str:
    """Return the plant's last log line: steps, wall time, (lockstep) round-trip times."""
    if round_trip_s is None:
        return f'finished {steps} steps in {wall_s:.3f} s (real time)'
    rt = np.percentile(round_trip_s, [50, 99]) * 1e6 if len(round_trip_s) else [0.0, 0.0]
    return (f'finished {steps} steps in {wall_s:.3f} s ({steps / wall_s:.0f} steps/s; '
            f'round trip p50 {rt[0]:.0f} us, p99 {rt[1]:.0f} us)')
