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

"""Plant-side valve-command guard (pure): the safe position for a command it cannot trust.

A real gear must stay safe when its controller misbehaves. Before each step the plant
passes the commands it holds through :class:`CommandGuard`; a gear's command is replaced
by the valve's safe position (neutral, l = 0 m: the passive gear) when it is

- ``missing``: no command has arrived yet (real time). Start-up is like this, so it is
  reported only once it has lasted longer than ``timeout_steps`` steps;
- ``stale``: real time, the newest command is stamped more than ``timeout_steps`` steps
  before the step being taken (a late command is a stale one);
- ``non_finite``: NaN or +/-Inf (both modes);
- ``lost``: lockstep, the gear's controller timed out and the gear is passive.

Each replacement is counted per gear and cause. A gear's entry into or exit from the
fallback is a :class:`Transition`, reported at once by the node. Commands beyond the
spool travel are applied (the valve clips them) and counted as ``clipped``. Real time
keeps the newest command by stamp; one stamped more than ``timeout_steps`` ahead of the
next step is counted as ``future`` and ignored (a bad stamp must not pin the gear).
"""

from __future__ import annotations

from dataclasses import dataclass
import math

from gear_hil.contract.topics import ERROR, OK, SAFE_VALVE_M, WARN
import numpy as np

CAUSES = ('missing', 'stale', 'non_finite', 'lost')


@dataclass(frozen=True)
class Transition:
    """A gear entering (``cause`` one of CAUSES) or leaving (``cause`` None) the fallback."""

    gear_index: int
    step: int
    cause: str | None


@dataclass(frozen=True)
class GuardedCommands:
    """The commands to apply at one step, and what the guard did."""

    commands_m: np.ndarray
    causes: tuple[str | None, ...]        # per gear: None (applied as sent) or a cause
    transitions: tuple[Transition, ...]


def timeout_steps(timeout_s: float, dt_s: float) -> int:
    """Whole steps a command may age before it is stale: floor(timeout_s / dt_s)."""
    if not (timeout_s >= 0.0 and dt_s > 0.0):
        raise ValueError(f'need timeout_s >= 0 and dt_s > 0, got {timeout_s!r}, {dt_s!r}')
    return int(math.floor(timeout_s / dt_s + 1e-9))


class CommandGuard:
    """Newest command per gear, the fallback decision, and the counters."""

    def __init__(self, n_gears: int, timeout_steps: int, limit_m: float,
                 start_step: int = 0):
        if timeout_steps < 0 or not limit_m > 0.0:
            raise ValueError(f'need timeout_steps >= 0 and limit_m > 0, got '
                             f'{timeout_steps!r}, {limit_m!r}')
        self.n_gears, self.timeout_steps, self.limit_m = n_gears, timeout_steps, limit_m
        self.latest_m = np.full(n_gears, SAFE_VALVE_M)
        self.latest_step = np.full(n_gears, -1)     # -1: none yet
        self.counts = {c: np.zeros(n_gears, dtype=int)
                       for c in (*CAUSES, 'clipped', 'future')}
        self.state: list[str | None] = [None] * n_gears  # the cause reported, per gear
        self.entries = 0                                  # transitions into the fallback
        self.step = start_step  # the step last taken

    def update(self, gear_index: int, k: int, spool_m: float) -> bool:
        """Real time: keep gear ``gear_index``'s command for step k if it is the newest."""
        if k > self.step + 1 + self.timeout_steps:  # the next sample's answer is k + 1
            self.counts['future'][gear_index] += 1
            return False
        if k <= self.latest_step[gear_index]:
            return False
        self.latest_m[gear_index], self.latest_step[gear_index] = spool_m, k
        return True

    def select(self, k: int) -> GuardedCommands:
        """Real time: the commands to apply at step k (newest per gear, or the safe one)."""
        self.step = k
        causes = []
        for i in range(self.n_gears):
            if self.latest_step[i] < 0:
                causes.append('missing')
            elif k - self.latest_step[i] > self.timeout_steps:
                causes.append('stale')
            else:
                causes.append(None)
        return self._apply(k, self.latest_m, causes)

    def check(self, k: int, commands_m, lost=()) -> GuardedCommands:
        """Lockstep: step k's commands as received, non-finite ones and ``lost`` gears safe."""
        self.step = k
        causes = ['lost' if i in lost else None for i in range(self.n_gears)]
        return self._apply(k, np.asarray(commands_m, float), causes)

    def _apply(self, k: int, commands: np.ndarray, causes: list) -> GuardedCommands:
        out = commands.astype(float)
        for i in range(self.n_gears):
            if causes[i] is None and not math.isfinite(out[i]):
                causes[i] = 'non_finite'
            if causes[i] is not None:
                out[i] = SAFE_VALVE_M
                self.counts[causes[i]][i] += 1
            elif abs(out[i]) > self.limit_m:
                self.counts['clipped'][i] += 1
        moved = []
        for i, cause in enumerate(causes):
            if cause == 'missing' and self.counts['missing'][i] <= self.timeout_steps:
                cause = None  # start-up grace: not yet reported (the safe position all the same)
            was = self.state[i]
            if cause != was:
                moved.append(Transition(i, k, cause))
                self.entries += cause is not None
            self.state[i] = cause
        return GuardedCommands(out, tuple(causes), tuple(moved))

    @property
    def in_fallback(self) -> list[int]:
        """Gears reported at the safe position at the last step."""
        return [i for i, c in enumerate(self.state) if c is not None]

    def values(self, gears) -> dict[str, int]:
        """Counters for /diagnostics: ``<cause>_<gear>`` for every nonzero count."""
        return {f'{c}_{g}': int(n[i]) for c, n in self.counts.items()
                for i, g in enumerate(gears) if n[i]}

    def total_fallbacks(self, causes=CAUSES) -> int:
        """Return how many gear-steps were driven at the safe position so far (for causes)."""
        return int(sum(self.counts[c].sum() for c in causes))


@dataclass(frozen=True)
class Status:
    """One plant_node /diagnostics status, and the log line that goes with it (or '')."""

    level: int
    message: str
    values: dict
    log: str = ''


def transition_status(tr: Transition, gears, dt_s: float) -> Status:
    """Return the report of a gear entering (ERROR) or leaving (OK) the safe position."""
    g = gears[tr.gear_index]
    if tr.cause is None:
        return Status(OK, f'{g}: valve commands applied again', {'gear': g, 'step': tr.step})
    return Status(ERROR, f'{g}: {tr.cause} valve command, safe position',
                  {'gear': g, 'step': tr.step, 'cause': tr.cause},
                  f'gear {g} at the safe position from step {tr.step} '
                  f'(t = {tr.step * dt_s:.6g} s): {tr.cause} valve command')


def running_status(guard: CommandGuard, gears, values: dict, timing: dict) -> Status:
    """Return the periodic report, with ``values``, real-time timing and the counters.

    ERROR while a gear is reported at the safe position, WARN if one was (or a real-time
    step was late), else OK. The start-up grace of ``missing`` is no warning.
    """
    safe = [gears[i] for i in guard.in_fallback]
    late = timing.get('late_steps', 0) > 0
    values = {**values, **{k: f'{v:.6g}' for k, v in timing.items()}, **guard.values(gears)}
    if safe:
        return Status(ERROR, f'running; safe position: {" ".join(safe)}', values)
    return Status(WARN if late or guard.entries else OK, 'running', values)
