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

"""The checks of ``gear-hil conformance`` on collected arrays (pure: numpy only, no clock).

The kit (gear_hil.nodes.conformance) relays the real controllers' valve commands to the
plant under test and, for one gear, follows a :class:`Plan` of phases in plant time
(stamps, relative to the first strut sample it saw; the plan and its limits are the kit
node's parameters, gear_hil.contract.conformance_plan):

========  ===============================  ================================================
phase     what the kit sends that gear     what is checked
========  ===============================  ================================================
warmup    the controller's commands        (the closed loop runs)
plus      +step_m on every sample          effort takes the contract sign within a time
minus     -step_m                          the same, opposite sign
hold      +step_m                          (effort away from 0 before commands stop)
loss      nothing                          effort falls to ~0 N (safe position) in a time
recover   +step_m                          effort follows commands again
relay     the controller's commands        (to the end)
========  ===============================  ================================================

Every other gear gets its controller's commands throughout. :func:`check` turns a
:class:`Collected` record into named :class:`Check` results (measured value and limit).
docs/hardware.md documents the contract behind each check.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import json
import math
from typing import Mapping, NamedTuple

from gear_hil.base.errors import ParameterError
from gear_hil.base.gears import GEARS
from gear_hil.contract.conformance_plan import Plan
from gear_hil.contract.topics import (AIRFRAME_ACCEL, AIRFRAME_STATE, CLOCK, DIAGNOSTICS,
                                      imu_frame, imu_topic, IMU_TOPICS,
                                      STANDARD_GRAVITY_M_PER_S2, strut_topic, TOPICS,
                                      valve_topic, WARN)
import numpy as np

#: Topics a plant (or hardware bridge) must publish, with their types.
PLANT_TOPICS = (CLOCK, *(strut_topic(g) for g in GEARS), AIRFRAME_STATE, AIRFRAME_ACCEL,
                DIAGNOSTICS)
#: Topics with one message per step: stamps, grid and rate are checked on these.
MEASURED_TOPICS = PLANT_TOPICS[:-1]
#: The airframe IMU's z at rest is +g (specific force, REP 145): its median over a run must be
#: within this of g0 (m/s^2; a bridge that removed gravity is off by 9.8).
IMU_GRAVITY_TOLERANCE_M_PER_S2 = 2.0
#: Share of the strut samples of a gear that must have an IMU sample of their stamp.
IMU_PAIRED_MIN_SHARE = 0.99
#: /diagnostics status names (``<node>: <task>``) of the processes the kit starts (not the
#: plant's own): its controllers, runway_node and the kit's node.
KIT_STATUS_PREFIXES = (*(f'pid_{g}: ' for g in GEARS), 'central_controller: ', 'runway_node',
                       'conformance')
#: The kit's controllers publish their commands under this prefix; the kit relays them.
KIT_PREFIX = '/conformance'
#: The loop's best lag is looked for within this time before and after each sample (s).
LATE_WINDOW_S = 1.0
#: A step response is judged on at least this share of its samples, and this many,
#: commanded in time; fewer: it fails as too few to judge (the loop ran late).
ON_TIME_MIN_SHARE = 0.25
ON_TIME_MIN_SAMPLES = 3


@dataclass(frozen=True)
class Series:
    """One topic as the kit received it: stamps and receive times (int64 ns), values."""

    stamp_ns: np.ndarray
    wall_ns: np.ndarray
    values: np.ndarray
    malformed: int = 0

    def __post_init__(self):
        n = len(self.stamp_ns)
        if len(self.wall_ns) != n or len(self.values) != n:
            raise ValueError(f'stamp_ns, wall_ns and values must have one row per message, '
                             f'got {n}, {len(self.wall_ns)}, {len(self.values)}')

    def __len__(self) -> int:
        """Return the number of messages."""
        return len(self.stamp_ns)

    @classmethod
    def empty(cls, width: int = 0) -> Series:
        """Return a topic with no message."""
        return cls(np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros((0, width)))


@dataclass(frozen=True)
class Diagnostic:
    """One /diagnostics status: stamp (ns), name, level (itf.OK/WARN/ERROR), message."""

    stamp_ns: int
    name: str
    level: int
    message: str = ''


@dataclass(frozen=True)
class Collected:
    """Everything the kit recorded in one run."""

    plan: Plan
    series: Mapping[str, Series]
    publishers: Mapping[str, tuple[tuple[str, str], ...]]
    diagnostics: tuple[Diagnostic, ...] = ()
    t0_ns: int | None = None
    plant_exit: int | None = None
    notes: tuple[str, ...] = field(default_factory=tuple)

    def to_arrays(self) -> dict[str, np.ndarray]:
        """Flatten to named arrays (``numpy.savez``; no pickled objects)."""
        out: dict[str, np.ndarray] = {}
        for topic, s in self.series.items():
            out[f'{topic}|stamp'] = np.asarray(s.stamp_ns, np.int64)
            out[f'{topic}|wall'] = np.asarray(s.wall_ns, np.int64)
            out[f'{topic}|values'] = np.asarray(s.values, float)
            out[f'{topic}|malformed'] = np.array(s.malformed)
        meta = {'plan': self.plan.to_dict(), 't0_ns': self.t0_ns,
                'publishers': {t: [list(p) for p in v] for t, v in self.publishers.items()},
                'diagnostics': [[d.stamp_ns, d.name, d.level, d.message]
                                for d in self.diagnostics],
                'plant_exit': self.plant_exit, 'notes': list(self.notes)}
        out['meta'] = np.array(json.dumps(meta))
        return out

    @classmethod
    def from_arrays(cls, arrays: Mapping[str, np.ndarray]) -> Collected:
        """Inverse of :meth:`to_arrays`; raises ValueError on a malformed record."""
        from gear_hil.base.params import from_mapping

        try:
            meta = json.loads(str(arrays['meta']))
            series = {}
            for key in arrays:
                if key.endswith('|stamp'):
                    topic = key[:-len('|stamp')]
                    series[topic] = Series(
                        np.asarray(arrays[key], np.int64),
                        np.asarray(arrays[f'{topic}|wall'], np.int64),
                        np.asarray(arrays[f'{topic}|values'], float),
                        int(arrays[f'{topic}|malformed']))
            return cls(plan=from_mapping(Plan, meta['plan']), series=series,
                       publishers={t: tuple(tuple(p) for p in v)
                                   for t, v in meta['publishers'].items()},
                       diagnostics=tuple(Diagnostic(int(s), str(n), int(lv), str(m))
                                         for s, n, lv, m in meta['diagnostics']),
                       t0_ns=meta['t0_ns'], plant_exit=meta.get('plant_exit'),
                       notes=tuple(meta.get('notes', ())))
        except (KeyError, TypeError, json.JSONDecodeError, ParameterError) as exc:
            raise ValueError(f'not a conformance record ({exc})') from None

    def replace(self, **changes) -> Collected:
        """Return a copy with some fields changed."""
        import dataclasses

        return dataclasses.replace(self, **changes)


class Collector:
    """Accumulates what the kit node receives; :meth:`collected` freezes it (no clock read).

    Plant time starts at the first strut sample of the tested gear (``t0_ns``) once the
    loop is closed (``ready``: the kit's node sets it when the plant listens to the kit's
    commands and every controller publishes to it); earlier samples are recorded too.
    """

    def __init__(self, plan: Plan, ready: bool = True):
        self.ready = ready
        self.plan = plan
        kept = MEASURED_TOPICS + IMU_TOPICS  # the IMU's z (specific force), when published
        self._rows: dict[str, tuple[list, list, list]] = {t: ([], [], []) for t in kept}
        self._malformed = dict.fromkeys(kept, 0)
        self._width = {t: 1 if t in IMU_TOPICS else 3 for t in kept}
        self._width[CLOCK] = 0
        self._width[AIRFRAME_STATE] = 12
        self.diagnostics: list[Diagnostic] = []
        self.publishers: dict[str, set] = {t: set() for t in PLANT_TOPICS}
        self.t0_ns: int | None = None
        self.last_t_s = -math.inf

    def add(self, topic: str, stamp_ns: int, wall_ns: int, values=None) -> None:
        """Add one message; ``values`` None marks it malformed (it is counted, not kept)."""
        if values is None:
            self._malformed[topic] += 1
            return
        stamps, walls, rows = self._rows[topic]
        stamps.append(int(stamp_ns))
        walls.append(int(wall_ns))
        rows.append(tuple(values))
        if topic == strut_topic(self.plan.gear):
            if self.t0_ns is None and self.ready:
                self.t0_ns = int(stamp_ns)
            if self.t0_ns is not None:
                self.last_t_s = (int(stamp_ns) - self.t0_ns) * 1e-9

    def plant_time(self, stamp_ns: int) -> float | None:
        """Seconds of ``stamp_ns`` after the first tested-gear sample (None before it)."""
        return None if self.t0_ns is None else (int(stamp_ns) - self.t0_ns) * 1e-9

    @property
    def finished(self) -> bool:
        """True once the tested gear's samples reached the plan's duration."""
        return self.last_t_s >= self.plan.duration_s

    def add_diagnostic(self, stamp_ns: int, name: str, level: int, message: str) -> None:
        """Add one /diagnostics status."""
        self.diagnostics.append(Diagnostic(int(stamp_ns), name, int(level), message))

    def add_publishers(self, topic: str, pairs) -> None:
        """Note the (node name, type) of the publishers of a plant topic seen in the graph."""
        self.publishers.setdefault(topic, set()).update(tuple(p) for p in pairs)

    def collected(self, notes: tuple[str, ...] = ()) -> Collected:
        """Return the frozen record of everything added so far."""
        series = {}
        for topic, (stamps, walls, rows) in self._rows.items():
            values = np.array(rows, float).reshape(len(rows), self._width[topic])
            series[topic] = Series(np.array(stamps, np.int64), np.array(walls, np.int64),
                                   values, self._malformed[topic])
        return Collected(self.plan, series,
                         {t: tuple(sorted(v)) for t, v in self.publishers.items()},
                         tuple(self.diagnostics), self.t0_ns, None, tuple(notes))


@dataclass(frozen=True)
class Check:
    """One named pass/fail result: what was measured against which limit."""

    name: str
    passed: bool
    measured: str
    limit: str

    def as_dict(self) -> dict[str, object]:
        """Return the check as a JSON-ready dict."""
        return {'name': self.name, 'passed': self.passed, 'measured': self.measured,
                'limit': self.limit}


@dataclass(frozen=True)
class Report:
    """All checks of one run."""

    checks: tuple[Check, ...]

    @property
    def passed(self) -> bool:
        """True if every check passed."""
        return all(c.passed for c in self.checks)

    def __getitem__(self, name: str) -> Check:
        """Return the check called ``name``."""
        for c in self.checks:
            if c.name == name:
                return c
        raise KeyError(name)

    def failed(self) -> list[str]:
        """Names of the failed checks."""
        return [c.name for c in self.checks if not c.passed]

    def table(self) -> str:
        """Return the pass/fail table as plain text."""
        wn = max(len(c.name) for c in self.checks)
        wm = max(len(c.measured) for c in self.checks)
        lines = [f'{"check":<{wn}}  result  {"measured":<{wm}}  limit']
        for c in self.checks:
            lines.append(f'{c.name:<{wn}}  {"PASS" if c.passed else "FAIL":<6}  '
                         f'{c.measured:<{wm}}  {c.limit}')
        lines.append(f'{sum(c.passed for c in self.checks)}/{len(self.checks)} checks '
                     f'passed: {"PASS" if self.passed else "FAIL"}')
        return '\n'.join(lines)


def _types(c: Collected, topic: str) -> list[Check]:
    want = TOPICS[topic]
    seen = sorted({t for _, t in c.publishers.get(topic, ())})
    n = (len(_plant_statuses(c)) if topic == DIAGNOSTICS
         else len(c.series.get(topic, Series.empty())))
    ok = seen == [want] and n > 0
    measured = f'{", ".join(seen) or "no publisher"}; {n} messages'
    return [Check(f'topic {topic}', ok, measured, f'published as {want}, messages received')]


def _fields(c: Collected) -> Check:
    bad = {t: c.series[t].malformed for t in MEASURED_TOPICS if t in c.series
           and c.series[t].malformed}
    total = sum(len(c.series[t]) + c.series[t].malformed for t in MEASURED_TOPICS
                if t in c.series)
    measured = ', '.join(f'{t}: {n} malformed' for t, n in bad.items()) or (
        f'0 of {total} malformed')
    return Check('names and field lengths', total > 0 and not bad, measured,
                 'joint names and array lengths of docs/interfaces.md on every message')


def _present(c: Collected) -> dict[str, Series]:
    return {t: c.series[t] for t in MEASURED_TOPICS if t in c.series and len(c.series[t]) > 1}


def _increasing(c: Collected) -> Check:
    present = _present(c)
    worst = {t: int(np.sum(np.diff(s.stamp_ns) <= 0)) for t, s in present.items()}
    bad = {t: n for t, n in worst.items() if n}
    measured = ', '.join(f'{t}: {n} not increasing' for t, n in bad.items()) or (
        f'0 of {sum(len(s) for s in present.values())} not increasing')
    return Check('stamps strictly increasing', bool(present) and not bad, measured,
                 '0 stamps equal to or before the previous one, per topic')


def _grid(c: Collected) -> Check:
    present = _present(c)
    dt_ns = c.plan.dt_s * 1e9
    off = 0
    for s in present.values():
        k = np.round(s.stamp_ns / dt_ns)
        exact = np.round(k * dt_ns).astype(np.int64)
        off = max(off, int(np.max(np.abs(s.stamp_ns - exact))))
    lim = c.plan.limits.grid_tolerance_ns
    return Check('stamps on the step grid', bool(present) and off <= lim,
                 f'max {off} ns off round(k dt)' if present else 'no stamps',
                 f'<= {lim} ns, dt = {c.plan.dt_s * 1e3:g} ms')


def _rate(c: Collected) -> list[Check]:
    out = []
    tol = c.plan.limits.rate_tolerance
    want = c.plan.rate_hz
    for topic in (CLOCK, *(strut_topic(g) for g in GEARS)):
        s = c.series.get(topic)
        if s is None or len(s) < 3:
            out.append(Check(f'rate {topic}', False, 'fewer than 3 messages',
                             f'{want:g} Hz +- {100 * tol:g} %'))
            continue
        wall = (s.wall_ns[-1] - s.wall_ns[0]) * 1e-9
        stamp = (s.stamp_ns[-1] - s.stamp_ns[0]) * 1e-9
        by_wall = (len(s) - 1) / wall if wall > 0 else math.inf
        by_stamp = (len(s) - 1) / stamp if stamp > 0 else math.inf
        ok = all(abs(r / want - 1.0) <= tol for r in (by_wall, by_stamp))
        out.append(Check(f'rate {topic}', ok, f'{by_wall:.1f} Hz received, '
                         f'{by_stamp:.1f} Hz by stamps', f'{want:g} Hz +- {100 * tol:g} %'))
    return out


def lag_drift_s(stamp_ns: np.ndarray, wall_ns: np.ndarray, window_s: float = 1.0
                ) -> float:
    """Drift of receive time against stamps (s): spread of the per-window minimum lag.

    lag = (wall - wall[0]) - (stamp - stamp[0]). A receiver only ever adds delay, so the
    smallest lag in each ``window_s`` of plant time is the plant's own timing; a plant on
    the wall clock keeps it constant, a slower or faster one makes it drift.
    """
    if len(stamp_ns) < 2:
        return math.nan
    t = (stamp_ns - stamp_ns[0]) * 1e-9
    lag = (wall_ns - wall_ns[0]) * 1e-9 - t
    window = np.floor(t / window_s).astype(np.int64)
    minima = [float(np.min(lag[window == w])) for w in np.unique(window)]
    return max(minima) - min(minima)


def kit_backlog_s(c: Collected) -> float:
    """How far the kit fell behind (s): p99 - p1 of receive time minus stamp, 0 if unknown.

    Large while the plant keeps time (:func:`lag_drift_s` small) means the kit itself was
    late: its overrides then reach the plant late too.
    """
    s = c.series.get(strut_topic(c.plan.gear))
    if s is None or len(s) < 3:
        return 0.0
    lag = (s.wall_ns - s.wall_ns[0]) - (s.stamp_ns - s.stamp_ns[0])
    return float(np.percentile(lag, 99) - np.percentile(lag, 1)) * 1e-9


def _real_time(c: Collected) -> Check:
    lim = c.plan.limits.wall_spread_s
    s = c.series.get(strut_topic(c.plan.gear))
    if s is None or len(s) < 3:
        return Check('stamps track the wall clock', False, 'fewer than 3 samples',
                     f'drift <= {1e3 * lim:g} ms')
    drift = lag_drift_s(s.stamp_ns, s.wall_ns)
    return Check('stamps track the wall clock', drift <= lim,
                 f'receive time - stamp drifts {1e3 * drift:.1f} ms (1 s minima)',
                 f'<= {1e3 * lim:g} ms over the run')


def _finite(c: Collected) -> Check:
    bad = {t: int(np.sum(~np.isfinite(s.values))) for t, s in c.series.items()
           if t in MEASURED_TOPICS and s.values.size}
    bad = {t: n for t, n in bad.items() if n}
    total = sum(s.values.size for t, s in c.series.items() if t in MEASURED_TOPICS)
    return Check('finite values', total > 0 and not bad,
                 ', '.join(f'{t}: {n} NaN/Inf' for t, n in bad.items())
                 or f'0 of {total} values non-finite', '0 NaN or Inf')


def _window_min(x: np.ndarray, size: int) -> np.ndarray:
    """min(x[i:i + size]) for every i (the end clipped): van Herk's two passes, O(n)."""
    n = len(x)
    blocks = np.concatenate([x, np.full(-n % size + size, np.inf)]).reshape(-1, size)
    prefix = np.minimum.accumulate(blocks, axis=1).ravel()
    suffix = np.minimum.accumulate(blocks[:, ::-1], axis=1)[:, ::-1].ravel()
    i = np.arange(n)
    return np.minimum(suffix[i], prefix[i + size - 1])


def lateness_s(stamp_ns: np.ndarray, wall_ns: np.ndarray, window_s: float = LATE_WINDOW_S
               ) -> np.ndarray:
    """How late each message was read (s): its lag beyond the loop's best around it.

    lag = (wall - wall[0]) - (stamp - stamp[0]). A receiver only ever adds delay, so the
    loop on time is the smallest lag nearby: the larger of the smallest lag among the
    messages of the ``window_s`` before and that of the ``window_s`` after (the larger,
    so that a plant clock that drifts against the wall is not read as lateness). The
    excess is how late the message reached the kit, and so how late the kit answered it:
    a stall of the plant (its catch-up publishes a burst) or of the kit (its queue is
    read in a burst) alike, for stalls up to ``2 window_s``.
    """
    stamp = np.asarray(stamp_ns, np.int64)
    if len(stamp) < 2:
        return np.zeros(len(stamp))
    order = np.argsort(stamp, kind='stable')
    t = stamp[order]
    lag = ((np.asarray(wall_ns, np.int64)[order] - int(wall_ns[0]))
           - (t - int(stamp[0]))).astype(float)
    spacing = float(np.median(np.diff(t))) or 1.0
    size = int(min(len(t), max(1, round(window_s * 1e9 / spacing)))) + 1
    best = np.maximum(_window_min(lag, size), _window_min(lag[::-1], size)[::-1])
    out = np.empty(len(t))
    out[order] = (lag - best) * 1e-9
    return out


def commanded_in_time(stamp_ns: np.ndarray, wall_ns: np.ndarray, dt_s: float,
                      hold_steps: int = 1) -> np.ndarray:
    """Per sample: True if the plant surely held a fresh command for the step behind it.

    The effort of sample k is the force of the step the plant took after sample k-1 (one
    step later, late perhaps but never early), with the newest command it held; the kit
    answers a sample as it reads it. Its answer to sample k-d reached the plant before
    that step if it read sample k-d less than d - 1/2 steps later than the loop's best
    (:func:`lateness_s`; half a step of margin). A bridge must use a command for
    ``hold_steps`` steps (Limits.hold_steps): if none of the answers to samples k-1 ..
    k-hold_steps arrived in time (or those samples are missing), the plant may have had
    no fresh command, and falling back on the safe position is its duty: such samples
    are left out of the step responses.
    """
    stamp = np.asarray(stamp_ns, np.int64)
    n = len(stamp)
    out = np.zeros(n, bool)
    if n < 2:
        return out
    late = lateness_s(stamp, wall_ns)
    order = np.argsort(stamp, kind='stable')
    t = stamp[order]
    dt_ns = dt_s * 1e9
    for d in range(1, hold_steps + 1):
        want = stamp - int(round(d * dt_ns))
        at = np.clip(np.searchsorted(t, want), 0, n - 1)
        found = np.abs(t[at] - want) <= dt_ns / 2
        out |= found & (late[order[at]] < (d - 0.5) * dt_s)
    return out


class _Effort(NamedTuple):
    """The tested gear's samples: plant time and receive time (s), effort (N), in time."""

    t: np.ndarray
    wall: np.ndarray
    q: np.ndarray
    commanded: np.ndarray  # commanded_in_time, with the contract's hold_steps
    prompt: np.ndarray     # commanded_in_time, hold_steps 1: the previous answer in time


def _effort(c: Collected) -> _Effort:
    s = c.series.get(strut_topic(c.plan.gear))
    if s is None or not len(s) or c.t0_ns is None or s.values.ndim != 2 or \
            s.values.shape[1] < 3:
        none = np.zeros(0, bool)
        return _Effort(np.zeros(0), np.zeros(0), np.zeros(0), none, none)
    return _Effort((s.stamp_ns - c.t0_ns) * 1e-9, (s.wall_ns - s.wall_ns[0]) * 1e-9,
                   s.values[:, 2], commanded_in_time(s.stamp_ns, s.wall_ns, c.plan.dt_s,
                                                     c.plan.limits.hold_steps),
                   commanded_in_time(s.stamp_ns, s.wall_ns, c.plan.dt_s))


def kit_valve_topic(gear: str) -> str:
    """Return ``/conformance/gear/<gear>/valve_cmd``, where the kit's controllers publish."""
    return KIT_PREFIX + valve_topic(gear)


def settle_time(t_s: np.ndarray, ok: np.ndarray, start_s: float, end_s: float
                ) -> float | None:
    """Time after ``start_s`` from which ``ok`` holds on every sample up to ``end_s``.

    None if it never does (or the window holds no sample). Samples at or after ``end_s``
    are not considered.
    """
    inside = (t_s >= start_s) & (t_s < end_s)
    if not np.any(inside):
        return None
    t_in, ok_in = t_s[inside], ok[inside]
    if not ok_in[-1]:
        return None
    bad = np.flatnonzero(~ok_in)
    first = 0 if not len(bad) else bad[-1] + 1
    return float(t_in[first] - start_s)


def _response(c: Collected, e: _Effort, phase: str, sign: float, name: str) -> Check:
    lim = c.plan.limits
    start, end = c.plan.window(phase)
    expect = lim.force_sign * sign
    inside = (e.t >= start) & (e.t < end)
    t_in, q_in, on_in = e.t[inside], e.q[inside], e.commanded[inside]
    ok = expect * q_in >= lim.min_force_n
    sent = f'{"+" if sign > 0 else "-"}{c.plan.step_m * 1e3:g} mm'
    limit = (f'effort {"<= -" if expect < 0 else ">= +"}{lim.min_force_n:g} N within '
             f'{1e3 * lim.response_time_s:g} ms, then on >= {100 * lim.hold_fraction:g} % '
             'of the samples commanded in time to the end of the step')
    if not np.any(ok):
        got = f'median {np.median(q_in):.4g} N' if len(q_in) else 'no samples'
        return Check(name, False, f'{sent}: never followed ({got})', limit)
    first = int(np.argmax(ok))
    # The response is timed by the shortest of: plant time from the step; receive time
    # from the kit's first step command (its answer to the window's first sample); plant
    # time from the step the plant surely held the step command (the first window sample
    # whose predecessor, in the window, was answered in time). A stall of the loop as the
    # step begins delays the command, not the plant's response.
    bounds = [t_in[first] - start, max(0.0, e.wall[inside][first] - e.wall[inside][0])]
    sure = np.flatnonzero(e.prompt[inside] & (t_in - c.plan.dt_s >= start - c.plan.dt_s / 2))
    if len(sure) and sure[0] <= first:
        bounds.append(t_in[first] - (t_in[sure[0]] - c.plan.dt_s))
    after = float(min(bounds))
    counted = on_in[first:]
    n, total = int(np.sum(counted)), len(counted)
    if n < max(ON_TIME_MIN_SAMPLES, ON_TIME_MIN_SHARE * total):
        return Check(name, False, f'{sent}: {1e3 * after:.0f} ms, but only {n} of {total} '
                     'samples commanded in time, too few to judge the hold (the loop ran '
                     'late)', limit)
    held = float(np.mean(ok[first:][counted]))
    left_out = f' of the {n} commanded in time' if n < total else ''
    return Check(name, after <= lim.response_time_s and held >= lim.hold_fraction,
                 f'{sent}: {1e3 * after:.0f} ms, then held on {100 * held:.1f} %{left_out} '
                 f'(median {np.median(q_in[first:][counted]):.4g} N)', limit)


def _plus_magnitude(c: Collected, e: _Effort) -> float | None:
    """Median |effort| of the +step (the plus and hold phases, each after the response time)."""
    late = np.zeros(len(e.t), bool)
    for phase in ('plus', 'hold'):
        start, end = c.plan.window(phase)
        late |= (e.t >= start + c.plan.limits.response_time_s) & (e.t < end)
    late = e.q[late & e.commanded]
    return float(np.median(np.abs(late))) if len(late) else None


def _fallback(c: Collected, e: _Effort) -> Check:
    lim = c.plan.limits
    start, end = c.plan.window('loss')
    t, q = e.t, e.q
    mag = _plus_magnitude(c, e)
    tol = lim.zero_fraction * mag if mag else lim.min_force_n
    limit = (f'|effort| <= {tol:.4g} N ({100 * lim.zero_fraction:g} % of the step response) '
             f'within {1e3 * lim.fallback_time_s:g} ms, to the end of the loss')
    # The effort just before the loss: the hold phase's last samples commanded in time,
    # 0.1 s worth of them (more than 0.1 s of plant time if the loop ran late there).
    hold = q[(t >= c.plan.window('hold')[0]) & (t < start) & e.commanded][
        -max(1, int(round(0.1 / c.plan.dt_s))):]
    if not mag or mag < lim.min_force_n or not len(hold) or \
            np.median(np.abs(hold)) < lim.min_force_n:
        return Check('fallback when commands are lost', False,
                     'no effort before the loss to fall back from (the +step and hold '
                     'phases, samples commanded in time)', limit)
    after = settle_time(t, np.abs(q) <= tol, start, end)
    if after is None:
        inside = q[(t >= start) & (t < end)]
        got = f'last {inside[-1]:.4g} N' if len(inside) else 'no samples'
        return Check('fallback when commands are lost', False,
                     f'effort never went to ~0 N ({got}): commands held?', limit)
    return Check('fallback when commands are lost', after <= lim.fallback_time_s,
                 f'~0 N after {1e3 * after:.0f} ms', limit)


def _plant_statuses(c: Collected) -> list[Diagnostic]:
    return [d for d in c.diagnostics if not d.name.startswith(KIT_STATUS_PREFIXES)]


def _diagnostics(c: Collected) -> list[Check]:
    plant = _plant_statuses(c)
    names = sorted({d.name for d in plant})
    out = [Check('diagnostics published', bool(plant),
                 f'{len(plant)} statuses from {", ".join(names)}' if plant
                 else 'no status from the plant',
                 f'the plant publishes {DIAGNOSTICS} (about 1 Hz)')]
    start, end = c.plan.window('loss')
    lim = c.plan.limits.report_time_s
    t0 = c.t0_ns or 0
    from_level = WARN
    hit = [d for d in plant if d.level >= from_level
           and start <= (d.stamp_ns - t0) * 1e-9 <= end + lim]
    out.append(Check('command loss reported', bool(hit),
                     f'{hit[0].name}: level {hit[0].level} "{hit[0].message}" at '
                     f'{(hit[0].stamp_ns - t0) * 1e-9:.2f} s' if hit
                     else 'no WARN/ERROR status from the plant',
                     f'WARN or ERROR on {DIAGNOSTICS} between {start:g} s and '
                     f'{end + lim:g} s'))
    return out


def _imu(c: Collected) -> Check:
    """Check the airframe IMU (contract v1.1): optional; if published, paired, framed, +g."""
    name, limit = 'airframe IMU (v1.1, optional)', (
        f"optional; if published: an IMU sample of each strut sample's stamp on >= "
        f'{100 * IMU_PAIRED_MIN_SHARE:g} %, frame <gear>_attachment, median z within '
        f'{IMU_GRAVITY_TOLERANCE_M_PER_S2:g} m/s^2 of +g')
    seen = {g: c.series.get(imu_topic(g), Series.empty(1)) for g in GEARS}
    if not any(len(s) or s.malformed for s in seen.values()):
        return Check(name, True, 'not published: laws that need the IMU (needs_imu) will '
                     'command the safe position', limit)
    parts, ok = [], True
    for g, s in seen.items():
        strut = c.series.get(strut_topic(g), Series.empty(3)).stamp_ns
        paired = np.isin(strut, s.stamp_ns).mean() if len(strut) else 0.0
        z = float(np.median(s.values[:, 0])) if len(s) else math.nan
        good = (paired >= IMU_PAIRED_MIN_SHARE and not s.malformed
                and abs(z - STANDARD_GRAVITY_M_PER_S2) <= IMU_GRAVITY_TOLERANCE_M_PER_S2)
        ok &= bool(good)
        parts.append(f'{g}: {100 * paired:.1f} % paired, median z {z:.3g} m/s^2'
                     + (f', {s.malformed} not in {imu_frame(g)}' if s.malformed else ''))
    return Check(name, ok, '; '.join(parts), limit)


def check(c: Collected) -> Report:
    """Run every check on one run's record; return the report (named checks, in order)."""
    checks: list[Check] = []
    for topic in PLANT_TOPICS:
        checks += _types(c, topic)
    checks += [_fields(c), _increasing(c), _grid(c)]
    checks += _rate(c)
    checks += [_real_time(c), _finite(c)]
    effort = _effort(c)
    checks.append(_response(c, effort, 'plus', +1.0, 'response to a +valve step'))
    checks.append(_response(c, effort, 'minus', -1.0, 'response to a -valve step'))
    checks.append(_fallback(c, effort))
    checks.append(_response(c, effort, 'recover', +1.0, 'recovery when commands return'))
    checks += _diagnostics(c)
    checks.append(_imu(c))
    return Report(tuple(checks))


__all__ = ['Check', 'Collected', 'Collector', 'Diagnostic', 'KIT_PREFIX', 'KIT_STATUS_PREFIXES',
           'MEASURED_TOPICS', 'PLANT_TOPICS', 'Report', 'Series', 'check', 'commanded_in_time',
           'kit_backlog_s', 'kit_valve_topic', 'lag_drift_s', 'lateness_s', 'settle_time']


#: Wall seconds without a tested-gear sample, once started, after which the kit stops.
STALL_S = 5.0


def stop_reason(plan: Plan, startup_timeout_s: float, running_s: float,
                since_sample_s: float | None, ready: bool, deaf: list[str],
                last_t_s: float) -> str | None:
    """Return why the kit's node stops now (its note), or None to go on.

    ``running_s``: wall time since the node started; ``since_sample_s``: since the last
    sample of the tested gear (None: none yet); ``ready``: the loop is closed; ``deaf``: the
    gears whose valve topic nobody subscribes to.
    """
    late = running_s > startup_timeout_s
    if since_sample_s is None and late:
        return (f'no sample on {strut_topic(plan.gear)} within {startup_timeout_s:g} s')
    if not ready and late:
        return (f'loop not closed within {startup_timeout_s:g} s: '
                + (f'nobody subscribes to {", ".join(map(valve_topic, deaf))}'
                   if deaf else 'a controller does not publish'))
    if since_sample_s is not None and since_sample_s > STALL_S:
        return (f'{strut_topic(plan.gear)} stopped for {STALL_S:g} s at {last_t_s:.2f} s of '
                'plant time')
    return None


def write_record(path: str, collected: Collected) -> str | None:
    """Write ``collected`` to ``path`` (``numpy.savez``); return None, or why it was not.

    The file is created (mode ``xb``): one that exists already is left alone, and a
    half-written one is removed.
    """
    import os

    try:
        with open(path, 'xb') as fh:
            try:
                np.savez(fh, **collected.to_arrays())
            except BaseException:
                os.unlink(path)
                raise
    except FileExistsError:
        return f'{path} exists; the record never overwrites a file, it was not written'
    except OSError as exc:
        return f'cannot write the record to {path}: {exc.strerror or exc}'
    return None
