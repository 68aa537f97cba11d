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

"""Declarative, validated parameter dataclasses (pure: no rclpy).

Every parameter is declared once with its type, default, range, unit and description,
in the spirit of generate_parameter_library::

    @dataclass(frozen=True)
    class Gains(Params):
        kp: float = param(0.6, 'proportional gain', unit='m/m', min=0.0)

``Params.__post_init__`` validates every field when the object is built, so an invalid
instance cannot exist. :func:`from_mapping` builds (nested) parameter objects from plain
dicts, as loaded from YAML, and names the offending field on any error.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
import re
import typing
from typing import Any, Callable, Mapping, Sequence, TypeVar

from gear_hil.base.errors import ParameterError, ParamsFileError, single_line

T = TypeVar('T', bound='Params')

#: Range of a ROS 2 integer parameter (int64): a params file that a node could not take
#: is refused offline too.
INT64_MIN, INT64_MAX = -2 ** 63, 2 ** 63 - 1
#: Largest ROS_DOMAIN_ID whose DDS ports fit in 16 bits (ROS 2 docs, "About Domain ID");
#: 0..101 is the range safe from Linux's ephemeral ports (docs/security.md).
DOMAIN_ID_MAX = 232


def param(default: Any, description: str, *, unit: str = '',
          min: float | None = None, max: float | None = None,  # noqa: A002
          min_exclusive: bool = False,
          choices: tuple | None = None, check: Callable[[Any], object] | None = None,
          coerce: Callable[[Any], Any] | None = None) -> Any:
    """Declare a parameter field with its default, description, unit and range.

    ``check``, if given, is called with the value and raises ValueError when the value is
    malformed in a way a range cannot say (e.g. a CPU list); its message names the problem.
    ``coerce``, if given, maps the other forms a value may take to the field's type first
    (e.g. the integer 1 for the CPU list "1"); the ROS parameter is then dynamically typed.
    """
    meta = {'description': description, 'unit': unit, 'min': min, 'max': max,
            'min_exclusive': min_exclusive, 'choices': choices, 'check': check,
            'coerce': coerce}
    if dataclasses.is_dataclass(default):
        return dataclasses.field(default_factory=lambda: default, metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


def _check_value(name: str, value: Any, kind: type, meta: Mapping[str, Any]) -> Any:
    if meta.get('coerce') is not None:
        value = meta['coerce'](value)
    if kind is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ParameterError(name, f'expected a number, got {type(value).__name__} {value!r}')
        value = float(value)
        if not math.isfinite(value):
            raise ParameterError(name, f'must be finite, got {value!r}')
    elif kind is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ParameterError(name, f'expected an integer, got {value!r}')
        if not INT64_MIN <= value <= INT64_MAX:  # a ROS integer parameter is 64-bit
            raise ParameterError(name, f'must fit a 64-bit integer, got {value!r}')
    elif kind is bool:
        if not isinstance(value, bool):
            raise ParameterError(name, f'expected true or false, got {value!r}')
    elif kind is str:
        if not isinstance(value, str):
            raise ParameterError(name, f'expected a string, got {value!r}')
    lo, hi = meta.get('min'), meta.get('max')
    if lo is not None:
        if meta.get('min_exclusive') and not value > lo:
            raise ParameterError(name, f'must be > {lo:g}, got {value!r}')
        if not meta.get('min_exclusive') and not value >= lo:
            raise ParameterError(name, f'must be >= {lo:g}, got {value!r}')
    if hi is not None and not value <= hi:
        raise ParameterError(name, f'must be <= {hi:g}, got {value!r}')
    choices = meta.get('choices')
    if choices is not None and value not in choices:
        raise ParameterError(name, f'must be one of {", ".join(map(str, choices))}, got {value!r}')
    check = meta.get('check')
    if check is not None:
        try:
            check(value)
        except ValueError as exc:
            raise ParameterError(name, str(exc)) from None
    return value


class Params:
    """Mixin for frozen parameter dataclasses: validates every field on construction."""

    def __post_init__(self) -> None:
        hints = typing.get_type_hints(type(self))
        for f in dataclasses.fields(self):
            kind = hints[f.name]
            value = getattr(self, f.name)
            if dataclasses.is_dataclass(kind):
                if not isinstance(value, kind):
                    raise ParameterError(f.name, f'expected {kind.__name__}')
                continue
            checked = _check_value(f.name, value, kind, f.metadata)
            object.__setattr__(self, f.name, checked)

    def to_dict(self) -> dict[str, Any]:
        """Return the parameters as a plain nested dict (YAML/JSON ready)."""
        return dataclasses.asdict(self)

    def replace(self: T, **changes: Any) -> T:
        """Return a copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    @classmethod
    def describe(cls, prefix: str = '') -> list[dict[str, Any]]:
        """List every leaf parameter: name, type, default, unit, range, description."""
        return describe_values(cls(), prefix)


def describe_values(obj: Params, prefix: str = '') -> list[dict[str, Any]]:
    """Like :meth:`Params.describe`, with the values of ``obj`` as the defaults."""
    rows: list[dict[str, Any]] = []
    hints = typing.get_type_hints(type(obj))
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        if dataclasses.is_dataclass(hints[f.name]):
            rows.extend(describe_values(value, f'{prefix}{f.name}.'))
        else:
            rows.append({'name': prefix + f.name, 'type': hints[f.name].__name__,
                         'default': value,
                         **{k: v for k, v in f.metadata.items() if k not in ('check', 'coerce')},
                         'dynamic_typing': f.metadata.get('coerce') is not None})
    return rows


def nested(dotted: Mapping[str, Any]) -> dict[str, Any]:
    """Return a nested mapping of values named with dots (``{'a.b': 1}`` -> ``{'a': {'b': 1}}``).

    The names of :func:`describe_values` rows and of ROS parameters; ``from_mapping`` takes
    the result.
    """
    out: dict[str, Any] = {}
    for name, value in dotted.items():
        *parents, leaf = name.split('.')
        target = out
        for part in parents:
            target = target.setdefault(part, {})
        target[leaf] = value
    return out


def _key_name(key: Any) -> str:
    """Return a mapping key as it can be shown in a one-line message."""
    return key if isinstance(key, str) and key.isprintable() and key.strip() else repr(key)


def from_mapping(cls: type[T], data: Mapping[str, Any] | None, where: str = '',
                 base: T | None = None) -> T:
    """Build ``cls`` from a (nested) mapping, over ``base`` or the defaults.

    Unknown keys, wrong types and out-of-range values raise :class:`ParameterError`
    naming the dotted field.
    """
    base = cls() if base is None else base
    if data is None:
        return base
    if not isinstance(data, Mapping):
        raise ParameterError(where.rstrip('.'), f'expected a mapping, got {data!r}')
    hints = typing.get_type_hints(cls)
    names = {f.name for f in dataclasses.fields(cls)}
    changes: dict[str, Any] = {}
    for key, value in data.items():
        if key not in names:
            raise ParameterError(f'{where}{_key_name(key)}', 'unknown parameter')
        kind = hints[key]
        if dataclasses.is_dataclass(kind):
            changes[key] = from_mapping(kind, value, f'{where}{key}.', getattr(base, key))
        else:
            f = next(f for f in dataclasses.fields(cls) if f.name == key)
            changes[key] = _check_value(f'{where}{key}', value, kind, f.metadata)
    try:
        return dataclasses.replace(base, **changes)
    except ParameterError as exc:
        raise ParameterError(f'{where}{exc.field}', exc.reason) from None


YAML_1_2_FLOAT = re.compile(r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
    |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
    |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
    |[-+]?\.(?:inf|Inf|INF)
    |\.(?:nan|NaN|NAN))$""", re.X)


def _loader() -> type:
    """Return a SafeLoader that reads ``5.8e9`` as a float, as YAML 1.2 does (PyYAML: a string)."""
    import yaml

    class Loader(yaml.SafeLoader):
        pass

    Loader.yaml_implicit_resolvers = {k: list(v) for k, v in
                                      yaml.SafeLoader.yaml_implicit_resolvers.items()}
    Loader.add_implicit_resolver('tag:yaml.org,2002:float', YAML_1_2_FLOAT, list('-+0123456789.'))

    def mapping(loader, node, deep=False):
        # PyYAML keeps the last of two equal keys; a params file with both is ambiguous.
        seen = set()
        for key_node, _ in node.value:
            key = loader.construct_object(key_node, deep=deep)
            try:
                duplicate = key in seen
                seen.add(key)
            except TypeError:  # an unhashable key: construct_mapping reports it
                continue
            if duplicate:
                raise yaml.constructor.ConstructorError(
                    None, None, f'duplicate key {key!r}', key_node.start_mark)
        return yaml.SafeLoader.construct_mapping(loader, node, deep=deep)

    Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, mapping)
    return Loader


def read_yaml(path: str | Path, what: str = '',
              error: Callable[[str], Exception] = ParamsFileError) -> Any:
    """Read and parse the YAML file at ``path``; return its data (None for an empty file).

    Every failure raises ``error(message)`` with a one-line message: unreadable, not UTF-8,
    malformed YAML (with its line), a duplicate key, a value its tag refuses (``!!int x``,
    ``2001-02-30``) or nesting too deep for the parser.

    Parameters
    ----------
    path : str or Path
        The file.
    what : str
        How the messages name the file, e.g. ``scenario``; default ``params file <path>``.
    error : callable
        Builds the exception from the message (default :class:`ParamsFileError`).

    """
    import yaml

    what = what or f'params file {path}'
    try:
        text = Path(path).read_text(encoding='utf-8')
    except OSError as exc:
        raise error(f'cannot read {what}: {exc.strerror or exc}') from None
    except UnicodeDecodeError:
        raise error(f'cannot read {what}: not UTF-8 text') from None
    try:
        return yaml.load(text, Loader=_loader())  # noqa: S506 - a SafeLoader subclass
    except yaml.YAMLError as exc:
        mark = getattr(exc, 'problem_mark', None)
        at = f' at line {mark.line + 1}' if mark is not None else ''
        problem = single_line(getattr(exc, 'problem', None) or exc)
        raise error(f'cannot parse {what}{at}: {problem}') from None
    except RecursionError:
        raise error(f'cannot parse {what}: nested too deeply') from None
    except ValueError as exc:  # a tagged or timestamp-like scalar its constructor refuses
        raise error(f'cannot parse {what}: {single_line(exc)}') from None


def load_yaml(path: str | Path) -> dict[str, Any]:
    """Read a YAML mapping from ``path``; raise ParamsFileError if unreadable."""
    data = read_yaml(path)
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ParamsFileError(f'params file {path} must hold a mapping at the top level')
    return data


def check_domain_id(value: int, name: str = 'ROS_DOMAIN_ID') -> int:
    """Return ``value`` if it is a usable ROS_DOMAIN_ID (0..232), else raise ParameterError."""
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= DOMAIN_ID_MAX:
        raise ParameterError(name, f'must be an integer in 0..{DOMAIN_ID_MAX} (0..101 avoids '
                             f'Linux ephemeral ports), got {value!r}')
    return value


def load_sections(path: str | Path | None, sections: Sequence[str]) -> dict[str, Any]:
    """Read a params file whose top level holds only ``sections`` ({} for no file).

    Raises
    ------
    ParamsFileError
        Unreadable or not a mapping.
    ParameterError
        A top-level key outside ``sections`` (the error names it).

    """
    if not path:
        return {}
    data = load_yaml(path)
    unknown = set(data) - set(sections)
    if unknown:
        raise ParameterError(sorted(map(_key_name, unknown))[0], f'unknown section in {path} '
                             f'(expected {", ".join(sections)})')
    return data
