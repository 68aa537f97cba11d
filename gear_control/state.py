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

"""A controller's state after each answer: its law's terms as one fixed list of numbers (pure).

What ``/gear/<gear>/controller_state`` carries (contract v1.2, docs/interfaces.md): the
names are fixed for a law, taken once from its ``terms()`` (:class:`~gear_control.law.ControlLaw`)
when the controller starts, then the safety layer's own three:

- ``command_m``: the spool command the controller published (m), whatever decided it;
- ``safe_position``: 1 when the safety layer, not the law, decided the command (a fault,
  recovery, a passive gear), else 0;
- ``saturated`` (unless the law reports it itself): 1 when the command is at the valve
  limit, else 0.

A law without ``terms()`` (or one whose ``terms()`` fails) gets these three alone. A law
may name a term ``saturated`` (the PID does: its own flag replaces the safety layer's),
but not ``command_m`` or ``safe_position``, nor one name twice: the controller refuses
to start (:class:`TermNameError`, a :class:`~gear_control.errors.LawError`). Each
value is a float: a bool is 1.0 or 0.0, a term the law did not give this time is NaN, and
the law's terms are NaN whenever the safety layer decided the command (the law did not run).
"""

from __future__ import annotations

import math
from typing import Any

from gear_control.errors import LawError
from gear_control.safety import Decision, OK
from gear_hil.base.errors import ParameterError

#: The safety layer's names, after the law's.
SAFETY_TERMS = ('command_m', 'safe_position')
SATURATED = 'saturated'


class TermNameError(LawError, ParameterError):
    """A law's term names clash: a LawError, and a bad ``controller`` parameter.

    Being both, a controller node refuses to start in one line (``invalid parameter
    controller: ...``, exit 2) and ``gear-hil`` says ``--controller: ...``.
    """

    def __init__(self, message: str):
        ParameterError.__init__(self, 'controller', message)


def _terms_of(law) -> dict[str, Any] | None:
    terms = getattr(law, 'terms', None)
    if not callable(terms):
        return None
    try:
        out = terms()
        return dict(out) if out is not None else None
    except Exception:  # a user's law whose terms() fails: the safety layer's view only
        return None


def _number(value) -> float:
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan


class ControllerState:
    """The names and, after each decision, the values of one gear's controller state.

    Parameters
    ----------
    safe
        The gear's :class:`~gear_control.safety.SafeController`; its ``law`` is asked for
        its term names now (its ``terms()`` before the first update).

    Raises
    ------
    TermNameError
        (a LawError) One line: a term of the law is named as one of the safety layer's
        (:data:`SAFETY_TERMS`), or two of its terms have the same name.

    """

    def __init__(self, safe):
        self.safe = safe
        first = _terms_of(safe.law)
        self.law_names: tuple[str, ...] = tuple(str(n) for n in first) if first else ()
        taken = [n for n in SAFETY_TERMS if n in self.law_names]
        if taken:
            raise TermNameError(f'the law names a term {taken[0]!r}, a name the safety layer '
                                f'uses ({", ".join(SAFETY_TERMS)}): rename it in its terms()')
        twice = sorted({n for n in self.law_names if self.law_names.count(n) > 1})
        if twice:
            raise TermNameError(f'the law names two terms {twice[0]!r} (its terms() as '
                                'strings)')
        extra = () if SATURATED in self.law_names else (SATURATED,)
        #: Every name, in message order.
        self.names: tuple[str, ...] = self.law_names + SAFETY_TERMS + extra
        self._nan = (math.nan,) * len(self.law_names)

    def values(self, d: Decision) -> tuple[float, ...]:
        """Return the values for decision ``d`` (one with a command), in :attr:`names` order."""
        safe = self.safe
        command = float(d.command_m)
        by_law = d.condition == OK and not safe.passive
        law = self._nan
        if by_law and self.law_names:
            terms = _terms_of(safe.law)
            if terms is not None:
                law = tuple(_number(terms.get(n, math.nan)) for n in self.law_names)
        out = law + (command, 0.0 if by_law else 1.0)
        if len(self.names) > len(out):  # the law does not say: at the valve limit
            out += (1.0 if abs(command) >= safe.limit_m else 0.0,)
        return out
