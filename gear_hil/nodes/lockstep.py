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

"""Lockstep bookkeeping (pure): which inputs of step k have arrived.

The plant advances step k only when it holds the runway excitation and every gear's valve
command for t_k. Messages may arrive in any order and ahead of time; duplicates and stale
messages are counted and ignored.

A gear whose controller stopped answering can be made *passive* (:meth:`StepGate.
set_passive`) at step k: the gate then stops waiting for it and :meth:`StepGate.take`
gives the safe position for it, unless its command for that step did arrive. Its first
command for step k or later, even one too late to be used, shows the controller alive and
takes the gear back (``resumed``): from then on the gate waits for it again.

A step that waits too long (wall time, measured by the node) ends the run if its runway
sample is missing: there is no safe excitation (:meth:`PlantInputs.watchdog`).
"""

from __future__ import annotations

from dataclasses import dataclass

from gear_hil.contract.topics import ERROR, SAFE_VALVE_M
from gear_hil.nodes.command_guard import (CommandGuard, GuardedCommands, running_status, Status,
                                          timeout_steps)
import numpy as np


class StepGate:
    """Inputs of each step, keyed by step index."""

    def __init__(self, n_gears: int = 3, start_step: int = 0):
        self.n_gears = n_gears
        self._runway: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        self._commands: dict[int, dict[int, float]] = {}
        self.next_step = start_step
        self.duplicates = 0
        self.stale = 0
        self.passive: dict[int, int] = {}   # gear -> the step it became passive at
        self.resumed = 0

    def _fresh(self, k: int) -> bool:
        if k < self.next_step:
            self.stale += 1
            return False
        return True

    def add_runway(self, k: int, elevation_m, rate_m_per_s) -> None:
        """Record the runway sample of step k."""
        if not self._fresh(k):
            return
        if k in self._runway:
            self.duplicates += 1
            return
        self._runway[k] = (np.asarray(elevation_m, float), np.asarray(rate_m_per_s, float))

    def add_command(self, gear_index: int, k: int, spool_m: float) -> bool:
        """Record gear ``gear_index``'s valve command for step k; True if it resumed a gear."""
        resumed = k >= self.passive.get(gear_index, k + 1)
        if resumed:
            del self.passive[gear_index]
            self.resumed += 1
        if not self._fresh(k):
            return resumed
        cmds = self._commands.setdefault(k, {})
        if gear_index in cmds:
            self.duplicates += 1
            return resumed
        cmds[gear_index] = float(spool_m)
        return resumed

    def set_passive(self, gear_index: int) -> None:
        """Stop waiting for gear ``gear_index``: the safe position until it answers again."""
        self.passive.setdefault(gear_index, self.next_step)

    def missing_commands(self) -> list[int]:
        """Gears (not passive) whose command for :attr:`next_step` has not arrived."""
        have = self._commands.get(self.next_step, {})
        return [i for i in range(self.n_gears) if i not in have and i not in self.passive]

    def overdue(self, waited_s: float, timeout_s: float) -> list[int]:
        """Gears still missing after :attr:`next_step` waited ``waited_s`` > ``timeout_s``."""
        return self.missing_commands() if waited_s > timeout_s else []

    def absent(self) -> list[int]:
        """Passive gears without a command for :attr:`next_step` (given the safe position)."""
        have = self._commands.get(self.next_step, {})
        return sorted(i for i in self.passive if i not in have)

    def has_runway(self) -> bool:
        """Return True when the runway sample of :attr:`next_step` is here."""
        return self.next_step in self._runway

    def ready(self) -> bool:
        """Return True when every input of :attr:`next_step` is here."""
        return self.has_runway() and not self.missing_commands()

    def missing(self) -> list[str]:
        """Names of what :attr:`next_step` still waits for."""
        out = [] if self.has_runway() else ['runway']
        have = self._commands.get(self.next_step, {})
        return out + [f'command {i}' for i in range(self.n_gears)
                      if i not in have and i not in self.passive]

    def take(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Pop the inputs of :attr:`next_step` (elevation, rate, commands) and move on."""
        if not self.ready():
            raise RuntimeError(f'step {self.next_step} is not ready: waits for '
                               f'{", ".join(self.missing())}')
        k = self.next_step
        elevation, rate = self._runway.pop(k)
        cmds = self._commands.pop(k, {})
        self.next_step += 1
        safe = SAFE_VALVE_M
        return elevation, rate, np.array([cmds.get(i, safe) for i in range(self.n_gears)])

    def pop_runway(self, k: int) -> tuple[np.ndarray, np.ndarray] | None:
        """Real time: pop step k's runway sample (None if it has not arrived), drop older."""
        for old in [j for j in self._runway if j < k]:
            del self._runway[old]
        self.next_step = k + 1
        return self._runway.pop(k, None)


def controller_loss_message(gears, k: int, dt_s: float, timeout_s: float) -> str:
    """Return the ERROR line of a lockstep controller timeout, naming the gears and step."""
    names = ', '.join(gears)
    return (f'no valve command from pid for gear{"s" if len(gears) > 1 else ""} {names} at '
            f'step {k} (t = {k * dt_s:.6g} s) within {timeout_s:g} s')


def runway_loss_message(k: int, dt_s: float, timeout_s: float) -> str:
    """Return the ERROR line of a lockstep runway timeout, naming the step."""
    return (f'no runway sample from runway_node at step {k} (t = {k * dt_s:.6g} s) '
            f'within {timeout_s:g} s')


@dataclass(frozen=True)
class StepInputs:
    """What the plant applies at one step: runway sample and guarded valve commands."""

    step: int
    elevation_m: np.ndarray
    rate_m_per_s: np.ndarray
    commands: GuardedCommands
    runway_held: bool = False     # real time: the sample had not arrived, the last one held
    command_age_steps: int = 0    # real time: age of the oldest gear's newest command


class PlantInputs:
    """The plant's inputs in either timing mode, every valve command through the guard.

    Lockstep: :meth:`take` gives step k once all its inputs are in the :class:`StepGate`.
    Real time: :meth:`take_at` gives step k on the wall clock, whatever has arrived.
    """

    def __init__(self, n_gears: int, dt_s: float, command_timeout_s: float, limit_m: float,
                 realtime: bool, start_step: int = 0):
        self.realtime = realtime
        self.gate = StepGate(n_gears, start_step)
        self.guard = CommandGuard(n_gears, timeout_steps(command_timeout_s, dt_s), limit_m,
                                  start_step=start_step)
        self._runway = (np.zeros(n_gears), np.zeros(n_gears))
        self.malformed = 0  # messages that break the contract (wrong names or lengths)

    def add_malformed(self) -> bool:
        """Count a malformed message (dropped, or a non-finite command); True if the first."""
        self.malformed += 1
        return self.malformed == 1

    def add_runway(self, k: int, elevation_m, rate_m_per_s) -> None:
        """Record the runway sample of step k."""
        self.gate.add_runway(k, elevation_m, rate_m_per_s)

    def add_command(self, gear_index: int, k: int, spool_m: float) -> bool:
        """Record a valve command; True if it takes a passive gear (lockstep) back."""
        if self.realtime:
            self.guard.update(gear_index, k, spool_m)
            return False
        return self.gate.add_command(gear_index, k, spool_m)

    def controller_loss(self, waited_s: float, timeout_s: float, passive: bool, gears,
                        dt_s: float) -> Status | None:
        """Lockstep: report gears whose command step k waited more than ``timeout_s`` for.

        Returns None if there is none, else the ERROR report naming them (its ``log``: the
        one log line). ``passive`` makes them passive (the safe position, the run goes
        on); otherwise the run is to end.
        """
        lost = [] if self.realtime else self.gate.overdue(waited_s, timeout_s)
        if not lost:
            return None
        k, names = self.gate.next_step, [gears[i] for i in lost]
        text = controller_loss_message(names, k, dt_s, timeout_s)
        for i in lost if passive else ():
            self.gate.set_passive(i)
        return Status(ERROR, text, {'step': k, 'lost': ' '.join(names)},
                      text + ('; that gear is passive from now on' if passive else ''))

    def runway_loss(self, waited_s: float, timeout_s: float, dt_s: float) -> Status | None:
        """Lockstep: the ERROR report if step k waited more than ``timeout_s`` for its runway.

        There is no safe excitation to go on with: the run is to end.
        """
        k = self.gate.next_step
        if self.realtime or waited_s <= timeout_s or self.gate.has_runway():
            return None
        text = runway_loss_message(k, dt_s, timeout_s)
        return Status(ERROR, text, {'step': k, 'lost': 'runway'}, text)

    def watchdog(self, waited_s: float, timeout_s: float, passive: bool, gears,
                 dt_s: float) -> tuple[Status, bool] | None:
        """Lockstep: (report, end the run) if step k waited too long for an input, else None.

        A missing runway sample ends the run (:meth:`runway_loss`), and is the one report
        then; otherwise missing commands are a :meth:`controller_loss`, which ends the run
        unless ``passive``.
        """
        if (loss := self.runway_loss(waited_s, timeout_s, dt_s)) is not None:
            return loss, True
        if (loss := self.controller_loss(waited_s, timeout_s, passive, gears, dt_s)):
            return loss, not passive
        return None

    def status(self, gears, values: dict, timing: dict) -> Status:
        """Return the periodic /diagnostics report: values, gate and guard counters, timing."""
        values = {**values, 'duplicates': self.gate.duplicates, 'stale': self.gate.stale}
        if self.gate.resumed:
            values['resumed'] = self.gate.resumed
        if self.malformed:
            values['malformed'] = self.malformed
        return running_status(self.guard, gears, values, timing)

    def take(self) -> StepInputs | None:
        """Lockstep: the inputs of the next step if all are here, else None."""
        if self.realtime or not self.gate.ready():
            return None
        lost, k = self.gate.absent(), self.gate.next_step
        elevation, rate, cmd = self.gate.take()
        return StepInputs(k, elevation, rate, self.guard.check(k, cmd, lost))

    def take_at(self, k: int) -> StepInputs:
        """Real time: the inputs of step k (the last runway sample if k's is missing)."""
        commands = self.guard.select(k)
        sample = self.gate.pop_runway(k)
        held = sample is None
        self._runway = self._runway if held else sample
        return StepInputs(k, *self._runway, commands, held,
                          k - int(self.guard.latest_step.min()))
