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

"""Live tuning of a running law: what may change, the change validated, then applied (pure).

A law class names the parameters that may change while it runs in ``LIVE`` (dotted names
of its ``Params`` fields: ``('gains.kp', 'output_limit_m')``) and implements
``retune(params) -> commit``: it checks the new parameters against the running law and
computes what they need, raising :class:`~gear_control.errors.LawError` to refuse them
(nothing changed), and returns a function that commits them, which only assigns: the next
update runs with them from its state as it is (each built-in law says what carries over
and what acts at once). A bank's ``retune`` takes one set per gear. A law without
``LIVE`` (or without ``retune``) has none. Any other exception of a law's ``retune`` is a
refusal too (its type and message), so a user law's bug cannot stop the node.

:class:`LiveLaw` is what a controller node holds: :meth:`LiveLaw.prepare` validates a set
of changes exactly as a params file is validated (the same dataclass validation, from
:func:`~gear_hil.base.params.from_mapping`) and asks the law; :meth:`LiveLaw.apply`
commits them, all or none.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Mapping, Sequence

from gear_control.errors import LawError
from gear_control.laws import LawSpec
from gear_hil.base.errors import ParameterError
from gear_hil.base.gears import GEARS
from gear_hil.base.params import from_mapping, nested, Params


def live_fields(law_class: type) -> tuple[str, ...]:
    """Return the live parameters of ``law_class`` (its ``LIVE``; none without ``retune``)."""
    if not callable(getattr(law_class, 'retune', None)):
        return ()
    return tuple(getattr(law_class, 'LIVE', ()))


def spec_live_fields(spec: LawSpec) -> tuple[str, ...]:
    """Return the live parameters of ``spec``'s three-gear parameters (``nose.gains.kp``...).

    A centralised law's are its own; a per-gear law's are each gear's section of them.
    """
    fields_ = live_fields(spec.law_class)
    if spec.centralised:
        return fields_
    return tuple(f'{gear}.{name}' for gear in GEARS for name in fields_)


def value_at(params: Params, dotted: str) -> Any:
    """Return the field ``dotted`` (``gains.kp``) of ``params``."""
    value = params
    for part in dotted.split('.'):
        value = getattr(value, part)
    return value


@dataclass(frozen=True)
class Change:
    """A validated change, ready to commit: the new parameters and what differs."""

    params: Params
    values: dict[str, Any]
    previous: dict[str, Any]
    commit: Callable[[], None]

    def summary(self) -> str:
        """Return ``name: old -> new, ...`` (one line)."""
        return ', '.join(f'{name}: {self.previous[name]!r} -> {value!r}'
                         for name, value in self.values.items())


class LiveLaw:
    """A running law's live parameters: validate a change, then apply it at the next sample.

    Parameters
    ----------
    law
        The running law (or bank), with ``retune``.
    params : Params
        Its parameters as the node declared them (a gear's, or the three gears').
    live : sequence of str
        The live fields of ``params`` (dotted).
    prefix : str
        The ROS parameter prefix of ``params`` (``pid.``, ``law.``).
    to_law : callable, optional
        Turns ``params`` into what ``law.retune`` takes (a bank: one set per gear).
    on_commit : callable, optional
        Called with the new parameters after each commit (e.g. a new command limit).

    """

    def __init__(self, law, params: Params, live: Sequence[str], prefix: str = '',
                 to_law: Callable[[Params], Any] | None = None,
                 on_commit: Callable[[Params], None] | None = None):
        self.law = law
        self.params = params
        self.prefix = prefix
        self.live = tuple(live)
        self._to_law = to_law or (lambda p: p)
        self._on_commit = on_commit

    @property
    def names(self) -> tuple[str, ...]:
        """Return the ROS names of the live parameters (prefix and field)."""
        return tuple(self.prefix + name for name in self.live)

    def prepare(self, changes: Mapping[str, Any]) -> Change:
        """Validate ``changes`` ({full name: value}) against the running law.

        Raises
        ------
        ParameterError
            One line naming the parameter: not a live one, a value its dataclass refuses
            (type, range, choices, cross-field checks), or one the law refuses (its
            LawError or ValueError; any other exception of its ``retune`` as
            ``TypeName: message``). Nothing has changed then.

        """
        fields_ = {}
        for name, value in changes.items():
            field = name[len(self.prefix):] if name.startswith(self.prefix) else None
            if field not in self.live:
                raise ParameterError(name, 'cannot change while the node runs (read-only; '
                                     f'live: {", ".join(self.names) or "none"})')
            fields_[field] = value
        try:
            new = from_mapping(type(self.params), nested(fields_), base=self.params)
        except ParameterError as exc:
            raise ParameterError(self.prefix + exc.field, exc.reason) from None
        try:
            commit = self.law.retune(self._to_law(new))
        except (LawError, ValueError) as exc:
            raise ParameterError(self.prefix + next(iter(fields_)), str(exc)) from None
        except Exception as exc:  # a user law's bug: a refusal, not the node's end
            raise ParameterError(self.prefix + next(iter(fields_)),
                                 f'retune raised {type(exc).__name__}: {exc}') from None
        values = {self.prefix + f: value_at(new, f) for f in fields_}
        previous = {self.prefix + f: value_at(self.params, f) for f in fields_}
        return Change(new, values, previous, commit)

    def apply(self, change: Change) -> None:
        """Commit ``change`` (from :meth:`prepare`): the next sample runs with it.

        Raises
        ------
        Exception
            Whatever the law's commit (or ``on_commit``) raised. A commit only assigns,
            so the built-in laws' never do; a user law's may have assigned part of the
            change. :attr:`params` is then the new parameters if the law's commit
            returned (``on_commit`` failed), else still the old ones.

        """
        change.commit()
        self.params = change.params
        if self._on_commit is not None:
            self._on_commit(change.params)
