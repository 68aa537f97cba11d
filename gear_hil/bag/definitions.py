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

"""ROS message definitions as rosbag2 writes them into MCAP schemas (pure: no rclpy).

:func:`message_definition` gives the complete ``ros2msg`` text of a type (its .msg file and
those of every field type, from ``share/<pkg>/msg`` of AMENT_PREFIX_PATH, then sys.prefix),
:func:`type_hash` the RIHS01 hash shipped next to it and :func:`normalize_type_name` the
``pkg/msg/Name`` form.
"""

from __future__ import annotations

import functools
import json
import os
from pathlib import Path
import re
import sys

from gear_hil.base.errors import MessageDefinitionError

__all__ = ['message_definition', 'normalize_type_name', 'type_hash']

_SEPARATOR = '=' * 80
_PRIMITIVES = frozenset({'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16',
                         'uint16', 'int32', 'uint32', 'int64', 'uint64', 'string', 'wstring'})
_NAME = '[A-Za-z][A-Za-z0-9_]*'
_TYPE_RE = re.compile(rf'^({_NAME})/(?:({_NAME})/)?({_NAME})$')
_ARRAY_RE = re.compile(r'\[[^\]]*\]$')


def _split_type(type_name: str) -> tuple[str, str, str]:
    match = _TYPE_RE.match(type_name) if isinstance(type_name, str) else None
    if match is None:
        raise MessageDefinitionError(
            f'{type_name!r} is not a ROS message type name (want pkg/msg/Name or pkg/Name)')
    package, namespace, name = match.groups()
    return package, namespace or 'msg', name


def normalize_type_name(type_name: str) -> str:
    """Return ``pkg/msg/Name`` for ``pkg/Name`` or ``pkg/msg/Name``."""
    return '/'.join(_split_type(type_name))


def _prefixes() -> list[Path]:
    """Install prefixes searched for ``share/<pkg>/...``: AMENT_PREFIX_PATH, then sys.prefix."""
    out: list[Path] = []
    for entry in [*os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep), sys.prefix]:
        if entry and Path(entry) not in out:
            out.append(Path(entry))
    return out


def _share_file(package: str, namespace: str, name: str, suffix: str) -> Path | None:
    for prefix in _prefixes():
        path = prefix / 'share' / package / namespace / f'{name}{suffix}'
        if path.is_file():
            return path
    return None


def _msg_text(package: str, namespace: str, name: str, needed_by: str | None) -> str:
    path = _share_file(package, namespace, name, '.msg')
    if path is None:
        where = os.pathsep.join(str(p) for p in _prefixes())
        role = f' (a field type of {needed_by})' if needed_by else ''
        raise MessageDefinitionError(
            f'no definition of {package}/{namespace}/{name}{role}: '
            f'share/{package}/{namespace}/{name}.msg is under none of {where} '
            '(AMENT_PREFIX_PATH, then sys.prefix)')
    try:
        return path.read_bytes().decode('utf-8')
    except (OSError, UnicodeDecodeError) as err:
        raise MessageDefinitionError(f'{path}: cannot read message definition: {err}') from None


def _field_types(text: str, package: str) -> list[str]:
    """Non-primitive field types of a .msg text, as rosbag2 names them, sorted and unique.

    ``Name`` becomes ``package/Name``; array suffixes (``[]``, ``[3]``, ``[<=3]``) and string
    bounds (``string<=8``) are dropped; constants have primitive types, comments are skipped.
    """
    deps = set()
    for line in text.splitlines():
        line = line.strip()
        if not line or line.startswith('#'):
            continue
        base = _ARRAY_RE.sub('', line.split(None, 1)[0]).split('<=', 1)[0]
        if base not in _PRIMITIVES:
            deps.add(base if '/' in base else f'{package}/{base}')
    return sorted(deps)


@functools.lru_cache(maxsize=None)
def message_definition(type_name: str) -> str:
    """Return the complete ``ros2msg`` definition of a message type, as rosbag2 writes it.

    The type's own .msg text comes first; then every field type it depends on, recursively
    (depth first, dependencies of each type in sorted order, each type once), each preceded by
    a line of 80 ``=`` and a line ``MSG: pkg/Name``. Files are looked up as
    ``<prefix>/share/<pkg>/msg/<Name>.msg`` for each prefix in AMENT_PREFIX_PATH, then
    ``sys.prefix`` (where the PyPI ROS wheels install them). Results are cached per name;
    ``message_definition.cache_clear()`` forgets them.

    Parameters
    ----------
    type_name : str
        e.g. ``sensor_msgs/msg/JointState`` (or ``sensor_msgs/JointState``).

    Returns
    -------
    str
        The definition text.

    Raises
    ------
    MessageDefinitionError
        The name is malformed, or the .msg file of the type or of a field type is missing.

    """
    root = _split_type(type_name)
    seen = {root}

    def append(key: tuple[str, str, str], needed_by: str | None) -> str:
        text = _msg_text(*key, needed_by)
        parts = [text]
        for dep in _field_types(text, key[0]):
            dep_key = _split_type(dep)
            if dep_key not in seen:
                seen.add(dep_key)
                parts.append(f'\n{_SEPARATOR}\nMSG: {dep}\n')
                parts.append(append(dep_key, '/'.join(key)))
        return ''.join(parts)

    return append(root, None)


@functools.lru_cache(maxsize=None)
def type_hash(type_name: str) -> str:
    """Return the RIHS01 type hash shipped next to the .msg file (``<Name>.json``), or ''."""
    package, namespace, name = _split_type(type_name)
    path = _share_file(package, namespace, name, '.json')
    if path is None:
        return ''
    try:
        hashes = json.loads(path.read_text(encoding='utf-8'))['type_hashes']
        wanted = f'{package}/{namespace}/{name}'
        return next(h['hash_string'] for h in hashes if h['type_name'] == wanted)
    except (OSError, ValueError, KeyError, TypeError, StopIteration):
        return ''
