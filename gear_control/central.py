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

"""One law for the three gears at once, in the same safety layer as a gear's law (pure).

A centralised law (the ``lqr``) or any law's bank takes the three gears' samples of one
stamp together and returns the three spool commands. :class:`CentralSafety` gives each
gear its own :class:`~gear_control.safety.SafeController` (its checks, faults, recovery
and reports, as a controller node of one gear has), each driving a view of the one law:
when the first gear's controller asks for its command, the law is stepped once on the
whole sample, and every gear gets its element. The law needs every gear: a step in which
one gear's sample is bad (or, for a law that needs it, has no IMU sample) puts that gear at
the safe position as usual and the others too, as a ``law_error`` naming the gear; a
duplicate step is not stepped twice.
"""

from __future__ import annotations

from typing import Any, Sequence

from gear_control.errors import LawError
from gear_control.law import StrutSample
from gear_control.safety import Decision, SafeController, SafetyParams
from gear_hil.base.gears import GEARS
import numpy as np


class _GearView:
    """What one gear's SafeController sees of the central law: its element of the step."""

    shape = ()

    def __init__(self, owner: CentralSafety, index: int):
        self.owner, self.index = owner, index
        self.needs_imu = owner.needs_imu

    def reset(self) -> None:
        """Reset the central law (a fault of any gear: the law needs them all)."""
        self.owner.bank.reset()
        self.owner.reset_terms()

    def update(self, sample: StrutSample) -> float:
        """Return this gear's command of the current step (the law stepped once per step)."""
        return self.owner.command(self.index)

    def terms(self) -> dict[str, Any]:
        """Return the law's terms for this gear: its element of each per-gear term."""
        out = {}
        for name, value in self.owner.terms().items():
            out[name] = value[..., self.index] if value.ndim and value.shape[-1] == len(
                GEARS) else value
        return out


class CentralSafety:
    """Three gears' safety layers around one law on arrays of shape (3,).

    Parameters
    ----------
    bank
        ``reset()`` and ``update(StrutSample of (3,) arrays) -> (3,)`` spool commands:
        a centralised law, or any law's bank (``LawSpec.bank(params, dt_s, None)``).
    params, dt_s, limit_m, passive
        As for :class:`~gear_control.safety.SafeController`, for every gear.

    """

    def __init__(self, bank, params: SafetyParams, *, dt_s: float, limit_m: float,
                 passive: bool = False):
        if not all(callable(getattr(bank, m, None)) for m in ('update', 'reset')):
            raise TypeError(f'bank must have reset() and update(sample), got {bank!r}')
        self.bank = bank
        self.needs_imu = bool(getattr(bank, 'needs_imu', False))
        self.gears = [SafeController(_GearView(self, i), params, dt_s=dt_s, limit_m=limit_m,
                                     passive=passive) for i in range(len(GEARS))]
        self._step: tuple[int, Sequence] | None = None
        self._commands: np.ndarray | None = None
        self._error: Exception | None = None
        self._terms: tuple[int, dict[str, np.ndarray]] | None = None  # (steps, terms)
        self.steps = 0  # law updates

    def sample(self, t_ns: int, values: Sequence[Sequence[float]], now_ns: int
               ) -> list[Decision]:
        """Decide the three gears' answers to the step of ``t_ns``.

        ``values`` holds each gear's (s, s_dot, Q, a) in :data:`GEARS` order (NaN where
        missing).
        """
        if len(values) != len(GEARS) or any(len(v) != 4 for v in values):
            raise ValueError('values must be (s, s_dot, Q, a) for each of the three gears')
        self._step, self._commands, self._error = (t_ns, values), None, None
        return [g.sample(t_ns, v[0], v[1], now_ns, v[2], v[3])
                for g, v in zip(self.gears, values)]

    def check(self, now_ns: int) -> list[Decision]:
        """Decide, per gear, whether the data has gone stale (real time)."""
        return [g.check(now_ns) for g in self.gears]

    def end_of_data(self, n_steps: int) -> None:
        """Disarm every gear's stale check (the plant's run is over)."""
        for g in self.gears:
            g.end_of_data(n_steps)

    def terms(self) -> dict[str, np.ndarray]:
        """Return the law's terms as arrays ({} without), asking it once per step.

        The three gears' controller states share them: the law is asked once per law
        update (and before the first, for the names), not once per gear.
        """
        if self._terms is None or self._terms[0] != self.steps:
            terms = getattr(self.bank, 'terms', None)
            got = {} if terms is None else terms()
            self._terms = self.steps, {n: np.asarray(v) for n, v in dict(got or {}).items()}
        return self._terms[1]

    def reset_terms(self) -> None:
        """Forget the cached terms (the law was reset)."""
        self._terms = None

    def command(self, index: int) -> float:
        """Return gear ``index``'s command of the current step; step the law the first time."""
        if self._commands is None and self._error is None:
            self._command_step()
        if self._error is not None:
            raise self._error
        return float(self._commands[index])

    def _command_step(self) -> None:
        t_ns, values = self._step
        bad = [GEARS[i] for i, (g, v) in enumerate(zip(self.gears, values))
               if not g.usable(v[0], v[1], v[3])]
        if bad:
            self._error = LawError(f'no usable sample of {", ".join(bad)}: the law needs '
                                   'every gear')
            return
        s, s_dot, q, a = (np.array(col, dtype=float) for col in zip(*values))
        try:
            out = np.asarray(self.bank.update(StrutSample(t_ns, s, s_dot, q, a)), dtype=float)
        except Exception as exc:  # the law's failure: each gear's law_error fault
            self._error = exc
            return
        self.steps += 1
        if out.shape != (len(GEARS),):
            self._error = LawError(f'the law returned shape {out.shape}, not (3,)')
            return
        self._commands = out
