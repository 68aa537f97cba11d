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

"""Finding a control law by name: the built-in laws, ``module:Class`` and entry points.

:func:`load_law` takes

- a built-in name (:data:`BUILTIN`): ``pid``, ``skyhook``, ``compensated-skyhook``,
  ``lqr``;
- ``package.module:Class``, a class importable on the Python path;
- the name of an entry point in the group :data:`ENTRY_POINT_GROUP` of an installed
  package (``[project.entry-points."gear_hil.controllers"] my-law = "my_pkg.laws:MyLaw"``).

and returns a :class:`LawSpec`: the class, its three-gear parameter type and the builders.

A law is per gear (one object per gear, its parameters in per-gear sections) unless its
class sets ``centralised = True``: then it is one object for the three gears, built as
``Law(params, dt_s, batch)`` from one flat set of parameters (its ``Params``), and its
``update`` takes and returns arrays of shape ``(*batch, 3)``.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, is_dataclass, make_dataclass
import functools
import importlib
from importlib import metadata
import math
from typing import Any, Mapping, Sequence

from gear_control.errors import LawError
from gear_control.law import StrutSample
from gear_hil.base.errors import ParameterError
from gear_hil.base.gears import GEARS
from gear_hil.base.params import from_mapping, param, Params
import numpy as np

#: Built-in laws: name -> ``module:Class``.
BUILTIN = {
    'pid': 'gear_control.pid:PidLaw',
    'skyhook': 'gear_control.skyhook:Skyhook',
    'compensated-skyhook': 'gear_control.skyhook:CompensatedSkyhook',
    'lqr': 'gear_hil.sim.lqr:Lqr',
}

#: Entry-point group in which installed packages register their laws.
ENTRY_POINT_GROUP = 'gear_hil.controllers'


@dataclass(frozen=True)
class _NoParams(Params):
    """The parameters of a law that declares none."""


def _import(target: str, what: str) -> type:
    module_name, sep, attr = target.partition(':')
    if not sep or not module_name or not attr:
        raise LawError(f'{what}: expected module:Class, got {target!r}')
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise LawError(f'{what}: cannot import {module_name} ({exc})') from None
    except Exception as exc:  # a user module that fails while it loads
        raise LawError(f'{what}: importing {module_name} raised '
                       f'{type(exc).__name__}: {exc}') from None
    obj = module
    for part in attr.split('.'):
        obj = getattr(obj, part, None)
        if obj is None:
            raise LawError(f'{what}: {module_name} has no {attr}')
    if not isinstance(obj, type):
        raise LawError(f'{what}: {target} is not a class')
    return obj


def _check_class(cls: type, what: str) -> None:
    missing = [m for m in ('reset', 'update') if not callable(getattr(cls, m, None))]
    if missing:
        raise LawError(f'{what}: {cls.__name__} has no {" or ".join(missing)}() method '
                       '(a law implements reset() and update(sample))')
    ptype = getattr(cls, 'Params', _NoParams)
    if not (isinstance(ptype, type) and is_dataclass(ptype) and issubclass(ptype, Params)):
        raise LawError(f'{what}: {cls.__name__}.Params must be a frozen Params dataclass')


def _entry_point(name: str) -> str | None:
    for ep in metadata.entry_points(group=ENTRY_POINT_GROUP):
        if ep.name == name:
            return ep.value
    return None


def available() -> list[str]:
    """Return the names :func:`load_law` knows: built in, then installed entry points."""
    names = list(BUILTIN)
    names += sorted(ep.name for ep in metadata.entry_points(group=ENTRY_POINT_GROUP)
                    if ep.name not in BUILTIN)
    return names


def load_law(name: str) -> LawSpec:
    """Return the law called ``name`` (built in, ``module:Class`` or an entry point).

    Raises
    ------
    LawError
        (a ValueError) with a one-line message naming the problem.

    """
    what = f'controller {name!r}'
    if not isinstance(name, str) or not name.strip():
        raise LawError(f'controller must be a non-empty name, got {name!r}')
    if name in BUILTIN:
        target = BUILTIN[name]
    elif ':' in name:
        target = name
    else:
        target = _entry_point(name)
        if target is None:
            raise LawError(f'unknown {what} (known: {", ".join(available())}; '
                           'or module:Class)')
    cls = _import(target, what)
    _check_class(cls, what)
    return LawSpec(name, cls)


def gear_sections(data: Mapping[str, Any] | None) -> dict[str, Any]:
    """Return per-gear sections, ``all_gears`` applied first and each gear's over it.

    Raises
    ------
    ParameterError
        A section that is not a mapping, or one that is neither a gear nor ``all_gears``.

    """
    data = dict(data or {})
    shared = data.pop('all_gears', None) or {}
    for name, section in (('all_gears', shared), *data.items()):
        if name not in GEARS and name != 'all_gears':
            raise ParameterError(str(name), f'unknown section (expected all_gears, '
                                 f'{", ".join(GEARS)})')
        if section is not None and not isinstance(section, Mapping):
            raise ParameterError(str(name), f'expected a mapping, got {section!r}')
    return {g: merged(shared, data.get(g) or {}) for g in GEARS if shared or g in data}


def merged(base: Mapping[str, Any], over: Mapping[str, Any]) -> dict[str, Any]:
    """Return ``base`` with ``over`` on top, nested groups merged key by key (new dicts)."""
    out = dict(base)
    for key, value in over.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = merged(out[key], value)
        else:
            out[key] = value
    return out


@functools.lru_cache(maxsize=None)
def _gear_set(cls: type) -> type:
    """Return the three-gear parameter type of law class ``cls``.

    A class may name its own (``GearParams``, as the PID does: ControllerParams); otherwise
    it is made from ``Params`` with ``default_params(gear)`` as each gear's default.
    """
    own = getattr(cls, 'GearParams', None)
    if own is not None:
        return own
    ptype = getattr(cls, 'Params', _NoParams)
    default = getattr(cls, 'default_params', None)
    specs = []
    for gear in GEARS:
        try:
            value = default(gear) if default is not None else ptype()
        except Exception as exc:  # a user's class: one line, naming it
            raise LawError(f'{cls.__name__}: its default parameters for {gear} raised '
                           f'{type(exc).__name__}: {exc}') from None
        if not isinstance(value, ptype):
            raise LawError(f'{cls.__name__}.default_params({gear!r}) did not return '
                           f'{ptype.__name__}')
        specs.append((gear, ptype, param(value, f'{gear.replace("_", " ")} gear')))
    return make_dataclass(f'{cls.__name__}Gears', specs, bases=(Params,), frozen=True)


@dataclass(frozen=True)
class LawSpec:
    """A loaded control law: its name, class and parameter type.

    A per-gear law's parameters are three gears' (:attr:`params_type`); a centralised
    law's (:attr:`centralised`) are its own ``Params``, one set for the three gears.
    """

    name: str
    law_class: type

    @property
    def centralised(self) -> bool:
        """Whether the law is one object for the three gears (``centralised = True``)."""
        return bool(getattr(self.law_class, 'centralised', False))

    @property
    def params_type(self) -> type:
        """The parameter dataclass: three gears' (``nose``, ...), or a centralised law's."""
        if self.centralised:
            return getattr(self.law_class, 'Params', _NoParams)
        return _gear_set(self.law_class)

    @property
    def sections(self) -> tuple[str, ...]:
        """The top-level keys of a ``--controller-params`` file for this law."""
        if self.centralised:
            return tuple(f.name for f in fields(self.params_type))
        return ('all_gears', *GEARS)

    def params(self, data: Mapping[str, Any] | None = None, where: str = '') -> Params:
        """Build and validate the law's parameters from a nested mapping (YAML).

        ``data`` holds ``nose``, ``left_main``, ``right_main`` sections and ``all_gears``
        (see :func:`gear_sections`); for a centralised law, its parameters directly.
        """
        if not self.centralised:
            return from_mapping(self.params_type, gear_sections(data), where)
        data = dict(data or {})
        for key in data:
            if key == 'all_gears' or key in GEARS:
                raise ParameterError(str(key), f'controller {self.name!r} is centralised: its '
                                     'parameters are one set for the three gears, given '
                                     'without per-gear sections')
        return from_mapping(self.params_type, data, where)

    def _refuse_per_gear(self) -> None:
        if self.centralised:
            raise LawError(f'controller {self.name!r} is centralised: it runs as one law for '
                           'three gears')

    def per_gear(self, params: Params) -> tuple[Params, Params, Params]:
        """Return one gear's parameters each, in :data:`GEARS` order (LawError if centralised)."""
        self._refuse_per_gear()
        return tuple(getattr(params, gear) for gear in GEARS)

    def build(self, params: Params, dt_s: float) -> dict[str, Any]:
        """Return one law per gear, built from ``params`` (of :attr:`params_type`).

        Raises
        ------
        LawError
            For a centralised law (it is never built per gear) or a law that raises.

        """
        self._refuse_per_gear()
        laws = {}
        for gear, p in zip(GEARS, self.per_gear(params)):
            laws[gear] = self.construct(p, dt_s, gear)
        return laws

    def construct(self, params: Params, dt_s: float, gear: str) -> Any:
        """Return ``law_class(params, dt_s)`` for one gear; LawError if it raises."""
        self._refuse_per_gear()
        try:
            return self.law_class(params, dt_s)
        except Exception as exc:  # a user's class: one line, naming it
            raise LawError(f'controller {self.name!r} ({gear}): building the law raised '
                           f'{type(exc).__name__}: {exc}') from None

    def central(self, params: Params, dt_s: float, batch: int | None = None) -> Any:
        """Return a centralised law, ``law_class(params, dt_s, batch)``; LawError if it raises."""
        if not self.centralised:
            raise LawError(f'controller {self.name!r} is per gear, not centralised')
        try:
            return self.law_class(params, dt_s, batch)
        except Exception as exc:  # a user's class: one line, naming it
            raise LawError(f'controller {self.name!r}: building the law raised '
                           f'{type(exc).__name__}: {exc}') from None

    def bank(self, params: Params, dt_s: float, batch: int | None) -> Any:
        """Return a law on arrays of shape ``(*batch, 3)`` (the three gears trailing).

        A centralised law is such a law already; a class without a ``bank`` classmethod
        is stepped one element at a time.
        """
        if self.centralised:
            return self.central(params, dt_s, batch)
        maker = getattr(self.law_class, 'bank', None)
        if maker is None:
            return ElementwiseBank(self, params, dt_s, batch)
        try:
            return maker(self.per_gear(params), dt_s, batch)
        except Exception as exc:  # a user's class: one line, naming it
            raise LawError(f'controller {self.name!r}: bank() raised '
                           f'{type(exc).__name__}: {exc}') from None

    def needs_imu(self, params: Params, dt_s: float) -> bool:
        """Whether the law, with these parameters, uses the attachment acceleration."""
        if self.centralised:
            return bool(getattr(self.central(params, dt_s), 'needs_imu', False))
        return any(bool(getattr(law, 'needs_imu', False))
                   for law in self.build(params, dt_s).values())


def _number(value) -> float:
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan


class ElementwiseBank:
    """A bank of one-gear laws stepped element by element (for laws without ``bank``)."""

    def __init__(self, spec: LawSpec, params: Params, dt_s: float, batch: int | None):
        self.shape = ((int(batch),) if batch is not None else ()) + (len(GEARS),)
        runs = int(batch) if batch is not None else 1
        self._laws = [spec.build(params, dt_s) for _ in range(runs)]
        self.needs_imu = any(getattr(law, 'needs_imu', False) for law in self._laws[0].values())

    def reset(self) -> None:
        """Reset every law."""
        for run in self._laws:
            for law in run.values():
                law.reset()

    def retune(self, params: Sequence[Params]):
        """Prepare every element's ``retune`` with its gear's parameters; return the commit."""
        commits = [law.retune(p) for run in self._laws for law, p in zip(run.values(), params)]

        def commit() -> None:
            for c in commits:
                c()
        return commit

    def terms(self) -> dict[str, np.ndarray]:
        """Return the elements' terms stacked: each of shape :attr:`shape` (gears trailing).

        The names are the first element's (its ``terms()``; {} for a law without); an
        element that does not give one, or gives a value that is not a number, has NaN
        there. A bool is 1.0 or 0.0.
        """
        grid = [[law.terms() if callable(getattr(law, 'terms', None)) else None
                 for law in run.values()] for run in self._laws]
        first = grid[0][0]
        if not first:
            return {}
        out = {}
        for name in first:
            out[name] = np.array([[_number(None if t is None else t.get(name))
                                   for t in run] for run in grid]).reshape(self.shape)
        return out

    def update(self, sample: StrutSample) -> np.ndarray:
        """Step every element's law with its own scalar sample."""
        fields_ = [np.broadcast_to(np.asarray(getattr(sample, f.name), dtype=float),
                                   self.shape).reshape(-1, len(GEARS))
                   for f in fields(StrutSample)[1:]]
        out = np.empty((len(self._laws), len(GEARS)))
        for r, run in enumerate(self._laws):
            for g, gear in enumerate(GEARS):
                one = StrutSample(sample.stamp_ns, *(float(v[r, g]) for v in fields_))
                out[r, g] = run[gear].update(one)
        return out.reshape(self.shape)


@dataclass(frozen=True)
class LawSetup:
    """A law and its validated parameters: what a run is told to control with."""

    spec: LawSpec
    params: Params

    def __post_init__(self) -> None:
        if not isinstance(self.params, self.spec.params_type):
            raise TypeError(f'params must be {self.spec.params_type.__name__}, '
                            f'got {type(self.params).__name__}')

    @property
    def name(self) -> str:
        """The law's name, as given."""
        return self.spec.name

    def to_dict(self) -> dict[str, Any]:
        """Return ``{'law': name, 'params': {...}}`` (JSON and YAML ready)."""
        return {'law': self.name, 'params': self.params.to_dict()}


def law_summary(law: LawSetup | None) -> dict[str, Any]:
    """Return ``{'law': name, 'law_params': {...}}`` for a law other than the PID, else {}.

    What a run's configuration (``simulate --json``, a recording's metadata) adds for it.
    """
    if law is None:
        return {}
    doc = law.to_dict()
    return {'law': doc['law'], 'law_params': doc['params']}
